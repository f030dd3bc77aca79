"""One pushing episode: goal checks, stage 1, stage 2 (library, no rclpy).

`run_episode` drives any `Environment`: the in-process world (evaluation) and the ROS
graph (the planner node) both implement it, so the two paths run the same loop and
make the same decisions from the same observations and seeds.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import time
from typing import Callable, Optional

import numpy as np
import torch

from push_common import protocol
from push_common.workspace import TABLE_HALF_SIZE
from push_perception.geometry import wrap_angle
from push_planner.contour_calibration import ContourCalibration
from push_planner.planner import PUSH_LENGTH_ROUNDING, Configuration, Decision, Stage2, TwoStagePlanner, heading_to

MAX_SAMPLES = 5000


class Mode(enum.IntEnum):
    """Values as in PushToPose.action."""

    FULL = 0        # position and orientation (stage 1, then stage 2)
    ROTATE = 1      # orientation only, in place (stage 2 only)
    TRANSLATE = 2   # position, keeping the orientation (stage 2 only)


class Stage(enum.IntEnum):
    GREEDY = 1
    CAP_FDE = 2


@dataclasses.dataclass(frozen=True)
class Goal:
    """A target pose: absolute VCOM position, rotation relative to the start orientation."""

    target_xy: tuple = (0.0, 0.0)
    target_rotation: float = math.pi
    mode: Mode = Mode.FULL
    position_tolerance: float = protocol.POSITION_TOLERANCE
    orientation_tolerance: float = protocol.ORIENTATION_TOLERANCE
    max_steps: int = protocol.MAX_STEPS
    num_samples: int = protocol.NUM_SAMPLES
    configuration: Configuration = Configuration.PROPOSED

    def validate(self, table_half_size=TABLE_HALF_SIZE):
        """Raise ValueError naming the first bad field and its allowed range."""
        if len(self.target_xy) != 2:
            raise ValueError(f'target_position: {self.target_xy!r}, expected two numbers (x, y) in m')
        for name, value in (('target_position', self.target_xy[0]), ('target_position', self.target_xy[1]),
                            ('target_rotation', self.target_rotation),
                            ('position_tolerance', self.position_tolerance),
                            ('orientation_tolerance', self.orientation_tolerance)):
            if not math.isfinite(float(value)):
                raise ValueError(f'{name}: {value}, must be a finite number (no NaN or inf)')
        if self.mode != Mode.ROTATE and max(abs(self.target_xy[0]), abs(self.target_xy[1])) > table_half_size:
            raise ValueError(f'target_position: ({self.target_xy[0]:.3f}, {self.target_xy[1]:.3f}) is off the '
                             f'table; x and y must be in [-{table_half_size}, {table_half_size}] m')
        if not -math.pi - 1e-9 <= self.target_rotation <= math.pi + 1e-9:
            raise ValueError(f'target_rotation: {self.target_rotation} rad, allowed [-pi, pi]')
        if self.position_tolerance <= 0:
            raise ValueError(f'position_tolerance: {self.position_tolerance} m, must be > 0')
        if self.orientation_tolerance <= 0:
            raise ValueError(f'orientation_tolerance: {self.orientation_tolerance} rad, must be > 0')
        if self.max_steps < 1:
            raise ValueError(f'max_steps: {self.max_steps}, must be >= 1')
        if not 1 <= self.num_samples <= MAX_SAMPLES:
            raise ValueError(f'num_samples: {self.num_samples}, allowed 1..{MAX_SAMPLES}')
        Mode(self.mode)
        Configuration(self.configuration)


@dataclasses.dataclass
class StepRecord:
    stage: Stage
    step: int
    start: tuple
    end: tuple
    position_error: float        # after the push, as perceived
    orientation_error: float
    pcom: tuple                  # the PCOM the push was planned with
    decision: Optional[Decision] = None
    decision_seconds: float = math.nan   # wall time of choosing this push (one planner call)
    fallback: bool = False       # stage 2 had no usable candidate and pushed greedily instead
    contour_offset: float = 0.0  # m the perceived contour was moved outward to plan this push


@dataclasses.dataclass
class EpisodeResult:
    success: bool                # within both tolerances, as perceived
    stage1_steps: int
    stage2_steps: int
    position_error: float
    orientation_error: float
    message: str
    steps: list
    fell_off: bool = False       # ended because the object left the table: never a success


class EpisodeAborted(RuntimeError):
    """The environment cannot go on (object lost, executor failed, timeout, cancel)."""


class PushRejected(EpisodeAborted):
    """The executor refused a push and nothing moved (e.g. its start touches the object)."""


class ObjectFellOff(EpisodeAborted):
    """The push sent the object off the table: the episode is over, and whatever pose it
    came to rest in (a target near the edge, an object just past it) is not a success."""


class Environment:
    """What run_episode needs of the world. Observations are push_perception Observations."""

    def observation(self):
        """The current observation (status OK, or raise EpisodeAborted)."""
        raise NotImplementedError

    def execute(self, start, end):
        """Execute a push; return the observation after it (or raise EpisodeAborted)."""
        raise NotImplementedError

    def estimated_pcom(self):
        """PPE's PCOM estimate for the current state, table frame."""
        raise NotImplementedError

    def true_pcom(self):
        """Ground-truth PCOM (only for Configuration.KNOWN_PCOM, in simulation)."""
        raise NotImplementedError

    def contact_travel(self):
        """Pusher travel (m) from the last executed push's start to its first contact
        with the object, as the executor measured it: NaN if it never touched, None if
        the executor does not tell (PlannerConfig.calibrate_contour needs it)."""
        return None


