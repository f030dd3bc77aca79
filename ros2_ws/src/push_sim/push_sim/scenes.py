"""Random scenes as the paper sets them up: poses on the table, PCOM offsets.

Shared by the sim node's randomised reset, the dataset collector and the evaluator, so
that "a random pose" and "a random PCOM" mean the same everywhere.
"""
import math

import numpy as np
from shapely import constrained_delaunay_triangles
from shapely.geometry import Polygon, box

from push_common.workspace import TABLE_HALF_SIZE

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


def pcom_region(polygon, box_fraction=PCOM_BOX_FRACTION, min_edge_distance=PCOM_MIN_EDGE_DISTANCE):
    """Where a PCOM may lie (object frame): inside the polygon at least
    `min_edge_distance` from its outline, and within the box of `box_fraction` times its
    bounding box about the box's centre (paper §IV). A Shapely geometry, maybe empty."""
    polygon = np.asarray(polygon, dtype=float)
    low, high = polygon.min(axis=0), polygon.max(axis=0)
    centre, half = (low + high) / 2, (high - low) / 2 * box_fraction
    inner = Polygon(polygon).buffer(-min_edge_distance, join_style='mitre')
    return inner.intersection(box(*(centre - half), *(centre + half)))


def random_pcom_offset(polygon, rng, box_fraction=PCOM_BOX_FRACTION, min_edge_distance=PCOM_MIN_EDGE_DISTANCE):
    """A PCOM offset (object frame, relative to VCOM) uniform over `pcom_region`.

    Drawn from the region directly (a triangle chosen by area, then a uniform point in
    it), so thin or hooked polygons, whose region is a small part of the box, get the
    same uniform density as any other; a polygon with no region is refused.
    """
    region = pcom_region(polygon, box_fraction, min_edge_distance)
    triangles = [np.asarray(t.exterior.coords)[:3] for t in constrained_delaunay_triangles(region).geoms] \
        if region.area > 0 else []
    if not triangles:
        raise ValueError(f'pcom_offset: this polygon has no point at least {min_edge_distance * 1000:.1f} mm '
                         f'inside its outline within {box_fraction:g} of its bounding box; nowhere to put a PCOM')
    triangles = np.asarray(triangles)                       # (T, 3, 2)
    edges_1, edges_2 = triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
    areas = np.abs(edges_1[:, 0] * edges_2[:, 1] - edges_1[:, 1] * edges_2[:, 0])
    chosen = int(rng.choice(len(triangles), p=areas / areas.sum()))
    u, v = rng.uniform(size=2)
    if u + v > 1:                                           # reflect into the triangle
        u, v = 1 - u, 1 - v
    offset = triangles[chosen, 0] + u * edges_1[chosen] + v * edges_2[chosen]
    return float(offset[0]), float(offset[1])
