"""The 2-stage planner (paper §III, §IV), as a library with no rclpy.

Stage 1 (greedy): push through the PCOM estimate straight toward the target position.
Stage 2 (CAP + FDE): make a sub-goal 2.5 cm and 17 degrees closer to the target, sample
N pushes from CAP given the current and sub-goal masks and the PCOM, predict each with
FDE, and choose the one whose predicted pose change is closest to the sub-goal's.

Choosing compares a translation in metres with a rotation in radians; each error is
divided by its sub-goal step (2.5 cm, 17 degrees), so a push that does the whole
translation step is worth as much as one that does the whole rotation step.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import time

import numpy as np
import torch

from push_perception.contacts import contact_features
from push_perception.crops import transform_mask
from push_perception.geometry import closest_points_on_segments, polygon_edges, wrap_angle
from push_planner.dataset.transitions import crop_fn_for_camera
from push_planner.models.inputs import as_tensor, crops_tensor, fde_inputs
from push_planner.proposals import contour_pushes


class Proposal(str, enum.Enum):
    """Where stage 2's N candidate pushes come from."""

    CAP = 'cap'             # sampled from CAP's mixture (the paper)
    UNIFORM = 'uniform'     # baseline: uniform around the perceived contour (Push-Net-style)


class Stage2(str, enum.Enum):
    """What plans once stage 1 hands over."""

    CAP_FDE = 'cap_fde'     # the paper's stage 2 (or a random candidate, Configuration.NO_FDE)
    GREEDY = 'greedy'       # baseline: stage 1's greedy pushes continued to the end


class Configuration(enum.IntEnum):
    """The paper's planner configurations (values as in PushToPose.action)."""

    PROPOSED = 0        # PCOM from PPE
    KNOWN_PCOM = 1      # test model 1: ground-truth PCOM
    PCOM_IS_VCOM = 2    # test model 2: no PPE, PCOM at VCOM
    NO_FDE = 3          # test model 3: a random candidate from CAP


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    push_length: float = 0.025                      # m (paper: 2.5 cm)
    subgoal_translation: float = 0.025              # m per stage-2 step (paper)
    subgoal_rotation: float = math.radians(17)      # rad per stage-2 step (paper)
    stage1_switch_distance: float = 0.03            # m: stage 1 hands over within this
    # m: translation error that weighs as much as one sub-goal rotation step (17 deg) in
    # the stage-2 choice. The sub-goal step (2.5 cm) made a push that turns 17 deg while
    # drifting 1.5 cm lose to one that turns 8 deg in place, so reorienting took too many
    # pushes; drift inside the 5 cm tolerance costs less (measured: see the README).
    score_translation_scale: float = 0.05
    stage1_max_steps: int = 60
    stage1_edge_margin: float = 0.02                # m: stage 1 hands over this close to the edge
    # m between pusher and perceived contour at a greedy start: the perceived outline cuts
    # acute corners by up to ~8 mm (object7's tip), so the greedy push starts well clear
    # and travels stage1_travel after reaching the contour (its length is ours: the paper
    # fixes 2.5 cm for data and stage 2 only).
    stage1_gap: float = 0.012
    stage1_travel: float = 0.02
    # Stage 2 stops once the PERCEIVED errors are this far inside the goal's tolerances:
    # perception's error (median 0.3 mm VCOM, 0.4 deg yaw; p90 1.3 deg) must not turn a
    # "reached" into a miss by ground truth.
    stop_margin_position: float = 0.005
    stop_margin_orientation: float = math.radians(1.5)
    # Add CAP's component means to the N samples (notes/mdn.md: for planning consider the
    # means too): C more candidates, the most likely pushes of each mode. Off by default:
    # the paper's N is exactly N candidates; with it on, a step scores N + C.
    include_component_means: bool = False
    # Stage 2's candidates and planner (the paper's: CAP, CAP + FDE); the others are the
    # evaluation's baselines.
    proposal: Proposal = Proposal.CAP
    stage2: Stage2 = Stage2.CAP_FDE
    # Rounds of num_samples CAP samples drawn before a step gives up on stage 2 and
    # falls back to a greedy push (all candidates can be unusable near the table edge).
    sample_rounds: int = 3
    # m: least gap between the pusher disc and the PERCEIVED contour at a push's start;
    # the perceived outline can be ~1 px (3.8 mm) off the true one at a corner, and the
    # executor refuses a start on the object.
    start_clearance: float = 0.003
    pusher_radius: float = 0.005                    # m
    table_half_size: float = 0.3                    # m
    # m: pushes may start and end this far past the table edge (as the sim allows), to
    # turn an object that overhangs it.
    pusher_reach_beyond_table: float = 0.03

    def __post_init__(self):
        # Accept the enums' values ('uniform', 'greedy') as well as their members.
        object.__setattr__(self, 'proposal', Proposal(self.proposal))
        object.__setattr__(self, 'stage2', Stage2(self.stage2))


