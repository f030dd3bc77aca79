"""PlannerConfig.pcom_edge_margin: the estimated PCOM kept out of a band along the table
edge (stage 1's greedy pushes, stage 2's choice, stage 1's hand-over), checked against
geometry recomputed here."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch

from push_planner.episode import Goal, Mode, Stage, run_episode
from push_planner.planner import PlannerConfig, TwoStagePlanner, edge_intrusion, pcom_after_change

from planner_support import TARGET_ROTATION, TARGET_XY, FakeEnvironment, square

TABLE = PlannerConfig().table_half_size


def with_band(bundle, planner, margin, **changes):
    return TwoStagePlanner(bundle, planner.camera, dataclasses.replace(planner.config, pcom_edge_margin=margin,
                                                                       **changes))


def test_edge_intrusion_sums_what_lies_past_the_limit_on_each_axis():
    points = np.array([[0.0, 0.0], [0.29, -0.1], [-0.31, 0.285], [0.2, -0.3]])
    assert edge_intrusion(points, 0.28) == pytest.approx([0.0, 0.01, 0.03 + 0.005, 0.02])
    assert edge_intrusion((0.1, 0.1), 0.28) == 0.0


def test_pcom_after_change_turns_the_arm_about_the_vcom_and_moves_it_with_the_vcom():
    vcom, pcom = np.array([0.1, 0.2]), np.array([0.13, 0.2])     # PCOM 3 cm along +x
    change = np.array([[0.0, 0.0, math.pi / 2], [0.01, -0.02, 0.0], [0.01, 0.0, math.pi]])
    expected = np.array([[0.1, 0.23], [0.14, 0.18], [0.08, 0.2]])
    assert pcom_after_change(vcom, pcom, change) == pytest.approx(expected, abs=1e-12)


def test_keeps_pcom_off_edge_refuses_only_pushes_that_go_deeper_into_the_band(bundle, planner):
    banded = with_band(bundle, planner, 0.02)        # band: |x| or |y| > 0.28
    inside = np.array([0.25, 0.0])
    assert list(banded.keeps_pcom_off_edge(inside, [[0.27, 0.0], [0.285, 0.0], [0.25, -0.29]])) == [True, False, False]
    # Already 5 mm into the band: out or along it is allowed, deeper is not.
    deep = np.array([0.285, 0.1])
    assert list(banded.keeps_pcom_off_edge(deep, [[0.27, 0.1], [0.285, 0.13], [0.29, 0.1]])) == [True, True, False]
    assert banded.pcom_near_edge(deep) and not banded.pcom_near_edge(inside)
    # Off (the paper's planner): everything passes and nothing is near.
    assert planner.config.pcom_edge_margin is None
    assert planner.keeps_pcom_off_edge(inside, [[0.5, 0.5]]).all() and not planner.pcom_near_edge((0.299, 0.0))


def test_greedy_push_is_shortened_so_that_the_pcom_stays_out_of_the_band(bundle, planner):
    # A 4 cm square at x = 0.2 whose PCOM sits 2 cm toward the edge, pushed toward +x:
    # the centre may go to 0.29 (expected_edge_margin), the PCOM only to 0.27.
    long_cfg = dict(stage1_max_travel=0.06)
    contour, vcom, pcom = square((0.2, 0.0), 0.02), (0.2, 0.0), (0.22, 0.0)
    plain = with_band(bundle, planner, None, **long_cfg).greedy_push(contour, pcom, (0.35, 0.0), 0.3, vcom=vcom)
    banded = with_band(bundle, planner, 0.03, **long_cfg).greedy_push(contour, pcom, (0.35, 0.0), 0.3, vcom=vcom)
    assert plain.subgoal[0] == pytest.approx(0.06)            # 0.2 + 0.06 keeps the centre in
    assert banded.subgoal[0] == pytest.approx(0.03)           # halved: 0.22 + 0.03 = 0.25 <= 0.27
    assert pcom[0] + banded.subgoal[0] <= TABLE - 0.03 + 1e-12


def test_stage2_never_chooses_a_push_expected_to_take_the_pcom_deeper_into_the_band(bundle, planner, scene):
    features = scene.features
    vcom = features.vcom
    pcom = vcom + np.array([0.004, -0.003])
    # A band whose inner limit runs through this PCOM: a candidate expected to move it
    # outward along that axis goes deeper (the tiny test FDE predicts small changes).
    margin = TABLE - float(np.max(np.abs(pcom)))
    banded = with_band(bundle, planner, margin)
    decide = lambda p: p.choose_push(scene.mask, features, scene.pose[2], pcom, TARGET_XY,
                                     scene.pose[2] + TARGET_ROTATION, 50, torch.Generator().manual_seed(3))
    plain, decision = decide(planner), decide(banded)
    # The same candidates and predictions (the band draws nothing at random) ...
    assert np.array_equal(plain.candidates, decision.candidates)
    assert np.allclose(plain.predicted, decision.predicted)
    after = pcom_after_change(vcom, pcom, decision.predicted)
    limit = TABLE - margin
    deeper = edge_intrusion(after, limit) > edge_intrusion(pcom, limit) + 1e-9
    assert deeper[decision.valid].any() and not deeper[decision.valid].all()
    # ... and the choice is the best-scoring valid push among those that do not go deeper.
    cfg = banded.config
    scale = np.array([cfg.score_translation_scale, cfg.score_translation_scale, cfg.subgoal_rotation])
    error = np.sum(((decision.predicted - np.array(decision.subgoal)) / scale) ** 2, axis=1)
    error[np.any(np.abs(vcom + decision.predicted[:, :2]) > TABLE - cfg.expected_edge_margin, axis=1)] = np.inf
    error[~decision.valid | deeper] = np.inf
    assert decision.chosen == int(np.argmin(error))
    assert not deeper[decision.chosen]


def test_stage1_hands_over_to_stage2_once_the_estimated_pcom_is_in_the_band(bundle, planner, scene):
    """Far from the target (stage 1's ground) but with the estimated PCOM in the band:
    the first push is stage 2's. Without the band it is stage 1's."""
    vcom = scene.features.vcom
    goal = Goal(target_xy=(vcom[0] - 0.2, vcom[1]), mode=Mode.FULL, max_steps=1, num_samples=10)
    estimated = (TABLE - 0.005, vcom[1])          # PPE's estimate 5 mm from the edge
    stages = {}
    for name, margin in (('plain', None), ('banded', 0.02)):
        environment = FakeEnvironment(scene, estimated=estimated)
        steps = []
        run_episode(environment, with_band(bundle, planner, margin, stage1_max_steps=1), goal, seed=0,
                    on_step=steps.append)
        stages[name] = steps[0].stage
    assert stages == {'plain': Stage.GREEDY, 'banded': Stage.CAP_FDE}
