"""Exact stationary statistics, performance reductions, the GA fitness (eqs 19-21) and Figure 3.

Stationary RMS. With U = -K x (K = 0 for the passive suspension) the closed loop is
x' = (A - B K) x + G omega. Its stationary covariance S solves the continuous Lyapunov equation::

    (A - B K) S + S (A - B K)^T + G G^T = 0

and RMS(y_i) = sqrt((C S C^T)_ii), RMS(U) = sqrt(K S K^T). This is exact: no time-domain
simulation, no statistical error.

Eq (19)-(21), read as in docs/paper-notes.md (the printed eq (19) and (21) say RMS(zs) and
RMS(zs - w) where the text and the reported fitness 1.04732 mean RMS(zs'') and RMS(zu - w))::

    O = RMS(zs'')/RMS(zs'')_p + RMS(zs - zu)/RMS(zs - zu)_p + RMS(zu - w)/RMS(zu - w)_p      (19)
    0.01 < e_i < 1e6                                                                       (20)
    each ratio < 1                                                                         (21)

Penalty (the paper only says the value is "punished to make it far away from the minimum"):
an infeasible candidate gets ``PENALTY * (1 + log1p(m / PENALTY))`` with the raw measure
``m = O + PENALTY * violation``, ``violation`` the sum of the ratio excesses ``max(0, r_i - 1)``
plus, for eq (20), the distance in decades outside the bounds. The order is monotone in three
bands (`fitness_band`): every feasible value is below PENALTY (eq 19's O is below 3; a comfort
objective's ratio above 5 is squashed into [5, 10) by `feasible_value`, keeping its order); every
infeasible finished candidate lies in [PENALTY, INFEASIBLE_MAX) = [10, 7085), graded by m (the
logarithm keeps an m of 1e94, a loop that diverges slowly but survives the window, inside the band;
an m that overflows, or a weight e_i <= 0, gets the band's top, `INFEASIBLE_TOP`); every failed
evaluation (non-finite
statistics, or a co-simulation that stopped, `wavecat.tuning.failed_evaluation`) lies in
[FAILED_FITNESS, 2 FAILED_FITNESS). The GA ranks by fitness (rank scaling), so only this order
matters: infeasible candidates guide the population towards feasibility by how far they miss.
"""

from __future__ import annotations

import math
import sys
from typing import NamedTuple

import numpy as np
import scipy.linalg

from .lqr import LqrResult, lqr_design
from .params import InvalidValue, Scenario
from .plant import OUTPUTS, PlantModel, state_space

__all__ = [
    "after_transient",
    "PENALTY",
    "OBJECTIVES",
    "FAILED_FITNESS",
    "INFEASIBLE_MAX",
    "INFEASIBLE_TOP",
    "SQUASH_FROM",
    "feasible_value",
    "E_BOUNDS",
    "RmsResult",
    "Fitness",
    "Analysis",
    "KpSweep",
    "stationary_covariance",
    "stationary_rms",
    "record_rms",
    "record_response",
    "response_rms",
    "reduction_pct",
    "Constraint",
    "fitness",
    "fitness_band",
    "analyze",
    "kp_sweep",
]

PENALTY = 10.0
"""Penalty scale for candidates violating eq (20) or (21); see the module docstring."""

FAILED_FITNESS = 1.0e6
"""Fitness of a candidate whose evaluation produced non-finite statistics."""

INFEASIBLE_TOP = PENALTY * (1.0 + math.log1p(sys.float_info.max / PENALTY))
"""The fitness of the worst finished infeasible candidate (about 7085): the largest finite raw measure's,
and that of a measure which overflows or of a weight e_i <= 0 (infinitely far outside eq 20)."""

INFEASIBLE_MAX = INFEASIBLE_TOP * (1.0 + 1e-12)
"""Above every infeasible fitness and below FAILED_FITNESS."""

SQUASH_FROM = 5.0
"""A feasible objective above this (a comfort ratio; eq 19's O is below 3) is squashed into [5, PENALTY)."""


def feasible_value(objective: float) -> float:
    """The fitness of a feasible candidate: its objective O below `SQUASH_FROM`, else
    ``5 + 5 tanh((O - 5) / 5)``, strictly below PENALTY. Monotone in O, so the GA's ranking (which is
    all it uses) is that of O, and every feasible candidate stays ahead of every infeasible one."""
    if objective < SQUASH_FROM:
        return objective
    squashed = SQUASH_FROM + (PENALTY - SQUASH_FROM) * math.tanh((objective - SQUASH_FROM) / (PENALTY - SQUASH_FROM))
    return min(squashed, math.nextafter(PENALTY, 0.0))


