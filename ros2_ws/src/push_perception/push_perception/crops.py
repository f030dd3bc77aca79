"""Image-space operations defined by table-frame geometry: crops, moved masks, rasterised polygons.

Each one is a single perspective warp (or pixel-centre test) whose matrix is composed
from the camera's plane homography, so it is exact for any camera pose and never
accumulates resampling error. Pixel centres are at integer coordinates, as in OpenCV.
"""
from __future__ import annotations

from typing import Sequence

import cv2
import numpy as np

from .camera import DEFAULT_PLANE_Z, CameraModel
from .geometry import points_in_polygon, rigid_transform_matrix

def crop_window_matrix(centre_xy, width_m: float, size: int) -> np.ndarray:
    """3x3 map from crop pixel coordinates (centre of pixel i at i) to `table` x, y.

    The window is axis-aligned with the table: crop columns run along +x and rows along
    -y, like the camera image, so a crop looks like a piece of the image.
    """
    cx, cy = np.asarray(centre_xy, dtype=float).reshape(2)
    step = width_m / size
    return np.array([[step, 0.0, cx - (width_m - step) / 2.0],
                     [0.0, -step, cy + (width_m - step) / 2.0], [0.0, 0.0, 1.0]])


def object_centred_crop(masks: Sequence[np.ndarray], camera: CameraModel, centre_xy,
                        width_m: float = 0.2, size: int = 64,
                        plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
    """(len(masks), size, size) float32 crops in [0, 1] of the same table window.

    The window is `width_m` metres wide, centred at `centre_xy` (table axes, not
    rotated); each mask is resampled bilinearly, outside the image counts as 0. All
    masks share the window so the displacement between them stays visible.
    """
    if not width_m > 0:
        raise ValueError(f"width_m must be > 0 metres, got {width_m}")
    if int(size) != size or size < 1:
        raise ValueError(f"size must be a positive integer number of pixels, got {size}")
    if len(masks) == 0:
        raise ValueError("masks must hold at least one mask")
    size = int(size)
    crop_to_image = camera.pixel_from_table_homography(plane_z) @ crop_window_matrix(centre_xy, width_m, size)
    crops = np.empty((len(masks), size, size), np.float32)
    for index, mask in enumerate(masks):
        camera.check_image_shape(f"masks[{index}]", mask)
        crops[index] = cv2.warpPerspective(
            np.asarray(mask, dtype=np.float32), crop_to_image, (size, size),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    return np.clip(crops, 0.0, 1.0)


def transform_mask(mask, camera: CameraModel, dx: float, dy: float, dtheta: float, about_xy,
                   plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
    """The (H, W) bool mask moved rigidly on plane z = plane_z: rotated by dtheta (rad,
    counter-clockwise) about `about_xy` (table), then translated by (dx, dy) metres.

    Used for sub-goal masks: the current mask moved by the sub-goal's pose change.
    Resampled bilinearly and thresholded at 0.5, so edges stay where they were.
    """
    camera.check_image_shape("mask", mask)
    motion = rigid_transform_matrix(dx, dy, dtheta, about_xy)
    # warpPerspective wants the map from output pixels back to input pixels.
    output_to_input = (camera.pixel_from_table_homography(plane_z) @ np.linalg.inv(motion)
                       @ camera.table_from_pixel_homography(plane_z))
    moved = cv2.warpPerspective(np.asarray(mask, dtype=np.float32), output_to_input, (camera.width, camera.height),
                                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    return moved >= 0.5


def polygon_mask(polygon, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
    """(H, W) bool mask of the pixels whose centres see the inside of a table polygon (K, 2).

    An exact pixel-centre test rather than cv2.fillPoly, which also sets every pixel
    an edge passes through and so grows a polygon by about half a pixel all round
    (+20 % area for a small object at 128 px across the table).
    """
    points = np.asarray(polygon, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise ValueError(f"polygon must have shape (K, 2) with K >= 3, got {points.shape}")
    pixels = camera.table_to_pixel(points, plane_z)
    image = np.zeros((camera.height, camera.width), bool)
    left, top = np.maximum(np.floor(pixels.min(axis=0)).astype(int), 0)
    right = min(int(np.ceil(pixels[:, 0].max())) + 1, camera.width)
    bottom = min(int(np.ceil(pixels[:, 1].max())) + 1, camera.height)
    if right <= left or bottom <= top:
        return image
    cols, rows = np.meshgrid(np.arange(left, right), np.arange(top, bottom))
    centres = np.column_stack([cols.ravel(), rows.ravel()]).astype(float)
    image[top:bottom, left:right] = points_in_polygon(centres, pixels).reshape(rows.shape)
    return image
