"""Where the pushes of closed-loop episodes go: a per-push diagnosis by ground truth.

For each executed push of each episode (the evaluation's trials, the planner as
configured) it records, from the simulator's truth:

* how far the pusher travelled before it touched the TRUE outline, and how far the
  object's centre then moved (against the push's length);
* for stage-2 pushes: the candidates' valid share and why the others were rejected
  (`planner.candidate_checks`), FDE's error on the executed push with the PCOM the
  planner used and with the true PCOM;
* PPE's PCOM error before each push, by step.

and prints a summary by stage, by start distance (translation) and by step (PPE). The
development split is the default; it is where the planner's constants are chosen
(docs/evaluation.md).

    python -m push_learning.evaluation.diagnose --experiment translate --trials 20 \\
        [--set candidate_gap=0.004 stage1_max_travel=0.08] [--out diagnosis.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys

import numpy as np
from tqdm import tqdm

from push_perception.contacts import contact_features
from push_planner.episode import Stage, run_episode
from push_learning.evaluation import closed_loop
from push_common.dataclass_parameters import plain_config
from push_learning.evaluation.provenance import run_record
from push_learning.evaluation.trials import SPLITS, check_seed, split_with_shape_set, task_for
from push_learning.evaluation.variants import Variant, parse_overrides
from push_perception.features import mask_second_moments
from push_planner.models.inputs import fde_predict
from push_learning.parallel import add_backend_arguments, backend_from_args
from push_planner.planner import Configuration, PlannerConfig
from push_learning.run_configuration import RunConfiguration

MODULE = 'push_learning.evaluation.diagnose'


class RecordedPushes:
    """Wraps a WorldEnvironment: notes the true state before and after each push."""

    def __init__(self, environment):
        self.environment = environment
        self.pushes = []

    def __getattr__(self, name):
        return getattr(self.environment, name)

    def execute(self, start, end):
        world = self.environment.world
        before_pose, polygon = np.array(world.object_pose()), world.object_polygon_world()
        true_pcom = np.array(world.pcom_world())
        estimate = np.array(self.environment.estimated_pcom(), dtype=float)
        observation = self.environment.observation()
        perceived = observation.features
        after = self.environment.execute(start, end)   # PushRejected propagates: nothing moved
        after_pose = np.array(world.object_pose())
        start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        true_contact = contact_features(polygon, start[None], end[None])
        delta = after_pose - before_pose
        delta[2] = math.remainder(delta[2], 2 * math.pi)
        self.pushes.append({
            'length': float(np.linalg.norm(end - start)),
            'travel_before_contact': float(true_contact.travel_before_contact[0]),
            'touched': bool(true_contact.in_contact[0]),
            'moved': float(np.hypot(*delta[:2])), 'turned_deg': math.degrees(abs(delta[2])),
            'delta_pose': delta.tolist(), 'ppe_error': float(np.linalg.norm(estimate - true_pcom)),
            'vcom': np.asarray(perceived.vcom, dtype=float), 'contour': perceived.contour,
            'area': float(perceived.area), 'true_pcom': true_pcom, 'start': start, 'end': end,
            # (what a footprint FDE reads; the paper's FDE does not)
            'footprint': mask_second_moments(observation.mask, self.environment.perceiver.camera,
                                             self.environment.perceiver.plane_z)})
        return after


def fde_prediction(bundle, features_row, pcom, config):
    """FDE's predicted pose change for one executed push with a given PCOM (table frame)."""
    vcom, start, end = features_row['vcom'], features_row['start'], features_row['end']
    contact = contact_features(features_row['contour'], start[None], end[None], config.pusher_radius)
    touched = bool(contact.in_contact[0])
    return fde_predict(bundle.fde.model, bundle.fde.normalizer,
                       action_rel=(np.concatenate([start, end]) - np.tile(vcom, 2))[None],
                       contact_rel=(contact.point if touched else vcom[None]) - vcom,
                       normal=contact.normal if touched else np.zeros((1, 2)), vcom=vcom[None],
                       pcom_rel=(np.asarray(pcom, dtype=float) - vcom)[None], area=np.array([[features_row['area']]]),
                       footprint=features_row['footprint'][None])[0]