E_BOUNDS = (0.01, 1.0e6)
"""Eq (20): open bounds of each weighting coefficient e1, e2, e3."""


def after_transient(time, transient: float) -> np.ndarray:
    """The samples every statistic of a record is taken over: those at ``time >= transient`` (the sample at the
    transient itself counts; the recorded times as they are, with no tolerance). A boolean mask over `time`."""
    return np.asarray(time) >= transient


class RmsResult(NamedTuple):
    """Stationary RMS values of the three indicators and of the control force."""

    acc: float  #: RMS of the cabin acceleration zs'' [m/s^2]
    travel: float  #: RMS of the suspension travel zs - zu [m]
    pontoon: float  #: RMS of the pontoon dynamic displacement zu - w [m]
    U: float  #: RMS of the control force U [N]

    def indicators(self) -> np.ndarray:
        """The three indicators (acc, travel, pontoon) as an array."""
        return np.array([self.acc, self.travel, self.pontoon])


class Fitness(NamedTuple):
    """Eq (19) value with the constraint status of eqs (20)-(21)."""

    value: float  #: O of eq (19), penalised when infeasible
    objective: float  #: O of eq (19) without penalty
    ratios: tuple[float, float, float]  #: controlled / passive RMS of (acc, travel, pontoon)
    feasible: bool  #: True when (20) and (21) hold


class Analysis(NamedTuple):
    """Result of `analyze`: passive vs LQR for one scenario."""

    scenario: Scenario
    plant: PlantModel
    lqr: LqrResult
    passive: RmsResult
    controlled: RmsResult
    reduction_pct: dict[str, float]  #: 100 (1 - controlled/passive) per indicator
    fitness: Fitness


class KpSweep(NamedTuple):
    """Result of `kp_sweep` (Figure 3): passive RMS vs pontoon stiffness."""

    kp: np.ndarray  #: pontoon stiffness [N/m]
    acc: np.ndarray  #: RMS zs'' [m/s^2]
    travel: np.ndarray  #: RMS zs - zu [m]
    pontoon: np.ndarray  #: RMS zu - w [m]
    force: np.ndarray  #: RMS of the dynamic pontoon force kp (zu - w) [N]


def stationary_covariance(plant: PlantModel, K: np.ndarray | None = None) -> np.ndarray:
    """Stationary state covariance S of x' = (A - B K) x + G omega (Lyapunov equation).

    Parameters
    ----------
    plant : PlantModel
    K : (1, 5) array_like, optional
        State feedback U = -K x; None for the passive suspension (U = 0).

    Raises
    ------
    ValueError
        If the closed loop is not asymptotically stable (no stationary distribution).
    """
    Acl = _closed_loop(plant, K)
    eig = np.linalg.eigvals(Acl)
    if not np.all(eig.real < 0):
        raise ValueError(f"closed loop is not stable (max Re(eig) = {eig.real.max():g} 1/s)")
    S = scipy.linalg.solve_continuous_lyapunov(Acl, -plant.G @ plant.G.T)
    return 0.5 * (S + S.T)


def stationary_rms(plant: PlantModel, K: np.ndarray | None = None) -> RmsResult:
    """Exact stationary RMS of y = [zs'', zs - zu, zu - w] = (C - D K) x and of U = -K x."""
    S = stationary_covariance(plant, K)
    C = plant.C if K is None else plant.C - plant.D @ np.asarray(K, dtype=float).reshape(1, -1)  # y = (C - D K) x
    y = np.sqrt(np.diag(C @ S @ C.T))
    if K is None:
        u = 0.0
    else:
        k = np.asarray(K, dtype=float).reshape(-1)
        u = math.sqrt(float(k @ S @ k))
    return RmsResult(float(y[0]), float(y[1]), float(y[2]), u)


def record_response(plant: PlantModel, omega, K: np.ndarray | None = None) -> np.ndarray:
    """H (n, 4), complex: y = (acc, travel, pontoon) and U of the linear model per unit elevation cos(omega_i t)
    at each encounter frequency |omega_i| (see `record_rms`, which sums them over a record)."""
    w_e = np.abs(np.asarray(omega, dtype=float)).reshape(-1)
    k = np.zeros(5) if K is None else np.asarray(K, dtype=float).reshape(-1)
    A, b_u = plant.A[:4, :4], plant.B[:4, 0]
    acl = A - np.outer(b_u, k[:4])
    bcl = plant.A[:4, 4] - b_u * k[4]
    x = np.linalg.solve(1j * w_e[:, None, None] * np.eye(4) - acl, np.broadcast_to(bcl, (w_e.size, 4))[..., None])
    x = x[..., 0]  # (n, 4): the vessel's states per unit elevation
    u = -(x @ k[:4]) - k[4]
    y = x @ plant.C[:, :4].T + plant.C[:, 4] + u[:, None] * plant.D[:, 0]  # (n, 3): y = C x + D U
    return np.column_stack([y, u])


