"""Exact linear analysis of the half and whole vessel (`wavecat.vessels`), and their MIMO LQR.

All from one `closed_loop` (passive, or under U = -K [x, w]): `response`, the frequency response of every
output to the elevation at every end; `record_rms`, the RMS in a given spectral record (what a
co-simulation of that record converges to); `spectral_rms`, the expectation over the sea's spectrum
(quadrature); `eq3_rms`, the RMS under eq (3) with the ends' delays (exact: one Lyapunov equation and
the delays' cross-covariances); `lyapunov_rms`, one eq (3) sea at every end at once (its second method).

MIMO LQR (`mimo_lqr`). One force per end; Q from the paper's three indicators generalised to
their groups: the cabin's vertical acceleration above every strut (e3), every strut's travel
(e1), every pontoon's displacement zu_i - w_i (e2); R on every force. The design model has one
eq (3) state per end, independent (the controller measures each end's elevation, as the paper's
full-state LQR does; it is not told that the aft end meets the fore end's sea later). The GA
keeps the paper's three weights, one per indicator group, not one per output: the optimal
weights of a craft symmetric about its centre are symmetric, the groups' outputs share units and
scale, and 11 free weights would not converge in Table 2's 100 x 20 evaluations
(`VesselFitness`, docs/vessels.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import scipy.integrate
import scipy.linalg

from .analysis import FAILED_FITNESS, Fitness, RmsResult, fitness
from .params import InvalidValue, LqrWeights, WaveParams
from .spectra import encounter_frequency
from .vessels import GROUPS, VesselModel, eq3_delays
from .waves import BAND, SpectralSea, wave_diffusion, wave_rate

__all__ = ["ClosedLoop", "closed_loop", "response", "record_rms", "spectral_rms", "eq3_rms", "lyapunov_rms",
           "MimoLqr", "mimo_lqr", "group_rms", "VesselEvaluation", "VesselFitness"]  # fmt: skip


class ClosedLoop(NamedTuple):
    """x' = A x + B w, y = C x + D w: the vessel under U = -K [x, w] (or passive), driven by the ends' elevations."""

    names: tuple[str, ...]  #: `VesselModel.outputs` and then ``U_<end>``
    A: np.ndarray
    B: np.ndarray  #: (n_x, n_ends)
    C: np.ndarray
    D: np.ndarray  #: (n_out, n_ends)


def closed_loop(model: VesselModel, K=None, force_at: str = "pontoon") -> ClosedLoop:
    """The closed loop of `model` under the gain K over the design model's state [x, w] (None: passive), its forces
    on the pontoons or in the struts (`force_at`, `wavecat.plant.FORCE_AT`)."""
    A, Bu, Bw = model.mechanics(force_at)
    n, ne = A.shape[0], len(model.ends)
    if K is None:
        Kx, Kw = np.zeros((ne, n)), np.zeros((ne, ne))
    else:
        K = np.asarray(K, dtype=float)
        if K.shape != (ne, n + ne):
            raise InvalidValue("K", K.shape, f"of shape ({ne}, {n + ne}): one row per end over [x, w]")
        Kx, Kw = K[:, :n], K[:, n:]
    out = model.outputs(force_at)
    names = (*out.names, *(f"U_{e.name}" for e in model.ends))
    C, D = np.vstack([out.C - out.Du @ Kx, -Kx]), np.vstack([out.Dw - out.Du @ Kw, -Kw])
    return ClosedLoop(names, A - Bu @ Kx, Bw - Bu @ Kw, C, D)


def _stable(A: np.ndarray) -> None:
    worst = np.linalg.eigvals(A).real.max()
    if not worst < 0:
        raise ValueError(f"the closed loop is not stable (max Re(eig) = {worst:g} 1/s)")


def _rms(loop: ClosedLoop, mean_square) -> dict[str, float]:
    return dict(zip(loop.names, np.sqrt(np.clip(mean_square, 0.0, None)).tolist(), strict=True))


def _frequency_response(loop: ClosedLoop, omega) -> np.ndarray:
    w = np.asarray(omega, dtype=float).reshape(-1)
    n = loop.A.shape[0]
    X = np.linalg.solve(1j * w[:, None, None] * np.eye(n) - loop.A, np.broadcast_to(loop.B, (w.size, *loop.B.shape)))
    return np.einsum("on,kne->koe", loop.C, X) + loop.D


def response(model: VesselModel, omega, K=None, force_at: str = "pontoon") -> tuple[tuple[str, ...], np.ndarray]:
    """(names, H): H[k, o, e] is output o's complex amplitude per unit elevation cos(omega_k t) at end e.

    The outputs are `VesselModel.outputs` and then ``U_<end>``; passive with K None, else U = -K [x, w].
    omega [rad/s] >= 0.
    """
    loop = closed_loop(model, K, force_at)
    return loop.names, _frequency_response(loop, omega)


def _phases(model: VesselModel, sea: SpectralSea, w) -> np.ndarray:
    """(n_w, n_ends) exp(-j k (x cos chi + y sin chi)) at each end (positions in the model's units)."""
    lag = np.column_stack([sea.phase_lag(w, e.x * sea.scale, e.y * sea.scale) for e in model.ends])
    return np.exp(-1j * lag)


def _mean_square(loop: ClosedLoop, we, weight, e) -> np.ndarray:
    """sum_k weight_k |H(j|we_k|) e_k|² per output; an overtaken component (we < 0) turns its phases."""
    e = np.where((we < 0)[:, None], np.conj(e), e)
    H = _frequency_response(loop, np.abs(we))
    return (weight[:, None] * np.abs(np.einsum("koe,ke->ko", H, e)) ** 2).sum(axis=0)


def record_rms(model: VesselModel, sea: SpectralSea, seed: int, K=None, force_at: str = "pontoon") -> dict[str, float]:
    """RMS of every output in the spectral record of `seed`, met at every end with its phase (exact, linear).

    Each component a cos(we t + phase) contributes a² |H e|² / 2, the mean square of a cosine
    through the response; the components' frequencies are incommensurate (`SpectralSea`), so the
    mean squares add. What a long co-simulation of the same record converges to.
    """
    w, we, amp, _ = sea.components_of(seed)  # the phases are uniform: the mean square does not depend on them
    loop = closed_loop(model, K, force_at)
    return _rms(loop, _mean_square(loop, we, amp**2 / 2.0, _phases(model, sea, w)))


def spectral_rms(model: VesselModel, sea: SpectralSea, K=None, *, epsrel: float = 1e-9,
                 force_at: str = "pontoon") -> dict[str, float]:  # fmt: skip
    """The stationary RMS of every output in the sea (its spectrum and the ends' phases), by quadrature.

    The expectation of `record_rms` over seeds: int S(w) L(w)² |H(j|we|) e(w)|² dw over the sea's
    band (`wavecat.waves.BAND`), with L the pontoon's length factor.
    """
    _, tp, speed = sea.model_scale
    wp = 2.0 * math.pi / tp
    loop = closed_loop(model, K, force_at)

    def integrand(x: float) -> np.ndarray:
        w = np.array([x])
        s = sea.spectrum(w) * sea.length_factor(w) ** 2
        return _mean_square(loop, encounter_frequency(w, speed, sea.heading), s, _phases(model, sea, w))

    ms, _ = scipy.integrate.quad_vec(integrand, BAND[0] * wp, BAND[1] * wp, epsrel=epsrel, epsabs=0.0, limit=4000,
                                     points=[wp])  # fmt: skip
    return _rms(loop, ms)


def eq3_rms(model: VesselModel, wave: WaveParams | None = None, K=None, delays=None,
            force_at: str = "pontoon") -> dict[str, float]:  # fmt: skip
    """The stationary RMS of every output under eq (3) met by every end with its delay (default `eq3_delays`).

    Exact, by one Lyapunov equation and matrix exponentials. The ends are grouped by delay tau_g; the
    response X_g to the undelayed elevation w through group g's inputs, stacked with w, is one linear
    system S' = A_s S + g_s xi of stationary covariance Sigma (Lyapunov). The outputs are
    y(t) = sum_g M_g S(t - tau_g), so::

        Var y = sum_g sum_h M_g E[S(t - tau_g) S(t - tau_h)^T] M_h^T,
        E[S(u) S(v)^T] = expm(A_s (u - v)) Sigma  (u >= v),  Sigma expm(A_s^T (v - u))  (u < v).

    With no delays this is `lyapunov_rms`; the frequency-domain integral
    (1 / pi) int_0^inf |H(j w) e(w)|² g² / (a² + w²) dw, e_i = exp(-j w tau_i), is the test's second method.
    """
    wv = wave if wave is not None else WaveParams()
    tau = eq3_delays(model, wv) if delays is None else np.asarray(delays, dtype=float).reshape(-1)
    if tau.shape != (len(model.ends),) or not np.all(np.isfinite(tau)) or np.any(tau < 0):
        raise InvalidValue("delays", delays, f"{len(model.ends)} finite delays >= 0, one per end", "s")
    loop = closed_loop(model, K, force_at)
    _stable(loop.A)
    n = loop.A.shape[0]
    groups = sorted(set(tau.tolist()))
    m = len(groups) * n + 1  # S = [X_1, ..., X_G, w]
    As, M = np.zeros((m, m)), []
    for g, t in enumerate(groups):
        rows, sel = slice(g * n, (g + 1) * n), tau == t
        As[rows, rows], As[rows, -1] = loop.A, loop.B[:, sel].sum(axis=1)
        Mg = np.zeros((loop.C.shape[0], m))
        Mg[:, rows], Mg[:, -1] = loop.C, loop.D[:, sel].sum(axis=1)
        M.append(Mg)
    As[-1, -1] = -wave_rate(wv)
    gs = np.zeros((m, 1))
    gs[-1, 0] = wave_diffusion(wv)
    Sigma = scipy.linalg.solve_continuous_lyapunov(As, -gs @ gs.T)
    Sigma = 0.5 * (Sigma + Sigma.T)
    var = np.zeros(loop.C.shape[0])
    for g, tg in enumerate(groups):
        for h, th in enumerate(groups):
            lag = th - tg  # (t - tau_g) - (t - tau_h)
            cov = scipy.linalg.expm(As * lag) @ Sigma if lag >= 0 else Sigma @ scipy.linalg.expm(As.T * -lag)
            var += np.einsum("ij,jk,ik->i", M[g], cov, M[h])
    return _rms(loop, var)


def lyapunov_rms(model: VesselModel, wave: WaveParams | None = None, K=None,
                 force_at: str = "pontoon") -> dict[str, float]:  # fmt: skip
    """The stationary RMS under one eq (3) sea met by every end at once (no delay), by the Lyapunov equation.

    A second method beside `eq3_rms` (which it equals with zero delays): the closed loop with a single
    wave state feeding every end.
    """
    wv = wave if wave is not None else WaveParams()
    loop = closed_loop(model, K, force_at)
    n = loop.A.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[:n, :n], A[:n, n], A[n, n] = loop.A, loop.B.sum(axis=1), -wave_rate(wv)
    _stable(A)
    g = np.zeros((n + 1, 1))
    g[n, 0] = wave_diffusion(wv)
    S = scipy.linalg.solve_continuous_lyapunov(A, -g @ g.T)
    C = np.hstack([loop.C, loop.D.sum(axis=1, keepdims=True)])
    return _rms(loop, np.diag(C @ S @ C.T))


class MimoLqr(NamedTuple):
    """Result of `mimo_lqr`."""

    K: np.ndarray  #: (n_ends, n_x + n_ends): U = -K [x, w]
    P: np.ndarray  #: the stabilising Riccati solution
    poles: np.ndarray  #: closed-loop eigenvalues of the design model [1/s]
    Q: np.ndarray
    R: np.ndarray


def mimo_lqr(model: VesselModel, weights: LqrWeights | None = None, wave: WaveParams | None = None,
             force_at: str = "pontoon") -> MimoLqr:  # fmt: skip
    """The LQR with one force per end: Q = C^T E C over the `GROUPS` outputs, E = e3 (acc), e1 (travel), e2
    (pontoon) on every output of the group, R on every force (eqs 14-18 generalised).

    With the forces on the pontoons (the paper's) N = 0, as there. With them in the struts (`force_at`) the
    accelerations read U (D = the design model's): R + D^T E D weighs U and N = C^T E D couples it to the state,
    as `wavecat.lqr.lqr_weights` does for the quarter vessel.
    """
    wt = weights if weights is not None else LqrWeights()
    plant = model.design_model(wave, force_at)
    ne = len(model.ends)
    E = np.diag(np.repeat([wt.e3, wt.e1, wt.e2], ne))
    Q = plant.C.T @ E @ plant.C
    Q = 0.5 * (Q + Q.T)
    R = wt.R * np.eye(ne) + plant.D.T @ E @ plant.D
    R = 0.5 * (R + R.T)
    N = plant.C.T @ E @ plant.D
    import control  # imported on first use, as in wavecat.lqr

    if N.any():
        K, P, poles = control.lqr(plant.A, plant.B, Q, R, N)
    else:
        K, P, poles = control.lqr(plant.A, plant.B, Q, R)
    return MimoLqr(np.asarray(K, dtype=float), np.asarray(P, dtype=float), np.asarray(poles), Q, R)


def group_rms(model: VesselModel, rms: dict[str, float]) -> RmsResult:
    """The paper's three indicators and U over the ends: the root of the mean square over each group."""

    def g(names):
        return float(math.sqrt(np.mean([rms[n] ** 2 for n in names])))

    return RmsResult(*(g(model.group_outputs(k)) for k in GROUPS), g([f"U_{e.name}" for e in model.ends]))


class VesselEvaluation(NamedTuple):
    """One candidate's fitness on the half or whole vessel."""

    e: tuple[float, float, float]
    fitness: Fitness  #: eq (19) over the groups' RMS, with eqs (20)-(21) on every output of the groups
    rms: dict[str, float] | None  #: every output's RMS (None if it failed)
    error: str | None
    seconds: float

    @property
    def value(self) -> float:
        return self.fitness.value


class VesselFitness:
    """Eq (19) on the half or whole vessel: the sum of the groups' RMS ratios, controlled over passive.

    Parameters
    ----------
    model : VesselModel
    R : float
        The control weight of every force.
    wave : WaveParams, optional
        The LQR's design sea (eq 3) and, unless `sea` is given, the sea it is judged in (with the
        ends' delays, `eq3_rms`).
    sea : SpectralSea, optional
        Judge in this spectral sea instead (`spectral_rms`).
    force_at : {"pontoon", "strut"}
        Where the forces act (`wavecat.plant.FORCE_AT`); the LQR is designed for it.

    Notes
    -----
    Eq (21) holds on every output of the groups (every strut's travel, every end's pontoon
    displacement, the acceleration above every strut), not only on the groups' means: a controller
    that calms the bow by shaking the stern is not feasible. The ratios given to `fitness` are the
    groups' (their sum is O), with the largest output ratio of a group standing in when it exceeds 1.
    """

    def __init__(self, model: VesselModel, R: float = 0.01, wave: WaveParams | None = None,
                 sea: SpectralSea | None = None, force_at: str = "pontoon"):  # fmt: skip
        self.model, self.R, self.wave, self.sea = model, float(R), wave if wave is not None else WaveParams(), sea
        self.force_at = force_at
        self.passive = self._rms(None)
        self._keys = [n for g in GROUPS for n in model.group_outputs(g)]

    def _rms(self, K) -> dict[str, float]:
        f = self.force_at
        return (eq3_rms(self.model, self.wave, K, force_at=f) if self.sea is None
                else spectral_rms(self.model, self.sea, K, force_at=f))  # fmt: skip

    def evaluate(self, e: Sequence[float]) -> VesselEvaluation:
        started = time.perf_counter()
        e = tuple(float(x) for x in e)
        try:
            w = LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=self.R)
            rms = self._rms(mimo_lqr(self.model, w, self.wave, self.force_at).K)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            nan3 = (math.nan,) * 3
            failed = Fitness(2.0 * FAILED_FITNESS, math.nan, nan3, False)
            return VesselEvaluation(e, failed, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - started)
        p, c = group_rms(self.model, self.passive), group_rms(self.model, rms)
        worst = [max(rms[n] / self.passive[n] for n in self.model.group_outputs(g)) for g in GROUPS]
        over = zip(c[:3], worst, p[:3], strict=True)
        c_eff = RmsResult(*(ci if wi < 1.0 else max(ci, wi * pi) for ci, wi, pi in over), c.U)
        return VesselEvaluation(e, fitness(p, c_eff, e), rms, None, time.perf_counter() - started)

    def __call__(self, E) -> list[VesselEvaluation]:
        return [self.evaluate(row) for row in np.atleast_2d(E)]
