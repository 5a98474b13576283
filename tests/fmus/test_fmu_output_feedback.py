"""Output feedback in FMUs: CraftSensors and LqrController(feedback = output) against the library they wrap."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from wavecat.estimator import LqgController, kalman_design
from wavecat.lqr import lqr_design
from wavecat.params import LqrWeights, VesselParams, WaveParams
from wavecat.plant import state_space
from wavecat.sensors import SensorNoise, SensorParams, measurement

from fmu_util import Instance

FMI2_ERROR = 3
T = 0.01
SENSED = ("acc", "travel", "deflection")
ESTIMATES = ("est_zs_dot", "est_zu_dot", "est_zs", "est_zu", "est_w")


def _signals(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3)) * [1.0, 2e-3, 5e-3]


def test_the_sensors_fmu_adds_the_librarys_noise_sample_by_sample(fmus):
    s = SensorParams(acc_bias=0.05, travel_noise=1e-3)
    inst = Instance(fmus["CraftSensors"])
    inst.init(noise_seed=5, acc_bias=s.acc_bias, travel_noise=s.travel_noise, sample_period=T)
    noise = SensorNoise(s.noise_std(T), [s.acc_bias, 0.0, 0.0], seed=5)
    x = _signals(300, seed=1)
    t = 0.0
    for acc, travel, zu in x:
        inst.set(acc_true=acc, travel_true=travel, zu=zu, w=0.3 * zu)
        v = noise.draw()
        np.testing.assert_allclose(inst.get(*SENSED), [acc + v[0], travel + v[1], 0.7 * zu + v[2]], rtol=1e-15,
                                   atol=1e-17)  # fmt: skip
        inst.step(t, T)
        t += T
    inst.free()


def _library_controller(limit=math.inf, **sensor_fields):
    vessel, wave = VesselParams(), WaveParams()
    K = lqr_design(state_space(vessel, wave), LqrWeights()).K.ravel()
    sensors = SensorParams(**sensor_fields)
    kalman = kalman_design(state_space(vessel, wave), measurement(vessel, sensors, T), T)
    return LqgController(K, kalman, sensors.latency, limit)


@pytest.mark.parametrize("latency", [0, 1])
def test_the_output_feedback_controller_is_the_librarys_lqg_and_holds_between_samples(fmus, latency):
    inst = Instance(fmus["LqrController"])
    inst.init(feedback="output", sample_period=T, latency=latency)
    lib = _library_controller(latency=latency)
    t = 0.0
    for y in _signals(200, seed=2):
        inst.set(**dict(zip(SENSED, y, strict=True)))
        estimate = lib.xp if latency else lib.filtered(y)
        want = lib.update(y)
        got = inst.get("U_cmd", *ESTIMATES)
        np.testing.assert_allclose(got, [want, *estimate[:5]], rtol=1e-11, atol=1e-12 * max(1.0, abs(want)))
        inst.step(t, T)
        t += T
        assert inst.get("U_cmd") == [got[0]]  # held after the step, until the next sample's inputs are set
    inst.free()


def test_a_state_of_the_output_feedback_controller_restores_its_future(fmus):
    inst = Instance(fmus["LqrController"])
    inst.init(feedback="output", sample_period=T, latency=0)
    y = _signals(120, seed=4)

    def run(i, rows, t):
        out = []
        for row in rows:
            i.set(**dict(zip(SENSED, row, strict=True)))
            out.append(i.get("U_cmd", "est_w"))
            i.step(t, T)
            t += T
        return np.array(out), t

    _, t1 = run(inst, y[:60], 0.0)
    state = inst.slave.getFMUstate()
    first, _ = run(inst, y[60:], t1)
    blob = inst.slave.serializeFMUstate(state)
    inst.free()
    fresh = Instance(fmus["LqrController"], name="fresh")
    restored = fresh.slave.deSerializeFMUstate(blob)
    fresh.slave.setFMUstate(restored)
    fresh.slave.freeFMUstate(restored)
    again, _ = run(fresh, y[60:], t1)
    fresh.free()
    assert np.array_equal(first, again)
    assert not np.array_equal(first[0], first[-1])


def test_a_step_other_than_the_filters_period_is_an_fmi2error_naming_both(fmus):
    inst = Instance(fmus["LqrController"])
    inst.init(feedback="output", sample_period=T)
    inst.set(acc=0.3, travel=1e-3, deflection=-2e-3)
    with pytest.raises(FMICallException) as info:
        inst.step(0.0, 0.004)
    assert info.value.status == FMI2_ERROR
    message = [m[2] for m in inst.messages if m[0] == FMI2_ERROR][-1]
    assert "h = 0.004" in message and "sample_period = 0.01" in message
    inst.slave.reset()  # the instance survives: reset, and the right step runs
    inst.init(feedback="output", sample_period=T)
    inst.step(0.0, T)
    inst.free()


@pytest.mark.parametrize(
    ("name", "params", "needles"),
    [
        ("LqrController", {"feedback": "sensors"}, ["feedback", "'sensors'", "state, output"]),
        ("LqrController", {"feedback": "output", "latency": 2}, ["latency", "2", "[0, 1]"]),
        ("LqrController", {"feedback": "output", "sample_period": 0.0}, ["sample_period", "0.0", "(0, inf)"]),
        ("CraftSensors", {"acc_noise": -1.0}, ["acc_noise", "-1.0", "[0, inf)"]),
        ("CraftSensors", {"dp_dx": 0.0}, ["dp_dx", "0.0", "(0, inf)"]),
    ],
)
def test_bad_sensor_and_feedback_values_are_fmi2errors_naming_them(fmus, name, params, needles):
    message = Instance(fmus[name]).init_error(**params)
    for needle in needles:
        assert needle in message, (needle, message)


@pytest.mark.parametrize("feedback", ["state", "output"])
def test_a_force_limit_clips_u_in_both_feedbacks_and_the_filter_follows_it(fmus, feedback):
    limit = 30.0
    inst = Instance(fmus["LqrController"])
    inst.init(feedback=feedback, sample_period=T, saturate=True, force_limit=limit)
    lib = _library_controller(limit=limit)
    K = lqr_design(state_space(VesselParams(), WaveParams()), LqrWeights()).K.ravel()
    rng = np.random.default_rng(8)
    t, clipped = 0.0, 0
    for _ in range(150):
        if feedback == "state":
            x = rng.normal(size=5) * [0.05, 0.1, 0.01, 0.01, 0.01]
            inst.set(**dict(zip(("zs_dot", "zu_dot", "zs", "zu", "w"), x, strict=True)))
            want = max(-limit, min(limit, -float(K @ x)))
        else:
            y = rng.normal(size=3) * [3.0, 5e-3, 5e-3]
            inst.set(**dict(zip(SENSED, y, strict=True)))
            want = lib.update(y)
        got = inst.get("U_cmd")[0]
        assert got == pytest.approx(want, rel=1e-11, abs=1e-9) and abs(got) <= limit
        clipped += abs(got) == limit
        inst.step(t, T)
        t += T
    assert clipped > 20
    inst.free()
