"""The co-simulated half or whole vessel loop as a discrete-time system: exact trajectories and statistics.

`wavecat.sampled` and `wavecat.lqg_loop` write the quarter loop (wave, pontoon, vessel, controller) as a
periodic linear recursion. This is the same for the half and whole vessel (`wavecat.vessels`), with one wave,
one pontoon, one set of sensors and one force per end and the MIMO controller of all of them:

- the vessel FMU integrates the vessel's mechanics exactly over each base step h under each pontoon's force of the
  step's start with its tangent stiffness kp coupled (the shipped systems' implicit contact), so that over a step
  the pontoon of end i pushes with -kp (zu_i(t) - w_i(t_k)) (+ U_i with the force on the pontoon) and a force in
  strut i is U_i, held;
- the wave of each end follows eq (3) exactly at the base step, w_i[k+1] = phi w_i[k] + sigma xi_i[k], the ends'
  innovations xi with the correlation `wave_correlation` (default: independent ends; all ones: one sea met by every
  end at once);
- the controller samples every d base steps (zero-delay: at t_k it reads what the vessel, the waves and the
  sensors give at t_k) and holds its forces: the MIMO LQR on the state and the ends' elevations
  (`wavecat.vessel_analysis.mimo_lqr`), or the LQG on the craft's sensors at every end
  (`wavecat.sensors.vessel_measurement`, the Kalman filter of `wavecat.estimator`).

State z = [x (the vessel's [q', zu', q, zu]), w (one per end), U (the forces held), xp (the estimator's prior)]::

    z[k+1] = M[k mod d] z[k] + N_w xi[k] + N_v[k mod d] v[k] + c[k mod d] bias

The recorded outputs at t_k are the vessel's (`wavecat.vessels.VesselModel.outputs`, the accelerations with the
forces held in the struts over the step before) and the forces U_<end>. `run` is the exact trajectory for
given waves and sensor noise (what a co-simulation must reproduce to rounding); `stationary_rms` the exact
stationary RMS of the recorded samples (the discrete Lyapunov equation of the map lifted over one controller
period, plus the square of the mean the accelerometers' bias leaves). With one end this is the quarter vessel's
`wavecat.sampled.CoupledLoop` and `wavecat.lqg_loop.EstimatedLoop` (a test).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .estimator import LqgController, kalman_design
from .params import InvalidValue, LqrWeights, WaveParams
from .plant import check_force_at, zoh_discretize
from .sampled import discrete_lyapunov
from .sensors import Measurement, SensorParams, vessel_measurement
from .vessel_analysis import mimo_lqr
from .vessels import VesselModel
from .waves import step_coefficients

__all__ = ["CONTROLLERS", "VesselLoop", "LoopRms"]

CONTROLLERS = ("passive", "lqr", "lqg")
"""What controls the vessel loop: nothing, the MIMO LQR on the state, the LQG on the craft's sensors."""


class LoopRms(NamedTuple):
    """`VesselLoop.stationary_rms`: the RMS of every recorded output (about zero) and its stationary mean."""

    rms: dict[str, float]
    mean: dict[str, float]  #: averaged over the controller period (the accelerometers' bias leaves one)


