"""Small planar-geometry primitives shared by the perception modules (numpy only)."""
from __future__ import annotations

import numpy as np


def wrap_angle(angle):
    """Wrap angles (radians, scalar or array) to (-pi, pi]."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped == -np.pi, np.pi, wrapped)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def rotation_matrix(theta: float) -> np.ndarray:
    """2x2 counter-clockwise rotation by theta radians."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def rigid_transform_matrix(dx: float, dy: float, dtheta: float, about_xy) -> np.ndarray:
    """3x3 homogeneous matrix: rotate by dtheta about `about_xy`, then translate (dx, dy)."""
    about = np.asarray(about_xy, dtype=float).reshape(2)
    rotation = rotation_matrix(dtheta)
    matrix = np.eye(3)
    matrix[:2, :2] = rotation
    matrix[:2, 2] = about - rotation @ about + np.array([dx, dy])
    return matrix


def cyclic_next(values: np.ndarray) -> np.ndarray:
    """values[(i + 1) % K] for each i along the first axis: np.roll(values, -1, axis=0),
    the same values at a sixth of its cost on the few-vertex polygons the planner
    checks its 50 candidates against, several times a decision."""
    return np.concatenate((values[1:], values[:1]))


def cyclic_previous(values: np.ndarray) -> np.ndarray:
    """values[(i - 1) % K] for each i along the first axis: np.roll(values, 1, axis=0)."""
    return np.concatenate((values[-1:], values[:-1]))


def signed_area(polygon: np.ndarray) -> float:
    """Shoelace signed area of a (K, 2) polygon (positive when counter-clockwise)."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, cyclic_next(y)) - np.dot(cyclic_next(x), y))


def polygon_edges(polygon: np.ndarray):
    """Edges of a closed (K, 2) polygon: start points (K, 2) and edge vectors (K, 2)."""
    return polygon, cyclic_next(polygon) - polygon


def right_unit_normals(vectors: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(K, 2) unit vectors at right angles to (K, 2) nonzero vectors of lengths (K,), to
    their right: for the edge vectors of a counter-clockwise polygon, its outward edge
    normals. The lengths are the caller's, who has them already."""
    tangents = vectors / lengths[:, None]
    return np.column_stack([tangents[:, 1], -tangents[:, 0]])


def offset_polygon(polygon: np.ndarray, distance: float, max_miter: float = 4.0) -> np.ndarray:
    """The (K, 2) simple polygon with every edge moved `distance` metres outward
    (inward if negative), in the polygon's own orientation; each vertex is where its two
    moved edges meet, at most `max_miter` x |distance| from where it was (a sharp
    corner is cut short there, not sent far out). For offsets small against the
    polygon's edges, as a segmentation's pixel or two against an object's outline."""
    polygon = np.asarray(polygon, dtype=float)
    if distance == 0:
        return polygon.copy()
    orientation = 1.0 if signed_area(polygon) > 0 else -1.0
    _, edges = polygon_edges(polygon)
    normals = orientation * right_unit_normals(edges, np.linalg.norm(edges, axis=1))   # outward
    before, after = cyclic_previous(normals), normals      # the edges into and out of each vertex
    # The corner moves along the bisector to where both moved edges pass: (n1 + n2) / (1 + n1.n2).
    miter = (before + after) / np.maximum(1.0 + np.einsum("ij,ij->i", before, after), 1e-12)[:, None]
    length = np.linalg.norm(miter, axis=1)
    miter *= np.minimum(1.0, max_miter / np.maximum(length, 1e-12))[:, None]
    return polygon + distance * miter


