"""A fall off the table is never a success (closed_loop.judged_success): the episode
flags it (EpisodeResult.fell_off, from ObjectFellOff), the trial's judgement reads the
flag, and the environments raise it."""
from __future__ import annotations

import math

import pytest

from push_learning.evaluation import closed_loop
from push_learning.evaluation.trials import Trial
from push_planner.episode import EpisodeAborted, EpisodeResult, Goal, Mode, ObjectFellOff, run_episode

from planner_support import FakeEnvironment, SHAPE, TARGET_XY

@pytest.fixture
def observation(scene):
    return scene


GOAL = Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, position_tolerance=1e-4, orientation_tolerance=1e-4)


class FallingEnvironment(FakeEnvironment):
    """The object leaves the table on the second push."""

    def execute(self, start, end):
        self.executed.append((tuple(start), tuple(end)))
        if len(self.executed) == 2:
            raise ObjectFellOff('the object fell off the table')
        return self._observation


def test_an_episode_that_ends_in_a_fall_says_so(planner, observation):
    result = run_episode(FallingEnvironment(observation), planner, GOAL)
    assert result.fell_off and not result.success
    assert result.message == 'aborted: the object fell off the table'


@pytest.mark.parametrize('abort_on', [0, 1])
def test_other_aborts_are_not_falls(planner, observation, abort_on):
    result = run_episode(FakeEnvironment(observation, abort_on=abort_on), planner, GOAL)
    assert result.message.startswith('aborted') and not result.fell_off


def test_a_fall_is_an_abort():
    assert issubclass(ObjectFellOff, EpisodeAborted)     # every caller that handles aborts handles it


@pytest.mark.parametrize('position, orientation, fell_off, success', [
    (0.0, 0.0, False, True),
    (0.05, math.radians(10), False, True),         # on both tolerances: the paper's rule
    (0.0501, 0.0, False, False),
    (0.0, math.radians(10.1), False, False),
    (0.0, 0.0, True, False),                        # at the target, but off the table
])
def test_judged_success(position, orientation, fell_off, success):
    goal = Goal(mode=Mode.ROTATE, target_rotation=math.pi, position_tolerance=0.05,
                orientation_tolerance=math.radians(10))
    assert closed_loop.judged_success(position, orientation, goal, fell_off) is success


@pytest.mark.parametrize('fell_off', [False, True])
def test_a_trial_at_its_target_after_a_fall_is_not_a_success(world, environment, planner, monkeypatch, fell_off):
    """run_trial judges the ground truth with the episode's flag: the object is put at its
    target (both errors zero) and the episode stubbed to end with or without a fall."""
    trial = Trial(shape=SHAPE, index=0, pose=(0.05, 0.02, 0.3), pcom_offset=(0.0, 0.0), target_xy=(0.05, 0.02),
                  episode_seed=0)
    ending = EpisodeResult(False, 1, 1, 0.0, 0.0, 'aborted: the object fell off the table' if fell_off else 'x',
                           [], fell_off)
    monkeypatch.setattr(closed_loop, 'run_episode', lambda *args, **kwargs: ending)
    goal = Goal(mode=Mode.TRANSLATE, target_xy=trial.target_xy)
    record = closed_loop.run_trial(world, environment, planner, trial, goal)
    assert record['position_error'] < 1e-3 and record['orientation_error_deg'] < 0.1
    assert record['success'] is (not fell_off)


def test_the_in_process_environment_raises_a_fall(world, environment):
    """object3 near the +x edge, pushed 10 cm outward from 1 cm behind its outline."""
    world.reset(SHAPE, pose=(0.25, 0.0, 0.0), pcom_offset=(0.0, 0.0))
    contour = environment.start().features.contour
    start = contour[:, 0].min() - 0.01
    with pytest.raises(ObjectFellOff, match='fell off the table'):
        environment.execute((start, 0.0), (start + 0.1, 0.0))
