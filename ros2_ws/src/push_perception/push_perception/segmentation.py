"""Object mask from a colour image: the object is the only saturated thing in view.

The table is light grey and the pusher dark grey (both unsaturated), the object
saturated orange/red (docs/contracts.md), so a saturation threshold separates them
without any model of the object's shape. Every outcome that would make the VCOM wrong
gets its own status instead of a mask: only `ObservationStatus.OK` carries a mask.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Optional

import cv2
import numpy as np


class ObservationStatus(IntEnum):
    """Outcome of looking for the object; values equal push_msgs/ObjectObservation STATUS_*."""

    OK = 0
    BAD_IMAGE = 1
    NO_OBJECT = 2
    MULTIPLE_OBJECTS = 3
    TOUCHES_BORDER = 4
    NO_CAMERA_INFO = 5


#: ROS image encodings accepted, with the OpenCV conversion of each to HSV.
_HSV_CONVERSIONS = {
    "rgb8": cv2.COLOR_RGB2HSV,
    "bgr8": cv2.COLOR_BGR2HSV,
    "rgba8": cv2.COLOR_RGB2HSV,  # alpha is dropped first
    "bgra8": cv2.COLOR_BGR2HSV,
}


@dataclass(frozen=True)
class Segmentation:
    """Result of `segment_object`: a (H, W) bool mask when status is OK, else None."""

    status: ObservationStatus
    mask: Optional[np.ndarray]
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == ObservationStatus.OK


@dataclass(frozen=True)
class SegmentationParams:
    """Thresholds of `segment_object` (OpenCV HSV scale: S and V in 0..255).

    A pixel half covered by orange (255, 128, 0) and half by the light grey table has
    S ~ 140; a quarter-covered one S ~ 75. The default saturation threshold thus keeps
    pixels that are roughly at least 40 % object, close to the 50 % a crisp boundary
    needs. Very dark pixels have meaningless hue and saturation, hence `min_value`.
    """

    min_saturation: int = 100      # HSV S (0..255) a pixel needs to count as object (see above)
    min_value: int = 40            # HSV V (0..255) below which hue and saturation mean nothing
    #: Components smaller than this are noise (a 14 cm^2 object seen at 4.7 mm/pixel
    #: still covers ~60 pixels).
    min_object_pixels: int = 12
    #: Pixels: regions this close to each other are one object that the segmentation
    #: broke up (a mask eroded by a pixel or two leaves a 2 cm wide part ~1 px wide, and
    #: it parts), joined by a morphological closing of this radius where they would
    #: otherwise be reported as several objects (the closing also fills the object's
    #: notches narrower than twice this). 0 (the default): several regions are several
    #: objects. An extension for masks that break up (issue 15; docs/evaluation.md):
    #: on the dev split's thin-part shapes at -2 px, 2 px joined nothing (the parts
    #: had lost 8 px), 5 px and 8 px took success from 0.47 to 0.58 and 0.65.
    join_gap_px: int = 0
    #: Pixels: the found region grown (> 0) or shrunk (< 0) by this many, last, to undo
    #: a segmentation known to cut into (or spill past) the object's outline by that
    #: much, measured on a known object (push_perception.outline_calibration). 0 (the
    #: default): the region as found. An extension (issue 15; docs/evaluation.md).
    outline_offset_px: int = 0

    def __post_init__(self):
        for name, low, high in (("min_saturation", 0, 255), ("min_value", 0, 255),
                                ("min_object_pixels", 1, 10 ** 9), ("join_gap_px", 0, 10),
                                ("outline_offset_px", -5, 5)):
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f"{name} must be in [{low}, {high}], got {value}")


def _check_image(rgb, encoding: str) -> Optional[str]:
    """Return why `rgb` cannot be segmented, or None if it can."""
    if encoding not in _HSV_CONVERSIONS:
        return f"encoding must be one of {sorted(_HSV_CONVERSIONS)}, got {encoding!r}"
    if not isinstance(rgb, np.ndarray):
        return f"image must be a numpy array, got {type(rgb).__name__}"
    if rgb.dtype != np.uint8:
        return f"image dtype must be uint8, got {rgb.dtype}"
    channels = 4 if encoding.endswith("a8") else 3
    if rgb.ndim != 3 or rgb.shape[2] != channels:
        return f"image shape must be (H, W, {channels}) for {encoding}, got {rgb.shape}"
    if rgb.shape[0] < 3 or rgb.shape[1] < 3:
        return f"image must be at least 3x3 pixels, got {rgb.shape[0]}x{rgb.shape[1]}"
    return None


def saturated_pixels(rgb: np.ndarray, encoding: str = "rgb8",
                     params: SegmentationParams = SegmentationParams()) -> np.ndarray:
    """(H, W) bool: pixels saturated and bright enough to be the object (no cleaning)."""
    image = np.ascontiguousarray(rgb[..., :3])
    hsv = cv2.cvtColor(image, _HSV_CONVERSIONS[encoding])
    return (hsv[..., 1] >= params.min_saturation) & (hsv[..., 2] >= params.min_value)


def _fill_holes(component: np.ndarray) -> np.ndarray:
    """Fill the holes of one connected component (e.g. where the pusher hides the top face).

    Our objects are extruded simple polygons, so a hole can only be an occlusion.
    """
    contours, _ = cv2.findContours(component.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = np.zeros(component.shape, np.uint8)
    cv2.drawContours(filled, contours, -1, 1, thickness=cv2.FILLED)
    return filled.astype(bool) | component


def segment_object(rgb, encoding: str = "rgb8",
                   params: SegmentationParams = SegmentationParams()) -> Segmentation:
    """Find the single object in a colour image.

    `rgb` is an (H, W, 3) uint8 image (or (H, W, 4) for the rgba8/bgra8 encodings).
    Cleaning is by component area and hole filling rather than a morphological
    opening: at 128 px across the table a 1 cm wide part of an object is ~2 px wide
    and an opening would erase it, biasing VCOM and contour.
    """
    problem = _check_image(rgb, encoding)
    if problem is not None:
        return Segmentation(ObservationStatus.BAD_IMAGE, None, problem)

    candidates = saturated_pixels(rgb, encoding, params)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(candidates.astype(np.uint8), connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    large = np.flatnonzero(areas >= params.min_object_pixels) + 1
    if len(large) == 0:
        return Segmentation(ObservationStatus.NO_OBJECT, None,
                            f"no saturated region of at least {params.min_object_pixels} pixels")
    if len(large) > 1:
        region = _joined(np.isin(labels, large), params.join_gap_px)
        if region is None:
            sizes = sorted(areas[large - 1].tolist(), reverse=True)
            return Segmentation(ObservationStatus.MULTIPLE_OBJECTS, None,
                                f"{len(large)} saturated regions of {sizes} pixels; expected one object"
                                + (f" (more than {params.join_gap_px} px apart)" if params.join_gap_px else ""))
    else:
        region = labels == large[0]
    mask = _fill_holes(region)
    if params.outline_offset_px:
        offset = offset_region(mask, params.outline_offset_px)
        mask = offset if offset.any() else mask      # a shrink that leaves nothing: as found
    # Checked on the region as found and as grown: a region the offset grows to the
    # border may be partly out of view too; one it shrinks away from it still is. Filled
    # holes and a shrink reach the border only where the region does: one check then.
    if _touches_border(region) or (params.outline_offset_px > 0 and _touches_border(mask)):
        return Segmentation(ObservationStatus.TOUCHES_BORDER, None,
                            "the object touches the image border: it may be partly out of view")
    return Segmentation(ObservationStatus.OK, mask, "")


def _touches_border(mask: np.ndarray) -> bool:
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def offset_region(mask: np.ndarray, offset_px: int) -> np.ndarray:
    """(H, W) bool: `mask` grown (offset_px > 0) or shrunk (< 0) by a disc of radius
    |offset_px| pixels."""
    if offset_px == 0:
        return np.asarray(mask, bool).copy()
    size = 2 * abs(offset_px) + 1
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    return (cv2.dilate if offset_px > 0 else cv2.erode)(np.asarray(mask, np.uint8), kernel).astype(bool)


def _joined(regions: np.ndarray, gap_px: int) -> Optional[np.ndarray]:
    """`regions` (several) as one object: closed by a disc of radius `gap_px`, if that
    makes them one connected region (None if it does not, or if `gap_px` is 0)."""
    if gap_px == 0:
        return None
    size = 2 * gap_px + 1
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    # Padded with table first: OpenCV's default border would let the erosion keep, at
    # the image's edge, what the dilation put there.
    padded = cv2.copyMakeBorder(regions.astype(np.uint8), gap_px, gap_px, gap_px, gap_px, cv2.BORDER_CONSTANT, 0)
    closed = cv2.morphologyEx(padded, cv2.MORPH_CLOSE, kernel)[gap_px:-gap_px, gap_px:-gap_px].astype(bool)
    count = cv2.connectedComponents(closed.astype(np.uint8), connectivity=8)[0]
    return closed if count == 2 else None
