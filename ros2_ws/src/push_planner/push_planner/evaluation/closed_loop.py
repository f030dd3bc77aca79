"""Closed-loop pushing experiments of paper §IV, in-process, on the 7 novel shapes.

Experiment `full` (Table I / Fig. 7): initial and target positions random in
[-0.28, 0.28] m, a 180 degree reorientation, stage 1 then at most 20 stage-2 pushes.
Experiments `rotate` (Table II / Fig. 8) and `translate` (Table III / Fig. 9): stage 2
only, the object at the table centre rotated 180 degrees in place, or moved from a
random position to the centre keeping its orientation. Success is judged by ground
truth: within 5 cm and 10 degrees. The same trial index gives the same scene (pose,
PCOM, target) for every configuration and sample count, as in the paper.

    python -m push_planner.evaluation.closed_loop --experiment full --samples 50 --trials 20
"""
import argparse
import dataclasses
import json
import math
import os
import sys
import time

import numpy as np
from tqdm import tqdm

from push_planner.parallel import imap_in_workers
from push_planner.episode import Goal, Mode, run_episode
from push_planner.models.bundle import load_bundle
from push_planner.planner import Configuration, TwoStagePlanner
from push_planner.world_environment import WorldEnvironment
from push_sim import scenes, shapes
from push_sim.world import PushWorld, WorldConfig

EXPERIMENTS = {'full': Mode.FULL, 'rotate': Mode.ROTATE, 'translate': Mode.TRANSLATE}


@dataclasses.dataclass(frozen=True)
class Trial:
    shape: str
    index: int
    pose: tuple
    pcom_offset: tuple
    target_xy: tuple


def make_trial(shape, index, mode, seed=0):
    """The scene of trial `index` for `shape`: deterministic in (seed, shape, index)."""
    rng = np.random.default_rng([seed, sorted(shapes.NOVEL_SHAPES).index(shape), index])
    polygon = shapes.get_shape(shape)
    pcom = scenes.random_pcom_offset(polygon, rng)
    if mode == Mode.ROTATE:
        pose, target = (0.0, 0.0, float(rng.uniform(-math.pi, math.pi))), (0.0, 0.0)
    elif mode == Mode.TRANSLATE:
        pose, target = scenes.random_pose(polygon, rng), (0.0, 0.0)
    else:
        pose = scenes.random_pose(polygon, rng)
        target = tuple(float(v) for v in rng.uniform(-scenes.POSITION_RANGE, scenes.POSITION_RANGE, 2))
    return Trial(shape, index, pose, pcom, target)


def ground_truth_errors(world, trial, goal, start_yaw):
    x, y, yaw = world.object_pose()
    target_xy = trial.pose[:2] if goal.mode == Mode.ROTATE else trial.target_xy
    rotation = 0.0 if goal.mode == Mode.TRANSLATE else goal.target_rotation
    return math.hypot(x - target_xy[0], y - target_xy[1]), abs(math.remainder(yaw - start_yaw - rotation, 2 * math.pi))


def run_trial(world, environment, planner, trial, goal, seed):
    """One episode; returns a plain dict (success by ground truth, steps, errors)."""
    world.reset(trial.shape, pose=trial.pose, pcom_offset=trial.pcom_offset)
    start_yaw = world.object_pose()[2]
    environment.start()
    result = run_episode(environment, planner, dataclasses.replace(goal, target_xy=trial.target_xy), seed=seed)
    position, orientation = ground_truth_errors(world, trial, goal, start_yaw)
    success = position <= goal.position_tolerance and orientation <= goal.orientation_tolerance
    return {'shape': trial.shape, 'trial': trial.index, 'success': bool(success),
            'planner_success': result.success, 'stage1_steps': result.stage1_steps,
            'stage2_steps': result.stage2_steps, 'position_error': position,
            'orientation_error_deg': math.degrees(orientation), 'message': result.message}


_worker = {}


def _init(weights, world_config):
    torch_threads()
    world = PushWorld(world_config)
    bundle = load_bundle(weights)
    environment = WorldEnvironment(world, bundle)
    _worker.update(world=world, environment=environment,
                   planner=TwoStagePlanner(bundle, environment.perceiver.camera))


def torch_threads():
    import torch
    torch.set_num_threads(1)


