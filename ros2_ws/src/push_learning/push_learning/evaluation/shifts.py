"""Shifts of the sensing between the world and what perception believes, for the
robustness suite: a camera model that is off its true pose or focal length, image noise
and blur, masks eroded or dilated by a pixel or two, PCOM drawn farther out.

A physics shift is a change of the simulated world (push_sim's WorldConfig: friction,
mass, speed, height) and needs nothing here. A sensing shift leaves the world as it is
and changes what perception receives (`corrupt_image`) or the camera model it and the
planner use (`believed_camera`): the error a miscalibrated or noisy real camera makes.
Every random draw comes from the trial and the image's index in its episode, so a
shifted run is as reproducible as an unshifted one.
"""
from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from push_perception.camera import CameraModel
from push_perception.segmentation import offset_region, segment_object
from push_sim import scenes


@dataclasses.dataclass(frozen=True)
class SensingShift:
    """What differs between the world and perception's view of it (zero: nothing)."""

    camera_offset_mm: float = 0.0       # believed optical centre, shifted along the table's x
    camera_yaw_deg: float = 0.0         # believed camera, turned about the vertical
    focal_error: float = 0.0            # believed fx and fy = true x (1 + this)
    noise_std: float = 0.0              # Gaussian pixel noise, 0..255 scale
    blur_sigma_px: float = 0.0          # Gaussian blur of the image
    mask_change_px: int = 0             # object region dilated (> 0) or eroded (< 0) by this many pixels
    pcom_scale: float = 1.0             # the trial's PCOM offset from VCOM, scaled

    def __post_init__(self):
        if not 0 <= self.noise_std <= 100 or not 0 <= self.blur_sigma_px <= 10:
            raise ValueError(f'noise_std in [0, 100] and blur_sigma_px in [0, 10], got {self.noise_std}, '
                             f'{self.blur_sigma_px}')
        if abs(self.mask_change_px) > 5 or not -0.5 < self.focal_error < 0.5 or not 0 <= self.pcom_scale <= 3:
            raise ValueError(f'mask_change_px in [-5, 5], focal_error in (-0.5, 0.5), pcom_scale in [0, 3]: {self}')

    @property
    def changes_images(self) -> bool:
        return bool(self.noise_std or self.blur_sigma_px or self.mask_change_px)


def believed_camera(camera: CameraModel, shift: SensingShift) -> CameraModel:
    """The camera model perception and the planner use: the true one, off by `shift`."""
    K = np.array(camera.K, dtype=float)
    K[0, 0] *= 1 + shift.focal_error
    K[1, 1] *= 1 + shift.focal_error
    position = np.array(camera.position, dtype=float) + [shift.camera_offset_mm * 1e-3, 0.0, 0.0]
    half = math.radians(shift.camera_yaw_deg) / 2
    turn = np.array([0.0, 0.0, math.sin(half), math.cos(half)])          # about the table's z, xyzw
    quaternion = quaternion_product(turn, np.asarray(camera.quaternion_xyzw, dtype=float))
    return CameraModel(K, camera.width, camera.height, position, quaternion)


def quaternion_product(a, b):
    """a * b of two xyzw quaternions (b first, then a)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def rgb8(rgba) -> tuple:
    """A WorldConfig colour (RGBA in 0..1) as 8-bit RGB."""
    return tuple(int(round(255 * channel)) for channel in rgba[:3])


def corrupt_image(image: np.ndarray, shift: SensingShift, rng: np.random.Generator, object_rgb, table_rgb) -> np.ndarray:
    """The image perception receives: the object region grown or shrunk (its new border
    pixels painted `object_rgb` or `table_rgb`), then blurred, then noisy."""
    out = np.array(image[..., :3], dtype=np.uint8, copy=True)
    if shift.mask_change_px:
        segmentation = segment_object(out)
        if segmentation.ok:
            changed = offset_region(segmentation.mask, shift.mask_change_px)
            out[changed & ~segmentation.mask] = object_rgb
            out[segmentation.mask & ~changed] = table_rgb
    if shift.blur_sigma_px:
        out = cv2.GaussianBlur(out, (0, 0), shift.blur_sigma_px)
    if shift.noise_std:
        noisy = out.astype(np.float32) + rng.normal(0.0, shift.noise_std, out.shape).astype(np.float32)
        out = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
    return out


def image_shifter(shift: SensingShift, world_config, rng: np.random.Generator):
    """image -> the image perception receives under `shift`: the rendered one itself
    when the shift changes no image, else its corrupted copy (the new border pixels in
    the world's object and table colours, noise from `rng`)."""
    if not shift.changes_images:
        return lambda image: image
    colours = rgb8(world_config.object_rgba), rgb8(world_config.table_rgba)
    return lambda image: corrupt_image(image, shift, rng, *colours)


def shifted_trial(trial, shift: SensingShift, polygon):
    """The trial with its PCOM offset scaled by `shift.pcom_scale`, or by the largest
    factor below it that keeps the PCOM where the world accepts one (inside `polygon`,
    the trial object's outline about its VCOM, at least PCOM_MIN_EDGE_DISTANCE in)."""
    if shift.pcom_scale == 1.0:
        return trial
    from shapely.geometry import Point
    region = scenes.pcom_region(polygon, box_fraction=1.0)
    offset = np.asarray(trial.pcom_offset, dtype=float)
    low, high = min(1.0, shift.pcom_scale), shift.pcom_scale
    if not region.contains(Point(*(offset * high))):
        for _ in range(30):          # bisect for the farthest scale still inside
            middle = (low + high) / 2
            low, high = (middle, high) if region.contains(Point(*(offset * middle))) else (low, middle)
        high = low
    return dataclasses.replace(trial, pcom_offset=tuple(float(v) for v in offset * high))
