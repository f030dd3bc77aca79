"""A recorder whose DDS participant leaves the graph cleanly even when it is SIGKILLed.

A SIGKILLed recorder's participant vanishes without saying goodbye, and Fast DDS 2.14
then stalls delivery to the graph's other readers for seconds or for good: with the
recorder SIGKILLed at the second push, 20 of 25 soak episodes aborted because
perception never got the post-push image; stopped with SIGINT instead, 0 of 10 did
(docs/results/experiments/recorder_kill_stalls.md). A signal that kills at once cannot
be handled, so the process a user starts does not join the graph at all: it starts the
recording process and waits for it (`supervise`), forwarding SIGINT, SIGTERM and
SIGHUP. The recording process asks the kernel for a SIGTERM when its supervisor dies
(Linux `prctl(PR_SET_PDEATHSIG)`, `follow_supervisor`), and SIGTERM makes it finalise the
bag and leave the graph as Ctrl-C does.

What this does not cover: the recording process itself SIGKILLed (or the whole process
group, `kill -9 -PGID`), or the machine losing power: then the bag is readable up to
its last flush (the recorder's `--flush-period`) and the graph sees a participant
vanish, as before. `--no-supervisor` records in the process started, for that case's tests.
"""
from __future__ import annotations

import argparse
import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

#: Set in the recording process: the supervisor's process id.
SUPERVISOR_PID_ENV = 'PUSH_RECORDER_SUPERVISOR_PID'
#: Set in the recording process: the parsed command line, as JSON.
ARGUMENTS_ENV = 'PUSH_RECORDER_ARGUMENTS'
FORWARDED_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
PR_SET_PDEATHSIG = 1    # linux/prctl.h


def supervised():
    """True in a recording process started by `supervise`."""
    return SUPERVISOR_PID_ENV in os.environ


def plain_arguments(args: argparse.Namespace) -> dict:
    """The parsed options that travel to the recording process (the callables that the
    `ros2` command sets as handlers stay behind)."""
    return {key: value for key, value in vars(args).items()
            if value is None or isinstance(value, (str, int, float, bool, list))}


def supervise(args: argparse.Namespace, module: str = 'push_bringup.recorder') -> int:
    """Run `python -m module` as the recording process with `args`, forward the stop
    signals to it and return its exit code (128 + N if a signal N ended it)."""
    env = dict(os.environ, **{SUPERVISOR_PID_ENV: str(os.getpid()),
                              ARGUMENTS_ENV: json.dumps(plain_arguments(args))})
    child = subprocess.Popen([sys.executable, '-m', module], env=env)
    previous = {sig: signal.signal(sig, lambda number, _frame: child.send_signal(number)) for sig in FORWARDED_SIGNALS}
    try:
        code = child.wait()     # resumed after each forwarded signal (PEP 475)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 128 - code if code < 0 else code


def follow_supervisor() -> argparse.Namespace:
    """In the recording process: have the kernel send SIGTERM when the supervisor dies,
    and return the supervisor's arguments. Exits at once (status 1) if the supervisor is
    already gone: nothing has joined the graph yet."""
    supervisor = int(os.environ[SUPERVISOR_PID_ENV])
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), 'prctl(PR_SET_PDEATHSIG) failed')
    except (AttributeError, OSError) as error:   # not Linux: a dying supervisor leaves this process running
        print(f'[recorder] warning: the recording process will not stop with its supervisor ({error})',
              file=sys.stderr, flush=True)
    if os.getppid() != supervisor:
        print('[recorder] the supervisor is gone before recording started', file=sys.stderr, flush=True)
        raise SystemExit(1)
    return argparse.Namespace(**json.loads(os.environ[ARGUMENTS_ENV]))


def child_pids(pid: int) -> list:
    """Process ids whose parent is `pid` (Linux /proc): a supervisor's recording process."""
    children = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                # The command name (field 2) is in parentheses and may hold spaces.
                fields = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
            except OSError:     # it ended meanwhile
                continue
            if int(fields[1]) == pid:
                children.append(int(entry.name))
    return children


def has_exited(pid: int) -> bool:
    """Whether process `pid` has ended, a zombie included (the orphaned recording
    process of a killed supervisor is reaped by init, if at all)."""
    try:
        return (Path('/proc') / str(pid) / 'stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z'
    except OSError:
        return True


def wait_for_exit(pids, timeout: float) -> bool:
    """Wait until every process of `pids` has ended (True) or `timeout` seconds pass."""
    deadline = time.monotonic() + timeout
    while not all(has_exited(pid) for pid in pids):
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.05)    # not our children: there is no wait() to block in
    return True
