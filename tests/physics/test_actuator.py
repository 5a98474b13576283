"""The pneumatic actuator of Figure 13 (wavecat.actuator) and its FMU form."""

import math
import re

import numpy as np
import pytest

from wavecat.actuator import R_AIR, RHO0, T0, PneumaticActuator, ValveParams, iso6358_flow
from wavecat.gasspring import GasSpring
from wavecat.pontoon import GasPontoon

from fmu_util import Instance

PA = 101325.0


def test_iso6358_flow_choked_subsonic_and_none():
    C, b, T = 1e-8, 0.3, 293.15
    q_max = C * RHO0 * 4e5
    assert iso6358_flow(4e5, 1e5, C, b, T) == pytest.approx(q_max)  # r = 0.25 <= b: choked
    r = 0.65
    assert iso6358_flow(4e5, r * 4e5, C, b, T) == pytest.approx(q_max * math.sqrt(1 - ((r - b) / (1 - b)) ** 2))
    assert iso6358_flow(1e5, 1e5, C, b, T) == 0.0 and iso6358_flow(1e5, 2e5, C, b, T) == 0.0


def _actuator(C=1e-7, deadband=0.0, b=0.3):
    g = GasSpring()
    x = 0.05
    V = g.volume(x)
    valve = ValveParams(conductance=C, deadband=deadband, critical_ratio=b)
    act = PneumaticActuator(valve, lambda _x: V, g.S0, g.params.p0, PA, g.V0)
    return g, act, x, V


def test_initial_fill_rate_is_the_choked_supply_flow():
    g, act, x, V = _actuator(C=1e-8, b=0.5)  # pontoon / tank pressure 0.32 < b: choked
    p_before = act.pressure(x)
    assert act.force(x) == pytest.approx(0.0, abs=1e-9)  # the passive gas: no semi-active force
    act.step(x, 100.0, 1e-3)  # a demand above the present force: fill
    assert act.position == 1
    rate = (act.pressure(x) - p_before) / 1e-3
    expected = 1e-8 * RHO0 * (3e5 + PA) * math.sqrt(T0 / 293.15) * R_AIR * 293.15 / V  # dp/dt = q R T / V
    assert rate == pytest.approx(expected, rel=1e-9)


def test_a_fast_valve_tracks_a_constant_demand_within_its_slew():
    g, act, x, V = _actuator(C=1e-7)
    slew = 1e-7 * RHO0 * (3e5 + PA) * R_AIR * 293.15 / V * g.S0 * 1e-3  # largest force change per 1 ms step
    for _ in range(1000):  # 1 s at 1 ms
        act.step(x, 80.0, 1e-3)
    assert act.force(x) == pytest.approx(80.0, abs=slew)  # bang-bang around the demand
    for _ in range(1000):
        act.step(x, -60.0, 1e-3)
    assert act.force(x) == pytest.approx(-60.0, abs=slew)
    assert 0.0 <= act.pressure(x) <= 3e5  # within ambient and supply


def test_pressure_stays_between_ambient_and_supply():
    g, act, x, V = _actuator(C=1e-5)
    for _ in range(20000):
        act.step(x, 1e6, 1e-3)  # an impossible demand: the tank pressure is the limit
    assert act.pressure(x) == pytest.approx(3e5, rel=1e-3) and act.pressure(x) <= 3e5 * (1 + 1e-9)
    for _ in range(40000):
        act.step(x, -1e6, 1e-3)
    assert act.pressure(x) == pytest.approx(0.0, abs=50.0) and act.pressure(x) >= 0.0


def test_pneumatic_fmu_equals_the_library(fmus):
    rng = np.random.default_rng(5)
    inst = Instance(fmus["PontoonGasSpring"])
    inst.init(mode="gas", actuator="pneumatic", valve_conductance=3e-8, valve_deadband=50.0)
    g = GasSpring()
    model = GasPontoon(g)
    act = PneumaticActuator(ValveParams(conductance=3e-8, deadband=50.0), g.volume, g.S0, g.params.p0, PA, g.V0)
    h = 0.005
    for k in range(400):
        w, zu, U = rng.normal(scale=[0.01, 0.01, 60.0])
        inst.set(w=w, zu=zu, U_cmd=U)
        x = model.compression(zu, w)
        F, U_act, p, pos, stiff = inst.get("F", "U_act", "pressure", "valve_position", "stiffness")
        assert U_act == pytest.approx(act.force(x), rel=1e-12, abs=1e-9)
        assert F == pytest.approx(model.force(zu, w, act.force(x)), rel=1e-12, abs=1e-9)
        assert p == pytest.approx(act.pressure(x), rel=1e-12)
        assert stiff == pytest.approx(model.stiffness(zu, w) * act.gas_ratio(), rel=1e-12)
        assert pos == act.position
        inst.step(k * h, h)
        act.step(x, U, h)
    inst.free()


