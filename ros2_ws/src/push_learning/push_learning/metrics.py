"""Held-out evaluation of the learned models, in physical units.

* FDE: position error (mm, Euclidean) and orientation error (deg, absolute, wrapped) of
  the predicted pose change, with the true PCOM as input and with PCOM assumed at VCOM
  (pcom_rel = 0), the comparison of the paper's Fig. 10.
* PPE: PCOM error (mm) after each interaction (index 1 = after the first push).
* CAP: validation NLL, in normalised units (the training loss) and per metre^4 of action.
"""
from __future__ import annotations

import numpy as np
import torch

from push_perception.geometry import wrap_angle
from push_learning.dataset.transitions import TransitionSet
from push_planner.models.cap import CoarseActionPredictor
from push_planner.models.fde import ForwardDynamicsEstimator
from push_planner.models.inputs import cap_batch, crops_tensor, fde_predict, fde_values, ppe_sequences
from push_planner.models.normalization import Normalizer
from push_planner.models.ppe import PhysicalPropertyEstimator


def _summary(values: np.ndarray, prefix: str) -> dict:
    return {f"{prefix}_mean": float(np.mean(values)), f"{prefix}_median": float(np.median(values)),
            f"{prefix}_p90": float(np.percentile(values, 90))}


@torch.no_grad()
def fde_error_arrays(model: ForwardDynamicsEstimator, normalizer: Normalizer, transitions: TransitionSet,
                     pcom_source: str = "pcom") -> tuple[np.ndarray, np.ndarray]:
    """Per push: (position error in mm, orientation error in deg) of the predicted pose change."""
    model.eval()
    values = fde_values(transitions, pcom_source=pcom_source, footprint=model.config.get("footprint", False))
    predicted = fde_predict(model, normalizer, **values)
    truth = transitions.delta_pose
    position_mm = 1000.0 * np.linalg.norm(predicted[:, :2] - truth[:, :2], axis=1)
    orientation_deg = np.degrees(np.abs(wrap_angle(predicted[:, 2] - truth[:, 2])))
    return position_mm, orientation_deg


def fde_errors(model: ForwardDynamicsEstimator, normalizer: Normalizer, transitions: TransitionSet,
               pcom_source: str = "pcom") -> dict:
    """Pose-change prediction errors over `transitions`: position (mm) and orientation (deg)."""
    position_mm, orientation_deg = fde_error_arrays(model, normalizer, transitions, pcom_source)
    return {"pcom_source": pcom_source, "count": int(len(position_mm)),
            **_summary(position_mm, "position_mm"), **_summary(orientation_deg, "orientation_deg")}


def fde_pcom_vs_vcom(model: ForwardDynamicsEstimator, normalizer: Normalizer, transitions: TransitionSet) -> dict:
    """Fig. 10: FDE errors with PCOM as input and with PCOM replaced by VCOM."""
    return {source: fde_errors(model, normalizer, transitions, source) for source in ("pcom", "vcom")}


@torch.no_grad()
def ppe_error_by_step(model: PhysicalPropertyEstimator, normalizer: Normalizer, transitions: TransitionSet) -> dict:
    """Mean PCOM error (mm) after interaction 1, 2, ... over the sequences in `transitions`."""
    model.eval()
    inputs, targets, lengths = ppe_sequences(transitions, normalizer, model)
    predicted = normalizer.denormalize("pcom_rel", model(inputs))
    truth = normalizer.denormalize("pcom_rel", targets)
    error_mm = 1000.0 * torch.linalg.norm(predicted - truth, dim=-1).numpy()  # (B, L)
    valid = np.arange(inputs.shape[1])[None, :] < lengths.numpy()[:, None]
    counts = valid.sum(0)
    by_step = [float(error_mm[valid[:, t], t].mean()) if counts[t] else float("nan") for t in range(inputs.shape[1])]
    return {"pcom_mm_by_interaction": by_step, "count_by_interaction": counts.tolist(),
            "pcom_mm_mean": float(error_mm[valid].mean()), "pcom_mm_last": float(np.mean(
                error_mm[np.arange(len(lengths)), lengths.numpy() - 1]))}


@torch.no_grad()
def cap_nll(model: CoarseActionPredictor, normalizer: Normalizer, transitions: TransitionSet,
            batch_size: int = 256) -> dict:
    """Mean NLL of the recorded actions: normalised (the loss) and in metres (adds sum log std)."""
    model.eval()
    total = 0.0
    for start in range(0, len(transitions), batch_size):
        crops, pcom, action = cap_batch(transitions, normalizer, slice(start, start + batch_size))
        total += float(-model(crops_tensor(crops), pcom).log_prob(action).sum())
    nll = total / len(transitions)
    return {"nll_normalised": nll, "nll_metres": nll + float(torch.log(normalizer.scale("action_rel")).sum()),
            "count": int(len(transitions))}
