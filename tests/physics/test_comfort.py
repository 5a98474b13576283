"""ISO 2631-1 weightings and comfort measures (wavecat.iso2631, wavecat.indicators), and the time in the air."""

import math

import numpy as np
import pytest

from wavecat import indicators
from wavecat.iso2631 import weighting
from wavecat.params import InvalidValue, VesselParams

# ISO 2631-1:1997 Table 3 (Wk, principal weighting for z-axis vibration) and Table 4 (Wf, motion
# sickness): weighting factors x 1000 at the nominal one-third-octave centre frequencies [Hz]
WK_TABLE = {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352, 0.5: 418, 0.63: 459,
            0.8: 477, 1: 482, 1.25: 484, 1.6: 494, 2: 531, 2.5: 631, 3.15: 804, 4: 967, 5: 1039, 6.3: 1054,
            8: 1036, 10: 988, 12.5: 902, 16: 768, 20: 636, 25: 513, 31.5: 405, 40: 314, 50: 246, 63: 186,
            80: 132}  # fmt: skip
WF_TABLE = {0.02: 24.2, 0.025: 37.7, 0.0315: 59.7, 0.04: 97.1, 0.05: 157, 0.063: 267, 0.08: 461, 0.1: 695,
            0.125: 895, 0.16: 1006, 0.2: 992, 0.25: 854, 0.315: 619, 0.4: 384, 0.5: 224, 0.63: 116, 0.8: 53,
            1: 23.5, 1.25: 9.98, 1.6: 3.77, 2: 1.55, 2.5: 0.64, 3.15: 0.25, 4: 0.097}  # fmt: skip


@pytest.mark.parametrize("name, table", [("Wk", WK_TABLE), ("Wf", WF_TABLE)])
def test_weighting_factors_match_the_standards_tables(name, table):
    """Within 1 %: the tables print 3 significant digits (2 below 1 for Wf), the filter is the standard's."""
    W = weighting(name)
    f = np.array(sorted(table))
    got = 1000 * W.response(f)
    want = np.array([table[x] for x in f])
    assert np.all(np.abs(got / want - 1) < 0.01), dict(zip(f, got / want - 1, strict=True))


@pytest.mark.parametrize("name, dt, f", [("Wk", 0.001, 0.5), ("Wk", 0.001, 4.0), ("Wk", 0.001, 20.0),
                                         ("Wf", 0.01, 0.16), ("Wf", 0.001, 0.63)])  # fmt: skip
