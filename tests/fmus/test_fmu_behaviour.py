"""Each FMU's outputs equal the wavecat function it wraps (1e-12), and independent checks."""

import math

import numpy as np
import pytest
import scipy.signal

from wavecat.gasspring import GasSpring, GasSpringParams
from wavecat.lqr import lqr_design
from wavecat.orchestrator.fmubuild.registry import FMUS
from wavecat.params import LqrWeights, VesselParams, WaveParams
from wavecat.plant import STATES, VesselIntegrator, state_space, vessel_state_space
from wavecat.pontoon import GasPontoon, LinearPontoon
from wavecat.waves import WaveGenerator, stationary_variance

from fmu_util import Instance

# irregular communication steps: the FMUs must be exact for any step size
STEPS = np.array([1e-3, 2e-3, 5e-4, 1e-2, 1e-3, 3e-3] * 60)


def test_wave_source_equals_wave_generator_bit_for_bit(fmus):
    inst = Instance(fmus["WaveSource"])
    inst.init(seed=7, f0=0.3, G0=2e-6, v=10.0)
    gen = WaveGenerator(WaveParams(f0=0.3, G0=2e-6, v=10.0), seed=7)
    assert inst.get("w")[0] == gen.w
    t, w_prev = 0.0, gen.w
    for h in STEPS:
        inst.step(t, h)
        t += h
        w = float(gen.advance(h)[0])
        got_w, got_wdot = inst.get("w", "w_dot")
        assert got_w == w
        assert got_wdot == pytest.approx((w - w_prev) / h, rel=1e-12)
        w_prev = w
    inst.free()


def test_wave_source_statistics(fmus):
    inst = Instance(fmus["WaveSource"])
    wave = WaveParams()
    inst.init(seed=3)
    w = []
    for k in range(20000):
        inst.step(k * 0.5, 0.5)
        w.append(inst.get("w")[0])
    inst.free()
    assert np.var(w) == pytest.approx(stationary_variance(wave), rel=0.03)


def test_wave_source_fixed_start(fmus):
    inst = Instance(fmus["WaveSource"])
    inst.init(random_start=False, w_start=0.2)
    assert inst.get("w", "w_dot") == [0.2, pytest.approx(-2 * math.pi * WaveParams().f0 * 0.2)]
    inst.free()


def test_vessel_plant_equals_integrator_and_independent_zoh(fmus):
    rng = np.random.default_rng(1)
    vessel = VesselParams(ms=12.0, mu=40.0, ks=5000.0, bs=250.0)
    x0 = [0.1, -0.05, 0.02, -0.01]
    inst = Instance(fmus["VesselPlant"])
    inst.init(
        ms=12.0,
        mu=40.0,
        ks=5000.0,
        bs=250.0,
        zs_dot_start=x0[0],
        zu_dot_start=x0[1],
        zs_start=x0[2],
        zu_start=x0[3],
    )
    integ = VesselIntegrator(vessel, x0)
    A, B = vessel_state_space(vessel)
    x_ref = np.array(x0)
    t = 0.0
    names = ("zs_dot", "zu_dot", "zs", "zu", "zs_ddot", "travel")
    for h in STEPS:
        F = float(rng.normal() * 200.0)
        inst.set(F=F)
        inst.step(t, h)
        t += h
        x = integ.step(F, h)
        Ad, Bd, *_ = scipy.signal.cont2discrete((A, B.reshape(-1, 1), np.eye(4), np.zeros((4, 1))), h, "zoh")
        x_ref = Ad @ x_ref + Bd[:, 0] * F
        got = np.array(inst.get(*names))
        want = np.array([*x, integ.acceleration(), x[2] - x[3]])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got[:4], x_ref, rtol=1e-9, atol=1e-12)  # independent discretisation
    # the acceleration output is eq (2), first line
    zs_d, zu_d, zs, zu = got[:4]
    assert got[4] == pytest.approx((-vessel.ks * (zs - zu) - vessel.bs * (zs_d - zu_d)) / vessel.ms, rel=1e-12)
    inst.free()


