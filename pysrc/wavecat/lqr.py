"""LQR design of the semi-active force: eqs (14)-(18).

Eq (14), the output-weighted cost, and its state form eq (15)::

    J = int_0^inf [ e1 (zs - zu)^2 + e2 (zu - w)^2 + e3 zs''^2 ] dt          (14)
      = int_0^inf [ x^T Q x + U^T R U + 2 x^T N U ] dt                       (15)
    Q = C^T E C,   E = diag(e3, e1, e2),   N = C^T E D

With the force on the pontoon (the paper's) D = 0 and N = 0. With the force in the strut the cabin's
acceleration reads U (D = [1/ms, 0, 0]^T): the weight on zs'' then weighs U too, R + D^T E D in all,
and N = C^T E D couples them.

Eqs (16)-(18): U = -K x with K = R^-1 (B^T P + N^T) and P the stabilising solution of the algebraic
Riccati equation P A + A^T P - (P B + N) R^-1 (B^T P + N^T) + Q = 0 (with N = 0, eq 18 as printed).
The weight on U is R + D^T E D (the R of eq 15 plus the acceleration's share). The Riccati equation is solved by
`control.lqr` (python-control). The wave state w is not controllable but is stable
(eigenvalue -2 pi f0), so (A, B) is stabilisable and the solution exists; K contains a gain on w
(the controller measures the wave elevation, as the paper's full-state feedback U = -K x implies).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from .params import LqrWeights
from .plant import PlantModel

__all__ = ["LqrResult", "lqr_weights", "lqr_design", "lqr_gain", "control_force"]


class LqrResult(NamedTuple):
    """Result of `lqr_design`."""

    K: np.ndarray  #: (1, 5) feedback gain, U = -K x (eq 16-17) [N per state unit]
    P: np.ndarray  #: (5, 5) stabilising Riccati solution (eq 18)
    poles: np.ndarray  #: closed-loop eigenvalues of A - B K [1/s]
    Q: np.ndarray  #: (5, 5) state weight C^T E C
    R: np.ndarray  #: (1, 1) control weight
    N: np.ndarray  #: (5, 1) cross weight C^T E D (zero)


def lqr_weights(plant: PlantModel, weights: LqrWeights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q, R, N of eq (15) from the output weights of eq (14).

    Returns
    -------
    Q : (5, 5) ndarray
        C^T E C with E = diag(e3, e1, e2).
    R : (1, 1) ndarray
        The weight on U: eq (15)'s R plus D^T E D (zero with the force on the pontoon).
    N : (5, 1) ndarray
        C^T E D; exactly zero with the force on the pontoon (D = 0).
    """
    E = np.diag([weights.e3, weights.e1, weights.e2])
    Q = plant.C.T @ E @ plant.C
    Q = 0.5 * (Q + Q.T)
    N = plant.C.T @ E @ plant.D
    return Q, np.array([[weights.R]]) + plant.D.T @ E @ plant.D, N


def lqr_design(plant: PlantModel, weights: LqrWeights) -> LqrResult:
    """Optimal state feedback K of eqs (16)-(18) for the output weights of eq (14).

    Parameters
    ----------
    plant : PlantModel
        Eq (4) model from `wavecat.plant.state_space`.
    weights : LqrWeights
        e1, e2, e3 and R.

    Returns
    -------
    LqrResult
        Named tuple (K, P, poles, Q, R, N).

    Examples
    --------
    >>> from wavecat import state_space, LqrWeights
    >>> res = lqr_design(state_space(), LqrWeights())
    >>> res.K.shape
    (1, 5)
    """
    import control  # python-control: imported on first use (1.4 s of scipy.signal; `wavecat --version` needs none)

    Q, R, N = lqr_weights(plant, weights)
    K, P, poles = control.lqr(plant.A, plant.B, Q, R, N)
    K = np.asarray(K, dtype=float).reshape(1, -1)
    return LqrResult(K=K, P=np.asarray(P, dtype=float), poles=np.asarray(poles), Q=Q, R=R, N=N)


def lqr_gain(plant: PlantModel, weights: LqrWeights) -> np.ndarray:
    """K of eqs (17)-(18) alone, from `scipy.linalg.solve_continuous_are` (the GA's fast path).

    The same gain as `lqr_design` (a test checks it) at about 70 % of its cost: no closed-loop
    poles, no python-control system objects. K = R^-1 (B^T P + N^T), N = 0 with the force on the pontoon.
    """
    Q, R, N = lqr_weights(plant, weights)
    if not N.any():
        P = scipy.linalg.solve_continuous_are(plant.A, plant.B, Q, R)
        return np.linalg.solve(R, plant.B.T @ P).reshape(1, -1)
    P = scipy.linalg.solve_continuous_are(plant.A, plant.B, Q, R, s=N)
    return np.linalg.solve(R, plant.B.T @ P + N.T).reshape(1, -1)


def control_force(K, x) -> float:
    """Eq (16): U = -K x [N] for a gain K and a state x = [zs', zu', zs, zu, w] (sequences of 5).

    Plain float arithmetic: a diverging loop yields inf or nan (which the co-simulation master
    reports as a non-finite output), without numpy's overflow warnings.
    """
    k = np.ravel(K).tolist() if isinstance(K, np.ndarray) else K
    return -sum(a * b for a, b in zip(k, x, strict=True))
