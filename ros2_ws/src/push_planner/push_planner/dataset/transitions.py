"""Turn recorded sequences into per-push model samples (CAP, FDE and PPE all read these).

Conventions (shared/notes/learning-choices.md):

* Positions are relative to the current VCOM, in table axes (metres), so the models see
  the same numbers wherever the object is on the table. `vcom` is also kept absolute
  because the paper's FDE takes it as an input.
* Crops: both masks of a pair (t and t + 1) are cut from the SAME window centred at
  VCOM_t, so the displacement between them is visible to the encoder.
* PCOM targets use ground truth: `pcom_rel = R(gt_yaw) @ pcom_offset + gt_xy - vcom`.

Fields of a `TransitionSet` (N = number of pushes, one row per push t of a sequence):

=============== ========== ======================================================
crops           (N,2,S,S)  uint8, masks t and t+1 around VCOM_t, 255 = object
                           (uint8 keeps 300k samples in ~2.5 GB; `crops_as_float`)
action_rel      (N,4)      action - [vcom_t, vcom_t]
contact_rel     (N,2)      contact_point - vcom_t
normal          (N,2)      surface normal at the contact (unit)
vcom            (N,2)      VCOM_t, absolute (table)
dvcom           (N,2)      vcom_{t+1} - vcom_t
area            (N,)       mask area at t (m^2)
pcom_rel_t      (N,2)      PCOM at t relative to vcom_t (table axes)
pcom_rel_t1     (N,2)      PCOM at t+1 relative to vcom_{t+1} (table axes)
delta_pose      (N,3)      ground-truth pose change dx, dy, wrapped dyaw
in_contact      (N,)       bool, the pusher touched the object
sequence        (N,)       index of the sequence in the dataset
step            (N,)       t, 0-based index of the push in its sequence
=============== ========== ======================================================
"""
from __future__ import annotations

import dataclasses
import functools
from typing import Callable, Iterable, Mapping

import numpy as np

from push_planner.dataset.format import DatasetArrays, Sequence

CROP_SIZE = 64
CROP_SCALE = 255.0  # stored crop value of a pixel fully covered by the object

CropFn = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

TRANSITION_FIELDS = ("crops", "action_rel", "contact_rel", "normal", "vcom", "dvcom", "area",
                     "pcom_rel_t", "pcom_rel_t1", "delta_pose", "in_contact", "sequence", "step")


def wrap_angle(angle):
    """Wrap radians to [-pi, pi) (numpy, elementwise)."""
    return np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi


def rotate(yaw: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate 2D vectors (..., 2) counter-clockwise by yaw (...,) radians."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def simple_crop(mask_t: np.ndarray, mask_t1: np.ndarray, centre_xy, *, metres_per_pixel: float,
                origin_xy, size: int = CROP_SIZE) -> np.ndarray:
    """Test/default crop: a `size` x `size` window of both full-image masks at native resolution.

    This is the stand-in until perception's crop function is wired in; it assumes a
    straight-down camera with a constant scale (metadata `camera`): pixel (row, col) has
    its centre at table x = origin_x + col * mpp, y = origin_y - row * mpp (rows run
    along -y, contracts.md). The window is centred on the pixel nearest `centre_xy`,
    which lands at index (size // 2, size // 2); outside the image is zero.
    Returns (2, size, size) float32 in {0, 1}.
    """
    if mask_t.shape != mask_t1.shape or mask_t.ndim != 2:
        raise ValueError(f"simple_crop: masks must be 2D and of one shape, got {mask_t.shape} and {mask_t1.shape}")
    col = int(round((float(centre_xy[0]) - origin_xy[0]) / metres_per_pixel))
    row = int(round((origin_xy[1] - float(centre_xy[1])) / metres_per_pixel))
    top, left = row - size // 2, col - size // 2
    out = np.zeros((2, size, size), dtype=np.float32)
    height, width = mask_t.shape
    r0, r1 = max(top, 0), min(top + size, height)
    c0, c1 = max(left, 0), min(left + size, width)
    if r0 < r1 and c0 < c1:
        out[0, r0 - top:r1 - top, c0 - left:c1 - left] = mask_t[r0:r1, c0:c1]
        out[1, r0 - top:r1 - top, c0 - left:c1 - left] = mask_t1[r0:r1, c0:c1]
    return out


def make_simple_crop_fn(metadata: Mapping, size: int = CROP_SIZE) -> CropFn:
    """`simple_crop` bound to a dataset's camera metadata, as a `crop_fn`."""
    camera = metadata["camera"]
    return functools.partial(simple_crop, metres_per_pixel=float(camera["metres_per_pixel"]),
                             origin_xy=tuple(float(v) for v in camera["origin_xy"]), size=size)


