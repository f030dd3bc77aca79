"""Object features from a mask: VCOM, contour polygon and area, in the `table` frame.

All three are of the object's top face, so they are measured on the plane z = plane_z
(default: the top face of a 0.02 m thick object).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .camera import DEFAULT_PLANE_Z, CameraModel
from .geometry import signed_area

#: Up-sampling factor of the sub-pixel contour: the traced boundary is then within
#: 1/(2 * factor) of an original pixel of the 0.5 iso-line.
_CONTOUR_UPSAMPLING = 8
#: Margin (pixels) kept around the mask's bounding box when up-sampling, so the blur
#: and the interpolation see background all around.
_CONTOUR_MARGIN_PX = 3
#: Douglas-Peucker tolerance (pixels) of the contour handed to the contact features.
#: Measured on rotated 8x4 cm rectangles: the mean edge-normal error is 5.9/6.5 deg at
#: 0.3 px and 3.7/2.5 deg at 0.5 px (128/256 px across the table), because what the
#: blur leaves of the pixel staircase survives a tighter tolerance.
CONTOUR_SIMPLIFY_PX = 0.5


@dataclass(frozen=True)
class ObjectFeatures:
    """What the rest of the system needs to know of one mask.

    vcom: (2,) area centroid of the top face, metres, `table`.
    contour: (K, 2) polygon of the top face, counter-clockwise in `table`, not closed
        (the last vertex is not a repeat of the first).
    area: top-face area in m^2.
    """

    vcom: np.ndarray
    contour: np.ndarray
    area: float


def check_mask(name: str, mask, camera: CameraModel) -> np.ndarray:
    """Validate a non-empty (H, W) bool mask of the camera's size; return it as bool."""
    array = np.asarray(mask)
    if array.dtype != bool:
        raise ValueError(f"{name} must be a bool array, got dtype {array.dtype}")
    camera.check_image_shape(name, array)
    if array.ndim != 2:
        raise ValueError(f"{name} must be 2-D (H, W), got shape {array.shape}")
    if not array.any():
        raise ValueError(f"{name} is empty (no True pixel)")
    return array


def mask_pixel_centres(mask: np.ndarray) -> np.ndarray:
    """(N, 2) pixel coordinates (u, v) of the centres of the mask's True pixels."""
    rows, cols = np.nonzero(mask)
    return np.column_stack([cols, rows]).astype(float)


def mask_vcom_and_area(mask, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z):
    """Area centroid (2,) in `table` and area (m^2) of a mask's top face.

    Each pixel is weighted by the area it covers on the plane, so the centroid is the
    area centroid also for a tilted camera (where the pixel centroid projected to the
    plane is not); for a camera looking straight down the weights are equal and this is
    the projected pixel centroid. Sub-pixel accurate: the mean of many pixel centres.
    """
    points, weights = _mask_points_and_areas(mask, camera, plane_z)
    area = float(weights.sum())
    return (weights @ points) / area, area


def mask_second_moments(mask, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
    """(3,) second moments of a mask's top face about its area centroid, per unit area:
    (Sxx, Syy, Sxy) in m^2, `table` axes (Sxx + Syy is the squared radius of gyration).

    Weighted as `mask_vcom_and_area`. What FDE's footprint input is (the paper's area
    says how big the face is; these say how its area spreads about the centre, which is
    what the table's friction torque on a turning object depends on).
    """
    points, weights = _mask_points_and_areas(mask, camera, plane_z)
    centred = points - (weights @ points) / weights.sum()
    x, y = centred[:, 0], centred[:, 1]
    return np.array([weights @ (x * x), weights @ (y * y), weights @ (x * y)]) / weights.sum()


def _mask_points_and_areas(mask, camera: CameraModel, plane_z: float):
    """(N, 2) `table` points of a mask's pixel centres and (N,) the plane area of each pixel."""
    mask = check_mask("mask", mask, camera)
    pixels = mask_pixel_centres(mask)
    return camera.pixel_to_table(pixels, plane_z), camera.pixel_area_m2(pixels, plane_z)


def mask_contour_pixels(mask: np.ndarray, simplify_px: float = 0.1, blur_sigma_px: float = 0.7) -> np.ndarray:
    """Sub-pixel outer boundary (K, 2) of a bool mask in pixel coordinates (u, v).

    The binary boundary is a staircase whose steps are a whole pixel (2.3-4.7 mm on our
    table): tracing pixel centres would make edges jagged and normals wrong by tens of
    degrees. Instead: blur slightly, up-sample bilinearly and trace the 0.5 iso-line
    (like marching squares), then drop vertices closer than `simplify_px` to a straight
    line (Douglas-Peucker). The largest outer boundary is kept.
    """
    if simplify_px < 0:
        raise ValueError(f"simplify_px must be >= 0 pixels, got {simplify_px}")
    rows, cols = np.nonzero(mask)
    top = max(rows.min() - _CONTOUR_MARGIN_PX, 0)
    left = max(cols.min() - _CONTOUR_MARGIN_PX, 0)
    bottom = min(rows.max() + 1 + _CONTOUR_MARGIN_PX, mask.shape[0])
    right = min(cols.max() + 1 + _CONTOUR_MARGIN_PX, mask.shape[1])
    patch = mask[top:bottom, left:right].astype(np.float32)
    if blur_sigma_px > 0:
        patch = cv2.GaussianBlur(patch, (0, 0), sigmaX=blur_sigma_px, borderType=cv2.BORDER_CONSTANT)
    factor = _CONTOUR_UPSAMPLING
    fine = cv2.resize(patch, (patch.shape[1] * factor, patch.shape[0] * factor), interpolation=cv2.INTER_LINEAR)
    inside = (fine >= 0.5).astype(np.uint8)
    contours, _ = cv2.findContours(inside, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        # A mask thinner than the blur: fall back to the unblurred pixels.
        return mask_contour_pixels(mask, simplify_px, 0.0) if blur_sigma_px > 0 else mask_pixel_centres(mask)
    contour = max(contours, key=cv2.contourArea)
    if simplify_px > 0:
        contour = cv2.approxPolyDP(contour, simplify_px * factor, closed=True)
    fine_index = contour.reshape(-1, 2).astype(float)
    # OpenCV resize: fine pixel centre j lies at patch coordinate (j + 0.5)/f - 0.5;
    # then shift by the patch origin.
    # The traced points are centres of the outermost inside fine pixels, i.e. half a
    # fine pixel inside the iso-line; that 1/(2f) px shrink is below what matters here.
    return (fine_index + 0.5) / factor - 0.5 + np.array([left, top], dtype=float)


def mask_contour(mask, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z,
                 simplify_px: float = CONTOUR_SIMPLIFY_PX) -> np.ndarray:
    """Top-face contour (K, 2) of a mask in `table`, counter-clockwise, not closed."""
    mask = check_mask("mask", mask, camera)
    polygon = camera.pixel_to_table(mask_contour_pixels(mask, simplify_px), plane_z)
    # Image rows run along -y: a contour counter-clockwise in the image is clockwise
    # on the table, and a tilted camera could flip it again, so test rather than assume.
    return polygon if signed_area(polygon) > 0 else polygon[::-1].copy()


def compute_features(mask, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z,
                     simplify_px: float = CONTOUR_SIMPLIFY_PX) -> ObjectFeatures:
    """VCOM, contour and area of the object in a (H, W) bool mask (see `ObjectFeatures`)."""
    vcom, area = mask_vcom_and_area(mask, camera, plane_z)
    return ObjectFeatures(vcom=vcom, contour=mask_contour(mask, camera, plane_z, simplify_px), area=area)
