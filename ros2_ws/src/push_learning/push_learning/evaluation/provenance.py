"""What every result file says about how it was made.

Command line, code version (commit, and whether the tree was clean), SHA-256 of each
weights file, the machine (cores, CPU model and instruction set, torch threads), and the time: enough to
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


# Environment variables that choose which instruction set torch's CPU kernels use.
ISA_VARIABLES = ('ONEDNN_MAX_CPU_ISA', 'DNNL_MAX_CPU_ISA', 'ATEN_CPU_CAPABILITY', 'MKL_ENABLE_INSTRUCTIONS',
                 'MKL_CBWR')


def cpu_isa(cpuinfo: str = None) -> dict:
    """What decides a closed loop's floating-point path besides the code: the CPU's
    family/model/stepping (a virtual machine may name every EPYC just "AMD EPYC"), its
    widest vector extension, the kernels torch dispatches to, and any variable that pins
    them. Measured (docs/evaluation.md): the same trial at the same commit takes other
    pushes with oneDNN held to AVX2 on an AVX-512 machine."""
    fields = {}
    try:
        text = pathlib.Path('/proc/cpuinfo').read_text() if cpuinfo is None else cpuinfo
    except OSError:
        text = ''
    for line in text.splitlines():
        if not line.strip():
            break                       # the first processor's block is enough
        key, _, value = line.partition(':')
        fields[key.strip()] = value.strip()
    flags = set(fields.get('flags', '').split())
    widest = next((name for name in ('avx512f', 'avx2', 'avx', 'sse4_2') if name in flags), None)
    import torch
    return {'vendor': fields.get('vendor_id'), 'family': fields.get('cpu family'), 'model': fields.get('model'),
            'stepping': fields.get('stepping'), 'widest_vector_extension': widest,
            'torch_cpu_capability': torch.backends.cpu.get_cpu_capability(),
            'pinned_by': {name: os.environ[name] for name in ISA_VARIABLES if name in os.environ}}


def cpu_kind(machine_record: dict) -> str:
    """A machine record's CPU as verify compares it: the model name, and where the record
    has it (since 2026-12-24) family/model/stepping, torch's kernels and what pins them."""
    isa = machine_record.get('cpu_isa')
    if isa is None:
        return f"{machine_record['cpu_model']} (family/model not recorded)"
    pinned = ''.join(f', {name}={value}' for name, value in sorted(isa['pinned_by'].items()))
    return (f"{machine_record['cpu_model']} family {isa['family']} model {isa['model']} stepping "
            f"{isa['stepping']}, torch {isa['torch_cpu_capability']}{pinned}")


def machine(processes: int, torch_threads: int = 1) -> dict:
    import torch
    return {'cores': os.cpu_count(), 'cpu_model': cpu_model(), 'cpu_isa': cpu_isa(), 'processes': processes,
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
