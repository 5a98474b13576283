"""wavecat.tuning: search spaces, the analytic fitness, the DE cross-check, and the GA on the real problem."""

import math

import numpy as np
import pytest

from wavecat.analysis import FAILED_FITNESS, analyze
from wavecat.ga import ga
from wavecat.lqr import lqr_design, lqr_gain
from wavecat.plant import state_space
from wavecat.presets import PRESETS
from wavecat.tuning import AnalyticFitness, SearchSpace, differential_evolution, failed_evaluation

PAPER_E = (951632.4648260964, 6.581172322675923, 15.251)


def test_search_spaces_map_to_the_bounds_of_eq_20():
    lin, log = SearchSpace("linear"), SearchSpace("log10")
    np.testing.assert_array_equal(lin.lb, [0.01] * 3)
    np.testing.assert_array_equal(log.ub, [6.0] * 3)
    np.testing.assert_allclose(log.weights([[-2.0, 0.0, 6.0]]), [[0.01, 1.0, 1e6]], rtol=1e-15)
    with pytest.raises(ValueError, match="space = 'log' is invalid"):
        SearchSpace("log")
    with pytest.raises(ValueError, match="invalid for space log10: must be > 0"):
        SearchSpace("log10", (0.0, 1.0))


def test_fast_gain_equals_the_python_control_design():
    sc = PRESETS["paper-reported"]
    plant = state_space(sc.vessel, sc.wave)
    np.testing.assert_allclose(lqr_gain(plant, sc.weights), lqr_design(plant, sc.weights).K, rtol=1e-9)


@pytest.mark.parametrize("preset", list(PRESETS))
def test_analytic_fitness_equals_analyze(preset):
    # two paths: python-control + analyze vs scipy CARE + the tuning backend
    sc = PRESETS[preset]
    ev = AnalyticFitness(sc).evaluate(PAPER_E)
    assert ev.error is None and ev.value == pytest.approx(analyze(sc).fitness.value, rel=1e-9)


def test_failed_candidates_rank_behind_all_and_by_survival():
    a, b = failed_evaluation((1, 1, 1), "x", completed=0.0), failed_evaluation((1, 1, 1), "x", completed=0.75)
    assert a.value == 2 * FAILED_FITNESS and b.value == pytest.approx(1.25 * FAILED_FITNESS)
    assert b.value < a.value and math.isnan(a.fitness.objective) and not a.fitness.feasible


def test_ga_beats_the_papers_weights_and_agrees_with_differential_evolution():
    sc = PRESETS["paper-as-printed"]
    f = AnalyticFitness(sc)
    space = SearchSpace("log10")

    def evaluate(Y):
        return [ev.value for ev in f(space.weights(Y))]

    res = ga(evaluate, space.lb, space.ub, seed=0)
    de = differential_evolution(evaluate, space.lb, space.ub, seed=0)
    assert res.evaluations == 1900 and 1900 <= de.evaluations <= 2200
    paper = f.evaluate(PAPER_E).value
    assert res.fitness < paper - 0.2  # the paper's e is far from the optimum of this model (1.25)
    assert res.fitness == pytest.approx(de.fitness, rel=2e-3)  # two methods, one optimum
    # the optimum sits at the upper bound of e2 (eq 20 is active)
    assert space.weights(res.x)[0, 1] > 9e5 and space.weights(de.x)[0, 1] > 9e5


@pytest.mark.long
def test_log10_space_is_more_reliable_than_linear_on_the_same_seeds():
    """docs/ga.md: the worst of three seeds is better in log10 space (Table 2 settings otherwise)."""
    f = AnalyticFitness(PRESETS["paper-reported"])
    worst = {}
    for name in ("linear", "log10"):
        space = SearchSpace(name)
        runs = [ga(lambda Y, s=space: [ev.value for ev in f(s.weights(Y))], space.lb, space.ub, seed=k)
                for k in range(3)]  # fmt: skip
        worst[name] = max(r.fitness for r in runs)
    assert worst["log10"] < worst["linear"], worst


def test_de_is_reproducible():
    f = AnalyticFitness(PRESETS["paper-as-printed"])
    space = SearchSpace("log10")

    def ev(Y):
        return [e.value for e in f(space.weights(Y))]

    a = differential_evolution(ev, space.lb, space.ub, population_size=12, generations=3, seed=4)
    b = differential_evolution(ev, space.lb, space.ub, population_size=12, generations=3, seed=4)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.best, b.best)
