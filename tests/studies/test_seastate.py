"""Sea states in co-simulation: the WaveSource and ComfortMeter FMUs against the library they wrap, study, CLI."""

import csv
import json
import math

import numpy as np
import pytest

from wavecat import indicators
from wavecat.iso2631 import weighting
from wavecat.presets import PRESETS
from wavecat.waves import SpectralSea


@pytest.fixture(scope="module")
def comfort_loops(systems_dir):
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.orchestrator.studies.sea_study import SYSTEMS

    return LoopPair.read(systems_dir, names=SYSTEMS)


@pytest.fixture(scope="module")
def study(comfort_loops):
    from wavecat.orchestrator.studies.sea_study import seastate_study

    return seastate_study(4, speed_kn=30.0, heading=180.0, loops=comfort_loops, stop_time=12.0, transient=2.0)


def test_the_wave_fmu_plays_the_spectral_record_of_the_library(study):
    d = study.runs["passive"].data
    rec = study.sea.record(study.seed)
    want = rec.at(d["time"])
    assert np.allclose(d["wave.w"], want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_the_comfort_meter_fmu_equals_the_library_on_the_recorded_acceleration(study):
    """The ComfortMeter holds the vessel's zs'' over each base step: the library's exact weighting of the record."""
    d = study.runs["LQR, paper's e"].data
    h, ts = 0.001, math.sqrt(study.sea.scale)
    acc = d["vessel.zs_ddot"]
    for out, name in (("comfort.a_wk", "Wk"), ("comfort.a_wf", "Wf")):
        lib = weighting(name).apply(acc, h * ts)
        assert np.allclose(d[out], lib, rtol=0, atol=1e-9 * np.abs(lib).max()), out
    meter = indicators.RunningComfort(ts)
    for a in acc[:-1]:
        meter.step(a, h)
    m = meter.measures()
    assert d["comfort.msdv"][-1] == pytest.approx(m.msdv, rel=1e-9)
    assert d["comfort.vdv"][-1] == pytest.approx(m.vdv, rel=1e-9)
    assert d["comfort.msi"][-1] == pytest.approx(m.msi, rel=1e-9)


def test_study_rows_are_the_indicators_of_their_runs(study):
    rows = {r.label: r for r in study.rows}
    assert list(rows) == ["passive", "LQR, paper's e", "LQR, GA optimum"]
    for label, r in rows.items():
        d = study.runs[label].data
        keep = d["time"] >= study.transient
        assert r.rms.acc == pytest.approx(math.sqrt(np.mean(d["vessel.zs_ddot"][keep] ** 2)), rel=1e-14)
        up = (d["vessel.zu"] - d["wave.w"])[keep] > (13.5 + 36.0) * 9.80665 / 16000.0  # (ms + mu) g / kp
        assert r.air.fraction == pytest.approx(np.mean(up))
        assert r.air.events == int(up[0]) + int(np.sum(up[1:] & ~up[:-1]))
        assert r.comfort.duration == pytest.approx(np.count_nonzero(keep) * 0.001 * math.sqrt(study.sea.scale))
    # the paper's LQR, tuned for the plain RMS, also cuts the ISO 2631-1 weighted acceleration in this sea
    assert rows["LQR, paper's e"].comfort.wrms < 0.6 * rows["passive"].comfort.wrms
    assert rows["LQR, paper's e"].rms.acc < rows["passive"].rms.acc


def test_the_dose_curves_end_at_the_tables_msdv_and_the_files_are_si_with_their_units(study, tmp_path):
    from wavecat.orchestrator.studies.sea_study import dose_curve
    from wavecat.orchestrator.studies.seastate_tables import write_seastate

    for r in study.rows:
        t, dose = dose_curve(study, r.label)
        assert t[0] == 0.0 and t[-1] == pytest.approx((study.stop_time - study.transient) * study.sea.time_scale)
        assert dose[-1] == pytest.approx(r.comfort.msdv, rel=1e-12) and np.all(np.diff(dose) >= 0)
    paths = write_seastate(study, tmp_path)
    rows = list(csv.DictReader(paths["csv"].open()))
    first = study.rows[0]
    assert float(rows[0]["rms_travel [m]"]) == pytest.approx(first.rms.travel, rel=1e-15)
    assert float(rows[0]["air [1]"]) == pytest.approx(first.air.fraction, rel=1e-15, abs=1e-300)
    assert float(rows[0]["msdv [m/s1.5]"]) == pytest.approx(first.comfort.msdv, rel=1e-15)
    assert all(k.endswith("]") for k in rows[0] if k not in ("suspension", "problems"))  # every figure its unit
    assert "NaN" not in paths["json"].read_text()  # strict JSON: a figure not measured is null
    data = json.loads(paths["json"].read_text())
    assert data["rows"][0]["validity"]["emergence"] is None  # the linear water has no take-offs to count
    assert data["rows"][0]["rms"]["travel"] == first.rms.travel and data["units"]["rms/travel"] == "m"
    assert data["units"]["air/fraction"] == "1" and data["units"]["comfort/msi"] == "%"
    table = paths["md"].read_text()  # the table for people: mm and % of the time, said in its head
    assert "RMS zs−zu [mm]" in table and "spring pulls [%]" in table


def test_the_controlled_runs_differ_only_by_the_weights(study):
    a, b = study.runs["LQR, paper's e"].data, study.runs["LQR, GA optimum"].data
    assert np.array_equal(a["wave.w"], b["wave.w"])  # the same sea for every suspension
    assert not np.allclose(a["controller.U_cmd"], b["controller.U_cmd"])


def test_encounter_spectrum_of_the_study_sea_holds_its_variance():
    sea = SpectralSea.from_sea_state(4)
    edges = np.linspace(0, 20, 4001)
    assert np.sum(sea.encounter_spectrum(edges) * np.diff(edges)) == pytest.approx(sea.variance(), rel=1e-3)


def test_cosim_fitness_with_a_comfort_objective_in_a_sea_state(systems_dir):
    """The GA's comfort objective is the ratio of the ISO measures of the two co-simulations, computed here anew."""
    from wavecat.orchestrator.cosim import simulate_system
    from wavecat.orchestrator.studies.cosim_fitness import CosimFitness, CosimSettings

    settings = CosimSettings(systems_dir=str(systems_dir), stop_time=6.0, transient=1.0, objective="msdv",
                             sea_state=3, speed_kn=25.0, heading=135.0)  # fmt: skip
    sc = PRESETS["paper-as-printed"]
    fit = CosimFitness(sc, settings)
    try:
        ev = fit.evaluate(sc.weights.e)
    finally:
        fit.close()
    sea = SpectralSea.from_sea_state(3, speed=25.0 * 1852 / 3600, heading=135.0)  # the knot: 1852 m per hour
    assert settings.sea(sc).speed == pytest.approx(sea.speed, rel=1e-15) and settings.sea(sc).Hs == sea.Hs
    sea = settings.sea(sc)
    loops = settings.loops()
    msdv = []
    for controlled in (False, True):
        values = loops.start_values(sc, controlled, seed=1, sea=sea)
        assert values["wave"]["wave_model"] == "spectral" and values["wave"]["Hs"] == 0.88
        d = simulate_system(loops.system(controlled), stop_time=6.0, start_values=values).data
        # MSDV = sqrt(integral of a_wf^2 dt) at full scale (ISO 2631-1 eq 7): the standard's Wf filter
        # (tested against its tables) on the recorded acceleration, summed here by hand
        h = 0.005 * math.sqrt(5.0)  # the Froude-scaled step
        a_wf = weighting("Wf").apply(d["vessel.zs_ddot"], h)
        msdv.append(math.sqrt(np.sum(a_wf[d["time"] >= 1.0] ** 2) * h))
    assert ev.fitness.objective == pytest.approx(msdv[1] / msdv[0], rel=1e-12)
    assert fit.baseline.measure == pytest.approx(msdv[0], rel=1e-12)


def test_compare_in_a_sea_state_reports_the_time_in_the_air(systems_dir):
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair

    sea = SpectralSea.from_sea_state(3, heading=135.0)
    cmp = compare_systems(loops=LoopPair.read(systems_dir), stop_time=4.0, transient=1.0, sea=sea, seed=4)
    d = cmp.runs["passive"].data
    assert np.allclose(d["wave.w"], sea.record(4).at(d["time"]), rtol=0, atol=1e-12)
    static = (13.5 + 36.0) * 9.80665 / 16000.0  # Table 1: the pontoon's static deflection (ms + mu) g / kp
    flights = 0
    for key, run in cmp.runs.items():
        s = run.data
        up = (s["vessel.zu"] - s["wave.w"])[s["time"] >= 1.0] > static  # the spring would be in tension
        take_offs = int(up[0]) + int(np.sum(up[1:] & ~up[:-1]))  # counted by hand: each rise into the air
        assert cmp.air[key].fraction == pytest.approx(np.mean(up), abs=1e-15) and cmp.air[key].events == take_offs
        flights += take_offs
        assert cmp.as_dict()["air"][key]["events"] == take_offs
        x = (s["vessel.zu"] - s["wave.w"])[s["time"] >= 1.0]
        v = cmp.validity[key]  # the figures' runs carry their validity too (the optimize report shows it)
        assert v.contact_ratio == pytest.approx(math.sqrt(np.mean(x**2)) / static, rel=1e-12)
        assert v.beyond_contact == pytest.approx(np.mean(up)) and cmp.as_dict()["validity"][key]["ok"] == v.ok
    assert cmp.as_dict()["sea"]["model"] == "spectral" and flights > 0  # sea state 3 lifts this small pontoon


def test_every_row_carries_its_validity_computed_by_hand(study, comfort_loops):
    """RMS(zu - w) over the static deflection, the time the linear spring pulls, RMS U over the weight, the time
    the strut travels past the stroke it has no stops at (the vessel FMU's own `stroke`), the comfort's crest
    factor: from the record, against the limits the table states."""
    weight = (13.5 + 36.0) * 9.80665
    x_s = weight / 16000.0
    vessel = comfort_loops.passive.components["vessel"].model_description
    stroke = next(float(v.start) for v in vessel.modelVariables if v.name == "stroke")
    assert next(v.start for v in vessel.modelVariables if v.name == "end_stops") in (False, "false")
    for r in study.rows:
        d = study.runs[r.label].data
        keep = d["time"] >= study.transient
        x = (d["vessel.zu"] - d["wave.w"])[keep]
        v = r.validity
        assert v.contact_ratio == pytest.approx(math.sqrt(np.mean(x**2)) / x_s, rel=1e-12)
        assert v.beyond_contact == pytest.approx(np.mean(x > x_s))
        assert v.past_stroke == pytest.approx(np.mean(np.abs(d["vessel.travel"][keep]) > stroke), abs=1e-15)
        a_wk = d["comfort.a_wk"][keep]
        assert v.crest == pytest.approx(np.max(np.abs(a_wk)) / math.sqrt(np.mean(a_wk**2)), rel=1e-12)
        assert math.isnan(v.emergence)  # the linear water: its contact is the two ratios above
        if r.e is not None:
            u = d["controller.U_cmd"][keep]
            assert v.force_ratio == pytest.approx(math.sqrt(np.mean(u**2)) / weight, rel=1e-12)
            assert v.peak_force_ratio == pytest.approx(np.max(np.abs(u)) / weight, rel=1e-12)
        assert v.ok == (v.contact_ratio < 1 / 3 and v.beyond_contact <= 0.01 and v.force_ratio <= 1 / 3
                        and v.msi < 100 and v.past_stroke <= 0.01 and v.crest <= 9)  # fmt: skip
        assert [indicators.VALIDITY_WORDS[k] for k in v.failed] == v.words.split(", ") if v.failed else v.ok
    # sea state 4 at 30 kn is far outside the paper's linear contact: every row says so
    assert not any(r.validity.ok for r in study.rows)


@pytest.mark.long
def test_a_floating_pontoon_in_the_sea_only_pushes_and_its_flights_are_held_to_the_take_off_limit(comfort_loops):
    from wavecat.orchestrator.studies.sea_study import seastate_study
    from wavecat.orchestrator.studies.seastate_tables import seastate_markdown
    from wavecat.pontoon import ActuatedPontoon

    st = seastate_study(4, loops=comfort_loops, stop_time=12.0, transient=2.0, water="floating",
                        weights={"LQR, paper's e": PRESETS["paper-as-printed"].weights.e})  # fmt: skip
    draft = ActuatedPontoon("floating").model.d0
    for r in st.rows:
        d = st.runs[r.label].data
        keep = d["time"] >= st.transient
        x = (d["vessel.zu"] - d["wave.w"])[keep]
        assert r.air.static_deflection == draft and r.air.fraction == pytest.approx(np.mean(x > draft))
        assert r.validity.unilateral and not any("pulls" in p or "RMS(zu" in p for p in r.validity.problems)
        assert r.validity.emergence == indicators.emergences_per_cycle(x, draft)  # take-offs per cycle, not time
        assert ("emergence" in r.validity.failed) is (r.validity.emergence > 0.03)
        assert np.all(d["pontoon.F"] >= -(13.5 + 36.0) * 9.80665 - 1e-9)  # never below free fall
    assert st.rows[0].air.fraction > 0.01  # the passive pontoon flies in this sea
    text = seastate_markdown(st)
    assert "in the air [%]" in text and "the floating pontoon" in text and "spring pulls" not in text
    from wavecat.orchestrator.studies.seastate_tables import sea_states_markdown

    table = sea_states_markdown([st])
    assert "x_s: the draft" in table and "spring pulling" not in table


@pytest.mark.parametrize("sigma", [0.2, 0.5, 1.0])
def test_validity_of_a_gaussian_record_against_its_closed_form(sigma):
    """x = sigma * Phi^-1 on a fine grid of probabilities: RMS is sigma and the share above 1 is
    0.5 erfc(1 / (sigma sqrt 2)), to the grid's resolution."""
    from scipy.special import erfc, ndtri

    n = 200_001
    x = sigma * ndtri((np.arange(n) + 0.5) / n)
    v = indicators.validity(x, 1.0, u=0.5 * x, weight=1.0, msi=150.0)
    assert v.contact_ratio == pytest.approx(sigma, rel=1e-3)
    assert v.beyond_contact == pytest.approx(0.5 * erfc(1 / (sigma * math.sqrt(2))), abs=2 / n)
    assert v.force_ratio == pytest.approx(0.5 * sigma, rel=1e-3)
    assert (sigma < 1 / 3) is not any(p.startswith("RMS(zu") for p in v.problems)
    assert any("MSI 150 %" in p for p in v.problems)
    quiet = indicators.validity(0.1 * x, 1.0)
    assert quiet.ok and quiet.force_ratio == 0.0
    # the travel past a stroke without stops: the share of |travel| above it, 2 erfc-tails
    travel = indicators.validity(0.1 * x, 1.0, travel=x, stroke=1.5)
    assert travel.past_stroke == pytest.approx(erfc(1.5 / (sigma * math.sqrt(2))), abs=2 / n)
    assert travel.ok == (travel.past_stroke <= 0.01) and ("past_stroke" in travel.failed) is not travel.ok
    assert indicators.validity(0.1 * x, 1.0, travel=x).past_stroke == 0.0  # stops modelled: on_stops' rule


def test_emergences_per_cycle_of_a_sine_and_of_a_narrow_band_gaussian_record():
    """A sine above its threshold takes off once a cycle; a Gaussian record of standard deviation sigma passes T
    upwards in exp(-T^2 / (2 sigma^2)) of its mean up-crossings (Rice's formula, any spectrum: about 6000 cycles
    here, 270 take-offs at 2.5 sigma: 6 % of sampling noise), and only a water that only pushes is held to the
    3 % limit."""
    t = np.arange(0.0, 100.0, 1e-3)
    sine = 0.5 + np.sin(2 * np.pi * 1.0 * t)  # 100 cycles about a mean of 0.5
    assert indicators.emergences_per_cycle(sine, 1.2) == pytest.approx(1.0, abs=0.011)
    assert indicators.emergences_per_cycle(sine, 1.6) == 0.0
    rng = np.random.default_rng(7)
    f = rng.uniform(0.5, 1.5, 100)
    t = np.arange(0.0, 6000.0, 0.02)
    x = sum(np.cos(2 * np.pi * fi * t + rng.uniform(0, 2 * np.pi)) for fi in f) / math.sqrt(50.0)  # sigma 1
    for T in (1.5, 2.0, 2.5):
        assert indicators.emergences_per_cycle(x, T) == pytest.approx(math.exp(-T * T / 2), rel=0.1)
    flying = indicators.validity(x, 1.5, unilateral=True)
    assert "emergence" in flying.failed and flying.emergence > 0.03
    assert math.isnan(indicators.validity(x, 1.5).emergence)  # a linear water: its own two rules
    assert "emergence" not in indicators.validity(x, 3.5, unilateral=True).failed  # exp(-6.1) = 0.2 %


def test_a_crest_factor_above_nine_is_outside_the_rms_method():
    base = np.sin(np.linspace(0, 20 * np.pi, 2001)) * 0.01
    assert indicators.validity(base, 1.0, crest=9.0).ok
    high = indicators.validity(base, 1.0, crest=12.5)
    assert high.failed == ("crest",) and "12.5" in high.problems[0] and high.words == "crest"


@pytest.mark.long
def test_the_craft_at_full_scale_meets_its_linear_model_and_its_force_budget(systems_dir):
    """The 12 m craft on the paper's (linear) water in its design sea (sea state 4 head on at 30 kn, full
    scale, its 2 ms steps), its struts without end stops as in the linear model: the co-simulated RMS of
    every indicator and of the LQR's force within 5 % of the linear model's in the same record
    (`record_rms`), RMS U at the force budget W / 3 that set R."""
    from wavecat.analysis import record_rms
    from wavecat.craft import WAMV_12M
    from wavecat.lqr import lqr_gain
    from wavecat.orchestrator.studies.sea_study import CRAFT_BASE_STEP, seastate_study, study_loops
    from wavecat.plant import state_space

    sc = PRESETS["wamv-12m"]
    loops = study_loops(systems_dir, "wamv-12m")
    assert loops.base_step == CRAFT_BASE_STEP
    st = seastate_study(4, scenario=sc, loops=loops, stop_time=150.0, transient=10.0, stops="none")
    assert st.sea.scale == 1.0 and st.sea.length == WAMV_12M.half_length and [r.label for r in st.rows] == [
        "passive", "LQR, paper's e"]  # fmt: skip
    plant = state_space(sc.vessel, sc.wave)
    _, w_e, amplitude, _ = st.sea.components_of(st.seed)
    for row, K in zip(st.rows, (None, lqr_gain(plant, sc.weights)), strict=True):
        expected = record_rms(plant, w_e, amplitude, K)
        for name in ("acc", "travel", "pontoon") + (("U",) if K is not None else ()):
            assert getattr(row.rms, name) == pytest.approx(getattr(expected, name), rel=0.05), (row.label, name)
    assert st.rows[1].validity.force_ratio == pytest.approx(1 / 3, rel=0.05)
    assert st.rows[0].comfort.duration == pytest.approx(140.0, abs=0.01)  # full scale: no Froude stretch


def test_a_craft_is_met_at_full_scale_only(systems_dir):
    from wavecat.orchestrator.studies.sea_study import sea_scale

    assert sea_scale("wamv-12m", None) == {"scale": 1.0, "length": 6.0} and sea_scale("paper-as-printed", 5) == {
        "scale": 5.0}  # fmt: skip
    with pytest.raises(ValueError, match="scale = 5 is invalid: must be 1"):
        sea_scale("wamv-12m", 5)


@pytest.mark.parametrize(
    ("truth", "linear_start", "held", "tried"),
    [
        ({30: 3.0, 25: 2.5, 20: 2.1, 15: 1.9, 10: 1.5, 5: 1.0}, 15, 15, {30, 15, 20}),  # the linear guess was right
        ({30: 3.0, 25: 2.5, 20: 1.9, 15: 1.7, 10: 1.5, 5: 1.0}, 15, 20, {30, 15, 20, 25}),  # too pessimistic: up
        ({30: 3.0, 25: 2.5, 20: 2.4, 15: 2.2, 10: 1.5, 5: 1.0}, 20, 10, {30, 20, 15, 10}),  # too optimistic: down
        ({30: 3.0, 25: 2.9, 20: 2.8, 15: 2.7, 10: 2.6, 5: 2.5}, 5, None, {30, 5}),  # none holds
        ({30: 1.0, 25: 0.9, 20: 0.8, 15: 0.7, 10: 0.6, 5: 0.5}, 30, 30, {30}),  # the top holds
    ],
)
def test_the_speed_held_is_the_fastest_that_meets_the_criterion_whatever_the_linear_guess(truth, linear_start, held,
                                                                                          tried):  # fmt: skip
    from wavecat.orchestrator.studies.operability import _search, speed_grid

    grid = speed_grid(30.0)
    assert grid == (30.0, 25.0, 20.0, 15.0, 10.0, 5.0) and speed_grid(12.0) == (12.0, 10.0, 5.0)
    linear = {kn: (1.0 if kn <= linear_start else 5.0) for kn in grid}  # meets the criterion 2.0 from linear_start
    calls = []

    def run(kn):
        calls.append(kn)
        return truth[kn]

    h = _search("x", grid, linear, {30.0: truth[30]}, run, 2.0)
    assert h.speed_kn == held and set(h.tried) == tried and len(calls) == len(set(calls))
    assert h.acc == truth[held if held is not None else 5]
    assert all(truth[k] > 2.0 for k in grid if held is None or k > held)  # nothing faster meets it


def test_held_speeds_co_simulates_down_the_grid_and_keeps_the_row_there(comfort_loops, tmp_path):
    from wavecat.orchestrator.studies.operability import held_speeds, operability_markdown, plot_operability
    from wavecat.orchestrator.studies.sea_study import seastate_study

    st = seastate_study(4, speed_kn=10.0, loops=comfort_loops, stop_time=6.0, transient=1.0,
                        weights={"LQR, paper's e": PRESETS["paper-as-printed"].weights.e})  # fmt: skip
    easy = held_speeds(st, criterion=99.0, loops=comfort_loops)  # the top holds: no run beyond the study's
    assert [h.speed_kn for h in easy] == [10.0, 10.0] and all(h.row is r for h, r in zip(easy, st.rows, strict=True))
    hard = held_speeds(st, criterion=1e-3, loops=comfort_loops)  # nothing holds: down to 5 kn, and no lower
    for h, r in zip(hard, st.rows, strict=True):
        assert h.speed_kn is None and set(h.tried) == {10.0, 5.0} and h.tried[10.0] == r.rms.acc
        assert h.row.rms.acc == h.acc == h.tried[5.0] < h.tried[10.0]  # slower is smoother in head seas
        assert h.as_dict()["there"]["comfort"]["msi"] == h.row.comfort.msi
    table = operability_markdown([st._replace(held=hard)], 1e-3)
    assert table.count("| < 5 |") == 2 and "speeds co-simulated" in table
    assert plot_operability([st._replace(held=hard)], tmp_path, 1e-3).stat().st_size > 10_000


def test_every_study_puts_the_craft_on_its_own_pontoon(systems_dir):
    """The one map to start values gives a craft's scenario its pontoon (radius, half length, weight, water) and
    a full-scale comfort meter; a comparison on the floating water then floats the craft at its own draft."""
    from wavecat.craft import WAMV_12M as c
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.orchestrator.studies.shipped_systems import start_values

    v = start_values(PRESETS["wamv-12m"], controlled=True)
    assert v["pontoon"] == {"kp": c.water_stiffness, "radius": c.radius, "length": 6.0, "static_load": c.weight,
                            "water_density": 1025.0} and v["comfort"]["scale"] == 1.0  # fmt: skip
    assert set(start_values(PRESETS["paper-as-printed"], controlled=True)["pontoon"]) == {"kp"}
    cmp = compare_systems(PRESETS["wamv-12m"], loops=LoopPair.read(systems_dir), stop_time=3.0, transient=1.0,
                          overrides={"pontoon": {"mode": "floating"}})  # fmt: skip
    for key, run in cmp.runs.items():
        assert cmp.air[key].static_deflection == pytest.approx(c.draft, rel=1e-12)
        F = run.data["pontoon.F"]
        assert np.all(F >= -c.weight - 1e-9) and np.all(np.isfinite(F))


@pytest.mark.long
def test_the_whole_vessel_in_a_bow_quartering_sea_by_hand(systems_dir):
    """seastate --vessel whole: the meter on the crew seat, each indicator the root mean square over the four ends,
    the time in the air the mean over the ends and the take-offs their sum, every validity ratio the worst end's
    (its problem naming that end), all recomputed from the runs' own columns."""
    from wavecat.orchestrator.studies.sea_study import seastate_study, study_loops
    from wavecat.orchestrator.studies.seastate_tables import seastate_markdown

    loops = study_loops(systems_dir, "paper-as-printed", "whole")
    study = seastate_study(4, heading=135.0, loops=loops, stop_time=12.0, transient=2.0,
                           weights={"LQR, paper's e": PRESETS["paper-as-printed"].weights.e})  # fmt: skip
    ends = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")
    weight, h, ts = (13.5 + 36.0) * 9.80665, 0.001, math.sqrt(study.sea.scale)
    x_s = weight / 16000.0
    for r in study.rows:
        d = study.runs[r.label].data
        keep = d["time"] >= study.transient
        assert np.allclose(d["comfort.a_wk"], weighting("Wk").apply(d["vessel.acc_seat"], h * ts), rtol=0,
                           atol=1e-9 * np.abs(d["comfort.a_wk"]).max())  # fmt: skip
        acc = [np.mean(d[f"vessel.acc_{e}"][keep] ** 2) for e in ends]
        assert r.rms.acc == pytest.approx(math.sqrt(np.mean(acc)), rel=1e-12)
        gaps = {e: (d[f"vessel.zu_{e}"] - d[f"wave_{e}.w"])[keep] for e in ends}
        up = {e: g > x_s for e, g in gaps.items()}
        assert r.air.fraction == pytest.approx(np.mean([np.mean(u) for u in up.values()]))
        assert r.air.events == sum(int(u[0]) + int(np.sum(u[1:] & ~u[:-1])) for u in up.values())
        ratio = {e: math.sqrt(np.mean(g**2)) / x_s for e, g in gaps.items()}
        assert r.validity.contact_ratio == pytest.approx(max(ratio.values()), rel=1e-12)
        worst = max(ratio, key=ratio.get).replace("_", " ")
        assert any(
            p.startswith("RMS(zu - w)") and f"(at {worst}, the worst of 4 ends)" in p for p in r.validity.problems
        )
        for m in ("heave", "pitch", "roll", "acc_centre", "acc_bow", "acc_seat"):
            assert r.motions[m] == pytest.approx(math.sqrt(np.mean(d[f"vessel.{m}"][keep] ** 2)), rel=1e-12), m
        if r.e is not None:
            u = max(math.sqrt(np.mean(d[f"controller.U_cmd_{e}"][keep] ** 2)) for e in ends)
            assert r.validity.force_ratio == pytest.approx(u / weight, rel=1e-12)
    assert min(r.motions["roll"] for r in study.rows) > 1e-4  # the quartering sea rolls the cabin
    assert "| suspension | RMS heave [mm] | RMS pitch [deg] | RMS roll [deg] |" in seastate_markdown(study)


def test_the_whole_vessel_holds_its_speed_by_the_acceleration_at_the_crew_seat(systems_dir):
    """Operability of the whole vessel judges the crew seat: its co-simulated RMS at the top speed is the row's seat
    figure, and the linear guess is the exact RMS at the seat in the same record (`vessel_analysis.record_rms`)."""
    from wavecat.orchestrator.studies.operability import held_speeds
    from wavecat.orchestrator.studies.sea_study import seastate_study, study_loops
    from wavecat.orchestrator.studies.shipped_systems import vessel_model
    from wavecat.vessel_analysis import mimo_lqr, record_rms

    sc = PRESETS["paper-as-printed"]
    loops = study_loops(systems_dir, sc.name, "whole")
    study = seastate_study(4, speed_kn=10.0, heading=135.0, loops=loops, stop_time=3.0, transient=1.0,
                           weights={"LQR, paper's e": sc.weights.e})  # fmt: skip
    held = held_speeds(study, loops=loops, criterion=100.0)  # every speed holds: the top one is the answer
    model = vessel_model("whole", sc)
    for h, row in zip(held, study.rows, strict=True):
        assert h.speed_kn == 10.0 and h.acc == row.motions["acc_seat"] and h.tried == {10.0: h.acc}
        K = None if row.e is None else mimo_lqr(model, sc.weights, sc.wave).K
        for kn, value in h.linear.items():
            sea = SpectralSea.from_sea_state(4, speed=kn * 1852.0 / 3600.0, heading=135.0)  # a knot
            assert value == pytest.approx(record_rms(model, sea, study.seed, K)["acc_seat"], rel=1e-9), kn


def test_a_figure_marks_a_run_outside_validity_and_says_why():
    """`plots.mark_invalid`: a red frame and the limits that fail on the axes of an invalid run, nothing on a valid
    one; the legends' note the same words (`plots.invalid_words`)."""
    import matplotlib

    matplotlib.use("Agg")
    from wavecat.orchestrator.studies.plots import INVALID, invalid_words, mark_invalid, plt

    x = np.sin(np.linspace(0, 20 * np.pi, 2001))
    valid, invalid = indicators.validity(0.01 * x, 1.0), indicators.validity(0.01 * x, 1.0, crest=12.0, msi=150.0)
    fig, (a, b) = plt.subplots(2)
    mark_invalid(a, valid)
    mark_invalid(b, invalid)
    assert not a.texts and b.texts[0].get_text() == "outside validity: MSI, crest"
    assert invalid_words(invalid) == " (outside validity: MSI, crest)"
    assert matplotlib.colors.same_color(b.spines["left"].get_edgecolor(), INVALID)
    assert not matplotlib.colors.same_color(a.spines["left"].get_edgecolor(), INVALID)
    assert invalid_words(valid) == "" and invalid_words(None) == ""
    plt.close(fig)
