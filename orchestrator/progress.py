"""Progress bars of the long phases of a command (tqdm, on stderr).

Every co-simulation a command runs (`wavecat.orchestrator.cosim.Simulation.run`) reports its
steps to `RUN_PROGRESS`; `run_progress` puts a bar there for the duration of a command: one bar per
co-simulation, named after its system, with the rate and an estimate of the time left, gone when
the run ends. When stderr is not a terminal (a log file, CI), a run that lasts gets a plain line
instead every `LINE_EVERY` seconds (``$WAVECAT_PROGRESS_EVERY``) and one when it ends, so that a log
shows what a long phase is doing; short runs (a GA's candidates) print nothing. ``--progress`` forces
the bars, ``--quiet`` silences both.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time

from .cosim import RUN_PROGRESS

__all__ = ["LINE_EVERY", "RunBars", "run_progress"]

LINE_EVERY = 30.0
"""Seconds between two plain progress lines of one run when stderr is not a terminal."""


class RunBars:
    """``progress(name, done, total)`` for `RUN_PROGRESS`: a tqdm bar per run, or plain lines into a log.

    Parameters
    ----------
    enabled : bool or None
        True: bars always; False: nothing; None: bars when stderr is a terminal, plain lines otherwise.
    file : text stream
        Where the bars go (default stderr).
    every : float, optional
        Seconds between two plain lines of one run (default ``$WAVECAT_PROGRESS_EVERY`` or `LINE_EVERY`).
    clock : callable
        The time in seconds (`time.monotonic`).
    """

    def __init__(self, enabled: bool | None = None, file=None, every: float | None = None, clock=time.monotonic):
        self.file = sys.stderr if file is None else file
        tty = self.file.isatty()
        self.enabled = tty if enabled is None else bool(enabled)
        self.lines = enabled is None and not tty
        self.every = float(os.environ.get("WAVECAT_PROGRESS_EVERY", LINE_EVERY)) if every is None else float(every)
        self._clock = clock
        self._bar, self._key, self._done = None, None, 0
        self._started = self._said = 0.0
        self._spoke = False
        self.worker = False  #: a worker process's lines name it (`in_worker`)

    def __call__(self, name: str, done: int, total: int) -> None:
        if self.lines:
            self._line(name, done, total)
            return
        if not self.enabled:
            return
        from tqdm import tqdm

        key = (name, total)
        if self._bar is None or key != self._key or done < self._done:  # a new run
            self.close()
            self._bar = tqdm(total=total, desc=f"co-simulating {name}", unit="step", unit_scale=True, leave=False,
                             file=self.file, dynamic_ncols=True, mininterval=0.5)  # fmt: skip
            self._key, self._done = key, 0
        self._bar.update(done - self._done)
        self._done = done
        if done >= total:
            self.close()

    def _line(self, name: str, done: int, total: int) -> None:
        now, key = self._clock(), (name, total)
        if key != self._key or done < self._done:  # a new run
            self._key, self._started, self._said, self._spoke = key, now, now, False
        self._done = done
        finished = done >= total
        if now - self._said >= self.every or (finished and self._spoke):
            seconds = now - self._started
            if finished:
                text = f"co-simulated {name}: {total} steps in {seconds:.0f} s"
            else:
                left = seconds * (total - done) / done if done else float("nan")
                text = (f"co-simulating {name}: {100 * done / total:.0f} % ({done}/{total} steps, {seconds:.0f} s, "
                        f"about {left:.0f} s left)")  # fmt: skip
            if self.worker:
                text = f"[worker {os.getpid()}] {text}"
            print(text, file=self.file, flush=True)
            self._said, self._spoke = now, True
        if finished:
            self._key = None

    def in_worker(self) -> RunBars | None:
        """What a worker process reports its runs with (`studies.executors.map_tasks`): plain lines, each naming
        the worker (bars of several processes would overwrite each other on one terminal); None when silenced."""
        if not (self.enabled or self.lines):
            return None
        worker = RunBars(False, self.file, self.every, self._clock)
        worker.lines, worker.worker = True, True
        return worker

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self._bar, self._key, self._done = None, None, 0


@contextlib.contextmanager
def run_progress(enabled: bool | None = None, file=None):
    """A context in which every co-simulation shows a `RunBars` bar (see the module docstring)."""
    bars = RunBars(enabled, file)
    token = RUN_PROGRESS.set(bars)
    try:
        yield bars
    finally:
        RUN_PROGRESS.reset(token)
        bars.close()
