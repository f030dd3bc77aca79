"""Forward Dynamics Estimator (paper §III-C, Eq. 3): low-dimensional push features -> pose change.

Inputs, in the order of `FDE_INPUT_FIELDS` (each normalised with its own statistics):
action relative to VCOM (4), contact relative to VCOM (2), surface normal (2), absolute
VCOM (2), PCOM relative to VCOM (2), area (1) -> 13 features. Output: the normalised
pose change (dx, dy, dyaw); predicting the change rather than the next pose keeps the
target independent of where the object is (learning-choices.md).

Two options beyond the paper, recorded in the model's config (an extension, never the
shipped paper model's default):
* `frame="push"`: the 2-D vectors in and the (dx, dy) out are expressed in the push's
  own frame (x along the push) instead of the table's, so the network need not learn
  the same dynamics once for every push direction (`push_planner.models.inputs`
  rotates them in and out).
* `footprint=True`: three more inputs, the top face's second moments about its VCOM
  (`FOOTPRINT_FIELD`, `push_perception.features.mask_second_moments`): how the area
  spreads about the centre, which the paper's area alone does not say and the
  table's friction torque on a turning object depends on.
"""
from __future__ import annotations

import torch
from torch import nn

from push_planner.models.layers import mlp

# (field name, width); the order is the column order of the input vector.
FDE_INPUT_FIELDS = (("action_rel", 4), ("contact_rel", 2), ("normal", 2), ("vcom", 2), ("pcom_rel", 2), ("area", 1))
FDE_INPUT_DIM = sum(width for _, width in FDE_INPUT_FIELDS)
FDE_OUTPUT_DIM = 3
# The footprint's second moments (Sxx, Syy, Sxy about VCOM, m^2), after the paper's fields.
FOOTPRINT_FIELD = ("footprint", 3)
FRAMES = ("table", "push")


def fde_input_fields(footprint: bool = False) -> tuple:
    """(name, width) of an FDE's inputs, in column order."""
    return FDE_INPUT_FIELDS + ((FOOTPRINT_FIELD,) if footprint else ())


class ForwardDynamicsEstimator(nn.Module):
    """forward(x (B, 13)) -> (B, 3) normalised (dx, dy, dyaw).

    Paper: layers 64, 64, 3 with ReLU after all but the output, Dropout 0.1 before the output.
    """

    kind = "fde"

    def __init__(self, hidden: tuple[int, ...] = (64, 64), dropout: float = 0.1,
                 input_dim: int | None = None, output_dim: int = FDE_OUTPUT_DIM,
                 frame: str = "table", footprint: bool = False):
        super().__init__()
        if frame not in FRAMES:
            raise ValueError(f"FDE frame: {frame!r}, allowed {FRAMES}")
        fields_dim = sum(width for _, width in fde_input_fields(footprint))
        if input_dim is not None and int(input_dim) != fields_dim:
            raise ValueError(f"FDE input_dim {input_dim} does not match its inputs ({fields_dim} with "
                             f"footprint={footprint})")
        input_dim = fields_dim
        self.config = {"hidden": [int(w) for w in hidden], "dropout": float(dropout),
                       "input_dim": int(input_dim), "output_dim": int(output_dim)}
        # Only an extended model records the options, so a paper model's config (and its
        # checkpoint) stays what it was.
        if frame != "table":
            self.config["frame"] = frame
        if footprint:
            self.config["footprint"] = True
        self.hidden = mlp(input_dim, hidden)
        self.dropout = nn.Dropout(dropout)
        self.output = nn.Linear(hidden[-1], output_dim)

    @property
    def frame(self) -> str:
        return self.config.get("frame", "table")

    @property
    def input_fields(self) -> tuple:
        return fde_input_fields(self.config.get("footprint", False))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.ndim != 2 or x.shape[1] != self.config["input_dim"]:
            raise ValueError(f"FDE input: shape {tuple(x.shape)}, expected (B, {self.config['input_dim']})")
        return self.output(self.dropout(self.hidden(x)))
