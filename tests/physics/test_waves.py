"""Eq (3): exact, variance-preserving discretisation and bit-for-bit reproducibility."""

import json
import math

import numpy as np
import pytest

from wavecat.params import WaveParams
from wavecat.waves import WaveGenerator, stationary_variance, step_coefficients

WAVE = WaveParams(f0=0.17, G0=1e-6, v=15.43)


def test_stationary_variance_formula():
    # Var = g^2 / (2 a) with a = 2 pi f0, g = 2 pi sqrt(G0 v)  ->  pi G0 v / f0
    a, g = 2 * math.pi * WAVE.f0, 2 * math.pi * math.sqrt(WAVE.G0 * WAVE.v)
    assert stationary_variance(WAVE) == pytest.approx(g**2 / (2 * a), rel=1e-14)


@pytest.mark.parametrize("h", [1e-6, 1e-3, 0.1, 10.0, 1e3])
def test_discretisation_preserves_variance_at_any_step(h):
    phi, sigma = step_coefficients(WAVE, h)
    var = stationary_variance(WAVE)
    assert phi == pytest.approx(math.exp(-2 * math.pi * WAVE.f0 * h), rel=1e-14)
    assert phi**2 * var + sigma**2 == pytest.approx(var, rel=1e-13)


def test_sample_statistics_of_a_long_series():
    h = 0.5
    gen = WaveGenerator(WAVE, seed=11)
    w = gen.advance(h, 200_000)
    var = stationary_variance(WAVE)
    phi = math.exp(-2 * math.pi * WAVE.f0 * h)
    # effective sample count n (1 - phi^2)/(1 + phi^2) ~ 1e5: SE of the variance ~ 0.45 %
    assert np.var(w) == pytest.approx(var, rel=0.02)
    lag1 = np.corrcoef(w[:-1], w[1:])[0, 1]
    assert lag1 == pytest.approx(phi, abs=0.01)
    assert abs(np.mean(w)) < 4 * math.sqrt(var / 200_000 * (1 + phi) / (1 - phi))


def test_bit_for_bit_reproducible_stepwise_or_in_blocks():
    a = WaveGenerator(WAVE, seed=42).advance(1e-3, 1000)
    b = WaveGenerator(WAVE, seed=42).advance(1e-3, 1000)
    gen = WaveGenerator(WAVE, seed=42)
    c = np.array([gen.advance(1e-3)[0] for _ in range(1000)])
    gen = WaveGenerator(WAVE, seed=42)
    d = np.concatenate([gen.advance(1e-3, 300), gen.advance(1e-3, 700)])
    assert np.array_equal(a, b) and np.array_equal(a, c) and np.array_equal(a, d)
    assert not np.array_equal(a, WaveGenerator(WAVE, seed=43).advance(1e-3, 1000))


def test_initial_value_is_stationary_draw_or_given():
    w0s = np.array([WaveGenerator(WAVE, seed=s).w for s in range(4000)])
    assert np.std(w0s) == pytest.approx(math.sqrt(stationary_variance(WAVE)), rel=0.05)
    assert WaveGenerator(WAVE, seed=1, w0=0.25).w == 0.25


def test_state_save_and_restore_is_exact():
    gen = WaveGenerator(WAVE, seed=5)
    gen.advance(1e-3, 500)
    state = json.loads(json.dumps(gen.get_state()))  # JSON-safe
    first = gen.advance(1e-3, 500)
    gen.set_state(state)
    again = gen.advance(1e-3, 500)
    assert np.array_equal(first, again)
    other = WaveGenerator(WAVE, seed=999)
    other.set_state(state)
    assert np.array_equal(other.advance(1e-3, 500), first)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_bad_seed(seed):
    with pytest.raises(ValueError, match="seed"):
        WaveGenerator(WAVE, seed=seed)


@pytest.mark.parametrize("h", [0.0, -1e-3, math.nan, math.inf])
def test_bad_step(h):
    with pytest.raises(ValueError, match=r"step h = .* must be a finite number in \(0, inf\)"):
        step_coefficients(WAVE, h)