@dataclasses.dataclass
class Decision:
    """A chosen push and how it was chosen (candidates for visualisation)."""

    start: np.ndarray
    end: np.ndarray
    subgoal: tuple                      # (dx, dy, dtheta) asked of this push
    candidates: np.ndarray = None       # (N, 4) sampled actions, table frame
    valid: np.ndarray = None            # (N,) executable and touching the object
    predicted: np.ndarray = None        # (N, 3) FDE's predicted change
    chosen: int = -1


def subgoal_change(vcom, yaw, target_xy, target_yaw, config):
    """The pose change to the sub-goal: the target's, clipped to one step of each."""
    delta = np.asarray(target_xy, dtype=float) - np.asarray(vcom, dtype=float)
    distance = float(np.hypot(*delta))
    if distance > config.subgoal_translation:
        delta *= config.subgoal_translation / distance
    turn = float(np.clip(wrap_angle(target_yaw - yaw), -config.subgoal_rotation, config.subgoal_rotation))
    return float(delta[0]), float(delta[1]), turn


def start_clearance(contour, starts, pusher_radius):
    """(N,) gap between the pusher disc at each start and the contour, metres (negative
    when the disc overlaps the outline). The gap itself, not the travel to the first
    contact: a glancing push travels further than its gap before it touches."""
    vertices, edges = polygon_edges(np.asarray(contour, dtype=float))
    return np.sqrt(closest_points_on_segments(np.asarray(starts, dtype=float), vertices, edges)[0]) - pusher_radius


class StageClock:
    """Adds the seconds since the last lap to timings[name] (does nothing without a dict)."""

    def __init__(self, timings):
        self.timings = timings
        self.last = time.perf_counter() if timings is not None else None

    def lap(self, name):
        if self.timings is not None:
            now = time.perf_counter()
            self.timings[name] = self.timings.get(name, 0.0) + now - self.last
            self.last = now


