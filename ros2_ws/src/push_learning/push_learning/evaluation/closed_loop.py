"""Closed-loop pushing experiments of paper §IV, in-process.

Experiment `full` (Table I / Fig. 7): initial and target positions random in
[-0.28, 0.28] m, a 180 degree reorientation, stage 1 then at most 20 stage-2 pushes.
Experiments `rotate` (Table II / Fig. 8) and `translate` (Table III / Fig. 9): stage 2
only, the object at the table centre rotated 180 degrees in place, or moved from a
random position to the centre keeping its orientation. Success is judged by ground
truth: within 5 cm and 10 degrees. Trials come from a split (trials.py): the same trial
index gives the same scene for every configuration and sample count, as in the paper.

    python -m push_learning.evaluation.closed_loop --experiment full --samples 50 --trials 20
    (the dev split; `python -m push_learning.evaluation.reproduce` runs the whole evaluation)
"""
import argparse
import dataclasses
import json
import math
import sys
import time

import numpy as np
from tqdm import tqdm

from push_planner.episode import EpisodeAborted, EpisodeResult, Mode, Stage, run_episode
from push_planner.models.bundle import load_bundle
from push_learning.parallel import LocalBackend, add_backend_arguments, backend_from_args
from push_planner.planner import Configuration, TwoStagePlanner
from push_learning.run_configuration import RunConfiguration
from push_learning.world_environment import WorldEnvironment
from push_learning.evaluation.trials import (SPLITS, Trial, check_seed, make_trial,  # noqa: F401 (re-exported)
                                            split_with_shape_set, task_for)
from push_common.dataclass_parameters import plain_config
from push_learning.evaluation.provenance import run_record
from push_learning.evaluation.variants import Variant
from push_sim.world import PushWorld

EXPERIMENTS = {'full': Mode.FULL, 'rotate': Mode.ROTATE, 'translate': Mode.TRANSLATE}
CONFIG_HELP = ("a graph parameter file (push_bringup's config/graph.yaml form): its planner.*, sim's world.* "
               "and perception's segmentation.*, plane_height and max_step_rotation_deg replace the defaults "
               "(push_learning.run_configuration)")


def ground_truth_errors(world, trial, goal, start_yaw):
    x, y, yaw = world.object_pose()
    target_xy = trial.pose[:2] if goal.mode == Mode.ROTATE else trial.target_xy
    rotation = 0.0 if goal.mode == Mode.TRANSLATE else goal.target_rotation
    return math.hypot(x - target_xy[0], y - target_xy[1]), abs(math.remainder(yaw - start_yaw - rotation, 2 * math.pi))


def judged_success(position_error, orientation_error, goal, fell_off) -> bool:
    """The paper's success rule, judged on the ground truth: the final pose within both
    tolerances of the target. An object that fell off the table has failed, whatever pose
    it came to rest in (a target near the edge, an object that slid just past it)."""
    return (not fell_off and position_error <= goal.position_tolerance
            and orientation_error <= goal.orientation_tolerance)


def run_trial(world, environment, planner, trial, goal, seed=None, on_step=None):
    """One episode; returns a plain dict: success by ground truth, pushes, errors, and
    under 'timing' the only fields that differ between two runs of the same trial.
    `on_step`: called with each executed step's StepRecord (push_planner.episode)."""
    started = time.perf_counter()
    world.reset(trial.reset_shape, pose=trial.pose, pcom_offset=trial.pcom_offset)
    start_yaw = world.object_pose()[2]
    goal = dataclasses.replace(goal, target_xy=trial.target_xy)
    try:
        environment.start(seed=trial.episode_seed)
    except EpisodeAborted as error:     # perception cannot see the object (e.g. a shifted image): a failure
        result = EpisodeResult(False, 0, 0, math.nan, math.nan, f'aborted at the start: {error}', [])
    else:
        result = run_episode(environment, planner, goal, seed=trial.episode_seed if seed is None else seed,
                             on_step=on_step)
    position, orientation = ground_truth_errors(world, trial, goal, start_yaw)
    success = judged_success(position, orientation, goal, result.fell_off)
    stage2 = [s for s in result.steps if s.stage == Stage.CAP_FDE]
    valid = [float(np.mean(s.decision.valid)) for s in stage2
             if s.decision is not None and s.decision.valid is not None]
    extra = {}
    if planner.config.calibrate_contour:    # (a key only then: stored cells of the paper's planner verify as before)
        extra['contour_offset_mm'] = [round(s.contour_offset * 1e3, 3) for s in result.steps]
    return {'shape': trial.shape, 'trial': trial.index, 'success': bool(success),
            'planner_success': result.success, 'stage1_steps': result.stage1_steps,
            'stage2_steps': result.stage2_steps, 'position_error': position,
            'orientation_error_deg': math.degrees(orientation), 'message': result.message,
            'start_distance': math.hypot(trial.pose[0] - trial.target_xy[0], trial.pose[1] - trial.target_xy[1]),
            'stage2_fallbacks': sum(s.fallback for s in stage2),
            'valid_fraction_mean': float(np.mean(valid)) if valid else None,
            'timing': {'stage2_decision_ms': [round(s.decision_seconds * 1e3, 3) for s in stage2],
                       'stage1_decision_ms': [round(s.decision_seconds * 1e3, 3) for s in result.steps
                                              if s.stage == Stage.GREEDY],
                       'episode_s': round(time.perf_counter() - started, 3)}, **extra}


