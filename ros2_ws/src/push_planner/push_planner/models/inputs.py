"""Model input/target tensors from transitions (training, metrics) or raw values (planner, PPE node).

The one place that knows which fields each model reads, in which order and with which
normalisation statistics, so training, evaluation and online use cannot drift apart.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np
import torch

from push_planner.model_crops import CROP_SCALE
from push_planner.models.fde import FDE_INPUT_FIELDS
from push_planner.models.normalization import Normalizer
from push_planner.models.ppe import PPE_LOWDIM_FIELDS, PhysicalPropertyEstimator

# `transitions` below: a push_learning.dataset.transitions.TransitionSet (anything with
# its named arrays). Not imported, not even for type checking: the runtime package names
# nothing of the learning side.

# Normaliser names -> TransitionSet field used to fit them. "pcom_rel" is fitted on the
# PCOM at t (its distribution at t + 1 is the same), and shared by CAP, FDE and PPE.
FIT_SOURCES = {"action_rel": "action_rel", "contact_rel": "contact_rel", "normal": "normal", "vcom": "vcom",
               "dvcom": "dvcom", "area": "area", "pcom_rel": "pcom_rel_t", "delta_pose": "delta_pose"}
CAP_FIELDS = ("action_rel", "pcom_rel")
FDE_FIELDS = tuple(name for name, _ in FDE_INPUT_FIELDS) + ("delta_pose",)
PPE_FIELDS = tuple(name for name, _ in PPE_LOWDIM_FIELDS) + ("pcom_rel",)
PCOM_SOURCES = ("pcom", "vcom")


def fit_normalizer(transitions, names) -> Normalizer:
    """Statistics of the named features over (training) transitions."""
    unknown = sorted(set(names) - set(FIT_SOURCES))
    if unknown:
        raise ValueError(f"fit_normalizer: unknown features {unknown}; known {sorted(FIT_SOURCES)}")
    return Normalizer.fit({name: getattr(transitions, FIT_SOURCES[name]) for name in names})


def as_tensor(values) -> torch.Tensor:
    return torch.as_tensor(np.asarray(values), dtype=torch.float32)


def crops_tensor(crops: np.ndarray) -> torch.Tensor:
    """uint8 crops (as stored in a TransitionSet) -> float32 in [0, 1]; float crops pass through.

    Training keeps crops uint8 in memory (4x smaller) and converts each batch here.
    """
    tensor = crops if isinstance(crops, torch.Tensor) else torch.as_tensor(np.asarray(crops))
    return tensor.float() / CROP_SCALE if tensor.dtype == torch.uint8 else tensor.float()


def assemble(normalizer: Normalizer, fields, values: Mapping[str, np.ndarray]) -> torch.Tensor:
    """Concatenate normalised features in `fields` order ((name, width) pairs) -> (N, sum widths).

    The raw columns are joined first and normalised in one pass with the features' joined
    statistics: the same float32 numbers as normalising each feature on its own, in one
    conversion instead of one per feature (the planner does this every decision)."""
    names = tuple(name for name, _ in fields)
    arrays = []
    for name, width in fields:
        array = np.asarray(values[name])
        array = array.reshape(len(array), -1) if array.ndim == 1 else array
        if array.ndim != 2 or array.shape[1] != width:
            raise ValueError(f"feature {name!r}: shape {array.shape}, expected (N, {width})")
        arrays.append(array)
    mean, std = normalizer.joined(names)
    if mean.shape[0] != sum(width for _, width in fields):
        widths = {name: normalizer.stats[name][0].shape[0] for name in names}
        raise ValueError(f"normaliser widths {widths} do not match the fields {dict(fields)}")
    return (as_tensor(np.concatenate(arrays, axis=1)) - mean) / std


# ---------------------------------------------------------------- CAP


def cap_batch(transitions, normalizer: Normalizer, rows=slice(None)):
    """(crops (N,2,S,S) uint8, pcom (N,2), action (N,4)), normalised, for the CAP NLL.

    Crops stay uint8 (pass a batch through `crops_tensor` before the model).
    """
    return (torch.as_tensor(transitions.crops[rows]),
            normalizer.normalize("pcom_rel", as_tensor(transitions.pcom_rel_t[rows])),
            normalizer.normalize("action_rel", as_tensor(transitions.action_rel[rows])))


# ---------------------------------------------------------------- FDE


def fde_inputs(normalizer: Normalizer, **values) -> torch.Tensor:
    """Normalised FDE input (N, 13) from raw fields named as in FDE_INPUT_FIELDS.

    The planner calls this with N candidate actions for one object state (broadcast the
    state fields to N rows first).
    """
    return assemble(normalizer, FDE_INPUT_FIELDS, values)


def fde_batch(transitions, normalizer: Normalizer, rows=slice(None), pcom_source: str = "pcom"):
    """(x (N,13), target (N,3)), normalised.

    pcom_source "vcom" sets PCOM relative to VCOM to zero, i.e. PCOM assumed at VCOM
    (the paper's Fig. 10 comparison and Test Model 2).
    """
    if pcom_source not in PCOM_SOURCES:
        raise ValueError(f"pcom_source: {pcom_source!r}, allowed {PCOM_SOURCES}")
    pcom = transitions.pcom_rel_t[rows]
    values = {"action_rel": transitions.action_rel[rows], "contact_rel": transitions.contact_rel[rows],
              "normal": transitions.normal[rows], "vcom": transitions.vcom[rows],
              "pcom_rel": pcom if pcom_source == "pcom" else np.zeros_like(pcom), "area": transitions.area[rows]}
    return fde_inputs(normalizer, **values), normalizer.normalize("delta_pose", as_tensor(transitions.delta_pose[rows]))


# ---------------------------------------------------------------- PPE


def ppe_lowdim(normalizer: Normalizer, **values) -> torch.Tensor:
    """Normalised PPE low-dim step features (N, 10) from raw fields named as in PPE_LOWDIM_FIELDS."""
    return assemble(normalizer, PPE_LOWDIM_FIELDS, values)


@torch.no_grad()
def ppe_sequences(transitions, normalizer: Normalizer, model: PhysicalPropertyEstimator,
                  max_len: int | None = None, chunk: int = 512):
    """Padded sequence tensors for PPE: (step_inputs (B,L,D), targets (B,L,2), lengths (B,)).

    The frozen encoder runs once here over every push (in chunks of `chunk` rows), so
    training epochs only run the LSTM and its head.
    """
    model.eval()
    lowdim = ppe_lowdim(normalizer, dvcom=transitions.dvcom, contact_rel=transitions.contact_rel,
                        normal=transitions.normal, action_rel=transitions.action_rel)
    step_inputs = torch.cat([model.make_step_input(crops_tensor(transitions.crops[i:i + chunk]), lowdim[i:i + chunk])
                             for i in range(0, len(transitions), chunk)])
    targets = normalizer.normalize("pcom_rel", as_tensor(transitions.pcom_rel_t1))
    groups = transitions.sequence_rows()
    lengths = torch.tensor([len(rows) for rows in groups], dtype=torch.int64)
    max_len = int(lengths.max()) if max_len is None else max_len
    padded_inputs = torch.zeros(len(groups), max_len, step_inputs.shape[1])
    padded_targets = torch.zeros(len(groups), max_len, 2)
    for i, rows in enumerate(groups):
        rows = torch.as_tensor(rows)
        padded_inputs[i, :len(rows)] = step_inputs[rows]
        padded_targets[i, :len(rows)] = targets[rows]
    return padded_inputs, padded_targets, lengths
