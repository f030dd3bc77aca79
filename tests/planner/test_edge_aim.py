"""Near the table edge (PlannerConfig.stage2_edge_clearance, stage1_short_push_band):
stage 2's aim moved in from the edge and stage 1's pushes kept short, checked against
geometry recomputed here and against what an episode executes."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from push_planner.episode import Goal, Mode, Stage, run_episode
from push_planner.planner import PlannerConfig, TwoStagePlanner, edge_safe_aim

from planner_support import FakeEnvironment, square

TABLE = PlannerConfig().table_half_size


def configured(bundle, planner, **changes):
    return TwoStagePlanner(bundle, planner.camera, dataclasses.replace(planner.config, **changes))


def test_the_aim_is_the_target_where_an_object_there_could_turn_on_the_table():
    contour = square((0.0, 0.0), 0.02)                  # reaches 2.83 cm from its centre
    assert edge_safe_aim((0.1, -0.2), (0.0, 0.0), (0.01, 0.0), contour, TABLE, 0.02, 0.03) == (0.1, -0.2)


def test_the_aim_moves_in_until_the_pcom_keeps_its_clearance_in_any_orientation():
    contour = square((0.05, 0.05), 0.01)                # reach 1.41 cm: the PCOM's 4 cm decide
    vcom, pcom = (0.05, 0.05), (0.05, 0.09)             # PCOM 2 cm from the VCOM
    aim = edge_safe_aim((0.28, 0.1), vcom, pcom, contour, TABLE, 0.02, 0.05)
    limit = TABLE - (0.02 + 0.04)
    assert aim == pytest.approx((limit, 0.1))
    # At the limit, turned any way, the PCOM stays 2 cm inside the table.
    angles = np.linspace(0.0, 2.0 * math.pi, 73)
    assert np.max(aim[0] + 0.04 * np.cos(angles)) == pytest.approx(TABLE - 0.02)


def test_the_aim_keeps_the_outline_on_the_table_and_moves_at_most_max_shift():
    contour = square((0.0, 0.0), 0.04)                  # reach 5.66 cm
    reach = 0.04 * math.sqrt(2.0)
    aim = edge_safe_aim((-0.27, 0.28), (0.0, 0.0), (0.0, 0.0), contour, TABLE, 0.02, 0.05)
    assert aim == pytest.approx((-(TABLE - reach), TABLE - reach))
    # Clipped to a 1 cm move, along the same direction.
    short = np.subtract(edge_safe_aim((-0.27, 0.28), (0.0, 0.0), (0.0, 0.0), contour, TABLE, 0.02, 0.01),
                        (-0.27, 0.28))
    full = np.subtract(aim, (-0.27, 0.28))
    assert np.hypot(*short) == pytest.approx(0.01)
    assert short / np.hypot(*short) == pytest.approx(full / np.hypot(*full))


def test_the_planner_aims_at_the_target_itself_unless_configured(bundle, planner):
    contour, vcom, pcom = square((0.25, 0.0), 0.02), (0.25, 0.0), (0.26, 0.0)
    assert planner.config.stage2_edge_clearance is None
    assert planner.stage2_aim((0.28, 0.0), vcom, pcom, contour) == (0.28, 0.0)
    edged = configured(bundle, planner, stage2_edge_clearance=0.02)
    assert edged.stage2_aim((0.28, 0.0), vcom, pcom, contour) == pytest.approx((TABLE - 0.03, 0.0))


def test_stage1_pushes_long_unless_the_outline_reaches_into_the_band(bundle, planner):
    banded = configured(bundle, planner, stage1_short_push_band=0.02)
    inside, reaching = square((0.25, 0.0), 0.025), square((0.26, 0.0), 0.025)     # to 0.275 and 0.285
    assert banded.stage1_long_pushes(inside) and not banded.stage1_long_pushes(reaching)
    assert planner.stage1_long_pushes(reaching)          # off: the paper's planner


class RecordingPlanner(TwoStagePlanner):
    """Records what the episode asks of the planner."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.greedy_calls, self.targets = [], []

    def greedy_push(self, *args, **kwargs):
        self.greedy_calls.append(kwargs.get('long_pushes', True))
        return super().greedy_push(*args, **kwargs)

    def choose_push(self, mask, features, yaw, pcom, target_xy, *args, **kwargs):
        self.targets.append(tuple(target_xy))
        return super().choose_push(mask, features, yaw, pcom, target_xy, *args, **kwargs)


def test_an_episode_passes_the_band_and_the_aim_to_the_planner(bundle, planner, scene):
    """With the band wider than the whole table every stage-1 push is short; with a
    clearance that no target allows, stage 2 aims max_shift in from the target, while
    the stop and the result are judged against the target itself."""
    vcom = scene.features.vcom
    target = (0.25, vcom[1])
    goal = Goal(target_xy=target, mode=Mode.FULL, max_steps=1, num_samples=10)
    recording = RecordingPlanner(bundle, planner.camera, dataclasses.replace(
        planner.config, stage1_max_steps=2, stage1_short_push_band=TABLE, stage2_edge_clearance=TABLE,
        stage2_edge_max_shift=0.01))
    steps = []
    result = run_episode(FakeEnvironment(scene, estimated=vcom), recording, goal, seed=0, on_step=steps.append)
    assert [s.stage for s in steps][:2] == [Stage.GREEDY, Stage.GREEDY]
    assert recording.greedy_calls[:2] == [False, False]
    # (every limit is 0 then: the aim heads 1 cm from the target toward the table's centre)
    aim = np.asarray(target) * (1.0 - 0.01 / np.hypot(*target))
    assert recording.targets and all(t == pytest.approx(tuple(aim)) for t in recording.targets)
    assert not result.success and 'not within tolerance' in result.message
