"""The co-simulated loop as a discrete-time system: exact trajectories and exact statistics.

A co-simulation of wave, pontoon, vessel and controller (the FMUs of this project) does not solve
eq (4) exactly. The vessel integrates eq (2) exactly over each base step h under the pontoon force
of the step's start, F = -kp (zu - w) + U. It holds F, or, with the pontoon's tangent stiffness
k = kp connected (``stiffness=True``, as in the shipped systems), it applies
F - k (zu(t) - zu(t_k)), which couples the stiff contact implicitly. The controller's U = -K x is sampled every d base
steps and held. The coupling schedule decides which values each part sees. This module writes
that loop as a linear periodic recursion s[k+1] = M[k mod d] s[k] + n xi[k]. With it,

- `CoupledLoop.run` gives the exact trajectory for a given wave series, the reference that a
  co-simulation must reproduce to rounding error;
- `CoupledLoop.stationary_rms` gives the exact stationary RMS of the *recorded* samples, by a
  Lyapunov equation of the map lifted over one controller period. Its difference from
  `wavecat.analysis.stationary_rms` is the coupling bias: how the held force and the held,
  sampled control change the statistics (for example the effect of a 10 ms controller).

Schedules (same names as the orchestrator's):

``zero-delay``
    at t_k the controller (if sampling) computes U from x(t_k), the pontoon computes F from zu(t_k),
    w(t_k) and U, and the vessel steps under that F.
``jacobi``
    every part reads the values of the previous exchange: the vessel steps under the F the pontoon
    computed at t_(k-1), the pontoon uses the U the controller last produced before t_k.

State s = [zs', zu', zs, zu, w, F_pontoon, U_controller]. The recorded outputs at t_(k+1) are
the vessel's indicators from s[k+1] and the controller's held U.

With the force in the strut (``force_at="strut"``, `wavecat.plant.FORCE_AT`) the pontoon gives
F = -kp (zu - w) and the vessel steps under F and the controller's held U in its strut; the cabin's
acceleration recorded at t_(k+1) includes the U that acted over the step (the vessel FMU's output, which
does not feed a new input through), and at t_0, before any step, none. Exact under zero-delay.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .analysis import RmsResult
from .lqr import lqr_design
from .params import InvalidValue, Scenario
from .plant import check_force_at, state_space, strut_column, vessel_state_space, zoh_discretize
from .waves import step_coefficients

__all__ = ["SCHEDULES", "CoupledLoop", "stationary_pair", "discrete_lyapunov"]

SCHEDULES = ("zero-delay", "jacobi")
_N = 7  # state size
ZS_D, ZU_D, ZS, ZU, W, FP, UC = range(_N)


class CoupledLoop:
    """The co-simulated wave-pontoon-vessel(-controller) loop at base step h.

    Parameters
    ----------
    scenario : Scenario
    h : float
        Base step [s] (vessel, pontoon and wave).
    controller_decimation : int
        The controller steps every d base steps (d h seconds).
    schedule : {"zero-delay", "jacobi"}
    controlled : bool
        False: passive suspension (no controller, U = 0).
    stiffness : bool
        True: the vessel receives the pontoon's tangent stiffness (implicit contact coupling);
        False: F is held over the step.
    force_at : {"pontoon", "strut"}
        Where the controller's force acts (`wavecat.plant.FORCE_AT`); the LQR is designed for it.
    """

    def __init__(
        self,
        scenario: Scenario,
        h: float,
        controller_decimation: int = 1,
        schedule: str = "zero-delay",
        controlled: bool = True,
        stiffness: bool = True,
        force_at: str = "pontoon",
    ):
        if schedule not in SCHEDULES:
            raise InvalidValue("schedule", schedule, f"one of {', '.join(SCHEDULES)}")
        if check_force_at(force_at) == "strut" and schedule != "zero-delay":
            raise InvalidValue("schedule", schedule, "zero-delay with the force in the strut")
        if int(controller_decimation) != controller_decimation or controller_decimation < 1:
            raise ValueError(f"controller_decimation = {controller_decimation!r} must be an integer >= 1")
        self.scenario, self.h, self.d = scenario, float(h), int(controller_decimation)
        self.schedule, self.controlled, self.stiffness = schedule, controlled, stiffness
        self.force_at = force_at
        A, B = vessel_state_space(scenario.vessel)
        self.kp = scenario.vessel.kp
        self.k = self.kp if stiffness else 0.0
        Ak = A - np.outer(B, [0.0, 0.0, 0.0, self.k])
        if force_at == "strut":
            self.Phi, G2 = zoh_discretize(Ak, np.column_stack([B, strut_column(scenario.vessel)]), self.h)
            self.Gam, self.Gam_strut = G2[:, 0], G2[:, 1]
        else:
            self.Phi, self.Gam = zoh_discretize(Ak, B, self.h)
            self.Gam_strut = None
        self.acc_row = A[0]
        self.acc_u = 1.0 / scenario.vessel.ms if force_at == "strut" else 0.0  #: zs'' per U held over the step
        self.phi, self.sigma = step_coefficients(scenario.wave, self.h)
        self.K = (
            lqr_design(state_space(scenario.vessel, scenario.wave, force_at), scenario.weights).K.ravel()
            if controlled
            else np.zeros(5)
        )
        self.maps = [self._map(p) for p in range(self.d)]
        self.noise = np.zeros(_N)
        self.noise[W] = self.sigma

    def _step(self, s: np.ndarray, w_next: float, phase: int) -> np.ndarray:
        """One base step of the loop (linear in s and w_next)."""
        xm, w = s[:4], s[W]
        out = np.zeros(_N)
        sampling = self.controlled and phase == 0
        if not self.controlled:  # passive: U = 0 throughout
            s = s.copy()
            s[UC] = 0.0
        if self.schedule == "zero-delay":
            u = -float(self.K @ s[:5]) if sampling else s[UC]
            f = -self.kp * (xm[3] - w) + (u if self.Gam_strut is None else 0.0)
            out[FP], out[UC] = f, u
        else:  # jacobi: the vessel gets the pontoon's previous F; the pontoon the controller's previous U
            f = s[FP]
            out[FP] = -self.kp * (xm[3] - w) + s[UC]
            out[UC] = -float(self.K @ s[:5]) if sampling else s[UC]
        out[:4] = self.Phi @ xm + self.Gam * (f + self.k * xm[3])
        if self.Gam_strut is not None:  # the force in the strut (zero-delay)
            out[:4] += self.Gam_strut * out[UC]
        out[W] = w_next
        return out

    def _map(self, phase: int) -> np.ndarray:
        M = np.column_stack([self._step(np.eye(_N)[j], 0.0, phase) for j in range(_N)])
        M[W, W] = self.phi  # w[k+1] = phi w[k] + sigma xi[k]; the noise enters through `noise`
        return M

    def initial_state(self, w0: float, x0: Sequence[float] | None = None) -> np.ndarray:
        """s[0]: vessel at x0 (default rest), wave at w0, and the values of the master's initial
        exchange at t0: the controller has sampled x(t0) and the pontoon has computed F(t0)."""
        s = np.zeros(_N)
        s[:4] = 0.0 if x0 is None else np.asarray(x0, dtype=float)
        s[W] = w0
        s[UC] = -float(self.K @ s[:5]) if self.controlled else 0.0
        s[FP] = -self.kp * (s[ZU] - w0) + (s[UC] if self.Gam_strut is None else 0.0)
        return s

    def run(self, w: np.ndarray, x0: Sequence[float] | None = None) -> dict[str, np.ndarray]:
        """Trajectory for the wave samples w[0..n] (w[k] at t_k); recorded outputs at t_0..t_n.

        Returns
        -------
        dict with "time", "acc", "travel", "pontoon", "U", "F" and the states "zs_dot", "zu_dot",
        "zs", "zu", "w".
        """
        n = len(w) - 1
        S = np.empty((n + 1, _N))
        S[0] = self.initial_state(float(w[0]), x0)
        for k in range(n):
            S[k + 1] = self._step(S[k], float(w[k + 1]), k % self.d)
        out = self.outputs(S)
        out["acc"][0] -= self.acc_u * S[0, UC]  # at t_0 no force has acted in the strut yet
        out["time"] = np.arange(n + 1) * self.h
        return out

    def outputs(self, S: np.ndarray) -> dict[str, np.ndarray]:
        """The recorded signals of the loop states S (one row per sample)."""
        return {
            "zs_dot": S[:, ZS_D],
            "zu_dot": S[:, ZU_D],
            "zs": S[:, ZS],
            "zu": S[:, ZU],
            "w": S[:, W],
            "acc": S[:, :4] @ self.acc_row + self.acc_u * S[:, UC],
            "travel": S[:, ZS] - S[:, ZU],
            "pontoon": S[:, ZU] - S[:, W],
            "U": S[:, UC],
            "F": S[:, FP],
        }

    def record_rows(self, n: int) -> np.ndarray:
        """(4, n): the recorded acc, travel, pontoon and U as rows over a state whose first 7 entries are this
        loop's (a longer state: `wavecat.lqg_loop.EstimatedLoop`'s)."""
        rows = np.zeros((4, n))
        rows[0, :4], rows[0, UC] = self.acc_row, self.acc_u
        rows[1, ZS], rows[1, ZU] = 1.0, -1.0
        rows[2, ZU], rows[2, W] = 1.0, -1.0
        rows[3, UC] = 1.0
        return rows

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of the map over one controller period: the loop is stable if < 1."""
        P = np.eye(_N)
        for M in self.maps:
            P = M @ P
        return float(np.max(np.abs(np.linalg.eigvals(P))))

    def stationary_rms(self) -> RmsResult:
        """Exact stationary RMS of the recorded samples, averaged over the controller period."""
        P = np.eye(_N)
        Q = np.zeros((_N, _N))
        nn = np.outer(self.noise, self.noise)
        for M in self.maps:  # lift over one period: s[k+d] = P s[k] + noise
            P = M @ P
            Q = M @ Q @ M.T + nn
        S = discrete_lyapunov(P, Q)
        rows = self.record_rows(_N)
        var = np.zeros(4)
        for M in self.maps:  # samples at every phase of the period
            S = M @ S @ M.T + nn
            var += np.einsum("ij,jk,ik->i", rows, S, rows)
        rms = np.sqrt(var / self.d)
        return RmsResult(*(float(v) for v in rms))

    def __repr__(self) -> str:
        return (
            f"CoupledLoop(h={self.h:g} s, controller every {self.d} steps, {self.schedule}, "
            f"{'LQR' if self.controlled else 'passive'}, {'stiffness-coupled' if self.stiffness else 'held F'}"
            f"{', force in the strut' if self.Gam_strut is not None else ''})"
        )


