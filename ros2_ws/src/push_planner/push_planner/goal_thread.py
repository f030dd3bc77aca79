"""One long-lived thread that runs a node's goals, one after another.

The planner node's executor is single-threaded (see PlannerNode.execute), so a goal,
which blocks for its whole episode, runs in a thread beside it. Not a fresh thread per
goal: torch pays a set-up on a thread's first model call, which each goal's first
stage-2 decision paid. How much depends on the machine's load: on two cores beside the
test suite, over 200 interleaved calls (N = 50), 8.06 ms median against 6.66 in a
warmed thread and 7.16 in the main one (p90 17.2 against 12.4 and 15.1;
docs/results/experiments/first_decision_thread_probe_200a.json); two earlier,
uncommitted runs of the same comparison gave +3 and +24 ms medians. The node warms its
models up in this thread instead, before it serves.
"""
import queue
import threading
from concurrent.futures import Future


class GoalThread:
    """A daemon thread that runs submitted callables in order (a node's stop does not
    wait for a goal still running in it: the context's shutdown ends the goal's waits)."""

    def __init__(self, name: str):
        self._jobs = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._serve, name=name, daemon=True)
        self._thread.start()

    def submit(self, function, *args) -> Future:
        """Run function(*args) in the thread after what was submitted before; returns
        a concurrent.futures.Future of its result (or exception)."""
        done = Future()
        self._jobs.put((function, args, done))
        return done

    @property
    def ident(self):
        return self._thread.ident

    def _serve(self):
        while True:
            function, args, done = self._jobs.get()
            if not done.set_running_or_notify_cancel():
                continue
            try:
                done.set_result(function(*args))
            except BaseException as error:   # the caller's to handle, via the future
                done.set_exception(error)
