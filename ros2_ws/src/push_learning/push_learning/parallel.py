"""Run a function over items in workers, in order (collection, evaluation, sweeps).

Two backends run the same jobs: `LocalBackend`, a process pool on this machine (the
default, needing nothing), and `push_learning.ray_backend.RayBackend`, Ray actors on a
cluster (an optional extra: `bash scripts/setup.sh --with-ray`). Each job's random
draws come from the job itself (its trial's or slot's seed), never from the worker or
the order jobs finish in, so both give the same results.

Never with plain fork: a parent that has used rclpy (the tests, a node) holds DDS
threads, and a forked child crashed (SIGSEGV) garbage-collecting their objects. Worker
processes come from a forkserver; one process means no pool at all.
"""
import multiprocessing
import os

BACKENDS = ('local', 'ray')


def imap_in_workers(function, items, processes, initializer, initargs=(), chunksize=1):
    """Yield function(item) for each item, in order, after initializer(*initargs) in
    each worker (or in this process when processes <= 1)."""
    if processes <= 1:
        initializer(*initargs)
        for item in items:
            yield function(item)
        return
    with multiprocessing.get_context('forkserver').Pool(processes, initializer, initargs) as pool:
        yield from pool.imap(function, items, chunksize=chunksize)


class LocalBackend:
    """A process pool of `processes` workers on this machine (default: one per core)."""

    name = 'local'

    def __init__(self, processes=None):
        self.workers = processes or os.cpu_count() or 1

    def imap(self, function, items, initializer, initargs=(), chunksize=1):
        """Yield function(item) for each item, in order, after initializer(*initargs)
        once in each worker."""
        yield from imap_in_workers(function, items, self.workers, initializer, initargs, chunksize)

    def record(self) -> dict:
        return {'name': self.name, 'workers': self.workers}

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def add_backend_arguments(parser):
    """--backend and --address on a command's parser (--processes stays its own)."""
    parser.add_argument('--backend', choices=BACKENDS, default='local',
                        help='local: a process pool here (--processes); ray: Ray workers on a cluster '
                             '(--address; --processes workers, default one per cluster CPU)')
    parser.add_argument('--address', default=None, metavar='HOST:PORT',
                        help="with --backend ray: the cluster's head (HOST:PORT, or auto for the one "
                             "`ray start` runs here); default: a Ray instance of this machine only")


def backend_from_args(parser, args):
    """The backend a command's --backend, --address and --processes ask for; a clear
    parser error when they do not fit or Ray is not installed."""
    if args.processes is not None and args.processes < 1:
        parser.error('--processes must be >= 1')
    if args.backend == 'local':
        if args.address is not None:
            parser.error('--address is for --backend ray')
        return LocalBackend(args.processes)
    try:
        from push_learning.ray_backend import RayBackend
        return RayBackend(args.address, args.processes)
    except (ImportError, ValueError, ConnectionError) as error:
        parser.error(f'--backend ray: {error}')
