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
import typing

import numpy as np
import torch

from push_common import protocol, workspace
from push_common.dataclass_parameters import check_ranges, config_from_file
from push_perception.contacts import ContactFeatures, contact_features
from push_perception.crops import polygon_mask, transform_mask
from push_perception.features import compute_features, mask_second_moments
from push_perception.geometry import (offset_polygon, points_in_polygon, polygon_edges, right_unit_normals, signed_area,
                                      squared_distance_to_segments, wrap_angle)
from push_planner.model_crops import crop_fn_for_camera
from push_planner.models.inputs import as_tensor, crops_tensor, fde_predict
from push_planner.proposals import contour_pushes


class Proposal(str, enum.Enum):
    """Where stage 2's N candidate pushes come from."""

    CAP = 'cap'             # sampled from CAP's mixture (the paper)
    UNIFORM = 'uniform'     # baseline: uniform around the perceived contour (Push-Net-style)


class Stage2(str, enum.Enum):
    """What plans once stage 1 hands over."""

    CAP_FDE = 'cap_fde'     # the paper's stage 2 (or a random candidate, Configuration.NO_FDE)
    GREEDY = 'greedy'       # baseline: stage 1's greedy pushes continued to the end


class InferenceRuntime(str, enum.Enum):
    """What runs the trained models' forward passes in a decision."""

    TORCH = 'torch'                 # the models as trained (every stored result)
    ONNXRUNTIME = 'onnxruntime'     # the same graphs in ONNX Runtime (models/onnx_runtime.py)