class TwoStagePlanner:
    """Picks pushes from perception's view of the object, a PCOM and a target."""

    def __init__(self, bundle, camera, config: PlannerConfig = PlannerConfig()):
        self.bundle = bundle
        self.camera = camera
        self.config = config
        self.crop = crop_fn_for_camera(camera, bundle.crop_config)
        self.plane_z = float(bundle.crop_config['plane_z'])

    # ------------------------------------------------------------ stage 1
    def within_reach(self, points):
        reach = self.config.table_half_size + self.config.pusher_reach_beyond_table
        return bool(np.all(np.abs(np.asarray(points)) <= reach))

    def greedy_push(self, contour, pcom, target_xy, remaining, vcom=None):
        """Push through `pcom` toward `target_xy`: start just before the contour on the
        line through PCOM, travel at most the remaining distance. None if no such push
        starts on the table (then the direction is turned by up to 40 degrees)."""
        cfg = self.config
        heading = math.atan2(target_xy[1] - pcom[1], target_xy[0] - pcom[0])
        for turn in np.radians([0, 10, -10, 20, -20, 30, -30, 40, -40]):
            direction = np.array([math.cos(heading + turn), math.sin(heading + turn)])
            far = np.asarray(pcom, dtype=float) - direction * 0.25
            contact = contact_features(contour, far[None], (far + direction * 0.5)[None], cfg.pusher_radius)
            if not contact.in_contact[0]:
                continue
            start = far + direction * (contact.distance[0] - cfg.stage1_gap)
            travel = min(cfg.stage1_travel, max(remaining, 0.002))
            end = start + direction * (cfg.stage1_gap + travel)
            # Along a slanted face the disc comes closer than the gap along the line:
            # start further back (the end stays, so the travel after contact does too).
            shortfall = cfg.start_clearance - start_clearance(contour, start[None], cfg.pusher_radius)[0]
            if shortfall > 0:
                start = start - direction * shortfall / max(contact.normal[0] @ -direction, 0.2)
            # A push expected to carry the VCOM within a centimetre of the edge is not taken.
            expected = (np.asarray(pcom if vcom is None else vcom, dtype=float) + direction * travel)
            if self.within_reach([start, end]) and np.all(np.abs(expected) <= cfg.table_half_size - 0.01):
                return Decision(start, end, (float(direction[0] * travel), float(direction[1] * travel), 0.0))
        return None

    # ------------------------------------------------------------ stage 2
    @torch.no_grad()
    def choose_push(self, mask, features, yaw, pcom, target_xy, target_yaw, num_samples,
                    generator, use_fde=True, timings=None):
        """Stage-2 decision (see module docstring); None if no candidate is executable.

        `timings`, a dict, receives the seconds spent in each stage (for the benchmark).
        """
        cfg = self.config
        clock = StageClock(timings)
        vcom = np.asarray(features.vcom, dtype=float)
        subgoal = subgoal_change(vcom, yaw, target_xy, target_yaw, cfg)
        pcom_rel = (np.asarray(pcom, dtype=float) - vcom)[None]
        if cfg.proposal == Proposal.UNIFORM:
            # No masks needed. numpy draws, seeded from the episode's generator.
            rng = np.random.default_rng(int(torch.randint(2 ** 62, (1,), generator=generator)))
            starts, ends = contour_pushes(features.contour, num_samples, rng, cfg.push_length,
                                          pusher_radius=cfg.pusher_radius)
            action_rel = np.hstack([starts, ends]) - np.tile(vcom, 2)
        else:
            subgoal_mask = transform_mask(mask, self.camera, subgoal[0], subgoal[1], subgoal[2], vcom, self.plane_z)
            crops = torch.as_tensor(self.crop(mask, subgoal_mask, vcom)[None])
            clock.lap('subgoal mask + crop')
            cap = self.bundle.cap
            mixture = cap.model(crops_tensor(crops), cap.normalizer.normalize('pcom_rel', as_tensor(pcom_rel)))
            sampled = mixture.sample(num_samples, generator=generator)[0]
            if cfg.include_component_means:
                sampled = torch.cat([sampled, mixture.component_means()[0][0]])
            action_rel = cap.normalizer.denormalize('action_rel', sampled).double().numpy()
        clock.lap('CAP forward + sampling')
        actions = action_rel + np.tile(vcom, 2)
        starts, ends = actions[:, :2], actions[:, 2:]
        contact = contact_features(features.contour, starts, ends, cfg.pusher_radius)
        lengths = np.linalg.norm(ends - starts, axis=1)
        valid = (contact.in_contact & ~contact.overlapping_start & (lengths > 1e-3)
                 & (start_clearance(features.contour, starts, cfg.pusher_radius) >= cfg.start_clearance)
                 & np.all(np.abs(actions) <= cfg.table_half_size + cfg.pusher_reach_beyond_table, axis=1))
        decision = Decision(None, None, subgoal, actions, valid)
        clock.lap('contact features')
        if not valid.any():
            return None
        if not use_fde:
            index = int(np.flatnonzero(valid)[torch.randint(int(valid.sum()), (1,), generator=generator).item()])
        else:
            count = len(actions)
            contact_point = np.where(valid[:, None], contact.point, vcom)
            fde = self.bundle.fde
            x = fde_inputs(fde.normalizer, action_rel=action_rel, contact_rel=contact_point - vcom,
                           normal=np.where(valid[:, None], contact.normal, 0.0),
                           vcom=np.tile(vcom, (count, 1)), pcom_rel=np.tile(pcom_rel, (count, 1)),
                           area=np.full((count, 1), features.area))
            predicted = fde.normalizer.denormalize('delta_pose', fde.model(x)).double().numpy()
            scale = np.array([cfg.score_translation_scale, cfg.score_translation_scale, cfg.subgoal_rotation])
            error = np.sum(((predicted - np.array(subgoal)) / scale) ** 2, axis=1)
            # Never choose a push FDE expects to take the object's centre within a
            # centimetre of the table edge: past the edge the object falls off.
            off_table = np.any(np.abs(vcom + predicted[:, :2]) > cfg.table_half_size - 0.01, axis=1)
            error[~valid | off_table] = np.inf
            if not np.isfinite(error).any():
                return None
            index = int(np.argmin(error))
            decision.predicted = predicted
        decision.chosen = index
        decision.start, decision.end = starts[index].copy(), ends[index].copy()
        clock.lap('FDE + choice')
        return decision