def response_rms(H: np.ndarray, amplitude) -> RmsResult:
    """The RMS of y and U over a record of components `amplitude` whose responses are H (`record_response`)."""
    a = np.asarray(amplitude, dtype=float).reshape(-1)
    r = np.sqrt((a[:, None] ** 2 / 2.0 * np.abs(H) ** 2).sum(axis=0))
    return RmsResult(float(r[0]), float(r[1]), float(r[2]), float(r[3]))


def record_rms(plant: PlantModel, omega, amplitude, K: np.ndarray | None = None) -> RmsResult:
    """RMS of y and U of the linear model (eq 2) driven by an elevation w(t) = sum a_i cos(omega_i t + phi_i).

    The elevation is an input here, not the state of eq (3): the vessel's four states follow
    x_v' = (A_v - B_v K_v) x_v + (a_w - B_v K_w) w, with A_v, a_w, B_v the rows and columns of `plant`
    for the vessel and U = -K x = -K_v x_v - K_w w. Each component contributes a_i² |H(j omega_i)|² / 2
    (the mean square of a cosine through the frequency response H, `record_response`), the RMS over the
    record's components with incommensurate frequencies (`wavecat.waves.SpectralSea`: its encounter
    frequencies and amplitudes). Exact for the linear model; no time-domain simulation.
    """
    return response_rms(record_response(plant, omega, K), amplitude)


def reduction_pct(passive: RmsResult, controlled: RmsResult) -> dict[str, float]:
    """Reduction 100 (1 - controlled / passive) [%] of each indicator."""
    return {
        name: float(100.0 * (1.0 - c / p))
        for name, c, p in zip(OUTPUTS, controlled.indicators(), passive.indicators(), strict=True)
    }


class Constraint(NamedTuple):
    """One design constraint of a candidate: ``value <= limit`` (`fitness` with ``constraints``)."""

    name: str  #: what is limited, for the reader
    value: float  #: the candidate's
    limit: float  #: the largest value allowed (> 0)


OBJECTIVES = ("eq19", "wrms", "msdv")
"""What the GA minimises: eq (19), the sum of the three RMS ratios (the paper); ``wrms``, the ratio of
the ISO 2631-1 Wk-weighted RMS cabin acceleration (comfort); ``msdv``, the ratio of the motion
sickness dose value (Wf). The constraints are eq (20)-(21) in every case: no RMS ratio may reach 1."""


