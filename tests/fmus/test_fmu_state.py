"""FMU state: rollback, serialisation into a fresh instance, fmi2Reset, many instantiate/free cycles."""

import numpy as np
import pytest

from wavecat.orchestrator.fmubuild.registry import FMUS
from wavecat.vessel_body import VesselBodyIntegrator
from wavecat.vessels import MODEL_LENGTH, VesselModel, craft_points

from fmu_util import Instance

FMU_NAMES = tuple(FMUS)
CASES = [(n, n) for n in FMU_NAMES] + [("WaveSource", "WaveSource_spectral")]
"""(FMU, parameter set): every FMU, and the wave in a spectral sea."""

OUTPUTS = {
    "WaveSource": ("w", "w_dot"),
    "PontoonGasSpring": ("F", "U_act", "stiffness", "compression"),
    "VesselPlant": ("zs", "zu", "zs_dot", "zu_dot", "zs_ddot", "travel"),
    "LqrController": ("U_cmd",),
    "ComfortMeter": ("a_wk", "a_wf", "wrms", "wrms_f", "msdv", "vdv", "msi"),
    "CraftSensors": ("acc", "travel", "deflection"),
}
INPUTS = {
    "WaveSource": (),
    "PontoonGasSpring": ("w", "zu", "U_cmd"),
    "VesselPlant": ("F", "stiffness"),
    "LqrController": ("zs_dot", "zu_dot", "zs", "zu", "w"),
    "ComfortMeter": ("acc",),
    "CraftSensors": ("acc_true", "travel_true", "zu", "w"),
}
PARAMS = {
    "WaveSource": {"seed": 11, "f0": 0.4},
    "PontoonGasSpring": {"kp": 17000.0},
    "VesselPlant": {"ms": 14.0, "zs_start": 0.02},
    "LqrController": {"e1": 5000.0, "R": 0.002},
    "ComfortMeter": {"scale": 4.0},
    "CraftSensors": {"noise_seed": 5, "acc_bias": 0.05, "travel_noise": 1e-3},
    "WaveSource_spectral": {"wave_model": "spectral", "seed": 3, "heading": 45.0, "components": 64},
}

for _kind in ("half", "whole"):  # the vessel FMUs of section 2.1: their variables from the library they wrap
    _model = VesselModel(_kind, points=craft_points(MODEL_LENGTH))
    _ends = [e.name for e in _model.ends]
    _plant, _lqr = f"{_kind.capitalize()}VesselPlant", f"{_kind.capitalize()}VesselLqr"
    OUTPUTS |= {_plant: VesselBodyIntegrator(_model).names, _lqr: tuple(f"U_cmd_{e}" for e in _ends)}
    INPUTS |= {_plant: tuple(f"{s}_{e}" for e in _ends for s in ("F", "stiffness")),
               _lqr: (*_model.states, *(f"w_{e}" for e in _ends))}  # fmt: skip
    PARAMS |= {_plant: {"ms": 14.0, "pitch_start": 0.01}, _lqr: {"e1": 5000.0, "R": 0.002}}


def _inputs(name, n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, len(INPUTS[name]))) * 0.05


def _run(inst, name, t0, steps, u):
    out = []
    t = t0
    for h, row in zip(steps, u, strict=True):
        inst.set(**dict(zip(INPUTS[name], row, strict=True)))
        inst.step(t, h)
        t += h
        out.append(inst.get(*OUTPUTS[name]))
    return np.array(out), t


OUT_OF_PROCESS = [(n, c, "out") for n, c in CASES if n in ("WaveSource", "PontoonGasSpring", "LqrController")]


@pytest.mark.parametrize("name, case, process", [(n, c, "in") for n, c in CASES] + OUT_OF_PROCESS)
def test_rollback_and_serialised_state_reproduce_the_run(fmus, name, case, process, monkeypatch):
    """In process, and with every instance in a worker process (WAVECAT_PROCESS=out: the states live
    there, the serialized bytes cross over; three FMUs, and the state tests of make fuzz's grid)."""
    monkeypatch.setenv("WAVECAT_PROCESS", process)
    steps = np.tile([1e-3, 2e-3, 4e-3], 100)
    u = _inputs(name, 2 * len(steps))
    inst = Instance(fmus[name])
    inst.init(**PARAMS[case])
    _, t1 = _run(inst, name, 0.0, steps, u[: len(steps)])
    state = inst.slave.getFMUstate()
    first, _ = _run(inst, name, t1, steps, u[len(steps) :])
    inst.slave.setFMUstate(state)
    again, _ = _run(inst, name, t1, steps, u[len(steps) :])
    assert np.array_equal(first, again)

    blob = inst.slave.serializeFMUstate(state)
    inst.slave.freeFMUstate(state)
    inst.free()
    fresh = Instance(fmus[name], name="fresh")
    restored = fresh.slave.deSerializeFMUstate(blob)
    fresh.slave.setFMUstate(restored)
    fresh.slave.freeFMUstate(restored)
    third, _ = _run(fresh, name, t1, steps, u[len(steps) :])
    fresh.free()
    assert np.array_equal(first, third)
    if name in ("WaveSource", "VesselPlant", "ComfortMeter"):  # stateful: the second half differs from the first
        assert not np.array_equal(first[0], first[-1])


