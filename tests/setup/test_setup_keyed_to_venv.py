"""scripts/setup.sh keeps to the interpreter of an existing .venv: a plain run after a
`PYTHON=python3.X` set-up uses that venv's Python (not whatever python3 is), and a
PYTHON of another version is refused with both versions and the fix.

Runs `setup.sh --check` (step 0 only) in a scratch copy of the script next to a venv
made with a second installed Python version."""
import glob
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
THIS = '%d.%d' % sys.version_info[:2]


def _runs(path):
    try:
        return subprocess.run([path, '-c', 'import sys; print("%d.%d" % sys.version_info[:2])'],
                              capture_output=True, text=True, timeout=30).stdout.strip() or None
    except OSError:
        return None


def _other_python():
    """A Python 3.10-3.13 of another minor version than this one, or None."""
    for version in ('3.12', '3.13', '3.10', '3.11'):
        if version == THIS:
            continue
        candidates = [shutil.which(f'python{version}')]
        root = os.environ.get('PYENV_ROOT', os.path.expanduser('~/.pyenv'))
        candidates += sorted(glob.glob(f'{root}/versions/{version}*/bin/python{version}'))
        for candidate in filter(None, candidates):
            if _runs(candidate) == version:
                return candidate, version
    return None


OTHER = _other_python()
needs_other = pytest.mark.skipif(OTHER is None, reason='needs a second Python 3.10-3.13 version installed')


@pytest.fixture(scope='module')
def scratch(tmp_path_factory):
    """A copy of scripts/setup.sh whose .venv was made by the other Python."""
    root = tmp_path_factory.mktemp('keyed')
    (root / 'scripts').mkdir()
    shutil.copy(REPO / 'scripts' / 'setup.sh', root / 'scripts' / 'setup.sh')
    subprocess.run([OTHER[0], '-m', 'venv', '--without-pip', str(root / '.venv')], check=True, timeout=120)
    return root


def check(root, python=None):
    env = {k: v for k, v in os.environ.items() if k not in ('PYTHON', 'VIRTUAL_ENV')}
    if python:
        env['PYTHON'] = python
    return subprocess.run(['bash', str(root / 'scripts' / 'setup.sh'), '--check'], capture_output=True, text=True,
                          timeout=60, env=env)


@needs_other
def test_a_plain_run_uses_the_venvs_python_not_python3(scratch):
    assert _runs('python3') == THIS != OTHER[1]     # what a plain run would otherwise have taken
    result = check(scratch)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f'[setup] Python {OTHER[1]} (the interpreter of {scratch / ".venv"}), ')


@needs_other
def test_a_python_of_the_venvs_version_is_accepted(scratch):
    result = check(scratch, OTHER[0])
    assert result.returncode == 0 and f'Python {OTHER[1]} ' in result.stdout, result.stderr


@needs_other
def test_a_python_of_another_version_is_refused_naming_both_and_the_fix(scratch):
    result = check(scratch, 'python3')
    assert result.returncode == 1 and result.stdout == ''
    venv = scratch / '.venv'
    assert result.stderr == (
        f'[setup] error: {venv} is a Python {OTHER[1]} venv, but PYTHON=python3 is Python {THIS}: run without '
        f'PYTHON to keep using Python {OTHER[1]}, or remove the venv (rm -rf {venv}) and run again with '
        f'PYTHON=python3 to set up with Python {THIS}\n')


def test_a_venv_whose_python_is_gone_is_refused_with_the_fix(tmp_path):
    (tmp_path / 'scripts').mkdir()
    shutil.copy(REPO / 'scripts' / 'setup.sh', tmp_path / 'scripts' / 'setup.sh')
    (tmp_path / '.venv' / 'bin').mkdir(parents=True)
    (tmp_path / '.venv' / 'bin' / 'python').symlink_to(tmp_path / 'removed' / 'python3')
    result = check(tmp_path)
    assert result.returncode == 1
    assert 'does not run' in result.stderr and f'rm -rf {tmp_path / ".venv"}' in result.stderr


def test_the_repositorys_own_venv_is_the_one_in_use():
    result = subprocess.run(['bash', str(REPO / 'scripts' / 'setup.sh'), '--check'], capture_output=True, text=True,
                            timeout=60, env={k: v for k, v in os.environ.items() if k != 'PYTHON'})
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f'[setup] Python {THIS} (the interpreter of {REPO / ".venv"}), ')
