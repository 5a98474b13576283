"""Section 4.3: tuning the LQR weights (e1, e2, e3) to minimise the fitness of eqs (19)-(21).

The pieces the tuning loop is made of, free of any FMI:

- `SearchSpace`: the variables the optimiser moves. ``linear`` searches e itself within the
  bounds of eq (20), as the paper does; ``log10`` searches log10(e) within log10 of the bounds.
- `Evaluation`: one candidate's fitness (eq 19 with the penalty of `wavecat.analysis.fitness`),
  its RMS values, and the error that made it fail, if any.
- `AnalyticFitness`: the fast backend: the exact stationary RMS (Lyapunov equation) of the
  continuous model of eq (4). The co-simulation backend lives in
  `wavecat.orchestrator.studies.cosim_fitness`
  and returns the same `Evaluation`.
- `differential_evolution`: scipy's differential evolution over the same space and fitness, a
  second method to cross-check the GA (`wavecat.ga`).

Why ``log10`` finds better optima. The bounds of eq (20) span eight decades (0.01 to 1e6), and
the weights that matter differ by five of them: the reported optimum is (951632, 6.58, 15.25).
A uniform initial population in the linear box puts 99.9 % of its values above 1000, heuristic
crossover moves along the segment between parents, and the mutation steps scale with the range
(1e6), so the region of small e2 and e3 is reached only by chance and explored coarsely: the
result depends strongly on the seed. In log10 space each decade gets the same share of the
initial population and the same resolution, and the fitness is a smooth function of log10 e
(the Riccati solution depends on the ratios of the weights), so the GA converges to the same
optimum from different seeds. `docs/ga.md` shows both on the same seeds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
import scipy.optimize

from .analysis import (
    E_BOUNDS,
    FAILED_FITNESS,
    OBJECTIVES,
    Fitness,
    RmsResult,
    fitness,
    record_response,
    response_rms,
    stationary_rms,
)
from .design import record_comfort
from .ga import validate_bounds
from .lqr import lqr_gain
from .params import InvalidValue, LqrWeights, Scenario
from .plant import state_space

__all__ = [
    "SPACES",
    "SearchSpace",
    "Evaluation",
    "failed_evaluation",
    "DIVERGENCE_BOUND",
    "divergence_time",
    "diverging",
    "AnalyticFitness",
    "DeResult",
    "differential_evolution",
]

SPACES = ("linear", "log10")


class SearchSpace:
    """The optimiser's variables y and their map to the weights e = (e1, e2, e3).

    Parameters
    ----------
    space : {"linear", "log10"}
        ``linear``: y = e. ``log10``: y = log10(e).
    bounds : (low, high)
        Bounds of every e_i (default eq 20: 0.01 and 1e6), low < high, both > 0 for log10.
    """

    def __init__(self, space: str = "linear", bounds: tuple[float, float] = E_BOUNDS):
        if space not in SPACES:
            raise InvalidValue("space", space, f"one of {', '.join(SPACES)}")
        lo, hi = (float(b) for b in bounds)
        validate_bounds([lo], [hi])
        if space == "log10" and lo <= 0:
            raise ValueError(f"bounds = [{lo!r}, {hi!r}] are invalid for space log10: must be > 0")
        self.space, self.bounds = space, (lo, hi)
        y = (math.log10(lo), math.log10(hi)) if space == "log10" else (lo, hi)
        self.lb, self.ub = np.full(3, y[0]), np.full(3, y[1])

    def weights(self, Y) -> np.ndarray:
        """e for rows of y: an (m, 3) array."""
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        return 10.0**Y if self.space == "log10" else Y.copy()

    def __repr__(self) -> str:
        return f"SearchSpace({self.space!r}, bounds={self.bounds})"


class Evaluation(NamedTuple):
    """One candidate's fitness."""

    e: tuple[float, float, float]  #: the weights
    fitness: Fitness  #: eq (19) with constraints and penalty
    rms: RmsResult | None  #: RMS of the controlled system (None if it failed)
    error: str | None  #: why the evaluation failed, else None
    seconds: float  #: wall time of the evaluation

    @property
    def value(self) -> float:
        return self.fitness.value


DIVERGENCE_BOUND = 1.0
"""[m] A co-simulated candidate whose suspension travel zs - zu or pontoon displacement zu - w
leaves +-1 m is diverging: that is four radii of the pontoon (R = 0.25 m) and over 400 times the
largest stationary RMS travel of any stable candidate (about 2 mm). Its co-simulation is stopped
there (`diverging`) and it fails with the fraction of the window it survived."""


