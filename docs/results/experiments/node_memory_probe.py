"""Every 10 s, each graph node's resident memory split by kind: private (RssAnon), file
(RssFile: libraries, model files) and shared memory (RssShmem: Fast DDS segments), in MiB.

    python docs/results/experiments/node_memory_probe.py /work/main TRACE.txt SECONDS &
    ROS_DOMAIN_ID=0 python -m push_bringup.soak --episodes 50 --kill-recorder [--killed-unsupervised] ...

ROOT is the checkout whose graph runs (its nodes are found by their install paths, as
graph_cpu_per_push_probe.py does). Each line of TRACE is the seconds since the probe
started and {node: (RssAnon, RssFile, RssShmem)}. The soak's VmRSS is their sum: this
tells a leak (private memory growing) from pages of a fixed-size shared segment being
touched for the first time.
"""
import re, sys, time
from pathlib import Path
root = sys.argv[1]; out = open(sys.argv[2], 'w')
pat = re.compile(re.escape(root) + r'/ros2_ws/install/push_\w+/lib/push_\w+/(\w+)$')
def pids():
    found = {}
    for c in Path('/proc').glob('[0-9]*/cmdline'):
        try: argv = c.read_text().split('\0')
        except OSError: continue
        m = len(argv) > 1 and pat.search(argv[1])
        if m: found[m.group(1)] = int(c.parent.name)
    return found
def status(pid):
    try: text = Path(f'/proc/{pid}/status').read_text()
    except OSError: return None
    v = dict(line.split(':', 1) for line in text.splitlines() if ':' in line)
    return tuple(int(v[k].split()[0]) // 1024 for k in ('RssAnon', 'RssFile', 'RssShmem'))
start = time.time()
while time.time() - start < float(sys.argv[3]):
    p = pids()
    if p:
        print(round(time.time() - start, 1), {k: status(v) for k, v in sorted(p.items())}, file=out, flush=True)
    time.sleep(10)
