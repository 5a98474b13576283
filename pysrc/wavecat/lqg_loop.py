"""The co-simulated loop with output feedback: vessel, pontoon, wave and the LQG controller, exactly.

`wavecat.sampled.CoupledLoop` writes the co-simulated loop with the state-feedback LQR as a periodic
linear recursion. Here the controller reads only the craft's sensors (`wavecat.sensors`) and estimates
the state with the Kalman filter of `wavecat.estimator`; the loop's state grows by the estimator's prior
estimate, and two more inputs enter: the sensors' white noise at each sample and their constant bias::

    z = [zs', zu', zs, zu, w, F_pontoon, U_controller, xp (estimator)]
    z[k+1] = M[k mod d] z[k] + n_w xi[k] + N_v[k mod d] v[k] + c[k mod d] bias

Same schedules, same coupling (the vessel integrates eq 2 exactly over each base step h under the
stiffness-coupled pontoon force; the controller samples every d steps and holds U). With it,

- `EstimatedLoop.run` gives the exact trajectory for given wave and sensor-noise series, the reference a
  co-simulation of the output-feedback system must reproduce to rounding;
- `EstimatedLoop.stationary_rms` gives the exact stationary RMS of the recorded samples (the discrete
  Lyapunov equation of the map lifted over one controller period, plus the square of the stationary
  mean the bias leaves); beside `CoupledLoop.stationary_rms` it is the cost of measuring instead of
  knowing the state.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .analysis import RmsResult
from .estimator import LqgController, kalman_design
from .params import Scenario
from .plant import FORCE_AT, state_space
from .sampled import FP, UC, ZU, CoupledLoop, W, discrete_lyapunov
from .sensors import Measurement, SensorParams, measurement

__all__ = ["EstimatedLoop", "FeedbackCost", "FEEDBACK_CASES", "feedback_costs", "feedback_markdown", "force_costs",
           "force_markdown"]  # fmt: skip

_S = 7  # the loop's own states (sampled.CoupledLoop)


class EstimatedLoop:
    """The co-simulated loop at base step h with the LQG controller every d base steps.

    Parameters
    ----------
    scenario : Scenario
        Vessel, wave (the controller's design model and the sea) and the LQR weights.
    h : float
        Base step [s].
    controller_decimation : int
        The controller samples every d base steps (period T = d h).
    schedule : {"zero-delay", "jacobi"}
    sensors : SensorParams or Measurement, optional
        What the controller measures (default: the craft's sensors, `SensorParams()`).
    force_at : {"pontoon", "strut"}
        Where the force acts (`wavecat.plant.FORCE_AT`): LQR, filter and the accelerometer's reading follow it.
    """

    def __init__(
        self,
        scenario: Scenario,
        h: float,
        controller_decimation: int = 1,
        schedule: str = "zero-delay",
        sensors: SensorParams | Measurement | None = None,
        force_at: str = "pontoon",
    ):
        self.base = CoupledLoop(scenario, h, controller_decimation, schedule, controlled=True, force_at=force_at)
        self.h, self.d, self.schedule = self.base.h, self.base.d, schedule
        period = self.d * self.h
        sensors = SensorParams() if sensors is None else sensors
        self.meas = (sensors if isinstance(sensors, Measurement)
                     else measurement(scenario.vessel, sensors, period, force_at))  # fmt: skip
        self.kalman = kalman_design(state_space(scenario.vessel, scenario.wave, force_at), self.meas, period)
        self.controller = LqgController(self.base.K, self.kalman, self.meas.latency, D=self.meas.D)
        self.ne = self.kalman.Phi.shape[0]
        self.n = _S + self.ne
        p = self.meas.C.shape[0]
        zero = np.zeros(self.n)
        self.maps, self.noise_maps, self.bias_maps = [], [], []
        for ph in range(self.d):
            self.maps.append(np.column_stack([self._step(e, 0.0, np.zeros(p), 0.0, ph) for e in np.eye(self.n)]))
            self.maps[-1][W, W] = self.base.phi
            self.noise_maps.append(np.column_stack([self._step(zero, 0.0, e, 0.0, ph) for e in np.eye(p)]))
            self.bias_maps.append(self._step(zero, 0.0, np.zeros(p), 1.0, ph))
        self.wave_noise = np.zeros(self.n)
        self.wave_noise[W] = self.base.sigma

    def _sample(self, z: np.ndarray, v: np.ndarray, bias: float, held: float) -> tuple[float, np.ndarray]:
        """The controller at a sample: (U, next prior estimate) from the loop state z and the noise v; `held` the
        force that acted up to the sample (the accelerometer reads it with the force in the strut)."""
        y = self.meas.C @ z[:5] + self.meas.D * held + bias * self.meas.bias + v
        ctrl = self.controller
        ctrl.set_state([*z[_S:], held])
        u = ctrl.update(y)
        return u, ctrl.xp.copy()

    def _step(self, z: np.ndarray, w_next: float, v: np.ndarray, bias: float, phase: int,
              held: float | None = None) -> np.ndarray:  # fmt: skip
        """One base step (linear in z, w_next, v and bias); `held`: the force that acted up to now (default the
        loop's held U; 0 at t_0)."""
        b = self.base
        out = np.zeros(self.n)
        xm, w = z[:4], z[W]
        out[_S:] = z[_S:]
        u_new = z[UC]
        if phase == 0:
            u_new, out[_S:] = self._sample(z, v, bias, z[UC] if held is None else held)
        on_pontoon = 0.0 if b.Gam_strut is not None else 1.0
        if self.schedule == "zero-delay":
            f = -b.kp * (xm[3] - w) + on_pontoon * u_new
            out[FP], out[UC] = f, u_new
        else:  # jacobi: the vessel gets the pontoon's previous F, the pontoon the controller's previous U
            f = z[FP]
            out[FP] = -b.kp * (xm[3] - w) + z[UC]
            out[UC] = u_new
        out[:4] = b.Phi @ xm + b.Gam * (f + b.k * xm[3])
        if b.Gam_strut is not None:  # the force in the strut (zero-delay)
            out[:4] += b.Gam_strut * u_new
        out[W] = w_next
        return out

    def initial_state(self, w0: float, v0, x0=None) -> np.ndarray:
        """z[0]: vessel at x0 (default rest), wave w0, estimate 0, and the master's initial exchange at t0
        (the controller has read its sensors, with the noise v0, and output U(t0))."""
        z = np.zeros(self.n)
        z[:4] = 0.0 if x0 is None else np.asarray(x0, dtype=float)
        z[W] = w0
        y = self.meas.C @ z[:5] + self.meas.bias + np.asarray(v0, dtype=float)  # no force has acted yet
        self.controller.set_state([*z[_S:], 0.0])
        z[UC] = self.controller.output(y)
        z[FP] = -self.base.kp * (z[ZU] - w0) + (z[UC] if self.base.Gam_strut is None else 0.0)
        return z

    def run(self, w: np.ndarray, v: np.ndarray, x0=None) -> dict[str, np.ndarray]:
        """Trajectory for wave samples w[0..n] and sensor noise v[j] (one row per controller sample j)."""
        n = len(w) - 1
        Z = np.empty((n + 1, self.n))
        Z[0] = self.initial_state(float(w[0]), v[0], x0)
        for k in range(n):
            ph = k % self.d
            vk = v[k // self.d] if ph == 0 else np.zeros(len(self.meas.std))
            Z[k + 1] = self._step(Z[k], float(w[k + 1]), vk, 1.0, ph, 0.0 if k == 0 else None)
        out = self.base.outputs(Z[:, :_S])
        out["acc"][0] -= self.base.acc_u * Z[0, UC]  # at t_0 no force has acted in the strut yet
        out["estimate"] = Z[:, _S:]
        out["time"] = np.arange(n + 1) * self.h
        return out

    def _rows(self) -> np.ndarray:
        return self.base.record_rows(self.n)

    def _lifted(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        P, Q, m = np.eye(self.n), np.zeros((self.n, self.n)), np.zeros(self.n)
        for ph, M in enumerate(self.maps):
            P, Q, m = M @ P, M @ Q @ M.T + self._noise_cov(ph), M @ m + self.bias_maps[ph]
        return P, Q, m

    def _noise_cov(self, phase: int) -> np.ndarray:
        Nv = self.noise_maps[phase] * self.meas.std
        return np.outer(self.wave_noise, self.wave_noise) + Nv @ Nv.T

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of the map over one controller period: the loop is stable if < 1."""
        return float(np.max(np.abs(np.linalg.eigvals(self._lifted()[0]))))

    def stationary_mean(self) -> np.ndarray:
        """Stationary mean of the recorded (acc, travel, pontoon, U) at each phase (d, 4): what the bias leaves."""
        P, _, c = self._lifted()
        m = np.linalg.solve(np.eye(self.n) - P, c)
        rows, means = self._rows(), []
        for ph, M in enumerate(self.maps):
            m = M @ m + self.bias_maps[ph]
            means.append(rows @ m)
        return np.array(means)

    def stationary_rms(self) -> RmsResult:
        """Exact stationary RMS (about zero, the bias's mean included) of the recorded samples."""
        P, Q, _ = self._lifted()
        S = discrete_lyapunov(P, Q)
        rows, var = self._rows(), np.zeros(4)
        for ph, M in enumerate(self.maps):
            S = M @ S @ M.T + self._noise_cov(ph)
            var += np.einsum("ij,jk,ik->i", rows, S, rows)
        mean_sq = (self.stationary_mean() ** 2).sum(axis=0)
        return RmsResult(*(float(v) for v in np.sqrt((var + mean_sq) / self.d)))

    def __repr__(self) -> str:
        return (f"EstimatedLoop(h={self.h:g} s, LQG every {self.d} steps, {self.schedule}, "
                f"sensors {', '.join(self.meas.names)}, latency {self.meas.latency})")  # fmt: skip


class FeedbackCost(NamedTuple):
    """One row of `feedback_costs`: a controller and its exact stationary RMS in the co-simulated loop."""

    case: str  #: short name
    description: str
    rms: RmsResult


FEEDBACK_CASES = {
    "lqg": ("the craft's sensors (SensorParams defaults), U from this sample", SensorParams()),
    "lqg-late": ("the same, one sample of computing delay", SensorParams(latency=1)),
    "lqg-noisy": ("ten times the noise of every sensor", SensorParams(acc_noise=10 * SensorParams().acc_noise,
                                                                      travel_noise=1e-3, pressure_noise=200.0)),
}  # fmt: skip
"""The output-feedback controllers of `feedback_costs` (name: description, sensors)."""


def feedback_costs(scenario: Scenario, h: float = 0.001, controller_decimation: int = 10) -> list[FeedbackCost]:
    """Passive, the paper's full-state LQR and the LQG controllers of `FEEDBACK_CASES`, exactly, in one loop.

    Every controller samples every `controller_decimation` base steps h and uses the scenario's LQR gain; the
    rows differ only in what the controller knows.
    """
    d = controller_decimation
    rows = [
        FeedbackCost("passive", "no control force", CoupledLoop(scenario, h, 1, controlled=False).stationary_rms()),
        FeedbackCost("lqr", "the whole state, wave included (the paper's)",
                     CoupledLoop(scenario, h, d).stationary_rms()),
    ]  # fmt: skip
    for name, (text, sensors) in FEEDBACK_CASES.items():
        rows.append(FeedbackCost(name, text, EstimatedLoop(scenario, h, d, sensors=sensors).stationary_rms()))
    return rows


def feedback_markdown(rows: list[FeedbackCost]) -> str:
    """The rows as a Markdown table: RMS and the change against the full-state LQR."""
    lqr = next(r.rms for r in rows if r.case == "lqr")
    out = ["| controller | knows | RMS zs'' [m/s²] | RMS zs - zu [mm] | RMS zu - w [mm] | RMS U [N] | zs'' vs LQR |",
           "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        change = f"{100 * (r.rms.acc / lqr.acc - 1):+.2f} %"
        out.append(f"| {r.case} | {r.description} | {r.rms.acc:.4f} | {1e3 * r.rms.travel:.3f} | "
                   f"{1e3 * r.rms.pontoon:.3f} | {r.rms.U:.2f} | {change} |")  # fmt: skip
    return "\n".join(out) + "\n"


def force_costs(scenario: Scenario, h: float = 0.001, controller_decimation: int = 10) -> list[FeedbackCost]:
    """Passive, and the scenario's LQR and LQG with the force in the pontoon and in the strut (`FORCE_AT`), exactly.

    Each controller is designed for where its force acts, with the scenario's weights (tuned, if at all, for the
    pontoon); every row samples every `controller_decimation` base steps h.
    """
    d = controller_decimation
    rows = [FeedbackCost("passive", "no control force", CoupledLoop(scenario, h, 1, controlled=False).stationary_rms())]
    for f in FORCE_AT:
        where = "the pontoon's air (the paper's)" if f == "pontoon" else "the strut"
        rows.append(FeedbackCost(f"{f}, lqr", f"in {where}, the whole state",
                                 CoupledLoop(scenario, h, d, force_at=f).stationary_rms()))  # fmt: skip
        rows.append(FeedbackCost(f"{f}, lqg", f"in {where}, the craft's sensors",
                                 EstimatedLoop(scenario, h, d, force_at=f).stationary_rms()))  # fmt: skip
    return rows


def force_markdown(rows: list[FeedbackCost]) -> str:
    """`force_costs`' rows as a Markdown table: RMS and the change of each against the passive suspension."""
    p = rows[0].rms
    out = ["| controller | force | RMS zs'' [m/s²] | RMS zs - zu [mm] | RMS zu - w [mm] | RMS U [N] | zs'', zs - zu, "
           "zu - w vs passive |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        change = ", ".join(f"{100 * (a / b - 1):+.1f} %" for a, b in zip(r.rms.indicators(), p.indicators(),
                                                                         strict=True))  # fmt: skip
        out.append(f"| {r.case} | {r.description} | {r.rms.acc:.4f} | {1e3 * r.rms.travel:.3f} | "
                   f"{1e3 * r.rms.pontoon:.3f} | {r.rms.U:.2f} | {change} |")  # fmt: skip
    return "\n".join(out) + "\n"
