"""Does a planner decision cost more as the first model call of a fresh thread?

    python docs/results/experiments/first_decision_thread_probe.py --rounds 150 --out FILE.json

The planner node ran each goal in a new thread, after warming its models up in the main
thread; a soak's first stage-2 push was a few ms slower than the others. Each round
times one `choose_push` (N = 50, object3, a 180 deg goal, the shipped weights) four ways,
interleaved so that the machine's load touches each alike:
  main               in the main thread, which warmed the models up
  warmed_thread      in one long-lived thread that warmed them up too (GoalThread)
  new_thread_first   the first call in a thread started for it (the old goal thread)
  new_thread_second  the call after that, in the same new thread
A probe, not a test: it measures this machine (its load average is recorded).
"""
import argparse
import json
import statistics
import sys
import threading
import time
from pathlib import Path

import torch

from push_learning.evaluation.closed_loop import torch_threads
from push_learning.evaluation.provenance import run_record
from push_learning.evaluation.trials import make_trial
from push_learning.world_environment import WorldEnvironment
from push_planner.episode import Mode
from push_planner.goal_thread import GoalThread
from push_planner.models.bundle import load_bundle
from push_planner.planner import TwoStagePlanner
from push_sim.world import PushWorld

WARM_UP_CALLS = 20


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=150)
    parser.add_argument('--out', required=True)
    args = parser.parse_args()
    provenance = run_record('first_decision_thread_probe', sys.argv[1:], 1)
    torch_threads()
    world = PushWorld()
    bundle = load_bundle()
    environment = WorldEnvironment(world, bundle)
    planner = TwoStagePlanner(bundle, environment.perceiver.camera)
    trial = make_trial('object3', 0, Mode.FULL, seed=500)
    world.reset(trial.reset_shape, pose=trial.pose, pcom_offset=trial.pcom_offset)
    observation = environment.start(seed=0)

    def decide():
        generator = torch.Generator().manual_seed(0)
        started = time.perf_counter()
        planner.choose_push(observation.mask, observation.features, observation.pose[2], observation.features.vcom,
                            trial.target_xy, observation.pose[2] + 3.14159, 50, generator)
        return time.perf_counter() - started

    def in_new_thread():
        times = []
        thread = threading.Thread(target=lambda: times.extend([decide(), decide()]))
        thread.start()
        thread.join()
        return times

    goal_thread = GoalThread('probe goals')
    for _ in range(WARM_UP_CALLS):
        decide()
        goal_thread.submit(decide).result()
    times = {name: [] for name in ('main', 'warmed_thread', 'new_thread_first', 'new_thread_second')}
    for k in range(args.rounds):
        times['main'].append(decide())
        times['warmed_thread'].append(goal_thread.submit(decide).result())
        first, second = in_new_thread()
        times['new_thread_first'].append(first)
        times['new_thread_second'].append(second)
    world.close()
    summary = {name: {'median_ms': round(statistics.median(v) * 1e3, 3),
                      'p90_ms': round(statistics.quantiles(v, n=10)[-1] * 1e3, 3)} for name, v in times.items()}
    with open('/proc/loadavg') as load:
        provenance['load_average_at_end'] = float(load.read().split()[0])
    Path(args.out).write_text(json.dumps(dict(provenance=provenance, rounds=args.rounds, summary=summary,
                                              times_s=times), indent=1) + '\n')
    print(json.dumps(summary))


if __name__ == '__main__':
    main()
