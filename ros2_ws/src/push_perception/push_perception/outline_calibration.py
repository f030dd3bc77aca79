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

    python -m push_perception.outline_calibration IMAGE --camera CAMERA.json --outline OUTLINE.json --pose X Y YAW
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import cv2
import numpy as np

from push_perception.camera import CameraModel
from push_perception.crops import polygon_mask
from push_perception.geometry import rotation_matrix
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


def _read_json(path, what):
    try:
        with open(path) as stream:
            return json.load(stream)
    except (OSError, ValueError) as error:
        raise ValueError(f'{what} {path}: {error}') from error


def camera_from_file(path) -> CameraModel:
    """A CameraModel from a JSON file of CameraInfo's row-major `k` (9 numbers), `width`,
    `height`, and the optical frame's pose in `table`: `position` (3) and
    `quaternion_xyzw` (4)."""
    fields = _read_json(path, 'camera file')
    missing = [key for key in ('k', 'width', 'height', 'position', 'quaternion_xyzw') if key not in fields]
    if missing:
        raise ValueError(f'camera file {path}: missing {missing}')
    return CameraModel.from_camera_info(fields['k'], fields['width'], fields['height'], fields['position'],
                                        fields['quaternion_xyzw'])


def outline_at_pose(polygon, pose) -> np.ndarray:
    """The object's (K, 2) outline in its own frame [m], placed at `pose` (x, y, yaw) in `table`."""
    points = np.asarray(polygon, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise ValueError(f'the outline must be 3 or more (x, y) points, got shape {points.shape}')
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(pose))):
        raise ValueError('the outline and the pose must be finite')
    x, y, yaw = pose
    return points @ rotation_matrix(yaw).T + np.array([x, y])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description='Measure how far the segmentation cuts into (or spills past) a known object in one camera '
                    'image, and print the segmentation.outline_offset_px that undoes it.',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('image', help="the camera's image of the known object alone on the table (PNG, JPEG, ...)")
    parser.add_argument('--camera', required=True, metavar='FILE',
                        help='JSON: k (9, row-major), width, height, position (3), quaternion_xyzw (4) of the optical '
                             'frame in table')
    parser.add_argument('--outline', required=True, metavar='FILE',
                        help="JSON: the object's outline, a list of (x, y) points [m] in its own frame")
    parser.add_argument('--pose', required=True, nargs=3, type=float, metavar=('X', 'Y', 'YAW'),
                        help="where the object lies: its frame's x, y [m] and yaw [rad] in table")
    parser.add_argument('--plane-height', type=float, default=0.02, help="[m] the object's top face above the table")
    args = parser.parse_args(argv)
    try:
        camera = camera_from_file(args.camera)
        outline = outline_at_pose(_read_json(args.outline, 'outline file'), args.pose)
        image = cv2.imread(args.image, cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f'image {args.image}: not readable as an image')
        camera.check_image_shape('image', image)
        calibration = calibrate_outline_offset(image, camera, outline, args.plane_height, encoding='bgr8')
    except ValueError as error:
        parser.error(str(error))
    for offset, overlap in calibration.overlap.items():
        print(f'{offset:+d} px  IoU {overlap:.3f}{"  <- best" if offset == calibration.offset_px else ""}')
    print(f"perception parameter (push_bringup's config/graph.yaml form):\n"
          f"  segmentation.outline_offset_px: {calibration.offset_px}")
    sys.stdout.flush()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
