"""What every result file says about how it was made.

Command line, code version (commit, and whether the tree was clean), SHA-256 of each
weights file, the machine (cores, CPU model, torch threads), and the time: enough to
rerun a result and to tell whether two results can be compared.
"""
from __future__ import annotations

import datetime
import hashlib
import os
import pathlib
import platform
import shlex
import sys

from push_planner.models.bundle import default_weights_dir
from push_planner.version import PACKAGE_VERSION, code_version, git_state

WEIGHT_FILES = ('cap.pt', 'ppe.pt', 'fde.pt', 'fde_vcom.pt')


def sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, 'rb') as handle:
        for block in iter(lambda: handle.read(1 << 20), b''):
            digest.update(block)
    return digest.hexdigest()


def weights_hashes(weights_dir=None) -> dict:
    """{file name: SHA-256} of the weights files present in the directory."""
    directory = pathlib.Path(weights_dir) if weights_dir else default_weights_dir()
    return {name: sha256(directory / name) for name in WEIGHT_FILES if (directory / name).is_file()}


def cpu_model() -> str:
    try:
        for line in pathlib.Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine(processes: int, torch_threads: int = 1) -> dict:
    import torch
    return {'cores': os.cpu_count(), 'cpu_model': cpu_model(), 'processes': processes,
            'torch_threads_per_process': torch_threads, 'torch': torch.__version__,
            'python': platform.python_version(), 'platform': platform.platform(),
            'load_average_at_start': round(os.getloadavg()[0], 2)}


def code() -> dict:
    state = git_state() or {}
    return {'version': code_version(), 'package_version': PACKAGE_VERSION, 'commit': state.get('commit'),
            'clean': state.get('clean')}


# Modules that moved after some result files recorded their commands (collection,
# training and evaluation left push_planner for push_learning). A result file keeps the
# command as it ran; what a card or report shows a user to copy is today's form.
MOVED_MODULES = {f'push_planner.{name}': f'push_learning.{name}'
                 for name in ('dataset', 'training', 'evaluation', 'world_environment', 'parallel', 'metrics')}


def runnable_today(command: str) -> str:
    """A recorded `python -m MODULE ...` command with MODULE renamed as MOVED_MODULES says."""
    words = shlex.split(command)
    if len(words) > 2 and words[:2] == ['python', '-m']:
        for old, new in MOVED_MODULES.items():
            if words[2] == old or words[2].startswith(old + '.'):
                return shlex.join(['python', '-m', new + words[2][len(old):], *words[3:]])
    return command


def command_line(module: str, argv) -> str:
    """The command as a user types it: `python -m MODULE ARGS`."""
    return shlex.join(['python', '-m', module, *argv])


def now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')


def run_record(module: str, argv, processes: int, weights_dir=None, backend=None) -> dict:
    """One run's provenance (the part that is the same for each of its result files);
    `backend`: the record of the backend it ran on (push_learning.parallel), if given."""
    weights = pathlib.Path(weights_dir) if weights_dir else default_weights_dir()
    record = {'command': command_line(module, argv), 'argv': list(argv), 'started': now(), 'code': code(),
              'weights_dir': str(weights), 'weights_sha256': weights_hashes(weights),
              'machine': machine(processes), 'executable': sys.executable}
    if backend is not None:
        record['backend'] = backend
    return record
