"""Physical Property Estimator (paper §III-D, Eq. 4, Eq. 6): an LSTM over the pushes so far -> PCOM.

Per push t the step input is [enc(mask_t), enc(mask_t+1), low-dim features], the masks
cropped in one window centred at VCOM_t and encoded by the frozen encoder trained with
CAP. The low-dim features (`PPE_LOWDIM_FIELDS`) are VCOM_t+1 - VCOM_t, the contact and
the action relative to VCOM_t, and the normal; VCOM_t itself is the origin of that frame,
so the displacement carries everything that (vcom_t, vcom_t+1) does without tying the
estimate to the object's place on the table. Output: the normalised PCOM at t+1 relative
to VCOM_t+1 (table axes).

Two APIs over the same weights:
* training: `forward(step_inputs (B, L, D), ...)` on padded batches; the LSTM is causal,
  so padding after a sequence's last step never changes its valid outputs, and the loss
  masks it out (no packing needed);
* online (the PPE node): `init_state()`, then `step(step_input (B, D), state)` per push.
"""
from __future__ import annotations

from typing import Mapping

import torch
from torch import nn

from push_planner.models.encoder import MaskEncoder, encode_pair

PPE_LOWDIM_FIELDS = (("dvcom", 2), ("contact_rel", 2), ("normal", 2), ("action_rel", 4))
PPE_LOWDIM_DIM = sum(width for _, width in PPE_LOWDIM_FIELDS)

LSTMState = tuple[torch.Tensor, torch.Tensor]


class PhysicalPropertyEstimator(nn.Module):
    """Paper: 2 LSTM layers of 64, FC 32 + ReLU, Dropout 0.1, FC 2.

    Args:
        encoder: MaskEncoder config; its weights come from the CAP checkpoint and are frozen.
        lowdim_dim: width of the low-dim part of the step input.
        lstm_hidden, lstm_layers, fc_hidden, dropout: as in the paper by default.
    """

    kind = "ppe"

    def __init__(self, encoder: Mapping | None = None, lowdim_dim: int = PPE_LOWDIM_DIM, lstm_hidden: int = 64,
                 lstm_layers: int = 2, fc_hidden: int = 32, dropout: float = 0.1):
        super().__init__()
        self.encoder = MaskEncoder(**(encoder or {})).freeze()
        self.config = {"encoder": dict(self.encoder.config), "lowdim_dim": int(lowdim_dim),
                       "lstm_hidden": int(lstm_hidden), "lstm_layers": int(lstm_layers),
                       "fc_hidden": int(fc_hidden), "dropout": float(dropout)}
        self.step_input_dim = 2 * self.encoder.feature_dim + lowdim_dim
        self.lstm = nn.LSTM(self.step_input_dim, lstm_hidden, num_layers=lstm_layers, batch_first=True)
        self.fc = nn.Sequential(nn.Linear(lstm_hidden, fc_hidden), nn.ReLU(inplace=True))
        self.dropout = nn.Dropout(dropout)
        self.output = nn.Linear(fc_hidden, 2)

    @torch.no_grad()
    def make_step_input(self, crops: torch.Tensor, lowdim: torch.Tensor) -> torch.Tensor:
        """(B, 2, S, S) crops + (B, lowdim_dim) normalised features -> (B, step_input_dim).

        No gradient: the encoder is frozen, which also lets training precompute these once.
        """
        if lowdim.ndim != 2 or lowdim.shape[1] != self.config["lowdim_dim"]:
            raise ValueError(f"PPE lowdim: shape {tuple(lowdim.shape)}, expected (B, {self.config['lowdim_dim']})")
        return torch.cat([encode_pair(self.encoder, crops), lowdim], dim=1)

    def _head(self, hidden: torch.Tensor) -> torch.Tensor:
        return self.output(self.dropout(self.fc(hidden)))

    def forward(self, step_inputs: torch.Tensor, state: LSTMState | None = None) -> torch.Tensor:
        """(B, L, D) step inputs -> (B, L, 2) normalised PCOM after each step."""
        if step_inputs.ndim != 3 or step_inputs.shape[2] != self.step_input_dim:
            raise ValueError(f"PPE step_inputs: shape {tuple(step_inputs.shape)}, expected (B, L, {self.step_input_dim})")
        hidden, _ = self.lstm(step_inputs, state)
        return self._head(hidden)

    def init_state(self, batch_size: int = 1) -> LSTMState:
        """Zero LSTM state for a new episode."""
        shape = (self.config["lstm_layers"], batch_size, self.config["lstm_hidden"])
        weight = self.output.weight
        return torch.zeros(shape, dtype=weight.dtype, device=weight.device), torch.zeros(shape, dtype=weight.dtype, device=weight.device)

    def step(self, step_input: torch.Tensor, state: LSTMState) -> tuple[torch.Tensor, LSTMState]:
        """One push: (B, D) step input and state -> ((B, 2) normalised PCOM, new state)."""
        if step_input.ndim != 2 or step_input.shape[1] != self.step_input_dim:
            raise ValueError(f"PPE step_input: shape {tuple(step_input.shape)}, expected (B, {self.step_input_dim})")
        hidden, state = self.lstm(step_input.unsqueeze(1), state)
        return self._head(hidden[:, 0]), state


def ppe_loss_weights(lengths: torch.Tensor, max_len: int) -> torch.Tensor:
    """alpha_t = t / sum_{t'=1..T} t' over each sequence's T valid steps, 0 on padding. -> (B, L).

    Later steps weigh more: after more interactions the estimate should be better (Eq. 6).
    """
    lengths = torch.as_tensor(lengths)
    if torch.any(lengths < 1) or torch.any(lengths > max_len):
        raise ValueError(f"ppe_loss_weights: lengths must be in 1..{max_len}, got {lengths.tolist()}")
    t = torch.arange(1, max_len + 1, dtype=torch.float32).unsqueeze(0)          # (1, L)
    valid = t <= lengths.unsqueeze(1)
    totals = (lengths * (lengths + 1) / 2).to(torch.float32).unsqueeze(1)      # sum of 1..T
    return torch.where(valid, t / totals, torch.zeros(()))


def ppe_weighted_mse(pred: torch.Tensor, target: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Paper Eq. 6 per sequence, (1/T) sum_t alpha_t * mean_xy (pred - target)^2, averaged over the batch.

    pred, target (B, L, 2); lengths (B,). Padded steps carry zero weight.
    """
    weights = ppe_loss_weights(lengths, pred.shape[1]).to(pred.dtype)
    per_step = ((pred - target) ** 2).mean(-1)
    per_sequence = (weights * per_step).sum(1) / lengths.to(pred.dtype)
    return per_sequence.mean()