def pcom_for(configuration, environment, observation):
    if configuration == Configuration.KNOWN_PCOM:
        return np.asarray(environment.true_pcom(), dtype=float)
    if configuration == Configuration.PCOM_IS_VCOM:
        return np.asarray(observation.features.vcom, dtype=float)
    return np.asarray(environment.estimated_pcom(), dtype=float)


def errors(observation, target_xy, target_yaw, mode):
    """(position error [m], orientation error [rad]) of an observation; ROTATE ignores position."""
    position = 0.0 if mode == Mode.ROTATE else float(np.hypot(*(np.asarray(target_xy) - observation.features.vcom)))
    return position, abs(wrap_angle(target_yaw - observation.pose[2]))


def next_greedy_travel(config, travel, turned):
    """The next greedy push's longest travel after one of `travel` turned the object by
    `turned` rad (PlannerConfig.stage1_straight_turn_deg)."""
    if config.stage1_straight_turn_deg is None or travel is None:
        return travel
    if turned < math.radians(config.stage1_straight_turn_deg):
        return min(travel + config.stage1_travel_step, config.max_push_length)
    return config.stage1_max_travel


def drift_correction(config, correction, heading, vcom_before, vcom_after):
    """The next greedy push's aim correction (rad, PlannerConfig.stage1_drift_gain) after
    a push aimed with `correction` at a target in direction `heading` (rad, from the
    PCOM it was planned with) moved the VCOM from vcom_before to vcom_after: the
    correction less the gain times the signed angle from the heading to the motion (an
    integral controller on the heading error), within stage1_drift_max_deg. Unchanged
    when the push says nothing (off: None; the object hardly moved)."""
    if config.stage1_drift_gain is None:
        return correction
    motion = np.subtract(vcom_after, vcom_before)
    if float(np.hypot(*motion)) < config.stage1_drift_min_motion:
        return correction
    error = wrap_angle(math.atan2(motion[1], motion[0]) - heading)
    limit = math.radians(config.stage1_drift_max_deg)
    return float(np.clip(correction - config.stage1_drift_gain * error, -limit, limit))


