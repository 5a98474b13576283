"""Where the GA's candidates are evaluated: in process, local worker processes, or a Dask cluster.

In process (``workers=1``), local processes (``workers=N``, fork), or a Dask distributed cluster
(``scheduler="tcp://HOST:PORT"``). A worker builds its backend once, on its first chunk of
candidates (for ``cosim``: extracts and instantiates the FMUs), keeps it for the whole run and
resets the FMUs between candidates. Results do not depend on the executor. Workers run with one
BLAS thread, ignore SIGINT (Ctrl-C is the parent's: `Interrupted`), end with their parent, and
remove their FMU extractions on SIGTERM.
"""

from __future__ import annotations

import ctypes
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing.connection import wait as wait_ready

import numpy as np

from wavecat.params import InvalidValue

from ..cosim import RunFailed
from .cosim_fitness import FitnessSpec, close_backends, evaluate_chunk, one_blas_thread

__all__ = ["ANALYTIC_SECONDS", "GRACE", "MAX_WORKERS", "Executor", "Interrupted", "Sigint", "Stuck", "batch_deadline"]


class Interrupted(Exception):
    """Ctrl-C during a run: the last checkpoint is kept."""


class Stuck(RunFailed):
    """A batch of candidates whose workers did not answer within the batch's deadline (a worker hung,
    or a Dask worker was lost without its future failing). The running generation is abandoned; the
    checkpoint of the last finished one is kept."""


GRACE = 120.0
"""[s] Added to every batch's deadline: start-up of the workers' backends (FMU extraction), scheduling."""
ANALYTIC_SECONDS = 10.0
"""[s] The deadline's allowance per candidate of the analytic fitness (which takes milliseconds)."""


def batch_deadline(spec: FitnessSpec, chunks: int, chunk_size: int, workers: int) -> float:
    """How long a batch may take [s]: every chunk's candidates at their co-simulation timeout, in the rounds
    that `workers` need for `chunks`, plus `GRACE`. A candidate's own co-simulation stops at its timeout,
    so only a stuck or lost worker can exceed it."""
    per = spec.cosim.timeout if spec.cosim is not None else ANALYTIC_SECONDS
    return math.ceil(chunks / max(1, workers)) * chunk_size * per + GRACE


class Sigint:
    """While active, the first Ctrl-C only sets a flag (checked between candidates), the second raises."""

    def __init__(self):
        self.flag = threading.Event()
        self._old = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._old = signal.getsignal(signal.SIGINT)
            signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.flag.is_set():
            raise KeyboardInterrupt
        self.flag.set()
        print("\ninterrupt: stopping after the running candidates (Ctrl-C again to abort)", file=sys.stderr)

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)

    def check(self) -> None:
        if self.flag.is_set():
            raise Interrupted


MAX_WORKERS = 256
"""The most local worker processes (each holds its own FMU instances)."""


def _worker_init(parent: int | None = None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, _terminate_worker)
    _die_with_parent(parent)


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


def _stop_workers(procs: list, grace: float = 2.0) -> None:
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


class Executor:
    """Evaluates a batch of candidates in chunks, in order, on one of three kinds of workers."""

    def __init__(self, workers: int = 1, scheduler: str | None = None):
        if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
            raise InvalidValue("workers", workers, f"an integer in [1, {MAX_WORKERS}]")
        self.workers, self.scheduler = workers, scheduler
        self.pool = self.client = None
        self._stuck = False  #: a batch ran out of time: the pool's workers are stopped, not joined
        if scheduler is not None:
            try:
                from distributed import Client
            except ImportError:
                raise ValueError("--scheduler needs the 'distributed' package: pip install 'wavecat[dask]'") from None
            try:
                self.client = Client(scheduler, timeout="10s", set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"scheduler = {scheduler!r}: cannot connect ({exc})") from None
            self.workers = max(1, sum(self.client.nthreads().values()))
        elif workers > 1:
            ctx = multiprocessing.get_context("fork")
            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                            initargs=(os.getpid(),))  # fmt: skip

    def evaluate(self, spec: FitnessSpec, E: np.ndarray, sigint: Sigint, on_done: Callable[[int], None],
                 deadline: float | None = None) -> list:  # fmt: skip
        """The evaluations of the rows of E, in order; `on_done(n)` after every n finished.

        With workers, the batch must finish within `deadline` seconds (default `batch_deadline`),
        or `Stuck` is raised and the workers are stopped.
        """
        m = E.shape[0]
        if self.pool is None and self.client is None:
            out = []
            for row in E:
                sigint.check()
                out += evaluate_chunk(spec, row[None, :])
                on_done(1)
            return out
        size = max(1, math.ceil(m / (4 * self.workers)))
        chunks = [E[i : i + size] for i in range(0, m, size)]
        if self.client is not None:
            futures = [self.client.submit(evaluate_chunk, spec, c, pure=False) for c in chunks]
        else:
            futures = [self.pool.submit(evaluate_chunk, spec, c) for c in chunks]
        index = {id(f): i for i, f in enumerate(futures)}
        results: list = [None] * len(chunks)
        pending = set(futures)
        limit = deadline if deadline is not None else batch_deadline(spec, len(chunks), size, self.workers)
        ends = time.monotonic() + limit
        try:
            while pending:
                if time.monotonic() > ends:
                    self._stuck = True
                    raise Stuck("a generation", f"{len(pending)} of {len(chunks)} chunks of candidates did not come "
                                f"back within {limit:.0f} s: a worker is stuck or lost (the checkpoint of the last "
                                "finished generation is kept)")  # fmt: skip
                if self.client is not None:  # Dask futures: poll (no default client to wait on)
                    done = {f for f in pending if f.done()}
                    if not done:
                        time.sleep(0.02)
                else:
                    done, _ = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for f in done:
                    results[index[id(f)]] = f.result()
                    on_done(len(chunks[index[id(f)]]))
                pending -= set(done)
                sigint.check()
        except BaseException:
            if not (self._stuck and self.pool is not None):  # a broken pool fails its own futures (`close`)
                for f in pending:
                    f.cancel()
            raise
        return [ev for chunk in results for ev in chunk]

    def close(self) -> None:
        if self.pool is not None:
            if self._stuck:
                _stop_workers(list(getattr(self.pool, "_processes", {}).values()))
            self.pool.shutdown(wait=not self._stuck, cancel_futures=not self._stuck)
            self.pool = None
        if self.client is not None:
            self.client.close()
            self.client = None
        close_backends()
