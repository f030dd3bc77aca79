"""The graph probe's process handling (tests/ros/graph_probe.py): its answer stands when its
teardown hangs, and it is stopped when the watched process dies. (Every node test waits
through a real probe; these replace it with a stand-in that misbehaves on purpose.)"""
import os
import sys
import time

import graph_probe
from graph_probe import Endpoints, wait_for_endpoints

SIM = Endpoints('sim', publishers=['/push/executed'], services=['/sim/reset'], action_servers=['/execute_push'])


def stand_in(monkeypatch, tmp_path, body):
    """Make wait_for_endpoints start `body` (Python source; it may write its pid with
    `write_pid()`) instead of a real probe; return the file the pid is written to."""
    pid_file = tmp_path / 'probe.pid'
    source = (f'import os, signal, sys\n'
              f'def write_pid():\n    open({str(pid_file)!r}, "w").write(str(os.getpid()))\n{body}')
    monkeypatch.setattr(graph_probe, 'probe_command', lambda endpoints, timeout: [sys.executable, '-c', source])
    return pid_file


def gone(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def test_endpoints_survive_the_command_line():
    again = Endpoints.from_json(SIM.to_json())
    assert (again.node, again.publishers, again.services, again.action_servers, again.subscriptions) == (
        'sim', {'/push/executed'}, {'/sim/reset'}, {'/execute_push'}, set())
    assert str(again) == str(SIM) == "/sim with publishers ['/push/executed'], services ['/sim/reset'], " \
                                     "action servers ['/execute_push']"


def test_an_answer_stands_when_the_probe_hangs_in_its_teardown(monkeypatch, tmp_path):
    # It answers, then ignores SIGTERM and never exits, as a probe spinning in Fast DDS's
    # participant teardown would.
    pid_file = stand_in(monkeypatch, tmp_path, 'write_pid()\nsignal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
                                               'print("seen", flush=True)\nwhile True:\n    signal.pause()\n')
    monkeypatch.setattr(graph_probe, 'PROBE_TEARDOWN_WAIT', 0.5)
    assert wait_for_endpoints(SIM, timeout=30)
    assert gone(int(pid_file.read_text()))      # killed and reaped


def test_a_probe_that_exits_without_an_answer_is_not_seen(monkeypatch, tmp_path):
    stand_in(monkeypatch, tmp_path, 'sys.exit(3)\n')
    assert not wait_for_endpoints(SIM, timeout=30)


def test_the_probe_stops_when_the_watched_process_dies(monkeypatch, tmp_path):
    # It never answers; it leaves on SIGTERM, as the real probe tears down then.
    pid_file = stand_in(monkeypatch, tmp_path, 'signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))\n'
                                               'write_pid()\nsignal.pause()\n')
    started = time.monotonic()
    def alive_until_the_probe_runs():
        return not pid_file.exists()
    assert not wait_for_endpoints(SIM, timeout=60, alive=alive_until_the_probe_runs)
    assert time.monotonic() - started < 30
    assert gone(int(pid_file.read_text()))


def test_a_real_probe_does_not_see_a_node_that_is_not_there():
    assert not wait_for_endpoints(Endpoints('no_such_node_here', publishers=['/nowhere']), timeout=1.0)