@pytest.mark.long
def test_lag_study_ideal_row_equals_the_ideal_cosimulation_and_slow_valves_lose(systems_dir, tmp_path):
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.lag import actuator_lag_study, write_lag_study
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.presets import PRESETS

    loops = LoopPair.read(systems_dir)
    study = actuator_lag_study(PRESETS["paper-as-printed"], (1e-6, 1e-8), loops=loops, stop_time=10.0, transient=1.0)
    ideal, fast, slow = study["rows"]
    ref = compare_systems(PRESETS["paper-as-printed"], loops=loops, stop_time=10.0, transient=1.0, seed=1,
                          overrides={"pontoon": {"mode": "gas"}})  # fmt: skip
    for k in ("acc", "travel", "pontoon"):
        assert ideal.reduction_pct[k] == pytest.approx(ref.reduction_pct[k], rel=1e-12)
    assert ideal.tracking == 0.0 and ideal.rms_u_act == pytest.approx(ideal.rms_u_cmd)
    assert slow.tracking > 1.0 and slow.reduction_pct["acc"] < 0.5 * ideal.reduction_pct["acc"]  # too slow a valve
    assert fast.reduction_pct["acc"] > slow.reduction_pct["acc"] + 20.0
    paths = write_lag_study(study, tmp_path)
    assert all(p.stat().st_size > 0 for p in paths.values())


def test_actuated_pontoon_composes_the_pontoon_and_its_actuator():
    """wavecat.pontoon.ActuatedPontoon, the physics behind the PontoonGasSpring FMU, by hand."""
    from wavecat.pontoon import ActuatedPontoon

    spring = GasSpring()
    S0, p0 = spring.S0, spring.params.p0
    lin = ActuatedPontoon("linear", kp=16000.0, spring=spring, static_load=200.0)
    assert lin.force(0.01, 0.002, 5.0) == pytest.approx(-16000.0 * 0.008 + 5.0, rel=1e-15)
    assert lin.compression(0.01, 0.002) == pytest.approx(200.0 / 16000.0 - 0.008, rel=1e-15)
    assert lin.pressure(0.0, 0.0, 5.0) == pytest.approx(p0 + 5.0 / S0, rel=1e-15)
    assert lin.stiffness(0.3, 0.0) == 16000.0 and lin.valve_position == 0.0 and lin.get_state() is None
    gas = ActuatedPontoon("gas", spring=spring, static_load=200.0)
    ref = GasPontoon(spring, 200.0)
    assert gas.stiffness(0.004, 0.0) == ref.stiffness(0.004, 0.0)
    assert gas.force(0.004, 0.0, 3.0) == ref.force(0.004, 0.0, 3.0)
    # pneumatic: U_act is the actuator's, and the gas spring's stiffness scales with the gas
    pn = ActuatedPontoon("gas", spring=spring, static_load=200.0, actuator="pneumatic")
    for _ in range(20):
        pn.step(0.0, 0.0, 50.0, 0.01)
    x = ref.compression(0.0, 0.0)
    act = pn.actuator
    assert pn.u_act(0.0, 0.0, 50.0) == act.force(x) and pn.pressure(0.0, 0.0, 50.0) == act.pressure(x)
    assert act.gas_ratio() > 1.0 and pn.stiffness(0.0, 0.0) == pytest.approx(ref.stiffness(0.0, 0.0) * act.gas_ratio())
    assert pn.valve_position in (-1.0, 0.0, 1.0)
    for bad, says in (
        (dict(mode="foam"), "mode = 'foam' is invalid: must be one of linear, gas"),
        (dict(actuator="magic"), "actuator = 'magic' is invalid: must be one of ideal, pneumatic"),
    ):
        with pytest.raises(ValueError, match=re.escape(says)):
            ActuatedPontoon(**bad)
