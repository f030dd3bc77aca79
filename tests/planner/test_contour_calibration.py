"""ContourCalibration: the perceived contour's offset from the true outline, from where
the executor first felt the object; and run_episode planning with it."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from push_perception.contacts import contact_features
from push_perception.geometry import offset_polygon
from push_planner.contour_calibration import ContourCalibration
from push_planner.episode import Goal, Mode, run_episode
from push_planner.planner import TwoStagePlanner

from planner_support import FakeEnvironment, TARGET_XY, square

RADIUS = 0.0025
PERCEIVED = square((0.0, 0.0), 0.03)            # a mask dilated by 5 mm ...
TRUE = square((0.0, 0.0), 0.025)                # ... of this object


def push_along_x(gap=0.004, length=0.025):
    """A push toward +x that the planner expects to reach the perceived face after `gap`."""
    start = np.array([-0.03 - RADIUS - gap, 0.002])
    return start, start + [length, 0.0]


def felt(start, end, outline=TRUE):
    return float(contact_features(outline, start[None], end[None], RADIUS).distance[0])


def test_a_late_contact_moves_the_estimate_inward_by_the_faces_shift():
    calibration = ContourCalibration(prior=0.0, limit=0.02, pusher_radius=RADIUS)
    start, end = push_along_x()
    assert felt(start, end) == pytest.approx(0.009)
    assert calibration.update(PERCEIVED, start, end, felt(start, end), 0.0) == pytest.approx(-0.005)
    assert calibration.offset == pytest.approx(-0.005)
    # Planned on the corrected contour, the next push meets the object where expected.
    corrected = offset_polygon(PERCEIVED, calibration.offset)
    assert calibration.update(corrected, start, end, felt(start, end), calibration.offset) == pytest.approx(0.0,
                                                                                                        abs=1e-12)
    assert calibration.offset == pytest.approx(-0.005)


def test_a_slanted_face_counts_its_shift_along_the_normal():
    calibration = ContourCalibration(prior=0.0, limit=0.02, pusher_radius=RADIUS)
    start, end = push_along_x()
    turn = math.radians(40)       # the same face, met 40 degrees off its normal
    direction = np.array([math.cos(turn), math.sin(turn)])
    start = np.array([-0.03 - RADIUS - 0.004, -0.01]) - direction * 0.001
    end = start + direction * 0.025
    assert calibration.update(PERCEIVED, start, end, felt(start, end), 0.0) == pytest.approx(-0.005)


def test_the_estimate_is_the_median_and_stays_within_its_limit():
    calibration = ContourCalibration(prior=0.0, limit=0.006, pusher_radius=RADIUS)
    start, end = push_along_x()
    predicted = felt(start, end, PERCEIVED)
    for late in (0.005, 0.005, -0.02):          # the last: a corner met early, an outlier
        calibration.update(PERCEIVED, start, end, predicted + late, 0.0)
    assert calibration.offset == pytest.approx(-0.005)
    for _ in range(3):
        calibration.update(PERCEIVED, start, end, predicted + 0.05, 0.0)
    assert calibration.offset == -0.006


@pytest.mark.parametrize("prior", [0.0, -0.002])
def test_an_early_contact_is_measured_but_never_moves_the_contour_outward(prior):
    # A mask too tight (the true face 5 mm outside): the executor refuses starts on the
    # object instead, and the episode backs off (module docstring).
    calibration = ContourCalibration(prior=prior, limit=0.02, pusher_radius=RADIUS)
    start, end = push_along_x(gap=0.008)
    outside = offset_polygon(PERCEIVED, 0.005)
    assert calibration.update(PERCEIVED, start, end, felt(start, end, outside), 0.0) == pytest.approx(0.005)
    assert calibration.measured == [pytest.approx(0.005)] and calibration.offset == prior


@pytest.mark.parametrize("travel", [None, math.nan])
def test_no_contact_or_no_report_tells_nothing(travel):
    calibration = ContourCalibration(prior=0.001, limit=0.02, pusher_radius=RADIUS)
    start, end = push_along_x()
    assert calibration.update(PERCEIVED, start, end, travel, 0.001) is None
    assert calibration.offset == 0.001 and calibration.measured == []


def test_a_push_that_grazes_the_face_tells_nothing():
    calibration = ContourCalibration(prior=0.0, limit=0.02, pusher_radius=RADIUS)
    start = np.array([-0.0355, 0.04])            # along the top face, toward the corner
    end = start + [0.0, -0.004]
    direction = np.array([0.05, -1.0]) / np.hypot(0.05, 1.0)
    assert calibration.update(PERCEIVED, start, start + direction * 0.025, 0.001, 0.0) is None


class TouchingEnvironment(FakeEnvironment):
    """A fake executor that reports where the pusher meets a true outline `inset` metres
    inside the perceived contour (the object never moves)."""

    def __init__(self, observation, inset):
        super().__init__(observation)
        self.true_outline = offset_polygon(observation.features.contour, -inset)
        self.travel, self.travels = None, []

    def execute(self, start, end):
        self.travel = float(contact_features(self.true_outline, np.asarray(start)[None], np.asarray(end)[None],
                                             RADIUS).distance[0])
        self.travels.append(self.travel)
        return super().execute(start, end)

    def contact_travel(self):
        return self.travel


@pytest.fixture
def observation(scene):
    return scene


@pytest.mark.parametrize("calibrate", [False, True])
def test_an_episode_plans_on_the_contour_its_pushes_measured(planner, observation, calibrate):
    config = dataclasses.replace(planner.config, calibrate_contour=calibrate)
    planner = TwoStagePlanner(planner.bundle, planner.camera, config)
    environment = TouchingEnvironment(observation, inset=0.004)
    goal = Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, max_steps=4, position_tolerance=1e-4,
                orientation_tolerance=1e-4)
    result = run_episode(environment, planner, goal)
    offsets = [step.contour_offset for step in result.steps]
    assert len(offsets) == 4 and offsets[0] == 0.0
    # Each stage-2 push is meant to travel candidate_gap before it meets the object.
    gap = planner.config.candidate_gap
    assert environment.travels[0] > gap + 0.004 - 1e-9       # the true face is 4 mm further along its normal
    if calibrate:
        assert all(-0.008 < offset < -0.002 for offset in offsets[1:]), offsets
        assert environment.travels[1:] == pytest.approx([gap] * 3, abs=0.002)
    else:
        assert offsets == [0.0] * 4
        assert all(travel > gap + 0.004 - 1e-9 for travel in environment.travels[1:])
