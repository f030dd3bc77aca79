"""The outline calibration a robot would run before its trials, in the simulator: one
image of a known square at a known pose, as perception receives it under a shift,
measured by push_perception.outline_calibration (robustness --calibrate-outline).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from push_learning.dataset.collect import camera_of
from push_learning.evaluation.shifts import SensingShift, believed_camera, image_shifter
from push_perception.outline_calibration import OutlineCalibration, calibrate_outline_offset
from push_perception.segmentation import SegmentationParams
from push_sim.world import PushWorld, WorldConfig

#: The known object: a 6 cm square (none of the training, novel or dev shapes), off the
#: table's centre and turned so that its edges do not run along pixel rows.
CALIBRATION_SQUARE = np.array([[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]])
CALIBRATION_POSE = (0.04, -0.03, 0.3)


def calibrated_outline_offset(world_config: WorldConfig, shift: SensingShift = SensingShift(),
                              segmentation: SegmentationParams = SegmentationParams(),
                              seed: int = 0, polygon=CALIBRATION_SQUARE,
                              pose=CALIBRATION_POSE) -> OutlineCalibration:
    """The outline offset perception's `segmentation` needs in `world_config` under
    `shift`: the known object (`polygon` in its own frame [m], the square unless given)
    rendered at `pose`, its image shifted (noise drawn from `seed`), seen through the
    camera model the shift makes perception believe."""
    with PushWorld(world_config, seed=seed) as world:
        world.reset(polygon, pose=pose)
        image = image_shifter(shift, world_config, np.random.default_rng(seed))(world.render())
        camera = believed_camera(camera_of(world), shift)
        outline = world.object_polygon_world()
    return calibrate_outline_offset(image, camera, outline, world_config.object_thickness,
                                    dataclasses.replace(segmentation, outline_offset_px=0))
