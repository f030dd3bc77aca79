# Memory probe for one soak run (not part of the project): in the process whose argv
# names the planner executable, tracemalloc from the start and a snapshot on SIGUSR1.
import os, sys
if os.environ.get('PUSH_TRACEMALLOC') and any(a.endswith('push_planner/planner') for a in sys.argv[:1]):
    import signal, tracemalloc, pickle, itertools
    tracemalloc.start(12)
    _count = itertools.count()
    def _dump(*_):
        snap = tracemalloc.take_snapshot()
        path = f"/tmp/planner_snap_{next(_count)}.pkl"
        snap.dump(path)
        with open(path + '.rss', 'w') as f:
            f.write(open('/proc/self/status').read())
    signal.signal(signal.SIGUSR1, _dump)
