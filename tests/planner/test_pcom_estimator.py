"""Online PPE: VCOM before the first push, one LSTM step per push, deterministic."""
from __future__ import annotations

import numpy as np
import pytest

from push_perception.contacts import contact_features
from push_planner.pcom_estimator import PcomEstimator

from planner_support import reset_scene


@pytest.fixture(scope="module")
def pushes(world, environment, planner):
    """Two real greedy pushes of the standard scene: [(before, after, contact, action)]."""
    before = reset_scene(world, environment)
    recorded = []
    for target in ((0.2, 0.0), (0.2, 0.1)):
        decision = planner.greedy_push(before.features.contour, before.features.vcom, target, 0.3)
        outcome = world.push(decision.start, decision.end)
        after = environment.perceiver.observe(outcome.image)
        assert after.ok and outcome.touched
        contact = contact_features(before.features.contour, decision.start[None], decision.end[None])
        recorded.append((before, after, contact, np.concatenate([decision.start, decision.end])))
        before = after
    return recorded


def step(estimator, push, **overrides):
    before, after, contact, action = push
    arguments = dict(contact_point=contact.point[0], normal=contact.normal[0], action=action)
    arguments.update(overrides)
    return estimator.update(before.mask, after.mask, before.features.vcom, after.features.vcom, **arguments).copy()


@pytest.fixture
def estimator(bundle, environment):
    return PcomEstimator(bundle.ppe, environment.perceiver.camera, bundle.crop_config)


def test_reset_gives_the_vcom(estimator):
    vcom = np.array([0.03, -0.02])
    estimate = estimator.reset(vcom)
    assert np.array_equal(estimate, vcom) and estimator.pushes == 0
    vcom[0] = 1.0
    assert estimator.estimate[0] == 0.03       # a copy, not the caller's array


def test_update_before_reset_raises(estimator, pushes):
    with pytest.raises(RuntimeError, match="before reset"):
        step(estimator, pushes[0])


def test_warm_up_leaves_no_state_and_changes_no_estimate(estimator, pushes, bundle, environment):
    assert estimator.warm_up() > 0
    assert estimator.state is None and estimator.estimate is None and estimator.pushes == 0
    with pytest.raises(RuntimeError, match="before reset"):
        step(estimator, pushes[0])
    estimator.reset(pushes[0][0].features.vcom)
    cold = PcomEstimator(bundle.ppe, environment.perceiver.camera, bundle.crop_config)
    cold.reset(pushes[0][0].features.vcom)
    assert np.array_equal(step(estimator, pushes[0]), step(cold, pushes[0]))


def test_update_moves_the_estimate_and_is_deterministic(estimator, pushes):
    estimator.reset(pushes[0][0].features.vcom)
    first = step(estimator, pushes[0])
    second = step(estimator, pushes[1])
    assert estimator.pushes == 2 and first.shape == (2,) and np.all(np.isfinite(second))
    assert not np.allclose(first, pushes[0][1].features.vcom)     # no longer the VCOM
    assert not np.allclose(first, second)
    # Same pushes from a reset: the same estimates, bit for bit.
    estimator.reset(pushes[0][0].features.vcom)
    assert np.array_equal(step(estimator, pushes[0]), first)
    assert np.array_equal(step(estimator, pushes[1]), second)
    # The LSTM remembers: the second push alone, from a fresh state, gives another estimate.
    estimator.reset(pushes[1][0].features.vcom)
    assert not np.allclose(step(estimator, pushes[1]), second)


def test_a_missed_push_enters_as_contact_at_the_vcom(estimator, pushes):
    push = pushes[0]
    vcom = push[0].features.vcom
    estimator.reset(vcom)
    missed = step(estimator, push, in_contact=False)
    estimator.reset(vcom)
    neutral = step(estimator, push, contact_point=vcom, normal=np.zeros(2))
    estimator.reset(vcom)
    touched = step(estimator, push)
    assert np.array_equal(missed, neutral) and not np.allclose(missed, touched)
