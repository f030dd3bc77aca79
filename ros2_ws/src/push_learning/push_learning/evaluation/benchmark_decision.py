"""How long one stage-2 decision (TwoStagePlanner.choose_push) takes, on one core.

Builds a real scene (PyBullet world, rendered image, perception of a novel shape), then
times choose_push at each sample count N (median and p90 over `--repeats` calls after a
warm-up), and a breakdown of where the time goes: sub-goal mask + crop, CAP forward +
sampling, contact features + validity, FDE. The breakdown re-runs the same library calls
stage by stage and checks that it picks the same push as choose_push. Target (issue 10):
<= 2 ms at N = 50. With --out it writes the figures and their provenance as JSON
(docs/results/benchmark_decision.json is what the README's decision-time table is
generated from).

    python -m push_learning.evaluation.benchmark_decision [--weights DIR] [--samples 50 500] [--repeats 50] [--out FILE]
        [--runtime torch|onnxruntime] [--against DIR] [--against-runtime torch|onnxruntime] [--refine-pcom]

`--against DIR` also times another weights directory on the same scene, in the same
process, calls interleaved in blocks (the order flipped each block), and prints the
paired difference at each N: on a shared machine whose speed drifts by tens of percent
between minutes, the one figure that separates two weights' decision times.
`--runtime` picks what runs the models' forward passes (PlannerConfig.inference_runtime);
`--against-runtime` times the other planner (the same weights unless --against) with
another runtime, and counts the calls where both chose the same push. `--refine-pcom`
times a whole stage-2 step with PlannerConfig.refine_pcom (the PCOM's refinement from
10 pushes so far, choose_push, FDE over the grid for the chosen push) against the same
planner without it, interleaved.

Without --weights it uses the shipped weights; where there are none yet it trains
throwaway models of the default architectures for a few steps on a small collected
dataset (same compute as trained ones; the timings are valid, the pushes are not).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
import tempfile
import time

import numpy as np
import torch

from push_common.dataclass_parameters import plain_config
from push_learning.evaluation.provenance import run_record
from push_planner.models.bundle import load_bundle
from push_planner.planner import InferenceRuntime, PlannerConfig, TwoStagePlanner
from push_learning.world_environment import WorldEnvironment
from push_sim.world import PushWorld

TARGET_MS = 2.0
TARGET_SAMPLES = 50
STAGES = ('subgoal mask + crop', 'CAP forward + sampling', 'contact features', 'FDE + choice')
# The scene: a novel shape off-centre and turned, PCOM off the VCOM, a target far enough
# that both sub-goal steps are clipped (the common case in stage 2).
SCENE = {'pose': (0.02, -0.03, 0.4), 'pcom_offset': (0.004, -0.003)}
TARGET_XY, TARGET_ROTATION = (0.15, 0.10), math.pi


def throwaway_weights(directory, slots=40, seed=0):
    """Default-architecture CAP, PPE and FDE, trained for two steps on `slots` collected
    sequences: right for timing, useless for pushing."""
    from push_learning.dataset.collect import collect
    from push_learning.training.loop import TrainConfig
    from push_learning.training.train_cap import train_cap
    from push_learning.training.train_fde import train_fde
    from push_learning.training.train_ppe import train_ppe
    directory = pathlib.Path(directory)
    collect(directory / 'data', sequences=slots, seed=seed, processes=1, progress=False)
    config = TrainConfig(epochs=1, max_steps=2, batch_size=32, progress=False)
    train_cap(directory / 'data', directory / 'cap.pt', config, val_fraction=0.2)
    train_ppe(directory / 'data', directory / 'cap.pt', directory / 'ppe.pt', config, val_fraction=0.2)
    train_fde(directory / 'data', directory / 'fde.pt', config, val_fraction=0.2)
    return directory


def build_scene(bundle, shape, config=PlannerConfig()):
    """(planner, observation, pcom) of a real rendered and perceived scene."""
    world = PushWorld()
    environment = WorldEnvironment(world, bundle)
    world.reset(shape, **SCENE)
    observation = environment.start()
    pcom = np.asarray(observation.features.vcom) + np.array([0.004, -0.003])
    return world, TwoStagePlanner(bundle, environment.perceiver.camera, config), observation, pcom


#: Executed pushes a refining planner's history holds when timed (--refine-pcom): the
#: refinement's cost per step does not grow with it (FDE runs once per push).
REFINED_HISTORY = 10


def with_history(planner, observation, pcom):
    """Give a planner with refine_pcom a PcomRefiner (its `refiner`) holding
    REFINED_HISTORY pushes of this scene (its own decisions, as if executed in place)."""
    refiner = planner.pcom_refiner()
    refiner.reset(observation.features.contour, observation.features.vcom, observation.pose[2])
    for seed in range(REFINED_HISTORY):
        decision = decide(planner, observation, pcom, TARGET_SAMPLES, seed)
        refiner.add_push(planner.executed_push_fields(observation, decision.start, decision.end),
                         observation.pose[2], (0.01, 0.0, 0.05))
    planner.refiner = refiner


def decide(planner, observation, pcom, num_samples, seed, timings=None):
    """One stage-2 step's computation: choose_push, and for a planner with a `refiner`
    (--refine-pcom) the PCOM's refinement before it and the push's FDE pass after it."""
    yaw, refiner = observation.pose[2], getattr(planner, 'refiner', None)
    if refiner is not None:
        pcom = refiner.refine(pcom, observation.features.vcom, yaw)
    decision = planner.choose_push(observation.mask, observation.features, yaw, pcom, TARGET_XY,
                                   yaw + TARGET_ROTATION, num_samples, torch.Generator().manual_seed(seed),
                                   timings=timings)
    if refiner is not None and decision is not None:
        refiner.add_push(planner.executed_push_fields(observation, decision.start, decision.end), yaw,
                         (0.01, 0.0, 0.05))
        refiner.forget_last_push()      # the history stays REFINED_HISTORY pushes long
    return decision


def time_calls(function, repeats, warmup):
    for seed in range(warmup):
        function(seed)
    seconds = []
    for seed in range(repeats):
        started = time.perf_counter()
        function(warmup + seed)
        seconds.append(time.perf_counter() - started)
    return np.asarray(seconds)


def benchmark(planner, observation, pcom, samples, repeats, warmup):
    """{N: {'median_ms', 'p90_ms', 'stages_ms' {stage: median}, 'valid_fraction'}}."""
    results = {}
    for n in samples:
        total = time_calls(lambda seed: decide(planner, observation, pcom, n, seed), repeats, warmup)
        # choose_push's own stage clock, on separate calls so the totals stay unperturbed.
        per_call = []
        for seed in range(warmup, warmup + repeats):
            timings = {}
            decide(planner, observation, pcom, n, seed, timings)
            per_call.append([timings.get(stage, 0.0) for stage in STAGES])
        stage_ms = np.median(np.array(per_call), axis=0) * 1e3
        checks = [decide(planner, observation, pcom, n, seed) for seed in range(warmup, warmup + min(repeats, 5))]
        results[n] = {'median_ms': float(np.median(total) * 1e3), 'p90_ms': float(np.percentile(total, 90) * 1e3),
                      'stages_ms': dict(zip(STAGES, map(float, stage_ms))),
                      'valid_fraction': float(np.mean([d.valid.mean() for d in checks if d is not None]))}
    return results


def interleaved(planner, other, observation, pcom, samples, repeats, warmup, block=5):
    """{N: {'median_ms', 'against_median_ms', 'paired_difference_ms' (against - this),
    'same_choice_fraction'}}: both planners on the same calls (same seeds), alternating
    blocks of `block` calls; the last is the fraction of those calls on which both chose
    the same push (start and end within 1 um)."""
    results = {}
    for n in samples:
        for seed in range(warmup):
            decide(planner, observation, pcom, n, seed)
            decide(other, observation, pcom, n, seed)
        times = {id(planner): [], id(other): []}
        choices = {id(planner): {}, id(other): {}}
        for index in range(0, repeats, block):
            pair = (planner, other) if (index // block) % 2 == 0 else (other, planner)
            for timed in pair:
                for seed in range(warmup + index, warmup + min(index + block, repeats)):
                    started = time.perf_counter()
                    decision = decide(timed, observation, pcom, n, seed)
                    times[id(timed)].append(time.perf_counter() - started)
                    choices[id(timed)][seed] = None if decision is None else np.concatenate([decision.start,
                                                                                            decision.end])
        this, that = (np.asarray(times[id(p)]) * 1e3 for p in (planner, other))
        same = [(a is None and b is None) or (a is not None and b is not None and np.allclose(a, b, rtol=0, atol=1e-6))
                for a, b in ((choices[id(planner)][seed], choices[id(other)][seed]) for seed in choices[id(planner)])]
        results[n] = {'median_ms': float(np.median(this)), 'against_median_ms': float(np.median(that)),
                      'paired_difference_ms': float(np.median(that - this)),
                      'same_choice_fraction': float(np.mean(same))}
    return results


def format_table(results, header):
    widths = [max(len(s), 8) for s in STAGES]
    lines = [header, f'{"N":>5} {"median ms":>10} {"p90 ms":>8} | '
             + ' '.join(f'{s:>{w}}' for s, w in zip(STAGES, widths)) + f' | {"valid":>5}']
    for n, row in results.items():
        stages = ' '.join(f'{row["stages_ms"][s]:>{w}.2f}' for s, w in zip(STAGES, widths))
        lines.append(f'{n:>5} {row["median_ms"]:>10.2f} {row["p90_ms"]:>8.2f} | {stages} | '
                     f'{row["valid_fraction"]:>5.2f}')
    lines.append('(stage columns: median ms of each part, from choose_push\'s own stage clock)')
    if TARGET_SAMPLES in results:
        median = results[TARGET_SAMPLES]['median_ms']
        lines.append(f'target <= {TARGET_MS:.0f} ms at N={TARGET_SAMPLES}: '
                     f'{"met" if median <= TARGET_MS else "MISSED"} ({median:.2f} ms median)')
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--weights', default=None,
                        help='directory with cap.pt, fde.pt, ppe.pt (default: shipped, else throwaway models)')
    parser.add_argument('--samples', type=int, nargs='+', default=[50, 500], help='CAP sample counts N')
    parser.add_argument('--repeats', type=int, default=50, help='timed calls per N')
    parser.add_argument('--warmup', type=int, default=5, help='untimed calls per N first')
    parser.add_argument('--shape', default='object3', help='novel shape of the scene')
    parser.add_argument('--out', default=None, help='write the figures and their provenance as JSON here')
    parser.add_argument('--against', default=None, metavar='DIR',
                        help='another weights directory, timed interleaved with these on the same scene')
    runtimes = [r.value for r in InferenceRuntime]
    parser.add_argument('--runtime', default=InferenceRuntime.TORCH.value, choices=runtimes,
                        help="what runs the models' forward passes (PlannerConfig.inference_runtime)")
    parser.add_argument('--against-runtime', default=None, choices=runtimes,
                        help='time a planner with this runtime interleaved with --runtime (the same weights '
                             'unless --against)')
    parser.add_argument('--refine-pcom', action='store_true',
                        help='time a planner with PlannerConfig.refine_pcom: each call also refines the PCOM '
                             f'({REFINED_HISTORY} pushes so far) and runs FDE over the grid for its push; the '
                             'planner without it (or --against/--against-runtime) is timed interleaved')
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.warmup < 0 or any(n < 1 for n in args.samples):
        parser.error('--repeats and --samples must be >= 1, --warmup >= 0')
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as scratch:
        try:
            bundle, source = load_bundle(args.weights), args.weights or 'shipped'
        except FileNotFoundError:
            if args.weights:
                raise
            print('no shipped weights: training throwaway default-architecture models (timing only)...',
                  file=sys.stderr)
            bundle, source = load_bundle(throwaway_weights(scratch)), 'throwaway default-architecture models'
        try:
            world, planner, observation, pcom = build_scene(
                bundle, args.shape, PlannerConfig(inference_runtime=args.runtime, refine_pcom=args.refine_pcom))
        except RuntimeError as error:       # an optional runtime that is not installed
            parser.error(str(error))
        if args.refine_pcom:
            with_history(planner, observation, pcom)
        results = benchmark(planner, observation, pcom, args.samples, args.repeats, args.warmup)
        against = None
        if args.against or args.against_runtime or args.refine_pcom:
            other_config = PlannerConfig(inference_runtime=args.against_runtime or args.runtime)
            other = TwoStagePlanner(load_bundle(args.against) if args.against else bundle, planner.camera,
                                    other_config)
            against = interleaved(planner, other, observation, pcom, args.samples, args.repeats, args.warmup)
        world.close()
    encoder = bundle.cap.info['model_config']['encoder']
    header = (f'choose_push{" + PCOM refinement" if args.refine_pcom else ""}, one core (torch threads '
              f'{torch.get_num_threads()}), runtime {args.runtime}, {args.shape} '
              f'({len(observation.features.contour)}-vertex contour), {args.repeats} repeats after '
              f'{args.warmup} warm-up; weights: {source}; CAP encoder {encoder.get("arch")} '
              f'{encoder.get("channels")} -> {encoder.get("feature_dim")}; load {os.getloadavg()[0]:.1f}')
    print(format_table(results, header))
    against_label = ' '.join(filter(None, [args.against, args.against_runtime and f'runtime {args.against_runtime}',
                                           args.refine_pcom and 'the planner without the refinement']))
    for n, row in (against or {}).items():
        print(f'against {against_label}, N={n}, interleaved: {row["median_ms"]:.2f} ms median with {source} '
              f'(runtime {args.runtime}), {row["against_median_ms"]:.2f} ms with {against_label}; paired difference '
              f'{row["paired_difference_ms"]:+.2f} ms; same push chosen on {row["same_choice_fraction"]:.0%} '
              'of the calls')
    if args.out:
        document = {'provenance': run_record('push_learning.evaluation.benchmark_decision', argv, 1,
                                             args.weights if source != 'throwaway default-architecture models'
                                             else None),
                    'configuration': {'planner': plain_config(planner.config), 'world': plain_config(world.config)},
                    'header': header, 'weights': source, 'shape': args.shape, 'scene': SCENE,
                    'repeats': args.repeats, 'warmup': args.warmup, 'load_average': os.getloadavg()[0],
                    'target_ms': TARGET_MS, 'target_samples': TARGET_SAMPLES, 'stages': list(STAGES),
                    'results': {str(n): row for n, row in results.items()},
                    **({'refined_history': REFINED_HISTORY} if args.refine_pcom else {}),
                    **({'against': {'weights': args.against,
                                    'runtime': args.against_runtime or args.runtime,
                                    'refine_pcom': False,
                                    'results': {str(n): row for n, row in against.items()}}}
                       if against else {})}
        pathlib.Path(args.out).write_text(json.dumps(document, indent=1) + '\n')
    return results


if __name__ == '__main__':
    main()
    sys.exit(0)
