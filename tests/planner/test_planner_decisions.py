"""Stage 1 (greedy through the PCOM) and stage 2 (CAP samples scored by FDE) decisions,
checked against geometry and model outputs recomputed here, not by the planner."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from shapely.geometry import Point, Polygon

from push_perception.contacts import contact_features
from push_perception.features import mask_second_moments
from push_planner.models.bundle import load_bundle
from push_planner.models.fde import FDE_INPUT_FIELDS
from push_planner.planner import PlannerConfig, TwoStagePlanner, subgoal_change
from push_learning.training.loop import TrainConfig
from push_learning.training.train_fde import train_fde

from planner_support import TARGET_ROTATION, TARGET_XY, square

TABLE = 0.3
REACH = TABLE + PlannerConfig().pusher_reach_beyond_table   # pushes may start past the edge


def line_distance(point, start, end):
    """Distance from `point` to the infinite line through start and end."""
    direction = (end - start) / np.linalg.norm(end - start)
    rel = np.asarray(point) - start
    return abs(rel[0] * direction[1] - rel[1] * direction[0])


def gap(contour, start, radius):
    """Gap between the pusher disc at `start` and the contour (negative if inside), via shapely."""
    polygon = Polygon(contour)
    distance = polygon.exterior.distance(Point(start))
    return (-distance if polygon.contains(Point(start)) else distance) - radius


# ------------------------------------------------------------------ stage 1

def test_greedy_push_goes_through_the_pcom_toward_the_target(planner, scene):
    contour, cfg = scene.features.contour, planner.config
    pcom = scene.features.vcom + np.array([0.006, -0.004])
    target = np.array([-0.2, 0.15])
    # Short pushes (stage 2's fallback); long ones: test_long_greedy_pushes_...
    decision = planner.greedy_push(contour, pcom, target, remaining=0.3, long_pushes=False)
    start, end = decision.start, decision.end
    assert line_distance(pcom, start, end) < 1e-9
    direction = (end - start) / np.linalg.norm(end - start)
    heading = (target - pcom) / np.linalg.norm(target - pcom)
    assert direction @ heading == pytest.approx(1.0, abs=1e-12)
    # Starts off the object, stage1_gap before the contact, and touches it within the push.
    assert gap(contour, start, cfg.pusher_radius) > 0 and not Polygon(contour).contains(Point(start))
    contact = contact_features(contour, start[None], end[None], cfg.pusher_radius)
    assert contact.in_contact[0] and contact.distance[0] >= cfg.stage1_gap - 1e-9
    # A slanted face may push the start back further; the travel after contact is kept.
    assert np.linalg.norm(end - start) >= cfg.stage1_gap + cfg.stage1_travel - 1e-12
    assert np.linalg.norm(end - start) - contact.distance[0] == pytest.approx(cfg.stage1_travel, abs=1e-9)
    assert np.all(np.abs([start, end]) <= REACH)
    assert decision.subgoal[2] == 0.0


def test_greedy_push_is_shortened_near_the_target(planner, scene):
    contour, cfg = scene.features.contour, planner.config
    pcom = scene.features.vcom
    far = planner.greedy_push(contour, pcom, (0.2, 0.0), remaining=0.3, long_pushes=False)
    near = planner.greedy_push(contour, pcom, (0.2, 0.0), remaining=0.012)
    assert np.allclose(near.start, far.start)                      # same line, same start
    assert np.linalg.norm(near.end - near.start) == pytest.approx(
        np.linalg.norm(far.end - far.start) - cfg.stage1_travel + 0.012, abs=1e-12)
    assert math.hypot(*near.subgoal[:2]) == pytest.approx(0.012, abs=1e-12)


def test_greedy_push_turns_away_from_the_table_edge(planner):
    # Straight through the PCOM toward -x the push would start beyond the pusher's reach
    # (x = 0.33); turned by up to 30 degrees it still meets the +x side too far out;
    # turned by 40 it starts within reach.
    cfg = planner.config
    contour, pcom = square((0.305, 0.0), 0.02), np.array([0.305, 0.015])
    assert 0.325 + cfg.pusher_radius + cfg.stage1_gap > REACH
    decision = planner.greedy_push(contour, pcom, (-0.2, 0.015), remaining=0.3)
    assert decision is not None and np.all(np.abs([decision.start, decision.end]) <= REACH)
    direction = (decision.end - decision.start) / np.linalg.norm(decision.end - decision.start)
    turn = math.degrees(math.acos(np.clip(direction @ np.array([-1.0, 0.0]), -1, 1)))
    assert turn == pytest.approx(40.0, abs=1e-6)
    assert line_distance(pcom, decision.start, decision.end) < 1e-9
    assert gap(contour, decision.start, cfg.pusher_radius) > 0
    # In the corner, every direction within 40 degrees starts off the table: no greedy push.
    assert planner.greedy_push(square((0.31, 0.31), 0.015), (0.31, 0.31), (-0.2, -0.2), 0.3) is None


# ------------------------------------------------------------------ stage 2

N = 500


def decide(planner, scene, seed, use_fde=True, num_samples=N, pcom=None):
    features = scene.features
    pcom = features.vcom + np.array([0.004, -0.003]) if pcom is None else pcom
    return planner.choose_push(scene.mask, features, scene.pose[2], pcom, TARGET_XY, scene.pose[2] + TARGET_ROTATION,
                               num_samples, torch.Generator().manual_seed(seed), use_fde=use_fde)


def executable(contour, actions, cfg):
    """(N,) which candidate pushes are executable, recomputed with shapely: they touch the
    object, start at least start_clearance from the contour, and lie on the table."""
    starts, ends = actions[:, :2], actions[:, 2:]
    contact = contact_features(contour, starts, ends, cfg.pusher_radius)
    gaps = np.array([gap(contour, s, cfg.pusher_radius) for s in starts])
    on_table = np.all(np.abs(actions) <= cfg.table_half_size, axis=1)
    return contact.in_contact & on_table, gaps


def test_chosen_push_is_executable(planner, scene):
    cfg, contour = planner.config, scene.features.contour
    decision = decide(planner, scene, seed=0)
    # N samples, then CAP's component means (PlannerConfig.include_component_means).
    count = N + (planner.bundle.cap.model.config["num_components"] if cfg.include_component_means else 0)
    assert decision.candidates.shape == (count, 4) and decision.valid.shape == (count,)
    assert np.array_equal(decision.start, decision.candidates[decision.chosen, :2])
    assert np.array_equal(decision.end, decision.candidates[decision.chosen, 2:])
    touches, gaps = executable(contour, decision.candidates, cfg)
    assert decision.valid[decision.chosen] and touches[decision.chosen]
    assert gaps[decision.chosen] >= cfg.start_clearance - 1e-9
    # Every candidate the planner calls valid is executable (the gap is the disc's distance
    # to the outline, not the travel until contact, which is longer for a glancing push) ...
    assert np.all(touches[decision.valid]) and np.all(gaps[decision.valid] >= cfg.start_clearance - 1e-9)
    # ... and every executable one (clear of the tolerance band) is called valid.
    assert np.all(decision.valid[touches & (gaps >= cfg.start_clearance + 1e-9)])
    assert 0 < decision.valid.sum() < len(decision.candidates)


def test_chosen_push_minimises_the_scaled_error(planner, bundle, scene):
    cfg, features = planner.config, scene.features
    pcom = features.vcom + np.array([0.004, -0.003])
    decision = decide(planner, scene, seed=1, pcom=pcom)
    actions, vcom = decision.candidates, features.vcom
    count = len(actions)   # N samples, plus CAP's component means when the config adds them
    assert count == N + (bundle.cap.model.config["num_components"] if cfg.include_component_means else 0)
    contact = contact_features(features.contour, actions[:, :2], actions[:, 2:], cfg.pusher_radius)
    valid = decision.valid
    raw = {"action_rel": actions - np.tile(vcom, 2),
           "contact_rel": np.where(valid[:, None], contact.point - vcom, 0.0),
           "normal": np.where(valid[:, None], contact.normal, 0.0),
           "vcom": np.tile(vcom, (count, 1)), "pcom_rel": np.tile(pcom - vcom, (count, 1)),
           "area": np.full((count, 1), features.area)}
    normalizer = bundle.fde.normalizer
    columns = [(raw[name] - normalizer.stats[name][0].numpy()) / normalizer.stats[name][1].numpy()
               for name, _ in FDE_INPUT_FIELDS]
    with torch.no_grad():
        out = bundle.fde.model(torch.as_tensor(np.concatenate(columns, axis=1), dtype=torch.float32)).double().numpy()
    mean, std = (t.double().numpy() for t in normalizer.stats["delta_pose"])
    predicted = out * std + mean
    assert np.allclose(decision.predicted, predicted, atol=1e-6)
    subgoal = subgoal_change(vcom, scene.pose[2], TARGET_XY, scene.pose[2] + TARGET_ROTATION, cfg)
    assert decision.subgoal == pytest.approx(subgoal)
    scale = np.array([cfg.score_translation_scale, cfg.score_translation_scale, cfg.subgoal_rotation])
    error = np.sum(((predicted - subgoal) / scale) ** 2, axis=1)
    error[np.any(np.abs(vcom + predicted[:, :2]) > cfg.table_half_size - cfg.expected_edge_margin, axis=1)] = np.inf
    best = np.flatnonzero(valid)[np.argmin(error[valid])]
    assert decision.chosen == best
    assert error[decision.chosen] <= error[valid].min() + 1e-9
    assert error[decision.chosen] > error.min() or valid[np.argmin(error)]   # invalid ones may score better


def test_a_push_frame_footprint_fde_is_fed_the_turned_inputs_and_its_output_turned_back(weights_dir, environment,
                                                                                        scene, tmp_path):
    """The extension FDE in the planner: each candidate's vectors turned into its push's
    frame, the mask's second moments with them, and the predicted (dx, dy) turned back;
    recomputed here with rotation matrices."""
    path = tmp_path / "fde_footprint.pt"
    train_fde(weights_dir / "data", path, TrainConfig(epochs=1, max_steps=3, batch_size=200, progress=False),
              val_fraction=0.25, model_config={"frame": "push", "footprint": True})
    bundle = load_bundle(weights_dir, fde=path)
    planner = TwoStagePlanner(bundle, environment.perceiver.camera)
    features, pcom = scene.features, scene.features.vcom + np.array([0.004, -0.003])
    decision = decide(planner, scene, seed=1, pcom=pcom)
    vcom, valid, cfg = features.vcom, decision.valid, planner.config
    actions = decision.candidates
    contact = contact_features(features.contour, actions[:, :2], actions[:, 2:], cfg.pusher_radius)
    sxx, syy, sxy = mask_second_moments(scene.mask, planner.camera, planner.plane_z)
    normalizer, columns = bundle.fde.normalizer, []
    expected = np.empty((len(actions), 3))
    for i, action in enumerate(actions):
        travel = action[2:] - action[:2]
        angle = math.atan2(travel[1], travel[0])
        turn = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])   # push -> table
        into = turn.T
        tensor = into @ np.array([[sxx, sxy], [sxy, syy]]) @ into.T
        raw = {"action_rel": np.concatenate([into @ (action[:2] - vcom), into @ (action[2:] - vcom)]),
               "contact_rel": into @ (contact.point[i] - vcom) if valid[i] else np.zeros(2),
               "normal": into @ contact.normal[i] if valid[i] else np.zeros(2),
               "vcom": vcom, "pcom_rel": into @ (pcom - vcom), "area": np.array([features.area]),
               "footprint": np.array([tensor[0, 0], tensor[1, 1], tensor[0, 1]])}
        row = np.concatenate([(raw[name] - normalizer.stats[name][0].numpy()) / normalizer.stats[name][1].numpy()
                              for name, _ in bundle.fde.model.input_fields])
        with torch.no_grad():
            out = bundle.fde.model(torch.as_tensor(row[None], dtype=torch.float32)).double().numpy()[0]
        mean, std = (t.double().numpy() for t in normalizer.stats["delta_pose"])
        change = out * std + mean
        expected[i] = [*(turn @ change[:2]), change[2]]
    assert bundle.fde.model.input_fields[-1][0] == "footprint"
    assert np.allclose(decision.predicted, expected, atol=1e-6)


def test_no_fde_picks_a_valid_candidate_at_random(planner, scene):
    chosen = set()
    for seed in range(6):
        decision = decide(planner, scene, seed=seed, use_fde=False, num_samples=50)
        assert decision.valid[decision.chosen] and decision.predicted is None
        chosen.add((decision.chosen, tuple(decision.start)))
    assert len(chosen) > 1


def test_same_generator_seed_same_decision(planner, scene):
    first, again, other = (decide(planner, scene, seed=s) for s in (5, 5, 6))
    assert np.array_equal(first.candidates, again.candidates) and first.chosen == again.chosen
    assert np.array_equal(first.start, again.start) and np.array_equal(first.end, again.end)
    assert not np.array_equal(first.candidates, other.candidates)


def test_a_warm_up_changes_no_decision(planner, bundle, scene):
    """The warm-up (run when the planner node gets its camera) only runs the models."""
    warmed = TwoStagePlanner(bundle, planner.camera, planner.config)
    assert warmed.warm_up() > 0
    first, second = decide(planner, scene, seed=3), decide(warmed, scene, seed=3)
    assert np.array_equal(first.candidates, second.candidates)
    assert np.array_equal(first.start, second.start) and np.array_equal(first.end, second.end)


def test_no_executable_candidate_gives_none(bundle, scene, planner):
    tiny_table = TwoStagePlanner(bundle, planner.camera, PlannerConfig(table_half_size=0.001))
    assert decide(tiny_table, scene, seed=0) is None


# ------------------------------------------------------------------ issue 10: candidate checks, snapped starts, long greedy pushes

def test_candidate_checks_name_each_reason():
    from push_planner.planner import candidate_checks
    cfg = PlannerConfig()
    contour = square((0.0, 0.0), 0.02)
    starts = np.array([[-0.04, 0.05],     # passes above the square: misses
                       [0.0, 0.0],        # starts inside
                       [-0.026, 0.0],     # disc 1 mm from the face: too close
                       [-0.04, 0.0],      # 0.5 mm long: too short
                       [-0.34, 0.0],      # starts past the pusher's reach (table 0.3 + 0.03)
                       [-0.035, 0.0]])    # a good push
    ends = starts + np.array([[0.025, 0.0]])
    ends[3] = starts[3] + np.array([0.0005, 0.0])
    ends[4] = starts[4] + np.array([0.5, 0.0])      # long enough to touch, but from out of reach
    contact = contact_features(contour, starts, ends, cfg.pusher_radius)
    checks = candidate_checks(contour, starts, ends, contact, cfg)
    assert checks['misses'].tolist() == [True, False, False, True, False, False]
    assert checks['starts_on_object'].tolist() == [False, True, False, False, False, False]
    assert checks['too_close'].tolist() == [False, True, True, False, False, False]
    assert checks['too_short'].tolist() == [False, False, False, True, False, False]
    assert checks['out_of_reach'].tolist() == [False, False, False, False, True, False]


def test_snapped_starts_keep_each_line_and_touch_after_the_gap():
    from push_planner.planner import snap_starts
    cfg = PlannerConfig()
    contour = square((0.0, 0.0), 0.02)
    rng = np.random.default_rng(3)
    angles = rng.uniform(-math.pi, math.pi, 40)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    # Lines through points inside the square, starts anywhere along them (on, near, far).
    through = rng.uniform(-0.015, 0.015, (40, 2))
    starts = through - directions * rng.uniform(-0.01, 0.05, 40)[:, None]
    ends = starts + directions * 0.025
    misses = np.array([[0.1, 0.1]]), np.array([[0.125, 0.1]])      # a line far from the object
    starts, ends = np.vstack([starts, misses[0]]), np.vstack([ends, misses[1]])
    gap_before = 0.004
    snapped = snap_starts(contour, starts, ends, gap_before, 0.025, cfg.start_clearance, cfg.pusher_radius)
    new_starts, new_ends = snapped.starts, snapped.ends
    # Its contact features and clearances are those of the moved pushes, swept afresh here.
    swept = contact_features(contour, new_starts, new_ends, cfg.pusher_radius)
    for field in ('in_contact', 'overlapping_start'):
        assert np.array_equal(getattr(snapped.contact, field), getattr(swept, field))
    for field in ('point', 'normal', 'distance', 'length'):
        assert np.allclose(getattr(snapped.contact, field), getattr(swept, field), atol=1e-9, equal_nan=True)
    assert np.allclose(snapped.clearance, [gap(contour, s, cfg.pusher_radius) for s in new_starts], atol=1e-9)
    assert np.allclose(new_starts[-1], starts[-1]) and np.allclose(new_ends[-1], ends[-1])
    new_starts, new_ends, through = new_starts[:-1], new_ends[:-1], through
    assert np.allclose(np.linalg.norm(new_ends - new_starts, axis=1), 0.025)
    for k in range(40):
        assert line_distance(through[k], new_starts[k], new_ends[k]) < 1e-9     # same line ...
        assert (new_ends[k] - new_starts[k]) @ directions[k] > 0                 # ... same way
        assert gap(contour, new_starts[k], cfg.pusher_radius) >= cfg.start_clearance - 1e-9
    contact = contact_features(contour, new_starts, new_ends, cfg.pusher_radius)
    assert np.all(contact.in_contact) and not np.any(contact.overlapping_start)
    # The travel before contact is the gap, or more where a slanted face needed clearance.
    assert np.all(contact.distance >= gap_before - 1e-9)
    assert np.median(contact.distance) == pytest.approx(gap_before, abs=1e-9)


def test_choose_push_with_snapped_candidates(bundle, planner, scene):
    import dataclasses
    snapped = TwoStagePlanner(bundle, planner.camera, dataclasses.replace(planner.config, candidate_gap=0.004))
    raw, moved = decide(planner, scene, seed=2), decide(snapped, scene, seed=2)
    assert moved.valid.mean() >= raw.valid.mean()
    assert sum(moved.rejected.values()) <= sum(raw.rejected.values())
    contour, cfg = scene.features.contour, snapped.config
    candidates = moved.candidates[moved.valid]
    contact = contact_features(contour, candidates[:, :2], candidates[:, 2:], cfg.pusher_radius)
    assert np.all(contact.distance >= 0.004 - 1e-9)
    assert np.allclose(np.linalg.norm(candidates[:, 2:] - candidates[:, :2], axis=1), cfg.push_length)
    assert moved.valid[moved.chosen]


def test_long_greedy_pushes_while_far_and_short_near_the_edge(bundle, planner, scene):
    import dataclasses
    cfg = dataclasses.replace(planner.config, stage1_max_travel=0.06)
    long_planner = TwoStagePlanner(bundle, planner.camera, cfg)
    contour, vcom = scene.features.contour, scene.features.vcom
    far = long_planner.greedy_push(contour, vcom, (-0.25, 0.0), remaining=0.3, vcom=vcom)
    contact = contact_features(contour, far.start[None], far.end[None], cfg.pusher_radius)
    assert np.linalg.norm(far.end - far.start) - contact.distance[0] == pytest.approx(0.06, abs=1e-9)
    # Not in stage 2's fallback, and never further than the target.
    short = long_planner.greedy_push(contour, vcom, (-0.25, 0.0), remaining=0.3, vcom=vcom, long_pushes=False)
    assert math.hypot(*short.subgoal[:2]) == pytest.approx(cfg.stage1_travel)
    near = long_planner.greedy_push(contour, vcom, (-0.25, 0.0), remaining=0.05, vcom=vcom)
    assert math.hypot(*near.subgoal[:2]) == pytest.approx(0.05)
    # Toward the edge: shortened so that the expected centre stays 1 cm inside the table.
    # Never longer than the executor takes.
    longest = TwoStagePlanner(bundle, planner.camera, dataclasses.replace(cfg, stage1_max_travel=0.2))
    capped = longest.greedy_push(contour, vcom, (-0.25, 0.0), remaining=0.4, vcom=vcom)
    stroke = np.linalg.norm(capped.end - capped.start)
    assert stroke == pytest.approx(cfg.max_push_length - 0.001, abs=1e-9)
    # (0.25 + 0.06 would be past it; halved, 0.25 + 0.03 is not.)
    edge = square((0.25, 0.0), 0.02)
    toward = long_planner.greedy_push(edge, (0.25, 0.0), (0.35, 0.0), remaining=0.3, vcom=(0.25, 0.0))
    assert math.hypot(*toward.subgoal[:2]) == pytest.approx(0.03)


# ------------------------------------------------------------------ issue 10: stage 1's face pushes

def rotated_square(centre, half, angle):
    corners = square((0.0, 0.0), half)
    c, s = math.cos(angle), math.sin(angle)
    return corners @ np.array([[c, s], [-s, c]]) + np.asarray(centre)


def test_face_pushes_follow_a_face_normal_that_heads_toward_the_target(bundle, planner):
    import dataclasses
    faces = TwoStagePlanner(bundle, planner.camera, dataclasses.replace(planner.config, stage1_face_turn_deg=45.0))
    contour = square((0.0, 0.0), 0.03)
    # Heading 30 deg: the face pushed toward +x (normal 0 deg), leaned 5 deg toward the heading.
    directions = faces.face_push_directions(contour, (0.0, 0.0), math.radians(30))
    assert np.degrees(np.arctan2(directions[:, 1], directions[:, 0])) == pytest.approx([5.0])
    # Heading 50: both faces within 45 deg, the one that turns less first; either orientation.
    directions = faces.face_push_directions(contour[::-1], (0.0, 0.0), math.radians(50))
    assert np.degrees(np.arctan2(directions[:, 1], directions[:, 0])) == pytest.approx([85.0, 5.0])
    # A line through PCOM that meets the face within a pusher radius of its corner is not a face push.
    assert len(faces.face_push_directions(contour, (0.027, 0.0), math.radians(90))) == 0
    # Off: the paper's stage 1, through PCOM toward the target.
    decision = planner.greedy_push(rotated_square((0.0, 0.0), 0.03, math.radians(20)), (0.0, 0.0), (0.2, 0.0), 0.3)
    direction = decision.end - decision.start
    assert math.degrees(math.atan2(direction[1], direction[0])) == pytest.approx(0.0, abs=1e-6)


def test_a_greedy_face_push_meets_its_face_inside_the_friction_cone(bundle, planner):
    import dataclasses
    cfg = dataclasses.replace(planner.config, stage1_face_turn_deg=45.0)
    faces = TwoStagePlanner(bundle, planner.camera, cfg)
    contour = rotated_square((0.0, 0.0), 0.03, math.radians(20))   # its faces 20 deg off the target's heading
    decision = faces.greedy_push(contour, (0.0, 0.0), (0.2, 0.0), 0.3)
    direction = (decision.end - decision.start) / np.linalg.norm(decision.end - decision.start)
    contact = contact_features(contour, decision.start[None], decision.end[None], cfg.pusher_radius)
    assert contact.in_contact[0]
    # 5 deg off the face's inward normal (toward the heading): inside mu = 0.15's 8.5 deg cone ...
    assert math.degrees(math.acos(-float(contact.normal[0] @ direction))) == pytest.approx(5.0, abs=1e-6)
    assert line_distance((0.0, 0.0), decision.start, decision.end) == pytest.approx(0.0, abs=1e-9)
    # ... where the paper's push toward the target meets the same face 20 deg off it.
    paper = planner.greedy_push(contour, (0.0, 0.0), (0.2, 0.0), 0.3)
    along = (paper.end - paper.start) / np.linalg.norm(paper.end - paper.start)
    normal = contact_features(contour, paper.start[None], paper.end[None], cfg.pusher_radius).normal[0]
    assert math.degrees(math.acos(-float(normal @ along))) == pytest.approx(20.0, abs=1e-6)
    # Stage 2's greedy fallback keeps to the paper's direction.
    fallback = faces.greedy_push(contour, (0.0, 0.0), (0.2, 0.0), 0.3, long_pushes=False, face_pushes=False)
    assert np.allclose(fallback.end - fallback.start, [np.linalg.norm(fallback.end - fallback.start), 0.0])
