"""The genetic algorithm of wavecat.ga: MATLAB ga semantics (Table 2), reproducibility, checkpoints."""

import json
import math

import numpy as np
import pytest

from wavecat.ga import (
    GaOptions,
    GaState,
    ga,
    ga_start,
    ga_step,
    heuristic_crossover,
    rank_scaling,
    stochastic_uniform,
)


def sphere(X):
    return ((np.asarray(X) - 0.3) ** 2).sum(axis=1)


def test_table_2_defaults_give_the_paper_generation_layout():
    o = GaOptions()
    # 10 elite, round(0.4 * 90) = 36 crossover and 54 mutation children; 100 + 20 * 90 evaluations
    assert o.counts == (10, 36, 54)
    assert o.evaluations() == 1900
    assert (o.population_size, o.max_generations, o.max_stall_generations, o.function_tolerance) == (
        100,
        20,
        20,
        1e-100,
    )
    assert o.crossover_ratio == 1.2


@pytest.mark.parametrize(
    "kwargs, text",
    [
        ({"population_size": 1}, "population_size = 1 is invalid: must be in [2, 100000]"),
        (
            {"population_size": 10, "elite_count": 10},
            "elite_count = 10 is invalid: must be in [0, population_size - 1 = 9]",
        ),
        ({"crossover_fraction": 1.5}, "crossover_fraction = 1.5 is invalid: must be in [0, 1]"),
        ({"max_stall_generations": 0}, "max_stall_generations = 0 is invalid"),
        ({"population_size": 2.5}, "population_size = 2.5 is invalid: must be an integer"),
    ],
)
def test_bad_options_name_the_value_and_the_range(kwargs, text):
    with pytest.raises(ValueError) as err:
        GaOptions(**kwargs)
    assert text in str(err.value)


def test_reversed_bounds_are_rejected():
    with pytest.raises(ValueError, match=r"bounds of variable 2 = \[5.0, 1.0\] are invalid"):
        ga(sphere, [0, 5], [1, 1])


def test_rank_scaling_by_hand():
    # scores 3, 1, 2 -> ranks 3, 1, 2 -> 1/sqrt(3), 1, 1/sqrt(2), scaled to sum to 4 parents
    e = rank_scaling(np.array([3.0, 1.0, 2.0]), 4)
    raw = np.array([1 / math.sqrt(3), 1.0, 1 / math.sqrt(2)])
    np.testing.assert_allclose(e, 4 * raw / raw.sum(), rtol=1e-15)
    assert e.sum() == pytest.approx(4.0)


def test_stochastic_uniform_selection_by_hand():
    # expectations 2, 1, 1 on a wheel of 4 parents: intervals [0, .5), [.5, .75), [.75, 1)
    # pointers 0.1, 0.35, 0.6, 0.85 -> individuals 0, 0, 1, 2
    picks = stochastic_uniform(np.array([2.0, 1.0, 1.0]), 4, 0.1)
    assert picks.tolist() == [0, 0, 1, 2]
    # every individual is picked floor or ceil of its expectation times
    rng = np.random.default_rng(3)
    exp = rank_scaling(rng.random(30), 50)
    counts = np.bincount(stochastic_uniform(exp, 50, rng.random() / 50), minlength=30)
    assert np.all((counts >= np.floor(exp) - 1e-12) & (counts <= np.ceil(exp) + 1e-12))


def test_heuristic_crossover_goes_beyond_the_better_parent():
    better, worse = np.array([1.0, 2.0]), np.array([3.0, 6.0])
    child = heuristic_crossover(better, 0.5, worse, 0.9, 1.2)
    np.testing.assert_allclose(child, [3.0 + 1.2 * (1.0 - 3.0), 6.0 + 1.2 * (2.0 - 6.0)])  # [0.6, 1.2]
    np.testing.assert_array_equal(heuristic_crossover(worse, 0.9, better, 0.5, 1.2), child)


def test_a_fixed_seed_reproduces_a_run_bit_for_bit():
    opts = GaOptions(population_size=30, elite_count=3, max_generations=8)
    a = ga(sphere, [0, 0, 0], [1, 1, 1], opts, seed=7)
    b = ga(sphere, [0, 0, 0], [1, 1, 1], opts, seed=7)
    c = ga(sphere, [0, 0, 0], [1, 1, 1], opts, seed=8)
    np.testing.assert_array_equal(a.state.population, b.state.population)
    np.testing.assert_array_equal(a.best, b.best)
    assert not np.array_equal(a.state.population, c.state.population)


def test_elitism_keeps_the_best_and_mutation_keeps_the_bounds():
    lo, hi = np.array([0.0, -1.0]), np.array([1.0, 0.0])
    seen = []

    def f(X):
        seen.append(np.array(X))
        return (X[:, 0] - 1.0) ** 2 + (X[:, 1] + 0.2) ** 2  # optimum on the bound x0 = 1

    res = ga(f, lo, hi, GaOptions(population_size=40, elite_count=4, max_generations=25), seed=2)
    assert np.all(np.diff(res.best) <= 0)  # the best never gets worse
    allx = np.vstack(seen)
    assert np.all(allx >= lo) and np.all(allx <= hi)  # every evaluated candidate is feasible
    assert res.x[0] == pytest.approx(1.0, abs=2e-3) and res.x[1] == pytest.approx(-0.2, abs=2e-2)
    assert res.evaluations == 40 + 25 * 36 == sum(len(x) for x in seen)


def test_stall_test_stops_a_flat_run():
    res = ga(
        lambda X: np.ones(len(X)),
        [0],
        [1],
        GaOptions(
            population_size=6, elite_count=1, max_generations=50, max_stall_generations=5, function_tolerance=0.0
        ),
        seed=0,
    )
    assert res.stop_reason == "stall" and res.generations == 5


def test_nan_scores_count_as_worst():
    def f(X):
        s = sphere(X)
        s[X[:, 0] > 0.5] = np.nan
        return s

    res = ga(f, [0, 0], [1, 1], GaOptions(population_size=20, elite_count=2, max_generations=5), seed=1)
    assert math.isfinite(res.fitness) and res.x[0] <= 0.5


def test_a_checkpointed_run_resumes_to_the_same_result():
    opts = GaOptions(population_size=24, elite_count=2, max_generations=10)
    full = ga(sphere, [0, 0, 0], [1, 1, 1], opts, seed=5)
    saved = {}

    def stop_at_4(state):
        saved["json"] = state.to_json()
        return state.generation == 4

    part = ga(sphere, [0, 0, 0], [1, 1, 1], opts, seed=5, callback=stop_at_4)
    assert part.stop_reason == "callback" and part.generations == 4
    state = GaState.from_json(saved["json"])  # through JSON, as a checkpoint file
    json.loads(saved["json"])
    rest = ga(sphere, None, None, opts, state=state)
    np.testing.assert_array_equal(rest.state.population, full.state.population)
    np.testing.assert_array_equal(rest.best, full.best)
    assert rest.evaluations == full.evaluations and rest.stop_reason == "generations"


def test_step_by_step_equals_the_driver():
    opts = GaOptions(population_size=12, elite_count=1, max_generations=3)
    s = ga_start(sphere, [0, 0], [1, 1], opts, seed=4)
    for _ in range(3):
        s = ga_step(sphere, s, opts)
    np.testing.assert_array_equal(s.population, ga(sphere, [0, 0], [1, 1], opts, seed=4).state.population)
