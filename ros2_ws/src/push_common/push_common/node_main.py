"""Run one node in its own process until SIGINT or SIGTERM, then shut it down cleanly.

Every node executable's `main()` is `run_node(TheNode, args)`. Stopping is driven by
our own signal handlers, not rclpy's:

- rclpy's SIGINT handler shuts the context down from its signal thread; a node started
  with SIGINT ignored (inherited from `nohup`, a script's background job, some CI
  runners, and then no Python KeyboardInterrupt handler either) was seen to stay in
  `rcl_wait` after SIGINT in about one graph in four, until killed.
- Here SIGINT and SIGTERM only set an Event (push_common.signal_stop, whose handler
  takes no lock: one that set the Event itself could deadlock); the executor waits at
  most `POLL_PERIOD` at a time, so the node notices within that and leaves the spin
  loop. Then, in this
  order: the node's `before_shutdown()` (below), the node leaves the executor, the
  context is shut down, the executor is shut down, and the node's entities are
  destroyed. `ros2 launch`, the project's launcher and the tests stop nodes with SIGINT
  and expect exit code 0.
- Before rclpy.init the node takes the graph's Fast DDS profile where it applies
  (push_common.dds_profile), however it was started.
- A node that runs work in threads of its own defines `before_shutdown()`, which ends
  that work and joins its threads: it is called once the spin loop is left, while the
  context is still up. (The planner's goal thread: a thread still running at
  interpreter exit can abort the process, see push_planner.goal_thread.)
- SIGUSR1 prints every thread's Python stack to stderr (faulthandler, from C, so it
  works while the main thread is stuck in rcl or Fast DDS): the launcher sends it to a
  node that has not stopped in time, before escalating, so its log says where it hung.
- The DDS teardown (context shutdown, executor shutdown, destroy_node) has
  `TEARDOWN_TIMEOUT` seconds (the environment's PUSH_TEARDOWN_TIMEOUT overrides it);
  past that the process prints its stacks and exits with code 1 instead of hanging
  until it is killed. Why: seen once in 8 full-suite runs, the sim's main thread was
  still in rmw_fastrtps' destroy_participant 20 s after SIGINT, in Fast DDS's
  `DomainParticipant::set_listener` (calling `clock_gettime`), while a UDP receive
  thread waited for a mutex in `onReaderDiscovery`, a discovery callback of another
  participant leaving at the same moment (the launcher's native stacks). Read with
  Fast DDS's source, set_listener(nullptr) waits, with no time limit, under the
  listener mutex for the running callbacks to end, and that callback needs the same
  mutex to end: a livelock if the wait keeps taking the mutex back (inferred, not
  reproduced). The wait is in C++, so a Python thread could not end it:
  faulthandler's watchdog is a C thread.
"""
import faulthandler
import gc
import os
import signal
import sys

from push_common.dataclass_parameters import ParameterError
from push_common.dds_profile import apply_graph_profile
from push_common.signal_stop import stop_on_signals

POLL_PERIOD = 0.1   # [s] longest wait of the spin loop: how late a stop signal is seen
# [s] the longest a DDS teardown may take before the process exits with code 1 (see
# above): a teardown takes milliseconds; the executor's own shutdown waits 5 s at most,
# and the launcher escalates 10 s after its SIGINT.
TEARDOWN_TIMEOUT = 8.0


def teardown_timeout() -> float:
    value = os.environ.get('PUSH_TEARDOWN_TIMEOUT')
    if value is None:
        return TEARDOWN_TIMEOUT
    try:
        seconds = float(value)
    except ValueError:
        seconds = float('nan')
    if not seconds > 0:
        raise SystemExit(f'[ERROR] PUSH_TEARDOWN_TIMEOUT={value!r}: expected a number of seconds > 0')
    return seconds


def run_node(make_node, args=None, make_executor=None):
    """Create `make_node()` (after rclpy.init), spin it on `make_executor()` (a
    SingleThreadedExecutor by default) until SIGINT/SIGTERM or an external shutdown,
    then destroy it and shut rclpy down. Returns normally on every clean stop."""
    with stop_on_signals(restore=False) as stop:   # main ends with it
        _spin_until_stopped(make_node, args, make_executor, stop)


def _spin_until_stopped(make_node, args, make_executor, stop):
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    teardown = teardown_timeout()
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    apply_graph_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = (make_executor or SingleThreadedExecutor)()
    try:
        try:
            node = make_node()
        except ParameterError as error:     # a user's mistake: say which, no traceback
            print(f'[ERROR] bad parameter: {error}', file=sys.stderr, flush=True)
            raise SystemExit(2)
        executor.add_node(node)
        # Everything made while starting (models, modules) moves out of the cyclic
        # garbage collector's reach: its full collections then walk only what the node
        # makes while it runs (measured in the graph's per-push latency: stalls over
        # 300 ms fell from 5-16 to 3-7 per 674 pushes, with the planner on two threads).
        gc.collect()
        gc.freeze()
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=POLL_PERIOD)
    except ExternalShutdownException:
        pass
    finally:
        if node is not None and hasattr(node, 'before_shutdown'):
            node.before_shutdown()
        faulthandler.dump_traceback_later(teardown, exit=True)
        try:
            if node is not None:
                executor.remove_node(node)
            rclpy.try_shutdown()
            executor.shutdown(timeout_sec=5.0)
            if node is not None:
                node.destroy_node()
        finally:
            faulthandler.cancel_dump_traceback_later()
