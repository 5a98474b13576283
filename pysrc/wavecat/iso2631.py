"""ISO 2631-1:1997 frequency weightings Wk and Wf as the standard's filters, and their exact sampled form.

Annex A of ISO 2631-1 defines each weighting as the product of four analogue filters (s = j 2 pi f,
w_i = 2 pi f_i)::

    band limiting      H_h = s² / (s² + w1 s / Q1 + w1²)           high pass, Q1 = 1/sqrt(2)
                       H_l = w2² / (s² + w2 s / Q2 + w2²)          low pass,  Q2 = 1/sqrt(2)
    a-v transition     H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s² / w4²)
    upward step        H_s = (s² + w5 s / Q5 + w5²) / (s² + w6 s / Q6 + w6²)

=====  ======  ======  ======  ======  ====  ======  ====  ======  ====
       f1      f2      f3      f4      Q4    f5      Q5    f6      Q6
=====  ======  ======  ======  ======  ====  ======  ====  ======  ====
Wk     0.4     100     12.5    12.5    0.63  2.37    0.91  3.35    0.91
Wf     0.08    0.63    inf     0.25    0.86  0.0625  0.80  0.1     0.80
=====  ======  ======  ======  ======  ====  ======  ====  ======  ====

Wk weights vertical (z-axis) acceleration for health and comfort, Wf for motion sickness. A
`Weighting` holds that filter as a state-space system (the four second-order blocks in series,
order 8; strictly proper) and samples it **exactly** for a held input: with the acceleration constant over each
step of length h (what a co-simulation master hands an FMU), x[k+1] = Ad x[k] + Bd a[k] with
Ad = e^(A h) (zero-order-hold equivalent), any h, and the state says everything (`Weighting.step`
for an FMU, `Weighting.apply` for a record). The sampled response equals the analogue one at the
sample times for a staircase input; for a smooth acceleration sampled at 1 ms its magnitude is
within 0.1 % of |H(j 2 pi f)| up to 20 Hz (tests/physics/test_comfort.py).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from .params import InvalidValue

__all__ = ["WeightingSpec", "WK", "WF", "WEIGHTINGS", "Weighting", "weighting"]


_ZOH_CACHE = 8  #: step sizes whose exact step a Weighting keeps (oldest dropped first)


class WeightingSpec(NamedTuple):
    """The parameters of one weighting of ISO 2631-1 Table A.2 (frequencies in Hz)."""

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    Q4: float
    f5: float
    Q5: float
    f6: float
    Q6: float


WK = WeightingSpec("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91)
"""Vertical acceleration, health and comfort (ISO 2631-1 Table A.2)."""
WF = WeightingSpec("Wf", 0.08, 0.63, math.inf, 0.25, 0.86, 0.0625, 0.80, 0.1, 0.80)
"""Motion sickness (ISO 2631-1 Table A.2)."""
WEIGHTINGS = {"Wk": WK, "Wf": WF}


def _sections(spec: WeightingSpec) -> list[tuple[list[float], list[float]]]:
    """The four filters as (numerator [b0, b1, b2], denominator [1, a1, a2]) in s, highest power first."""
    w1, w2, w4, w5, w6 = (2 * math.pi * f for f in (spec.f1, spec.f2, spec.f4, spec.f5, spec.f6))
    q = 1.0 / math.sqrt(2.0)
    w3_inv = 1.0 / (2 * math.pi * spec.f3) if math.isfinite(spec.f3) else 0.0
    return [
        ([1.0, 0.0, 0.0], [1.0, w1 / q, w1**2]),  # band limiting: high pass
        ([0.0, 0.0, w2**2], [1.0, w2 / q, w2**2]),  # band limiting: low pass
        ([0.0, w4**2 * w3_inv, w4**2], [1.0, w4 / spec.Q4, w4**2]),  # a-v transition
        ([1.0, w5 / spec.Q5, w5**2], [1.0, w6 / spec.Q6, w6**2]),  # upward step
    ]


def _polys(spec: WeightingSpec) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of H(s) (highest power first), the product of the four filters."""
    num, den = np.array([1.0]), np.array([1.0])
    for n, d in _sections(spec):
        num, den = np.polymul(num, n), np.polymul(den, d)
    return num, den


def _state_space(spec: WeightingSpec):
    """(A, B, C, D) of the four filters in series, each a controllable-form second-order block."""
    A = np.zeros((0, 0))
    B, C, D = np.zeros((0, 1)), np.zeros((1, 0)), 1.0
    for (b0, b1, b2), (_, a1, a2) in _sections(spec):
        A2 = np.array([[0.0, 1.0], [-a2, -a1]])
        B2 = np.array([[0.0], [1.0]])
        C2 = np.array([[b2 - b0 * a2, b1 - b0 * a1]])
        D2 = b0
        n = A.shape[0]
        A = np.block([[A, np.zeros((n, 2))], [B2 @ C, A2]])
        B = np.vstack([B, B2 * D])
        C = np.hstack([D2 * C, C2])
        D = D2 * D
    return A, B, C, D


