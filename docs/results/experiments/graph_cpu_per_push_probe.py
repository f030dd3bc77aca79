"""Two checkouts' graphs, soaked in turns: per-push latency and each node's CPU per push.

    python docs/results/experiments/graph_cpu_per_push_probe.py \
        --root baseline=/tmp/loop --root candidate=/work/main --rounds 3 --episodes 20 \
        --out docs/results/experiments/graph_cpu_per_push_<commit>.json

Each root is a checkout set up with scripts/setup.sh; its soak runs under its own
env.bash (`python -m push_bringup.soak --episodes N`, DDS domain 0), so its nodes are
its own code. The rounds alternate the roots, so a machine that speeds up or slows
down during the probe (this virtual machine does, by 10-20 % over minutes) touches both
alike. A node's CPU per push is the user + system time its process used from the end
of the first episode (model loading and warm-up left out) to the end of the soak, over
the pushes of episodes 2..N: the graph's four processes share two cores, so CPU saved
anywhere shortens the pushes that wait for a core.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

NODES = ('sim', 'perception', 'ppe', 'planner')


def node_pids(root: str) -> dict:
    """{node: pid} of the graph processes started from `root`'s install."""
    pattern = re.compile(re.escape(root.rstrip('/')) + r'/ros2_ws/install/push_\w+/lib/push_\w+/(\w+)$')
    found = {}
    for cmdline in Path('/proc').glob('[0-9]*/cmdline'):
        try:
            argv = cmdline.read_text().split('\0')
        except OSError:
            continue
        match = len(argv) > 1 and pattern.search(argv[1])
        if match and match.group(1) in NODES:
            found[match.group(1)] = int(cmdline.parent.name)
    return found


def cpu_seconds(pid: int):
    try:
        fields = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return None
    fields = fields[fields.rindex(')') + 2:].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def soak(root: str, label: str, episodes: int, out: Path) -> dict:
    folder = out.parent / f'{out.stem}_{label}'
    log = folder.with_suffix('.log')
    command = (f'source {root}/env.bash && ROS_DOMAIN_ID=0 exec python -m push_bringup.soak '
               f'--episodes {episodes} --report-every {episodes} --out {folder}')
    with open(log, 'w') as output:
        process = subprocess.Popen(['bash', '-c', command], stdout=output, stderr=subprocess.STDOUT)
        start = last = pids = None
        while process.poll() is None:
            time.sleep(0.2)
            if start is None:
                if 'episode   1/' in log.read_text():
                    pids = node_pids(root)
                    start = {name: cpu_seconds(pid) for name, pid in pids.items()}
            else:
                now = {name: cpu_seconds(pid) for name, pid in pids.items()}
                if None not in now.values():
                    last = now
    if process.returncode != 0 or start is None or last is None or set(start) != set(NODES):
        raise SystemExit(f'{label}: the soak failed or its nodes were not found (see {log})')
    result = json.loads((folder / 'soak.json').read_text())
    pushes = sum(episode['pushes'] for episode in result['episodes'][1:])
    summary = result['summary']
    return dict(root=root, code=result['provenance']['code'], pushes_measured=pushes,
                latency_ms={k: 1000 * v for k, v in summary['latency_s'].items()},
                successes=summary['successes'], episodes=summary['episodes'],
                cpu_ms_per_push={name: 1000 * (last[name] - start[name]) / pushes for name in NODES},
                load_average_end=summary['load_average_1min_end'])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--root', action='append', required=True, metavar='LABEL=PATH',
                        help='a set-up checkout to soak (give two or more)')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--episodes', type=int, default=20)
    parser.add_argument('--out', type=Path, required=True)
    args = parser.parse_args(argv)
    roots = dict(item.split('=', 1) for item in args.root)
    started = time.strftime('%Y-%m-%dT%H:%M:%S%z')
    runs = []
    for round_ in range(1, args.rounds + 1):
        for label, root in roots.items():
            run = dict(label=label, round=round_, **soak(root, f'{label}_{round_}', args.episodes, args.out))
            runs.append(run)
            cpu = ' '.join(f'{k} {v:.1f}' for k, v in run['cpu_ms_per_push'].items())
            print(f"{label:10s} round {round_}: p50 {run['latency_ms']['p50']:.1f} ms, p90 "
                  f"{run['latency_ms']['p90']:.1f} ms | CPU ms/push {cpu}, total "
                  f"{sum(run['cpu_ms_per_push'].values()):.1f} | {run['successes']}/{run['episodes']}", flush=True)
    args.out.write_text(json.dumps(dict(command='python ' + ' '.join([sys.argv[0], *(argv or sys.argv[1:])]),
                                        started=started,
                                        cores=os.cpu_count(), runs=runs), indent=1) + '\n')


if __name__ == '__main__':
    main()
