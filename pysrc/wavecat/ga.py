"""A real-coded genetic algorithm with the semantics of MATLAB's ``ga`` as configured in Table 2.

Section 4.3 tunes the LQR weights X = (e1, e2, e3) with MATLAB's ``ga``; Table 2 lists its
settings. `GaOptions` holds them as defaults. The fitness function is injected: `ga` calls
``evaluate(X)`` with an (m, n) array of candidates (one per row) and expects m fitness values,
so the caller decides how (and where, in parallel) candidates are evaluated.

One generation, as MATLAB's documented algorithm (``stepGA``) makes it, for a population of N
with E elite::

    n_xover = round(crossover_fraction * (N - E))       crossover children
    n_mut   = N - E - n_xover                           mutation children
    n_par   = 2 n_xover + n_mut                         parents to select

1. *Rank fitness scaling* (``fitscalingrank``): the individual of rank r (1 = lowest score) gets
   the expectation 1 / sqrt(r), scaled so that the expectations sum to n_par.
2. *Stochastic uniform selection* (``selectionstochunif``): n_par equally spaced pointers, step
   1 / n_par and a random offset in [0, 1 / n_par), walk the wheel of cumulative expectations;
   the selected parents are then shuffled (MATLAB does so against locality effects).
3. *Elite*: the E lowest scores pass unchanged, with their scores (they are not re-evaluated).
4. *Heuristic crossover* (``crossoverheuristic``, ratio 1.2): for each pair of parents the child
   lies beyond the better parent, child = worse + ratio (better - worse). A child outside the
   bounds is replaced by the arithmetic mix alpha p1 + (1 - alpha) p2, alpha ~ U(0, 1).
5. *Adaptive feasible mutation* (``mutationadaptfeasible``): a step size sigma starts at 1 (for
   the first two generations), is multiplied by 4 (at most 1) after a generation that lowered the
   best score and divided by 4 (at least sqrt(eps)) otherwise. Each mutant moves from its parent
   along a random direction of a positive spanning set (a random orthonormal basis Q and -Q, plus
   the inward normals of active bounds), by sigma times the range of each variable. The
   directions are tried in random order and the first whose step stays within the bounds is
   taken; if none does, the step is halved and the directions are tried again.
6. The next population is [elite; crossover children; mutation children]; the N - E children
   are evaluated in one call of ``evaluate``.

MATLAB's sources are not public; steps 1-4 follow their documented formulas, step 5 follows the
documented behaviour ("randomly generates directions that are adaptive with respect to the last
successful or unsuccessful generation; chooses a direction and step length that satisfies
bounds"). The structure and the settings are MATLAB's, the random streams are not: the same seed
does not reproduce MATLAB's numbers, but reproduces this implementation's bit for bit.

Stopping (MATLAB's rules for the options of Table 2): after ``max_generations`` generations, or
when the average relative change of the best score over the last ``max_stall_generations``
generations, (best[g - S] - best[g]) / (S max(1, |best[g]|)), is at most
``function_tolerance``. With Table 2 (20 generations, stall 20, tolerance 1e-100) a run makes all
20 generations: N + 20 (N - E) = 1900 evaluations.

The state of a run after each generation is a `GaState`; it serialises to JSON exactly (floats
and the PCG64 generator state round-trip), so a run can be checkpointed and resumed with the same
result as an uninterrupted one.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np

from .params import InvalidValue

__all__ = [
    "GaOptions",
    "GaState",
    "GaResult",
    "ga",
    "ga_start",
    "ga_step",
    "stop_reason",
    "validate_bounds",
    "rank_scaling",
    "stochastic_uniform",
    "heuristic_crossover",
]

_SQRT_EPS = math.sqrt(np.finfo(float).eps)


MAX_POPULATION = 100_000
"""The largest population (the population and its scores are held in memory and checkpointed)."""
MAX_GENERATIONS = 100_000
"""The most generations of one run (Table 2 runs 20)."""


@dataclass(frozen=True)
class GaOptions:
    """Settings of `ga`; the defaults are Table 2 of the paper.

    Fixed by Table 2 and not options here: real coding, uniform initial population within the
    bounds, rank fitness scaling, stochastic uniform selection, heuristic crossover and adaptive
    feasible mutation (see the module docstring).
    """

    population_size: int = 100  #: N, individuals per generation
    elite_count: int = 10  #: E, best individuals kept unchanged
    crossover_fraction: float = 0.4  #: share of the N - E children made by crossover
    crossover_ratio: float = 1.2  #: heuristic crossover: how far beyond the better parent
    max_generations: int = 20  #: generations after the initial population
    max_stall_generations: int = 20  #: S of the stall test
    function_tolerance: float = 1e-100  #: tolerance of the stall test

    def __post_init__(self) -> None:
        def bad(name: str, rule: str) -> InvalidValue:
            return InvalidValue(name, getattr(self, name), rule)

        for name in ("population_size", "elite_count", "max_generations", "max_stall_generations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer):
                raise bad(name, "an integer")
        if not 2 <= self.population_size <= MAX_POPULATION:
            raise bad("population_size", f"in [2, {MAX_POPULATION}]")
        if not 0 <= self.elite_count < self.population_size:
            raise bad("elite_count", f"in [0, population_size - 1 = {self.population_size - 1}]")
        if not (math.isfinite(self.crossover_fraction) and 0.0 <= self.crossover_fraction <= 1.0):
            raise bad("crossover_fraction", "in [0, 1]")
        if not (math.isfinite(self.crossover_ratio) and self.crossover_ratio > 0.0):
            raise bad("crossover_ratio", "> 0")
        if not 0 <= self.max_generations <= MAX_GENERATIONS:
            raise bad("max_generations", f"in [0, {MAX_GENERATIONS}]")
        if self.max_stall_generations < 1:
            raise bad("max_stall_generations", ">= 1")
        if not (self.function_tolerance >= 0.0):
            raise bad("function_tolerance", ">= 0")

    @property
    def counts(self) -> tuple[int, int, int]:
        """(elite, crossover, mutation) children per generation."""
        rest = self.population_size - self.elite_count
        n_xover = int(round(self.crossover_fraction * rest))
        return self.elite_count, n_xover, rest - n_xover

    def evaluations(self, generations: int | None = None) -> int:
        """Fitness evaluations of a run of `generations` (default max_generations) generations."""
        g = self.max_generations if generations is None else generations
        return self.population_size + g * (self.population_size - self.elite_count)

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class GaState:
    """Everything a run needs to continue after `generation` (JSON round-trip exact)."""

    generation: int  #: 0 for the evaluated initial population
    population: np.ndarray  #: (N, n) individuals
    scores: np.ndarray  #: (N,) fitness values
    step_size: float  #: sigma of the adaptive feasible mutation
    best: list[float]  #: best score of each generation 0..generation
    mean: list[float]  #: mean score of each generation
    best_x: list[list[float]]  #: best individual of each generation
    evaluations: int  #: fitness evaluations so far
    rng: dict[str, Any]  #: numpy bit-generator state
    lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ub: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def to_json(self) -> str:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        for k in ("population", "scores", "lb", "ub"):
            d[k] = np.asarray(d[k]).tolist()
        return json.dumps(d)

    @classmethod
    def from_json(cls, text: str) -> GaState:
        d = json.loads(text)
        for k in ("population", "scores", "lb", "ub"):
            d[k] = np.array(d[k], dtype=float)
        return cls(**d)


class GaResult(NamedTuple):
    """Result of `ga`."""

    x: np.ndarray  #: best individual found
    fitness: float  #: its score
    generations: int  #: generations made after the initial population
    evaluations: int  #: calls of the fitness per candidate
    stop_reason: str  #: "generations", "stall" or "callback"
    best: np.ndarray  #: best score per generation (0..generations), Figure 15
    mean: np.ndarray  #: mean score per generation
    state: GaState  #: the final state


def validate_bounds(lb, ub) -> tuple[np.ndarray, np.ndarray]:
    """Finite bounds with lb < ub elementwise, as float arrays; ValueError naming the bad pair."""
    lo, hi = np.atleast_1d(np.asarray(lb, dtype=float)), np.atleast_1d(np.asarray(ub, dtype=float))
    if lo.shape != hi.shape or lo.ndim != 1 or lo.size == 0:
        raise ValueError(f"bounds must be two vectors of one length, got {lo.shape} and {hi.shape}")
    for i, (a, b) in enumerate(zip(lo.tolist(), hi.tolist(), strict=True)):
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise ValueError(
                f"bounds of variable {i + 1} = [{a!r}, {b!r}] are invalid: must be finite with lower < upper"
            )
    return lo, hi


def _scores(evaluate: Callable, X: np.ndarray) -> np.ndarray:
    s = np.asarray(evaluate(X), dtype=float).reshape(-1)
    if s.shape != (X.shape[0],):
        raise ValueError(f"evaluate returned {s.size} values for {X.shape[0]} candidates")
    return np.where(np.isnan(s), np.inf, s)


def _record(state: GaState) -> None:
    i = int(np.argmin(state.scores))
    state.best.append(float(state.scores[i]))
    finite = state.scores[np.isfinite(state.scores)]
    state.mean.append(float(finite.mean()) if finite.size else math.inf)
    state.best_x.append(state.population[i].tolist())


def ga_start(evaluate: Callable, lb, ub, options: GaOptions, seed: int) -> GaState:
    """Generation 0: a uniform random population within [lb, ub], evaluated."""
    lo, hi = validate_bounds(lb, ub)
    rng = np.random.Generator(np.random.PCG64(seed))
    pop = lo + rng.random((options.population_size, lo.size)) * (hi - lo)
    state = GaState(0, pop, _scores(evaluate, pop), 1.0, [], [], [], options.population_size,
                    rng.bit_generator.state, lo, hi)  # fmt: skip
    _record(state)
    return state


def stop_reason(state: GaState, options: GaOptions) -> str | None:
    """Why the run stops after `state`, or None if it goes on."""
    g = state.generation
    if g >= options.max_generations:
        return "generations"
    S = options.max_stall_generations
    if g >= S:
        change = (state.best[g - S] - state.best[g]) / (S * max(1.0, abs(state.best[g])))
        if change <= options.function_tolerance:
            return "stall"
    return None


def ga_step(evaluate: Callable, state: GaState, options: GaOptions) -> GaState:
    """The next generation from `state` (a new state; `state` is not changed)."""
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = state.rng
    pop, scores, lo, hi = state.population, state.scores, state.lb, state.ub
    N, n = pop.shape
    n_elite, n_xover, n_mut = options.counts
    n_par = 2 * n_xover + n_mut

    order = np.argsort(scores, kind="stable")
    expectation = rank_scaling(scores, n_par)  # 1.
    parents = stochastic_uniform(expectation, n_par, rng.random() / n_par)  # 2.
    parents = parents[rng.permutation(n_par)]
    # 3. elite
    elite = pop[order[:n_elite]]
    elite_scores = scores[order[:n_elite]]
    # 4. heuristic crossover
    xover = np.empty((n_xover, n))
    for k in range(n_xover):
        i1, i2 = parents[2 * k], parents[2 * k + 1]
        p1, p2 = pop[i1], pop[i2]
        child = heuristic_crossover(p1, scores[i1], p2, scores[i2], options.crossover_ratio)
        if np.any(child < lo) or np.any(child > hi):
            alpha = rng.random()
            child = alpha * p1 + (1.0 - alpha) * p2
        xover[k] = child
    # 5. adaptive feasible mutation
    g = state.generation
    sigma = state.step_size
    if g < 2:
        sigma = 1.0
    elif state.best[g] < state.best[g - 1]:
        sigma = min(1.0, 4.0 * sigma)
    else:
        sigma = max(_SQRT_EPS, sigma / 4.0)
    span = hi - lo
    mutants = np.empty((n_mut, n))
    for k in range(n_mut):
        mutants[k] = _mutate(pop[parents[2 * n_xover + k]], lo, hi, span, sigma, rng)
    # 6. next generation
    kids = np.vstack([xover, mutants])
    new_pop = np.vstack([elite, kids])
    new_scores = np.concatenate([elite_scores, _scores(evaluate, kids)])
    new = GaState(g + 1, new_pop, new_scores, sigma, list(state.best), list(state.mean), list(state.best_x),
                  state.evaluations + kids.shape[0], rng.bit_generator.state, lo, hi)  # fmt: skip
    _record(new)
    return new


def rank_scaling(scores: np.ndarray, n_parents: int) -> np.ndarray:
    """Step 1: expectation 1 / sqrt(rank) (rank 1 = lowest score, ties in index order), summing to n_parents."""
    order = np.argsort(scores, kind="stable")
    expectation = np.empty(len(scores))
    expectation[order] = 1.0 / np.sqrt(np.arange(1, len(scores) + 1))
    return expectation * (n_parents / expectation.sum())


def stochastic_uniform(expectation: np.ndarray, n_parents: int, offset: float) -> np.ndarray:
    """Step 2: indices hit by n_parents pointers offset + j / n_parents on the cumulative wheel.

    `offset` is in [0, 1 / n_parents); individual i owns the wheel interval
    [sum(expectation[:i]), sum(expectation[:i + 1])) / n_parents.
    """
    wheel = np.cumsum(expectation) / n_parents
    pointers = offset + np.arange(n_parents) / n_parents
    return np.minimum(np.searchsorted(wheel, pointers, side="right"), len(expectation) - 1)


def heuristic_crossover(p1: np.ndarray, s1: float, p2: np.ndarray, s2: float, ratio: float) -> np.ndarray:
    """Step 4: the child worse + ratio (better - worse); parent 1 is the better one if s1 < s2."""
    return p2 + ratio * (p1 - p2) if s1 < s2 else p1 + ratio * (p2 - p1)


def _mutate(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, span: np.ndarray, sigma: float, rng) -> np.ndarray:
    n = x.size
    Q, Rm = np.linalg.qr(rng.standard_normal((n, n)))
    Q = Q * np.sign(np.diag(Rm))  # a uniformly random orthonormal basis
    dirs = [*Q.T, *(-Q.T)]
    tol = _SQRT_EPS * span
    for i in range(n):  # tangent cone of the active bounds: the inward normals
        if x[i] - lo[i] <= tol[i]:
            dirs.append(np.eye(n)[i])
        if hi[i] - x[i] <= tol[i]:
            dirs.append(-np.eye(n)[i])
    order = rng.permutation(len(dirs))
    step = sigma
    while step >= _SQRT_EPS * sigma:
        for j in order:
            trial = x + step * span * dirs[j]
            if np.all(trial >= lo) and np.all(trial <= hi):
                return trial
        step /= 2.0
    return x.copy()


def ga(
    evaluate: Callable[[np.ndarray], Any],
    lb,
    ub,
    options: GaOptions | None = None,
    *,
    seed: int = 0,
    state: GaState | None = None,
    callback: Callable[[GaState], Any] | None = None,
) -> GaResult:
    """Minimise a fitness over the box [lb, ub] with the genetic algorithm of the module docstring.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(X) -> scores``: X is an (m, n) array of candidates, the result m fitness values
        (NaN counts as +inf).
    lb, ub : array_like
        Bounds of the n variables, lb < ub.
    options : GaOptions, optional
        Default: Table 2.
    seed : int
        Seed of the PCG64 generator: the same seed gives the same run, bit for bit.
    state : GaState, optional
        Continue from this state (a checkpoint) instead of starting; `seed`, `lb`, `ub` are then
        taken from the state.
    callback : callable, optional
        ``callback(state)`` after every generation (generation 0 included), for logging and
        checkpoints; returning True stops the run (stop reason "callback").

    Returns
    -------
    GaResult

    Examples
    --------
    >>> res = ga(lambda X: ((X - 0.3) ** 2).sum(axis=1), [0, 0], [1, 1],
    ...          GaOptions(population_size=20, elite_count=2, max_generations=30), seed=1)
    >>> bool(np.all(abs(res.x - 0.3) < 0.05))
    True
    """
    opts = options if options is not None else GaOptions()
    if state is None:
        state = ga_start(evaluate, lb, ub, opts, seed)
        stopped = bool(callback(state)) if callback is not None else False
    else:
        if state.population.shape[0] != opts.population_size:
            raise ValueError(
                f"population_size = {opts.population_size} does not match the state's {state.population.shape[0]}"
            )
        stopped = False
    reason = "callback" if stopped else stop_reason(state, opts)
    while reason is None:
        state = ga_step(evaluate, state, opts)
        if callback is not None and callback(state):
            reason = "callback"
            break
        reason = stop_reason(state, opts)
    i = int(np.argmin(state.best))
    return GaResult(np.array(state.best_x[i]), state.best[i], state.generation, state.evaluations, reason,
                    np.array(state.best), np.array(state.mean), state)  # fmt: skip
