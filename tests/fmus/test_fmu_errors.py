"""Bad input never crashes the host: fmi2Error and one logged message naming variable, value, range."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from fmu_util import Instance

FMI2_ERROR = 3


def _init_error(inst, **params):
    with pytest.raises(FMICallException) as info:
        inst.init(**params)
    assert info.value.status == FMI2_ERROR
    errors = [m for m in inst.messages if m[0] == FMI2_ERROR]
    assert len(errors) == 1, inst.messages
    return errors[0][2]


@pytest.mark.parametrize(
    "name, params, needles",
    [
        ("VesselPlant", {"ms": -1.0}, ["ms", "-1.0", "(0, inf)", "kg"]),
        ("VesselPlant", {"bs": math.nan}, ["bs", "nan", "(0, inf)"]),
        ("VesselPlant", {"end_stops": True, "stroke": 0.0}, ["stroke", "0.0", "(0, inf)", "m"]),
        ("WholeVesselPlant", {"end_stops": True, "stop_damping": -1.0}, ["stop_damping", "-1.0", "[0, inf)"]),
        ("WaveSource", {"f0": 0.0}, ["f0", "0.0", "(0, inf)", "Hz"]),
        ("WaveSource", {"seed": -5}, ["seed", "-5", "[0, 2147483647]"]),
        ("PontoonGasSpring", {"mode": "foo"}, ["mode", "'foo'", "linear"]),
        ("PontoonGasSpring", {"kp": -3.0}, ["kp", "-3.0", "(0, inf)"]),
        ("LqrController", {"R": 0.0}, ["R", "0.0", "(0, inf)"]),
        ("LqrController", {"e2": -1.0}, ["e2", "-1.0", "[0, inf)"]),
    ],
)
def test_invalid_parameter_at_initialization(fmus, name, params, needles):
    inst = Instance(fmus[name])  # logging off: errors are reported anyway
    message = _init_error(inst, **params)
    for needle in needles:
        assert needle in message, (needle, message)
    assert message.startswith("inst: ")  # the instance name
    # the instance survives: reset, valid parameters, and it runs
    inst.slave.reset()
    inst.messages.clear()
    inst.init()
    inst.step(0.0, 1e-3)
    assert not [m for m in inst.messages if m[0] >= FMI2_ERROR]
    inst.free()


@pytest.mark.parametrize(
    "name, inputs, bad",
    [
        ("PontoonGasSpring", {"w": math.nan}, "w"),
        ("PontoonGasSpring", {"U_cmd": math.inf}, "U_cmd"),
        ("VesselPlant", {"F": -math.inf}, "F"),
        ("LqrController", {"zu": math.nan}, "zu"),
    ],
)
def test_non_finite_input_is_rejected_by_set_real_and_changes_nothing(fmus, name, inputs, bad):
    inst = Instance(fmus[name])
    inst.init()
    inst.step(0.0, 1e-3)
    outputs = [v.name for v in fmus[name].md.modelVariables if v.causality == "output" and v.type == "Real"]
    before = inst.get(*outputs)
    with pytest.raises(FMICallException) as info:
        inst.set(**inputs)
    assert info.value.status == FMI2_ERROR
    ((status, _, message),) = [m for m in inst.messages if m[0] == FMI2_ERROR]
    assert f"input {bad} = " in message and "finite" in message
    assert inst.get(*outputs) == before  # the rejected value never reached the outputs
    inst.step(1e-3, 1e-3)  # nothing changed: the instance goes on
    inst.free()


def test_do_step_before_initialization_and_bad_step_size(fmus):
    inst = Instance(fmus["VesselPlant"])
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    inst.set(ms=-1.0)
    with pytest.raises(FMICallException):
        inst.slave.exitInitializationMode()
    inst.messages.clear()
    with pytest.raises(FMICallException) as info:
        inst.step(0.0, 1e-3)  # after a failed initialization the instance is in the error state
    assert info.value.status == FMI2_ERROR and "not allowed in the error state" in inst.messages[-1][2]
    inst.slave.freeInstance()
    inst = Instance(fmus["VesselPlant"], name="h")
    inst.init()
    with pytest.raises(FMICallException):
        inst.step(0.0, -1e-3)
    assert "communicationStepSize = -0.001 s): communicationStepSize must be in (0, inf)" in inst.messages[-1][2]
    inst.free()


def test_logging_switch_and_categories(fmus):
    quiet = Instance(fmus["LqrController"], name="quiet", logging_on=False)
    quiet.init()
    assert quiet.messages == []  # the K report is an info message
    quiet.free()
    loud = Instance(fmus["LqrController"], name="loud", logging_on=True)
    loud.init()
    assert any("K = [" in m[2] for m in loud.messages)
    loud.free()
    filtered = Instance(fmus["LqrController"], name="filtered", logging_on=True)
    filtered.slave.setDebugLogging(True, ["logStatusError"])
    filtered.init()
    assert filtered.messages == []
    filtered.free()


def test_setting_an_output_is_an_error_not_a_crash(fmus):
    inst = Instance(fmus["VesselPlant"])
    inst.init()
    with pytest.raises(FMICallException) as info:
        inst.slave.setReal([fmus["VesselPlant"].vr["zs"]], [1.0])
    assert info.value.status == FMI2_ERROR
    assert "output zs cannot be set" in inst.messages[-1][2]
    inst.step(0.0, 1e-3)  # the instance goes on
    inst.free()


def test_gas_pontoon_beyond_its_geometric_limit_is_an_fmi2error(fmus):
    inst = Instance(fmus["PontoonGasSpring"])
    inst.init(mode="gas")
    good = inst.slave.getFMUstate()
    inst.set(w=0.6, zu=0.0)  # 0.6 m of compression beyond the static one
    with pytest.raises(FMICallException) as info:
        inst.get("F")
    assert info.value.status == FMI2_ERROR
    message = inst.messages[-1][2]
    assert "compression x = " in message and "geometric limit" in message
    assert "w = 0.6 m" in message and "zu = 0 m" in message  # the inputs that made it
    with pytest.raises(FMICallException):
        inst.set(w=0.0)  # the error state: only a restore, a reset or free
    inst.slave.setFMUstate(good)  # restored to before the bad inputs, the instance goes on
    assert math.isfinite(inst.get("F")[0])
    inst.step(0.0, 1e-3)
    inst.slave.freeFMUstate(good)
    inst.free()


def test_gas_pontoon_rejects_a_load_it_cannot_carry(fmus):
    inst = Instance(fmus["PontoonGasSpring"])
    with pytest.raises(FMICallException) as info:
        inst.init(mode="gas", static_load=1e7)
    assert info.value.status == FMI2_ERROR and "carries at most" in inst.messages[-1][2]
    inst.slave.freeInstance()
