"""The half and whole vessel's shipped systems with the craft's controllers at every end (the sensors' LQG, the force
in the struts) against the exact co-simulated loop (wavecat.vessel_loop), and in the studies."""

import math

import numpy as np
import pytest

from wavecat.orchestrator.cosim import simulate_system
from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.orchestrator.studies.loops import LoopPair
from wavecat.orchestrator.studies.shipped_systems import SENSOR_SEED, system_name, vessel_model
from wavecat.presets import PRESETS
from wavecat.sensors import SensorNoise, SensorParams
from wavecat.vessel_loop import VesselLoop

SC = PRESETS["paper-as-printed"]
CASES = [("whole", "output", "pontoon"), ("whole", "state", "strut"), ("whole", "output", "strut"),
         ("half", "output", "strut")]  # fmt: skip


def _noise(model, samples: int, period: float) -> np.ndarray:
    """Every end's CraftSensors noise (seed SENSOR_SEED + i) in `vessel_measurement`'s order (acc, travel, deflection
    of every end)."""
    ne, p = len(model.ends), SensorParams()
    draws = [SensorNoise(p.noise_std(period), [p.acc_bias, 0.0, 0.0], SENSOR_SEED + i) for i in range(ne)]
    rows = np.array([[d.draw() for d in draws] for _ in range(samples)])  # (samples, end, channel)
    return rows.transpose(0, 2, 1).reshape(samples, 3 * ne)


@pytest.mark.parametrize(("kind", "feedback", "force_at"), CASES)
def test_the_system_reads_what_its_controller_should(systems_dir, kind, feedback, force_at):
    system = read_system(systems_dir / f"{system_name(kind, feedback=feedback, force_at=force_at)}.ssd")
    model = vessel_model(kind, SC)
    into = {(c.start, c.output, c.input) for c in system.connections if c.end == "controller"}
    if feedback == "output":  # the sensors alone; no wave and no state reaches the controller
        want = {(f"sensors_{e.name}", s, f"{s}_{e.name}") for e in model.ends for s in ("acc", "travel", "deflection")}
        assert into == want
        seeds = [system.components[f"sensors_{e.name}"].parameters["noise_seed"] for e in model.ends]
        assert len(set(seeds)) == len(seeds)  # every end its own noise
    else:
        assert {i for _, _, i in into} == {*model.states, *(f"w_{e.name}" for e in model.ends)}
    out = {(c.output, c.end, c.input) for c in system.connections if c.start == "controller"}
    target = (lambda e: ("vessel", f"U_strut_{e}")) if force_at == "strut" else (lambda e: (f"pontoon_{e}", "U_cmd"))
    assert out == {(f"U_cmd_{e.name}", *target(e.name)) for e in model.ends}
    assert LoopPair.read(systems_dir, names=(system_name(kind, False), system.name)).force_at == force_at


@pytest.mark.parametrize(("kind", "feedback", "force_at"), CASES)
def test_the_cosimulation_equals_the_exact_vessel_loop(systems_dir, kind, feedback, force_at):
    """Zero-delay, 2 s: the co-simulated vessel, pontoons, waves, sensors and controller sample by sample as the
    exact recursion given the same waves (the record's, each end's with its eq 3 delay) and the same sensor noise."""
    system = read_system(systems_dir / f"{system_name(kind, feedback=feedback, force_at=force_at)}.ssd")
    r = simulate_system(system, stop_time=2.0)
    assert r.error is None and r.steps == 2000
    d = r.data
    model = vessel_model(kind, SC)
    loop = VesselLoop(model, SC.wave, SC.weights, 0.001, 10, controller="lqg" if feedback == "output" else "lqr",
                      force_at=force_at)  # fmt: skip
    w = np.column_stack([d[f"wave_{e.name}.w"] for e in model.ends])
    ref = loop.run(w, _noise(model, 202, 0.01) if feedback == "output" else None)
    checked = 0
    for e in model.ends:
        for col, key in ((f"vessel.acc_{e.name}", f"acc_{e.name}"), (f"vessel.travel_{e.name}", f"travel_{e.name}"),
                         (f"vessel.zu_{e.name}", None), (f"controller.U_cmd_{e.name}", f"U_{e.name}")):  # fmt: skip
            want = ref[key] if key else ref[f"pontoon_{e.name}"] + w[:, model.ends.index(e)]
            np.testing.assert_allclose(d[col], want, rtol=0, atol=1e-9 * np.abs(want).max(), err_msg=col)
            checked += 1
    for p in ("seat", "bow"):
        np.testing.assert_allclose(d[f"vessel.acc_{p}"], ref[f"acc_{p}"], rtol=0,
                                   atol=1e-9 * np.abs(ref[f"acc_{p}"]).max())  # fmt: skip
    if force_at == "strut":  # each strut's force over the step before as the controller asked for it (active)
        for e in model.ends:
            force = d[f"vessel.strut_force_{e.name}"]
            assert force[0] == 0.0  # at t_0 no force has acted yet
            np.testing.assert_array_equal(force[1:], d[f"controller.U_cmd_{e.name}"][1:])
    assert checked == 4 * len(model.ends)