def diverging(travel: np.ndarray, pontoon: np.ndarray) -> str | None:
    """None while |travel| and |pontoon| stay within `DIVERGENCE_BOUND`; otherwise a message
    naming the first value that left it (a NaN leaves it too)."""
    for name, x in (("suspension travel zs - zu", travel), ("pontoon displacement zu - w", pontoon)):
        bad = ~(np.abs(x) <= DIVERGENCE_BOUND)
        if bad.any():
            return f"{name} = {float(x[np.argmax(bad)]):.3g} m left +-{DIVERGENCE_BOUND:g} m: the loop diverges"
    return None


def divergence_time(time: np.ndarray, travel: np.ndarray, pontoon: np.ndarray) -> float | None:
    """The first sample time at which |travel| or |pontoon| leaves `DIVERGENCE_BOUND` (or is NaN);
    None if neither does.

    The graded penalty of `failed_evaluation` ranks diverging candidates by this time, at the
    resolution of the record (every base step), not of the watch that stops the run: with high
    gains most loops of the initial population leave the bound within the first second.
    """
    bad = ~(np.abs(np.asarray(travel)) <= DIVERGENCE_BOUND) | ~(np.abs(np.asarray(pontoon)) <= DIVERGENCE_BOUND)
    if not bad.any():
        return None
    return float(np.asarray(time)[np.argmax(bad)])


def failed_evaluation(e: Sequence[float], error: str, seconds: float = 0.0, completed: float = 0.0) -> Evaluation:
    """The Evaluation of a candidate that could not be evaluated, with the reason.

    Its fitness is ``FAILED_FITNESS (2 - completed)``, with `completed` in [0, 1] the fraction of
    the simulated time the candidate survived: between 1e6 and 2e6, far above every candidate
    that was evaluated, and graded so that among diverging controllers (a sampled LQR with too
    high gains) the slower-diverging ones rank first, which leads the population towards the
    stable ones (the "guiding" penalty of the text after eq 21).
    """
    c = min(1.0, max(0.0, float(completed))) if math.isfinite(completed) else 0.0
    nan3 = (math.nan, math.nan, math.nan)
    fit = Fitness(FAILED_FITNESS * (2.0 - c), math.nan, nan3, False)
    return Evaluation(tuple(float(x) for x in e), fit, None, error, seconds)


class AnalyticFitness:
    """Fitness of eq (19) (or a comfort objective) from the exact RMS of the linear model (`wavecat.analysis`).

    Parameters
    ----------
    scenario : Scenario
        Vessel, wave and R; its e1..e3 are replaced by each candidate's.
    force_at : {"pontoon", "strut"}
        Where the control force acts (`wavecat.plant.FORCE_AT`).
    sea : SpectralSea, optional
        The candidates' sea: its record of `seed` through the linear model (`wavecat.analysis.record_rms`,
        exact), the LQR designed on the scenario's eq (3) as in the FMU. None (default): the stationary RMS
        under eq (3) (Lyapunov), the paper's.
    seed : int
        The record's seed (with `sea`).
    objective : {"eq19", "wrms", "msdv"}
        What is minimised (`wavecat.analysis.OBJECTIVES`); ``wrms`` and ``msdv`` (the Wk- and Wf-weighted
        RMS ratios, `wavecat.design.record_comfort`) need `sea`.
    limits : DesignLimits, optional
        The craft's design limits in place of eq (21) (`wavecat.design`); None: eq (21).

    Examples
    --------
    >>> from wavecat import PRESETS
    >>> f = AnalyticFitness(PRESETS["paper-reported"])
    >>> round(f.evaluate((951632.4648260964, 6.581172322675923, 15.251)).value, 4)
    1.0472
    """

    def __init__(self, scenario: Scenario, force_at: str = "pontoon", *, sea=None, seed: int = 1,
                 objective: str = "eq19", limits=None):  # fmt: skip
        if objective not in OBJECTIVES:
            raise InvalidValue("objective", objective, f"one of {', '.join(OBJECTIVES)}")
        if objective != "eq19" and sea is None:
            raise InvalidValue("objective", objective, "eq19 without a sea state (the comfort measures are of a "
                               "sea record: give a sea state)")  # fmt: skip
        self.scenario, self.objective, self.limits = scenario, objective, limits
        self.plant = state_space(scenario.vessel, scenario.wave, force_at)
        self.record = None if sea is None else sea.components_of(seed)[1:3]
        self.time_scale = 1.0 if sea is None else sea.time_scale
        self.passive, self.passive_measure = self._rms_and_measure(None)

    def _rms_and_measure(self, K) -> tuple[RmsResult, float | None]:
        """The RMS of the loop of gain K (None: passive) and its comfort measure (None for eq19): in a sea record
        from one frequency response (`record_response`), else the Lyapunov RMS under eq (3)."""
        if self.record is None:
            return stationary_rms(self.plant, K), None
        H = record_response(self.plant, self.record[0], K)
        if self.objective == "eq19":
            return response_rms(H, self.record[1]), None
        wk, wf = record_comfort(self.plant, *self.record, K, self.time_scale, response=H)
        return response_rms(H, self.record[1]), wk if self.objective == "wrms" else wf

    def evaluate(self, e: Sequence[float]) -> Evaluation:
        started = time.perf_counter()
        e = tuple(float(x) for x in e)
        try:
            w = LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=self.scenario.weights.R)
            K = lqr_gain(self.plant, w)
            rms, measure = self._rms_and_measure(K)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            return failed_evaluation(e, f"{type(exc).__name__}: {exc}", time.perf_counter() - started)
        measures = None if measure is None else (self.passive_measure, measure)
        constraints = None if self.limits is None or not math.isfinite(rms.travel) else self.limits.constraints(rms)
        f = fitness(self.passive, rms, e, objective=self.objective, measures=measures, constraints=constraints)
        return Evaluation(e, f, rms, None, time.perf_counter() - started)

    def __call__(self, E) -> list[Evaluation]:
        """Evaluations of the rows of E, an (m, 3) array of weights."""
        return [self.evaluate(row) for row in np.atleast_2d(E)]