class Configuration(enum.IntEnum):
    """The paper's planner configurations (values as in PushToPose.action)."""

    PROPOSED = 0        # PCOM from PPE
    KNOWN_PCOM = 1      # test model 1: ground-truth PCOM
    PCOM_IS_VCOM = 2    # test model 2: no PPE, PCOM at VCOM
    NO_FDE = 3          # test model 3: a random candidate from CAP


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    push_length: float = protocol.PUSH_LENGTH       # m (paper: 2.5 cm)
    subgoal_translation: float = 0.025              # m per stage-2 step (paper)
    subgoal_rotation: float = math.radians(17)      # rad per stage-2 step (paper)
    stage1_switch_distance: float = 0.03            # m: stage 1 hands over within this
    # m: translation error that weighs as much as one sub-goal rotation step (17 deg) in
    # the stage-2 choice: drift inside the 5 cm tolerance costs less than the sub-goal
    # step (2.5 cm) would make it. Dev split: 2.5 cm the same, 10 cm worse in translation
    # (docs/diagnosis/constants_dev).
    score_translation_scale: float = 0.05
    # m: None scores each candidate with FDE given PPE's PCOM estimate (the paper). A
    # number r scores it by its mean error over score_pcom_hypotheses PCOMs: the
    # estimate and points on a circle of radius r about it (PPE's estimate is ~6-9 mm
    # off after a few pushes, docs/evaluation.md), so that a push whose outcome hangs on
    # where the PCOM really is (a turn about a point near the line of push) loses to one
    # that does the same whatever the PCOM. CAP still sees the estimate alone. Off: on the
    # dev split it lost (translation 649 -> 625 of 700 at 6 mm, 594 at 12 mm;
    # docs/diagnosis/score_pcom_radius_dev): it prefers pushes that do little either way.
    score_pcom_radius: float | None = None
    score_pcom_hypotheses: int = 7                  # the estimate + 6 on the circle (see score_pcom_radius)
    stage1_max_steps: int = 60                      # greedy pushes before stage 1 gives up
    # m: stage 1 hands over this close to the edge (dev split: 1 cm the same, 4 cm worse;
    # docs/diagnosis/constants_dev)
    stage1_edge_margin: float = 0.02
    # m between pusher and perceived contour at a greedy start: the perceived outline cuts
    # acute corners by up to ~8 mm (object7's tip), so the greedy push starts well clear
    # and travels stage1_travel after reaching the contour (its length is ours: the paper
    # fixes 2.5 cm for data and stage 2 only).
    stage1_gap: float = 0.012
    stage1_travel: float = 0.02                     # m of a greedy push's travel after contact
    # m: a greedy push travels up to this far after contact while the target is further
    # away than that (shrunk to keep the object's expected centre on the table, capped by
    # max_push_length). None: stage1_travel for every push (before issue 10). Chosen on
    # the dev split (docs/evaluation.md) against 2, 7 and 10 cm: 2 cm pushes took 16
    # greedy pushes per trial; 7 and 10 cm lost 2.4 points of success (the object spins
    # and PPE, trained on 2.5 cm pushes, loses track).
    stage1_max_travel: float | None = 0.05
    # deg: None keeps every greedy push to stage1_max_travel. A number lets stage 1
    # lengthen its pushes while the object goes straight: after a greedy push that turned
    # the object less than this, the next may travel stage1_travel_step further (up to
    # the executor's longest push); after one that turned it more, it is back to
    # stage1_max_travel. (A long push through a PCOM estimate that is off spins the
    # object; one that went straight says the line through PCOM holds.)
    stage1_straight_turn_deg: float | None = None
    stage1_travel_step: float = 0.02                # m: see stage1_straight_turn_deg
    # deg: None pushes along the line through PCOM toward the target (the paper's stage
    # 1). A number pushes a face along its inward normal instead, the one that heads
    # closest to the target within this many degrees, its line through PCOM meeting
    # that face (`face_push_directions`). Why: the pusher-object friction is low (mu =
    # 0.15 in the sim, a cone of 8.5 deg), so a push that meets a face more than that off
    # its normal slides along it: the object goes along the face's normal, not toward
    # the target, and stage 1 drifts (toward the table edge, where the object then falls).
    # Off: on the dev split 30 and 45 deg gained no shown success, stage-1 pushes or
    # falls (docs/diagnosis/stage1_face_pushes).
    stage1_face_turn_deg: float | None = None
    # deg: a face push leans from the face's normal toward the target by up to this,
    # inside the friction cone (see stage1_face_turn_deg).
    stage1_face_lean_deg: float = 5.0
    # None aims every greedy push through PCOM at the target (the paper's direction). A
    # number g steers by what the greedy pushes did: after each, the angle between the
    # object's perceived motion and the direction to the target (it slid along a slanted
    # face, or turned about a PCOM that is off) turns the next pushes' aim g times that
    # angle the other way, summed over the pushes (an integral controller), at most
    # stage1_drift_max_deg, so that the object's motion, not the pusher's, heads for the
    # target. (Dev traces: greedy pushes toward a target in +x carried a thin triangle
    # 30 cm along -y, to the table edge.) Chosen on the dev split against off, 0.5 and 1
    # (docs/diagnosis/stage1_drift): off 0.973 with 15 falls, 0.3 0.987 with 4 (14 trials
    # won, 4 lost) and the fewest greedy pushes (8.39 a trial against 8.65).
    stage1_drift_gain: float | None = 0.3
    stage1_drift_max_deg: float = 45.0              # deg: see stage1_drift_gain
    # m: a greedy push that moved the object less than this says nothing of its drift.
    stage1_drift_min_motion: float = 0.005
    # m: the executor's longest push (push_sim WorldConfig.max_push_length, the
    # ExecutePush limit); a long greedy push is capped to it (the episode's back-offs of
    # a refused push then move its end back too).
    max_push_length: float = workspace.MAX_PUSH_LENGTH
    # Stage 2 stops once the PERCEIVED errors are this far inside the goal's tolerances:
    # perception's error (median 0.3 mm VCOM, 0.4 deg yaw; p90 1.3 deg) must not turn a
    # "reached" into a miss by ground truth. Re-derived on the dev split (2.5-10 mm and
    # 0.75-3 deg move no cell by more than 3 of 700 trials; docs/diagnosis/constants_dev).
    stop_margin_position: float = 0.005
    stop_margin_orientation: float = math.radians(1.5)   # rad, as stop_margin_position
    # Add CAP's component means to the N samples (notes/mdn.md: for planning consider the
    # means too): C more candidates, the most likely pushes of each mode. Off by default:
    # the paper's N is exactly N candidates; with it on, a step scores N + C.
    include_component_means: bool = False
    # Stage 2's candidates and planner (the paper's: CAP, CAP + FDE); the others are the
    # evaluation's baselines.
    proposal: Proposal = Proposal.CAP
    stage2: Stage2 = Stage2.CAP_FDE                 # 'cap_fde' (the paper) or 'greedy' (baseline)
    # What runs CAP's and FDE's forward passes: 'torch' (the models as trained; every
    # stored result) or 'onnxruntime' (the same graphs exported to ONNX, a quarter of
    # CAP's time on one core; outputs within ~1e-7 of torch's, so a decision differs
    # only where candidates' scores tie that closely: docs/evaluation.md).
    inference_runtime: InferenceRuntime = InferenceRuntime.TORCH
    # Rounds of num_samples CAP samples drawn before a step gives up on stage 2 and
    # falls back to a greedy push (all candidates can be unusable near the table edge).
    sample_rounds: int = 3
    # m: least gap between the pusher disc and the PERCEIVED contour at a push's start;
    # the perceived outline can be ~1 px (3.8 mm) off the true one at a corner, and the
    # executor refuses a start on the object. Dev split: translation's best of 2, 3 and
    # 4 mm (docs/diagnosis/constants_dev).
    start_clearance: float = 0.003
    pusher_radius: float = workspace.PUSHER_RADIUS      # m of the pusher disc (push_common.workspace)
    table_half_size: float = workspace.TABLE_HALF_SIZE  # m: the table spans +/- this (push_common.workspace)
    # m: pushes may start and end this far past the table edge (as the sim allows), to
    # turn an object that overhangs it.
    pusher_reach_beyond_table: float = workspace.PUSHER_REACH_BEYOND_TABLE
    # m: no push is chosen that is expected (stage 1: straight along the push; stage 2:
    # by FDE) to take the object's centre closer than this to the table edge; past the
    # edge the object falls off.
    expected_edge_margin: float = 0.01
    # m: None (the paper's planner) or how far inside the table edge stage 2 keeps the
    # estimated PCOM while it turns the object: its sub-goals aim at the target moved in
    # from the edge (by at most stage2_edge_max_shift) until the PCOM, at its distance
    # from the VCOM, stays this far inside the table in any orientation and so does the
    # perceived outline turned about the VCOM. Near the edge a turning object tips off
    # once its centre of mass passes the edge; the success rule's 5 cm leaves the room
    # (stop and success are still judged against the target itself). Chosen on the dev
    # split (docs/diagnosis/edge_aim_dev).
    stage2_edge_clearance: float | None = None
    stage2_edge_max_shift: float = 0.03              # m; see stage2_edge_clearance
    # m: None (the paper's planner) or a band along the table edge: while the perceived
    # outline reaches into it, stage 1's greedy pushes keep to stage1_travel (long pushes
    # spin the object, and there a spin drops it). Chosen on the dev split (as above).
    stage1_short_push_band: float | None = None
    # m: None keeps each CAP sample as drawn. A number moves every sample's start along
    # its own line to this much pusher travel before the first contact with the
    # PERCEIVED contour (the end follows, push_length after it). A push's effect is set by
    # its line and by its travel after contact; the sampled start adds a random 1-12 mm
    # gap from the data collector (fewer millimetres moved) and lands samples on or too
    # close to the object (not executable). Lines that miss the object stay misses.
    # Chosen on the dev split (docs/evaluation.md): 4 mm against as drawn, 2 and 8 mm;
    # re-checked against 3.5 and 5 mm (docs/diagnosis/constants_dev).
    candidate_gap: float | None = 0.004
    # m: a push the executor refuses (its start touches the object) is retried with its
    # start moved back along the push by this much (less where the pusher's reach ends),
    # at most refused_push_retries times: the perceived contour cuts acute corners by a
    # few millimetres, so a start that clears the perceived outline can still touch the
    # true one. A mask that lies inside the true outline (eroded by a pixel or two) needs
    # up to ~3 cm where the line runs into a concave corner: 15 retries (6 cm) against 6
    # took the dev split's masks eroded by 2 px from 0.67 to 0.86 and by 1 px from 0.94 to
    # 0.97 (randomised weights; 25 retries gained nothing more); only episodes that used
    # to end on a refused push change (docs/evaluation.md).
    refused_push_back_off: float = 0.004
    refused_push_retries: int = 15                  # see refused_push_back_off
    # m: pushes are planned on the perceived contour moved this far outward (inward if
    # negative; push_perception.geometry.offset_polygon): for a segmentation known to
    # lie inside (> 0) or outside (< 0) the object's true outline. 0 (the paper's) plans
    # on the contour as perceived; the planner's models still see the masks as perceived.
    contour_offset: float = 0.0
    # Learn the contour offset from touch (push_planner.contour_calibration): after each
    # push, where the executor reports the pusher's first contact, the episode's estimate
    # (starting from contour_offset) moves to the median of what its pushes measured,
    # inward only (a loose segmentation; chosen on the dev split, docs/evaluation.md).
    # Off (the paper's) by default; needs an executor that reports contact_travel.
    calibrate_contour: bool = False
    # Refine PPE's PCOM estimate with FDE (push_planner.pcom_refinement): the PCOM inside
    # the outline under which FDE's predictions of the pushes so far best match what
    # perception saw, PPE's estimate as its prior. It is what both stages plan with
    # (the proposed configuration only; /pcom stays PPE's). Off (the paper's PPE alone)
    # by default; an extension, its own rows (docs/evaluation.md): on the dev split the
    # same full-task success with 8.4 -> 7.0 greedy pushes a trial, translation 649 ->
    # 656 of 700 (docs/diagnosis/pcom_refinement_dev), at ~0.8 ms a stage-2 step.
    refine_pcom: bool = False

    # (low, high) of each number a user may set (a ROS parameter's range too).
    RANGES: typing.ClassVar[dict] = dict(
        push_length=(0.005, 0.1), subgoal_translation=(0.001, 0.2), subgoal_rotation=(0.01, math.pi),
        stage1_switch_distance=(0.0, 0.3), score_translation_scale=(1e-3, 1.0), score_pcom_radius=(0.0, 0.1),
        score_pcom_hypotheses=(2, 64), stage1_max_steps=(1, 1000),
        stage1_edge_margin=(0.0, 0.2), stage1_gap=(0.0, 0.05), stage1_travel=(0.001, 0.1),
        stage1_straight_turn_deg=(0.0, 180.0), stage1_travel_step=(0.0, 0.1),
        stage1_face_turn_deg=(0.0, 90.0), stage1_face_lean_deg=(0.0, 45.0), stage1_drift_gain=(0.0, 2.0),
        stage1_drift_max_deg=(0.0, 90.0), stage1_drift_min_motion=(0.0, 0.1),
        stage1_max_travel=(0.001, 0.2), max_push_length=(0.01, 1.0), stop_margin_position=(0.0, 0.05),
        stop_margin_orientation=(0.0, 0.5), sample_rounds=(1, 100), start_clearance=(0.0, 0.02),
        pusher_radius=(0.001, 0.05), table_half_size=(0.05, 5.0), pusher_reach_beyond_table=(0.0, 0.5),
        expected_edge_margin=(0.0, 0.2), stage2_edge_clearance=(0.0, 0.2),
        stage2_edge_max_shift=(0.0, 0.1), stage1_short_push_band=(0.0, 0.2), candidate_gap=(0.0, 0.05), refused_push_back_off=(0.0, 0.05),
        refused_push_retries=(0, 50), contour_offset=(-0.02, 0.02))

    def __post_init__(self):
        # Accept the enums' values ('uniform', 'greedy') as well as their members.
        object.__setattr__(self, 'proposal', Proposal(self.proposal))
        object.__setattr__(self, 'stage2', Stage2(self.stage2))
        object.__setattr__(self, 'inference_runtime', InferenceRuntime(self.inference_runtime))

    @property
    def pusher_reach(self) -> float:
        """m: how far from the table centre, along x and along y, the pusher may go."""
        return self.table_half_size + self.pusher_reach_beyond_table

    def validate(self):
        """Raise ValueError naming the first field outside its range (RANGES; None, an
        optional length switched off, is in range)."""
        return check_ranges(self)