def diagnose_trial(world, environment, planner, trial, goal):
    """One episode; returns the trial's outcome and one row per executed push."""
    recorded = RecordedPushes(environment)
    world.reset(trial.reset_shape, pose=trial.pose, pcom_offset=trial.pcom_offset)
    start_yaw = world.object_pose()[2]
    environment.start(seed=trial.episode_seed)
    goal = dataclasses.replace(goal, target_xy=trial.target_xy)
    steps = []
    result = run_episode(recorded, planner, goal, seed=trial.episode_seed, on_step=steps.append)
    position, orientation = closed_loop.ground_truth_errors(world, trial, goal, start_yaw)
    rows = []
    for step, push in zip(steps, recorded.pushes):
        row = {key: push[key] for key in ('length', 'travel_before_contact', 'touched', 'moved', 'turned_deg',
                                          'ppe_error')}
        row.update(stage=int(step.stage), step=step.step, fallback=step.fallback,
                   # the PCOM the push was planned with (PPE's, or refined: PlannerConfig.refine_pcom)
                   planned_pcom_error=float(np.linalg.norm(np.asarray(step.pcom) - push['true_pcom'])))
        decision = step.decision
        if step.stage == Stage.CAP_FDE and decision is not None and decision.valid is not None:
            row['valid_fraction'] = float(np.mean(decision.valid))
            row['rejected'] = {reason: count / len(decision.valid) for reason, count in decision.rejected.items()}
            if decision.predicted is not None and not step.fallback:
                truth = np.array(push['delta_pose'])
                for name, pcom in (('planned', step.pcom), ('true', push['true_pcom'])):
                    predicted = fde_prediction(planner.bundle, push, pcom, planner.config)
                    row[f'fde_{name}_position_mm'] = float(np.hypot(*(predicted[:2] - truth[:2])) * 1e3)
                    row[f'fde_{name}_orientation_deg'] = math.degrees(abs(math.remainder(predicted[2] - truth[2],
                                                                                         2 * math.pi)))
        rows.append(row)
    return {'shape': trial.shape, 'trial': trial.index,
            'success': bool(closed_loop.judged_success(position, orientation, goal, result.fell_off)),
            'start_distance': math.hypot(trial.pose[0] - trial.target_xy[0], trial.pose[1] - trial.target_xy[1]),
            'stage1_steps': result.stage1_steps, 'stage2_steps': result.stage2_steps,
            'message': result.message, 'pushes': rows}


def _run(job):
    """In a worker set up by closed_loop's initialiser (its world, environment, planners)."""
    trial, goal, config = job
    return diagnose_trial(closed_loop._worker['world'], closed_loop._worker['environment'],
                          closed_loop._planner_for(config), trial, goal)


def percentiles(values, scale=1.0):
    values = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=float) * scale
    if not len(values):
        return '-'
    p10, p50, p90 = np.percentile(values, [10, 50, 90])
    return f'{p50:6.1f} ({p10:.1f}-{p90:.1f})'


