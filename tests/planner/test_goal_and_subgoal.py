"""Goal.validate names the bad field; sub-goals are the target clipped to one step of each."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from push_planner.episode import MAX_SAMPLES, Goal, Mode
from push_planner.planner import PlannerConfig, subgoal_change

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("changes, field", [
    ({"target_xy": (NAN, 0.0)}, "target_position"),
    ({"target_xy": (0.0, -INF)}, "target_position"),
    ({"target_rotation": NAN}, "target_rotation"),
    ({"position_tolerance": INF}, "position_tolerance"),      # inf > 0: only the finiteness check catches it
    ({"orientation_tolerance": NAN}, "orientation_tolerance"),
    ({"target_xy": (0.31, 0.0)}, "target_position"),
    ({"target_xy": (0.0, -0.45)}, "target_position"),
    ({"mode": Mode.TRANSLATE, "target_xy": (0.5, 0.5)}, "target_position"),
    ({"target_rotation": 3.5}, "target_rotation"),
    ({"position_tolerance": 0.0}, "position_tolerance"),
    ({"position_tolerance": -0.01}, "position_tolerance"),
    ({"orientation_tolerance": 0.0}, "orientation_tolerance"),
    ({"max_steps": 0}, "max_steps"),
    ({"num_samples": 0}, "num_samples"),
    ({"num_samples": MAX_SAMPLES + 1}, "num_samples"),
])
def test_validate_rejects_naming_the_field(changes, field):
    goal = dataclasses.replace(Goal(), **changes)
    with pytest.raises(ValueError, match=rf"^{field}:"):
        goal.validate()


@pytest.mark.parametrize("changes", [
    {},
    {"target_xy": (0.3, -0.3)},                                # the table edge is on the table
    {"num_samples": 1}, {"num_samples": MAX_SAMPLES}, {"max_steps": 1},
    {"target_rotation": -math.pi},
    {"mode": Mode.ROTATE, "target_xy": (5.0, 5.0)},            # ROTATE ignores the position
])
def test_validate_accepts_the_limits(changes):
    dataclasses.replace(Goal(), **changes).validate()


CONFIG = PlannerConfig()
STEP, TURN = CONFIG.subgoal_translation, CONFIG.subgoal_rotation


def test_subgoal_is_clipped_to_one_step_of_each():
    assert STEP == pytest.approx(0.025) and TURN == pytest.approx(math.radians(17))
    vcom, target = np.array([0.05, -0.02]), np.array([-0.10, 0.18])
    dx, dy, dtheta = subgoal_change(vcom, 0.3, target, 0.3 + math.pi, CONFIG)
    assert math.hypot(dx, dy) == pytest.approx(STEP, abs=1e-12)
    direction = (target - vcom) / np.linalg.norm(target - vcom)
    assert np.allclose(np.array([dx, dy]) / STEP, direction, atol=1e-12)    # straight toward the target
    assert dtheta == pytest.approx(TURN, abs=1e-12)
    assert subgoal_change(vcom, 0.3, target, 0.3 - 2.0, CONFIG)[2] == pytest.approx(-TURN, abs=1e-12)


def test_subgoal_is_exact_when_closer_than_a_step():
    vcom = (0.1, 0.1)
    dx, dy, dtheta = subgoal_change(vcom, 1.0, (0.112, 0.095), 1.0 + math.radians(-12), CONFIG)
    assert (dx, dy, dtheta) == pytest.approx((0.012, -0.005, math.radians(-12)), abs=1e-12)
    assert subgoal_change(vcom, 1.0, vcom, 1.0, CONFIG) == (0.0, 0.0, 0.0)


def test_subgoal_turns_the_short_way_round():
    # From -3 rad to +3 rad is -0.28 rad the short way (not +6 rad, which would clip to +17 deg).
    assert subgoal_change((0, 0), -3.0, (0, 0), 3.0, CONFIG)[2] == pytest.approx(6.0 - 2 * math.pi, abs=1e-12)