def resample_closed_polyline(polygon: np.ndarray, spacing: float) -> np.ndarray:
    """Points spaced `spacing` apart (arc length) along a closed polygon's boundary.

    Uniform arc-length sampling weights every part of the boundary equally, whatever
    the vertex density of the polygon it came from.
    """
    starts, vectors = polygon_edges(polygon)
    lengths = np.linalg.norm(vectors, axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    perimeter = cumulative[-1]
    count = max(int(np.ceil(perimeter / spacing)), 8)
    s = np.arange(count) * (perimeter / count)
    edge = np.clip(np.searchsorted(cumulative, s, side="right") - 1, 0, len(polygon) - 1)
    fraction = (s - cumulative[edge]) / np.maximum(lengths[edge], 1e-15)
    return starts[edge] + fraction[:, None] * vectors[edge]


def closest_points_on_segments(points: np.ndarray, starts: np.ndarray, vectors: np.ndarray,
                               max_elements: int = 1 << 20):
    """For every point (..., 2), the closest point on the nearest of K segments.

    Segments are starts[k] + t * vectors[k], t in [0, 1]. Returns (squared distance
    (...), closest point (..., 2), segment index (...)). Broadcasts the points against
    a chunk of segments at a time (one numpy pass per chunk, not per segment), keeping
    temporaries under `max_elements`.
    """
    flat = points.reshape(-1, 2)
    best = np.full(len(flat), np.inf)
    closest = np.zeros_like(flat)
    index = np.zeros(len(flat), dtype=int)
    lengths_sq = np.maximum(np.einsum("ij,ij->i", vectors, vectors), 1e-30)
    chunk = max(1, max_elements // max(len(flat), 1))
    rows = np.arange(len(flat))
    for first in range(0, len(starts), chunk):
        start, vector = starts[first:first + chunk], vectors[first:first + chunk]
        rel_x = flat[:, 0:1] - start[:, 0]
        rel_y = flat[:, 1:2] - start[:, 1]
        t = (rel_x * vector[:, 0] + rel_y * vector[:, 1]) / lengths_sq[first:first + chunk]
        np.clip(t, 0.0, 1.0, out=t)
        rel_x -= t * vector[:, 0]
        rel_y -= t * vector[:, 1]
        dist_sq = rel_x * rel_x + rel_y * rel_y
        nearest = dist_sq.argmin(axis=1)
        nearest_sq = dist_sq[rows, nearest]
        better = nearest_sq < best
        best[better] = nearest_sq[better]
        index[better] = first + nearest[better]
        closest[better] = start[nearest[better]] + t[rows, nearest][better, None] * vector[nearest[better]]
    shape = points.shape[:-1]
    return best.reshape(shape), closest.reshape(points.shape), index.reshape(shape)


def squared_distance_to_segments(points: np.ndarray, starts: np.ndarray, vectors: np.ndarray,
                                 max_elements: int = 1 << 20) -> np.ndarray:
    """Squared distance from every point (..., 2) to the nearest of K segments.

    The same numbers as `closest_points_on_segments(...)[0]` (the same operations in the
    same order), at about half its cost: no closest points or indices, and the chunk's
    temporaries are reused. Registration evaluates it for thousands of points at tens
    of angles per image, most of perception's time per frame. The temporaries are
    (segments, points): the minimum over segments is then an element-wise minimum of
    long rows, where numpy is fast, not a reduction along rows of a few tens.
    """
    flat = points.reshape(-1, 2)
    best = np.full(len(flat), np.inf)
    lengths_sq = np.maximum(np.einsum("ij,ij->i", vectors, vectors), 1e-30)
    chunk = max(1, max_elements // max(len(flat), 1))
    x, y = flat[:, 0], flat[:, 1]
    for first in range(0, len(starts), chunk):
        start, vector = starts[first:first + chunk], vectors[first:first + chunk]
        vector_x, vector_y = vector[:, 0:1], vector[:, 1:2]
        rel_x = x - start[:, 0:1]
        rel_y = y - start[:, 1:2]
        t = rel_x * vector_x
        scratch = np.multiply(rel_y, vector_y)
        t += scratch
        t /= lengths_sq[first:first + chunk, None]
        np.clip(t, 0.0, 1.0, out=t)
        rel_x -= np.multiply(t, vector_x, out=scratch)
        rel_y -= np.multiply(t, vector_y, out=scratch)
        rel_x *= rel_x
        rel_y *= rel_y
        rel_x += rel_y
        np.minimum(best, rel_x.min(axis=0), out=best)
    return best.reshape(points.shape[:-1])


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(N,) bool: which of (N, 2) points lie inside a (K, 2) polygon (even-odd crossing rule).

    One (N, K) numpy pass over all edges (the planner calls this for every candidate
    push of every step)."""
    points, polygon = np.asarray(points, dtype=float), np.asarray(polygon, dtype=float)
    x, y = points[:, 0:1], points[:, 1:2]
    x0, y0 = polygon[:, 0], polygon[:, 1]
    x1, y1 = cyclic_next(x0), cyclic_next(y0)
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    crossings = np.count_nonzero(straddles & (x < x_cross), axis=1)
    return (crossings % 2).astype(bool)