_worker = {}


def _init(weights, configuration, shift=None):
    """A worker's world, perception and models; `configuration`: its RunConfiguration
    (the planner's is carried by each job, as variants change it); `shift`: a
    SensingShift of what perception sees (push_learning.evaluation.shifts), if any."""
    torch_threads()
    if 'world' in _worker:       # a process that runs jobs itself (one worker) sets up again per run
        _worker['world'].close()
    world = PushWorld(configuration.world)
    bundle = load_bundle(weights)
    environment = WorldEnvironment(world, bundle, configuration.perception, shift)
    _worker.update(world=world, environment=environment, bundle=bundle, planners={})


def torch_threads():
    import torch
    torch.set_num_threads(1)


def _planner_for(config):
    planners = _worker['planners']
    if config not in planners:
        planners[config] = TwoStagePlanner(_worker['bundle'], _worker['environment'].perceiver.camera, config)
    return planners[config]


def _run(job):
    tag, trial, goal, config = job
    return tag, run_trial(_worker['world'], _worker['environment'], _planner_for(config), trial, goal)


def run_jobs(jobs, processes, weights=None, configuration=None, backend=None, shift=None):
    """Yield (tag, result) for each (tag, trial, goal, planner_config) job, in order, in
    worlds and perception of `configuration` (a RunConfiguration; default: the shipped)
    seeing through `shift` (a SensingShift; default: none), on `backend`
    (push_learning.parallel; default: a local pool of `processes`)."""
    backend = backend or LocalBackend(processes)
    yield from backend.imap(_run, jobs, _init, (weights, configuration or RunConfiguration(), shift))


def trials_for(experiment, split='dev', trials=20, shapes_to_run=None, seed=None, shape_set=None):
    """The split's trials of an experiment (on `shape_set` instead of the split's own
    if given: a shipped set's name or a JSON file, dev split only), shape by shape."""
    task = task_for(split_with_shape_set(split, shape_set), EXPERIMENTS[experiment], seed)
    return task.trials(trials, shapes_to_run)


def evaluate(experiment='full', variant=Variant(), trials=20, split='dev', shapes_to_run=None, seed=None,
             processes=None, weights=None, configuration=None, progress=True, shape_set=None, backend=None):
    """Run one experiment with one variant of `configuration` (a RunConfiguration: the
    planner's the variant changes, the world's and perception's; default: the shipped);
    returns the list of per-trial dicts."""
    configuration = configuration or RunConfiguration()
    goal = variant.goal(EXPERIMENTS[experiment])
    goal.validate()
    config = variant.planner_config(configuration.planner)
    jobs = [(None, trial, goal, config)
            for trial in trials_for(experiment, split, trials, shapes_to_run, seed, shape_set)]
    return [result for _, result in tqdm(run_jobs(jobs, processes, weights, configuration, backend), total=len(jobs),
                                         desc=f'{experiment} {variant.key}', disable=not progress,
                                         dynamic_ncols=True)]


def summarise(results):
    """Per shape: success rate and stage-2 steps of the successes (median, p10, p90)."""
    table = {}
    for name in sorted({r['shape'] for r in results}):
        rows = [r for r in results if r['shape'] == name]
        steps = [r['stage2_steps'] for r in rows if r['success']]
        table[name] = {'trials': len(rows), 'successes': sum(r['success'] for r in rows),
                       'success_rate': sum(r['success'] for r in rows) / len(rows),
                       'stage2_steps_median': float(np.median(steps)) if steps else None,
                       'stage2_steps_p10': float(np.percentile(steps, 10)) if steps else None,
                       'stage2_steps_p90': float(np.percentile(steps, 90)) if steps else None,
                       'stage1_steps_mean': float(np.mean([r['stage1_steps'] for r in rows]))}
    return table


