"""Forward Dynamics Estimator (paper §III-C, Eq. 3): low-dimensional push features -> pose change.

Inputs, in the order of `FDE_INPUT_FIELDS` (each normalised with its own statistics):
action relative to VCOM (4), contact relative to VCOM (2), surface normal (2), absolute
VCOM (2), PCOM relative to VCOM (2), area (1) -> 13 features. Output: the normalised
pose change (dx, dy, dyaw); predicting the change rather than the next pose keeps the
target independent of where the object is (learning-choices.md).
"""
from __future__ import annotations

import torch
from torch import nn

from push_planner.models.layers import mlp

# (field name, width); the order is the column order of the input vector.
FDE_INPUT_FIELDS = (("action_rel", 4), ("contact_rel", 2), ("normal", 2), ("vcom", 2), ("pcom_rel", 2), ("area", 1))
FDE_INPUT_DIM = sum(width for _, width in FDE_INPUT_FIELDS)
FDE_OUTPUT_DIM = 3


class ForwardDynamicsEstimator(nn.Module):
    """forward(x (B, 13)) -> (B, 3) normalised (dx, dy, dyaw).

    Paper: layers 64, 64, 3 with ReLU after all but the output, Dropout 0.1 before the output.
    """

    kind = "fde"

    def __init__(self, hidden: tuple[int, ...] = (64, 64), dropout: float = 0.1,
                 input_dim: int = FDE_INPUT_DIM, output_dim: int = FDE_OUTPUT_DIM):
        super().__init__()
        self.config = {"hidden": [int(w) for w in hidden], "dropout": float(dropout),
                       "input_dim": int(input_dim), "output_dim": int(output_dim)}
        self.hidden = mlp(input_dim, hidden)
        self.dropout = nn.Dropout(dropout)
        self.output = nn.Linear(hidden[-1], output_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.ndim != 2 or x.shape[1] != self.config["input_dim"]:
            raise ValueError(f"FDE input: shape {tuple(x.shape)}, expected (B, {self.config['input_dim']})")
        return self.output(self.dropout(self.hidden(x)))
