"""Where the GA's candidates are evaluated: in process (``workers=1``), local processes (``workers=N``,
fork), or a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``). A worker builds its backend once,
on its first chunk of candidates (for ``cosim``: extracts and instantiates the FMUs), keeps it for the whole
run and resets the FMUs between candidates. Results do not depend on the executor. The local workers are
`processes`' (one BLAS thread; Ctrl-C is the parent's: `Interrupted`; they end with their parent).
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, wait

import numpy as np

from ..cosim import RunFailed
from .cosim_fitness import FitnessSpec, close_backends, evaluate_chunk
from .processes import MAX_WORKERS, check_workers, start_pool, stop_pool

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


class Executor:
    """Evaluates a batch of candidates in chunks, in order, on one of three kinds of workers."""

    def __init__(self, workers: int = 1, scheduler: str | None = None):
        check_workers(workers)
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
            self.pool = start_pool(workers)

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
            if self._stuck:  # its workers do not answer: stopped, not joined
                stop_pool(self.pool)
            else:
                self.pool.shutdown(cancel_futures=True)
            self.pool = None
        if self.client is not None:
            self.client.close()
            self.client = None
        close_backends()
