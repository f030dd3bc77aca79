"""PCOM refined by what FDE says the pushes so far should have done (library, no rclpy).

PPE's estimate stays ~6-9 mm off after a few pushes (docs/evaluation.md). FDE, given a
PCOM, predicts each executed push's pose change; the PCOM under which its predictions
match the changes perception saw is the one the pushes point at. Over a grid of PCOMs
inside the object's outline, each push so far is scored by FDE's squared error in
units of FDE's own typical error, PPE's estimate adds a Gaussian prior, and the
estimate is the posterior mean (weights exp(-score / 2)).

A PCOM is fixed in the object, so each hypothesis is kept in the object's frame at the
episode's first image (relative to its VCOM, at its tracked yaw) and turned with the
tracked yaw into each push's table axes.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import torch

from push_perception.geometry import points_in_polygon, rotation_matrix, wrap_angle
from push_planner.models.inputs import fde_predict


@dataclasses.dataclass(frozen=True)
class PcomRefinementConfig:
    grid_step: float = 0.002            # m between PCOM hypotheses
    position_sigma: float = 0.005       # m: FDE's typical position error on one push
    orientation_sigma: float = 0.10     # rad (~6 deg): FDE's typical orientation error
    prior_sigma: float = 0.010          # m: how far PPE's estimate is trusted


def _rotate(angle, points):
    """(n, 2) points turned counter-clockwise by `angle` about the origin.

    Element by element, not `points @ rotation.T`: a matrix product may fuse its
    multiply-adds and round differently, and the full task's episodes (long stage-1
    pushes) then part from the stored results' (a reproduce --verify at f235f19 matched
    360 of 700 full-task trials); this order gives their bits exactly."""
    (cos, minus_sin), (sin, _) = rotation_matrix(angle)
    points = np.asarray(points, dtype=float)
    return np.column_stack([points[:, 0] * cos + points[:, 1] * minus_sin, points[:, 0] * sin + points[:, 1] * cos])


class PcomRefiner:
    """Keeps one episode's pushes and scores PCOM hypotheses against them with FDE."""

    def __init__(self, fde, config: PcomRefinementConfig = PcomRefinementConfig(), model=None):
        """`fde`: a LoadedModel of kind fde; `model`: what runs its forward pass (default
        fde.model; the planner's ONNX Runtime one, say)."""
        self.config, self.normalizer = config, fde.normalizer
        self.model = model if model is not None else fde.model
        self.hypotheses = None          # (G, 2) object frame at the first image, relative to its VCOM
        self.yaw0 = 0.0
        self.push_scores = []           # per push so far: (G,) FDE's squared error, in its typical errors

    def reset(self, contour, vcom, yaw):
        """New episode at its first image: the grid inside the perceived outline."""
        contour = np.asarray(contour, dtype=float) - np.asarray(vcom, dtype=float)
        local = _rotate(-yaw, contour)
        low, high = local.min(axis=0), local.max(axis=0)
        step = self.config.grid_step
        xs = np.arange(low[0] + step / 2, high[0], step)
        ys = np.arange(low[1] + step / 2, high[1], step)
        grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        inside = points_in_polygon(grid, local)
        self.hypotheses = grid[inside] if inside.any() else np.zeros((1, 2))
        self.yaw0 = float(yaw)
        self.push_scores = []

    @torch.no_grad()
    def add_push(self, fields, yaw, observed):
        """One executed push: `fields`, FDE's inputs but PCOM as the planner builds them
        (TwoStagePlanner.executed_push_fields: table axes, relative to the VCOM before
        it; arrays of one row), the tracked yaw before it, and the pose change
        perception saw (VCOM dx, dy; dyaw). FDE runs here, once per push over the whole
        grid (a push's inputs and the grid never change), so a refinement only sums."""
        cfg, count = self.config, len(self.hypotheses)
        tiled = {name: None if values is None else np.repeat(values, count, axis=0) for name, values in fields.items()}
        predicted = fde_predict(self.model, self.normalizer, pcom_rel=_rotate(yaw - self.yaw0, self.hypotheses),
                                **tiled)
        observed = np.asarray(observed, dtype=float)
        position = np.sum((predicted[:, :2] - observed[:2]) ** 2, axis=1) / cfg.position_sigma ** 2
        orientation = wrap_angle(predicted[:, 2] - observed[2]) ** 2 / cfg.orientation_sigma ** 2
        self.push_scores.append(position + orientation)

    def forget_last_push(self):
        """Drop the newest push from the history (a benchmark replays one step many times)."""
        self.push_scores.pop()

    def refine(self, estimate, vcom, yaw):
        """The refined PCOM (table x, y) now, given PPE's `estimate` and the current
        VCOM and tracked yaw; PPE's estimate itself before any push."""
        if not self.push_scores:
            return np.asarray(estimate, dtype=float)
        now = _rotate(yaw - self.yaw0, self.hypotheses) + np.asarray(vcom, dtype=float)
        prior = np.sum((now - np.asarray(estimate, dtype=float)) ** 2, axis=1) / self.config.prior_sigma ** 2
        score = np.sum(self.push_scores, axis=0) + prior
        weights = np.exp(-0.5 * (score - score.min()))
        return weights @ now / weights.sum()
