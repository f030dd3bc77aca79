"""Object shapes as 2D polygons, their validation, scaling and convex decomposition.

Every shape is a simple polygon given counter-clockwise in its own object frame, in
metres, with the origin at the polygon's area centroid (the VCOM of its top face, see
docs/contracts.md). Objects are these polygons extruded to a prism.

Two disjoint sets ship with the package:

* ``TRAINING_SHAPES`` (9): the shapes the dataset is collected on (the paper's Fig. 5
  has nine training objects);
* ``NOVEL_SHAPES`` (7, ``object1`` .. ``object7``): never seen in training, used to
  evaluate (the paper's Tables I-III), areas 14-60 cm^2: the evaluation's TEST split,
  run to report, never to tune (docs/evaluation.md);
* ``DEV_SHAPES`` (7, ``dev_*``): never seen in training either, and not the novel ones:
  the evaluation's development split, on which planner settings are tuned.

No shape has a rotational symmetry, so an object's orientation is observable from its
mask (a square would be ambiguous every 90 degrees, a rectangle every 180).
"""

from __future__ import annotations

from typing import Dict, List

import numpy as np
from shapely.geometry import Polygon

# Limits that validate_polygon enforces, in SI units (m^2, m).
MIN_AREA_M2 = 4e-4     # 4 cm^2: smaller objects are a few pixels in the image.
MAX_AREA_M2 = 200e-4   # 200 cm^2: larger objects hardly move about a 0.6 m table.
MAX_EXTENT_M = 0.2     # bounding-box side; a third of the table.

_CM = 0.01
# Tolerance for "collinear" and "on the boundary" tests, in m^2 (cross products) or m.
_EPS = 1e-12


