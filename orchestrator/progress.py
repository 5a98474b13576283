"""Progress bars of the long phases of a command (tqdm, on stderr).

Every co-simulation a command runs (`wavecat.orchestrator.cosim.Simulation.run`) reports its
steps to `RUN_PROGRESS`; `run_progress` puts a bar there for the duration of a command: one bar per
co-simulation, named after its system, with the rate and an estimate of the time left, gone when
the run ends. Off when stderr is not a terminal (a log file, CI) unless forced on, and off with
``--quiet``.
"""

from __future__ import annotations

import contextlib
import sys

from .cosim import RUN_PROGRESS

__all__ = ["RunBars", "run_progress"]


class RunBars:
    """``progress(name, done, total)`` for `RUN_PROGRESS`: a tqdm bar per run.

    Parameters
    ----------
    enabled : bool or None
        True: always; False: never; None: when stderr is a terminal.
    file : text stream
        Where the bars go (default stderr).
    """

    def __init__(self, enabled: bool | None = None, file=None):
        self.file = sys.stderr if file is None else file
        self.enabled = self.file.isatty() if enabled is None else bool(enabled)
        self._bar, self._key, self._done = None, None, 0

    def __call__(self, name: str, done: int, total: int) -> None:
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
