"""Pushes proposed without a model: uniform around the perceived contour.

The data collector's random pushes (paper §IV) and the Push-Net-style baseline of the
evaluation (uniform candidates + FDE's choice) draw from this one sampler, so "a random
push" means the same in the dataset and in the baseline.
"""
from __future__ import annotations

import math

import numpy as np

from push_common.protocol import PUSH_LENGTH
from push_common.workspace import PUSHER_RADIUS

APPROACH_ANGLE = math.radians(60)    # push direction within this of the inward normal
GAP_RANGE = (0.001, 0.012)           # m between pusher disc and contour at the start
START_MARGIN = 0.002                 # m added to the gap, so a start never grazes the outline


def contour_pushes(contour, count, rng, push_length=PUSH_LENGTH, approach_angle=APPROACH_ANGLE,
                   gap_range=GAP_RANGE, pusher_radius=PUSHER_RADIUS):
    """(starts, ends), each (count, 2): pushes aimed at points drawn uniformly along the
    counter-clockwise `contour`, heading into the object within `approach_angle` of the
    inward normal there, starting a random gap before the contour.

    Uniform contact points cover pushes near corners and edges (which rotate) as well as
    pushes through the middle (which translate). Draws, in this order: the points, the
    angles, the gaps (`count` numbers each).
    """
    contour = np.asarray(contour, dtype=float)
    closed = np.vstack([contour, contour[:1]])
    edges = np.diff(closed, axis=0)
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    where = rng.uniform(0, cumulative[-1], size=count)
    edge = np.minimum(np.searchsorted(cumulative, where, side='right') - 1, len(edges) - 1)
    safe_length = np.maximum(lengths[edge], 1e-12)
    point = closed[edge] + edges[edge] * ((where - cumulative[edge]) / safe_length)[:, None]
    outward = np.stack([edges[edge, 1], -edges[edge, 0]], axis=1) / safe_length[:, None]
    angle = np.arctan2(-outward[:, 1], -outward[:, 0]) + rng.uniform(-approach_angle, approach_angle, size=count)
    direction = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    gap = rng.uniform(gap_range[0], gap_range[1], size=count)
    starts = point - direction * (gap + pusher_radius + START_MARGIN)[:, None]
    return starts, starts + direction * push_length
