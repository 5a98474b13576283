"""Local worker processes: how they start and end, and `map_tasks`, which runs independent tasks on them.

A worker is forked, runs numpy's BLAS on one thread (`one_blas_thread`), ignores SIGINT (Ctrl-C is its
parent's), gets SIGTERM when its parent dies (Linux's parent-death signal, so that none outlives a killed
run holding its output), and removes its FMU extractions on SIGTERM. The GA's `executors.Executor` and the
studies' `map_tasks` (the rows of a sea-state table, a comparison's two runs, the lag study's valves, the
headings' studies) start theirs here. The command line's own process, on SIGTERM, unwinds as on Ctrl-C
(`sigterm_unwinds`: `Terminated`), so that it too closes its instances and removes its extractions.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from contextlib import contextmanager
from multiprocessing.connection import wait as wait_ready
from typing import Any

from wavecat.params import InvalidValue

from ..cosim import RUN_PROGRESS

__all__ = ["MAX_WORKERS", "Terminated", "check_workers", "map_tasks", "one_blas_thread", "sigterm_unwinds",
           "start_pool", "stop_pool", "stop_workers"]  # fmt: skip

MAX_WORKERS = 256
"""The most local worker processes (each holds its own FMU instances)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM (a `kill`, a CI job's timeout, a service stopped) in the main process: the run unwinds as on a
    second Ctrl-C: its instances are closed, its extractions and workers removed, a GA's last checkpoint kept."""


@contextmanager
def sigterm_unwinds() -> Iterator[None]:
    """While active (in the main thread), SIGTERM raises `Terminated` in the main thread; the handler before is
    restored after. Python's default on SIGTERM is to die at once, leaving every FMU extraction behind."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _raise(signum, frame):
        raise Terminated

    old = signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def check_workers(workers: int) -> None:
    """`workers` is a whole number of processes in [1, `MAX_WORKERS`], or `InvalidValue`."""
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise InvalidValue("workers", workers, f"an integer in [1, {MAX_WORKERS}]")


def start_pool(workers: int, progress=None) -> ProcessPoolExecutor:
    """A pool of `workers` forked worker processes (see the module docstring); `progress`: their runs' hook."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=_worker_init, initargs=(os.getpid(), progress))  # fmt: skip


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """End `pool` now: its workers stopped (`stop_workers`), its pending tasks cancelled."""
    stop_workers(list(getattr(pool, "_processes", {}).values()))
    pool.shutdown(wait=False, cancel_futures=True)


def _worker_init(parent: int | None = None, progress=None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, _terminate_worker)
    _die_with_parent(parent)
    RUN_PROGRESS.set(progress)


def map_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int = 1) -> list:
    """``[fn(t) for t in tasks]``, on up to `workers` local processes (fork) when there are several tasks.

    The results are in the order of `tasks` and do not depend on `workers`: every task is a whole
    co-simulation (or a study) that depends on its arguments alone. `fn` is a module-level function and
    its tasks and results pickle (they cross a pipe). Workers are the GA's (one BLAS thread, SIGINT
    ignored, ended with their parent); a run's progress reaches the log as plain lines from each worker
    (`RunBars.in_worker`). An error or Ctrl-C in the parent stops the workers at once (they remove their
    FMU extractions) and is raised; a task's own error is raised as it came.
    """
    check_workers(workers)
    tasks = list(tasks)
    if workers == 1 or len(tasks) < 2:
        return [fn(t) for t in tasks]
    hook = RUN_PROGRESS.get()
    pool = start_pool(min(workers, len(tasks)), getattr(hook, "in_worker", lambda: hook)())
    try:
        futures = [pool.submit(fn, t) for t in tasks]
        wait(futures, return_when=FIRST_EXCEPTION)  # the first error, not the first task's end
        failed = next((f for f in futures if f.done() and f.exception() is not None), None)
        if failed is not None:
            raise failed.exception()
        out = [f.result() for f in futures]
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown()
    return out


def _terminate_worker(*_) -> None:
    """SIGTERM in a worker (its parent died, or the pool ends): remove the FMU extractions, then exit at once."""
    from ..cosim import remove_extractions

    remove_extractions()
    os._exit(1)


def _die_with_parent(parent: int | None) -> None:
    """Linux: SIGTERM when the parent dies (even by SIGKILL), so no worker outlives it holding its output."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the pool's own shutdown is all there is
        return
    if parent is not None and os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)
    one_blas_thread()  # for the life of the worker process


def stop_workers(procs: list, grace: float = 2.0) -> None:
    """Stop a stuck pool's workers: SIGTERM (they remove their FMU extractions), then SIGKILL those that hang.

    A worker's end is read from its sentinel, never from `join`: the pool's manager thread reaps the
    workers of a broken pool itself, and a second `waitpid` on a reaped child reports it as running.
    """
    for stop in ("terminate", "kill"):
        for proc in procs:  # a worker not yet exited is not reaped either: its pid is still its own
            getattr(proc, stop)()
        ends = time.monotonic() + grace
        while procs and time.monotonic() < ends:
            ended = wait_ready([p.sentinel for p in procs], timeout=max(0.0, ends - time.monotonic()))
            procs = [p for p in procs if p.sentinel not in ended]
        if not procs:
            return


def one_blas_thread():
    """A context in which numpy's BLAS (OpenBLAS) uses one thread.

    The FMUs call numpy on 4x4 matrices every step; an idle OpenBLAS pool per process spins on
    the cores, so that two worker processes on two cores each ran 1.7x slower than one alone
    (measured: 2 workers gave 0.9x the speed of 1; with one BLAS thread, 1.96x).
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")
