"""The shipped output-feedback system (semi_active_output) against the exact LQG loop (wavecat.lqg_loop)."""

import math

import numpy as np
import pytest

from wavecat.lqg_loop import EstimatedLoop
from wavecat.orchestrator.cosim import simulate_system
from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.presets import PRESETS
from wavecat.sampled import CoupledLoop
from wavecat.sensors import SensorNoise

SCENARIO = PRESETS["paper-as-printed"]
SEED = 2  # CraftSensors' default noise_seed


def _noise(loop, samples):
    noise = SensorNoise(loop.meas.std, loop.meas.bias, SEED)
    return np.array([noise.draw() for _ in range(samples)])


def test_the_controller_reads_the_sensors_alone(systems_dir):
    system = read_system(systems_dir / "semi_active_output.ssd")
    into_controller = {(c.start, c.output) for c in system.connections if c.end == "controller"}
    assert into_controller == {("sensors", "acc"), ("sensors", "travel"), ("sensors", "deflection")}
    assert system.components["controller"].parameters["feedback"] == "output"


def test_the_output_feedback_cosimulation_equals_the_exact_lqg_loop(systems_dir):
    """Zero-delay (the shipped systems' schedule). Under jacobi the sensors are one more stage of the chain: the
    controller reads them a controller period late, which `EstimatedLoop`'s jacobi (no sensor stage) does not model."""
    schedule = "zero-delay"
    r = simulate_system(read_system(systems_dir / "semi_active_output.ssd"), stop_time=4.0, schedule=schedule)
    assert r.error is None and r.steps == 4000
    d = r.data
    loop = EstimatedLoop(SCENARIO, 0.001, 10, schedule)
    ref = loop.run(d["wave.w"], _noise(loop, 402))
    pairs = [("vessel.zs_ddot", "acc"), ("vessel.travel", "travel"), ("vessel.zu", "zu"), ("pontoon.F", "F"),
             ("controller.U_cmd", "U")]  # fmt: skip
    for col, key in pairs:
        scale = np.abs(ref[key]).max()
        np.testing.assert_allclose(d[col], ref[key], rtol=0, atol=1e-12 * scale, err_msg=col)


@pytest.mark.long
def test_a_long_output_feedback_cosimulation_meets_the_exact_stationary_rms(systems_dir):
    """600 s co-simulated against the discrete Lyapunov RMS of the same loop, within 4 batch standard errors."""
    r = simulate_system(read_system(systems_dir / "semi_active_output.ssd"), stop_time=600.0)
    assert r.error is None
    exact = EstimatedLoop(SCENARIO, 0.001, 10).stationary_rms()
    lqr = CoupledLoop(SCENARIO, 0.001, 10).stationary_rms()
    for col, want in (("vessel.zs_ddot", exact.acc), ("vessel.travel", exact.travel), ("controller.U_cmd", exact.U)):
        x = r.data[col][20000:]
        batches = np.array([np.sqrt(np.mean(b**2)) for b in np.array_split(x, 30)])
        se = batches.std(ddof=1) / math.sqrt(len(batches))
        assert abs(np.sqrt(np.mean(x**2)) - want) < 4 * se, col
    assert exact.acc > lqr.acc  # measuring costs something over knowing the state


def test_compare_with_output_feedback_runs_the_lqg_system_beside_its_exact_loop(systems_dir):
    from wavecat.orchestrator.studies.compare import compare_systems, comparison_text, pair_names
    from wavecat.orchestrator.studies.loops import LoopPair

    loops = LoopPair.read(systems_dir, names=pair_names("quarter", "output"))
    assert loops.feedback == "output" and loops.roles().sensors == {"end": "sensors"}
    cmp = compare_systems(SCENARIO, loops=loops, stop_time=20.0, transient=2.0)
    exact = EstimatedLoop(SCENARIO, 0.001, 10).stationary_rms()
    assert cmp.discrete["controlled"]["acc"] == pytest.approx(exact.acc, rel=1e-12)
    assert cmp.as_dict()["feedback"] == "output" and "LQG" in comparison_text(cmp)
    # the controller's Kalman filter and the sensors at the pair's controller step, and no wave into the controller
    values = loops.start_values(SCENARIO, True)
    assert values["controller"]["sample_period"] == values["sensors"]["sample_period"] == pytest.approx(0.01)
    assert cmp.controlled.acc < 0.5 * cmp.passive.acc


@pytest.mark.long
def test_seastate_with_output_feedback_runs_the_lqg_designed_for_the_sea(systems_dir):
    from wavecat.estimator import design_wave
    from wavecat.orchestrator.studies.sea_study import seastate_study, study_loops
    from wavecat.spectra import KNOT
    from wavecat.waves import SpectralSea

    loops = study_loops(systems_dir, "paper-as-printed", "quarter", "output")
    lqg = seastate_study(4, scenario=SCENARIO, loops=loops, stop_time=20.0, transient=2.0)
    lqr = seastate_study(4, scenario=SCENARIO, loops=study_loops(systems_dir, "paper-as-printed"), stop_time=20.0,
                         transient=2.0)  # fmt: skip
    assert [r.label for r in lqg.rows] == ["passive", "LQG, paper's e", "LQG, GA optimum"]
    sea = SpectralSea.from_sea_state(4, speed=30 * KNOT, heading=180.0, scale=5.0)
    values = loops.start_values(SCENARIO, True, sea=sea)
    assert values["controller"]["G0"] == pytest.approx(design_wave(SCENARIO.wave, sea.variance()).G0, rel=1e-12)
    assert lqg.rows[0].rms.acc == lqr.rows[0].rms.acc  # the same passive run on the same record
    for a, b in zip(lqg.rows[1:], lqr.rows[1:], strict=True):  # on the linear water, measuring costs a few per cent
        assert abs(a.rms.acc / b.rms.acc - 1.0) < 0.1, (a.label, a.rms.acc, b.rms.acc)


def test_the_filters_design_sea_has_the_seas_variance():
    from wavecat.estimator import design_wave

    w = design_wave(SCENARIO.wave, 0.04)
    assert math.pi * w.G0 * w.v / w.f0 == pytest.approx(0.04, rel=1e-14)
    assert (w.f0, w.v) == (SCENARIO.wave.f0, SCENARIO.wave.v)
    with pytest.raises(ValueError, match="variance"):
        design_wave(SCENARIO.wave, 0.0)