def run_episode(environment: Environment, planner: TwoStagePlanner, goal: Goal, seed: int = 0,
                on_step: Callable[[StepRecord], None] = None,
                should_stop: Callable[[], Optional[str]] = None) -> EpisodeResult:
    """Push the object to `goal`. `on_step` sees every executed step; `should_stop`
    returning a message (e.g. 'cancelled') ends the episode with that message."""
    goal.validate(planner.config.table_half_size)
    generator = torch.Generator().manual_seed(int(seed))
    try:
        observation = environment.observation()
    except EpisodeAborted as error:
        return EpisodeResult(False, 0, 0, math.nan, math.nan, f'aborted: {error}', [])
    target_yaw = observation.pose[2] + (0.0 if goal.mode == Mode.TRANSLATE else goal.target_rotation)
    target_xy = (tuple(observation.features.vcom) if goal.mode == Mode.ROTATE else tuple(goal.target_xy))
    steps, counts = [], {Stage.GREEDY: 0, Stage.CAP_FDE: 0}
    cfg = planner.config
    calibration = (ContourCalibration(cfg.contour_offset, max(abs(v) for v in cfg.RANGES['contour_offset']),
                                      cfg.pusher_radius) if cfg.calibrate_contour else None)
    refiner = None
    if cfg.refine_pcom and goal.configuration == Configuration.PROPOSED:
        refiner = planner.pcom_refiner()
        refiner.reset(observation.features.contour, observation.features.vcom, observation.pose[2])

    def current_pcom():
        """The PCOM to plan with now (PlannerConfig.refine_pcom: PPE's, refined by FDE)."""
        pcom = pcom_for(goal.configuration, environment, observation)
        if refiner is None:
            return pcom
        return refiner.refine(pcom, observation.features.vcom, observation.pose[2])

    def contour_offset():
        """The offset pushes are planned with now (m outward of the perceived contour)."""
        return calibration.offset if calibration is not None else cfg.contour_offset

    def finish(success, message, fell_off=False):
        position, orientation = errors(observation, target_xy, target_yaw, goal.mode)
        return EpisodeResult(success, counts[Stage.GREEDY], counts[Stage.CAP_FDE], position, orientation,
                             message, steps, fell_off)

    def execute(stage, decision, pcom, decision_seconds, fallback=False):
        nonlocal observation
        before, offset = observation, contour_offset()
        start, end = np.asarray(decision.start, dtype=float), np.asarray(decision.end, dtype=float)
        direction = (end - start) / max(float(np.linalg.norm(end - start)), 1e-9)
        back_off, max_back_offs = planner.config.refused_push_back_off, planner.config.refused_push_retries
        for attempt in range(max_back_offs + 1):
            try:
                observation = environment.execute(start, end)
                break
            except PushRejected:
                # Back along the push, at most to the pusher's reach (an object at the
                # table's edge leaves less than a whole step there; 1 um inside it, for rounding).
                step = min(back_off, planner.reach_along(start, -direction) - 1e-6)
                if attempt == max_back_offs or step < 1e-4:
                    raise
                start = start - direction * step
                # A push already as long as the executor takes moves back whole.
                if float(np.linalg.norm(end - start)) > planner.config.max_push_length - PUSH_LENGTH_ROUNDING:
                    end = end - direction * step
        decision.start, decision.end = start, end
        if refiner is not None:
            seen = np.r_[np.subtract(observation.features.vcom, before.features.vcom),
                         observation.pose[2] - before.pose[2]]
            refiner.add_push(planner.executed_push_fields(before, start, end, offset), before.pose[2], seen)
        if calibration is not None:
            calibration.update(planner.planning_contour(before.features.contour, offset), start, end,
                               environment.contact_travel(), offset)
        counts[stage] += 1
        position, orientation = errors(observation, target_xy, target_yaw, goal.mode)
        record = StepRecord(stage, counts[stage], tuple(decision.start), tuple(decision.end),
                            position, orientation, tuple(pcom), decision, decision_seconds, fallback,
                            offset)
        steps.append(record)
        if on_step is not None:
            on_step(record)

    def within_tolerance(margin=True):
        """Perceived errors inside the tolerances (less the planner's margins, while pushing)."""
        position, orientation = errors(observation, target_xy, target_yaw, goal.mode)
        cfg = planner.config
        position_margin = min(cfg.stop_margin_position, goal.position_tolerance / 2) if margin else 0.0
        orientation_margin = min(cfg.stop_margin_orientation, goal.orientation_tolerance / 2) if margin else 0.0
        return (position <= goal.position_tolerance - position_margin
                and orientation <= goal.orientation_tolerance - orientation_margin)

    try:
        # Stage 1 (full pose only): greedy through PCOM until close to the target position.
        if goal.mode == Mode.FULL:
            max_travel = planner.config.stage1_max_travel
            aim_correction = 0.0
            while counts[Stage.GREEDY] < planner.config.stage1_max_steps:
                remaining = errors(observation, target_xy, target_yaw, goal.mode)[0]
                if remaining <= planner.config.stage1_switch_distance:
                    break
                # Near the edge a greedy push that drifts sideways can drop the object off
                # the table; stage 2 (whose FDE predicts the drift) takes over there.
                edge = planner.config.table_half_size - planner.config.stage1_edge_margin
                if np.any(np.abs(observation.features.vcom) > edge):
                    break
                stop = should_stop() if should_stop else None
                if stop:
                    return finish(False, stop)
                pcom = current_pcom()
                started = time.perf_counter()
                decision = planner.greedy_push(observation.features.contour, pcom, target_xy, remaining,
                                               vcom=observation.features.vcom, max_travel=max_travel,
                                               long_pushes=planner.stage1_long_pushes(observation.features.contour),
                                               contour_offset=contour_offset(), aim_correction=aim_correction)
                if decision is None:
                    break       # no greedy push starts on the table: stage 2 takes over
                yaw_before, vcom_before = observation.pose[2], observation.features.vcom
                execute(Stage.GREEDY, decision, pcom, time.perf_counter() - started)
                max_travel = next_greedy_travel(planner.config, max_travel,
                                                abs(wrap_angle(observation.pose[2] - yaw_before)))
                aim_correction = drift_correction(planner.config, aim_correction,
                                                  heading_to(pcom, target_xy),
                                                  vcom_before, observation.features.vcom)
        # Stage 2: CAP + FDE through sub-goals.
        while not within_tolerance():
            if counts[Stage.CAP_FDE] >= goal.max_steps:
                if within_tolerance(margin=False):
                    break
                return finish(False, f'not within tolerance after {goal.max_steps} stage-2 pushes')
            stop = should_stop() if should_stop else None
            if stop:
                return finish(False, stop)
            pcom = current_pcom()
            started = time.perf_counter()
            decision = None
            if planner.config.stage2 == Stage2.CAP_FDE:
                aim = planner.stage2_aim(target_xy, observation.features.vcom, pcom, observation.features.contour)
                for _ in range(planner.config.sample_rounds):
                    decision = planner.choose_push(
                        observation.mask, observation.features, observation.pose[2], pcom, aim, target_yaw,
                        goal.num_samples, generator, use_fde=goal.configuration != Configuration.NO_FDE,
                        contour_offset=contour_offset())
                    if decision is not None:
                        break
            # No usable CAP sample (or the greedy baseline): translate greedily this step.
            fallback = decision is None and planner.config.stage2 == Stage2.CAP_FDE
            if decision is None:
                remaining = errors(observation, target_xy, target_yaw, goal.mode)[0]
                # Stage 2 keeps to short pushes toward the target, even when it falls back
                # to a greedy one (face pushes are stage 1's).
                decision = planner.greedy_push(observation.features.contour, pcom, target_xy,
                                               max(remaining, planner.config.stage1_travel / 2),
                                               vcom=observation.features.vcom, long_pushes=False,
                                               contour_offset=contour_offset(), face_pushes=False)
            if decision is None:
                return finish(False, f'none of {planner.config.sample_rounds} x {goal.num_samples} sampled '
                                     'pushes, nor a greedy push, can be executed')
            execute(Stage.CAP_FDE, decision, pcom, time.perf_counter() - started, fallback)
    except EpisodeAborted as error:
        return finish(False, f'aborted: {error}', fell_off=isinstance(error, ObjectFellOff))
    return finish(within_tolerance(margin=False),
                  f'reached the goal in {counts[Stage.GREEDY]} + {counts[Stage.CAP_FDE]} pushes')
