"""Time-domain simulation of eq (4) driven by the sampled wave, for cross-checks of `analysis`.

The wave w is drawn exactly at the sample times (`wavecat.waves.WaveGenerator`). The four
mechanical states xm = [zs', zu', zs, zu] follow eq (2) with w held constant over each step
(zero-order hold, the way a co-simulation master feeds a sampled input to a plant), and are
propagated by the exact ZOH discretisation::

    xm[k+1] = Phi xm[k] + Gamma w[k],   [[Phi, Gamma], [0, 1]] = expm([[Am, Aw], [0, 0]] h)

Feedback U = -K x is applied either

- ``"continuous"``: inside the continuous dynamics (Am -> Am - Bm Km, Aw -> Aw - Bm Kw), the
  system the Lyapunov analysis describes; or
- ``"zoh"``: sampled at t_k and held over the step, as a sampled-data controller running at the
  simulation step.

The only differences from the exact stationary statistics are the hold of w over a step and the
statistical error of a finite record. `long_run_rms` runs arbitrarily long records in bounded
memory and reports the standard error of each RMS by batch means: the pontoon mode is lightly
damped (decay time about 0.2 s), so the relative standard error is about 1.5 % at 600 s and
falls as 1/sqrt(duration).

The recursion is evaluated in blocks of `BLOCK` steps: within a block the zero-state response is
one matrix product with the block-Toeplitz impulse response (Phi^j Gamma), and only the block
start states are propagated sequentially. It is the same discrete system as the step-by-step
recursion, with a different order of floating-point summation (agreement to ~1e-14 relative).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .analysis import RmsResult, after_transient
from .plant import PlantModel, zoh_discretize
from .waves import WaveGenerator

__all__ = ["SimulationResult", "LongRunRms", "zoh_matrices", "propagate", "simulate", "long_run_rms"]

_FEEDBACK = ("continuous", "zoh")
BLOCK = 64
"""Steps per block of the vectorised recursion."""


class SimulationResult(NamedTuple):
    """Sampled trajectories at t_k = k h, k = 0..n."""

    time: np.ndarray  #: (n+1,) [s]
    x: np.ndarray  #: (n+1, 5) states [zs', zu', zs, zu, w]
    y: np.ndarray  #: (n+1, 3) outputs [zs'', zs - zu, zu - w]
    U: np.ndarray  #: (n+1,) control force [N]

    def rms(self, transient: float = 0.0) -> RmsResult:
        """RMS of the samples with t >= transient [s]."""
        keep = after_transient(self.time, transient)
        y = self.y[keep]
        r = np.sqrt(np.mean(y**2, axis=0))
        return RmsResult(float(r[0]), float(r[1]), float(r[2]), float(np.sqrt(np.mean(self.U[keep] ** 2))))


def zoh_matrices(plant: PlantModel, h: float, K: np.ndarray | None = None, feedback: str = "continuous"):
    """One-step matrices (Phi, Gamma) of the mechanical states with w held over a step h.

    Returns
    -------
    Phi : (4, 4) ndarray
    Gamma : (4,) ndarray
        xm[k+1] = Phi xm[k] + Gamma w[k], the feedback U = -K x included.
    """
    if feedback not in _FEEDBACK:
        raise ValueError(f"feedback = {feedback!r} is invalid: must be one of {_FEEDBACK}")
    A = np.asarray(plant.A)
    Am, Aw, Bm = A[:4, :4], A[:4, 4], np.asarray(plant.B)[:4, 0]
    Kv = np.zeros(5) if K is None else np.asarray(K, dtype=float).reshape(-1)
    Km, Kw = Kv[:4], Kv[4]
    if feedback == "continuous":
        return zoh_discretize(Am - np.outer(Bm, Km), Aw - Bm * Kw, h)
    Phi, G = zoh_discretize(Am, np.column_stack([Aw, Bm]), h)
    Gw, Gu = G[:, 0], G[:, 1]
    return Phi - np.outer(Gu, Km), Gw - Gu * Kw


def simulate(
    plant: PlantModel,
    wave_generator: WaveGenerator,
    *,
    step: float,
    n_steps: int,
    K: np.ndarray | None = None,
    feedback: str = "continuous",
    x0: np.ndarray | None = None,
) -> SimulationResult:
    """Simulate eq (4) for n_steps of size step, driven by the given wave generator.

    Parameters
    ----------
    plant : PlantModel
        Must have been built with the same `WaveParams` as the generator.
    wave_generator : WaveGenerator
        Supplies w[0] (its current value) and w[1..n]; it is advanced by n_steps.
    step : float
        Sample step h [s].
    n_steps : int
        Number of steps n.
    K : (1, 5) array_like, optional
        Feedback gain; None for the passive suspension.
    feedback : {"continuous", "zoh"}
        How U = -K x is applied (see module docstring).
    x0 : (4,) array_like, optional
        Initial mechanical state [zs', zu', zs, zu] (default zero).
    """
    n = int(n_steps)
    if n < 1:
        raise ValueError(f"n_steps = {n_steps!r} is invalid: must be an integer in [1, inf)")
    Phi, Gam = zoh_matrices(plant, step, K, feedback)
    w = np.empty(n + 1)
    w[0] = wave_generator.w
    w[1:] = wave_generator.advance(step, n)
    xm = np.empty((n + 1, 4))
    xm[0] = 0.0 if x0 is None else np.asarray(x0, dtype=float)
    xm[1:] = propagate(Phi, Gam, w[:-1], xm[0])
    X = np.column_stack([xm, w])
    U = np.zeros(n + 1) if K is None else -(X @ np.asarray(K, dtype=float).reshape(-1))
    y = X @ np.asarray(plant.C).T + np.outer(U, np.asarray(plant.D)[:, 0])  # y = C x + D U
    time = np.arange(n + 1) * step
    return SimulationResult(time=time, x=X, y=y, U=U)


def propagate(Phi: np.ndarray, Gam: np.ndarray, w: np.ndarray, x0: np.ndarray, block: int = BLOCK) -> np.ndarray:
    """States x[1..n] of x[k+1] = Phi x[k] + Gam w[k], k = 0..n-1, from x[0] = x0 (block evaluation)."""
    n, d, m = w.shape[0], Phi.shape[0], block
    P = np.empty((m + 1, d, d))
    P[0] = np.eye(d)
    for k in range(m):
        P[k + 1] = Phi @ P[k]
    imp = P[:m] @ Gam  # imp[k] = Phi^k Gam
    H = np.zeros((m, d, m))  # zero-state response of step i of a block to input j <= i
    for i in range(m):
        H[i, :, : i + 1] = imp[i::-1].T
    nb = -(-n // m)
    W = np.zeros(nb * m)
    W[:n] = w
    Z = (H.reshape(m * d, m) @ W.reshape(nb, m).T).T.reshape(nb, m, d)
    S = np.empty((nb, d))  # block start states
    s = np.asarray(x0, dtype=float).copy()
    Pm, last = P[m], Z[:, m - 1, :]
    for b in range(nb):
        S[b] = s
        s = Pm @ s + last[b]
    X = np.einsum("ikl,bl->bik", P[1:], S) + Z
    return X.reshape(nb * m, d)[:n]


class LongRunRms(NamedTuple):
    """Result of `long_run_rms`."""

    rms: RmsResult  #: RMS over the record (after the transient)
    rel_se: RmsResult  #: relative standard error of each RMS (batch means)
    duration: float  #: recorded duration after the transient [s]


def long_run_rms(
    plant: PlantModel,
    wave_generator: WaveGenerator,
    *,
    step: float,
    duration: float,
    K: np.ndarray | None = None,
    feedback: str = "continuous",
    transient: float = 5.0,
    batches: int = 40,
) -> LongRunRms:
    """Long-run time-domain RMS of y and U in bounded memory, with batch-means standard errors.

    Parameters
    ----------
    plant, wave_generator, step, K, feedback
        As in `simulate`.
    duration : float
        Recorded duration after the transient [s].
    transient : float
        Initial time discarded (the run starts from rest with a stationary wave) [s].
    batches : int
        Number of equal batches for the standard error (>= 2).
    """
    if batches < 2:
        raise ValueError(f"batches = {batches!r} is invalid: must be an integer in [2, inf)")
    n_skip = int(round(transient / step))
    per_batch = max(1, int(round(duration / step / batches)))
    x = np.zeros(4)

    def run(n: int) -> np.ndarray:
        """n more steps, continuing from the last state; samples at t_1..t_n of [y, U]."""
        nonlocal x
        r = simulate(plant, wave_generator, step=step, n_steps=n, K=K, feedback=feedback, x0=x)
        x = r.x[-1, :4]
        return np.column_stack([r.y[1:], r.U[1:]])

    if n_skip:
        run(n_skip)
    ms = np.array([np.mean(run(per_batch) ** 2, axis=0) for _ in range(batches)])
    mean_sq = ms.mean(axis=0)
    se_rel = 0.5 * ms.std(axis=0, ddof=1) / np.sqrt(batches) / np.where(mean_sq > 0, mean_sq, 1.0)
    r = np.sqrt(mean_sq)
    return LongRunRms(RmsResult(*map(float, r)), RmsResult(*map(float, se_rel)), per_batch * batches * step)