def pcom_relative_to_vcom(gt_pose: np.ndarray, pcom_offset: np.ndarray, vcom: np.ndarray) -> np.ndarray:
    """PCOM relative to VCOM in table axes: R(yaw) pcom_offset + gt_xy - vcom. Shapes (...,3),(2,),(...,2)."""
    return rotate(gt_pose[..., 2], np.broadcast_to(pcom_offset, vcom.shape)) + gt_pose[..., :2] - vcom


def sequence_transitions(sequence: Sequence, crop_fn: CropFn, sequence_index: int = 0) -> dict[str, np.ndarray]:
    """The T samples of one sequence, as a dict of the `TRANSITION_FIELDS` arrays."""
    vcom, gt_pose = sequence.vcom, sequence.gt_pose
    vcom_t, vcom_t1 = vcom[:-1], vcom[1:]
    crops = []
    for t in range(sequence.num_pushes):
        crop = np.asarray(crop_fn(sequence.mask[t], sequence.mask[t + 1], vcom_t[t]), dtype=np.float32)
        if crop.ndim != 3 or crop.shape[0] != 2 or crop.shape[1] != crop.shape[2]:
            raise ValueError(f"crop_fn: returned shape {crop.shape}, expected (2, S, S)")
        crops.append(np.clip(np.rint(crop * CROP_SCALE), 0, CROP_SCALE).astype(np.uint8))
    pcom_rel = pcom_relative_to_vcom(gt_pose, np.asarray(sequence.pcom_offset), vcom)
    delta_pose = gt_pose[1:] - gt_pose[:-1]
    delta_pose[:, 2] = wrap_angle(delta_pose[:, 2])
    count = sequence.num_pushes
    return {
        "crops": np.stack(crops),
        "action_rel": sequence.action - np.concatenate([vcom_t, vcom_t], axis=1),
        "contact_rel": sequence.contact_point - vcom_t,
        "normal": sequence.normal,
        "vcom": vcom_t,
        "dvcom": vcom_t1 - vcom_t,
        "area": sequence.area[:-1],
        "pcom_rel_t": pcom_rel[:-1],
        "pcom_rel_t1": pcom_rel[1:],
        "delta_pose": delta_pose,
        "in_contact": sequence.in_contact,
        "sequence": np.full(count, sequence_index, dtype=np.int64),
        "step": np.arange(count, dtype=np.int64),
    }


@dataclasses.dataclass
class TransitionSet:
    """Per-push samples as parallel arrays (see the module docstring for the fields)."""

    crops: np.ndarray
    action_rel: np.ndarray
    contact_rel: np.ndarray
    normal: np.ndarray
    vcom: np.ndarray
    dvcom: np.ndarray
    area: np.ndarray
    pcom_rel_t: np.ndarray
    pcom_rel_t1: np.ndarray
    delta_pose: np.ndarray
    in_contact: np.ndarray
    sequence: np.ndarray
    step: np.ndarray

    def __len__(self) -> int:
        return len(self.step)

    def subset(self, rows) -> "TransitionSet":
        return TransitionSet(**{name: getattr(self, name)[rows] for name in TRANSITION_FIELDS})

    def crops_as_float(self, rows=slice(None)) -> np.ndarray:
        """Crops of `rows` as float32 in [0, 1], as `crop_fn` returned them."""
        return self.crops[rows].astype(np.float32) / CROP_SCALE

    def sequence_rows(self) -> list[np.ndarray]:
        """Row indices of each sequence, in step order (for PPE's sequence batches)."""
        order = np.lexsort((self.step, self.sequence))
        boundaries = np.flatnonzero(np.diff(self.sequence[order])) + 1
        return np.split(order, boundaries)


def build_transitions(data: DatasetArrays | Iterable[Sequence], crop_fn: CropFn,
                      sequence_indices: Iterable[int] | None = None) -> TransitionSet:
    """Samples of every push of the chosen sequences (default: all).

    `data` is a `DatasetArrays` (from `DatasetReader.load_all()`, then `sequence_indices`
    picks the train or validation sequences) or any iterable of `Sequence`.
    """
    if isinstance(data, DatasetArrays):
        indices = range(len(data)) if sequence_indices is None else sequence_indices
        pairs = ((int(i), data.sequence(int(i))) for i in indices)
    else:
        if sequence_indices is not None:
            raise ValueError("sequence_indices: only valid when data is a DatasetArrays")
        pairs = enumerate(data)
    parts = [sequence_transitions(sequence, crop_fn, index) for index, sequence in pairs]
    if not parts:
        raise ValueError("build_transitions: no sequences selected")
    return TransitionSet(**{name: np.concatenate([p[name] for p in parts]) for name in TRANSITION_FIELDS})
