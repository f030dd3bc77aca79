"""run_episode on the in-process world (deterministic, stages, limits) and on fakes
(aborts, cancel, which PCOM each configuration plans with)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from push_perception.geometry import wrap_angle
from push_planner.episode import Goal, Mode, PushRejected, Stage, drift_correction, next_greedy_travel, run_episode
from push_planner.planner import Configuration, PlannerConfig, TwoStagePlanner

from planner_support import FakeEnvironment, TARGET_XY, reset_scene

# Tolerances nobody reaches in a few pushes, so an episode runs to its step limit.
UNREACHABLE = dict(position_tolerance=1e-4, orientation_tolerance=1e-4)


def run(world, environment, planner, goal, seed=0, **kwargs):
    reset_scene(world, environment)
    return run_episode(environment, planner, goal, seed=seed, **kwargs)


def as_tuples(result):
    return [(r.stage, r.step, r.start, r.end, r.position_error, r.orientation_error, r.pcom) for r in result.steps]


def check_counts(result):
    stages = [r.stage for r in result.steps]
    assert result.stage1_steps == stages.count(Stage.GREEDY)
    assert result.stage2_steps == stages.count(Stage.CAP_FDE)
    assert stages == sorted(stages)                                    # stage 1 before stage 2
    for stage in Stage:
        assert [r.step for r in result.steps if r.stage == stage] == list(range(1, stages.count(stage) + 1))


def test_full_episode_is_deterministic_and_counts_its_stages(world, environment, planner):
    goal = Goal(target_xy=(-0.12, 0.1), max_steps=3, **UNREACHABLE)
    seen = []
    first = run(world, environment, planner, goal, seed=3, on_step=seen.append)
    again = run(world, environment, planner, goal, seed=3)
    assert as_tuples(first) == as_tuples(again) and first.message == again.message
    assert [r.decision.chosen for r in first.steps] == [r.decision.chosen for r in again.steps]
    assert seen == first.steps                                         # on_step saw every step, in order
    assert first.stage1_steps >= 1 and first.stage2_steps == 3         # far target: stage 1 ran
    check_counts(first)
    assert not first.success and "after 3 stage-2 pushes" in first.message
    last = first.steps[-1]
    assert (first.position_error, first.orientation_error) == (last.position_error, last.orientation_error)
    # Another seed samples other stage-2 pushes (stage 1 is greedy and takes no seed).
    other = run(world, environment, planner, goal, seed=4)
    stage2 = lambda result: [r.start for r in result.steps if r.stage == Stage.CAP_FDE]
    assert stage2(other) != stage2(first)


@pytest.mark.parametrize("max_steps", [1, 4])
def test_max_steps_bounds_stage_2(world, environment, planner, max_steps):
    goal = Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, max_steps=max_steps, **UNREACHABLE)
    result = run(world, environment, planner, goal)
    assert result.stage2_steps == max_steps and len(result.steps) == max_steps and not result.success
    check_counts(result)


@pytest.mark.parametrize("mode", [Mode.ROTATE, Mode.TRANSLATE])
def test_rotate_and_translate_skip_stage_1(world, environment, planner, mode):
    # The target is 15 cm away: a FULL goal would push greedily first (see above).
    goal = Goal(mode=mode, target_xy=(-0.12, 0.1), target_rotation=math.pi if mode == Mode.ROTATE else 0.0,
                max_steps=2, **UNREACHABLE)
    result = run(world, environment, planner, goal)
    assert result.stage1_steps == 0 and result.stage2_steps == 2
    assert all(r.stage == Stage.CAP_FDE for r in result.steps)
    if mode == Mode.ROTATE:
        assert all(r.position_error == 0.0 for r in result.steps)      # position is not judged
    else:
        assert result.steps[0].decision.subgoal[2] == 0.0              # keep the start orientation


def test_a_goal_already_reached_pushes_nothing(world, environment, planner):
    start = reset_scene(world, environment)
    goal = Goal(target_xy=tuple(start.features.vcom + 0.01), target_rotation=0.0)
    result = run_episode(environment, planner, goal)
    assert result.success and result.steps == [] and result.position_error == pytest.approx(0.01 * math.sqrt(2))


# ------------------------------------------------------------------ fakes


@pytest.fixture
def observation(scene):
    return scene


@pytest.mark.parametrize("abort_on", [0, 1, 3])
def test_an_abort_ends_the_episode_unsuccessfully(planner, observation, abort_on):
    environment = FakeEnvironment(observation, abort_on=abort_on)
    result = run_episode(environment, planner, Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, **UNREACHABLE))
    assert not result.success and result.message.startswith("aborted")
    assert ("no object in view" if abort_on == 0 else "the executor failed") in result.message
    assert len(result.steps) == max(abort_on - 1, 0) == result.stage2_steps


def test_should_stop_ends_the_episode_with_its_message(planner, observation):
    calls = []

    def should_stop():
        calls.append(1)
        return "cancelled" if len(calls) == 3 else None

    environment = FakeEnvironment(observation)
    result = run_episode(environment, planner, Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, **UNREACHABLE),
                         should_stop=should_stop)
    assert not result.success and result.message == "cancelled"
    assert len(result.steps) == 2 == len(environment.executed)


@pytest.mark.parametrize("configuration", list(Configuration))
def test_each_configuration_plans_with_its_pcom(planner, observation, configuration):
    environment = FakeEnvironment(observation, estimated=(0.011, 0.0), true=(0.0, 0.012))
    expected = {Configuration.PROPOSED: environment.estimated, Configuration.KNOWN_PCOM: environment.true,
                Configuration.PCOM_IS_VCOM: observation.features.vcom,
                Configuration.NO_FDE: environment.estimated}[configuration]
    goal = Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, max_steps=2, configuration=configuration, **UNREACHABLE)
    result = run_episode(environment, planner, goal)
    assert len(result.steps) == 2
    assert all(np.array_equal(r.pcom, expected) for r in result.steps)
    assert all((r.decision.predicted is None) == (configuration == Configuration.NO_FDE) for r in result.steps)


def test_an_invalid_goal_raises_before_anything_moves(planner, observation):
    environment = FakeEnvironment(observation)
    with pytest.raises(ValueError, match="num_samples"):
        run_episode(environment, planner, dataclasses.replace(Goal(), num_samples=0))
    assert environment.executed == []


class RefusingEnvironment(FakeEnvironment):
    """Refuses every push whose start lies less than `clear` (m) back from the first
    push's start, along its line: a start the true outline covers that far."""

    def __init__(self, observation, clear):
        super().__init__(observation)
        self.clear, self.first = clear, None

    def execute(self, start, end):
        self.executed.append((tuple(start), tuple(end)))
        start, end = np.asarray(start), np.asarray(end)
        if self.first is None:
            self.first = start
        if np.linalg.norm(start - self.first) < self.clear - 1e-9:
            raise PushRejected("push rejected: start: the pusher overlaps the object")
        self.first = None           # the next push is judged from its own start
        return self._observation


