"""THE crop of the models' mask inputs (CAP, PPE), at run time and in training.

Both masks of a pair (t and t + 1) are cut from the SAME window centred at VCOM_t, so the
displacement between them is visible to the encoder. A checkpoint records the crop's
`config` in dataset_info['crop']; `crop_fn_for_camera(camera, that)` rebuilds it on the
run-time camera (CameraInfo + /camera/pose). The training side (dataset.transitions)
imports it from here: the runtime needs no dataset code.
"""
from __future__ import annotations

import dataclasses
from typing import Mapping

import numpy as np

from push_perception.camera import DEFAULT_PLANE_Z, CameraModel
from push_perception.crops import object_centred_crop

CROP_WIDTH_M = 0.2  # m of table across a crop: the largest training object plus a push
CROP_SIZE = 64      # px across a crop
CROP_SCALE = 255.0  # stored crop value of a pixel fully covered by the object

CROP_CONFIG_KEYS = ("width_m", "size", "plane_z")


@dataclasses.dataclass(frozen=True, eq=False)
class MaskPairCrop:
    """THE crop function: training, the planner and the PPE node all cut crops with it.

    Called as `crop(mask_t, mask_t1, centre_xy)` with two full (H, W) camera masks and a
    table point (VCOM_t); returns (2, size, size) float32 in [0, 1]: both masks resampled
    into one axis-aligned `width_m`-metre window of plane z = `plane_z` (the objects' top
    face, where the masks and VCOM live) centred there, by
    `push_perception.crops.object_centred_crop`. Sharing the window keeps the
    displacement between the masks visible to the encoder.

    `config` (width_m, size, plane_z) is what a checkpoint records, so that
    `crop_fn_for_camera(run_time_camera, config)` rebuilds the same crop at run time;
    the camera itself is not stored because at run time it comes from CameraInfo.
    """

    camera: CameraModel
    width_m: float = CROP_WIDTH_M
    size: int = CROP_SIZE
    plane_z: float = DEFAULT_PLANE_Z

    def __post_init__(self):
        if not isinstance(self.camera, CameraModel):
            raise TypeError(f"camera: expected a push_perception.camera.CameraModel, got {type(self.camera).__name__}")
        for name in ("width_m", "plane_z"):
            if not np.isfinite(float(getattr(self, name))):
                raise ValueError(f"{name}: must be a finite number of metres, got {getattr(self, name)!r}")
        if not float(self.width_m) > 0:
            raise ValueError(f"width_m: must be > 0 metres, got {self.width_m!r}")
        if int(self.size) != self.size or int(self.size) < 1:
            raise ValueError(f"size: must be a positive integer number of pixels, got {self.size!r}")
        # Plain Python numbers, so `config` goes into a weights_only checkpoint as is.
        object.__setattr__(self, "width_m", float(self.width_m))
        object.__setattr__(self, "size", int(self.size))
        object.__setattr__(self, "plane_z", float(self.plane_z))

    @property
    def config(self) -> dict:
        """{width_m, size, plane_z}: everything but the camera (see the class docstring)."""
        return {name: getattr(self, name) for name in CROP_CONFIG_KEYS}

    def __call__(self, mask_t: np.ndarray, mask_t1: np.ndarray, centre_xy) -> np.ndarray:
        return object_centred_crop([mask_t, mask_t1], self.camera, centre_xy, self.width_m, self.size,
                                   self.plane_z)


def crop_fn_for_camera(camera: CameraModel, crop_config: Mapping | None) -> MaskPairCrop:
    """The crop a model was trained with, on `camera`: `crop_config` is the `crop` entry
    of a checkpoint's dataset_info ({width_m, size, plane_z}, `MaskPairCrop.config`).

    Training (`make_crop_fn`) and run time (planner, PPE node: camera from CameraInfo +
    /camera/pose) both go through here, so there is one implementation of the crop.
    """
    if not isinstance(crop_config, Mapping):
        raise ValueError(f"crop_config: expected a dict with keys {list(CROP_CONFIG_KEYS)} (a checkpoint's "
                         f"dataset_info['crop']), got {crop_config!r}; was the checkpoint trained before crops "
                         "were recorded?")
    missing = [key for key in CROP_CONFIG_KEYS if key not in crop_config]
    if missing:
        raise ValueError(f"crop_config: missing {missing}; expected keys {list(CROP_CONFIG_KEYS)}, got {sorted(crop_config)}")
    return MaskPairCrop(camera, **{key: crop_config[key] for key in CROP_CONFIG_KEYS})
