# Timing probe for one soak run (not part of the project): in the planner process, log
# every GraphEnvironment call and planner decision slower than 150 ms, with its parts.
import os, sys, time, threading
if os.environ.get('PUSH_TIMING_PROBE') and sys.argv[:1] and sys.argv[0].endswith('push_planner/planner'):
    def _log(text):
        with open('/tmp/planner_timing.log', 'a') as f:
            f.write(f'{time.time():.3f} {text}\n')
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
        pl = sys.modules['push_planner.planner']
        for n in ('start', 'execute', '_observation_at', '_pcom_at', '_start_pcom', '_wait_future', 'estimated_pcom'):
            _wrap(ge.GraphEnvironment, n)
        for n in ('wait_for', 'wait_for_at_or_before'):
            _wrap(ge.StampedLatest, n)
        for n in ('greedy_push', 'choose_push'):
            _wrap(pl.TwoStagePlanner, n)
        for n in ('publish_markers', 'run_goal'):
            _wrap(node.PlannerNode, n)
        _log('patched')
    threading.Thread(target=_patch_when_loaded, daemon=True).start()