@pytest.mark.parametrize("clear_steps, succeeds", [(6, True), (15, True), (16, False)])
def test_a_refused_start_backs_off_along_the_push_as_often_as_configured(planner, observation, clear_steps,
                                                                        succeeds):
    back_off = planner.config.refused_push_back_off
    environment = RefusingEnvironment(observation, clear=clear_steps * back_off)
    planner = TwoStagePlanner(planner.bundle, planner.camera, dataclasses.replace(planner.config, refused_push_retries=15))
    goal = Goal(mode=Mode.TRANSLATE, target_xy=TARGET_XY, max_steps=1, **UNREACHABLE)
    result = run_episode(environment, planner, goal)
    tries = environment.executed
    assert len(tries) == min(clear_steps, 15) + 1
    first, last = np.asarray(tries[0][0]), np.asarray(tries[-1][0])
    direction = np.subtract(tries[0][1], tries[0][0]) / np.linalg.norm(np.subtract(tries[0][1], tries[0][0]))
    assert last == pytest.approx(first - direction * back_off * (len(tries) - 1))     # straight back
    if succeeds:
        assert result.stage2_steps == 1 and result.steps[0].start == pytest.approx(tuple(last))
    else:
        assert result.stage2_steps == 0 and "overlaps the object" in result.message


def test_reach_along_is_the_distance_to_the_pushers_reach(planner):
    reach = planner.config.table_half_size + planner.config.pusher_reach_beyond_table
    assert planner.reach_along((reach - 0.002, 0.0), (1.0, 0.0)) == pytest.approx(0.002)
    assert planner.reach_along((0.0, 0.0), (-0.6, 0.8)) == pytest.approx(reach / 0.8)
    assert planner.reach_along((reach + 0.01, 0.0), (-1.0, 0.0)) == 0.0          # outside already


