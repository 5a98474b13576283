"""The whole vessel's FMUs with the craft's controllers at every end: WholeVesselPlant's U_strut_<end> and its
dampers, WholeVesselLqr's output feedback, force in the struts and force limit, against the library they wrap."""

import numpy as np
import pytest

from wavecat.damper import damper_force
from wavecat.estimator import LqgController, kalman_design
from wavecat.lqr import control_force
from wavecat.params import LqrWeights, WaveParams
from wavecat.sensors import SensorParams, vessel_measurement
from wavecat.vessel_analysis import mimo_lqr
from wavecat.vessel_body import VesselBodyIntegrator
from wavecat.vessels import MODEL_LENGTH, VesselModel, craft_points

from fmu_util import Instance

T = 0.01
MODEL = VesselModel("whole", points=craft_points(MODEL_LENGTH))
ENDS = [e.name for e in MODEL.ends]


@pytest.mark.parametrize("actuator", ["active", "dissipative"])
def test_the_whole_vessel_fmu_steps_the_struts_forces_as_the_library(fmus, actuator):
    v = MODEL.vessel
    inst = Instance(fmus["WholeVesselPlant"])
    inst.init(heave_start=0.0, strut_actuator=actuator)
    lib = VesselBodyIntegrator(MODEL)
    rates = MODEL.strut_rates()
    rng = np.random.default_rng(4)
    t, h, given, zero = 0.0, 0.002, 0, 0
    for _ in range(300):
        F, U = 200 * rng.normal(size=4), 80 * rng.normal(size=4)
        inst.set(**{f"F_{e}": F[i] for i, e in enumerate(ENDS)}, **{f"stiffness_{e}": v.kp for e in ENDS},
                 **{f"U_strut_{e}": U[i] for i, e in enumerate(ENDS)})  # fmt: skip
        before = lib.outputs()
        np.testing.assert_allclose(inst.get(*lib.names), before, rtol=1e-12, atol=1e-14)  # no feed-through of U
        if actuator == "dissipative":
            U = np.array([damper_force(u, float(r @ lib.x)) for u, r in zip(U, rates, strict=True)])
            given, zero = given + int(np.count_nonzero(U)), zero + int(np.sum(U == 0.0))
        inst.step(t, h)
        lib.step(F, h, np.full(4, v.kp), None, U)
        t += h
        np.testing.assert_allclose(inst.get(*lib.names), lib.outputs(), rtol=1e-11, atol=1e-13)
        np.testing.assert_array_equal(inst.get(*(f"strut_force_{e}" for e in ENDS)), U)
    if actuator == "dissipative":
        assert given > 200 and zero > 200
    # the accelerations read the forces that acted: the cabin above each strut, 1 / ms per newton less the others'
    assert not np.allclose(lib.outputs(), lib.C @ lib.x)
    inst.free()


@pytest.mark.parametrize("force_at", ["pontoon", "strut"])
def test_the_whole_vessels_lqg_is_the_librarys(fmus, force_at):
    wave = WaveParams()
    K = mimo_lqr(MODEL, LqrWeights(), wave, force_at).K
    meas = vessel_measurement(MODEL, SensorParams(), T, force_at)
    limit = 30.0
    lib = LqgController(K, kalman_design(MODEL.design_model(wave, force_at), meas, T), limit=limit, D=meas.D)
    inst = Instance(fmus["WholeVesselLqr"])
    inst.init(feedback="output", force_at=force_at, sample_period=T, saturate=True, force_limit=limit)
    rng = np.random.default_rng(6)
    t, clipped = 0.0, 0
    for _ in range(150):
        y = rng.normal(size=12) * np.repeat([2.0, 5e-3, 1e-2], 4)
        inst.set(**dict(zip(meas.names, y, strict=True)))
        before = inst.get(*(f"U_cmd_{e}" for e in ENDS))
        want = lib.step(y)
        np.testing.assert_allclose(before, want, rtol=1e-10, atol=1e-10)
        clipped += int(np.sum(np.abs(want) == limit))
        inst.step(t, T)
        t += T
        np.testing.assert_allclose(inst.get(*(f"U_cmd_{e}" for e in ENDS)), want, rtol=1e-10, atol=1e-10)  # held
    assert clipped > 20
    inst.free()