def summary(episodes):
    """Printable lines: outcome, pushes by stage, candidates, FDE, PPE by step, distance bins."""
    lines = [f'episodes {len(episodes)}, success {np.mean([e["success"] for e in episodes]):.3f}, '
             f'stage-1 pushes mean {np.mean([e["stage1_steps"] for e in episodes]):.2f}, '
             f'stage-2 pushes of successes median '
             f'{np.median([e["stage2_steps"] for e in episodes if e["success"]] or [math.nan]):.0f}']
    pushes = [p for e in episodes for p in e['pushes']]
    lines.append('stage  pushes  gap-before-contact mm  object moved mm     moved/length  turned deg')
    for stage in (1, 2):
        rows = [p for p in pushes if p['stage'] == stage]
        if rows:
            lines.append(f'{stage:>5}  {len(rows):>6}  {percentiles([p["travel_before_contact"] for p in rows], 1e3):>21}'
                         f'  {percentiles([p["moved"] for p in rows], 1e3):>17}'
                         f'  {np.median([p["moved"] / p["length"] for p in rows]):>12.2f}'
                         f'  {percentiles([p["turned_deg"] for p in rows]):>10}')
    stage2 = [p for p in pushes if p['stage'] == 2 and 'valid_fraction' in p]
    if stage2:
        reasons = {r: np.mean([p['rejected'][r] for p in stage2]) for r in stage2[0]['rejected']}
        lines.append(f'stage-2 candidates: valid {np.mean([p["valid_fraction"] for p in stage2]):.3f}; rejected '
                     + ', '.join(f'{r} {v:.3f}' for r, v in reasons.items())
                     + f'; fallbacks {sum(p["fallback"] for p in pushes)}')
        scored = [p for p in stage2 if 'fde_planned_position_mm' in p]
        for name in ('planned', 'true'):
            lines.append(f'FDE on executed pushes, PCOM {name:>7}: position mm {percentiles([p[f"fde_{name}_position_mm"] for p in scored])}'
                         f', mean {np.mean([p[f"fde_{name}_position_mm"] for p in scored]):.2f}; orientation deg '
                         f'{percentiles([p[f"fde_{name}_orientation_deg"] for p in scored])}, mean '
                         f'{np.mean([p[f"fde_{name}_orientation_deg"] for p in scored]):.2f}')
    for key, label in (('ppe_error', 'PPE PCOM error'), ('planned_pcom_error', 'planned-with PCOM error')):
        by_step = {}
        for episode in episodes:
            for index, push in enumerate(episode['pushes']):
                if key in push:
                    by_step.setdefault(min(index, 20), []).append(push[key] * 1e3)
        if by_step:
            lines.append(f'{label} mm by push index (median): ' + ' '.join(
                f'{k}:{np.median(v):.1f}' for k, v in sorted(by_step.items()) if k in (0, 1, 2, 3, 5, 10, 20)))
    bins = [(0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 1.0)]
    lines.append('success by start distance: ' + ', '.join(
        f'{lo:.1f}-{hi:.1f} m {np.mean([e["success"] for e in group]):.2f} (n={len(group)})'
        for lo, hi in bins for group in [[e for e in episodes if lo <= e['start_distance'] < hi]] if group))
    return lines


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--experiment', choices=sorted(closed_loop.EXPERIMENTS), default='translate')
    parser.add_argument('--samples', type=int, default=50, help='N')
    parser.add_argument('--configuration', choices=[c.name.lower() for c in Configuration], default='proposed')
    parser.add_argument('--split', choices=sorted(SPLITS), default='dev')
    parser.add_argument('--trials', type=int, default=20, help='trials per shape')
    parser.add_argument('--shape-set', default=None, metavar='SET',
                        help='a shipped set (train, novel, dev) or a JSON file of polygons (dev split only)')
    parser.add_argument('--shapes', nargs='+', default=None)
    parser.add_argument('--seed', type=int, default=None)
    parser.add_argument('--config', default=None, metavar='FILE',
                        help=closed_loop.CONFIG_HELP)
    parser.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE', help='PlannerConfig overrides (after --config)')
    parser.add_argument('--processes', type=int, default=None, help='workers (default: all cores)')
    add_backend_arguments(parser)
    parser.add_argument('--weights', default=None)
    parser.add_argument('--out', default=None, help='write every episode and push as JSON here')
    args = parser.parse_args(argv)
    try:
        overrides = parse_overrides(args.set)
        configuration = RunConfiguration.from_file(args.config)
        config = dataclasses.replace(Variant().planner_config(configuration.planner), **overrides)
        check_seed(args.split, SPLITS[args.split].seed if args.seed is None else args.seed)
        split = split_with_shape_set(args.split, args.shape_set)
        trials = closed_loop.trials_for(args.experiment, args.split, args.trials, args.shapes, args.seed,
                                        split.shape_set)
    except (ValueError, TypeError) as error:
        parser.error(str(error))
    variant = Variant(Configuration[args.configuration.upper()], args.samples)
    goal = variant.goal(closed_loop.EXPERIMENTS[args.experiment])
    with backend_from_args(parser, args) as backend:
        episodes = list(tqdm(backend.imap(_run, [(t, goal, config) for t in trials], closed_loop._init,
                                          (args.weights, configuration)),
                             total=len(trials), desc=f'diagnose {args.experiment}', dynamic_ncols=True))
        backend_record = backend.record()
    print('\n'.join([f'{args.experiment} {variant.key} {overrides or ""} ({args.split}, {len(trials)} trials)']
                    + summary(episodes)))
    if args.out:
        document = {'provenance': run_record(MODULE, argv, backend_record['workers'], args.weights, backend_record),
                    'experiment': args.experiment,
                    'variant': variant.as_dict(), 'planner': plain_config(config), 'split': args.split,
                    'world': plain_config(configuration.world), 'perception': configuration.perception.record(),
                    'task': task_for(split, closed_loop.EXPERIMENTS[args.experiment], args.seed).record(),
                    'episodes': episodes}
        with open(args.out, 'w') as handle:
            json.dump(document, handle, default=str)
    return 0


if __name__ == '__main__':
    sys.exit(main())