def fitness(
    passive: RmsResult,
    controlled: RmsResult,
    e: tuple[float, float, float] | None = None,
    *,
    objective: str = "eq19",
    measures: tuple[float, float] | None = None,
    constraints: tuple[Constraint, ...] | None = None,
) -> Fitness:
    """GA fitness of eq (19) (or another `OBJECTIVES` entry) with constraints (20)-(21) and the documented penalty.

    Parameters
    ----------
    passive, controlled : RmsResult
        RMS of the passive and the controlled suspension (same wave).
    e : (e1, e2, e3), optional
        The candidate's weights, to check eq (20); None skips that check.
    objective : {"eq19", "wrms", "msdv"}
        The objective O: eq (19), or the controlled / passive ratio of `measures`.
    measures : (passive, controlled), optional
        The comfort measure of the two suspensions (`wavecat.indicators.Comfort` ``wrms`` or
        ``msdv``); needed unless the objective is eq19.
    constraints : tuple of Constraint, optional
        Design limits in place of eq (21) (`wavecat.design`: a craft's force budget and stroke): feasible
        when every ``value <= limit``, the violation ``sum(max(value / limit - 1, 0))``. None: eq (21),
        every RMS ratio below 1 (the paper). Eq (20) holds in both cases.

    Returns
    -------
    Fitness
    """
    if objective not in OBJECTIVES:
        raise InvalidValue("objective", objective, f"one of {', '.join(OBJECTIVES)}")
    if objective != "eq19" and measures is None:
        raise InvalidValue("measures", measures, f"(passive, controlled) values of {objective}")
    p = passive.indicators()
    c = controlled.indicators()
    comfort_ok = objective == "eq19" or (all(math.isfinite(m) for m in measures) and measures[0] > 0)
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(p)) and np.all(p > 0) and comfort_ok):
        nan = (math.nan, math.nan, math.nan)
        return Fitness(FAILED_FITNESS, math.nan, nan, False)
    ratios = c / p
    objective = float(ratios.sum()) if objective == "eq19" else float(measures[1] / measures[0])
    if constraints is None:  # eq (21)
        violation = float(np.maximum(ratios - 1.0, 0.0).sum())
        feasible = bool(np.all(ratios < 1.0))
    else:
        for k in constraints:
            if not (k.limit > 0 and math.isfinite(k.limit)):
                raise InvalidValue(f"the limit of {k.name}", k.limit, "a finite number > 0")
        if not all(math.isfinite(k.value) for k in constraints):
            return Fitness(FAILED_FITNESS, math.nan, (math.nan, math.nan, math.nan), False)
        violation = float(sum(max(k.value / k.limit - 1.0, 0.0) for k in constraints))
        feasible = all(k.value <= k.limit for k in constraints)
    if e is not None:
        lo, hi = E_BOUNDS
        for ei in e:
            if not (lo < ei < hi):
                feasible = False
                violation += abs(math.log10(ei / (lo if ei <= lo else hi))) if ei > 0 else math.inf
    if feasible:
        value = feasible_value(objective)
    else:  # a measure that overflows (or an e_i <= 0) is the worst finished candidate, not a failed one
        measure = objective + PENALTY * violation
        value = min(PENALTY * (1.0 + math.log1p(measure / PENALTY)), INFEASIBLE_TOP)
    return Fitness(value, objective, tuple(float(r) for r in ratios), feasible)


def fitness_band(value: float) -> str:
    """Which band of the monotone order a fitness value lies in: 'feasible' (< PENALTY),
    'infeasible' ([PENALTY, INFEASIBLE_MAX)) or 'failed' (>= FAILED_FITNESS)."""
    if value < PENALTY:
        return "feasible"
    return "infeasible" if value < INFEASIBLE_MAX else "failed"


def analyze(scenario: Scenario | None = None, force_at: str = "pontoon") -> Analysis:
    """Passive vs LQR-controlled stationary performance for a scenario (section 5).

    Parameters
    ----------
    scenario : Scenario, optional
        Default: the `paper-as-printed` preset values (`Scenario()`).
    force_at : {"pontoon", "strut"}
        Where the control force acts (`wavecat.plant.FORCE_AT`; the paper's: the pontoon).

    Returns
    -------
    Analysis
        Named tuple with the plant, the LQR result, passive and controlled RMS, reductions in %
        and the fitness of eq (19).
    """
    sc = scenario if scenario is not None else Scenario()
    plant = state_space(sc.vessel, sc.wave, force_at)
    design = lqr_design(plant, sc.weights)
    passive = stationary_rms(plant)
    controlled = stationary_rms(plant, design.K)
    e = sc.weights.e
    return Analysis(
        scenario=sc,
        plant=plant,
        lqr=design,
        passive=passive,
        controlled=controlled,
        reduction_pct=reduction_pct(passive, controlled),
        fitness=fitness(passive, controlled, e),
    )


def kp_sweep(kp_values: np.ndarray, scenario: Scenario | None = None) -> KpSweep:
    """Figure 3: passive (U = 0) RMS of the indicators and of the dynamic pontoon force vs kp.

    Parameters
    ----------
    kp_values : array_like
        Pontoon stiffnesses [N/m], each > 0.
    scenario : Scenario, optional
        Other parameters (default `Scenario()`).
    """
    sc = scenario if scenario is not None else Scenario()
    kp = np.asarray(kp_values, dtype=float)
    rows = np.empty((kp.size, 3))
    for i, k in enumerate(kp):
        s = sc.replace(kp=float(k))
        rows[i] = stationary_rms(state_space(s.vessel, s.wave)).indicators()
    return KpSweep(kp=kp, acc=rows[:, 0], travel=rows[:, 1], pontoon=rows[:, 2], force=kp * rows[:, 2])


def _closed_loop(plant: PlantModel, K: np.ndarray | None) -> np.ndarray:
    if K is None:
        return np.array(plant.A)
    K = np.asarray(K, dtype=float).reshape(1, -1)
    return plant.A - plant.B @ K
