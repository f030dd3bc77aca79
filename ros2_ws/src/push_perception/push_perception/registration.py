"""Rigid registration of two object masks: the planar motion that maps one onto the other.

Translation is the VCOM change (the pose convention of docs/contracts.md: the object
frame's origin is the VCOM); rotation is about the VCOM of `mask_from` and is the one
free parameter fitted.

Why contours and not pixel IoU: a pixel is 2.3-4.7 mm on our table and a small object
only ~10 px across, so a 1 degree rotation moves its boundary by a tenth of a pixel;
the IoU of binary masks is a staircase in the angle at that scale. Instead both masks
are turned into sub-pixel contours (features.mask_contour) and, for each candidate
angle, the rotated points of one contour are compared with the other contour as a
continuous polygon (exact point-to-segment distances), in both directions. The cost is
smooth in the angle, so after a coarse search (every `coarse_step`) a finer grid and a
parabola refine the best candidates to ~0.01 degree; what remains is the quantisation
noise of the masks themselves (measured in tests/perception/test_registration.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .camera import DEFAULT_PLANE_Z, CameraModel
from .features import mask_contour, mask_vcom_and_area
from .geometry import (cyclic_next, cyclic_previous, polygon_edges, resample_closed_polyline,
                       squared_distance_to_segments, wrap_angle)

#: Contour sampling and simplification (pixels) of the fine and the coarse level.
_FINE_SPACING_PX = 0.5
_FINE_SIMPLIFY_PX = 0.1
_COARSE_SPACING_PX = 1.5
_COARSE_SIMPLIFY_PX = 0.3
#: Point-to-contour distances are capped at this many pixels, so a part of the mask
#: hidden by the pusher or a stray region cannot dominate the fit.
_ROBUST_CAP_PX = 3.0
#: How many coarse local minima are refined (a near-symmetric shape has several).
_REFINED_CANDIDATES = 4
#: ... and only those whose coarse cost is within this factor of the best one.
_CANDIDATE_COST_RATIO = 2.0
#: Samples of the refinement grid over +-1 coarse step (0.5 degree apart by default).
_REFINE_SAMPLES = 9


@dataclass(frozen=True)
class _CentredShape:
    """A contour relative to its mask's VCOM: boundary samples and polygon edges."""

    points: np.ndarray  # (P, 2) boundary samples
    edge_starts: np.ndarray  # (K, 2) polygon
    edge_vectors: np.ndarray

    @classmethod
    def from_contour(cls, contour: np.ndarray, spacing: float) -> "_CentredShape":
        starts, vectors = polygon_edges(contour)
        return cls(resample_closed_polyline(contour, spacing), starts, vectors)


@dataclass(frozen=True)
class MaskShape:
    """A mask reduced to what registration compares, at a coarse and a fine level.

    The coarse level (sparser samples, simplified polygon) makes the search over tens
    of angles ~10x cheaper; the fine level decides the final angle. A tracker keeps
    its reference mask's shape (`register_shapes`) instead of outlining it every frame.
    """

    vcom: np.ndarray
    pixel_m: float  # mean side of a pixel on the plane, metres
    coarse: _CentredShape
    fine: _CentredShape

    @classmethod
    def from_mask(cls, mask, camera: CameraModel, plane_z: float = DEFAULT_PLANE_Z) -> "MaskShape":
        vcom, area = mask_vcom_and_area(mask, camera, plane_z)
        pixel_m = float(np.sqrt(area / np.count_nonzero(mask)))
        contour = mask_contour(mask, camera, plane_z, simplify_px=_FINE_SIMPLIFY_PX) - vcom
        simplified = cv2.approxPolyDP(contour.astype(np.float32).reshape(-1, 1, 2),
                                      _COARSE_SIMPLIFY_PX * pixel_m, closed=True).reshape(-1, 2)
        if len(simplified) < 3:
            simplified = contour
        return cls(vcom, pixel_m,
                   _CentredShape.from_contour(simplified.astype(float), _COARSE_SPACING_PX * pixel_m),
                   _CentredShape.from_contour(contour, _FINE_SPACING_PX * pixel_m))


