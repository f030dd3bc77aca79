"""Is a target mask a plausible picture of the object being pushed?

A mask goal (PushToPose GOAL_MASK) is registered against the current mask to find the
target pose; registration returns *some* motion for any input, so a mask of noise, an
all-object image or another object's silhouette would make a goal that "succeeds"
against a meaningless target. `check_goal_mask` rejects those with the reason;
`target_of_goal_mask` turns a plausible one into the goal's target pose.
"""
import cv2
import numpy as np

from .camera import DEFAULT_PLANE_Z
from .registration import register_masks

# The target's area may differ from the current mask's by this fraction: the same top
# face seen elsewhere in the image changes its pixel area by perspective (a few percent
# across the table for this camera) and segmentation edges add a few more.
AREA_TOLERANCE = 0.3


def check_goal_mask(target, current, area_tolerance=AREA_TOLERANCE):
    """Raise ValueError (naming `target_mask` and what is wrong) unless the (H, W) bool
    `target` has the shape of `current` (the object's mask now) and holds one connected
    region, away from the image border, whose area is within ±area_tolerance of the
    current one's."""
    target, current = np.asarray(target, dtype=bool), np.asarray(current, dtype=bool)
    if target.shape != current.shape:
        raise ValueError(f'target_mask: {target.shape[1]}x{target.shape[0]} px, the camera image is '
                         f'{current.shape[1]}x{current.shape[0]} px')
    count, _, stats, _ = cv2.connectedComponentsWithStats(target.astype(np.uint8), connectivity=8)
    regions = count - 1
    if regions == 0:
        raise ValueError('target_mask: no object pixel in it (255 = object)')
    if regions > 1:
        raise ValueError(f'target_mask: {regions} separate regions; one object region expected')
    x, y, w, h = stats[1, :4]
    if x == 0 or y == 0 or x + w == target.shape[1] or y + h == target.shape[0]:
        raise ValueError('target_mask: the object region touches the image border')
    ratio = target.sum() / max(current.sum(), 1)
    if abs(ratio - 1.0) > area_tolerance:
        raise ValueError(f'target_mask: object area {ratio:.0%} of the current object\'s; '
                         f'within {1 - area_tolerance:.0%}..{1 + area_tolerance:.0%} expected')


def target_of_goal_mask(target, observation, camera, plane_z=DEFAULT_PLANE_Z):
    """(target_xy, target_rotation) of a mask goal: the pose change that takes the
    object's current mask (`observation`, an OK push_perception Observation) onto the
    (H, W) bool `target`, by a full-circle registration, as a VCOM position in `table`
    and a rotation [rad]. ValueError (check_goal_mask) if the target is implausible."""
    check_goal_mask(target, observation.mask)
    dx, dy, dtheta = register_masks(observation.mask, target, camera, max_rotation=np.pi, plane_z=plane_z)
    vcom = observation.features.vcom
    return (float(vcom[0] + dx), float(vcom[1] + dy)), float(dtheta)
