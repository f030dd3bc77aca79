"""First contact of a swept pusher disc with an object polygon, for many pushes at once.

The pusher is a vertical cylinder, seen from above a disc of radius r whose centre
moves in a straight line from `start` to `end`. Its first contact with a polygon is
either with an edge (the centre crosses the edge's line offset outward by r: linear
in the travel) or with a vertex (the centre comes within r of it: a quadratic). Both
are solved in closed form for all pushes x all edges at once with numpy broadcasting,
so the planner can score hundreds of candidate pushes per step (see benchmark.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from push_common.workspace import PUSHER_RADIUS

from .geometry import closest_points_on_segments, points_in_polygon, polygon_edges, right_unit_normals, signed_area

#: Tolerance (metres) so a contact exactly at the start or grazing an edge end counts.
_EPS = 1e-12


@dataclass(frozen=True)
class ContactFeatures:
    """Contact of each of N pushes; arrays indexed by push.

    in_contact: (N,) the disc touches the polygon within the push length.
    point: (N, 2) first contact point on the polygon boundary, `table` (NaN if the
        disc never touches the polygon along the push's infinite ray).
    normal: (N, 2) outward unit surface normal there: the edge normal for an edge
        contact, the direction from the vertex to the disc centre for a vertex contact.
    distance: (N,) pusher travel from start to first contact along the ray through
        `end` (may exceed the push length; inf if never).
    overlapping_start: (N,) the disc already overlaps the polygon at `start` (distance
        0; point = closest boundary point, normal = that edge's normal): a push a
        planner should not propose.
    length: (N,) push length |end - start|.
    """

    in_contact: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    distance: np.ndarray
    overlapping_start: np.ndarray
    length: np.ndarray

    @property
    def travel_before_contact(self) -> np.ndarray:
        """Travel until contact, or the whole push length without contact (push_msgs)."""
        return np.minimum(self.distance, self.length)


def _check_inputs(polygon, starts, ends, pusher_radius):
    polygon = np.asarray(polygon, dtype=float)
    if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
        raise ValueError(f"polygon must have shape (K, 2) with K >= 3, got {polygon.shape}")
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    if starts.ndim != 2 or starts.shape[1] != 2:
        raise ValueError(f"starts must have shape (N, 2), got {starts.shape}")
    if ends.shape != starts.shape:
        raise ValueError(f"ends must have the shape of starts {starts.shape}, got {ends.shape}")
    for name, array in (("polygon", polygon), ("starts", starts), ("ends", ends)):
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be finite")
    if not pusher_radius > 0:
        raise ValueError(f"pusher_radius must be > 0 metres, got {pusher_radius}")
    area = signed_area(polygon)
    if area == 0:
        raise ValueError("polygon has zero area")
    # Outward normals below assume counter-clockwise order.
    return (polygon if area > 0 else polygon[::-1]), starts, ends


def contact_features(polygon, starts, ends, pusher_radius: float = PUSHER_RADIUS) -> ContactFeatures:
    """Contact features of N pushes (starts (N, 2) -> ends (N, 2)) against a polygon (K, 2).

    The polygon is a simple polygon in `table` (either orientation). Pushes of zero
    length are rejected: they have no direction to sweep along.
    """
    polygon, starts, ends = _check_inputs(polygon, starts, ends, pusher_radius)
    r = float(pusher_radius)
    travel = ends - starts
    length = np.hypot(travel[:, 0], travel[:, 1])
    if np.any(length <= 0):
        raise ValueError(f"every push must have length > 0; zero at indices {np.flatnonzero(length <= 0)[:10].tolist()}")
    direction = travel / length[:, None]

    vertices, edge_vectors = polygon_edges(polygon)
    edge_lengths = np.hypot(edge_vectors[:, 0], edge_vectors[:, 1])
    tangents = edge_vectors / edge_lengths[:, None]
    normals = right_unit_normals(edge_vectors, edge_lengths)  # outward for CCW

    # (N, K): position of the start relative to each vertex.
    rel_x = starts[:, 0:1] - vertices[:, 0]
    rel_y = starts[:, 1:2] - vertices[:, 1]
    dx, dy = direction[:, 0:1], direction[:, 1:2]

    # Edge contact: height above the edge line falls from h0 to r at rate n.d < 0.
    height = rel_x * normals[:, 0] + rel_y * normals[:, 1]
    rate = dx * normals[:, 0] + dy * normals[:, 1]
    # Pushes parallel to an edge give inf/nan here; edge_ok rejects them.
    with np.errstate(divide="ignore", invalid="ignore"):
        t_edge = (r - height) / rate
        # Where along the edge the disc touches it (foot of the centre on the edge line).
        along = (rel_x + t_edge * dx) * tangents[:, 0] + (rel_y + t_edge * dy) * tangents[:, 1]
    edge_ok = (rate < -_EPS) & (height >= r - 1e-12) & (along >= 0) & (along <= edge_lengths)
    t_edge = np.where(edge_ok, t_edge, np.inf)

    # Vertex contact: |rel + t d| = r, smaller root t = -b - sqrt(b^2 - c).
    b = rel_x * dx + rel_y * dy
    c = rel_x * rel_x + rel_y * rel_y - r * r
    discriminant = b * b - c
    with np.errstate(invalid="ignore"):
        t_vertex = -b - np.sqrt(discriminant)
    t_vertex = np.where((discriminant >= 0) & (c >= -1e-12) & (t_vertex >= -_EPS), t_vertex, np.inf)

    rows = np.arange(len(starts))
    best_edge = t_edge.argmin(axis=1)
    best_vertex = t_vertex.argmin(axis=1)
    t_best_edge = t_edge[rows, best_edge]
    t_best_vertex = t_vertex[rows, best_vertex]
    use_vertex = t_best_vertex < t_best_edge
    distance = np.where(use_vertex, t_best_vertex, t_best_edge)
    distance = np.maximum(distance, 0.0)

    centre = starts + np.where(np.isfinite(distance), distance, np.nan)[:, None] * direction
    vertex_point = vertices[best_vertex]
    point = np.where(use_vertex[:, None], vertex_point, centre - r * normals[best_edge])
    normal = np.where(use_vertex[:, None], (centre - vertex_point) / r, normals[best_edge])

    # A disc that already overlaps the polygon is in contact at the start. Only a start
    # within r of the polygon's bounding box can: the others (the planner casts its
    # lines from far behind the object) skip the per-edge test, row by row the same.
    overlapping = np.zeros(len(starts), bool)
    near = np.flatnonzero(np.all((starts >= polygon.min(axis=0) - r) & (starts <= polygon.max(axis=0) + r), axis=1))
    if len(near):
        dist_sq, closest, edge_index = closest_points_on_segments(starts[near], vertices, edge_vectors)
        overlapping_near = (dist_sq < r * r - 1e-18) | points_in_polygon(starts[near], polygon)
        overlapping[near] = overlapping_near
        hit = near[overlapping_near]
        distance[hit] = 0.0
        point[hit] = closest[overlapping_near]
        normal[hit] = normals[edge_index[overlapping_near]]

    in_contact = distance <= length
    return ContactFeatures(in_contact=in_contact, point=point, normal=normal, distance=distance,
                           overlapping_start=overlapping, length=length)
