"""Per-feature standardisation (x - mean) / std, fitted on training data, kept in the checkpoint.

Models work in normalised units; the `Normalizer` that comes with a checkpoint maps
inputs in and outputs back, so a planner never needs to know the training statistics.
Statistics are stored as float32 tensors, which `torch.load(weights_only=True)` accepts
and which reproduce the training-time arithmetic exactly.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np
import torch


class Normalizer:
    """Named (mean, std) pairs; each applies to the last axis of its feature."""

    def __init__(self, stats: Mapping[str, tuple] | None = None):
        self.stats: dict[str, tuple[torch.Tensor, torch.Tensor]] = {}
        for name, (mean, std) in (stats or {}).items():
            mean = torch.as_tensor(mean, dtype=torch.float32).reshape(-1)
            std = torch.as_tensor(std, dtype=torch.float32).reshape(-1)
            if mean.shape != std.shape or not torch.all(std > 0):
                raise ValueError(f"Normalizer[{name!r}]: mean/std must have one shape and std > 0")
            self.stats[name] = (mean, std)
        self._joined: dict[tuple, tuple[torch.Tensor, torch.Tensor]] = {}

    @classmethod
    def fit(cls, features: Mapping[str, np.ndarray], std_floor: float = 1e-6) -> "Normalizer":
        """Mean and std per column of each (N, d) or (N,) array. std is floored so that a
        constant feature (e.g. every normal pointing one way in a toy set) stays finite."""
        stats = {}
        for name, values in features.items():
            values = np.asarray(values, dtype=np.float64)
            values = values.reshape(len(values), -1)
            if len(values) == 0:
                raise ValueError(f"Normalizer.fit: feature {name!r} has no rows")
            stats[name] = (values.mean(0), np.maximum(values.std(0), std_floor))
        return cls(stats)

    def _get(self, name: str, like):
        if name not in self.stats:
            raise KeyError(f"Normalizer: no statistics for {name!r}; known: {sorted(self.stats)}")
        mean, std = self.stats[name]
        if isinstance(like, torch.Tensor):
            return mean.to(like.device, like.dtype), std.to(like.device, like.dtype)
        return mean.numpy(), std.numpy()

    def normalize(self, name: str, values):
        """(values - mean) / std; numpy in, numpy out; tensor in, tensor out. Scalar
        features of shape (N,) come back as (N, 1)."""
        mean, std = self._get(name, values)
        values = values.reshape(values.shape[0], -1) if values.ndim == 1 else values
        return (values - mean) / std

    def joined(self, names) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, std) of several features side by side, in `names` order (kept: the
        statistics do not change after construction)."""
        names = tuple(names)
        if names not in self._joined:
            pairs = [self._get(name, torch.empty(0)) for name in names]
            self._joined[names] = (torch.cat([mean for mean, _ in pairs]), torch.cat([std for _, std in pairs]))
        return self._joined[names]

    def denormalize(self, name: str, values):
        mean, std = self._get(name, values)
        return values * std + mean

    def scale(self, name: str) -> torch.Tensor:
        """std of a feature (e.g. to turn a normalised-space NLL into metres)."""
        return self.stats[name][1]

    def state_dict(self) -> dict:
        return {name: {"mean": mean.clone(), "std": std.clone()} for name, (mean, std) in self.stats.items()}

    @classmethod
    def from_state_dict(cls, state: Mapping) -> "Normalizer":
        return cls({name: (entry["mean"], entry["std"]) for name, entry in state.items()})