def planner_config_from_file(path) -> PlannerConfig:
    """PlannerConfig from the planner node's planner.* parameters in a graph parameter
    file (push_bringup's config/graph.yaml form); ValueError naming a bad one."""
    return config_from_file(PlannerConfig, path, node='planner', prefix='planner')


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
    rejected: dict = None               # {reason: count} of the candidates that are not valid


def subgoal_change(vcom, yaw, target_xy, target_yaw, config):
    """The pose change to the sub-goal: the target's, clipped to one step of each."""
    delta = np.asarray(target_xy, dtype=float) - np.asarray(vcom, dtype=float)
    distance = float(np.hypot(*delta))
    if distance > config.subgoal_translation:
        delta *= config.subgoal_translation / distance
    turn = float(np.clip(wrap_angle(target_yaw - yaw), -config.subgoal_rotation, config.subgoal_rotation))
    return float(delta[0]), float(delta[1]), turn


def pcom_hypotheses(pcom_rel, radius, count) -> np.ndarray:
    """(K, 2) PCOMs a stage-2 choice averages its score over: the estimate first, then
    count - 1 points evenly on a circle of `radius` about it; the estimate alone if
    radius is None (see PlannerConfig.score_pcom_radius)."""
    pcom_rel = np.asarray(pcom_rel, dtype=float).reshape(1, 2)
    if radius is None:
        return pcom_rel
    angles = 2.0 * np.pi * np.arange(count - 1) / (count - 1)
    return np.vstack([pcom_rel, pcom_rel + radius * np.column_stack([np.cos(angles), np.sin(angles)])])


