"""PCOM refined by FDE's fit to the pushes so far (push_planner.pcom_refinement), in the
episode loop (PlannerConfig.refine_pcom), and the PCOM-averaged stage-2 score
(PlannerConfig.score_pcom_radius)."""
from __future__ import annotations

import math
import types

import numpy as np
import pytest

from push_perception.geometry import points_in_polygon
from push_planner import pcom_refinement
from push_planner.episode import Goal, Mode, run_episode
from push_planner.pcom_refinement import PcomRefinementConfig, PcomRefiner
from push_planner.planner import Configuration, PlannerConfig, TwoStagePlanner, pcom_hypotheses

from planner_support import TARGET_XY, reset_scene, square

OUTLINE = square((0.0, 0.0), 0.04)     # an 8 cm square about its VCOM at the origin


def rotate(angle, point):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * point[0] - s * point[1], s * point[0] + c * point[1]])


def torque_fde(model, normalizer, action_rel, pcom_rel, **_):
    action_rel = np.broadcast_to(action_rel, (len(pcom_rel), 4))
    """A stand-in FDE: each push moves the object 1 cm along itself and turns it in
    proportion to its line's offset from the PCOM (the sign a real push has)."""
    direction = action_rel[:, 2:] - action_rel[:, :2]
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    arm = pcom_rel - action_rel[:, :2]
    offset = direction[:, 0] * arm[:, 1] - direction[:, 1] * arm[:, 0]
    return np.column_stack([0.01 * direction, -8.0 * offset])


def pushes_seen(true_pcom_local, yaws):
    """(fields, yaw, change seen) of pushes from four sides at the given yaws, made by
    torque_fde with the true PCOM (kept in the object's frame, turned with it)."""
    rows = []
    for k, yaw in enumerate(yaws):
        angle = k * math.pi / 2 + 0.3
        start = -0.05 * np.array([math.cos(angle), math.sin(angle)]) + 0.01 * np.array([-math.sin(angle), math.cos(angle)])
        action_rel = np.concatenate([start, start + 0.025 * np.array([math.cos(angle), math.sin(angle)])])[None]
        fields = dict(action_rel=action_rel, contact_rel=np.zeros((1, 2)), normal=np.zeros((1, 2)),
                      vcom=np.zeros((1, 2)), area=np.full((1, 1), 0.0064), footprint=None)
        seen = torque_fde(None, None, action_rel, rotate(yaw, true_pcom_local)[None])[0]
        rows.append((fields, yaw, seen))
    return rows


@pytest.fixture
def stand_in_fde(monkeypatch):
    monkeypatch.setattr(pcom_refinement, "fde_predict", torque_fde)


def refiner(config=PcomRefinementConfig()):
    return PcomRefiner(types.SimpleNamespace(model=None, normalizer=None), config)


def test_the_hypotheses_are_the_grid_inside_the_outline_as_first_seen():
    r = refiner()
    turned = np.array([rotate(0.6, p) for p in OUTLINE]) + [0.1, -0.05]
    r.reset(turned, (0.1, -0.05), 0.6)
    assert len(r.hypotheses) == pytest.approx((0.08 / 0.002) ** 2, rel=0.1)
    assert points_in_polygon(r.hypotheses, OUTLINE).all()        # kept in the object's frame


def test_before_any_push_the_estimate_is_ppes(stand_in_fde):
    r = refiner()
    r.reset(OUTLINE, (0.0, 0.0), 0.0)
    assert np.array_equal(r.refine((0.003, -0.002), (0.0, 0.0), 0.0), [0.003, -0.002])


