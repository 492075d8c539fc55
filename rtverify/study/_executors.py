"""Executors for chunks: in-process, local process pool, Dask cluster.

All three call the same pure function on the same chunks, and a scenario's numbers do not
depend on which other scenarios share its batch (the simulation is elementwise across the
batch; tested), so the results are identical whichever executor ran them.

Shutdown. Local workers die with their parent: each worker runs a watchdog thread that
waits on the parent's process sentinel and exits the worker when the parent is gone, even
after SIGKILL (no orphaned workers; the resource tracker then sees its pipe close and exits
too). An interrupted map terminates its workers. A Dask scheduler address is checked for
its form before connecting, and the connection times out after ``SCHEDULER_TIMEOUT_S``;
both failures raise ``SchedulerError`` (a ValueError) at once.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable, Iterator, Sequence

from rtverify._scheduler import SCHEDULER_TIMEOUT_S, SchedulerError, connect_scheduler

__all__ = ["default_jobs", "executor_slots", "map_unordered", "shared_workers",
           "SchedulerError", "SCHEDULER_TIMEOUT_S"]




def default_jobs() -> int:
    """Number of usable cores (affinity-aware), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


_LIMITS = None       # the worker's threadpoolctl limits (kept for the process lifetime)


def _exit_with_parent(parent_pid: int) -> None:
    """Block until the parent process is gone, then end this worker at once."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        try:
            multiprocessing.connection.wait([parent.sentinel])
        except (OSError, ValueError):  # pragma: no cover - sentinel unavailable: poll
            pass
    while os.getppid() == parent_pid:
        time.sleep(0.5)
    os._exit(3)


def _limit_threads(n_threads: int, parent_pid: int | None = None) -> None:
    """Worker initializer: share the cores between the worker processes; die with the parent.

    Loads numpy's and scipy's BLAS, then caps every native thread pool threadpoolctl knows
    (BLAS, OpenMP) and numba's (the simulator runs its scenarios in parallel threads), and
    starts the watchdog thread that ends the worker when ``parent_pid`` is gone.
    """
    global _LIMITS
    import numba
    import numpy  # noqa: F401 - load BLAS before limiting it
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    # numba first: starting its threading layer may load an OpenMP runtime
    numba.set_num_threads(max(1, min(int(n_threads), numba.config.NUMBA_NUM_THREADS)))
    _LIMITS = threadpool_limits(limits=int(n_threads))
    if parent_pid is not None:
        threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True,
                         name="rtverify-parent-watchdog").start()


def _client(scheduler):
    from dask.distributed import Client
    if isinstance(scheduler, str):
        return connect_scheduler(scheduler), True
    if isinstance(scheduler, Client):
        return scheduler, False
    raise TypeError("`scheduler` must be a Dask scheduler address (str) or a "
                    f"dask.distributed.Client, got {type(scheduler).__name__}")


def executor_slots(jobs: int | None, scheduler=None) -> int:
    """How many chunks can run at once: Dask worker threads, or local ``jobs``."""
    if scheduler is not None:
        client, own = _client(scheduler)
        try:
            return max(1, sum(client.nthreads().values()))
        finally:
            if own:
                client.close()
    return default_jobs() if jobs is None else int(jobs)


def _new_pool(workers: int) -> ProcessPoolExecutor:
    ctx = multiprocessing.get_context("spawn")
    threads = max(1, default_jobs() // workers)
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_limit_threads,
                               initargs=(threads, os.getpid()))


#: Pools shared by the maps inside ``shared_workers`` blocks, by number of local jobs.
_SHARED: dict[int, ProcessPoolExecutor] = {}


@contextlib.contextmanager
def shared_workers(jobs: int | None = None):
    """Within the block, every local ``map_unordered`` with this many ``jobs`` (default all
    cores) uses one pool of worker processes, started once, instead of one pool per map
    (each worker start imports numpy, scipy, numba, cvxpy: seconds of CPU). The work and its
    results are the same; the pool is shut down at the end of the block. Nested blocks and
    ``jobs == 1`` reuse what exists / run in this process as before."""
    jobs = default_jobs() if jobs is None else int(jobs)
    if jobs <= 1 or jobs in _SHARED:
        yield
        return
    _SHARED[jobs] = pool = _new_pool(jobs)
    try:
        yield
    finally:
        if _SHARED.get(jobs) is pool:
            del _SHARED[jobs]
        pool.shutdown(wait=True)


def map_unordered(fn: Callable, items: Sequence, *, args: tuple = (), jobs: int | None = None,
                  scheduler=None) -> Iterator[tuple[int, object]]:
    """Yield ``(index, fn(items[index], *args))`` as the calls finish.

    Parameters
    ----------
    fn : callable
        Top-level (picklable) function.
    items : sequence
    args : tuple
        Extra positional arguments (picklable).
    jobs : int, optional
        Local worker processes; default all cores; 1 runs in this process.
    scheduler : str or dask.distributed.Client, optional
        Run on this Dask cluster instead (address like ``"tcp://host:8786"``).
    """
    items = list(items)
    if not items:
        return
    if scheduler is not None:
        from dask.distributed import as_completed
        client, own = _client(scheduler)
        try:
            futures = [client.submit(fn, it, *args, pure=False) for it in items]
            index = {f.key: i for i, f in enumerate(futures)}
            for fut in as_completed(futures, loop=client.loop):
                yield index[fut.key], fut.result()
        finally:
            if own:
                client.close()
        return
    jobs = default_jobs() if jobs is None else int(jobs)
    if jobs < 1:
        raise ValueError(f"`jobs` must be >= 1, got {jobs}")
    if jobs == 1 or len(items) == 1:
        for i, it in enumerate(items):
            yield i, fn(it, *args)
        return
    shared = _SHARED.get(jobs)
    if shared is not None:
        pool = shared
    else:
        workers = min(jobs, len(items))
        pool = _new_pool(workers)
    finished = False
    try:
        pending = {pool.submit(fn, it, *args): i for i, it in enumerate(items)}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                i = pending.pop(f)
                yield i, f.result()
        finished = True
    finally:
        if finished:
            if shared is None:
                pool.shutdown(wait=True)
        else:
            if shared is not None:
                _SHARED.pop(jobs, None)      # the block goes on with a fresh pool, if any
            # interrupted (Ctrl-C, an error, or the consumer stopped): do not wait for the
            # chunks in flight; their results were never stored, so nothing is lost
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