def edge_safe_aim(target_xy, vcom, pcom, contour, table_half_size, clearance, max_shift):
    """The position stage 2 aims at for `target_xy` (PlannerConfig.stage2_edge_clearance):
    the target moved in from the table edge, by at most `max_shift`, until an object
    there could turn in place with its PCOM `clearance` inside the table and its outline
    on it; the target itself where it already allows that."""
    vcom = np.asarray(vcom, dtype=float)
    arm = float(np.hypot(*(np.asarray(pcom, dtype=float) - vcom)))
    reach = float(np.max(np.hypot(*(np.asarray(contour, dtype=float) - vcom).T)))
    limit = max(table_half_size - max(clearance + arm, reach), 0.0)
    target = np.asarray(target_xy, dtype=float)
    shift = np.clip(target, -limit, limit) - target
    length = float(np.hypot(*shift))
    if length > max_shift:
        shift *= max_shift / length
    return tuple(target + shift)


def heading_to(point, target_xy) -> float:
    """rad: the direction from `point` to `target_xy` (a greedy push's aim, through PCOM)."""
    return math.atan2(target_xy[1] - point[1], target_xy[0] - point[0])


def start_clearance(contour, starts, pusher_radius):
    """(N,) gap between the pusher disc at each start and the contour, metres (negative
    when the disc overlaps the outline). The gap itself, not the travel to the first
    contact: a glancing push travels further than its gap before it touches."""
    contour, starts = np.asarray(contour, dtype=float), np.asarray(starts, dtype=float)
    vertices, edges = polygon_edges(contour)
    distance = np.sqrt(squared_distance_to_segments(starts, vertices, edges))
    return np.where(points_in_polygon(starts, contour), -distance, distance) - pusher_radius


# m: pushes are planned this much under the executor's longest push, which a push of
# exactly that length fails by rounding (episode.py's back-offs keep to it too).
PUSH_LENGTH_ROUNDING = 0.001


