"""Model input/target tensors from transitions (training, metrics) or raw values (planner, PPE node).

The one place that knows which fields each model reads, in which order and with which
normalisation statistics, so training, evaluation and online use cannot drift apart.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np
import torch

from push_planner.model_crops import CROP_SCALE
from push_planner.models.fde import FDE_INPUT_FIELDS, FOOTPRINT_FIELD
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


def fde_inputs(normalizer: Normalizer, fields=FDE_INPUT_FIELDS, **values) -> torch.Tensor:
    """Normalised FDE input (N, sum of widths) from raw fields named as in `fields`
    (the paper's FDE_INPUT_FIELDS unless told; a model's own are `model.input_fields`).

    The planner calls this with N candidate actions for one object state (broadcast the
    state fields to N rows first).
    """
    return assemble(normalizer, fields, values)


# The 2-D vector fields a push-frame FDE sees turned into the push's frame (besides the
# action's two points and the footprint's tensor, turned in `to_push_frame`). VCOM
# (where the object is on the table) and the area are not directions and stay as they are.
_FRAME_VECTORS = ("contact_rel", "normal", "pcom_rel")


def push_frame_rotation(action_rel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) (N,) of each push's direction in `table` (a zero-length push: +x)."""
    action_rel = np.asarray(action_rel, dtype=np.float64)
    travel = action_rel[:, 2:4] - action_rel[:, 0:2]
    angle = np.arctan2(travel[:, 1], travel[:, 0])
    return np.cos(angle), np.sin(angle)


def _rotate(vectors, cos, sin, sign: float):
    """(N, 2) vectors turned by sign * the push angle."""
    vectors = np.asarray(vectors, dtype=np.float64)
    x, y = vectors[:, 0], vectors[:, 1]
    return np.column_stack([cos * x - sign * sin * y, sign * sin * x + cos * y])


def to_push_frame(values: Mapping[str, np.ndarray]) -> dict:
    """FDE fields (and a `delta_pose` target, if present) from `table` axes into each
    push's frame (x along the push); the other fields unchanged."""
    cos, sin = push_frame_rotation(values["action_rel"])
    out = dict(values)
    action = np.asarray(values["action_rel"], dtype=np.float64)
    out["action_rel"] = np.hstack([_rotate(action[:, 0:2], cos, sin, -1.0), _rotate(action[:, 2:4], cos, sin, -1.0)])
    for name in _FRAME_VECTORS:
        out[name] = _rotate(np.broadcast_to(values[name], (len(cos), 2)), cos, sin, -1.0)
    if "footprint" in values:
        # S' = R(-a) S R(-a)^T for S = [[Sxx, Sxy], [Sxy, Syy]].
        sxx, syy, sxy = np.broadcast_to(np.asarray(values["footprint"], dtype=np.float64), (len(cos), 3)).T
        out["footprint"] = np.column_stack([cos * cos * sxx + 2 * cos * sin * sxy + sin * sin * syy,
                                            sin * sin * sxx - 2 * cos * sin * sxy + cos * cos * syy,
                                            (cos * cos - sin * sin) * sxy + cos * sin * (syy - sxx)])
    if "delta_pose" in values:
        delta = np.asarray(values["delta_pose"], dtype=np.float64)
        out["delta_pose"] = np.column_stack([_rotate(delta[:, :2], cos, sin, -1.0), delta[:, 2]])
    return out


def in_model_frame(model, values: Mapping[str, np.ndarray]) -> Mapping[str, np.ndarray]:
    """`values` as `model` (an FDE) reads them: its frame, `table` for the paper's."""
    return to_push_frame(values) if model.frame == "push" else values


def fde_values(transitions, rows=slice(None), pcom_source: str = "pcom", footprint: bool = False) -> dict:
    """Raw FDE fields (`table` axes) and the `delta_pose` target of `transitions[rows]`.

    pcom_source "vcom" sets PCOM relative to VCOM to zero, i.e. PCOM assumed at VCOM
    (the paper's Fig. 10 comparison and Test Model 2).
    """
    if pcom_source not in PCOM_SOURCES:
        raise ValueError(f"pcom_source: {pcom_source!r}, allowed {PCOM_SOURCES}")
    pcom = transitions.pcom_rel_t[rows]
    values = {"action_rel": transitions.action_rel[rows], "contact_rel": transitions.contact_rel[rows],
              "normal": transitions.normal[rows], "vcom": transitions.vcom[rows],
              "pcom_rel": pcom if pcom_source == "pcom" else np.zeros_like(pcom), "area": transitions.area[rows],
              "delta_pose": transitions.delta_pose[rows]}
    if footprint:
        if transitions.footprint.ndim != 2 or transitions.footprint.shape[1] != FOOTPRINT_FIELD[1]:
            raise ValueError("an FDE with footprint inputs: these transitions hold no footprints (build them "
                             "with build_transitions(..., footprint_plane=mask_plane(metadata)))")
        values["footprint"] = transitions.footprint[rows]
    return values


def fit_fde_normalizer(transitions, model) -> Normalizer:
    """An FDE's statistics over (training) transitions, in the model's frame. PCOM's are
    of the true PCOM, as `fit_normalizer` fits them for every model."""
    values = in_model_frame(model, fde_values(transitions, footprint=FOOTPRINT_FIELD in model.input_fields))
    return Normalizer.fit({name: values[name] for name, _ in model.input_fields + (("delta_pose", 3),)})


def fde_batch(transitions, normalizer: Normalizer, rows=slice(None), pcom_source: str = "pcom", model=None):
    """(x (N, inputs), target (N, 3)), normalised, for `model` (default: the paper's FDE,
    13 inputs in `table` axes); the target in the model's frame."""
    fields = FDE_INPUT_FIELDS if model is None else model.input_fields
    values = fde_values(transitions, rows, pcom_source, footprint=FOOTPRINT_FIELD in fields)
    if model is not None:
        values = in_model_frame(model, values)
    return (fde_inputs(normalizer, fields, **{name: values[name] for name, _ in fields}),
            normalizer.normalize("delta_pose", as_tensor(values["delta_pose"])))


@torch.no_grad()
def fde_predict(model, normalizer: Normalizer, **values) -> np.ndarray:
    """(N, 3) float64 predicted pose change (dx, dy in `table` axes, dyaw) of an FDE from
    its raw input fields in `table` axes: the one way every caller (planner, metrics,
    diagnosis) runs a trained FDE, whatever its frame and inputs."""
    fields = model.input_fields
    inputs = in_model_frame(model, {name: values[name] for name, _ in fields})
    predicted = normalizer.denormalize("delta_pose", model(fde_inputs(normalizer, fields, **inputs))).double().numpy()
    if model.frame == "push":
        cos, sin = push_frame_rotation(values["action_rel"])
        predicted = np.column_stack([_rotate(predicted[:, :2], cos, sin, 1.0), predicted[:, 2]])
    return predicted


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
