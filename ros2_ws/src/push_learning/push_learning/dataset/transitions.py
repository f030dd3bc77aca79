"""Turn recorded sequences into per-push model samples (CAP, FDE and PPE all read these).

Conventions (shared/notes/learning-choices.md):

* Positions are relative to the current VCOM, in table axes (metres), so the models see
  the same numbers wherever the object is on the table. `vcom` is also kept absolute
  because the paper's FDE takes it as an input.
* Crops: both masks of a pair (t and t + 1) are cut from the SAME window centred at
  VCOM_t, so the displacement between them is visible to the encoder. `MaskPairCrop`
  is the one crop function (training, planner and PPE node): `make_crop_fn(metadata)`
  builds it for a dataset, `crop_fn_for_camera(camera, checkpoint_crop_config)` at run
  time; a checkpoint records its `config` in dataset_info['crop'].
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
footprint       (N,3)      second moments Sxx, Syy, Sxy of mask t about its centroid
                           (m^2, `mask_second_moments`); (N, 0) unless asked for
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
from typing import Callable, Iterable, Mapping

import numpy as np

from push_perception.camera import CameraModel
from push_perception.features import mask_second_moments
from push_perception.geometry import wrap_angle
from push_learning.dataset.format import CAMERA_KEYS, DatasetArrays, Sequence
# The crop is the runtime's (push_planner.model_crops); training cuts the same one.
from push_planner.model_crops import (CROP_CONFIG_KEYS, CROP_SCALE, CROP_SIZE, CROP_WIDTH_M,  # noqa: F401
                                      MaskPairCrop, crop_fn_for_camera)

# (mask_t, mask_t1, centre_xy) -> (2, S, S) float32 in [0, 1]; `MaskPairCrop` is the one in use.
CropFn = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

TRANSITION_FIELDS = ("crops", "action_rel", "contact_rel", "normal", "vcom", "dvcom", "area", "footprint",
                     "pcom_rel_t", "pcom_rel_t1", "delta_pose", "in_contact", "sequence", "step")


def rotate(yaw: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Rotate 2D vectors (..., 2) counter-clockwise by yaw (...,) radians."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def camera_from_metadata(camera: Mapping) -> CameraModel:
    """The pinhole camera a dataset's masks were seen with, from its `metadata['camera']`.

    That dict is {K (3x3 list, pixels), width, height, position, quaternion_xyzw} (the
    camera's optical-frame pose in `table`), as the collector writes it and
    `dataset.format` checks it; a ROS consumer builds the same `CameraModel` from
    CameraInfo + /camera/pose instead.
    """
    if not isinstance(camera, Mapping):
        raise ValueError(f"camera: expected a dict, got {type(camera).__name__}")
    missing = [key for key in CAMERA_KEYS if key not in camera]
    if missing:
        raise ValueError(f"camera: missing {missing}; expected the pinhole camera dict "
                         f"{{{', '.join(CAMERA_KEYS)}}} (got keys {sorted(camera)})")
    return CameraModel(np.asarray(camera["K"], dtype=float), camera["width"], camera["height"],
                       np.asarray(camera["position"], dtype=float), np.asarray(camera["quaternion_xyzw"], dtype=float))


def mask_plane(metadata: Mapping) -> tuple[CameraModel, float]:
    """(camera, plane_z) a dataset's masks were seen on: its camera, and plane z = the
    objects' top face (`metadata['simulator']['object_thickness']`), since the masks are
    of that face."""
    try:
        camera, plane_z = metadata["camera"], metadata["simulator"]["object_thickness"]
    except (KeyError, TypeError) as error:
        raise ValueError(f"metadata: needs 'camera' and 'simulator.object_thickness' to place its masks; "
                         f"missing {error}") from None
    return camera_from_metadata(camera), float(plane_z)


def make_crop_fn(metadata: Mapping, width_m: float = CROP_WIDTH_M, size: int = CROP_SIZE) -> MaskPairCrop:
    """The training crop of a dataset, on its masks' plane (`mask_plane`)."""
    camera, plane_z = mask_plane(metadata)
    return crop_fn_for_camera(camera, {"width_m": width_m, "size": size, "plane_z": plane_z})


def pcom_relative_to_vcom(gt_pose: np.ndarray, pcom_offset: np.ndarray, vcom: np.ndarray) -> np.ndarray:
    """PCOM relative to VCOM in table axes: R(yaw) pcom_offset + gt_xy - vcom. Shapes (...,3),(2,),(...,2)."""
    return rotate(gt_pose[..., 2], np.broadcast_to(pcom_offset, vcom.shape)) + gt_pose[..., :2] - vcom


def sequence_transitions(sequence: Sequence, crop_fn: CropFn | None, sequence_index: int = 0,
                         footprint_plane: tuple[CameraModel, float] | None = None) -> dict[str, np.ndarray]:
    """The T samples of one sequence, as a dict of the `TRANSITION_FIELDS` arrays (no
    crops if crop_fn is None; footprints only with `footprint_plane`, the (camera,
    plane_z) of `mask_plane`)."""
    vcom, gt_pose = sequence.vcom, sequence.gt_pose
    vcom_t, vcom_t1 = vcom[:-1], vcom[1:]
    crops = []
    for t in range(sequence.num_pushes if crop_fn is not None else 0):
        crop = np.asarray(crop_fn(sequence.mask[t], sequence.mask[t + 1], vcom_t[t]), dtype=np.float32)
        if crop.ndim != 3 or crop.shape[0] != 2 or crop.shape[1] != crop.shape[2]:
            raise ValueError(f"crop_fn: returned shape {crop.shape}, expected (2, S, S)")
        crops.append(np.clip(np.rint(crop * CROP_SCALE), 0, CROP_SCALE).astype(np.uint8))
    pcom_rel = pcom_relative_to_vcom(gt_pose, np.asarray(sequence.pcom_offset), vcom)
    delta_pose = gt_pose[1:] - gt_pose[:-1]
    delta_pose[:, 2] = wrap_angle(delta_pose[:, 2])
    count = sequence.num_pushes
    return {
        # No crop_fn: models that see no masks (FDE) get an empty (T, 0, 0, 0) array.
        "crops": np.stack(crops) if crops else np.zeros((count, 0, 0, 0), np.uint8),
        "action_rel": sequence.action - np.concatenate([vcom_t, vcom_t], axis=1),
        "contact_rel": sequence.contact_point - vcom_t,
        "normal": sequence.normal,
        "vcom": vcom_t,
        "dvcom": vcom_t1 - vcom_t,
        "area": sequence.area[:-1],
        "footprint": (np.array([mask_second_moments(mask, *footprint_plane) for mask in sequence.mask[:-1]])
                      if footprint_plane is not None else np.zeros((count, 0))),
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
    footprint: np.ndarray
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
                      sequence_indices: Iterable[int] | None = None,
                      footprint_plane: tuple[CameraModel, float] | None = None) -> TransitionSet:
    """Samples of every push of the chosen sequences (default: all).

    `data` is a `DatasetArrays` (from `DatasetReader.load_all()`, then `sequence_indices`
    picks the train or validation sequences) or any iterable of `Sequence`.
    `footprint_plane`: (camera, plane_z) of the masks (`mask_plane(metadata)`) to fill
    `footprint` (an FDE with footprint inputs needs it; about 40 us a push).
    """
    if isinstance(data, DatasetArrays):
        indices = range(len(data)) if sequence_indices is None else sequence_indices
        pairs = ((int(i), data.sequence(int(i))) for i in indices)
    else:
        if sequence_indices is not None:
            raise ValueError("sequence_indices: only valid when data is a DatasetArrays")
        pairs = enumerate(data)
    parts = [sequence_transitions(sequence, crop_fn, index, footprint_plane) for index, sequence in pairs]
    if not parts:
        raise ValueError("build_transitions: no sequences selected")
    return TransitionSet(**{name: np.concatenate([p[name] for p in parts]) for name in TRANSITION_FIELDS})