def clearance_back_off(shortfall, normals, directions):
    """How far back along its line each start must move to gain `shortfall` (N,) of
    clearance from a face with outward `normals` (N, 2) it approaches along `directions`
    (N, 2); a glancing approach counts as at least 0.2 of a head-on one."""
    return shortfall / np.maximum(np.einsum('ij,ij->i', normals, -directions), 0.2)


def candidate_checks(contour, starts, ends, contact, config, clearance=None):
    """{reason: (N,) bool} for each way a candidate push is not executable; a candidate
    is valid when no reason holds. In order: the line misses the object within the push,
    the pusher starts on it, it starts closer than `start_clearance`, it is (almost)
    zero length, it leaves the pusher's reach. `clearance`: the starts' clearances, when
    already known."""
    lengths = np.linalg.norm(ends - starts, axis=1)
    reach = config.pusher_reach
    if clearance is None:
        clearance = start_clearance(contour, starts, config.pusher_radius)
    return {'misses': ~contact.in_contact,
            'starts_on_object': contact.overlapping_start,
            'too_close': clearance < config.start_clearance,
            'too_short': lengths <= 1e-3,
            'out_of_reach': ~np.all(np.abs(np.hstack([starts, ends])) <= reach, axis=1)}


def line_contacts(contour, starts, directions, pusher_radius, back=0.25):
    """Where a disc moving along each line (through `starts`, along unit `directions`)
    first touches the contour, cast from `back` metres behind the start: (points
    `back` behind, ContactFeatures of the cast; distance = travel from those points)."""
    far = np.asarray(starts, dtype=float) - directions * back
    return far, contact_features(contour, far, far + directions * (2 * back), pusher_radius)


@dataclasses.dataclass
class SnappedPushes:
    """Pushes moved along their lines (snap_starts), with what the validity check needs."""

    starts: np.ndarray          # (N, 2)
    ends: np.ndarray            # (N, 2)
    contact: ContactFeatures    # of the moved pushes against the contour
    clearance: np.ndarray       # (N,) start_clearance of the moved starts


