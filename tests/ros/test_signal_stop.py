"""push_common.signal_stop: an Event that SIGINT and SIGTERM set, safe under a burst of
signals (the nodes, the launcher, the recorder, the player and the Foxglove bridge stop on it)."""
import os
import signal
import subprocess
import sys

from push_common.signal_stop import stop_on_signals

# A process that enters and leaves Event.wait() as often as it can: where a handler that
# called Event.set() itself could wait forever for the lock its own thread holds.
# It leaves the block once the burst is over (its stdin closed), as the recorder does once
# its file is finished.
WAITER = '''
import sys
from push_common.signal_stop import stop_on_signals
with stop_on_signals() as stop:
    print("ready", flush=True)
    while not stop.wait(0.0001):
        pass
    print("stopped", flush=True)
    sys.stdin.read()
'''


def test_a_signal_sets_it_and_the_handlers_are_restored_after():
    before = signal.getsignal(signal.SIGTERM)
    with stop_on_signals() as stop:
        assert not stop.is_set()
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.wait(10)
    assert signal.getsignal(signal.SIGTERM) is before


def test_no_signal_leaves_it_unset():
    with stop_on_signals() as stop:
        pass
    assert not stop.is_set()


def test_a_process_ending_with_the_block_ignores_later_signals():
    before = {number: signal.getsignal(number) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        with stop_on_signals(restore=False):
            pass
        assert signal.getsignal(signal.SIGINT) == signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    finally:
        for number, handler in before.items():
            signal.signal(number, handler)


def test_a_burst_of_signals_stops_the_process_and_never_hangs_it():
    for _ in range(5):
        waiter = subprocess.Popen([sys.executable, '-c', WAITER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  text=True)
        try:
            assert waiter.stdout.readline() == 'ready\n'
            for k in range(300):
                waiter.send_signal(signal.SIGTERM if k % 2 else signal.SIGINT)
            assert waiter.stdout.readline() == 'stopped\n'
            waiter.stdin.close()
            assert waiter.wait(30) == 0
        finally:
            if waiter.poll() is None:
                waiter.kill()
                waiter.wait()
