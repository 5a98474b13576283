"""The shipped systems with the controller's force in the strut (semi_active_strut, semi_active_strut_output) against
the exact co-simulated loops (wavecat.sampled, wavecat.lqg_loop) and the continuous Lyapunov RMS."""

import numpy as np
import pytest

from wavecat.analysis import analyze
from wavecat.lqg_loop import EstimatedLoop
from wavecat.orchestrator.cosim import simulate_system
from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.presets import PRESETS
from wavecat.sampled import CoupledLoop
from wavecat.sensors import SensorNoise

SCENARIO = PRESETS["paper-as-printed"]
PAIRS = [("vessel.zs_ddot", "acc"), ("vessel.travel", "travel"), ("vessel.zu", "zu"), ("pontoon.F", "F"),
         ("controller.U_cmd", "U")]  # fmt: skip


def _agree(d, ref):
    for col, key in PAIRS:
        scale = np.abs(ref[key]).max()
        assert scale > 0.0, key
        np.testing.assert_allclose(d[col], ref[key], rtol=0, atol=1e-12 * scale, err_msg=col)


def test_the_controller_drives_the_strut_and_not_the_pontoon(systems_dir):
    for name in ("semi_active_strut", "semi_active_strut_output"):
        system = read_system(systems_dir / f"{name}.ssd")
        driven = {(c.end, c.input) for c in system.connections if c.start == "controller"}
        assert driven == {("vessel", "U_strut")}, name
        assert system.components["controller"].parameters["force_at"] == "strut"


def test_the_strut_cosimulation_equals_the_exact_loop(systems_dir):
    r = simulate_system(read_system(systems_dir / "semi_active_strut.ssd"), stop_time=4.0)
    assert r.error is None and r.steps == 4000
    loop = CoupledLoop(SCENARIO, 0.001, 10, force_at="strut")
    ref = loop.run(r.data["wave.w"])
    _agree(r.data, ref)
    d = r.data  # the pontoon carries no control force: its F (the one of the step just taken) is its spring's alone
    np.testing.assert_allclose(d["pontoon.F"][1:], -SCENARIO.vessel.kp * (d["vessel.zu"] - d["wave.w"])[:-1],
                               rtol=1e-12, atol=1e-9)  # fmt: skip


def test_the_strut_output_feedback_cosimulation_equals_the_exact_lqg_loop(systems_dir):
    r = simulate_system(read_system(systems_dir / "semi_active_strut_output.ssd"), stop_time=4.0)
    assert r.error is None
    loop = EstimatedLoop(SCENARIO, 0.001, 10, force_at="strut")
    noise = SensorNoise(loop.meas.std, loop.meas.bias, 2)  # CraftSensors' default noise_seed
    ref = loop.run(r.data["wave.w"], np.array([noise.draw() for _ in range(402)]))
    _agree(r.data, ref)


def test_the_exact_strut_loop_tends_to_the_continuous_lyapunov_rms():
    """The sampled loop's RMS (its accelerometer reading the held force) against eq (4)'s with y = (C - D K) x:
    two computations of the strut's D, one discrete and one continuous, meet as the steps shrink."""
    cont = analyze(SCENARIO, "strut").controlled
    errors = []
    for h in (1e-3, 2.5e-4):
        loop = CoupledLoop(SCENARIO, h, 1, force_at="strut").stationary_rms()
        errors.append(abs(loop.acc / cont.acc - 1.0))
        assert loop.travel == pytest.approx(cont.travel, rel=0.02) and loop.U == pytest.approx(cont.U, rel=0.02)
    assert errors[1] < 0.01 and errors[1] < 0.5 * errors[0]


def test_compare_with_the_force_in_the_strut(systems_dir):
    from wavecat.orchestrator.studies.compare import compare_systems, comparison_text, pair_names
    from wavecat.orchestrator.studies.loops import LoopPair

    assert pair_names("quarter", "state", "strut") == ("passive", "semi_active_strut")
    assert pair_names("quarter", "output", "strut") == ("passive", "semi_active_strut_output")
    loops = LoopPair.read(systems_dir, names=pair_names("quarter", "state", "strut"))
    assert loops.force_at == "strut" and loops.roles().columns["end"]["U"] == "controller.U_cmd"
    cmp = compare_systems(SCENARIO, loops=loops, stop_time=20.0, transient=2.0)
    exact = CoupledLoop(SCENARIO, 0.001, 10, force_at="strut").stationary_rms()
    assert cmp.discrete["controlled"]["acc"] == pytest.approx(exact.acc, rel=1e-12)
    assert cmp.lyapunov["controlled"]["acc"] == pytest.approx(analyze(SCENARIO, "strut").controlled.acc, rel=1e-12)
    assert cmp.as_dict()["force_at"] == "strut" and "the force in the strut" in comparison_text(cmp)


@pytest.mark.parametrize("vessel", ["half", "whole"])
def test_every_vessel_has_its_pair_with_the_force_in_the_struts(vessel):
    from wavecat.orchestrator.studies.compare import pair_names

    assert pair_names(vessel, "state", "strut") == (f"{vessel}_passive", f"{vessel}_semi_active_strut")
    assert pair_names(vessel, "output", "strut") == (f"{vessel}_passive", f"{vessel}_semi_active_strut_output")
    with pytest.raises(ValueError, match="force_at.*pontoon, strut"):
        pair_names(vessel, "state", "hull")


def test_a_damper_in_the_strut_never_gives_energy_and_has_no_exact_loop(systems_dir):
    from wavecat.orchestrator.studies.compare import compare_systems, pair_names
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.orchestrator.studies.shipped_systems import strut_actuator_values

    loops = LoopPair.read(systems_dir, names=pair_names("quarter", "state", "strut"))
    damper = strut_actuator_values("dissipative", "strut")
    cmp = compare_systems(SCENARIO, loops=loops, stop_time=20.0, transient=2.0, overrides=damper)
    assert cmp.strut_actuator == "dissipative" and cmp.discrete is None
    d = cmp.runs["controlled"].data
    force, v_rel = d["vessel.strut_force"][1:], (d["vessel.zs_dot"] - d["vessel.zu_dot"])[:-1]
    assert np.all(force * v_rel <= 0.0)  # over each step, against the relative velocity at its start
    assert np.mean(force != 0.0) > 0.2
    active = compare_systems(SCENARIO, loops=loops, stop_time=20.0, transient=2.0)
    assert cmp.passive.acc == active.passive.acc  # the same passive run on the same wave
    with pytest.raises(ValueError, match="strut_actuator.*force on the pontoon"):
        strut_actuator_values("dissipative", "pontoon")