def format_table(table, title):
    lines = [title, f'{"shape":<18} {"trials":>6} {"success":>8} {"steps p10/med/p90":>18} {"stage1":>7}']
    for name, row in table.items():
        steps = ('-' if row['stage2_steps_median'] is None else
                 f'{row["stage2_steps_p10"]:.0f}/{row["stage2_steps_median"]:.0f}/{row["stage2_steps_p90"]:.0f}')
        lines.append(f'{name:<18} {row["trials"]:>6} {row["success_rate"]:>8.2f} {steps:>18} '
                     f'{row["stage1_steps_mean"]:>7.1f}')
    return '\n'.join(lines)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--experiment', choices=sorted(EXPERIMENTS), default='full')
    parser.add_argument('--samples', type=int, nargs='+', default=[50], help='CAP samples per stage-2 step (N)')
    parser.add_argument('--configuration', choices=[c.name.lower() for c in Configuration], nargs='+',
                        default=['proposed'])
    parser.add_argument('--component-means', action='store_true',
                        help="add CAP's 8 component means to the N samples (an extension, not the paper's N)")
    parser.add_argument('--split', choices=sorted(SPLITS), default='dev',
                        help='dev: tune here; test: the novel shapes, report only (docs/evaluation.md)')
    parser.add_argument('--trials', type=int, default=20, help='trials per shape (paper: 100)')
    parser.add_argument('--shape-set', default=None, metavar='SET',
                        help="the objects: a shipped set (train, novel, dev) or a JSON file of polygons "
                             "(push_sim.shape_sets; dev split only; default: the split's)")
    parser.add_argument('--shapes', nargs='+', default=None, help="a subset of the shape set (default: all)")
    parser.add_argument('--seed', type=int, default=None, help="default: the split's seed")
    parser.add_argument('--processes', type=int, default=None, help='workers (default: all cores)')
    add_backend_arguments(parser)
    parser.add_argument('--weights', default=None, help='directory with cap.pt, fde.pt, ppe.pt (default: shipped)')
    parser.add_argument('--config', default=None, metavar='FILE',
                        help=CONFIG_HELP)
    parser.add_argument('--out', default=None, help='write all results as JSON here')
    args = parser.parse_args(argv)
    try:
        split = split_with_shape_set(args.split, args.shape_set)
    except ValueError as error:
        parser.error(f'--shape-set: {error}')
    unknown = set(args.shapes or []) - set(split.shapes)
    if unknown:
        parser.error(f'--shapes: unknown {sorted(unknown)} in the {split.name} split\'s shape set '
                     f'{split.shape_set.name!r}; its shapes are {list(split.shapes)}')
    if args.trials < 1:
        parser.error('--trials must be >= 1')
    try:
        check_seed(split.name, split.seed if args.seed is None else args.seed)
    except ValueError as error:
        parser.error(f'--{error}')
    try:
        run_configuration = RunConfiguration.from_file(args.config)
    except ValueError as error:
        parser.error(f'--config: {error}')
    report, planner_configs = {}, {}
    with backend_from_args(parser, args) as backend:
        for configuration in args.configuration:
            for samples in args.samples:
                variant = Variant(Configuration[configuration.upper()], samples, component_means=args.component_means)
                started = time.monotonic()
                results = evaluate(args.experiment, variant, args.trials, split.name, args.shapes, args.seed,
                                   args.processes, args.weights, configuration=run_configuration,
                                   shape_set=split.shape_set, backend=backend)
                table = summarise(results)
                key = f'{args.experiment}/{variant.key}'
                planner_configs[key] = variant.planner_config(run_configuration.planner)
                report[key] = {'table': table, 'results': results, 'seconds': time.monotonic() - started}
                print(format_table(table, f'{key} ({time.monotonic() - started:.0f} s)'))
        backend_record = backend.record()
    if args.out:
        provenance = run_record('push_learning.evaluation.closed_loop', argv, backend_record['workers'],
                                args.weights, backend_record)
        document = {'provenance': provenance, 'split': split.name, 'seed': split.seed if args.seed is None else args.seed,
                    'task': task_for(split, EXPERIMENTS[args.experiment], args.seed).record(),
                    'trials_per_shape': args.trials, 'world': plain_config(run_configuration.world),
                    'perception': run_configuration.perception.record(),
                    'planner': {key: plain_config(config) for key, config in planner_configs.items()},
                    'experiments': report}
        with open(args.out, 'w') as handle:
            json.dump(document, handle, indent=1, default=lambda value: getattr(value, 'value', str(value)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
