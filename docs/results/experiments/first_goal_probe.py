"""How long a fresh graph's first goal waits: N fresh graphs, one soak episode each.

    python docs/results/experiments/first_goal_probe.py --runs 8 --out FILE.json

Each run starts the four nodes anew (`python -m push_bringup.soak --episodes 1`, on
ROS_DOMAIN_ID=0) and reads from the graph's log when the planner finished loading its
models ("models warmed up", the line both old and new planners log just before they
subscribe to the camera) and when the planner and the PPE logged "camera model in"; the
soak's own result gives the first push's latency (goal accepted -> first feedback).
A probe, not a test: it measures DDS discovery on this machine.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

LINE = re.compile(r'^\[(\w+)\s*\] \[INFO\] \[(\d+\.\d+)\] \[\w+\]: (.*)$')


def one_run(out_dir):
    env = dict(os.environ, ROS_DOMAIN_ID='0', ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    run = subprocess.run([sys.executable, '-m', 'push_bringup.soak', '--episodes', '1', '--out', str(out_dir)],
                         env=env, capture_output=True, text=True, timeout=300)
    if run.returncode != 0:
        raise SystemExit(f'soak failed ({run.returncode}):\n{run.stdout[-3000:]}{run.stderr[-3000:]}')
    episode = json.loads((out_dir / 'soak.json').read_text())['episodes'][0]
    times = {}
    for line in (out_dir / 'graph.log').read_text().splitlines():
        match = LINE.match(line)
        if match:
            node, stamp, text = match.group(1), float(match.group(2)), match.group(3)
            for event in ('models warmed up', 'camera model in'):
                if text.startswith(event):
                    times.setdefault((node, event), stamp)
    ready = times[('planner', 'models warmed up')]
    return dict(first_push_s=episode['push_latencies_s'][0],
                planner_camera_after_models_s=times[('planner', 'camera model in')] - ready,
                ppe_camera_after_planner_models_s=times[('ppe', 'camera model in')] - ready,
                message=episode['message'])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=8)
    parser.add_argument('--out', required=True)
    args = parser.parse_args()
    version = subprocess.run(['git', 'describe', '--always', '--dirty'], capture_output=True, text=True).stdout.strip()
    runs = []
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.runs):
            runs.append(one_run(Path(scratch) / f'run{k}'))
            print(f'[probe] run {k + 1}/{args.runs}: ' + ', '.join(
                f'{key} {value:.3f}' for key, value in runs[-1].items() if key != 'message'), flush=True)
    Path(args.out).write_text(json.dumps(dict(command=' '.join(sys.argv), code=version, runs=runs), indent=1) + '\n')


if __name__ == '__main__':
    main()
