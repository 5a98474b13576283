"""The three comparison rules of `wavecat regress` on signals whose answer is known by construction."""

import math

import numpy as np
import pytest

from wavecat.orchestrator.studies.regress import exact, funnel, statistic

T = np.linspace(0.0, 10.0, 1001)


def pulse(t, at=4.0):
    """A smooth pulse that is flat (zero) at both ends: shifting it in time changes no end value."""
    return np.exp(-(((t - at) / 0.5) ** 2))


def test_exact_band_is_rel_tol_times_the_range_plus_abs_tol():
    y_ref = 3.0 * np.sin(T)
    rng = np.ptp(y_ref)
    limit = 1e-6 * rng + 1e-12
    inside = exact(T, y_ref, T, y_ref + 0.99 * limit, 1e-6)
    outside = exact(T, y_ref, T, y_ref + np.where(T == T[500], 1.01 * limit, 0.0), 1e-6)
    assert inside.ok and inside.limit == pytest.approx(limit, rel=1e-15)
    assert not outside.ok and outside.at_time == pytest.approx(T[500]) and outside.worst == pytest.approx(1.01 * limit)
    assert "at t = 5 s" in outside.message and f"{limit:.3g}" in outside.message


def test_exact_needs_the_same_time_grid_and_finite_values():
    y = np.sin(T)
    assert "time grids differ" in exact(T, y, T[::2], y[::2], 1e-6).message
    bad = y.copy()
    bad[7] = math.nan
    r = exact(T, y, T, bad, 1e-6)
    assert not r.ok and r.at_time == pytest.approx(T[7]) and "not finite" in r.message


def test_a_time_shifted_signal_passes_a_funnel_with_that_time_tolerance_and_fails_without():
    y_ref, shifted = pulse(T), pulse(T, at=4.05)  # 50 ms late
    with_tol = funnel(T, y_ref, T, shifted, atolx=0.06, atoly=1e-3)
    without = funnel(T, y_ref, T, shifted, atoly=1e-3)
    too_small = funnel(T, y_ref, T, shifted, atolx=0.03, atoly=1e-3)
    assert with_tol.ok and with_tol.worst == 0.0
    assert not without.ok and not too_small.ok
    # the worst excursion of the unshifted funnel is where the pulse is steepest, 0.5/sqrt(2) s either side
    assert abs(abs(without.at_time - 4.025) - 0.5 / math.sqrt(2)) < 0.05
    # and its size: |y(t - 0.05) - y(t)| there minus the tolerance, to the first order in the shift
    slope = np.max(np.abs(np.gradient(y_ref, T)))
    assert without.worst == pytest.approx(0.05 * slope - 1e-3, rel=0.05)


def test_a_funnel_compares_results_on_another_time_grid():
    fine = np.linspace(0.0, 10.0, 4001)
    assert funnel(T, np.sin(T), fine, np.sin(fine), atoly=1e-4).ok  # the same curve, 4x the samples
    r = funnel(T, np.sin(T), fine, np.sin(fine) + 2e-4, atoly=1e-4)
    # 1e-4 beyond the funnel, plus where the funnel's straight segments cut under a crest of sin: by h^2/8
    assert not r.ok and r.worst == pytest.approx(1e-4 + 0.01**2 / 8, rel=1e-3)
    assert abs(math.sin(r.at_time) - 1.0) < 1e-3
    assert "spans" in funnel(T, np.sin(T), fine[:-10], np.sin(fine[:-10]), atoly=1e-4).message


def test_statistic_rule_compares_rms_mean_and_std_on_the_reference_rms_scale():
    rng = np.random.default_rng(0)
    y_ref = rng.standard_normal(T.size)
    other = rng.standard_normal(T.size)  # another realisation: sample by sample nothing alike
    assert not exact(T, y_ref, T, other, 1e-6).ok
    assert statistic(T, y_ref, T, other, ("rms", "mean", "std"), rel_tol=0.15).ok
    scaled = statistic(T, y_ref, T, 1.2 * y_ref, ("rms",), rel_tol=0.1)
    rms = math.sqrt(np.mean(y_ref**2))
    assert not scaled.ok and scaled.worst == pytest.approx(0.2 * rms) and scaled.limit == pytest.approx(0.1 * rms)
    offset = statistic(T, y_ref, T, y_ref + 0.5 * rms, ("mean",), rel_tol=0.4)
    assert not offset.ok and offset.worst == pytest.approx(0.5 * rms)
    # a window leaves out what happens outside it
    spoiled = y_ref.copy()
    spoiled[T < 2.0] *= 10
    assert not statistic(T, y_ref, T, spoiled, ("rms",), rel_tol=0.05).ok
    assert statistic(T, y_ref, T, spoiled, ("rms",), rel_tol=0.05, window=(2.0, 10.0)).ok
