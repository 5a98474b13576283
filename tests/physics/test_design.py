"""A craft's design limits (`wavecat.design`) and the analytic fitness in a sea record, against independent checks."""

import math

import numpy as np
import pytest
import scipy.signal

from wavecat import iso2631
from wavecat.analysis import Constraint, fitness, record_rms
from wavecat.craft import WAMV_12M
from wavecat.design import DesignLimits, craft_limits, gaussian_on_stops, record_comfort
from wavecat.indicators import comfort
from wavecat.lqr import lqr_gain
from wavecat.params import InvalidValue, LqrWeights
from wavecat.plant import state_space
from wavecat.tuning import AnalyticFitness

SC = WAMV_12M.scenario("wamv-12m")
SEA = WAMV_12M.design_sea()


def test_the_gaussian_share_on_the_stops_is_the_normal_tail_and_one_percent_at_2_576_sigma():
    stroke = 0.5
    for z in (0.5, 1.0, 2.0, 3.0):  # 2 Q(z) = erfc(z / sqrt 2)
        assert gaussian_on_stops(stroke / z, stroke) == pytest.approx(math.erfc(z / math.sqrt(2.0)), rel=1e-12)
    assert gaussian_on_stops(stroke / 2.5758293035489004, stroke) == pytest.approx(0.01, rel=1e-9)
    assert gaussian_on_stops(0.0, stroke) == 0.0
    for bad in (math.nan, -1.0):
        with pytest.raises(InvalidValue, match="travel_rms"):
            gaussian_on_stops(bad, stroke)
    with pytest.raises(InvalidValue, match="stroke"):
        gaussian_on_stops(0.1, 0.0)


def test_the_craft_limits_are_its_budget_times_its_weight_and_its_stroke():
    lim = craft_limits(WAMV_12M)
    assert lim.force_rms == pytest.approx(WAMV_12M.force_budget * WAMV_12M.weight, rel=1e-15)
    assert lim.stroke == WAMV_12M.stroke and lim.on_stops == 0.01
    assert craft_limits(WAMV_12M, 0.5).force_rms == pytest.approx(0.5 * WAMV_12M.weight, rel=1e-15)
    with pytest.raises(InvalidValue, match="force_budget"):
        craft_limits(WAMV_12M, 0.0)


def _passive_ratios():
    from wavecat.analysis import RmsResult

    return RmsResult(1.0, 1.0, 1.0, 0.0)


def test_fitness_with_constraints_is_feasible_at_the_limits_and_penalised_by_the_summed_excess():
    from wavecat.analysis import PENALTY, RmsResult

    p = _passive_ratios()
    worse = RmsResult(0.5, 1.5, 2.0, 10.0)  # every eq (21) ratio but the first above 1
    eq21 = fitness(p, worse)
    assert not eq21.feasible
    inside = fitness(p, worse, constraints=(Constraint("U", 10.0, 10.0), Constraint("stops", 0.0, 0.01)))
    assert inside.feasible and inside.value == pytest.approx(4.0) and inside.ratios == (0.5, 1.5, 2.0)
    out = fitness(p, worse, constraints=(Constraint("U", 20.0, 10.0), Constraint("stops", 0.03, 0.01)))
    violation = (20.0 / 10.0 - 1.0) + (0.03 / 0.01 - 1.0)  # 3
    assert not out.feasible
    assert out.value == pytest.approx(PENALTY * (1.0 + math.log1p((4.0 + PENALTY * violation) / PENALTY)), rel=1e-12)
    assert fitness(p, worse, constraints=(Constraint("U", math.nan, 1.0),)).value == 1.0e6
    with pytest.raises(InvalidValue, match="the limit of U"):
        fitness(p, worse, constraints=(Constraint("U", 1.0, 0.0),))


def _closed_loop_acc(plant, K, w_e, amp, phase, t):
    """The cabin acceleration of the closed linear loop driven by the record w(t), by scipy.signal.lsim (the
    elevation an input, as in `record_rms`; here in the time domain)."""
    A, b = plant.A[:4, :4], plant.B[:4, 0]
    acl = A - np.outer(b, K[:4])
    bcl = plant.A[:4, 4] - b * K[4]
    c = plant.C[0, :4] - plant.D[0, 0] * K[:4]
    d = plant.C[0, 4] - plant.D[0, 0] * K[4]
    w = (amp[:, None] * np.cos(w_e[:, None] * t[None, :] + phase[:, None])).sum(axis=0)
    _, y, _ = scipy.signal.lsim((acl, bcl[:, None], c[None, :], np.array([[d]])), w, t)
    return y