def test_vessel_plant_with_contact_stiffness(fmus):
    """With the pontoon's stiffness connected, the vessel integrates F - k (zu(t) - zu_k) exactly:
    the same as eq (2) with the spring k inside the plant (an independent ZOH of that system)."""
    rng = np.random.default_rng(4)
    vessel, k = VesselParams(), 16000.0
    inst = Instance(fmus["VesselPlant"])
    inst.init(zs_start=0.01)
    integ = VesselIntegrator(vessel, [0.0, 0.0, 0.01, 0.0])
    A, B = vessel_state_space(vessel)
    Ak = A - np.outer(B, [0, 0, 0, k])  # the spring inside the plant
    x_ref = np.array([0.0, 0.0, 0.01, 0.0])
    t = 0.0
    for h in STEPS[:120]:
        w = float(rng.normal() * 0.01)
        F = -k * (x_ref[3] - w)  # the pontoon's force at the step start
        inst.set(F=F, stiffness=k)
        inst.step(t, h)
        t += h
        x = integ.step(F, h, k)
        Ad, Bd, *_ = scipy.signal.cont2discrete((Ak, B.reshape(-1, 1), np.eye(4), np.zeros((4, 1))), h, "zoh")
        x_ref = Ad @ x_ref + Bd[:, 0] * (k * w)  # input k w held: the spring pulls towards the held w
        got = np.array(inst.get("zs_dot", "zu_dot", "zs", "zu"))
        np.testing.assert_allclose(got, x, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got, x_ref, rtol=1e-9, atol=1e-12)
    inst.free()


def test_pontoon_equals_linear_pontoon(fmus):
    rng = np.random.default_rng(2)
    inst = Instance(fmus["PontoonGasSpring"])
    inst.init(kp=20000.0, static_load=500.0)
    model = LinearPontoon(kp=20000.0, static_load=500.0)
    for k in range(200):
        w, zu, U = rng.normal(scale=[0.02, 0.02, 50.0])
        inst.set(w=w, zu=zu, U_cmd=U)  # outputs feed through at the same communication point
        F, U_act, c, stiffness = inst.get("F", "U_act", "compression", "stiffness")
        assert stiffness == 20000.0
        assert F == pytest.approx(model.force(zu, w, U), rel=1e-12, abs=1e-12)
        assert F == pytest.approx(-20000.0 * (zu - w) + U, rel=1e-12, abs=1e-12)
        assert U_act == U and c == pytest.approx(500.0 / 20000.0 - (zu - w), rel=1e-12)
        inst.step(k * 1e-3, 1e-3)
    inst.free()


@pytest.mark.parametrize("geometry", ["closed", "paper"])
def test_pontoon_gas_mode_equals_gas_pontoon(fmus, geometry):
    rng = np.random.default_rng(4)
    inst = Instance(fmus["PontoonGasSpring"])
    dims = {"radius": 0.3, "chord": 0.15, "length": 1.0, "p0": 30000.0}
    inst.init(mode="gas", geometry=geometry, static_load=600.0, **dims)
    model = GasPontoon(GasSpring(GasSpringParams(R=0.3, a=0.15, L=1.0, p0=30000.0), geometry), 600.0)
    x_eq = model.static_compression
    for k in range(200):
        w, zu, U = rng.normal(scale=[0.02, 0.02, 50.0])
        if k == 7:
            zu = w + x_eq + 0.01  # out of the water: no gas force
        inst.set(w=w, zu=zu, U_cmd=U)
        F, c, stiff, p = inst.get("F", "compression", "stiffness", "pressure")
        assert c == pytest.approx(x_eq - (zu - w), rel=1e-12)
        assert F == pytest.approx(model.force(zu, w, U), rel=1e-12, abs=1e-9)
        assert stiff == pytest.approx(model.stiffness(zu, w), rel=1e-12, abs=1e-9)
        if c > 0:  # the ideal actuator's force is a pressure change U / S0 on the saddle plane
            assert p == pytest.approx(model.spring.pressure(c) + U / model.spring.S0, rel=1e-12)
        else:
            assert F == pytest.approx(U - 600.0, rel=1e-12) and stiff == 0.0
        inst.step(k * 1e-3, 1e-3)
    # linearised at the equilibrium, the gas pontoon is the linear one with kp = k(x_eq)
    inst.set(w=0.0, zu=0.0, U_cmd=0.0)
    assert inst.get("stiffness")[0] == pytest.approx(model.equilibrium.stiffness, rel=1e-12)
    assert inst.get("F")[0] == pytest.approx(0.0, abs=1e-8)
    inst.free()