def stationary_pair(
    scenario: Scenario,
    h: float,
    controller_decimation: int = 1,
    schedule: str = "zero-delay",
    force_at: str = "pontoon",
) -> tuple[RmsResult, RmsResult]:
    """Exact stationary RMS of the passive and the LQR co-simulated loop (`CoupledLoop`, stiffness-coupled).

    What a long co-simulation of the passive and the semi-active system (base step h, controller
    every `controller_decimation` steps, its force at `force_at`) converges to. A controlled loop that is not
    stable gets infinite RMS (the passive loop of a valid scenario always is stable).
    """
    passive = CoupledLoop(scenario, h, 1, schedule, controlled=False).stationary_rms()
    try:
        controlled = CoupledLoop(scenario, h, controller_decimation, schedule, controlled=True,
                                 force_at=force_at).stationary_rms()  # fmt: skip
    except ValueError as exc:
        if "not stable" not in str(exc):
            raise
        controlled = RmsResult(math.inf, math.inf, math.inf, math.inf)
    return passive, controlled


def discrete_lyapunov(P: np.ndarray, Q: np.ndarray, tol: float = 1e-15) -> np.ndarray:
    """S = sum_k P^k Q P^kT by Smith's doubling (robust for slow modes |lambda| -> 1)."""
    if np.max(np.abs(np.linalg.eigvals(P))) >= 1.0:
        raise ValueError("the co-simulated loop is not stable at this step size")
    S, A = Q.copy(), P.copy()
    for _ in range(64):
        dS = A @ S @ A.T
        S = S + dS
        A = A @ A
        if np.abs(dS).max() <= tol * np.abs(S).max():
            return 0.5 * (S + S.T)
    raise ValueError("the stationary covariance of the co-simulated loop did not converge")
