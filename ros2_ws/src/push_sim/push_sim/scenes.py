"""Random scenes as the paper sets them up: poses on the table, PCOM offsets.

Shared by the sim node's randomised reset, the dataset collector and the evaluator, so
that "a random pose" and "a random PCOM" mean the same everywhere.
"""
import math

import numpy as np
from shapely.geometry import Point, Polygon

TABLE_HALF_SIZE = 0.3        # m
POSITION_RANGE = 0.28        # m: paper §IV samples positions in [-0.28, 0.28]
PCOM_BOX_FRACTION = 0.5      # paper §IV: PCOM within half the object's bounding box
# m: a PCOM closer than this to the outline leaves the object balanced on an edge; Bullet
# then tips ~9 % of such objects onto their side while they settle (measured over 150
# random scenes of object1, object7, right_triangle and kite), which no 2-D method can
# handle. The paper's objects are extruded shapes that stay flat.
PCOM_MIN_EDGE_DISTANCE = 0.006


def rotate(points, yaw):
    """Rotate (N, 2) points by yaw about the origin."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.asarray(points, dtype=float) @ np.array([[c, s], [-s, c]])


def polygon_in_table(polygon, pose):
    """The object-frame polygon placed at pose (x, y, yaw), in the table frame."""
    return rotate(polygon, pose[2]) + np.asarray(pose[:2], dtype=float)


def fits_on_table(polygon, pose, half_size=TABLE_HALF_SIZE):
    """True if the whole polygon at pose lies on the table."""
    return bool(np.all(np.abs(polygon_in_table(polygon, pose)) <= half_size))


def random_pose(polygon, rng, position_range=POSITION_RANGE, yaw=None, max_tries=200):
    """A pose with x, y uniform in [-position_range, position_range] and yaw uniform in
    [-pi, pi) (or the given yaw), redrawn until the whole object lies on the table."""
    for _ in range(max_tries):
        pose = (float(rng.uniform(-position_range, position_range)),
                float(rng.uniform(-position_range, position_range)),
                float(rng.uniform(-math.pi, math.pi)) if yaw is None else float(yaw))
        if fits_on_table(polygon, pose):
            return pose
    raise ValueError(f'position_range: no pose within +/-{position_range} m keeps this object '
                     f'on the table after {max_tries} tries; use a smaller range')


def random_pcom_offset(polygon, rng, box_fraction=PCOM_BOX_FRACTION, max_tries=200,
                       min_edge_distance=PCOM_MIN_EDGE_DISTANCE):
    """A PCOM offset (object frame, relative to VCOM) uniform in the box of
    `box_fraction` times the bounding box, about its centre, inside the polygon and at
    least `min_edge_distance` from its outline."""
    polygon = np.asarray(polygon, dtype=float)
    low, high = polygon.min(axis=0), polygon.max(axis=0)
    centre, half = (low + high) / 2, (high - low) / 2 * box_fraction
    shape = Polygon(polygon)
    for _ in range(max_tries):
        offset = centre + rng.uniform(-half, half)
        if shape.contains(Point(offset)) and shape.exterior.distance(Point(offset)) >= min_edge_distance:
            return float(offset[0]), float(offset[1])
    return 0.0, 0.0