def test_lqr_controller_equals_lqr_design(fmus):
    rng = np.random.default_rng(3)
    weights = LqrWeights(e1=1000.0, e2=50.0, e3=2.0, R=1e-3)
    K = lqr_design(state_space(VesselParams(kp=18000.0), WaveParams(f0=0.2)), weights).K.ravel()
    inst = Instance(fmus["LqrController"])
    inst.init(e1=1000.0, e2=50.0, e3=2.0, R=1e-3, kp=18000.0, f0=0.2)
    for k in range(200):
        x = rng.normal(scale=[0.1, 0.1, 0.01, 0.01, 0.01])
        inst.set(**dict(zip(STATES, x, strict=True)))
        assert inst.get("U_cmd")[0] == pytest.approx(-float(K @ x), rel=1e-12, abs=1e-12)
        inst.step(k * 1e-2, 1e-2)
    inst.free()


def test_lqr_controller_enable_and_gain_override(fmus):
    x = dict(zs_dot=0.1, zu_dot=-0.2, zs=0.01, zu=0.02, w=-0.03)
    off = Instance(fmus["LqrController"], name="off")
    off.init(enable=False)
    off.set(**x)
    assert off.get("U_cmd") == [0.0]
    off.free()
    gains = dict(K_zs_dot=1.0, K_zu_dot=2.0, K_zs=3.0, K_zu=4.0, K_w=5.0)
    manual = Instance(fmus["LqrController"], name="manual")
    manual.init(use_K=True, **gains)
    manual.set(**x)
    expected = -(1.0 * 0.1 + 2.0 * -0.2 + 3.0 * 0.01 + 4.0 * 0.02 + 5.0 * -0.03)
    assert manual.get("U_cmd")[0] == pytest.approx(expected, rel=1e-14)
    manual.free()


@pytest.mark.parametrize("name", [*FMUS, "SemiActiveCatamaran"])
def test_a_step_of_a_hosts_rounding_is_no_step(fmus, packed_dir, name):
    """OMSimulator ends a run with a step of ~1e-13 s: every FMU takes it as zero (fmi2OK, nothing computed), so
    its outputs, derivatives among them, stay what they were, and the run goes on as if it had not been made."""
    from fmu_util import Fmu

    fmu = fmus[name] if name in fmus else Fmu.load(packed_dir / f"{name}.fmu")
    outputs = [v.name for v in fmu.md.modelVariables if v.causality == "output" and v.type == "Real"]
    runs = []
    try:
        for tiny in (False, True):
            inst = Instance(fmu, name=f"tiny{int(tiny)}")
            inst.init()
            t = 0.0
            for _ in range(5):
                inst.step(t, 0.01)
                t += 0.01
            before = inst.get(*outputs)
            if tiny:
                inst.step(t, 1e-13)
                assert inst.get(*outputs) == before  # nothing moved: no difference quotient over 1e-13 s
                t += 1e-13
            inst.step(t, 0.01)
            runs.append(np.array(inst.get(*outputs)))
            inst.free()
    finally:
        if name not in fmus:
            fmu.cleanup()
    assert np.all(np.isfinite(runs[1]))
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-9, atol=1e-12)


def test_the_wave_model_is_chosen_by_its_number_as_by_its_name(fmus):
    """WaveSource's Integer wave_model_number (for hosts that pass no String) gives the record its name gives, bit
    for bit; the two disagreeing is fmi2Error naming both; neither set is eq (3)."""
    runs = {}
    for key, params in (("name", {"wave_model": "spectral"}), ("number", {"wave_model_number": 2}),
                        ("both", {"wave_model": "spectral", "wave_model_number": 2}), ("eq3", {}),
                        ("eq3 by number", {"wave_model_number": 1})):  # fmt: skip
        inst = Instance(fmus["WaveSource"], name=key.replace(" ", "_"))
        inst.init(seed=4, **params)
        out = []
        for k in range(50):
            inst.step(k * 0.01, 0.01)
            out.append(inst.get("w", "w_dot", "w_ddot"))
        runs[key] = np.array(out)
        inst.free()
    assert np.array_equal(runs["name"], runs["number"]) and np.array_equal(runs["name"], runs["both"])
    assert np.array_equal(runs["eq3"], runs["eq3 by number"]) and not np.allclose(runs["eq3"], runs["name"])
    message = Instance(fmus["WaveSource"]).init_error(wave_model="eq3", wave_model_number=2)
    assert "wave_model = 'eq3' and wave_model_number = 2 (spectral) disagree" in message
    message = Instance(fmus["WaveSource"]).init_error(wave_model_number=3)
    assert "wave_model_number" in message and "3" in message
