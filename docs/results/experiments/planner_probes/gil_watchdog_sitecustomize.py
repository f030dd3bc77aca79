# Probe for one soak run (not part of the project): in the planner process, log GIL or
# scheduling stalls (a 5 ms sleeper that wakes late), every gc collection over 20 ms, slow
# waits, and (at code before b0db203) the MultiThreadedExecutor's loop turns per second
# and how many callbacks it holds submitted. Copy it to a folder as sitecustomize.py and put
# that folder first on PYTHONPATH; the log goes to $PUSH_PROBE_LOG (/tmp/planner_probe.log).
import gc, os, sys, time, threading
LOG = os.environ.get('PUSH_PROBE_LOG', '/tmp/planner_probe.log')
if sys.argv[:1] and sys.argv[0].endswith('push_planner/planner'):
    def _log(text):
        with open(LOG, 'a') as f:
            f.write(f'{time.time():.3f} {text}\n')
    def _watchdog():
        last = time.perf_counter()
        while True:
            time.sleep(0.005)
            now = time.perf_counter()
            if now - last > 0.05:
                _log(f'watchdog late {(now - last) * 1e3:.0f} ms')
            last = now
    threading.Thread(target=_watchdog, daemon=True).start()
    _gc_start = {}
    def _gc_cb(phase, info):
        if phase == 'start':
            _gc_start['t'] = time.perf_counter()
        else:
            dt = time.perf_counter() - _gc_start.get('t', time.perf_counter())
            if dt > 0.02:
                _log(f'gc gen{info["generation"]} {dt * 1e3:.0f} ms collected {info["collected"]}')
    gc.callbacks.append(_gc_cb)
    def _wrap(cls, name):
        original = getattr(cls, name)
        def wrapped(self, *a, **k):
            t = time.perf_counter()
            try:
                return original(self, *a, **k)
            finally:
                dt = time.perf_counter() - t
                if dt > 0.15:
                    _log(f'{cls.__name__}.{name} {dt*1e3:.0f} ms ' + (repr(a[0]) if a and cls.__name__ == 'StampedLatest' else ''))
        setattr(cls, name, wrapped)
    def _patch_when_loaded():
        while True:
            node = sys.modules.get('push_planner.planner_node')
            if node is not None and hasattr(node, 'PlannerNode') and hasattr(node, 'main'):
                break
            time.sleep(0.05)
        ge = sys.modules['push_planner.graph_environment']
        for n in ('execute', 'start'):
            _wrap(ge.GraphEnvironment, n)
        for n in ('wait_for', 'wait_for_at_or_before'):
            _wrap(ge.StampedLatest, n)
        _log('patched')
    threading.Thread(target=_patch_when_loaded, daemon=True).start()
if sys.argv[:1] and sys.argv[0].endswith('push_planner/planner'):
    import collections as _c
    _executors = []
    _spins = [0]
    def _patch_executor():
        import rclpy.executors as ex
        orig_init = ex.MultiThreadedExecutor.__init__
        def init(self, *a, **k):
            orig_init(self, *a, **k); _executors.append(self)
        ex.MultiThreadedExecutor.__init__ = init
        orig_spin = ex.MultiThreadedExecutor._spin_once_impl
        def spin(self, *a, **k):
            _spins[0] += 1
            return orig_spin(self, *a, **k)
        ex.MultiThreadedExecutor._spin_once_impl = spin
    def _report():
        while True:
            time.sleep(1.0)
            for e in list(_executors):
                fut = list(e._futures); tasks = list(e._tasks)
                kinds = _c.Counter(getattr(getattr(f, '_handler', None), '__qualname__', type(f).__name__) for f in fut)
                _log(f'executor spins {_spins[0]} futures {len(fut)} (distinct {len(set(map(id, fut)))}, undone {sum(not f.done() for f in fut)}) tasks {len(tasks)} {kinds.most_common(3)}')
            _spins[0] = 0
    _patch_executor()
    threading.Thread(target=_report, daemon=True).start()
