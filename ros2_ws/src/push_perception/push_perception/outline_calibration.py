"""How far a segmentation cuts into (or spills past) an object's outline, measured on
one image of a known object: the outline offset (SegmentationParams.outline_offset_px)
that undoes it.

A segmentation can be biased by a pixel or two (its thresholds, the lighting, an edge
the optics soften). An eroded mask puts stage 2's push starts on the object and leaves
a 2 cm part of an object about a pixel wide, where it parts; a dilated one starts
pushes short of it (docs/evaluation.md, issue 15). An object of known outline placed
at a known pose on the table measures the bias: of the offsets tried, the one whose
grown or shrunk mask best overlaps the outline (intersection over union) is the one to
run perception with.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from push_perception.camera import CameraModel
from push_perception.crops import polygon_mask
from push_perception.segmentation import SegmentationParams, offset_region, segment_object

#: Pixels tried, both ways (SegmentationParams.outline_offset_px's range).
OFFSETS = tuple(range(-5, 6))


@dataclasses.dataclass(frozen=True)
class OutlineCalibration:
    """The offset chosen and the overlap (IoU) of every offset tried."""

    offset_px: int
    overlap: dict           # offset [px] -> intersection over union with the known outline

    def record(self) -> dict:
        return {'offset_px': self.offset_px, 'overlap': {str(k): round(v, 4) for k, v in self.overlap.items()}}


def intersection_over_union(a: np.ndarray, b: np.ndarray) -> float:
    union = np.count_nonzero(a | b)
    return np.count_nonzero(a & b) / union if union else 0.0


def calibrate_outline_offset(image: np.ndarray, camera: CameraModel, outline, plane_z: float,
                             params: SegmentationParams = SegmentationParams(), encoding: str = 'rgb8',
                             offsets=OFFSETS) -> OutlineCalibration:
    """The outline offset that makes `params`' segmentation of `image` match `outline`.

    `outline`: the known object's (K, 2) polygon in the table frame [m] where it lies in
    the image, its top face at `plane_z` [m]; `camera` the model perception uses.
    Ties go to the smaller offset. ValueError when the image shows no single object or
    the outline is out of view."""
    found = segment_object(image, encoding, dataclasses.replace(params, outline_offset_px=0))
    if not found.ok:
        raise ValueError(f'calibration image: {found.message}')
    truth = polygon_mask(outline, camera, plane_z)
    if not truth.any():
        raise ValueError('the known outline covers no pixel of the image: is it in view, in the table frame?')
    overlap = {int(k): float(intersection_over_union(offset_region(found.mask, k), truth)) for k in offsets}
    best = max(overlap, key=lambda k: (overlap[k], -abs(k)))
    return OutlineCalibration(best, overlap)
