"""The force in the strut in FMUs: VesselPlant's U_strut and LqrController(force_at = strut) against the library."""

import numpy as np
import pytest

from wavecat.estimator import LqgController, kalman_design
from wavecat.lqr import control_force, lqr_design
from wavecat.params import LqrWeights, VesselParams, WaveParams
from wavecat.plant import VesselIntegrator, state_space
from wavecat.sensors import SensorParams, measurement

from fmu_util import Instance

FMI2_ERROR = 3
T = 0.01


def test_the_vessel_fmu_steps_the_strut_force_as_the_library_and_reads_it_in_the_acceleration(fmus):
    v = VesselParams()
    inst = Instance(fmus["VesselPlant"])
    inst.init(zs_start=0.0)
    lib = VesselIntegrator(v, [0.0, 0.0, 0.0, 0.0])
    rng = np.random.default_rng(3)
    t, h = 0.0, 0.002
    for _ in range(300):
        F, U = 200 * rng.normal(), 80 * rng.normal()
        inst.set(F=F, stiffness=v.kp, U_strut=U)
        assert inst.get("zs_ddot") == pytest.approx([lib.acceleration()], rel=1e-13, abs=1e-13)  # no feed-through
        inst.step(t, h)
        lib.step(F, h, v.kp, 0.0, U)
        t += h
        np.testing.assert_allclose(inst.get("zs_dot", "zu_dot", "zs", "zu"), lib.x, rtol=1e-13, atol=1e-16)
        assert inst.get("zs_ddot")[0] == pytest.approx(lib.acceleration(), rel=1e-13)
    inst.free()


@pytest.mark.parametrize("feedback", ["state", "output"])
def test_the_strut_controller_is_the_librarys_lqr_designed_for_the_strut(fmus, feedback):
    vessel, wave = VesselParams(), WaveParams()
    plant = state_space(vessel, wave, "strut")
    K = lqr_design(plant, LqrWeights()).K.ravel()
    assert not np.allclose(K, lqr_design(state_space(vessel, wave), LqrWeights()).K.ravel(), rtol=0.1)
    inst = Instance(fmus["LqrController"])
    inst.init(feedback=feedback, force_at="strut", sample_period=T)
    rng = np.random.default_rng(5)
    if feedback == "state":
        for _ in range(20):
            x = rng.normal(size=5) * [0.1, 0.1, 0.01, 0.01, 0.01]
            inst.set(**dict(zip(("zs_dot", "zu_dot", "zs", "zu", "w"), x, strict=True)))
            assert inst.get("U_cmd")[0] == pytest.approx(control_force(K, x), rel=1e-11)
    else:
        meas = measurement(vessel, SensorParams(), T, "strut")
        lib = LqgController(K, kalman_design(plant, meas, T), D=meas.D)
        t = 0.0
        for _ in range(100):
            y = rng.normal(size=3) * [1.0, 2e-3, 5e-3]
            inst.set(acc=y[0], travel=y[1], deflection=y[2])
            want = lib.update(y)
            assert inst.get("U_cmd")[0] == pytest.approx(want, rel=1e-11, abs=1e-12 * max(1.0, abs(want)))
            inst.step(t, T)
            t += T
    inst.free()


def test_a_bad_force_location_is_an_fmi2error_naming_it(fmus):
    message = Instance(fmus["LqrController"]).init_error(force_at="hull")
    assert "force_at" in message and "'hull'" in message and "pontoon, strut" in message


def test_the_vessels_damper_gives_u_strut_only_where_it_takes_energy_out(fmus):
    v = VesselParams()
    inst = Instance(fmus["VesselPlant"])
    inst.init(zs_start=0.01, strut_actuator="dissipative")
    lib = VesselIntegrator(v, [0.0, 0.0, 0.01, 0.0])
    rng = np.random.default_rng(8)
    t, h, given, zero = 0.0, 0.002, 0, 0
    for _ in range(400):
        F, U = 300 * rng.normal(), 80 * rng.normal()
        inst.set(F=F, stiffness=v.kp, U_strut=U)
        v_rel = lib.x[0] - lib.x[1]
        applied = U if U * v_rel < 0.0 else 0.0
        given, zero = given + (applied != 0.0), zero + (applied == 0.0)
        inst.step(t, h)
        lib.step(F, h, v.kp, 0.0, applied)
        t += h
        np.testing.assert_allclose(inst.get("zs_dot", "zu_dot", "zs", "zu"), lib.x, rtol=1e-13, atol=1e-16)
        assert inst.get("strut_force") == [applied]
    assert given > 50 and zero > 50
    inst.free()


@pytest.mark.parametrize(
    ("name", "params", "needles"),
    [
        ("VesselPlant", {"strut_actuator": "ram"}, ["strut_actuator", "'ram'", "active, dissipative"]),
        ("LqrController", {"dissipative": True}, ["dissipative", "force_at = 'strut'"]),
    ],
)
def test_a_bad_strut_actuator_is_an_fmi2error_naming_it(fmus, name, params, needles):
    message = Instance(fmus[name]).init_error(**params)
    for needle in needles:
        assert needle in message, (needle, message)
