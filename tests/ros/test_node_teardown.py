"""A node whose DDS teardown hangs exits with its stacks instead of waiting to be killed
(push_common.node_main.TEARDOWN_TIMEOUT; PUSH_TEARDOWN_TIMEOUT shortens it here)."""
import os
import signal
import subprocess
import sys
from pathlib import Path

from ros_helpers import wait_for_file

HERE = Path(__file__).resolve().parent


def start(tmp_path, timeout):
    ready = tmp_path / 'ready'
    process = subprocess.Popen([sys.executable, str(HERE / 'hung_teardown_node.py'), str(ready)],
                               env={**os.environ, 'PUSH_TEARDOWN_TIMEOUT': timeout},
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return process, ready


def test_a_teardown_that_hangs_ends_in_exit_1_with_the_stacks(tmp_path):
    process, ready = start(tmp_path, '1')
    try:
        wait_for_file(process, ready, process.stdout.read)
        process.send_signal(signal.SIGINT)
        code = process.wait(30)     # 1 s after the teardown began; 30 s only bounds a failure
        output = process.stdout.read()
    finally:
        if process.poll() is None:
            process.kill()
    assert code == 1, output
    assert 'Timeout (0:00:01)!' in output, output
    assert 'in hang_in_teardown' in output and 'in run_node' in output, output


def test_a_bad_teardown_timeout_is_refused_naming_the_variable(tmp_path):
    process, _ = start(tmp_path, 'soon')
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 1, output
    assert "PUSH_TEARDOWN_TIMEOUT='soon': expected a number of seconds > 0" in output, output