def test_the_whole_vessels_state_feedback_with_dampers_in_the_struts(fmus):
    K = mimo_lqr(MODEL, LqrWeights(), WaveParams(), "strut").K
    rates = MODEL.strut_rates()
    inst = Instance(fmus["WholeVesselLqr"])
    inst.init(force_at="strut", dissipative=True)
    names = [*MODEL.states, *(f"w_{e}" for e in ENDS)]
    rng = np.random.default_rng(9)
    given = zero = 0
    for _ in range(50):
        x = rng.normal(size=len(names)) * 0.05
        inst.set(**dict(zip(names, x, strict=True)))
        want = [damper_force(control_force(k, x), float(r @ x[: r.size])) for k, r in zip(K, rates, strict=True)]
        np.testing.assert_allclose(inst.get(*(f"U_cmd_{e}" for e in ENDS)), want, rtol=1e-11, atol=1e-12)
        given, zero = given + sum(u != 0.0 for u in want), zero + sum(u == 0.0 for u in want)
    assert given > 30 and zero > 30
    inst.free()


def test_the_lqg_state_restores_mid_run(fmus):
    """The estimate and the held forces are the controller's state: a state taken mid-run and set again replays the
    same forces."""
    inst = Instance(fmus["WholeVesselLqr"])
    inst.init(feedback="output", force_at="strut", sample_period=T)
    rng = np.random.default_rng(2)
    Y = rng.normal(size=(40, 12)) * np.repeat([2.0, 5e-3, 1e-2], 4)
    names = vessel_measurement(MODEL, SensorParams(), T).names

    def run(rows, t0):
        out = []
        for k, y in enumerate(rows):
            inst.set(**dict(zip(names, y, strict=True)))
            out.append(inst.get(*(f"U_cmd_{e}" for e in ENDS)))
            inst.step(t0 + k * T, T)
        return np.array(out)

    run(Y[:20], 0.0)
    state = inst.slave.getFMUstate()
    first = run(Y[20:], 20 * T)
    inst.slave.setFMUstate(state)
    np.testing.assert_array_equal(run(Y[20:], 20 * T), first)
    inst.slave.freeFMUstate(state)
    inst.free()


@pytest.mark.parametrize(
    ("name", "params", "needles"),
    [
        ("WholeVesselLqr", {"feedback": "estimate"}, ["feedback", "'estimate'", "state, output"]),
        ("WholeVesselLqr", {"force_at": "hull"}, ["force_at", "'hull'", "pontoon, strut"]),
        ("WholeVesselLqr", {"dissipative": True}, ["dissipative", "force_at = 'strut'"]),
        ("HalfVesselLqr", {"feedback": "output", "sample_period": 0.0}, ["sample_period"]),
        ("WholeVesselPlant", {"strut_actuator": "ram"}, ["strut_actuator", "'ram'", "active, dissipative"]),
    ],
)
def test_a_bad_controller_setting_is_an_fmi2error_naming_it(fmus, name, params, needles):
    message = Instance(fmus[name]).init_error(**params)
    for needle in needles:
        assert needle in message, (needle, message)


def test_output_feedback_refuses_a_step_that_is_not_its_period(fmus):
    from fmpy.fmi1 import FMICallException

    inst = Instance(fmus["WholeVesselLqr"])
    inst.init(feedback="output", sample_period=T)
    with pytest.raises(FMICallException):
        inst.step(0.0, 0.004)
    assert any("sample_period" in m[2] for m in inst.messages if m[0] == 3)
    inst.slave.freeInstance()
