"""An estimator for the LQR: the steady-state discrete Kalman filter on the controller's design model (LQG).

The LQR of eqs (16)-(18) needs the state x = [zs', zu', zs, zu, w]; the craft measures y = C x with
its sensors (`wavecat.sensors`). The design model is eq (4) itself: the vessel of eq (2), the wave of
eq (3) as a disturbance state driven by its white noise, and one random-walk bias state for each sensor
channel that has one (the accelerometer's). Discretised at the controller's period T with U held (ZOH),
the white noise by Van Loan's method::

    xa[k+1] = Phi xa[k] + Gam U[k] + wd[k],   E[wd wd^T] = Qd = int_0^T e^(A s) G G^T e^(A^T s) ds
    y[k]    = Ca xa[k] + v[k],                 E[v v^T]  = Rd = diag(std²)

(with the force on the pontoon no sensor of the craft reads U; with the force in the strut the
accelerometer reads the force that acted up to the sample, `Measurement.D`, the U of the period before:
the controller knows it and takes it out of y before the update).

The steady-state gain L = P Ca^T (Ca P Ca^T + Rd)^-1, with P the prior covariance, the stabilising solution
of the discrete algebraic Riccati equation (`scipy.linalg.solve_discrete_are`; ``method="iterate"``
runs the Riccati recursion to its fixed point instead, the check of a second method).

The controller at each sample (`LqgController`):

``latency = 0`` (current estimator)
    xf = xp + L (y - Ca xp), U = -K xf, xp <- Phi xf + Gam U
``latency = 1`` (predictor: one sample of computing delay)
    U = -K xp from the samples before; then the same update and propagation.

K is the continuous LQR gain of eqs (16)-(18) (zero on the bias states), applied to the estimate as
the state-feedback controller applies it to the state, so that with every state measured and the
noise going to zero the LQG controller becomes the LQR one (a test).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from .damper import damper_force
from .params import InvalidValue, WaveParams
from .plant import FORCE_AT, PlantModel
from .sensors import Measurement

__all__ = ["FEEDBACK", "KalmanResult", "design_model", "kalman_design", "LqgController", "saturate", "design_wave",
           "controller_problem"]  # fmt: skip

FEEDBACK = ("state", "output")
"""What a controller feeds back: the state (the paper's full-state LQR) or the craft's sensors (the LQG here)."""


def controller_problem(feedback: str, force_at: str, dissipative: bool) -> str | None:
    """What is wrong with a controller's settings (None: nothing): its feedback (`FEEDBACK`), where its force acts
    (`wavecat.plant.FORCE_AT`), and a damper only in the strut (`wavecat.damper`). The controller FMUs' rule."""
    if feedback not in FEEDBACK:
        return f"feedback = {feedback!r} is invalid: must be one of {', '.join(FEEDBACK)}"
    if force_at not in FORCE_AT:
        return f"force_at = {force_at!r} is invalid: must be one of {', '.join(FORCE_AT)}"
    if dissipative and force_at != "strut":
        return "dissipative = true needs force_at = 'strut' (a damper acts between cabin and pontoon mass)"
    return None


def design_wave(wave: WaveParams, variance: float) -> WaveParams:
    """The filter's wave model for a sea of elevation variance `variance` [m²]: eq (3) with `wave`'s f0 and v
    (the LQR's) and the G0 whose stationary variance pi G0 v / f0 is `variance`.

    The Kalman filter needs the wave's intensity, which the LQR gain does not: in a sea state the controller is
    designed for that sea's variance (its corner stays the LQR's f0).
    """
    if not (math.isfinite(variance) and variance > 0.0):
        raise InvalidValue("variance", variance, "(0, inf)", "m2")
    return dataclasses.replace(wave, G0=variance * wave.f0 / (math.pi * wave.v))


def saturate(u: float, limit: float) -> float:
    """u clipped to [-limit, limit]: the force an actuator of that limit gives for the demand u (nan stays nan)."""
    return u if -limit <= u <= limit else (limit if u > limit else -limit if u < -limit else u)


class KalmanResult(NamedTuple):
    """Result of `kalman_design`: the estimator on the augmented state xa = [x, biases]."""

    L: np.ndarray  #: (n, p) steady-state Kalman gain
    P: np.ndarray  #: (n, n) prior (one-step-ahead) error covariance
    Pf: np.ndarray  #: (n, n) filtered error covariance (I - L Ca) P
    Phi: np.ndarray  #: (n, n) state transition over T
    Gam: np.ndarray  #: (n,) input column over T (U held); (n, m) with m forces (a vessel's, one per end)
    Qd: np.ndarray  #: (n, n) discrete process-noise covariance
    Ca: np.ndarray  #: (p, n) measurement matrix on the augmented state
    Rd: np.ndarray  #: (p, p) measurement-noise covariance
    period: float  #: T [s]
    poles: np.ndarray  #: eigenvalues of the error dynamics Phi (I - L Ca)


def design_model(plant: PlantModel, meas: Measurement) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, G, Ca) of the augmented design model: eq (4) (or a vessel's, `wavecat.vessels.VesselModel.design_model`,
    with one force and one wave per end) plus one random-walk state per biased channel."""
    channels = np.flatnonzero(meas.walk > 0.0)
    n, nb, p = plant.A.shape[0], channels.size, meas.C.shape[0]
    Bp, Gp = plant.B.reshape(n, -1), plant.G.reshape(n, -1)
    A = np.zeros((n + nb, n + nb))
    A[:n, :n] = plant.A
    B = np.zeros((n + nb, Bp.shape[1]))
    B[:n] = Bp
    G = np.zeros((n + nb, Gp.shape[1] + nb))
    G[:n, : Gp.shape[1]] = Gp
    Ca = np.zeros((p, n + nb))
    Ca[:, :n] = meas.C
    for j, c in enumerate(channels):
        G[n + j, Gp.shape[1] + j] = meas.walk[c]
        Ca[c, n + j] = 1.0
    return A, (B[:, 0] if B.shape[1] == 1 else B), G, Ca


def _van_loan(A: np.ndarray, B: np.ndarray, G: np.ndarray, T: float):
    n = A.shape[0]
    E = scipy.linalg.expm(np.block([[-A, G @ G.T], [np.zeros((n, n)), A.T]]) * T)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    B2 = B.reshape(n, -1)
    M = np.zeros((n + B2.shape[1], n + B2.shape[1]))
    M[:n, :n], M[:n, n:] = A, B2
    Gam = scipy.linalg.expm(M * T)[:n, n:]
    return Phi, (Gam[:, 0] if B.ndim == 1 else Gam), 0.5 * (Qd + Qd.T)


def kalman_design(plant: PlantModel, meas: Measurement, period: float, method: str = "dare") -> KalmanResult:
    """The steady-state Kalman filter of the design model for the measurement `meas` sampled every `period` s.

    Parameters
    ----------
    plant : PlantModel
        Eq (4) (`wavecat.plant.state_space`): the controller's model of vessel and wave.
    meas : Measurement
        What is measured, with its noise (`wavecat.sensors.measurement`).
    period : float
        The controller's sampling period T [s].
    method : {"dare", "iterate"}
        The Riccati equation solved by scipy's DARE solver, or by iterating the Riccati recursion.
    """
    if not (math.isfinite(period) and period > 0):
        raise InvalidValue("period", period, "(0, inf) s")
    if method not in ("dare", "iterate"):
        raise InvalidValue("method", method, "'dare' or 'iterate'")
    A, B, G, Ca = design_model(plant, meas)
    Phi, Gam, Qd = _van_loan(A, B, G, period)
    Rd = np.diag(np.maximum(meas.std, 0.0) ** 2)
    if method == "dare":
        P = scipy.linalg.solve_discrete_are(Phi.T, Ca.T, Qd, Rd)
    else:
        P = _riccati_iteration(Phi, Ca, Qd, Rd)
    P = 0.5 * (P + P.T)
    L = np.linalg.solve(Ca @ P @ Ca.T + Rd, Ca @ P).T
    Pf = (np.eye(len(P)) - L @ Ca) @ P
    poles = np.linalg.eigvals(Phi @ (np.eye(len(P)) - L @ Ca))
    return KalmanResult(L, P, 0.5 * (Pf + Pf.T), Phi, Gam, Qd, Ca, Rd, float(period), poles)


def _riccati_iteration(Phi, C, Q, R, tol: float = 1e-13, max_iter: int = 200000) -> np.ndarray:
    """P <- Phi (P - P C^T (C P C^T + R)^-1 C P) Phi^T + Q from P = Q to its fixed point."""
    P = Q.copy()
    for _ in range(max_iter):
        S = C @ P @ C.T + R
        Pn = Phi @ (P - P @ C.T @ np.linalg.solve(S, C @ P)) @ Phi.T + Q
        Pn = 0.5 * (Pn + Pn.T)
        if np.abs(Pn - P).max() <= tol * max(np.abs(Pn).max(), 1e-300):
            return Pn
        P = Pn
    raise ValueError("the Riccati recursion of the Kalman filter did not converge")


class LqgController:
    """The sampled LQG controller: the Kalman filter of `kalman_design` and the LQR gain K on its estimate.

    Parameters
    ----------
    K : array_like, shape (5,) or (m, n)
        LQR gain of eqs (16)-(18) on [zs', zu', zs, zu, w]; or, with m forces (the half and whole vessel's,
        one per end), one row per force over the design model's state (`wavecat.vessel_analysis.mimo_lqr`).
    kalman : KalmanResult
    latency : {0, 1}
        0: U from the estimate that includes this sample; 1: from the prediction before it.
    limit : float
        The actuator's force limit [N]: U = clip(-K x_est, -limit, limit) (default: none), every force. The
        estimate is propagated under the force applied, so a saturated actuator does not mislead the filter.
    D : array_like, shape (p,) or (p, m), optional
        What each sensor reads per newton of each force applied over the period before (`Measurement.D`;
        default none): taken out of y before the update.
    dissipative : bool
        The force is a controllable damper's in the strut (`wavecat.damper`): U only where it opposes the
        estimated relative velocity of its strut, else 0; the estimate propagates under that force.
    rates : array_like, shape (m, n), optional
        The struts' relative velocities from the state, one row per force (default: the quarter vessel's
        zs' - zu'); what `dissipative` reads.

    With one force, `output(y)` gives U [N] at a sample without changing anything (an FMU's output may be read
    many times) and `update(y)` then takes the sample in and propagates the estimate to the next one; with any
    number of forces `forces(y)` and `step(y)` do the same with an array of them.
    """

    def __init__(self, K, kalman: KalmanResult, latency: int = 0, limit: float = math.inf, D=None,
                 dissipative: bool = False, rates=None):  # fmt: skip
        if latency not in (0, 1):
            raise InvalidValue("latency", latency, "0 or 1 (samples)")
        if not limit > 0.0:
            raise InvalidValue("limit", limit, "(0, inf]", "N")
        self.limit = float(limit)
        k = np.atleast_2d(np.asarray(K, dtype=float))
        n, m = kalman.Phi.shape[0], k.shape[0]
        self.m = m
        self.K = np.zeros((m, n))
        self.K[:, : k.shape[1]] = k
        self._Gam = kalman.Gam.reshape(n, m)
        self.kalman, self.latency = kalman, int(latency)
        self.xp = np.zeros(n)  #: prior estimate at the next sample
        self.estimate = self.xp  #: after `update`: the estimate its U came from
        self._applied = np.zeros(m)  #: the forces applied over the period before the next sample [N]
        p = kalman.Ca.shape[0]
        self.D = np.zeros((p, m)) if D is None else np.asarray(D, dtype=float).reshape(p, m)
        self.dissipative = bool(dissipative)
        r = np.zeros((1, n)) if rates is None else np.atleast_2d(np.asarray(rates, dtype=float))
        if rates is None:
            r[0, 0], r[0, 1] = 1.0, -1.0  # zs' - zu'
        self.rates = np.zeros((m, n))
        self.rates[:, : r.shape[1]] = r

    @property
    def applied(self):
        """The force applied over the period before the next sample [N] (an array of them with several forces)."""
        return float(self._applied[0]) if self.m == 1 else self._applied.copy()

    def filtered(self, y) -> np.ndarray:
        """The estimate of this sample's state given its measurement y (nothing changes)."""
        y = np.asarray(y, dtype=float) - self.D @ self._applied
        return self.xp + self.kalman.L @ (y - self.kalman.Ca @ self.xp)

    def forces(self, y) -> np.ndarray:
        """U [N] at this sample for the measurement y, one per force (a diverging loop gives inf or nan)."""
        x = self.xp if self.latency == 1 else self.filtered(y)
        return self._law(x)

    def output(self, y) -> float:
        """The one force's U [N] at this sample for the measurement y (plain float)."""
        return float(self.forces(y)[0])

    def _law(self, x) -> np.ndarray:
        """The forces from the estimate x: -K x within the limit, and a damper's only where it takes energy out."""
        u = [saturate(-float(k @ x), self.limit) for k in self.K]
        if self.dissipative:
            u = [damper_force(ui, float(r @ x)) for ui, r in zip(u, self.rates, strict=True)]
        return np.array(u)

    def step(self, y, applied=None) -> np.ndarray:
        """Take the sample y in and propagate the estimate under the forces applied over the coming period
        (`applied`, default the controller's own U); return the controller's U, one per force."""
        xf = self.filtered(y)
        self.estimate = self.xp if self.latency == 1 else xf  #: the estimate this sample's U came from
        u = self._law(self.estimate)
        self._applied = u.copy() if applied is None else np.asarray(applied, dtype=float).reshape(self.m)
        self.xp = self.kalman.Phi @ xf + self._Gam @ self._applied
        return u

    def update(self, y, applied: float | None = None) -> float:
        """`step` for the one force: its U [N] (plain float)."""
        return float(self.step(y, applied)[0])

    def get_state(self) -> list[float]:
        """The prior estimate and the forces applied since the last sample (what the next sample needs)."""
        return [*(float(v) for v in self.xp), *(float(a) for a in self._applied)]

    def set_state(self, state) -> None:
        state = np.asarray(state, dtype=float)
        self.xp, self._applied = state[: -self.m].copy(), state[-self.m :].copy()