class DeResult(NamedTuple):
    """Result of `differential_evolution`."""

    x: np.ndarray  #: best point in the search space
    fitness: float
    generations: int
    evaluations: int
    best: np.ndarray  #: best fitness after each generation (0 = initial population)


def differential_evolution(
    evaluate: Callable[[np.ndarray], Any],
    lb,
    ub,
    *,
    population_size: int = 100,
    generations: int = 20,
    seed: int = 0,
    callback: Callable[[int, float, np.ndarray], Any] | None = None,
) -> DeResult:
    """`scipy.optimize.differential_evolution` with the GA's budget, to cross-check it.

    ``best1bin``, mutation (0.5, 1), recombination 0.7, Latin-hypercube start, no polishing and no
    early stop, with ``ceil(population_size / n)`` members per variable, so that a run costs about
    as many evaluations as the GA with the same population and generations. Candidates of a
    generation are evaluated in one call ``evaluate(X)`` (X of shape (m, n)), as in `wavecat.ga`.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(X) -> m fitness values``.
    lb, ub : array_like
        Bounds of the search space.
    population_size, generations : int
        Total population (rounded up to a multiple of n) and generations after the first.
    seed : int
        Seed: the same seed gives the same run.
    callback : callable, optional
        ``callback(generation, best, x_best)`` after each generation.
    """
    lo, hi = validate_bounds(lb, ub)
    if population_size < 5:
        raise ValueError(f"population_size = {population_size!r} is invalid for differential evolution: must be >= 5")
    if generations < 0:
        raise InvalidValue("generations", generations, ">= 0")
    n = lo.size
    best: list[float] = []
    count = [0, math.inf, None]  # evaluations, best value, best x

    def batch(X: np.ndarray) -> np.ndarray:  # scipy passes (n, S)
        Xr = np.atleast_2d(X.T)
        s = np.asarray(evaluate(Xr), dtype=float).reshape(-1)
        s = np.where(np.isfinite(s), s, FAILED_FITNESS)
        count[0] += s.size
        i = int(np.argmin(s))
        if s[i] < count[1]:
            count[1], count[2] = float(s[i]), Xr[i].copy()
        best.append(count[1])
        if callback is not None:
            callback(len(best) - 1, count[1], count[2])
        return s

    res = scipy.optimize.differential_evolution(
        batch, list(zip(lo, hi, strict=True)), maxiter=generations, popsize=math.ceil(population_size / n),
        tol=0.0, atol=0.0, polish=False, rng=np.random.default_rng(seed), vectorized=True, updating="deferred",
    )  # fmt: skip
    return DeResult(np.asarray(res.x), float(res.fun), len(best) - 1, count[0], np.array(best))