def test_the_sampled_weighting_has_the_analogue_gain(name, dt, f):
    W = weighting(name)
    t = np.arange(0.0, 200.0 / f, dt)
    y = W.apply(np.sin(2 * np.pi * f * t), dt)
    tail = y[len(y) // 2 :]
    assert math.sqrt(2 * np.mean(tail**2)) == pytest.approx(W.response([f])[0], rel=1e-3)


def test_the_sampled_weighting_is_the_exact_step_of_the_state():
    W = weighting("Wk")
    rng = np.random.default_rng(0)
    a, dt = rng.standard_normal(3000), 0.002
    y = W.apply(a, dt)
    x, ys = W.initial_state(), []
    for ak in a:
        ys.append(W.output(x))
        x = W.step(x, ak, dt)
    assert np.allclose(ys, y, rtol=0, atol=1e-9 * np.abs(y).max())


def test_a_host_that_varies_its_step_keeps_the_exact_steps_bounded():
    from wavecat import iso2631

    W = weighting("Wf")
    x0 = np.ones(W.order)
    first = W.step(x0, 0.3, 0.001)
    for k in range(50):  # a variable-step master: a new communication step every call
        W.step(x0, 0.3, 0.001 * (1 + 0.01 * (k + 1)))
    assert len(W._zoh) <= iso2631._ZOH_CACHE
    np.testing.assert_array_equal(W.step(x0, 0.3, 0.001), first)  # an evicted step is made again, the same


def test_msdv_vdv_and_crest_of_a_sinusoid_against_the_closed_forms():
    f, A, dt, T, skip = 0.16, 0.8, 0.01, 2100.0, 100.0  # 100 s for the filters' transient
    t = np.arange(0.0, T, dt)
    c = indicators.comfort(A * np.sin(2 * np.pi * f * t), dt, transient=skip)
    kept = T - skip
    gk, gf = weighting("Wk").response([f])[0], weighting("Wf").response([f])[0]
    # MSDV^2 = int (A |Wf| sin)^2 dt = (A |Wf|)^2 T / 2; VDV^4 = (A |Wk|)^4 3 T / 8
    assert c.msdv == pytest.approx(A * gf * math.sqrt(kept / 2), rel=1e-4)
    assert c.vdv == pytest.approx(A * gk * (3 * kept / 8) ** 0.25, rel=1e-4)
    assert c.wrms == pytest.approx(A * gk / math.sqrt(2), rel=1e-4)
    assert c.crest == pytest.approx(math.sqrt(2), rel=1e-4)
    assert c.duration == pytest.approx(kept) and c.exposure == 7200.0
    # ISO 2631-1 Annex D: MSI = MSDV / 3 over the exposure, here at the record's weighted RMS
    assert c.msi == pytest.approx(c.wrms_f * math.sqrt(7200.0) / 3, rel=1e-12)


def test_froude_scaled_comfort_stretches_time_not_acceleration():
    """A model record at dt with time_scale s is the full-scale record at s dt: frequencies / s, doses over s T."""
    lam = 5.0
    s = math.sqrt(lam)
    fm, dt, T = 0.5, 0.01, 800.0  # model frequency 0.5 Hz is 0.224 Hz at full scale
    t = np.arange(0.0, T, dt)
    model = indicators.comfort(np.sin(2 * np.pi * fm * t), dt, transient=50.0, time_scale=s)
    gf = weighting("Wf").response([fm / s])[0]
    assert model.msdv == pytest.approx(gf * math.sqrt((T - 50.0) * s / 2), rel=1e-3)
    assert model.duration == pytest.approx((T - 50.0) * s)


def test_air_time_counts_fraction_and_take_offs():
    d = indicators.static_deflection(VesselParams())
    assert d == pytest.approx((13.5 + 36.0) * 9.80665 / 16000.0, rel=1e-15)  # 30.3 mm
    x = np.array([0.0, 0.01, 0.04, 0.05, 0.0, -0.02, 0.031, 0.0, 0.035, 0.036])
    at = indicators.air_time(x, d)
    assert at.events == 3 and at.fraction == pytest.approx(5 / 10)
    assert indicators.air_time(np.array([0.05, 0.0]), d).events == 1  # starts in the air
    with pytest.raises(InvalidValue, match="threshold"):
        indicators.air_time(x, -1.0)


def test_bad_comfort_arguments_name_the_value():
    with pytest.raises(InvalidValue, match="transient = 5.0 s is invalid"):
        indicators.comfort(np.zeros(100), 0.01, transient=5.0)
    with pytest.raises(InvalidValue, match="time_scale"):
        indicators.comfort(np.zeros(100), 0.01, time_scale=0.0)
    with pytest.raises(InvalidValue, match="weighting = 'Wd'"):
        weighting("Wd")


def test_indicator_table_and_series_from_signals():
    from wavecat.plant import OUTPUTS, state_space

    assert indicators.EQ19 == OUTPUTS == ("acc", "travel", "pontoon")
    # the series are the plant's outputs y = C x + D U for any state trajectory
    plant = state_space(VesselParams(), __import__("wavecat").params.WaveParams())
    rng = np.random.default_rng(2)
    X, U = rng.standard_normal((50, 5)), rng.standard_normal(50)
    Y = X @ plant.C.T + np.outer(U, plant.D.ravel())
    sig = {"zs_ddot": Y[:, 0], "zs": X[:, 2], "zu": X[:, 3], "w": X[:, 4], "U": U, "time": np.arange(50.0)}
    s = indicators.series(sig)
    assert np.allclose(s["travel"], Y[:, 1], rtol=1e-15) and np.allclose(s["pontoon"], Y[:, 2], rtol=1e-15)
    r = indicators.rms(sig, transient=10.0)
    assert r.pontoon == pytest.approx(math.sqrt(np.mean(Y[10:, 2] ** 2)), rel=1e-15)
    assert indicators.rms({k: v for k, v in sig.items() if k != "U"}).U == 0.0  # passive: no control force
    assert indicators.INDICATORS["travel"].plain_label == "suspension travel zs-zu"


def test_fitness_objectives_keep_the_constraints_of_eq21():
    from wavecat.analysis import PENALTY, RmsResult, fitness

    p, c = RmsResult(2.0, 0.02, 0.01, 0.0), RmsResult(1.0, 0.01, 0.009, 5.0)
    eq19 = fitness(p, c, (1.0, 1.0, 1.0))
    assert eq19.value == pytest.approx(0.5 + 0.5 + 0.9) and eq19.feasible
    w = fitness(p, c, (1.0, 1.0, 1.0), objective="wrms", measures=(4.0, 1.0))
    assert w.value == 0.25 and w.objective == 0.25 and w.feasible and w.ratios == eq19.ratios
    worse = RmsResult(1.0, 0.01, 0.011, 5.0)  # the pontoon displacement grows: eq (21) violated
    m = fitness(p, worse, (1.0, 1.0, 1.0), objective="msdv", measures=(4.0, 1.0))
    assert not m.feasible and m.value >= PENALTY
    with pytest.raises(InvalidValue, match="objective = 'comfort'"):
        fitness(p, c, objective="comfort")
    with pytest.raises(InvalidValue, match="measures"):
        fitness(p, c, objective="wrms")
    assert fitness(p, c, objective="msdv", measures=(0.0, 1.0)).value >= 1e6  # no passive dose: cannot be judged
