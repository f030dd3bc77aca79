"""One camera image -> what perception reports about the object (library, no rclpy).

`Perceiver` is the single path from an image to an observation: the perception node,
the in-process evaluator and the planner all use it, so the graph and the fast path
see the same masks, VCOMs, contours and tracked poses.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Tuple

import numpy as np

from .camera import DEFAULT_PLANE_Z, CameraModel
from .features import ObjectFeatures, compute_features
from .segmentation import ObservationStatus, SegmentationParams, segment_object
from .tracking import MAX_STEP_ROTATION, PoseTracker


@dataclass(frozen=True)
class Observation:
    """What perception saw. mask, features and pose are set only when status is OK."""

    status: ObservationStatus
    message: str
    mask: Optional[np.ndarray] = None
    features: Optional[ObjectFeatures] = None
    pose: Optional[Tuple[float, float, float]] = None   # tracked (x, y, yaw), yaw continuous

    @property
    def ok(self) -> bool:
        return self.status == ObservationStatus.OK


class Perceiver:
    """Segments, measures and tracks one object over an episode.

    The first good image after `new_episode` becomes the tracker's reference (yaw 0);
    each later good image is registered against it.
    """

    def __init__(self, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z,
                 max_step_rotation: float = MAX_STEP_ROTATION, track: bool = True,
                 segmentation: SegmentationParams = SegmentationParams()):
        self.camera = camera
        self.plane_z = plane_z
        self.segmentation = segmentation
        self.track = track
        self.tracker = PoseTracker(camera, plane_z, max_step_rotation)
        self._tracking = False

    def new_episode(self):
        """Forget the tracked object: the next good image starts a new track."""
        self._tracking = False

    def observe(self, image, encoding: str = 'rgb8',
                on_measured: Optional[Callable[[np.ndarray, ObjectFeatures], None]] = None) -> Observation:
        """Observation of one image (never raises on a bad image: see `status`).

        `on_measured(mask, features)`, if given, is called for a good image once its
        mask and features are known, before the tracker runs (most of the time of an
        image): the perception node publishes them then for the PPE, which needs no pose."""
        try:
            self.camera.check_image_shape('image', image)
        except ValueError as error:
            return Observation(ObservationStatus.BAD_IMAGE, str(error))
        segmentation = segment_object(image, encoding, self.segmentation)
        if not segmentation.ok:
            return Observation(segmentation.status, segmentation.message)
        features = compute_features(segmentation.mask, self.camera, self.plane_z)
        if len(features.contour) < 3:
            # A region a pixel or so wide (an eroded thin object) traces to a line, which no
            # contact feature, crop registration or push can be computed against.
            return Observation(ObservationStatus.NO_OBJECT,
                               f'the object region ({int(segmentation.mask.sum())} px) is too thin to outline: '
                               f'its contour has {len(features.contour)} points')
        if on_measured is not None:
            on_measured(segmentation.mask, features)
        pose = None
        if self.track:
            if self._tracking:
                pose = self.tracker.update(segmentation.mask)
            else:
                pose = self.tracker.reset(segmentation.mask)
                self._tracking = True
        return Observation(ObservationStatus.OK, '', segmentation.mask, features, pose)
