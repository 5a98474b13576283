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
statistical error of a finite record.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from .analysis import RmsResult
from .plant import PlantModel
from .waves import WaveGenerator

__all__ = ["SimulationResult", "zoh_matrices", "simulate"]

_FEEDBACK = ("continuous", "zoh")


class SimulationResult(NamedTuple):
    """Sampled trajectories at t_k = k h, k = 0..n."""

    time: np.ndarray  #: (n+1,) [s]
    x: np.ndarray  #: (n+1, 5) states [zs', zu', zs, zu, w]
    y: np.ndarray  #: (n+1, 3) outputs [zs'', zs - zu, zu - w]
    U: np.ndarray  #: (n+1,) control force [N]

    def rms(self, transient: float = 0.0) -> RmsResult:
        """RMS of the samples with t >= transient [s]."""
        keep = self.time >= transient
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
        M = np.zeros((5, 5))
        M[:4, :4] = Am - np.outer(Bm, Km)
        M[:4, 4] = Aw - Bm * Kw
        E = scipy.linalg.expm(M * h)
        return E[:4, :4], E[:4, 4]
    M = np.zeros((6, 6))
    M[:4, :4], M[:4, 4], M[:4, 5] = Am, Aw, Bm
    E = scipy.linalg.expm(M * h)
    Phi, Gw, Gu = E[:4, :4], E[:4, 4], E[:4, 5]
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
    xm = np.zeros((n + 1, 4))
    if x0 is not None:
        xm[0] = np.asarray(x0, dtype=float)
    # the recursion is inherently sequential; keep the inner loop lean
    x = xm[0].copy()
    for k in range(n):
        x = Phi @ x + Gam * w[k]
        xm[k + 1] = x
    X = np.column_stack([xm, w])
    y = X @ np.asarray(plant.C).T
    U = np.zeros(n + 1) if K is None else -(X @ np.asarray(K, dtype=float).reshape(-1))
    time = np.arange(n + 1) * step
    return SimulationResult(time=time, x=X, y=y, U=U)