def test_stage_1_lengthens_its_pushes_only_while_the_object_goes_straight():
    off = PlannerConfig()
    assert next_greedy_travel(off, 0.05, 0.0) == 0.05                   # off by default: every push the same
    config = dataclasses.replace(off, stage1_straight_turn_deg=8.0, stage1_travel_step=0.02)
    straight, turned = math.radians(3.0), math.radians(12.0)
    assert next_greedy_travel(config, 0.05, straight) == pytest.approx(0.07)
    assert next_greedy_travel(config, 0.09, straight) == pytest.approx(config.max_push_length)   # capped
    assert next_greedy_travel(config, 0.09, turned) == config.stage1_max_travel                  # back to the base
    assert next_greedy_travel(dataclasses.replace(config, stage1_max_travel=None), None, straight) is None


def test_the_drift_correction_integrates_the_heading_error():
    config = dataclasses.replace(PlannerConfig(), stage1_drift_gain=0.5, stage1_drift_max_deg=40.0)
    left = (math.cos(math.radians(30)), math.sin(math.radians(30)))          # moved 30 deg left of heading 0
    off = dataclasses.replace(PlannerConfig(), stage1_drift_gain=None)
    assert drift_correction(off, 0.1, 0.0, (0, 0), left) == 0.1               # off: the aim stays
    assert drift_correction(config, 0.0, 0.0, (0, 0), (0.004, 0.0)) == 0.0   # moved under 5 mm: says nothing
    assert drift_correction(config, 0.0, 0.0, (0, 0), left) == pytest.approx(math.radians(-15))
    assert drift_correction(config, math.radians(-15), 0.0, (0, 0), left) == pytest.approx(math.radians(-30))
    assert drift_correction(config, math.radians(-30), 0.0, (0, 0), left) == pytest.approx(math.radians(-40))  # capped
    # The error is an angle: a motion just across +-pi from the heading is a small one.
    assert drift_correction(config, 0.0, math.pi - 0.01, (0, 0), (-1.0, -0.01)) == pytest.approx(-0.5 * 0.02, abs=1e-4)


class SlidingEnvironment(FakeEnvironment):
    """The object moves half of each push's travel, turned `slide` rad to its left (a
    pusher sliding along a slanted face), and PPE's estimate moves with it."""

    def __init__(self, observation, slide):
        super().__init__(observation)
        self.slide = slide
        self.moves = []

    def execute(self, start, end):
        self.executed.append((tuple(start), tuple(end)))
        c, s = math.cos(self.slide), math.sin(self.slide)
        push = 0.5 * (np.asarray(end) - np.asarray(start))
        motion = np.array([c * push[0] - s * push[1], s * push[0] + c * push[1]])
        before = self._observation
        features = dataclasses.replace(before.features, vcom=before.features.vcom + motion,
                                       contour=before.features.contour + motion)
        self._observation = dataclasses.replace(before, features=features,
                                                pose=(before.pose[0] + motion[0], before.pose[1] + motion[1],
                                                      before.pose[2]))
        self.moves.append((before.features.vcom, motion))
        return self._observation

    def estimated_pcom(self):
        return self._observation.features.vcom


@pytest.mark.parametrize("gain", [None, 0.5])
def test_stage_1_steers_an_object_that_slides_off_the_line_back_toward_the_target(planner, observation, gain):
    planner = TwoStagePlanner(planner.bundle, planner.camera,
                              dataclasses.replace(planner.config, stage1_drift_gain=gain))
    environment = SlidingEnvironment(observation, math.radians(35))
    target = tuple(np.asarray(observation.features.vcom) + (0.25, 0.0))
    result = run_episode(environment, planner, Goal(mode=Mode.FULL, target_xy=target, **UNREACHABLE),
                         should_stop=lambda: 'enough' if len(environment.executed) >= 8 else None)
    assert result.message == 'enough' and result.stage1_steps == 8
    # How far each push's motion turned from the direction to the target (from the VCOM,
    # where the estimate is).
    errors = [math.degrees(wrap_angle(math.atan2(m[1], m[0])
                                      - math.atan2(target[1] - v[1], target[0] - v[0])))
              for v, m in environment.moves]
    if gain is None:
        assert all(abs(e - 35) < 1.0 for e in errors)        # the paper's aim: every push slides 35 deg off
    else:
        assert abs(errors[0] - 35) < 1.0 and all(abs(e) < 3.0 for e in errors[-3:])
