"""Mask feature extractor shared by CAP and PPE.

The paper uses ImageNet residual blocks, frozen. No ImageNet weights can be fetched
here, so the default is a small CNN trained on our masks jointly with CAP, then frozen
and shared with PPE (`freeze()`). A ResNet-18 (torchvision, from scratch or from a local
state_dict via `load_pretrained`) is available for comparison when torchvision is
installed.

The small CNN flattens its last feature map instead of pooling it globally: where the
object sits inside the crop window is the signal (both masks of a pair share one
window, so a displacement is a change of position), and global pooling would discard it.
"""
from __future__ import annotations

import torch
from torch import nn

ARCHITECTURES = ("small", "resnet18")


class MaskEncoder(nn.Module):
    """(B, 1, S, S) mask crops in [0, 1] -> (B, feature_dim) features.

    Args:
        arch: "small" (default CNN) or "resnet18" (needs torchvision).
        feature_dim: length of the output feature vector.
        channels: conv widths of the small CNN; each layer halves the resolution.
        input_size: crop side S in pixels (the small CNN's flatten size depends on it).
    """

    def __init__(self, arch: str = "small", feature_dim: int = 128,
                 channels: tuple[int, ...] = (32, 64, 64, 128), input_size: int = 64):
        super().__init__()
        if arch not in ARCHITECTURES:
            raise ValueError(f"MaskEncoder.arch: {arch!r}, allowed {ARCHITECTURES}")
        if feature_dim < 1:
            raise ValueError(f"MaskEncoder.feature_dim: {feature_dim}, must be >= 1")
        self.config = {"arch": arch, "feature_dim": int(feature_dim),
                       "channels": [int(c) for c in channels], "input_size": int(input_size)}
        self.feature_dim = int(feature_dim)
        self.frozen = False
        if arch == "small":
            self.body = self._small_cnn(channels, feature_dim, input_size)
        else:
            self.body = self._resnet18(feature_dim)

    @staticmethod
    def _small_cnn(channels, feature_dim: int, input_size: int) -> nn.Sequential:
        reduction = 2 ** len(channels)
        if not channels or input_size % reduction:
            raise ValueError(f"MaskEncoder: input_size {input_size} must be divisible by 2**len(channels) "
                             f"= {reduction}")
        layers, previous = [], 1
        for i, width in enumerate(channels):
            kernel = 5 if i == 0 else 3  # a wider first kernel sees mask edges at 1 px/mm scales
            layers += [nn.Conv2d(previous, width, kernel, stride=2, padding=kernel // 2), nn.ReLU(inplace=True)]
            previous = width
        side = input_size // reduction
        layers += [nn.Flatten(), nn.Linear(previous * side * side, feature_dim), nn.ReLU(inplace=True)]
        return nn.Sequential(*layers)

    @staticmethod
    def _resnet18(feature_dim: int) -> nn.Module:
        try:
            import torchvision
        except ImportError as error:
            raise ImportError("MaskEncoder(arch='resnet18') needs torchvision, which is not installed; "
                              "use arch='small' or install torchvision") from error
        net = torchvision.models.resnet18(weights=None)  # never downloads: weights only via load_pretrained
        net.fc = nn.Linear(net.fc.in_features, feature_dim)
        return net

    def forward(self, masks: torch.Tensor) -> torch.Tensor:
        if masks.ndim != 4 or masks.shape[1] != 1:
            raise ValueError(f"MaskEncoder: input shape {tuple(masks.shape)}, expected (B, 1, S, S)")
        if self.config["arch"] == "resnet18":
            masks = masks.expand(-1, 3, -1, -1)  # tiled to 3 channels, as the paper did
        return self.body(masks)

    def freeze(self) -> "MaskEncoder":
        """Fix the weights (no gradients) and keep eval mode even under a parent's train()."""
        self.frozen = True
        for parameter in self.parameters():
            parameter.requires_grad_(False)
        return self.train(False)

    def train(self, mode: bool = True) -> "MaskEncoder":
        # A frozen encoder stays in eval mode, so ResNet batch-norm statistics never drift.
        return super().train(mode and not self.frozen)

    def load_pretrained(self, path, strict: bool = True) -> "MaskEncoder":
        """Load weights from a local file: an encoder state_dict, or a CAP/PPE checkpoint.

        For a ResNet-18, a torchvision-style state_dict (keys `conv1.weight`, ...) is also
        accepted; its `fc` layer is skipped when the feature size differs.
        """
        blob = torch.load(path, map_location="cpu", weights_only=True)
        if isinstance(blob, dict) and "model_state_dict" in blob:  # one of our checkpoints
            prefix = "encoder."
            blob = {k[len(prefix):]: v for k, v in blob["model_state_dict"].items() if k.startswith(prefix)}
            if not blob:
                raise ValueError(f"{path}: the checkpoint holds no encoder weights")
        if not isinstance(blob, dict):
            raise ValueError(f"{path}: expected a state_dict, got {type(blob).__name__}")
        if not any(key.startswith("body.") for key in blob):
            blob = {"body." + k: v for k, v in blob.items()}  # bare torchvision / body-level dict
        own = self.state_dict()
        if self.config["arch"] == "resnet18":
            blob = {k: v for k, v in blob.items() if not (k.startswith("body.fc.") and k in own and v.shape != own[k].shape)}
            strict = False if len(blob) < len(own) else strict
        self.load_state_dict(blob, strict=strict)
        return self


def encode_pair(encoder: MaskEncoder, crops: torch.Tensor) -> torch.Tensor:
    """(B, 2, S, S) crop pairs -> (B, 2F) features [enc(mask_0), enc(mask_1)] in one encoder pass."""
    if crops.ndim != 4 or crops.shape[1] != 2:
        raise ValueError(f"crops: shape {tuple(crops.shape)}, expected (B, 2, S, S)")
    batch = crops.shape[0]
    features = encoder(crops.reshape(batch * 2, 1, *crops.shape[2:]))
    return features.reshape(batch, 2 * encoder.feature_dim)