def _run(job):
    trial, goal, seed = job
    return run_trial(_worker['world'], _worker['environment'], _worker['planner'], trial, goal, seed)


def evaluate(experiment='full', num_samples=50, trials=20, configuration=Configuration.PROPOSED,
             shapes_to_run=None, seed=0, processes=None, weights=None, world_config=None, progress=True):
    """Run the experiment; returns the list of per-trial dicts."""
    mode = EXPERIMENTS[experiment]
    goal = Goal(mode=mode, target_rotation=0.0 if mode == Mode.TRANSLATE else math.pi,
                num_samples=num_samples, configuration=configuration)
    goal.validate()
    names = shapes_to_run or sorted(shapes.NOVEL_SHAPES)
    jobs = [(make_trial(name, i, mode, seed), goal, seed * 100_003 + i) for name in names for i in range(trials)]
    processes = processes or os.cpu_count() or 1
    return list(tqdm(imap_in_workers(_run, jobs, processes, _init, (weights, world_config or WorldConfig())),
                     total=len(jobs), desc=f'{experiment} N={num_samples}', disable=not progress,
                     dynamic_ncols=True))


def summarise(results):
    """Per shape: success rate and stage-2 steps of the successes (median, p10, p90)."""
    table = {}
    for name in sorted({r['shape'] for r in results}):
        rows = [r for r in results if r['shape'] == name]
        steps = [r['stage2_steps'] for r in rows if r['success']]
        table[name] = {'trials': len(rows), 'success_rate': sum(r['success'] for r in rows) / len(rows),
                       'stage2_steps_median': float(np.median(steps)) if steps else None,
                       'stage2_steps_p10': float(np.percentile(steps, 10)) if steps else None,
                       'stage2_steps_p90': float(np.percentile(steps, 90)) if steps else None,
                       'stage1_steps_mean': float(np.mean([r['stage1_steps'] for r in rows]))}
    return table


def format_table(table, title):
    lines = [title, f'{"shape":<10} {"trials":>6} {"success":>8} {"steps p10/med/p90":>18} {"stage1":>7}']
    for name, row in table.items():
        steps = ('-' if row['stage2_steps_median'] is None else
                 f'{row["stage2_steps_p10"]:.0f}/{row["stage2_steps_median"]:.0f}/{row["stage2_steps_p90"]:.0f}')
        lines.append(f'{name:<10} {row["trials"]:>6} {row["success_rate"]:>8.2f} {steps:>18} '
                     f'{row["stage1_steps_mean"]:>7.1f}')
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--experiment', choices=sorted(EXPERIMENTS), default='full')
    parser.add_argument('--samples', type=int, nargs='+', default=[50], help='CAP samples per stage-2 step')
    parser.add_argument('--configuration', choices=[c.name.lower() for c in Configuration], nargs='+',
                        default=['proposed'])
    parser.add_argument('--trials', type=int, default=20, help='trials per shape (paper: 100)')
    parser.add_argument('--shapes', nargs='+', default=None, help='novel shapes (default: all 7)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--processes', type=int, default=None)
    parser.add_argument('--weights', default=None, help='directory with cap.pt, fde.pt, ppe.pt (default: shipped)')
    parser.add_argument('--out', default=None, help='write all results as JSON here')
    args = parser.parse_args(argv)
    unknown = set(args.shapes or []) - set(shapes.NOVEL_SHAPES)
    if unknown:
        parser.error(f'--shapes: unknown {sorted(unknown)}; novel shapes are {sorted(shapes.NOVEL_SHAPES)}')
    if args.trials < 1:
        parser.error('--trials must be >= 1')
    report = {}
    for configuration in args.configuration:
        for samples in args.samples:
            started = time.monotonic()
            results = evaluate(args.experiment, samples, args.trials, Configuration[configuration.upper()],
                               args.shapes, args.seed, args.processes, args.weights)
            table = summarise(results)
            key = f'{args.experiment}/{configuration}/N={samples}'
            report[key] = {'table': table, 'results': results, 'seconds': time.monotonic() - started}
            print(format_table(table, f'{key} ({time.monotonic() - started:.0f} s)'))
    if args.out:
        with open(args.out, 'w') as handle:
            json.dump(report, handle, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