class Weighting:
    """One ISO 2631-1 weighting: its response, and its exact zero-order-hold sampled form.

    Parameters
    ----------
    spec : WeightingSpec
        `WK` or `WF` (or another row of the same form).
    """

    def __init__(self, spec: WeightingSpec):
        self.spec = spec
        num, den = _polys(spec)
        self.num, self.den = num, den
        A, B, C, D = _state_space(spec)
        if D != 0.0:
            raise ValueError(f"{spec.name} is expected to be strictly proper")
        self.A, self.B, self.C = A, B, C
        self.order = A.shape[0]
        self._zoh: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def response(self, f) -> np.ndarray:
        """|H(j 2 pi f)|, the weighting factor at frequencies f [Hz]."""
        s = 2j * math.pi * np.asarray(f, dtype=float)
        return np.abs(np.polyval(self.num, s) / np.polyval(self.den, s))

    def zoh(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, Bd) = (e^(A h), int_0^h e^(A t) dt B): the exact step of the state under a held input."""
        if not (math.isfinite(h) and h > 0.0):
            raise InvalidValue("step h", h, "a finite number in (0, inf)", "s")
        got = self._zoh.get(h)
        if got is None:
            n = self.order
            M = np.zeros((n + 1, n + 1))
            M[:n, :n], M[:n, n] = self.A * h, self.B[:, 0] * h
            E = scipy.linalg.expm(M)
            if len(self._zoh) >= _ZOH_CACHE:  # a host that varies its step would grow it without bound
                self._zoh.pop(next(iter(self._zoh)))
            got = self._zoh[h] = (E[:n, :n], E[:n, n].copy())
        return got

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.order)

    def step(self, x: np.ndarray, a: float, h: float) -> np.ndarray:
        """The state after a step h with the input held at a (the output is ``C @ x``)."""
        Ad, Bd = self.zoh(h)
        return Ad @ x + Bd * a

    def output(self, x: np.ndarray) -> float:
        return float(self.C[0] @ x)

    def apply(self, a, dt: float) -> np.ndarray:
        """The weighted record of a record a[k] sampled every dt (each sample held for dt, zero start).

        Returns y[k] = C x[k], the output at the sample times: y[0] = 0, and y[k] responds to
        a[0..k-1].
        """
        a = np.asarray(a, dtype=float)
        Ad, Bd = self.zoh(dt)
        f_mid = 2 * math.pi * math.sqrt(self.spec.f1 * min(self.spec.f2, 0.25 / dt)) * dt  # inside the band
        sos = _discrete_sos(Ad, Bd, self.C[0], f_mid)
        from scipy import signal  # on first use: 1.8 s of imports a command that filters nothing does not pay

        y = signal.sosfilt(sos, a)  # y[k] = C x[k+1]
        return np.concatenate([[0.0], y[:-1]])


def _discrete_sos(Ad: np.ndarray, Bd: np.ndarray, C: np.ndarray, f_match: float) -> np.ndarray:
    """Second-order sections of u[k] -> y[k] = C x[k+1], x[k+1] = Ad x[k] + Bd u[k].

    Poles are the eigenvalues of Ad and zeros the finite invariant zeros of (Ad, Bd, C Ad, C Bd)
    (a generalised eigenvalue problem): both accurate where the transfer-function route
    (`scipy.signal.ss2zpk`, via polynomial roots) puts the poles of 0.06 Hz modes sampled at
    100 Hz outside the unit circle. The gain matches the state-space response at f_match [rad/sample].
    """
    n = Ad.shape[0]
    Cd, Dd = C @ Ad, float(C @ Bd)
    M = np.block([[Ad, Bd[:, None]], [Cd[None, :], np.array([[Dd]])]])
    N = np.zeros((n + 1, n + 1))
    N[:n, :n] = np.eye(n)
    zeros = scipy.linalg.eigvals(M, N)
    zeros = zeros[np.isfinite(zeros)]
    zeros = zeros[np.abs(zeros) < 1e8]
    poles = np.linalg.eigvals(Ad)
    z0 = np.exp(1j * f_match)
    h_ss = Cd @ np.linalg.solve(z0 * np.eye(n) - Ad, Bd) + Dd
    h_zp = np.prod(z0 - zeros) / np.prod(z0 - poles)
    k = float(np.real(h_ss / h_zp))
    from scipy import signal  # on first use, as in `filter`

    return signal.zpk2sos(zeros, poles, k)


@functools.lru_cache(maxsize=4)
def weighting(name: str) -> Weighting:
    """The weighting ``"Wk"`` or ``"Wf"`` (built once)."""
    if name not in WEIGHTINGS:
        raise InvalidValue("weighting", name, f"one of {', '.join(WEIGHTINGS)}")
    return Weighting(WEIGHTINGS[name])