def polygon_area(poly: np.ndarray) -> float:
    """Signed area (shoelace): positive for counter-clockwise vertices."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid of a simple polygon (not the vertex mean)."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


def simplified(poly) -> np.ndarray:
    """The polygon without repeated and collinear vertices, counter-clockwise.

    Drop repeated and collinear vertices (they do not change the shape but make
    triangulation degenerate) and orient counter-clockwise."""
    poly = np.asarray(poly, dtype=float)
    pts = [p for i, p in enumerate(poly) if np.linalg.norm(p - poly[i - 1]) > 1e-9]
    changed = True
    while changed and len(pts) > 3:
        changed = False
        for i in range(len(pts)):
            a, b, c = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
            if abs(_cross(b - a, c - b)) < _EPS:
                del pts[i]
                changed = True
                break
    out = np.asarray(pts, dtype=float)
    if polygon_area(out) < 0:
        out = out[::-1].copy()
    return out


def _cross(u: np.ndarray, v: np.ndarray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def centred(poly) -> np.ndarray:
    """The polygon counter-clockwise, without redundant vertices, with its area
    centroid moved to the origin."""
    out = simplified(np.asarray(poly, dtype=float))
    return out - polygon_centroid(out)


def validate_polygon(poly) -> np.ndarray:
    """Check that ``poly`` can be an object; return it as a float (K, 2) array.

    Raises ValueError naming the problem and the allowed range: fewer than 3 vertices,
    non-finite values, self-intersection, area outside [4, 200] cm^2, bounding box
    larger than 0.2 m.
    """
    arr = np.asarray(poly, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"polygon: expected an array of shape (K, 2), got {arr.shape}")
    if arr.shape[0] < 3:
        raise ValueError(f"polygon: needs at least 3 vertices, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("polygon: vertices must be finite numbers (got NaN or inf)")
    shp = Polygon(arr)
    if not shp.is_valid:
        raise ValueError("polygon: must be simple (no self-intersection or repeated "
                         "edges); vertices in order around the boundary")
    area = shp.area
    if not MIN_AREA_M2 <= area <= MAX_AREA_M2:
        raise ValueError(
            f"polygon: area {area * 1e4:.2f} cm^2 outside the allowed range "
            f"[{MIN_AREA_M2 * 1e4:.0f}, {MAX_AREA_M2 * 1e4:.0f}] cm^2 (units are metres)")
    extent = float(np.max(arr.max(axis=0) - arr.min(axis=0)))
    if extent > MAX_EXTENT_M:
        raise ValueError(f"polygon: extent {extent:.3f} m exceeds the allowed maximum "
                         f"{MAX_EXTENT_M} m")
    return arr


def scaled(polygon, scale: float = 1.0, aspect: float = 1.0) -> np.ndarray:
    """Scale a polygon for training-time variety: x by ``scale*sqrt(aspect)``, y by
    ``scale/sqrt(aspect)`` (so ``aspect`` changes the ratio of dimensions while
    ``scale`` keeps the area factor ``scale**2``), then re-centre on the centroid."""
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale: must be a finite number > 0, got {scale}")
    if not (np.isfinite(aspect) and aspect > 0):
        raise ValueError(f"aspect: must be a finite number > 0, got {aspect}")
    factors = np.array([scale * np.sqrt(aspect), scale / np.sqrt(aspect)])
    return centred(np.asarray(polygon, dtype=float) * factors)


# --------------------------------------------------------------------------- shapes
# Vertices in centimetres, counter-clockwise; converted and centred below.
_TRAINING_CM = {
    "right_triangle": [(0, 0), (7, 0), (0, 5)],                            # 17.5 cm^2
    "trapezoid": [(0, 0), (7.5, 0), (5.5, 4), (1, 4)],                       # 24
    "l_shape": [(0, 0), (7, 0), (7, 2.5), (2.5, 2.5), (2.5, 6), (0, 6)],     # 26.3
    "t_shape": [(2.7, 0), (5.3, 0), (5.3, 4), (8, 4), (8, 6), (0, 6), (0, 4),
                (2.7, 4)],                                                   # 26.4
    "irregular_pentagon": [(0, 0), (6, 0), (7, 3), (3, 6), (-1, 2.5)],       # 32.3
    "kite": [(0, 0), (3, -2.2), (8, 0), (3, 2.2)],                           # 17.6
    "arrow": [(0, 1), (5, 1), (5, 0), (8, 2), (5, 4), (5, 3), (0, 3)],       # 16
    "house": [(0, 0), (5, 0), (5, 4), (2.5, 6.5), (0, 4)],                   # 26.3
    "irregular_quad": [(0, 0), (7, 1), (6, 5.5), (1, 4)],                    # 25.5
}

_NOVEL_CM = {
    "object1": [(0, 0), (6, 0), (1.5, 4.7)],                                 # 14.1 cm^2
    "object2": [(0, 0), (7, 0), (7, 5), (5, 5), (5, 2), (2, 2), (2, 5),
                (0, 5)],                                                     # 26
    "object3": [(0, 0), (5, -1), (7.5, 1.5), (6, 5), (2, 5.5), (-1, 3)],     # 39
    "object4": [(0, 0), (8, 0), (8, 2.5), (5.5, 2.5), (5.5, 5), (3, 5),
                (3, 7.5), (0, 7.5)],                                         # 41.3
    "object5": [(0, 0), (10, 0), (8.5, 6.5), (1.5, 7.5)],                    # 59.5
    "object6": [(2, 0), (4, 0), (4, 2), (7, 2), (7, 4), (4, 4), (4, 5.5),
                (2, 5.5), (2, 4), (0, 4), (0, 2), (2, 2)],                   # 21
    "object7": [(0, 0), (9, 2.5), (0, 6), (3, 3)],                           # 18
}


# The development split's shapes: the same size range as the novel ones (17-58 cm^2),
# three non-convex, none rotationally symmetric, none a scaled training or novel shape.
_DEV_CM = {
    "dev_wedge": [(0, 0), (8, 0), (8, 1.5), (0, 4)],                         # 22 cm^2
    "dev_thin_triangle": [(0, 0), (9, 1), (2, 4)],                           # 17
    "dev_notched_block": [(0, 0), (8, 0), (8, 5), (5, 5), (4, 3), (3, 5),
                          (0, 5)],                                           # 38
    "dev_hook": [(0, 0), (8, 0), (8, 6), (4, 6), (4, 4.5), (6, 4.5), (6, 3),
                 (0, 3)],                                                    # 33
    "dev_pentagon": [(0, 0), (5, 0), (6, 4), (2.5, 7), (-0.5, 4)],           # 32.8
    "dev_big_quad": [(0, 0), (10, -1), (9, 4.5), (1, 6.5)],                  # 54
    "dev_cross": [(2, 0), (3.5, 0), (3.5, 2), (7, 2), (7, 4), (3.5, 4),
                  (3.5, 5), (2, 5), (2, 4), (0, 4), (0, 2), (2, 2)],         # 18.5
}


def _build(table: Dict[str, list]) -> Dict[str, np.ndarray]:
    return {name: centred(np.asarray(v, float) * _CM) for name, v in table.items()}


TRAINING_SHAPES: Dict[str, np.ndarray] = _build(_TRAINING_CM)
NOVEL_SHAPES: Dict[str, np.ndarray] = _build(_NOVEL_CM)
DEV_SHAPES: Dict[str, np.ndarray] = _build(_DEV_CM)
ALL_SHAPES: Dict[str, np.ndarray] = {**TRAINING_SHAPES, **NOVEL_SHAPES, **DEV_SHAPES}


def get_shape(name: str) -> np.ndarray:
    """The polygon (a copy) of a shipped shape: training, novel or development."""
    try:
        return ALL_SHAPES[name].copy()
    except KeyError:
        raise ValueError(f"shape: unknown name {name!r}; allowed: "
                         f"{sorted(ALL_SHAPES)}") from None


# ------------------------------------------------------------- convex decomposition
def _point_in_triangle(p, a, b, c) -> bool:
    """True if p is inside or on the boundary of the CCW triangle abc."""
    return (_cross(b - a, p - a) >= -_EPS and _cross(c - b, p - b) >= -_EPS
            and _cross(a - c, p - c) >= -_EPS)


def triangulate(poly) -> List[List[int]]:
    """Ear-clipping triangulation of a simple CCW polygon; triangles as vertex indices.

    O(n^3) in the worst case, which is nothing for object outlines of tens of vertices.
    """
    pts = np.asarray(poly, dtype=float)
    remaining = list(range(len(pts)))
    triangles: List[List[int]] = []
    while len(remaining) > 3:
        n = len(remaining)
        for k in range(n):
            ia, ib, ic = remaining[k - 1], remaining[k], remaining[(k + 1) % n]
            a, b, c = pts[ia], pts[ib], pts[ic]
            if _cross(b - a, c - b) <= _EPS:       # reflex or flat vertex: no ear
                continue
            others = (pts[j] for j in remaining if j not in (ia, ib, ic))
            if any(_point_in_triangle(p, a, b, c) for p in others):
                continue
            triangles.append([ia, ib, ic])
            del remaining[k]
            break
        else:  # only reached for a non-simple or degenerate input
            raise ValueError("polygon: triangulation failed; the polygon must be simple")
    triangles.append(remaining)
    return triangles


def _is_convex(pts: np.ndarray) -> bool:
    n = len(pts)
    return all(_cross(pts[i] - pts[i - 1], pts[(i + 1) % n] - pts[i]) >= -_EPS
               for i in range(n))


def _merge(p: List[int], q: List[int]):
    """Merge two CCW index cycles sharing exactly one edge; None if they don't."""
    for i in range(len(p)):
        a, b = p[i], p[(i + 1) % len(p)]
        # The shared edge runs a->b in p and b->a in q.
        for j in range(len(q)):
            if q[j] == b and q[(j + 1) % len(q)] == a:
                # Walk p from b round to a, then q from a round to b (excluding ends).
                p_part = [p[(i + 1 + k) % len(p)] for k in range(len(p))]   # b ... a
                q_part = [q[(j + 1 + k) % len(q)] for k in range(len(q))]   # a ... b
                return p_part + q_part[1:-1]
    return None


def convex_decomposition(poly) -> List[np.ndarray]:
    """Split a simple polygon into convex CCW pieces that exactly tile it.

    Bullet can only simulate convex collision shapes on a moving body, so a non-convex
    object becomes a compound of these pieces. Ear-clipping triangulation followed by
    Hertel-Mehlhorn-style greedy merging: two pieces sharing an edge are merged while
    the union stays convex (at most 4x the optimal number of pieces).
    """
    pts = simplified(np.asarray(poly, dtype=float))
    if _is_convex(pts):
        return [pts]
    pieces = triangulate(pts)
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                cand = _merge(pieces[i], pieces[j])
                if cand is not None and _is_convex(pts[cand]):
                    pieces[i] = cand
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return [simplified(pts[p]) for p in pieces]