def test_a_state_serialized_out_of_process_restores_in_process(fmus, monkeypatch):
    """The serialized bytes are the same format on both sides: a state taken in a worker process
    restores in process (and back) to the same future."""
    steps, name = np.full(100, 1e-3), "VesselPlant"
    u = _inputs(name, 2 * len(steps), seed=3)
    blobs, futures = {}, {}
    for process in ("out", "in"):
        monkeypatch.setenv("WAVECAT_PROCESS", process)
        inst = Instance(fmus[name], name=process)
        inst.init(**PARAMS[name])
        _, t1 = _run(inst, name, 0.0, steps, u[: len(steps)])
        state = inst.slave.getFMUstate()
        blobs[process] = bytes(inst.slave.serializeFMUstate(state))
        inst.slave.freeFMUstate(state)
        futures[process], _ = _run(inst, name, t1, steps, u[len(steps) :])
        inst.free()
    assert blobs["in"] == blobs["out"] and np.array_equal(futures["in"], futures["out"])
    for process, other in (("in", "out"), ("out", "in")):
        monkeypatch.setenv("WAVECAT_PROCESS", process)
        fresh = Instance(fmus[name], name="fresh")
        restored = fresh.slave.deSerializeFMUstate(blobs[other])
        fresh.slave.setFMUstate(restored)
        fresh.slave.freeFMUstate(restored)
        again, _ = _run(fresh, name, t1, steps, u[len(steps) :])
        fresh.free()
        assert np.array_equal(again, futures["in"]), process


@pytest.mark.parametrize("name, case", CASES)
def test_reset_gives_the_trajectory_of_a_fresh_instance(fmus, name, case):
    steps = np.full(200, 1e-3)
    u = _inputs(name, len(steps), seed=5)
    inst = Instance(fmus[name])
    inst.init(**PARAMS[case])
    first, _ = _run(inst, name, 0.0, steps, u)
    inst.slave.reset()
    inst.init(**PARAMS[case])
    after_reset, _ = _run(inst, name, 0.0, steps, u)
    inst.free()
    fresh = Instance(fmus[name], name="fresh")
    fresh.init(**PARAMS[case])
    new, _ = _run(fresh, name, 0.0, steps, u)
    fresh.free()
    assert np.array_equal(first, after_reset) and np.array_equal(first, new)


def test_thousand_instantiate_free_cycles(fmus):
    values = set()
    for k in range(1000):
        inst = Instance(fmus["VesselPlant"], name=f"cycle{k}")
        inst.init(zs_start=0.01)
        inst.set(F=1.0)
        inst.step(0.0, 1e-3)
        values.add(inst.get("zs")[0])
        inst.free()
    assert len(values) == 1  # every cycle computed the same step


@pytest.mark.parametrize("process", ["in", "out"])
@pytest.mark.parametrize("name", ["WaveSource", "SemiActiveCatamaran"])
def test_every_single_byte_change_of_a_serialized_state_is_refused(fmus, packed_dir, name, process, monkeypatch):
    """A state is the bytes that were serialized or nothing: each byte in turn changed (every bit of it inverted) is
    fmi2Error naming what is wrong, in process and with the instance in a worker process, and the instance goes on:
    the unchanged bytes restore after all of them to the same future."""
    from fmpy.fmi1 import FMICallException

    from fmu_util import Fmu

    monkeypatch.setenv("WAVECAT_PROCESS", process)
    fmu = fmus[name] if name in fmus else Fmu.load(packed_dir / f"{name}.fmu")
    try:
        inst = Instance(fmu)
        inst.init()
        for k in range(20):
            inst.step(k * 0.01, 0.01)
        state = inst.slave.getFMUstate()
        blob = bytes(inst.slave.serializeFMUstate(state))
        inst.slave.freeFMUstate(state)
        refused, logged, why = 0, 0, set()
        for i in range(len(blob)):
            bad = bytearray(blob)
            bad[i] ^= 0xFF
            try:
                inst.slave.deSerializeFMUstate(bytes(bad))
            except FMICallException as exc:
                assert exc.status == 3
                refused += 1
            last = [m for m in inst.messages if m[0] == 3]
            inst.messages.clear()
            logged += len(last)  # a message the logger cannot decode as text is lost (and counted missing here)
            why.update(m[2].split(": fmi2DeSerializeFMUstate: ")[-1][:24] for m in last)
        assert refused == logged == len(blob) and len(blob) > 100, (refused, logged, len(blob))
        assert any("CRC-32" in w or w.startswith("a state whose") for w in why), why
        restored = inst.slave.deSerializeFMUstate(blob)  # the instance goes on: its own bytes restore
        inst.slave.setFMUstate(restored)
        inst.slave.freeFMUstate(restored)
        inst.step(0.2, 0.01)
        inst.free()
    finally:
        if name not in fmus:
            fmu.cleanup()
