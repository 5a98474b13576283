"""The records of the wave models (`wavecat.waves`): a seeded realisation that advances over any step.

`WaveRecord` is what every record does (advance, rate, acceleration, state); `SpectralRecord` is the
spectral sea's, a random-phase sum exact at any time. `wavecat.waves` re-exports both.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

__all__ = ["WaveRecord", "SpectralRecord"]


class WaveRecord(ABC):
    """One seeded realisation of a wave model: time ``t`` [s], elevation ``w`` [m] at the pontoon."""

    t: float
    w: float

    @abstractmethod
    def advance(self, h: float, n: int = 1) -> np.ndarray:
        """Advance n steps of size h; return the n new elevations w(t + h), ..., w(t + n h)."""

    @abstractmethod
    def rate(self, t: float | None = None) -> float:
        """dw/dt [m/s] at time t (default: now)."""

    def acceleration(self, t: float | None = None) -> float:
        """d²w/dt² [m/s²] at time t (default: now): the surface's vertical acceleration, which drives the floating
        pontoon's diffraction force (`wavecat.pontoon.WaterPontoon`). 0 for a record without one: eq (3)'s
        process is not differentiable (its rate is white noise), so that force exists only in a spectral sea."""
        return 0.0

    @abstractmethod
    def get_state(self) -> dict[str, Any]:
        """The whole state as a JSON-safe dict."""

    @abstractmethod
    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from `get_state`."""


class SpectralRecord(WaveRecord):
    """w(t) = sum_i a_i cos(we_i t + phase_i): exact at any time, its state is the time."""

    CHUNK = 4096  #: samples per block of `advance` (bounds the memory of a long block)

    def __init__(self, we: np.ndarray, amplitude: np.ndarray, phase: np.ndarray):
        self.we, self.amplitude, self.phase = (np.asarray(a, dtype=float) for a in (we, amplitude, phase))
        self._curvature = -self.amplitude * self.we * self.we  # w'' = cos(...) @ this
        self._last: tuple[float, np.ndarray] | None = None  # (t, cos(we t + phase)) of the last single time
        self.t = 0.0
        self.w = float(self.at(np.array([0.0]))[0])

    def at(self, t) -> np.ndarray:
        """The elevation at the times t [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty(t.shape)
        for i in range(0, t.size, self.CHUNK):
            tt = t[i : i + self.CHUNK]
            c = np.cos(np.outer(tt, self.we) + self.phase)
            out[i : i + self.CHUNK] = c @ self.amplitude
        if t.size == 1:  # a step's own time: `acceleration` reuses its cosines
            self._last = (float(t[0]), c[0])
        return out

    def rate(self, t: float | None = None) -> float:
        """The exact dw/dt [m/s] at time t (default: now)."""
        t = self.t if t is None else float(t)
        return float(-np.sin(self.we * t + self.phase) @ (self.amplitude * self.we))

    def acceleration(self, t: float | None = None) -> float:
        """The exact d²w/dt² [m/s²] at time t (default: now), met at the encounter frequencies."""
        t = self.t if t is None else float(t)
        if self._last is not None and self._last[0] == t:
            return float(self._last[1] @ self._curvature)
        return float(np.cos(np.outer([t], self.we) + self.phase)[0] @ self._curvature)

    def advance(self, h: float, n: int = 1) -> np.ndarray:
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step h = {h!r} s is invalid: must be a finite number in (0, inf)")
        if n == 1:  # a co-simulation's step: one time, its cosines kept for `acceleration`
            t = self.t + h
            c = np.cos(self.we * t + self.phase)
            self._last = (t, c)
            out = np.array([c @ self.amplitude])
        else:
            out = self.at(self.t + h * np.arange(1, n + 1))
        self.t += n * h
        self.w = float(out[-1])
        return out

    def get_state(self) -> dict[str, Any]:
        return {"t": self.t, "w": self.w}

    def set_state(self, state: dict[str, Any]) -> None:
        self.t, self.w = float(state["t"]), float(state["w"])
