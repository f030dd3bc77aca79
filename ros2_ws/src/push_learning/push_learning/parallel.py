"""Run a function over items in worker processes, in order (collection, evaluation).

Never with plain fork: a parent that has used rclpy (the tests, a node) holds DDS
threads, and a forked child crashed (SIGSEGV) garbage-collecting their objects. Worker
processes come from a forkserver; one process means no pool at all.
"""
import multiprocessing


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
