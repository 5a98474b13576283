"""The wave elevation as filtered white noise: eq (3).

Eq (3), read with the square root on the constant intensity (see docs/paper-notes.md)::

    w'(t) = -2 pi f0 w(t) + 2 pi sqrt(G0 v) omega(t),    E[omega(t) omega(s)] = delta(t - s)

This is an Ornstein-Uhlenbeck process with rate a = 2 pi f0 and diffusion g = 2 pi sqrt(G0 v).
Its exact discretisation over any step h (no step-size restriction, variance-preserving)::

    w[k+1] = phi w[k] + sigma_h xi[k],   phi = exp(-a h),   sigma_h^2 = g^2 (1 - phi^2) / (2 a)

with xi[k] independent standard normals, so the stationary variance pi G0 v / f0 is reproduced
exactly at every step size. `WaveGenerator` draws xi from a seeded NumPy PCG64 generator, one
number per step, so a series is reproducible bit for bit (for a given NumPy version) whether it
is drawn step by step or in blocks, and its full state (w and the generator) can be saved and
restored.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.signal

from .params import WaveParams

__all__ = ["wave_rate", "wave_diffusion", "stationary_variance", "step_coefficients", "WaveGenerator"]


def wave_rate(wave: WaveParams) -> float:
    """a = 2 pi f0 [1/s], the decay rate of eq (3)."""
    return 2.0 * math.pi * wave.f0


def wave_diffusion(wave: WaveParams) -> float:
    """g = 2 pi sqrt(G0 v) [m/sqrt(s)], the white-noise gain of eq (3)."""
    return 2.0 * math.pi * math.sqrt(wave.G0 * wave.v)


def stationary_variance(wave: WaveParams) -> float:
    """Var[w] = g^2 / (2 a) = pi G0 v / f0 [m^2]."""
    return math.pi * wave.G0 * wave.v / wave.f0


def step_coefficients(wave: WaveParams, h: float) -> tuple[float, float]:
    """Exact one-step coefficients (phi, sigma_h) of eq (3) for a step h > 0 [s]."""
    if not (math.isfinite(h) and h > 0.0):
        raise ValueError(f"step h = {h!r} s is invalid: must be a finite number in (0, inf)")
    a = wave_rate(wave)
    phi = math.exp(-a * h)
    # 1 - phi^2 = -expm1(-2 a h), accurate for small a h
    sigma = math.sqrt(stationary_variance(wave) * -math.expm1(-2.0 * a * h))
    return phi, sigma


class WaveGenerator:
    """Exact sampler of eq (3) with a seeded generator and a saveable state.

    Parameters
    ----------
    wave : WaveParams
        Eq (3) parameters.
    seed : int
        Seed of the PCG64 generator (non-negative).
    w0 : float, optional
        Initial elevation [m]. Default: drawn from the stationary distribution N(0, pi G0 v / f0)
        with the first number of the stream, so the process is stationary from t = 0.

    Examples
    --------
    >>> gen = WaveGenerator(WaveParams(), seed=1)
    >>> w = gen.advance(0.001, 1000)   # the next 1000 samples at 1 ms
    """

    def __init__(self, wave: WaveParams, seed: int, w0: float | None = None):
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed = {seed!r} is invalid: must be an integer in [0, inf)")
        self.wave = wave
        self.seed = int(seed)
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        if w0 is None:
            w0 = math.sqrt(stationary_variance(wave)) * float(self._rng.standard_normal())
        elif not math.isfinite(w0):
            raise ValueError(f"w0 = {w0!r} m is invalid: must be finite")
        self.w = float(w0)
        self._coef: dict[float, tuple[float, float]] = {}

    def advance(self, h: float, n: int = 1) -> np.ndarray:
        """Advance n steps of size h; return the n new samples w[k+1..k+n] (the last is `self.w`)."""
        coef = self._coef.get(h)
        if coef is None:
            coef = self._coef[h] = step_coefficients(self.wave, h)
        phi, sigma = coef
        xi = self._rng.standard_normal(n)
        if n == 1:
            out = np.array([phi * self.w + sigma * xi[0]])
        else:  # the same products and sum per sample: w[k+1] = phi w[k] + sigma xi[k]
            out, _ = scipy.signal.lfilter([sigma], [1.0, -phi], xi, zi=[phi * self.w])
        self.w = float(out[-1])
        return out

    def get_state(self) -> dict[str, Any]:
        """The whole state (elevation and generator) as a JSON-safe dict."""
        return {"w": self.w, "rng": self._rng.bit_generator.state}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from `get_state`."""
        self.w = float(state["w"])
        self._rng.bit_generator.state = state["rng"]
