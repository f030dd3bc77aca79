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

A node stops its goal thread (`stop`) before the process ends: a thread still running
at interpreter exit is killed where it next takes the GIL, by a forced unwind that C++
code (rclpy, torch) catching everything turns into an abort ("FATAL: exception not
rethrown"): a planner stopped with SIGINT mid-goal once exited with SIGABRT that way.
"""
import queue
import threading
from concurrent.futures import Future


_STOP = object()   # the job that ends the thread


class GoalThread:
    """A thread that runs submitted callables in order, until `stop`. A daemon, so that a
    goal that does not end when told cannot keep the process alive."""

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

    def stop(self, timeout: float) -> bool:
        """End the thread after the jobs submitted before; wait up to `timeout` seconds
        for it. The caller makes the running job end first (the planner node's stop ends
        its goal's waits). Returns whether the thread has ended."""
        self._jobs.put(_STOP)
        self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def ident(self):
        return self._thread.ident

    def _serve(self):
        while True:
            job = self._jobs.get()
            if job is _STOP:
                return
            function, args, done = job
            if not done.set_running_or_notify_cancel():
                continue
            try:
                done.set_result(function(*args))
            except BaseException as error:   # the caller's to handle, via the future
                done.set_exception(error)