def _rotate(points: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(A, P, 2): points (P, 2) rotated by each of (A,) angles."""
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    x, y = points[:, 0][None, :], points[:, 1][None, :]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


class _AlignmentCost:
    """Symmetric, capped mean squared contour distance as a function of the angle."""

    def __init__(self, source: _CentredShape, target: _CentredShape, cap: float):
        self.source, self.target, self.cap_sq = source, target, cap * cap

    def __call__(self, angles) -> np.ndarray:
        angles = np.atleast_1d(np.asarray(angles, dtype=float))
        forward = squared_distance_to_segments(_rotate(self.source.points, angles),
                                               self.target.edge_starts, self.target.edge_vectors)
        backward = squared_distance_to_segments(_rotate(self.target.points, -angles),
                                                self.source.edge_starts, self.source.edge_vectors)
        return (np.minimum(forward, self.cap_sq).mean(axis=1)
                + np.minimum(backward, self.cap_sq).mean(axis=1))


def _refine_all(cost, intervals, samples: int = _REFINE_SAMPLES):
    """Minimise a smooth 1-D cost on each [low, high] of `intervals`: a dense grid on
    each, then a parabola through the best sample and its neighbours. The grids of all
    intervals are one vectorised cost call and their parabola vertices one more (each
    angle's cost does not depend on the others evaluated with it): per call the numpy
    overhead, not the arithmetic, is most of the time at these sizes. Returns
    [(argmin, min)] in the order of `intervals`."""
    grids = np.array([np.linspace(low, high, samples) for low, high in intervals])
    values = cost(grids.reshape(-1)).reshape(grids.shape)
    refined, vertices = [], []
    for angles, row in zip(grids, values):
        best = int(np.argmin(row))
        refined.append((float(angles[best]), float(row[best])))
        if 0 < best < samples - 1:
            v0, v1, v2 = row[best - 1:best + 2]
            curvature = v0 - 2.0 * v1 + v2
            if curvature > 0:
                offset = 0.5 * (v0 - v2) / curvature  # in grid steps, within (-1, 1)
                vertices.append((len(refined) - 1, angles[best] + offset * (angles[1] - angles[0])))
    if vertices:
        at_vertices = cost(np.array([angle for _, angle in vertices]))
        for (index, angle), value in zip(vertices, at_vertices):
            refined[index] = (angle, float(value))
    return refined


def _check_arguments(initial, max_rotation: float, coarse_step: float) -> float:
    initial = np.asarray(initial, dtype=float).reshape(-1)
    if initial.shape != (3,) or not np.all(np.isfinite(initial)):
        raise ValueError(f"initial must be 3 finite numbers (dx, dy, dtheta), got {initial!r}")
    if not 0 < max_rotation <= np.pi:
        raise ValueError(f"max_rotation must be in (0, pi] radians, got {max_rotation}")
    if not 0 < coarse_step <= np.pi / 8:
        raise ValueError(f"coarse_step must be in (0, pi/8] radians, got {coarse_step}")
    return float(initial[2])


def register_masks(mask_from, mask_to, camera: CameraModel, initial=(0.0, 0.0, 0.0),
                   max_rotation: float = np.pi / 4, plane_z: float = DEFAULT_PLANE_Z,
                   coarse_step: float = np.deg2rad(2.0), symmetry_tolerance: float = 0.1):
    """Planar motion (dx, dy, dtheta) in `table` that takes `mask_from` onto `mask_to`.

    dtheta is the counter-clockwise rotation about the VCOM of `mask_from`, searched
    within [initial_dtheta - max_rotation, initial_dtheta + max_rotation] (use
    max_rotation=pi for a full search, e.g. to register a goal mask); (dx, dy) is the
    VCOM change, so the dx, dy of `initial` are not used. For a full search of a
    (near-)symmetric shape, the minima whose cost is within `symmetry_tolerance`
    (relative) of the best are treated as equivalent and the one closest to
    initial_dtheta wins, so symmetric shapes do not flip between equivalent answers.
    """
    return register_shapes(MaskShape.from_mask(mask_from, camera, plane_z), MaskShape.from_mask(mask_to, camera, plane_z),
                           initial, max_rotation, coarse_step, symmetry_tolerance)


def register_shapes(source: MaskShape, target: MaskShape, initial=(0.0, 0.0, 0.0), max_rotation: float = np.pi / 4,
                    coarse_step: float = np.deg2rad(2.0), symmetry_tolerance: float = 0.1):
    """`register_masks` of two masks already reduced to their `MaskShape`s."""
    centre = _check_arguments(initial, max_rotation, coarse_step)
    if not symmetry_tolerance >= 0:
        raise ValueError(f"symmetry_tolerance must be >= 0, got {symmetry_tolerance}")
    cap = _ROBUST_CAP_PX * source.pixel_m
    coarse_cost = _AlignmentCost(source.coarse, target.coarse, cap)
    cost = _AlignmentCost(source.fine, target.fine, cap)

    full_circle = max_rotation >= np.pi - 1e-9
    count = int(np.ceil(max_rotation / coarse_step))
    if full_circle:
        angles = centre + np.arange(-count, count) * (np.pi / count)  # no duplicate of +pi
        step = np.pi / count
    else:
        angles = centre + np.linspace(-max_rotation, max_rotation, 2 * count + 1)
        step = max_rotation / count
    costs = coarse_cost(angles)

    # Local minima of the coarse cost (cyclic for the full circle), best first.
    left = cyclic_previous(costs) if full_circle else np.concatenate([[np.inf], costs[:-1]])
    right = cyclic_next(costs) if full_circle else np.concatenate([costs[1:], [np.inf]])
    minima = np.flatnonzero((costs <= left) & (costs <= right))
    minima = minima[np.argsort(costs[minima])][:_REFINED_CANDIDATES]
    # Only minima that could still win after refinement are worth refining.
    minima = minima[costs[minima] <= _CANDIDATE_COST_RATIO * costs[minima[0]]]

    low_bound, high_bound = (-np.inf, np.inf) if full_circle else (centre - max_rotation, centre + max_rotation)
    refined = _refine_all(cost, [(max(angles[index] - step, low_bound), min(angles[index] + step, high_bound))
                                 for index in minima])
    best_cost = min(value for _, value in refined)
    equivalent = [angle for angle, value in refined if value <= best_cost * (1.0 + symmetry_tolerance)]
    dtheta = min(equivalent, key=lambda angle: abs(wrap_angle(angle - centre)))
    if full_circle:
        dtheta = centre + wrap_angle(dtheta - centre)
    dx, dy = target.vcom - source.vcom
    return float(dx), float(dy), float(dtheta)
