"""The Ray backend: the jobs of a collection, an evaluation or a sweep as Ray actor
tasks on a cluster (push_learning.parallel has the local one and the interface).

Each worker is an actor that runs the command's initializer once, with the weights
path and the configuration as its constructor's arguments (so they reach each worker
once, not once per job; weights and datasets are paths on storage every node shares),
then runs jobs in chunks. Ray restarts a worker whose process dies and runs its
unfinished chunk again (`max_retries` times), so a lost worker costs only the jobs it
was running. Results come back in job order, as from the process pool.

Needs Ray (requirements-ray.txt; `bash scripts/setup.sh --with-ray`). Without
--address, it starts a Ray instance of this machine only: its servers on 127.0.0.1,
no dashboard, no usage statistics.
"""
from __future__ import annotations

import importlib.util
import os
import sys

LOOPBACK_HOSTS = ('127.0.0.1', 'localhost')
LOCAL_ONLY_VARIABLE = 'RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER'   # '0': Ray keeps to loopback (see RayBackend)
DEFAULT_MAX_RETRIES = 3


class _Worker:
    """One Ray worker: the command's state, made once, and its job function."""

    def __init__(self, function, initializer, initargs):
        initializer(*initargs)
        self.function = function

    def pid(self):
        return os.getpid()

    def run(self, chunk):
        return [self.function(item) for item in chunk]


def _local_only(address) -> bool:
    """Whether `address` names this machine's loopback (or no cluster: a new instance)."""
    return address is None or address.rsplit(':', 1)[0] in LOOPBACK_HOSTS


class RayBackend:
    """Jobs as tasks of `workers` Ray actors (default: one per CPU of the cluster)."""

    name = 'ray'

    def __init__(self, address=None, workers=None, max_retries=DEFAULT_MAX_RETRIES):
        if importlib.util.find_spec('ray') is None:
            raise ImportError('Ray is not installed: bash scripts/setup.sh --with-ray '
                              '(or pip install -r requirements-ray.txt)')
        os.environ.setdefault('RAY_USAGE_STATS_ENABLED', '0')
        if _local_only(address):
            # On Linux Ray resolves 127.0.0.1 to the machine's network address and binds
            # its servers to it (or to all interfaces) unless clusters are switched off:
            # a single-machine run must not listen on the network. Ray reads this when
            # it is imported.
            if 'ray' not in sys.modules:
                os.environ.setdefault(LOCAL_ONLY_VARIABLE, '0')
            elif sys.modules['ray']._private.ray_constants.ENABLE_RAY_CLUSTER:
                raise ValueError(f'Ray was imported before {LOCAL_ONLY_VARIABLE}=0 was set, so it would look for '
                                 f'the cluster {address or "it starts"} on the network address, not on 127.0.0.1')
        import ray
        self._ray = ray
        self.address = address
        self.max_retries = max_retries
        options = dict(include_dashboard=False, log_to_driver=False, logging_level='WARNING')
        if address is None:
            options['num_cpus'] = workers or os.cpu_count() or 1
        try:
            ray.init(address=address, **options)
        except ConnectionError as error:
            raise ConnectionError(f'no Ray cluster at {address}: {error}') from None
        cpus = int(ray.cluster_resources().get('CPU', 0))
        self.workers = workers or cpus
        if not 1 <= self.workers <= cpus:
            ray.shutdown()
            raise ValueError(f'{self.workers} workers asked for, but the cluster has {cpus} CPUs '
                             f'(a worker takes one)')
        self.restarted_workers = 0      # worker processes lost and restarted, over all runs
        self.worker_pids = []           # the running imap's workers' process ids, as started

    def imap(self, function, items, initializer, initargs=(), chunksize=1):
        """Yield function(item) for each item, in order, after initializer(*initargs)
        once in each worker (again in a worker Ray restarted)."""
        ray = self._ray
        from ray.util import ActorPool
        items = list(items)
        if not items:
            return
        chunks = [items[i:i + chunksize] for i in range(0, len(items), chunksize)]
        worker_class = ray.remote(num_cpus=1, max_restarts=self.max_retries,
                                  max_task_retries=self.max_retries)(_Worker)
        actors = [worker_class.remote(function, initializer, initargs)
                  for _ in range(min(self.workers, len(chunks)))]
        try:
            self.worker_pids = ray.get([actor.pid.remote() for actor in actors])
            pool = ActorPool(actors)
            for results in pool.map(lambda actor, chunk: actor.run.remote(chunk), chunks):
                yield from results
            self.restarted_workers += sum(a != b for a, b in
                                          zip(self.worker_pids, ray.get([a.pid.remote() for a in actors])))
        except ray.exceptions.RayActorError as error:
            raise RuntimeError(f'a Ray worker died more than {self.max_retries} times: {error}') from None
        finally:
            for actor in actors:
                ray.kill(actor)

    def record(self) -> dict:
        """What a result file records of the backend."""
        ray = self._ray
        return {'name': self.name, 'address': self.address, 'workers': self.workers,
                'nodes': len([n for n in ray.nodes() if n.get('Alive')]), 'ray_version': ray.__version__,
                'restarted_workers': self.restarted_workers}

    def close(self):
        self._ray.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
