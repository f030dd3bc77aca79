"""GoalThread: the planner node's one thread for its warm-up and all its goals."""
import threading

import pytest

from push_planner.goal_thread import GoalThread


def test_every_job_runs_in_the_same_thread_in_order_and_returns_its_result():
    worker = GoalThread('test goals')
    seen = []
    futures = [worker.submit(lambda k=k: seen.append((k, threading.get_ident())) or k * k) for k in range(5)]
    assert [future.result(timeout=10) for future in futures] == [0, 1, 4, 9, 16]
    assert [k for k, _ in seen] == list(range(5))
    assert {ident for _, ident in seen} == {worker.ident} and worker.ident != threading.get_ident()


def test_an_exception_reaches_the_caller_and_the_thread_serves_on():
    worker = GoalThread('test goals')
    failed = worker.submit(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        failed.result(timeout=10)
    assert worker.submit(lambda a, b: a + b, 2, 3).result(timeout=10) == 5


def test_a_job_cancelled_before_it_starts_is_skipped():
    worker = GoalThread('test goals')
    gate = threading.Event()
    blocker = worker.submit(gate.wait)
    skipped = worker.submit(lambda: pytest.fail('a cancelled job ran'))
    assert skipped.cancel()
    gate.set()
    assert blocker.result(timeout=10) is True
    assert worker.submit(lambda: 'after').result(timeout=10) == 'after'


def test_stop_ends_the_thread_after_the_jobs_before_it():
    worker = GoalThread('test goals')
    gate = threading.Event()
    running = worker.submit(gate.wait, 30)
    assert not worker.stop(timeout=0.05)      # a job still runs: not ended yet
    gate.set()
    assert running.result(timeout=10) is True
    assert worker.stop(timeout=10)
    assert not any(thread.ident == worker.ident for thread in threading.enumerate())
