"""Object pose tracking over an episode from successive masks.

The pose is (x, y, yaw) of the object's geometric frame: position = VCOM, yaw = the
rotation since the episode's reference mask plus the reference yaw. Each new mask is
registered against the episode's REFERENCE mask, not the previous one, so errors do not
accumulate over pushes; the previous estimate only centres the rotation search, which
is what keeps near-symmetric shapes from jumping to an equivalent angle as long as one
step rotates less than `max_step_rotation`.

Yaw is continuous (unwrapped): after three quarter turns it reads 3*pi/2, not -pi/2,
because planners compare it with a target rotation relative to the start of the
episode. Wrap it with `geometry.wrap_angle` where an angle in (-pi, pi] is needed.
"""
from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from .camera import DEFAULT_PLANE_Z, CameraModel
from .registration import MaskShape, register_shapes

Pose = Tuple[float, float, float]

# Largest rotation between two successive masks the tracker resolves. A 2.5 cm push turns
# an object by up to ~45 deg (measured in the closed loop: 42 deg once in 14 pushes), so
# the search spans +-90 deg around the last estimate; none of the shapes looks alike
# under a rotation that small, so a wider window cannot pick a twin.
MAX_STEP_ROTATION = np.deg2rad(90.0)


class PoseTracker:
    """Tracks (x, y, yaw) of one object in `table` from its masks."""

    def __init__(self, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z,
                 max_step_rotation: float = MAX_STEP_ROTATION):
        if not 0 < max_step_rotation <= np.pi:
            raise ValueError(f"max_step_rotation must be in (0, pi] radians, got {max_step_rotation}")
        self.camera = camera
        self.plane_z = plane_z
        self.max_step_rotation = max_step_rotation
        self._reference: Optional[MaskShape] = None   # the reference mask, outlined once
        self._reference_yaw = 0.0
        self._reference_position = (0.0, 0.0)
        self._pose: Optional[Pose] = None

    @property
    def pose(self) -> Optional[Pose]:
        """Last estimate (x, y, yaw), or None before `reset`."""
        return self._pose

    def reset(self, mask, initial_yaw: float = 0.0) -> Pose:
        """Start an episode: `mask` becomes the reference, with yaw `initial_yaw` (rad)."""
        if not np.isfinite(initial_yaw):
            raise ValueError(f"initial_yaw must be finite radians, got {initial_yaw}")
        self._reference = MaskShape.from_mask(mask, self.camera, self.plane_z)   # checks the mask
        vcom = self._reference.vcom
        self._reference_yaw = float(initial_yaw)
        self._reference_position = (float(vcom[0]), float(vcom[1]))
        self._pose = (*self._reference_position, self._reference_yaw)
        return self._pose

    def update(self, mask) -> Pose:
        """Pose of the object seen in `mask` (raises before `reset`)."""
        if self._reference is None:
            raise RuntimeError("PoseTracker.update called before reset(mask)")
        previous_rotation = self._pose[2] - self._reference_yaw
        dx, dy, dtheta = register_shapes(self._reference, MaskShape.from_mask(mask, self.camera, self.plane_z),
                                         initial=(0.0, 0.0, previous_rotation),
                                         max_rotation=self.max_step_rotation)
        x0, y0 = self._reference_position
        self._pose = (x0 + dx, y0 + dy, self._reference_yaw + dtheta)
        return self._pose
