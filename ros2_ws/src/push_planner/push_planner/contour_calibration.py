"""How far the perceived outline lies from the object's true one, learnt from touch.

Pushes are planned on the perceived contour: a stage-2 start is snapped to
`candidate_gap` of pusher travel before the contour. A segmentation that is a pixel or
two too loose (3.8 mm a pixel on our table) leaves the true gap several millimetres
longer, and a 2.5 cm push that spends 1 cm reaching the object moves it 40 % less than
FDE expects: on the dev split, masks dilated by 2 px took the proposed model to 0.35,
and planning on the contour moved 7.6 mm inward (the true offset, known there) brought
it back to 0.96 (docs/evaluation.md, "A segmentation that is too loose").

A robot does not know the offset, but its executor can tell where the pusher first met
the object (a force sensor; the simulator's contact normal force). Each executed push
then measures it: the travel to contact on the contour planned on, against the travel
the executor reports, converted to a shift of the outline along the contacted face's
normal. The estimate is the median of the shifts measured so far in the episode (a
push that met a corner, or the object already turning, gives an outlier), added to
the offset the pushes were planned with.

It only ever moves the contour inward from the configured offset: for a segmentation
too loose. One too tight (an eroded mask) puts starts on the object, which the executor
refuses and the episode backs off from (refused_push_back_off); on the dev split the
calibrated outward offsets were found well (+3.9 mm at 1 px, +8.5 mm at 2 px) but cost
3-7 of 140 trials and 1-2.5 stage-2 pushes at the eroded levels, and the true offset
(+7.6 mm at 2 px) had gained nothing there either (docs/evaluation.md).
"""
from __future__ import annotations

import math
import statistics

import numpy as np

from push_perception.contacts import contact_features

#: Pushes whose line meets the contacted face at a grazing angle (|normal . direction|
#: below this) say little about the face's position along its normal; not used.
MIN_FACING = 0.3


class ContourCalibration:
    """The episode's estimate of the outward offset (m) that moves the perceived contour
    onto the true outline, at most `prior` (inward only: module docstring); `offset` is
    the prior until a push has measured it."""

    def __init__(self, prior: float, limit: float, pusher_radius: float):
        self.prior = prior          # the configured offset: the estimate never goes beyond it
        self.limit = limit          # |offset| never beyond this (PlannerConfig's range)
        self.pusher_radius = pusher_radius
        self.measured = []          # implied offset of each informative push
        self.offset = prior         # until a push has measured it

    def update(self, planning_contour, start, end, contact_travel, offset_used):
        """Take one executed push: planned on `planning_contour` (the perceived contour
        moved by `offset_used`), from `start` to `end`, and the executor's travel to the
        first contact (None: it cannot tell; NaN: no contact). Returns the shift this
        push implied, or None if it told nothing."""
        if contact_travel is None or not math.isfinite(contact_travel):
            return None
        start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        predicted = contact_features(planning_contour, start[None], end[None], self.pusher_radius)
        if predicted.overlapping_start[0] or not math.isfinite(predicted.distance[0]):
            return None
        direction = (end - start) / max(float(np.linalg.norm(end - start)), 1e-12)
        facing = abs(float(np.dot(predicted.normal[0], direction)))
        if facing < MIN_FACING:
            return None
        # The true face lies this much beyond the planned one (negative: inside it); the
        # push reached it `contact_travel - predicted` later along its line.
        shift = -(contact_travel - float(predicted.distance[0])) * facing
        self.measured.append(offset_used + shift)
        self.offset = float(min(self.prior, np.clip(statistics.median(self.measured), -self.limit, self.limit)))
        return shift