def snap_starts(contour, starts, ends, gap, push_length, clearance, pusher_radius):
    """Each push moved along its line so that the pusher travels `gap` before it touches
    the contour, then `push_length - gap` in contact; a start that would come closer
    than `clearance` to a slanted face moves further back along the line. Pushes whose
    line misses the object are returned unchanged.

    The moved pushes' contact comes from the cast itself (same point and normal; the
    travel before contact is what the start was moved to), so only the unmoved pushes
    are swept again."""
    contour = np.asarray(contour, dtype=float)
    starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
    lengths = np.linalg.norm(ends - starts, axis=1)
    directions = (ends - starts) / np.maximum(lengths, 1e-12)[:, None]
    far, cast = line_contacts(contour, starts, directions, pusher_radius)
    hits = cast.in_contact & ~cast.overlapping_start & (lengths > 1e-9)
    before = np.where(hits, gap, 0.0)                        # travel before contact, moved pushes
    moved = np.where(hits[:, None], far + directions * (np.where(hits, cast.distance, 0.0) - before)[:, None],
                     starts)
    gaps = start_clearance(contour, moved, pusher_radius)
    # (+1 micrometre: a start exactly at the clearance must not fail `>=` by rounding.)
    shortfall = np.where(hits, clearance + 1e-6 - gaps, 0.0)
    backed = shortfall > 0
    if backed.any():
        extra = clearance_back_off(shortfall[backed], cast.normal[backed], directions[backed])
        moved[backed] -= directions[backed] * extra[:, None]
        before[backed] += extra
        gaps[backed] = start_clearance(contour, moved[backed], pusher_radius)
    new_starts = np.where(hits[:, None], moved, starts)
    new_ends = np.where(hits[:, None], moved + directions * push_length, ends)
    new_lengths = np.where(hits, push_length, lengths)
    contact = ContactFeatures(in_contact=hits & (before <= push_length), point=cast.point.copy(),
                              normal=cast.normal.copy(), distance=before.copy(),
                              overlapping_start=np.zeros(len(starts), bool), length=new_lengths)
    if (~hits).any():
        unmoved = contact_features(contour, starts[~hits], ends[~hits], pusher_radius)
        for field in ('in_contact', 'point', 'normal', 'distance', 'overlapping_start'):
            getattr(contact, field)[~hits] = getattr(unmoved, field)
    return SnappedPushes(new_starts, new_ends, contact, gaps)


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
        self.cap_model, self.fde_model = bundle.cap.model, bundle.fde.model
        if config.inference_runtime == InferenceRuntime.ONNXRUNTIME:
            from push_planner.models.onnx_runtime import onnx_runtime_model   # (an optional package)
            size = int(bundle.cap.model.encoder.config['input_size'])
            self.cap_model = onnx_runtime_model(bundle.cap.model, (torch.zeros(1, 2, size, size), torch.zeros(1, 2)),
                                                dynamic_batch=False)
            self.fde_model = onnx_runtime_model(bundle.fde.model,
                                                (torch.zeros(2, bundle.fde.model.config['input_dim']),))

    def warm_up(self, num_samples=50):
        """One stage-1 and one stage-2 decision on a synthetic 6 cm square at the table's
        centre, so that the first real push does not pay for torch's first calls (kernel
        choice, allocations): without it the first stage-2 step of a goal was the
        slowest. Returns the seconds it took."""
        started = time.perf_counter()
        square = np.array([[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]])
        mask = polygon_mask(square, self.camera, self.plane_z)
        features = compute_features(mask, self.camera, self.plane_z)
        vcom = np.asarray(features.vcom, dtype=float)
        self.greedy_push(features.contour, vcom, (0.1, 0.0), 0.1, vcom=vcom)
        self.choose_push(mask, features, 0.0, vcom, (0.1, 0.0), math.pi / 2, num_samples,
                         torch.Generator().manual_seed(0))
        return time.perf_counter() - started

    def planning_contour(self, contour, offset=None):
        """The perceived contour pushes are planned on: moved outward by `offset` (m;
        None: PlannerConfig.contour_offset)."""
        offset = self.config.contour_offset if offset is None else offset
        return contour if offset == 0 else offset_polygon(contour, offset)

    # ------------------------------------------------------------ stage 1
    def within_reach(self, points):
        reach = self.config.pusher_reach
        return bool(np.all(np.abs(np.asarray(points)) <= reach))

    def reach_along(self, point, direction):
        """How far `point` can move along unit `direction` and stay within the pusher's
        reach (0 if it is already outside)."""
        reach = self.config.pusher_reach
        point, direction = np.asarray(point, dtype=float), np.asarray(direction, dtype=float)
        if np.any(np.abs(point) > reach):
            return 0.0
        limits = [((reach if d > 0 else -reach) - p) / d for p, d in zip(point, direction) if abs(d) > 1e-12]
        return float(max(0.0, min(limits))) if limits else math.inf

    def face_push_directions(self, contour, pcom, heading):
        """(M, 2) unit directions of face pushes (PlannerConfig.stage1_face_turn_deg),
        closest to `heading` (rad) first: each contour edge's inward normal, leaned toward
        the heading by up to stage1_face_lean_deg, kept where it turns at most
        stage1_face_turn_deg from the heading and where a disc moving along it through
        `pcom` first meets that edge, a pusher radius or more from its ends."""
        cfg = self.config
        contour = np.asarray(contour, dtype=float)
        if signed_area(contour) < 0:
            contour = contour[::-1]
        starts, vectors = polygon_edges(contour)
        lengths = np.hypot(vectors[:, 0], vectors[:, 1])
        usable = lengths > 2 * cfg.pusher_radius
        starts, vectors, lengths = starts[usable], vectors[usable], lengths[usable]
        outward = right_unit_normals(vectors, lengths)   # CCW
        normal_angles = np.arctan2(-outward[:, 1], -outward[:, 0])
        lean = np.radians(cfg.stage1_face_lean_deg)
        angles = normal_angles + np.clip(wrap_angle(heading - normal_angles), -lean, lean)
        turns = np.abs(wrap_angle(angles - heading))
        keep = turns <= np.radians(cfg.stage1_face_turn_deg)
        if not keep.any():
            return np.zeros((0, 2))
        angles, turns = angles[keep], turns[keep]
        starts, vectors, lengths, outward = starts[keep], vectors[keep], lengths[keep], outward[keep]
        directions = np.column_stack([np.cos(angles), np.sin(angles)])
        _, contact = line_contacts(contour, np.repeat(np.asarray(pcom, dtype=float)[None], len(angles), axis=0),
                                   directions, cfg.pusher_radius)
        along = np.einsum('ij,ij->i', contact.point - starts, vectors) / lengths
        on_face = (contact.in_contact & (np.einsum('ij,ij->i', contact.normal, outward) > math.cos(math.radians(1.0)))
                   & (along >= cfg.pusher_radius) & (along <= lengths - cfg.pusher_radius))
        order = np.argsort(turns[on_face], kind='stable')
        return directions[on_face][order]

    def greedy_push(self, contour, pcom, target_xy, remaining, vcom=None, long_pushes=True, max_travel=None,
                    contour_offset=None, face_pushes=True, aim_correction=0.0):
        """Push through `pcom` toward `target_xy`: start just before the contour on the
        line through PCOM, travel at most the remaining distance (and at most
        stage1_max_travel, or `max_travel` if given, with `long_pushes`, shrunk until the
        object's expected centre stays expected_edge_margin inside the table;
        stage1_travel without). None if no such push starts on the table (then the
        direction is turned by up to 40 degrees). With `face_pushes` and
        stage1_face_turn_deg set, the face pushes are tried first (face_push_directions).
        `contour_offset`: see planning_contour. `aim_correction` (rad) turns the pushes'
        line from the one toward the target (stage1_drift_gain), while the object is
        still expected to move toward the target (the edge check)."""
        cfg = self.config
        contour = self.planning_contour(contour, contour_offset)
        heading = heading_to(pcom, target_xy)
        turns = np.radians([0, 10, -10, 20, -20, 30, -30, 40, -40])
        # (push direction, the object's expected motion direction) pairs.
        directions = [(np.array([math.cos(heading + aim_correction + turn), math.sin(heading + aim_correction + turn)]),
                       np.array([math.cos(heading + turn), math.sin(heading + turn)])) for turn in turns]
        if face_pushes and cfg.stage1_face_turn_deg is not None:
            directions = [(d, d) for d in self.face_push_directions(contour, pcom, heading)] + directions
        longest = (cfg.stage1_travel if cfg.stage1_max_travel is None or not long_pushes
                   else max(cfg.stage1_max_travel if max_travel is None else max_travel, cfg.stage1_travel))
        travels = [min(longest, max(remaining, 0.002))]
        while travels[-1] > cfg.stage1_travel + 1e-9:
            travels.append(max(travels[-1] / 2, min(cfg.stage1_travel, travels[0])))
        centre = np.asarray(pcom if vcom is None else vcom, dtype=float)
        for direction, motion in directions:
            far, contact = line_contacts(contour, np.asarray(pcom, dtype=float)[None], direction[None],
                                         cfg.pusher_radius)
            if not contact.in_contact[0]:
                continue
            start = far[0] + direction * (contact.distance[0] - cfg.stage1_gap)
            # Along a slanted face the disc comes closer than the gap along the line:
            # start further back (the end stays, so the travel after contact does too).
            shortfall = cfg.start_clearance - start_clearance(contour, start[None], cfg.pusher_radius)[0]
            back = (float(clearance_back_off(np.array([shortfall]), contact.normal, direction[None])[0])
                    if shortfall > 0 else 0.0)
            longest_stroke = cfg.max_push_length - PUSH_LENGTH_ROUNDING - cfg.stage1_gap - back
            for travel in travels:
                travel = min(travel, max(longest_stroke, min(cfg.stage1_travel, travel)))
                end = start + direction * (cfg.stage1_gap + travel)
                # A push expected to carry the VCOM within expected_edge_margin of the edge is not taken.
                expected = centre + motion * travel
                if self.within_reach([start - direction * back, end]) and np.all(
                        np.abs(expected) <= cfg.table_half_size - cfg.expected_edge_margin):
                    return Decision(start - direction * back, end,
                                    (float(direction[0] * travel), float(direction[1] * travel), 0.0))
        return None

    def stage1_long_pushes(self, contour) -> bool:
        """Whether stage 1 may push long now: not while the perceived outline reaches
        into stage1_short_push_band along the table edge."""
        band = self.config.stage1_short_push_band
        return band is None or float(np.max(np.abs(contour))) <= self.config.table_half_size - band

    # ------------------------------------------------------------ stage 2
    def stage2_aim(self, target_xy, vcom, pcom, contour):
        """The position stage 2's sub-goals head for: `target_xy`, or with
        stage2_edge_clearance set, edge_safe_aim's."""
        cfg = self.config
        if cfg.stage2_edge_clearance is None:
            return target_xy
        return edge_safe_aim(target_xy, vcom, pcom, contour, cfg.table_half_size, cfg.stage2_edge_clearance,
                             cfg.stage2_edge_max_shift)

    def fde_fields(self, mask, features, action_rel, contact, valid):
        """FDE's inputs but PCOM, for pushes `action_rel` (N, 4; relative to the VCOM) with
        their ContactFeatures against the planning contour: a push that is not `valid`
        (misses) enters with its contact at the VCOM and a zero normal."""
        count = len(action_rel)
        vcom = np.asarray(features.vcom, dtype=float)
        contact_point = np.where(valid[:, None], contact.point, vcom)
        footprint = (mask_second_moments(mask, self.camera, self.plane_z)[None]
                     if self.bundle.fde.model.config.get('footprint') else None)
        return dict(action_rel=action_rel, contact_rel=contact_point - vcom,
                    normal=np.where(valid[:, None], contact.normal, 0.0),
                    vcom=np.broadcast_to(vcom, (count, 2)), area=np.full((count, 1), features.area),
                    footprint=None if footprint is None else np.broadcast_to(footprint, (count, 3)))

    def pcom_refiner(self):
        """A PcomRefiner on this planner's FDE (and its runtime), for one episode."""
        from push_planner.pcom_refinement import PcomRefiner
        return PcomRefiner(self.bundle.fde, model=self.fde_model)

    def executed_push_fields(self, observation, start, end, contour_offset=None):
        """FDE's inputs but PCOM for one executed push from the observation before it
        (the refiner's history: pcom_refinement)."""
        contour = self.planning_contour(observation.features.contour, contour_offset)
        starts, ends = np.asarray(start, dtype=float)[None], np.asarray(end, dtype=float)[None]
        contact = contact_features(contour, starts, ends, self.config.pusher_radius)
        vcom = np.asarray(observation.features.vcom, dtype=float)
        action_rel = np.hstack([starts, ends]) - np.concatenate([vcom, vcom])
        return self.fde_fields(observation.mask, observation.features, action_rel, contact, contact.in_contact)

    # inference_mode, not no_grad: no autograd bookkeeping at all (about 0.1 ms of a
    # 3 ms decision); nothing this returns is ever differentiated.
    @torch.inference_mode()
    def choose_push(self, mask, features, yaw, pcom, target_xy, target_yaw, num_samples,
                    generator, use_fde=True, timings=None, contour_offset=None):
        """Stage-2 decision (see module docstring); None if no candidate is executable.

        `timings`, a dict, receives the seconds spent in each stage (for the benchmark);
        `contour_offset`: see planning_contour.
        """
        cfg = self.config
        clock = StageClock(timings)
        vcom = np.asarray(features.vcom, dtype=float)
        vcom_twice = np.concatenate([vcom, vcom])        # an action's start and end are both relative to it
        contour = self.planning_contour(features.contour, contour_offset)
        subgoal = subgoal_change(vcom, yaw, target_xy, target_yaw, cfg)
        pcom_rel = (np.asarray(pcom, dtype=float) - vcom)[None]
        if cfg.proposal == Proposal.UNIFORM:
            # No masks needed. numpy draws, seeded from the episode's generator.
            rng = np.random.default_rng(int(torch.randint(2 ** 62, (1,), generator=generator)))
            starts, ends = contour_pushes(contour, num_samples, rng, cfg.push_length,
                                          pusher_radius=cfg.pusher_radius)
            action_rel = np.hstack([starts, ends]) - vcom_twice
        else:
            subgoal_mask = transform_mask(mask, self.camera, subgoal[0], subgoal[1], subgoal[2], vcom, self.plane_z)
            crops = torch.as_tensor(self.crop(mask, subgoal_mask, vcom)[None])
            clock.lap('subgoal mask + crop')
            cap = self.bundle.cap
            mixture = self.cap_model(crops_tensor(crops), cap.normalizer.normalize('pcom_rel', as_tensor(pcom_rel)))
            sampled = mixture.sample(num_samples, generator=generator)[0]
            if cfg.include_component_means:
                sampled = torch.cat([sampled, mixture.component_means()[0][0]])
            action_rel = cap.normalizer.denormalize('action_rel', sampled).double().numpy()
        clock.lap('CAP forward + sampling')
        actions = action_rel + vcom_twice
        if cfg.candidate_gap is not None and cfg.proposal == Proposal.CAP:
            snapped = snap_starts(contour, actions[:, :2], actions[:, 2:], cfg.candidate_gap,
                                  cfg.push_length, cfg.start_clearance, cfg.pusher_radius)
            actions = np.hstack([snapped.starts, snapped.ends])
            action_rel = actions - vcom_twice
            contact, clearance = snapped.contact, snapped.clearance
        else:
            contact = contact_features(contour, actions[:, :2], actions[:, 2:], cfg.pusher_radius)
            clearance = None
        starts, ends = actions[:, :2], actions[:, 2:]
        checks = candidate_checks(contour, starts, ends, contact, cfg, clearance)
        valid = ~np.any(np.stack(list(checks.values())), axis=0)
        decision = Decision(None, None, subgoal, actions, valid,
                            rejected={reason: int(hit.sum()) for reason, hit in checks.items()})
        clock.lap('contact features')
        if not valid.any():
            return None
        if not use_fde:
            index = int(np.flatnonzero(valid)[torch.randint(int(valid.sum()), (1,), generator=generator).item()])
        else:
            count = len(actions)
            fields = self.fde_fields(mask, features, action_rel, contact, valid)
            pcoms = pcom_hypotheses(pcom_rel[0], cfg.score_pcom_radius, cfg.score_pcom_hypotheses)
            hypotheses = len(pcoms)
            # (count, d) -> (hypotheses * count, d), hypothesis-major
            fields = {name: None if values is None else np.tile(values, (hypotheses, 1))
                      for name, values in fields.items()}
            predictions = fde_predict(self.fde_model, self.bundle.fde.normalizer,
                                      pcom_rel=np.repeat(pcoms, count, axis=0), **fields)
            predictions = predictions.reshape(hypotheses, count, 3)
            predicted = predictions[0]          # given the estimate itself
            scale = np.array([cfg.score_translation_scale, cfg.score_translation_scale, cfg.subgoal_rotation])
            error = np.mean(np.sum(((predictions - np.array(subgoal)) / scale) ** 2, axis=2), axis=0)
            # Never choose a push FDE expects to take the object's centre within
            # expected_edge_margin of the table edge: past the edge the object falls off.
            off_table = np.any(np.abs(vcom + predicted[:, :2]) > cfg.table_half_size - cfg.expected_edge_margin,
                               axis=1)
            error[~valid | off_table] = np.inf
            if not np.isfinite(error).any():
                return None
            index = int(np.argmin(error))
            decision.predicted = predicted
        decision.chosen = index
        decision.start, decision.end = starts[index].copy(), ends[index].copy()
        clock.lap('FDE + choice')
        return decision