@pytest.mark.long
def test_a_long_whole_vessel_lqg_cosimulation_meets_the_exact_stationary_rms(systems_dir):
    """600 s of the whole vessel with the sensors' LQG and the forces in the struts, each end on its own eq (3) sea
    (its own seed, no delay) at a 5 ms base step, against the discrete Lyapunov RMS of the same loop, within 4 batch
    standard errors."""
    from wavecat.orchestrator.cosim.ssp import retime

    name = system_name("whole", feedback="output", force_at="strut")
    system = read_system(systems_dir / f"{name}.ssd")
    h = 0.005
    system = retime(system, h, {c: (0.01 if c == "controller" or c.startswith("sensors_") else h)
                                for c in system.components})  # fmt: skip
    model = vessel_model("whole", SC)
    values = {f"wave_{e.name}": {"seed": 11 + i, "delay": 0.0} for i, e in enumerate(model.ends)}
    r = simulate_system(system, stop_time=600.0, start_values=values)
    assert r.error is None
    exact = VesselLoop(model, SC.wave, SC.weights, h, 2, controller="lqg", force_at="strut").stationary_rms().rms
    for col, key in (("vessel.acc_fore_port", "acc_fore_port"), ("vessel.acc_seat", "acc_seat"),
                     ("vessel.roll_acc", "roll_acc"), ("vessel.travel_aft_starboard", "travel_aft_starboard"),
                     ("controller.U_cmd_aft_port", "U_aft_port")):  # fmt: skip
        x = r.data[col][r.data["time"] >= 20.0]
        batches = np.array([np.sqrt(np.mean(b**2)) for b in np.array_split(x, 30)])
        se = batches.std(ddof=1) / math.sqrt(len(batches))
        assert abs(np.sqrt(np.mean(x**2)) - exact[key]) < 4 * se, (col, np.sqrt(np.mean(x**2)), exact[key], se)


def test_the_cosim_fitness_of_the_whole_vessels_strut_lqg_is_the_exact_loop_on_its_wave(systems_dir):
    """`wavecat optimize --vessel whole --feedback output --force-at strut`: a candidate's co-simulated RMS (5 ms
    base step, the controller every 10 ms) is the exact vessel loop's on the same waves and sensor noise."""
    from wavecat.orchestrator.cosim import Simulation
    from wavecat.orchestrator.studies.cosim_fitness import CosimFitness, CosimSettings

    s = CosimSettings(systems_dir=str(systems_dir), vessel="whole", feedback="output", force_at="strut",
                      stop_time=3.0, transient=0.5, wave_seed=5)  # fmt: skip
    e = (2.0e5, 3.0e5, 400.0)
    sc = SC.replace(e1=e[0], e2=e[1], e3=e[2])
    f = CosimFitness(SC, s)
    try:
        ev = f.evaluate(e)
    finally:
        f.close()
    assert ev.error is None
    model = vessel_model("whole", SC)
    loops = s.loops()
    with Simulation(loops.system(True), record=[f"wave_{x.name}.w" for x in model.ends]) as sim:
        data = sim.run(stop_time=3.0, start_values=s.start_values(sc, True)).data
    w = np.column_stack([data[f"wave_{x.name}.w"] for x in model.ends])
    loop = VesselLoop(model, SC.wave, sc.weights, 0.005, 2, controller="lqg", force_at="strut")
    ref = loop.run(w, _noise(model, 302, 0.01))
    keep = ref["time"] >= 0.5
    ends = [x.name for x in model.ends]

    def group(name):
        return math.sqrt(np.mean([np.mean(ref[f"{name}_{x}"][keep] ** 2) for x in ends]))

    assert ev.rms.acc == pytest.approx(group("acc"), rel=1e-9)
    assert ev.rms.travel == pytest.approx(group("travel"), rel=1e-9)
    assert ev.rms.pontoon == pytest.approx(group("pontoon"), rel=1e-9)
    assert ev.rms.U == pytest.approx(group("U"), rel=1e-9)


@pytest.mark.long
def test_compare_and_seastate_run_the_whole_vessels_lqg_with_its_forces_in_the_struts(systems_dir):
    from wavecat.estimator import design_wave
    from wavecat.orchestrator.studies.compare import compare_systems, comparison_text, pair_names
    from wavecat.orchestrator.studies.sea_study import seastate_study, study_loops
    from wavecat.spectra import KNOT
    from wavecat.vessel_analysis import eq3_rms, group_rms, mimo_lqr
    from wavecat.waves import SpectralSea

    loops = LoopPair.read(systems_dir, names=pair_names("whole", "output", "strut"))
    assert (loops.feedback, loops.force_at) == ("output", "strut")
    assert set(loops.roles().sensors) == {"fore_port", "fore_starboard", "aft_port", "aft_starboard"}
    cmp = compare_systems(SC, loops=loops, stop_time=8.0, transient=1.0)
    model = vessel_model("whole", SC)
    K = mimo_lqr(model, SC.weights, SC.wave, "strut").K  # the continuous column: the strut's LQR, not the pontoon's
    want = group_rms(model, eq3_rms(model, SC.wave, K, force_at="strut"))
    assert cmp.lyapunov["controlled"]["acc"] == pytest.approx(want.acc, rel=1e-12)
    text = comparison_text(cmp)
    assert "LQG" in text and "the force in the strut" in text and "if it knew it" in text
    assert cmp.controlled.acc < cmp.passive.acc
    sea = SpectralSea.from_sea_state(4, speed=30 * KNOT, heading=180.0, scale=5.0)
    ss = study_loops(systems_dir, "paper-as-printed", "whole", "output", "strut")
    values = ss.start_values(SC, True, sea=sea)
    assert values["controller"]["G0"] == pytest.approx(design_wave(SC.wave, sea.variance()).G0, rel=1e-12)
    for end in model.ends:  # every end's sensors sample at the controller's step
        assert values[f"sensors_{end.name}"]["sample_period"] == pytest.approx(0.01)
    study = seastate_study(4, scenario=SC, loops=ss, stop_time=8.0, transient=1.0)
    assert [r.label for r in study.rows][:2] == ["passive", "LQG, paper's e"]
    assert study.rows[1].motions["acc_seat"] < study.rows[0].motions["acc_seat"]
