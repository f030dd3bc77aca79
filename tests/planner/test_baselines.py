"""The evaluation's planner variants: the paper's N, uniform candidates, stage 1 alone."""
from __future__ import annotations

import dataclasses

import numpy as np
import torch
from shapely.geometry import Point, Polygon

from push_perception.contacts import contact_features
from push_planner.episode import Goal, Mode, Stage, run_episode
from push_planner.planner import PlannerConfig, Proposal, Stage2, TwoStagePlanner
from push_planner.proposals import PUSHER_RADIUS, contour_pushes

from planner_support import TARGET_ROTATION, TARGET_XY, reset_scene


def decide(planner, scene, num_samples, seed=0):
    yaw = scene.pose[2]
    return planner.choose_push(scene.mask, scene.features, yaw, scene.features.vcom, TARGET_XY,
                               yaw + TARGET_ROTATION, num_samples, torch.Generator().manual_seed(seed))


def test_n_means_exactly_n_candidates_unless_the_means_are_asked_for(bundle, environment, scene):
    assert not PlannerConfig().include_component_means          # the paper's N is the default
    plain = TwoStagePlanner(bundle, environment.perceiver.camera)
    means = TwoStagePlanner(bundle, environment.perceiver.camera, PlannerConfig(include_component_means=True))
    components = bundle.cap.model.config["num_components"]
    assert len(decide(plain, scene, 7).candidates) == 7
    assert len(decide(means, scene, 7).candidates) == 7 + components


def test_contour_pushes_aim_into_the_object_from_outside():
    contour = np.array([[0.0, 0.0], [0.06, 0.0], [0.06, 0.04], [0.0, 0.04]])
    starts, ends = contour_pushes(contour, 500, np.random.default_rng(3))
    outline = Polygon(contour)
    assert starts.shape == ends.shape == (500, 2)
    np.testing.assert_allclose(np.linalg.norm(ends - starts, axis=1), 0.025)
    # Every start lies outside the object; near a corner, an angled push may start with the
    # disc over the neighbouring edge: the planner's validity check drops those.
    assert not any(outline.contains(Point(s)) for s in starts)
    gaps = np.array([outline.exterior.distance(Point(s)) for s in starts]) - PUSHER_RADIUS
    assert np.mean(gaps > 0.0) > 0.9
    contact = contact_features(contour, starts, ends)
    assert np.mean(contact.in_contact & ~contact.overlapping_start) > 0.8
    # Contact points spread over the whole outline: every side gets pushes.
    beyond = [starts[:, 0] < 0.0, starts[:, 0] > 0.06, starts[:, 1] < 0.0, starts[:, 1] > 0.04]
    assert all(side.mean() > 0.1 for side in beyond)


def test_uniform_proposal_scores_n_contour_pushes_with_fde(bundle, environment, scene):
    planner = TwoStagePlanner(bundle, environment.perceiver.camera, PlannerConfig(proposal='uniform'))
    assert planner.config.proposal == Proposal.UNIFORM
    first, again = decide(planner, scene, 40, seed=5), decide(planner, scene, 40, seed=5)
    assert first.candidates.shape == (40, 4) and first.predicted.shape == (40, 3)
    np.testing.assert_array_equal(first.candidates, again.candidates)       # seeded by the episode
    assert first.valid[first.chosen] and first.valid.mean() > 0.5
    assert not np.array_equal(first.candidates, decide(planner, scene, 40, seed=6).candidates)


def test_stage1_alone_pushes_greedily_to_the_end(bundle, world, environment):
    config = PlannerConfig(stage2=Stage2.GREEDY)
    planner = TwoStagePlanner(bundle, environment.perceiver.camera, config)
    reset_scene(world, environment)
    result = run_episode(environment, planner, Goal(target_xy=(0.05, 0.0), max_steps=3), seed=0)
    stage2 = [s for s in result.steps if s.stage == Stage.CAP_FDE]
    assert stage2, result.message
    # Greedy pushes: no candidates, no FDE, and every step has its decision time.
    assert all(s.decision.candidates is None and not s.fallback for s in stage2)
    assert all(s.decision_seconds > 0 for s in result.steps)


def test_configs_accept_enum_values_and_refuse_others():
    assert dataclasses.replace(PlannerConfig(), stage2='greedy').stage2 == Stage2.GREEDY
    for field, value in (('proposal', 'grid'), ('stage2', 'mpc')):
        try:
            PlannerConfig(**{field: value})
        except ValueError as error:
            assert value in str(error)
        else:
            raise AssertionError(f'{field}={value!r} was accepted')
