"""The suite's own configuration (pytest.ini) ends a run whose test hangs, with the hung
test's stack, even when the hang holds the GIL: faulthandler's watchdog, a C thread,
does it (the setting's comment says why)."""
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_a_hung_test_ends_the_run_with_its_stack(tmp_path):
    hung = tmp_path / 'test_hangs.py'
    # sum() over a range loops in C with the GIL held and never looks at signals.
    hung.write_text('def test_hangs():\n    sum(range(10 ** 18))\n')
    # The project's ini with a 2 s limit instead of its 5 minutes.
    run = subprocess.run([sys.executable, '-m', 'pytest', '-c', str(REPO / 'pytest.ini'), '--rootdir', str(tmp_path),
                          '-o', 'faulthandler_timeout=2', str(hung)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode != 0, run.stdout + run.stderr
    assert 'Timeout (0:00:02)!' in run.stderr, run.stderr
    assert f'File "{hung}", line 2 in test_hangs' in run.stderr, run.stderr