class VesselLoop:
    """The co-simulated half or whole vessel loop at base step h, its controller every d base steps.

    Parameters
    ----------
    model : VesselModel
    wave : WaveParams
        Eq (3) at every end: the sea of the loop, and the LQR's and the Kalman filter's design sea.
    weights : LqrWeights
        e1, e2, e3, R of the MIMO LQR (`mimo_lqr`).
    h : float
        Base step [s] of vessel, pontoons and waves.
    controller_decimation : int
        The controller (and the sensors) sample every d base steps (period T = d h).
    controller : {"passive", "lqr", "lqg"}
    force_at : {"pontoon", "strut"}
        Where each end's force acts (`wavecat.plant.FORCE_AT`); LQR, filter and accelerometers follow it.
    sensors : SensorParams or Measurement, optional
        The LQG's sensors (default `SensorParams()` at every end, `vessel_measurement`).
    wave_correlation : array_like, shape (n_ends, n_ends), optional
        The correlation of the ends' eq (3) innovations (default identity: each end its own sea).
    """

    def __init__(self, model: VesselModel, wave: WaveParams, weights: LqrWeights, h: float,
                 controller_decimation: int = 1, *, controller: str = "lqr", force_at: str = "pontoon",
                 sensors: SensorParams | Measurement | None = None, wave_correlation=None):  # fmt: skip
        if controller not in CONTROLLERS:
            raise InvalidValue("controller", controller, f"one of {', '.join(CONTROLLERS)}")
        if int(controller_decimation) != controller_decimation or controller_decimation < 1:
            raise InvalidValue("controller_decimation", controller_decimation, "an integer >= 1")
        if not (np.isfinite(h) and h > 0):
            raise InvalidValue("h", h, "(0, inf)", "s")
        self.model, self.h, self.d = model, float(h), int(controller_decimation)
        self.controller, self.force_at = controller, check_force_at(force_at)
        ne = self.ne = len(model.ends)
        A, Bu, Bw = model.mechanics(force_at)
        self.nx = A.shape[0]
        self.Phi, G2 = zoh_discretize(A, np.hstack([Bu, Bw]), self.h)
        self.Gu, self.Gw = G2[:, :ne], G2[:, ne:]
        out = model.outputs(force_at)
        self.names = (*out.names, *(f"U_{e.name}" for e in model.ends))
        self.phi, self.sigma = step_coefficients(wave, self.h)
        corr = np.eye(ne) if wave_correlation is None else np.asarray(wave_correlation, dtype=float)
        if corr.shape != (ne, ne) or not np.allclose(corr, corr.T) or np.linalg.eigvalsh(corr).min() < -1e-12:
            raise InvalidValue("wave_correlation", corr.tolist(), f"a symmetric positive semi-definite {ne} x {ne} "
                               "matrix")  # fmt: skip
        self.K = np.zeros((ne, self.nx + ne)) if controller == "passive" else mimo_lqr(model, weights, wave,
                                                                                       force_at).K  # fmt: skip
        self.lqg = None
        self.meas = None
        na = 0
        if controller == "lqg":
            T = self.d * self.h
            s = SensorParams() if sensors is None else sensors
            self.meas = s if isinstance(s, Measurement) else vessel_measurement(model, s, T, force_at)
            kal = kalman_design(model.design_model(wave, force_at), self.meas, T)
            self.lqg = LqgController(self.K, kal, self.meas.latency, D=self.meas.D, rates=model.strut_rates())
            na = kal.Phi.shape[0]
        self._x, self._w = slice(0, self.nx), slice(self.nx, self.nx + ne)
        self._u = slice(self.nx + ne, self.nx + 2 * ne)
        self._xp = slice(self.nx + 2 * ne, self.nx + 2 * ne + na)
        self.n = self.nx + 2 * ne + na
        # the recorded outputs as rows over z: the vessel's (with the forces held in the struts), then U
        self.rows = np.zeros((len(self.names), self.n))
        no = len(out.names)
        self.rows[:no, self._x], self.rows[:no, self._w], self.rows[:no, self._u] = out.C, out.Dw, out.Du
        self.rows[no:, self._u] = np.eye(ne)
        p = 0 if self.meas is None else self.meas.C.shape[0]
        zero = np.zeros(self.n)
        self.maps, self.noise_maps, self.bias_maps = [], [], []
        for ph in range(self.d):
            M = np.column_stack([self._step(e, np.zeros(ne), np.zeros(p), 0.0, ph) for e in np.eye(self.n)])
            M[self._w, self._w] = self.phi * np.eye(ne)
            self.maps.append(M)
            self.noise_maps.append(np.column_stack([self._step(zero, np.zeros(ne), e, 0.0, ph) for e in np.eye(p)])
                                   if p else np.zeros((self.n, 0)))  # fmt: skip
            self.bias_maps.append(self._step(zero, np.zeros(ne), np.zeros(p), 1.0, ph))
        Nw = np.zeros((self.n, ne))
        Nw[self._w] = self.sigma * np.eye(ne)
        self.wave_cov = Nw @ corr @ Nw.T

    def _sample(self, z: np.ndarray, v: np.ndarray, bias: float, held: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The controller at a sample: (U, next prior estimate) from the loop state z and the sensors' noise v;
        `held` the forces that acted up to the sample (the accelerometers read them in the struts)."""
        xw = z[: self.nx + self.ne]
        if self.lqg is None:
            return -(self.K @ xw), z[self._xp]
        m = self.meas
        y = m.C @ xw + m.D.reshape(len(m.std), -1) @ held + bias * m.bias + v
        self.lqg.set_state([*z[self._xp], *held])
        u = self.lqg.step(y)
        return u, self.lqg.xp.copy()

    def _step(self, z: np.ndarray, w_next: np.ndarray, v: np.ndarray, bias: float, phase: int,
              held: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """One base step (linear in z, w_next, v and bias); `held`: the forces that acted up to now (default the
        loop's held U; zero at t_0)."""
        out = np.zeros(self.n)
        u, out[self._xp] = (np.zeros(self.ne) if self.controller == "passive" else z[self._u]), z[self._xp]
        if self.controller != "passive" and phase == 0:
            u, out[self._xp] = self._sample(z, v, bias, z[self._u] if held is None else held)
        out[self._x] = self.Phi @ z[self._x] + self.Gu @ u + self.Gw @ z[self._w]
        out[self._w] = w_next
        out[self._u] = u
        return out

    def initial_state(self, w0, v0=None, x0=None) -> np.ndarray:
        """z[0]: the vessel at x0 (default rest), the waves at w0, the estimate 0, and the master's initial exchange
        at t_0 (the controller has read x(t_0), or its sensors with the noise v0, and output U(t_0))."""
        z = np.zeros(self.n)
        z[self._x] = 0.0 if x0 is None else np.asarray(x0, dtype=float)
        z[self._w] = np.asarray(w0, dtype=float).reshape(self.ne)
        xw = z[: self.nx + self.ne]
        if self.lqg is not None:
            y = self.meas.C @ xw + self.meas.bias + np.asarray(v0, dtype=float)  # no force has acted yet
            self.lqg.set_state([*z[self._xp], *np.zeros(self.ne)])
            z[self._u] = self.lqg.forces(y)
        elif self.controller == "lqr":
            z[self._u] = -(self.K @ xw)
        return z

    def run(self, w, v=None, x0=None) -> dict[str, np.ndarray]:
        """Trajectory for the waves' samples w (n + 1, n_ends) and the sensors' noise v (one row per controller
        sample, LQG only): every recorded output at t_0..t_n, ``time`` and the estimate ``xp``."""
        w = np.asarray(w, dtype=float).reshape(-1, self.ne)
        n, p = len(w) - 1, 0 if self.meas is None else len(self.meas.std)
        v = np.zeros((n // self.d + 1, p)) if v is None else np.asarray(v, dtype=float).reshape(-1, p)
        Z = np.empty((n + 1, self.n))
        Z[0] = self.initial_state(w[0], v[0] if p else None, x0)
        zero = np.zeros(self.ne)
        for k in range(n):
            ph = k % self.d
            vk = v[k // self.d] if ph == 0 else np.zeros(p)
            Z[k + 1] = self._step(Z[k], w[k + 1], vk, 1.0, ph, zero if k == 0 else None)
        Y = Z @ self.rows.T
        Y[0, : len(self.names) - self.ne] -= Z[0, self._u] @ self.rows[: len(self.names) - self.ne, self._u].T
        out = {name: Y[:, i] for i, name in enumerate(self.names)}  # at t_0 no force has acted in a strut yet
        out["time"] = np.arange(n + 1) * self.h
        out["xp"] = Z[:, self._xp]
        return out

    def _noise_cov(self, phase: int) -> np.ndarray:
        Nv = self.noise_maps[phase] * (self.meas.std if self.meas is not None else 1.0)
        return self.wave_cov + Nv @ Nv.T

    def _lifted(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        P, Q, m = np.eye(self.n), np.zeros((self.n, self.n)), np.zeros(self.n)
        for ph, M in enumerate(self.maps):
            P, Q, m = M @ P, M @ Q @ M.T + self._noise_cov(ph), M @ m + self.bias_maps[ph]
        return P, Q, m

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of the map over one controller period: the loop is stable if < 1."""
        return float(np.max(np.abs(np.linalg.eigvals(self._lifted()[0]))))

    def stationary_rms(self) -> LoopRms:
        """The exact stationary RMS (about zero: the bias's mean included) and mean of every recorded output."""
        P, Q, c = self._lifted()
        S = discrete_lyapunov(P, Q)
        m = np.linalg.solve(np.eye(self.n) - P, c)
        var, mean, mean_sq = np.zeros(len(self.names)), np.zeros(len(self.names)), np.zeros(len(self.names))
        for ph, M in enumerate(self.maps):
            S = M @ S @ M.T + self._noise_cov(ph)
            m = M @ m + self.bias_maps[ph]
            var += np.einsum("ij,jk,ik->i", self.rows, S, self.rows)
            mu = self.rows @ m
            mean, mean_sq = mean + mu, mean_sq + mu**2
        rms = np.sqrt(np.clip(var + mean_sq, 0.0, None) / self.d)
        return LoopRms(dict(zip(self.names, rms.tolist(), strict=True)),
                       dict(zip(self.names, (mean / self.d).tolist(), strict=True)))  # fmt: skip

    def __repr__(self) -> str:
        return (f"VesselLoop({self.model.kind}, h={self.h:g} s, {self.controller} every {self.d} steps, force at "
                f"{self.force_at})")  # fmt: skip