def test_the_pushes_point_at_the_true_pcom_in_the_object_frame_as_it_turns(stand_in_fde):
    """PPE 9 mm off; with a weak prior the pushes pull the estimate to the true PCOM,
    and the answer is given in the current table axes (the object has turned 50 deg)."""
    true_local = np.array([0.012, -0.007])
    yaws = [0.0, 0.2, 0.5, 0.7, 0.87]
    r = refiner(PcomRefinementConfig(prior_sigma=0.05))
    r.reset(OUTLINE, (0.0, 0.0), 0.0)
    for fields, yaw, seen in pushes_seen(true_local, yaws):
        r.add_push(fields, yaw, seen)
    vcom_now, yaw_now = np.array([0.02, 0.01]), 0.87
    true_now = vcom_now + rotate(yaw_now, true_local)
    ppe = true_now + [0.009, 0.0]
    refined = r.refine(ppe, vcom_now, yaw_now)
    assert np.linalg.norm(refined - true_now) < 0.002
    # A prior far tighter than the pushes' evidence keeps PPE's estimate (to the grid).
    tight = refiner(PcomRefinementConfig(prior_sigma=1e-4))
    tight.reset(OUTLINE, (0.0, 0.0), 0.0)
    tight.push_scores = r.push_scores
    assert np.linalg.norm(tight.refine(ppe, vcom_now, yaw_now) - ppe) < 0.0015


def test_pcom_hypotheses_are_the_estimate_then_a_circle_about_it():
    assert np.array_equal(pcom_hypotheses((0.01, 0.02), None, 7), [[0.01, 0.02]])
    points = pcom_hypotheses((0.01, 0.02), 0.005, 7)
    assert points.shape == (7, 2) and np.array_equal(points[0], [0.01, 0.02])
    assert np.allclose(np.linalg.norm(points[1:] - [0.01, 0.02], axis=1), 0.005)
    assert np.allclose(points[1:].mean(axis=0), [0.01, 0.02])


def test_a_pcom_averaged_score_with_a_vanishing_radius_chooses_as_the_paper_score(bundle, environment, scene):
    import torch

    def decide(config):
        planner = TwoStagePlanner(bundle, environment.perceiver.camera, config)
        return planner.choose_push(scene.mask, scene.features, scene.pose[2], np.asarray(scene.features.vcom) + 0.004,
                                   TARGET_XY, scene.pose[2] + math.pi, 50, torch.Generator().manual_seed(3))

    paper, averaged = decide(PlannerConfig()), decide(PlannerConfig(score_pcom_radius=1e-9))
    assert averaged.chosen == paper.chosen
    assert np.allclose(averaged.predicted, paper.predicted, atol=1e-6)


def planned_and_available(world, environment, planner, configuration):
    """(PCOM each stage-2 push was planned with, PPE's estimate and the true PCOM when it
    was planned)."""
    goal = Goal(mode=Mode.TRANSLATE, target_xy=(-0.1, 0.1), max_steps=4, configuration=configuration,
                position_tolerance=1e-4, orientation_tolerance=1e-4)
    reset_scene(world, environment)
    seen = [(np.array(environment.estimated_pcom()), np.array(environment.true_pcom()))]
    result = run_episode(environment, planner, goal, seed=2,
                         on_step=lambda _: seen.append((np.array(environment.estimated_pcom()),
                                                        np.array(environment.true_pcom()))))
    count = len(result.steps)
    return (np.array([r.pcom for r in result.steps]), np.array([e for e, _ in seen[:count]]),
            np.array([t for _, t in seen[:count]]))


def test_an_episode_plans_with_the_refined_pcom_only_when_asked(world, environment, bundle):
    camera = environment.perceiver.camera
    off = TwoStagePlanner(bundle, camera, PlannerConfig())
    planned, estimated, _ = planned_and_available(world, environment, off, Configuration.PROPOSED)
    assert len(planned) == 4 and np.array_equal(planned, estimated)      # the paper: PPE's estimate

    on = TwoStagePlanner(bundle, camera, PlannerConfig(refine_pcom=True))
    planned, estimated, _ = planned_and_available(world, environment, on, Configuration.PROPOSED)
    assert len(planned) == 4
    assert np.array_equal(planned[0], estimated[0])                      # nothing pushed yet
    assert np.all(np.linalg.norm(planned[1:] - estimated[1:], axis=1) > 1e-9)
    # Known PCOM stays the simulator's: the refinement is the proposed model's alone.
    planned, _, true = planned_and_available(world, environment, on, Configuration.KNOWN_PCOM)
    assert len(planned) == 4 and np.allclose(planned, true)
