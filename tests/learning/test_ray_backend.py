"""The Ray backend against the local one: a Ray head of this machine (loopback only, no
dashboard, no usage statistics) with two workers runs a collection, an evaluation and a
training sweep; each gives what the local process pool gives, bit for bit, also when a
worker is killed mid-run (its job runs again on the restarted worker)."""
from __future__ import annotations

import json
import os
import pathlib
import secrets
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest

# Ray's own settings for a head on this machine only (see push_learning.ray_backend),
# set before anything imports Ray: it reads them at import.
# Ray 2.61 refuses to start a head without an authentication token: the test head, the
# drivers in this process and the commands it starts share one made for this session.
RAY_ENV = {'RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER': '0', 'RAY_USAGE_STATS_ENABLED': '0',
           'RAY_AUTH_MODE': 'token', 'RAY_AUTH_TOKEN': secrets.token_hex(32)}
os.environ.update(RAY_ENV)

from learning_support import COLLECT_SEED, assert_same_data, stored

from push_learning.dataset.collect import collect
from push_learning.evaluation import closed_loop
from push_learning.evaluation.variants import Variant
from push_learning.parallel import LocalBackend
from push_learning.run_configuration import RunConfiguration
from push_learning.training import sweep

try:
    from push_learning.ray_backend import RayBackend
    import ray  # noqa: F401  (the backend imports it lazily: fail here, with the fix)
except ImportError as error:     # the suite needs it: scripts/test.sh installs it
    raise ImportError(f'{error}: the Ray tests need the Ray backend (bash scripts/setup.sh --with-ray)') from None

EVALUATION_SHAPES = ['dev_wedge', 'dev_hook']


def free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def ray_command():
    return [shutil.which('ray') or os.path.join(os.path.dirname(sys.executable), 'ray')]


