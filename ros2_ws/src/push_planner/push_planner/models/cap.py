"""Coarse Action Predictor (paper §III-B): masks + PCOM -> mixture over push actions.

Input: a crop pair (current mask, sub-goal mask) in one window centred at the current
VCOM, and the current PCOM relative to VCOM (normalised). Output: a `GaussianMixture`
over the normalised action [xs, ys, xe, ye] relative to VCOM.

Design choice: the encoder is applied to each mask separately with shared weights and
the two feature vectors are concatenated, as the paper applies its extractor to each
mask. This keeps one single-mask encoder that PPE can reuse frozen (PPE also encodes
two masks); the relative displacement stays recoverable because both crops share one
window and the encoder keeps spatial layout (no global pooling). A 2-channel input
would fuse earlier but give PPE an encoder of pairs, not of masks.
"""
from __future__ import annotations

from typing import Mapping

import torch
from torch import nn

from push_planner.models.encoder import MaskEncoder, encode_pair
from push_planner.models.layers import mlp
from push_planner.models.mdn import GaussianMixture, MixtureDensityHead

ACTION_DIM = 4
PCOM_DIM = 2


class CoarseActionPredictor(nn.Module):
    """forward(crops (B,2,S,S), pcom (B,2)) -> GaussianMixture over (B, C, 4) actions.

    Args:
        encoder: MaskEncoder config dict (see MaskEncoder's arguments).
        num_components: C, mixture components (more than the expected modes).
        pcom_hidden: widths of the PCOM branch (paper: 32, 32).
        aggregation_hidden: widths of the aggregation FC layers.
        dropout: before the output (MDN) layer, paper 0.1.
        sigma_min: floor of the mixture sigmas (normalised units).
    """

    kind = "cap"

    def __init__(self, encoder: Mapping | None = None, num_components: int = 8,
                 pcom_hidden: tuple[int, ...] = (32, 32), aggregation_hidden: tuple[int, ...] = (256, 128),
                 dropout: float = 0.1, sigma_min: float = 1e-2):
        super().__init__()
        self.encoder = MaskEncoder(**(encoder or {}))
        self.config = {"encoder": dict(self.encoder.config), "num_components": int(num_components),
                       "pcom_hidden": [int(w) for w in pcom_hidden],
                       "aggregation_hidden": [int(w) for w in aggregation_hidden],
                       "dropout": float(dropout), "sigma_min": float(sigma_min)}
        self.pcom_branch = mlp(PCOM_DIM, pcom_hidden)
        self.aggregation = mlp(2 * self.encoder.feature_dim + pcom_hidden[-1], aggregation_hidden)
        self.dropout = nn.Dropout(dropout)
        self.head = MixtureDensityHead(aggregation_hidden[-1], ACTION_DIM, num_components, sigma_min)

    def forward(self, crops: torch.Tensor, pcom: torch.Tensor) -> GaussianMixture:
        features = torch.cat([encode_pair(self.encoder, crops), self.pcom_branch(pcom)], dim=1)
        return self.head(self.dropout(self.aggregation(features)))

