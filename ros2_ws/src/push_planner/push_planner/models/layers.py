"""Small building blocks shared by the CAP, FDE and PPE heads."""
from __future__ import annotations

from torch import nn


def mlp(in_features: int, widths) -> nn.Sequential:
    """Linear + ReLU for every width: a hidden stack (output layers are added by the caller,
    since the paper puts Dropout before each model's output layer)."""
    layers, previous = [], in_features
    for width in widths:
        layers += [nn.Linear(previous, int(width)), nn.ReLU(inplace=True)]
        previous = int(width)
    return nn.Sequential(*layers)