@pytest.mark.parametrize("force_at", ["pontoon", "strut"])
def test_record_comfort_is_the_weighted_rms_of_a_long_time_domain_run_of_the_same_record(force_at):
    """Frequency domain (per component, |W(f)|) against the time domain (lsim, then ISO 2631-1's filters on the
    samples, `indicators.comfort`): the same record, 1200 s after 100 s of transient, within 2 %."""
    plant = state_space(SC.vessel, SC.wave, force_at)
    K = np.asarray(lqr_gain(plant, SC.weights), dtype=float).reshape(-1)
    _, w_e, amp, phase = SEA.components_of(3)
    dt = 0.01
    t = np.arange(0.0, 1300.0, dt)
    acc = _closed_loop_acc(plant, K, w_e, amp, phase, t)
    measured = comfort(acc, dt, transient=100.0, time_scale=1.0)
    wk, wf = record_comfort(plant, w_e, amp, K, time_scale=1.0)
    assert measured.wrms == pytest.approx(wk, rel=0.02)
    assert measured.wrms_f == pytest.approx(wf, rel=0.02)
    plain = record_rms(plant, w_e, amp, K).acc
    assert wk < plain and wf < plain  # the weightings take out more than they add for this craft's spectrum
    # a model-scale record: each component weighted at its full-scale frequency omega / (2 pi time_scale)
    ts = 4.0
    f_full = w_e / (2.0 * math.pi * ts)
    by_hand = record_rms(plant, w_e, amp * iso2631.weighting("Wk").response(f_full), K).acc
    assert record_comfort(plant, w_e, amp, K, time_scale=ts)[0] == pytest.approx(by_hand, rel=1e-12)


def test_the_analytic_fitness_in_a_sea_holds_a_candidate_to_the_craft_limits_and_ranks_by_its_comfort():
    lim = craft_limits(WAMV_12M)
    f = AnalyticFitness(SC, "strut", sea=SEA, seed=1, objective="wrms", limits=lim)
    _, w_e, amp, _ = SEA.components_of(1)
    assert f.passive == record_rms(f.plant, w_e, amp)
    verdicts = []
    for e in [(9e5, 1.6e4, 1.6e2), SC.weights.e, (1.0, 1.0, 1.0)]:
        ev = f.evaluate(e)
        K = lqr_gain(f.plant, LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=SC.weights.R))
        rms = record_rms(f.plant, w_e, amp, K)
        assert ev.rms == rms
        ratio = record_comfort(f.plant, w_e, amp, K)[0] / record_comfort(f.plant, w_e, amp)[0]
        assert ev.fitness.objective == pytest.approx(ratio, rel=1e-12)
        ok = rms.U <= lim.force_rms and gaussian_on_stops(rms.travel, lim.stroke) <= 0.01
        assert ev.fitness.feasible == ok
        verdicts.append(ok)
    assert set(verdicts) == {True, False}  # the three candidates meet both verdicts
    # eq (21) keeps its reading without limits: the same candidate, another verdict where the travel ratio is < 1
    paper = AnalyticFitness(SC, "strut", sea=SEA, seed=1, objective="wrms")
    assert paper.evaluate((9e5, 1.6e4, 1.6e2)).fitness.feasible is False  # its acceleration ratio is above 1
    with pytest.raises(InvalidValue, match="objective"):
        AnalyticFitness(SC, objective="wrms")  # a comfort objective needs a sea record


def test_design_limits_report_their_two_constraints_from_a_measured_or_a_gaussian_share():
    from wavecat.analysis import RmsResult

    lim = DesignLimits(100.0, 0.5)
    rms = RmsResult(1.0, 0.25, 0.1, 50.0)
    u, stops = lim.constraints(rms)
    assert (u.value, u.limit) == (50.0, 100.0) and stops.value == pytest.approx(math.erfc(2.0 / math.sqrt(2.0)))
    assert lim.constraints(rms, on_stops=0.2)[1].value == 0.2