def processes_naming(marker):
    """Process ids of the head: those whose command line names `marker` (its temp dir)
    and their descendants (Ray's agents and workers rename themselves `ray::...`)."""
    parents, named = {}, set()
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            if marker in pathlib.Path(f'/proc/{pid}/cmdline').read_bytes().decode(errors='replace'):
                named.add(int(pid))
            stat = pathlib.Path(f'/proc/{pid}/stat').read_text()
            parents[int(pid)] = int(stat.rsplit(')', 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
    found, grown = set(named), True
    while grown:
        grown = False
        for pid, parent in parents.items():
            if parent in found and pid not in found:
                found.add(pid)
                grown = True
    return sorted(found)


def wait_for_exits(pids, timeout):
    """Wait until every process of `pids` has exited (each one's pidfd becomes readable
    when it does), at most `timeout` seconds in all; returns those still running."""
    handles = {}
    for pid in pids:
        try:
            handles[os.pidfd_open(pid)] = pid
        except ProcessLookupError:
            pass
    poller = select.poll()
    for fd in handles:
        poller.register(fd, select.POLLIN)
    deadline = time.monotonic() + timeout
    try:
        while handles and time.monotonic() < deadline:
            for fd, _ in poller.poll(max(0.0, deadline - time.monotonic()) * 1e3):
                poller.unregister(fd)
                os.close(fd)
                del handles[fd]
        return sorted(handles.values())
    finally:
        for fd in handles:
            os.close(fd)


def stop_head(marker, timeout=10):
    """Stop this head's processes only (`ray stop` would stop every Ray of the machine):
    SIGTERM, wait for them to exit, SIGKILL what is left."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = processes_naming(marker)
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        if not wait_for_exits(pids, timeout):
            return


def listening_addresses(marker):
    """(address, port) of every listening TCP socket of the processes whose command
    line names `marker` (the head's temp dir)."""
    inodes = set()
    for pid in processes_naming(marker):
        try:
            for fd in os.listdir(f'/proc/{pid}/fd'):
                target = os.readlink(f'/proc/{pid}/fd/{fd}')
                if target.startswith('socket:['):
                    inodes.add(target[8:-1])
        except OSError:
            continue
    found = []
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        for line in pathlib.Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == '0A' and fields[9] in inodes:      # 0A: LISTEN
                address, port = fields[1].split(':')
                found.append((address, int(port, 16)))
    return found


LOOPBACK = {'0100007F', '0000000000000000FFFF00000100007F', '00000000000000000000000001000000'}


@pytest.fixture(scope='module')
def ray_head():
    """The address of a Ray head started for this module (2 CPUs), stopped after it."""
    temp = tempfile.mkdtemp(prefix='ray', dir='/tmp')      # short: Ray's socket paths have a length limit
    port = free_port()
    env = {**os.environ, **RAY_ENV}
    started = subprocess.run([*ray_command(), 'start', '--head', '--node-ip-address=127.0.0.1', f'--port={port}',
                              '--include-dashboard=false', '--disable-usage-stats', '--num-cpus=2',
                              f'--temp-dir={temp}'], env=env, capture_output=True, text=True, timeout=120)
    assert started.returncode == 0, started.stdout + started.stderr
    try:
        yield {'address': f'127.0.0.1:{port}', 'temp_dir': temp}
    finally:
        stop_head(temp)
        assert processes_naming(temp) == [], 'the Ray head did not stop'
        shutil.rmtree(temp, ignore_errors=True)


@pytest.fixture
def ray_backend(ray_head):
    with RayBackend(ray_head['address'], workers=2) as backend:
        yield backend


def test_the_head_listens_on_loopback_only(ray_head):
    sockets = listening_addresses(ray_head['temp_dir'])
    assert sockets, 'no listening socket found for the Ray head'
    assert [s for s in sockets if s[0] not in LOOPBACK] == []
    assert int(ray_head['address'].rsplit(':', 1)[1]) in {port for _, port in sockets}


def test_a_collection_on_ray_writes_the_local_collections_dataset(ray_backend, tmp_path):
    collect(tmp_path / 'local', sequences=10, seed=COLLECT_SEED, processes=1, shard_size=4, progress=False)
    collect(tmp_path / 'ray', sequences=10, seed=COLLECT_SEED, shard_size=4, progress=False, backend=ray_backend)
    assert_same_data(stored(tmp_path / 'local'), stored(tmp_path / 'ray'))
    index = [json.loads((tmp_path / name / 'index.json').read_text()) for name in ('local', 'ray')]
    assert index[0] == index[1]         # the same shards, by sha256
    assert ray_backend.record()['workers'] == 2 and ray_backend.record()['nodes'] == 1


def deterministic(results):
    return [{k: v for k, v in result.items() if k != 'timing'} for result in results]


def test_an_evaluation_on_ray_gives_the_local_results_also_when_a_worker_is_killed(ray_backend):
    local = closed_loop.evaluate('rotate', Variant(), trials=2, shapes_to_run=EVALUATION_SHAPES, processes=1,
                                 progress=False)
    on_ray = closed_loop.evaluate('rotate', Variant(), trials=2, shapes_to_run=EVALUATION_SHAPES,
                                  progress=False, backend=ray_backend)
    assert deterministic(on_ray) == deterministic(local) and ray_backend.restarted_workers == 0
    # Kill a worker process once the first result is in: both workers are busy then (the
    # pool gives the freed one the next job at once), so the killed one loses a job.
    trials = closed_loop.trials_for('rotate', 'dev', 2, EVALUATION_SHAPES)
    goal = Variant().goal(closed_loop.EXPERIMENTS['rotate'])
    config = Variant().planner_config(RunConfiguration().planner)
    results = []
    for index, (_, result) in enumerate(closed_loop.run_jobs([(None, t, goal, config) for t in trials], None,
                                                             backend=ray_backend)):
        if index == 0:
            os.kill(ray_backend.worker_pids[0], signal.SIGKILL)
        results.append(result)
    assert deterministic(results) == deterministic(local)
    assert ray_backend.restarted_workers == 1


def test_a_training_sweep_on_ray_trains_what_the_local_one_trains(dataset_dir, ray_head, tmp_path, capsys):
    common = ['--model', 'fde', '--data', str(dataset_dir), '--lr', '1e-4', '1e-3', '--seeds', '0',
              '--epochs', '2', '--max-steps', '3', '--batch-size', '32', '--val-fraction', '0.2']
    assert sweep.main([*common, '--out', str(tmp_path / 'local'), '--processes', '1']) == 0
    assert sweep.main([*common, '--out', str(tmp_path / 'ray'), '--backend', 'ray',
                       '--address', ray_head['address'], '--processes', '2']) == 0
    table = capsys.readouterr().out
    assert 'fde-lr0.0001-seed0' in table and 'validation.pcom.position_mm_mean' in table
    summaries = [json.loads((tmp_path / name / 'summary.json').read_text()) for name in ('local', 'ray')]
    assert summaries[1]['provenance']['backend']['name'] == 'ray'

    def figures(summary):
        return [{k: v for k, v in row.items() if k not in ('seconds', 'checkpoint')} for row in summary['runs']]
    assert figures(summaries[0]) == figures(summaries[1])
    assert len(summaries[0]['runs']) == 2 and summaries[0]['runs'][0]['best_val_loss'] > 0
    for run in summaries[1]['runs']:
        assert pathlib.Path(run['checkpoint']).is_file()
    # A rerun resumes: every run is done, none is trained again.
    assert sweep.main([*common, '--out', str(tmp_path / 'local'), '--processes', '1']) == 0
    assert '(2 done)' in capsys.readouterr().out


def test_the_backends_refuse_what_they_cannot_do(ray_head, capsys):
    with pytest.raises(ValueError, match='3 workers asked for, but the cluster has 2 CPUs'):
        RayBackend(ray_head['address'], workers=3)
    with pytest.raises(SystemExit):
        closed_loop.main(['--address', ray_head['address'], '--trials', '1'])
    assert '--address is for --backend ray' in capsys.readouterr().err
    assert LocalBackend(3).record() == {'name': 'local', 'workers': 3}


def test_the_throughput_benchmark_times_both_backends_on_the_same_jobs(ray_head, tmp_path, capsys):
    from push_learning.evaluation import backend_benchmark
    out = tmp_path / 'throughput.json'
    assert backend_benchmark.main(['--episodes', '2', '--sequences', '4', '--workers', '2',
                                   '--address', ray_head['address'], '--out', str(out)]) == 0
    document = json.loads(out.read_text())
    assert document['identical'] == {'episodes': True, 'sequences': True}
    for name in ('local', 'ray'):
        figures = document['backends'][name]
        assert figures['workers'] == 2 and figures['episodes']['count'] == 2 and figures['episodes']['wall_s'] > 0
        assert figures['sequences']['count'] == 4 and figures['sequences']['per_s'] > 0
    assert document['provenance']['backend']['address'] == ray_head['address']
    assert '| Ray | 2 in' in capsys.readouterr().out


def test_the_readmes_throughput_block_is_generated_from_the_committed_result():
    from push_learning.evaluation import backend_benchmark
    from push_learning.evaluation.publish import find_repo
    repo = find_repo(pathlib.Path(__file__))
    result = repo / 'docs' / 'results' / 'backend_throughput.json'
    assert backend_benchmark.publish(result, repo / 'README.md', check=True) == 0, \
        f'run python -m push_learning.evaluation.backend_benchmark --publish {result}'
