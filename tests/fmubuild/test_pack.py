"""Issue 12 section 3: the whole closed loop as one multi-rate FMU (wavecat pack).

The packed FMU is measured against the co-simulation of its member FMUs by the project's master
(`simulate_system` on the same system file): the same FMI calls in the same order, so the outputs
must agree to 1e-12 (they are bit-identical) for any communication step that is a multiple of the
base step.
"""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy.fmi2 as f2
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from wavecat.orchestrator.cosim import read_system, simulate_system, write_ssd
from wavecat.orchestrator.fmubuild.pack import PACKED

from fmu_util import blas_environment

SYSTEM_OF = {v: k for k, v in PACKED.items()}


def _reference(systems_dir, system: str, stop: float, interval: float, start_values=None):
    return simulate_system(read_system(systems_dir / f"{system}.ssd"), stop_time=stop, output_interval=interval,
                           start_values=start_values).data  # fmt: skip


@pytest.mark.parametrize("name", PACKED)
def test_packed_fmu_validates_in_fmpy_and_fmutool(packed_dir, name):
    from fmpy.validation import validate_fmu

    fmu = packed_dir / f"{name}.fmu"
    assert validate_fmu(str(fmu)) == []
    exe = Path(sys.executable).with_name("fmutool")
    proc = subprocess.run([str(exe), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=120)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "No semantic error" in text and "ERROR" not in text, text
    names = zipfile.ZipFile(fmu).namelist()
    bundled = {n.split("/")[3] for n in names if n.startswith("resources/wavecat/orchestrator/") and n.count("/") > 3}
    assert bundled == {"cosim"}, bundled  # the engine alone: no study, no build, no command line
    assert "resources/wavecat/orchestrator/__init__.py" in names


def test_packed_variables_are_the_members_with_their_units_starts_and_structure(packed_dir, systems_dir):
    system = read_system(systems_dir / "semi_active.ssd")
    md = read_model_description(str(packed_dir / "SemiActiveCatamaran.fmu"))
    by = {v.name: v for v in md.modelVariables}
    # every member parameter and output, as component.variable, with the member's unit
    for comp in system.components.values():
        for var in comp.model_description.modelVariables:
            if var.causality in ("parameter", "output"):
                outer = by[f"{comp.name}.{var.name}"]
                assert (outer.causality, outer.type, outer.unit) == (var.causality, var.type, var.unit)
                assert var.description in outer.description and comp.name in outer.description
    # starts: the system's bindings first (semi_active.ssd binds kp = 16000, G0 = 1e-6, seed = 1)
    for comp in system.components.values():
        for pname, value in comp.parameters.items():
            assert by[f"{comp.name}.{pname}"].start == str(value).lower() or float(
                by[f"{comp.name}.{pname}"].start) == float(value)  # fmt: skip
    assert by["wave.seed"].type == "Integer" and by["schedule"].type == "String"
    assert by["schedule"].start == "zero-delay"
    # every input of semi_active is driven by a connection but the vessel's strut force (its controller acts in the
    # pontoon) and the controller's sensor inputs, which its state feedback does not read: the packed FMU exposes
    # those alone
    assert [v.name for v in md.modelVariables if v.causality == "input"] == [
        "vessel.U_strut", "controller.acc", "controller.travel", "controller.deflection"]  # fmt: skip
    # the default experiment: the system's, with the slowest member's step (the 10 ms controller)
    ex = md.defaultExperiment
    assert tuple(map(float, (ex.startTime, ex.stopTime, ex.stepSize))) == (system.start_time, system.stop_time, 0.01)
    # ModelStructure: every output, none feeding through from an input
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs and all(u.dependencies == [] for u in md.outputs)
    assert len(md.initialUnknowns) == len(outputs)


def test_passive_packed_fmu_exposes_its_undriven_input(packed_dir, systems_dir):
    system = read_system(systems_dir / "passive.ssd")
    driven = {(c.end, c.input) for c in system.connections}
    undriven = [f"{c.name}.{v.name}" for c in system.components.values() for v in c.model_description.modelVariables
                if v.causality == "input" and (c.name, v.name) not in driven]  # fmt: skip
    md = read_model_description(str(packed_dir / "PassiveCatamaran.fmu"))
    assert undriven == ["pontoon.U_cmd", "vessel.U_strut"]  # the two places a control force can act
    assert [v.name for v in md.modelVariables if v.causality == "input"] == undriven


@pytest.mark.parametrize("interval", [0.001, 0.01, 0.05])
@pytest.mark.parametrize(
    "system", ["semi_active", "passive", "whole_semi_active", "semi_active_output", "whole_semi_active_strut_output"]
)
def test_fmpy_simulate_of_the_packed_fmu_equals_the_co_simulation(packed_dir, systems_dir, system, interval):
    stop = 2.0
    ours = simulate_fmu(str(packed_dir / f"{SYSTEM_OF[system]}.fmu"), stop_time=stop, output_interval=interval)
    ref = _reference(systems_dir, system, stop, interval)
    assert len(ours) == len(ref) == round(stop / interval) + 1
    assert np.abs(ours["time"] - ref["time"]).max() <= 1e-12
    # the output-feedback loops' Kalman filter is designed afresh inside the packed FMU (a Riccati solve): there its
    # signals agree to ~2e-12 of their range (3.3e-10 N of pontoon.F's 150 N measured, from t = 0), held here to
    # 1e-11; every other loop to 1e-12 absolute
    tol = {"semi_active_output": 1e-11, "whole_semi_active_strut_output": 1e-11}.get(system)
    for col in ref.dtype.names[1:]:
        limit = 1e-12 if tol is None else tol * max(1.0, np.abs(ref[col]).max())
        assert np.abs(ours[col] - ref[col]).max() <= limit, col
    moving = "vessel.zs" if "vessel.zs" in ref.dtype.names else "vessel.pitch"
    assert np.ptp(ref[moving]) > 1e-4  # the loop moves


@pytest.mark.long
def test_fmpy_simulate_runs_the_packed_whole_vessel_from_the_command_line(packed_dir, systems_dir, tmp_path):
    """``fmpy simulate WholeVesselCatamaran.fmu``: its default experiment (60 s), the four ends' signals as the
    co-simulation of whole_semi_active has them."""
    out = tmp_path / "whole.csv"
    fmpy = Path(sys.executable).with_name("fmpy")
    argv = [str(fmpy), "simulate", str(packed_dir / "WholeVesselCatamaran.fmu"), "--output-file", str(out),
            "--output-interval", "0.05"]  # fmt: skip
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ours = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    ref = _reference(systems_dir, "whole_semi_active", 60.0, 0.05)
    assert ours["time"][-1] == pytest.approx(60.0) and len(ours) == len(ref)
    for col in ("vessel.acc_bow", "vessel.pitch", "pontoon_aft_port.F", "controller.U_cmd_fore_starboard"):
        assert np.abs(ours[col] - ref[col]).max() <= 1e-9 * np.abs(ref[col]).max(), col


def test_packed_parameters_reach_their_members(packed_dir, systems_dir):
    stop, interval = 1.0, 0.01
    ours = simulate_fmu(str(packed_dir / "SemiActiveCatamaran.fmu"), stop_time=stop, output_interval=interval,
                        start_values={"controller.e3": 40.0, "wave.seed": 7})  # fmt: skip
    ref = _reference(systems_dir, "semi_active", stop, interval, {"controller": {"e3": 40.0}, "wave": {"seed": 7}})
    default = _reference(systems_dir, "semi_active", stop, interval)
    for col in ("vessel.zs_ddot", "controller.U_cmd", "wave.w"):
        assert np.abs(ours[col] - ref[col]).max() <= 1e-12, col
        assert np.abs(ours[col] - default[col]).max() > 1e-6, col  # and the values did change the run


@pytest.mark.parametrize("schedule", ["jacobi", "libcosim", "ecos"])
def test_the_schedule_parameter_selects_the_masters_schedule(packed_dir, systems_dir, schedule):
    stop, interval = 1.0, 0.01
    ours = simulate_fmu(str(packed_dir / "SemiActiveCatamaran.fmu"), stop_time=stop, output_interval=interval,
                        start_values={"schedule": schedule})  # fmt: skip
    system = read_system(systems_dir / "semi_active.ssd")
    ref = simulate_system(system, stop_time=stop, output_interval=interval, schedule=schedule).data
    for col in ref.dtype.names[1:]:
        assert np.abs(ours[col] - ref[col]).max() <= 1e-12, col


class _Slave:
    """The packed FMU through fmpy's FMU2Slave, with its log."""

    def __init__(self, fmu: Path, tmp: Path):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu), unzipdir=str(tmp / "x"))
        self.messages: list[str] = []
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="packed")  # fmt: skip
        self._cb = f2.fmi2CallbackFunctions()
        self._cb.logger = f2.fmi2CallbackLoggerTYPE(lambda env, n, st, cat, msg: self.messages.append(msg.decode()))
        self._cb.allocateMemory = f2.fmi2CallbackAllocateMemoryTYPE(f2.calloc)
        self._cb.freeMemory = f2.fmi2CallbackFreeMemoryTYPE(f2.free)
        self.slave.instantiate(loggingOn=False, callbacks=self._cb)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.valueReference for v in self.md.modelVariables if v.causality == "output"]

    def init(self):
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def steps(self, t: float, n: int, h: float) -> float:
        for _ in range(n):
            self.slave.doStep(t, h)
            t += h
        return t

    def read(self) -> np.ndarray:
        return np.array(self.slave.getReal(self.outputs))


def test_fmu_state_get_set_serialize_and_reset_cover_the_members_and_the_master(packed_dir, tmp_path):
    s = _Slave(packed_dir / "SemiActiveCatamaran.fmu", tmp_path)
    s.init()
    t = s.steps(0.0, 50, 0.01)  # 0.5 s: the 10 ms controller and the 1 ms members in mid-flight
    at_half = s.read()
    state = s.slave.getFMUstate()
    blob = s.slave.serializeFMUstate(state)
    s.steps(t, 37, 0.01)
    ahead = s.read()
    assert np.abs(ahead - at_half).max() > 1e-6
    s.slave.setFMUstate(state)  # back to 0.5 s: the same future again
    assert np.array_equal(s.read(), at_half)
    s.steps(t, 37, 0.01)
    assert np.array_equal(s.read(), ahead)
    restored = s.slave.deSerializeFMUstate(blob)  # the serialized bytes too
    s.slave.setFMUstate(restored)
    s.steps(t, 37, 0.01)
    assert np.array_equal(s.read(), ahead)
    s.slave.freeFMUstate(state)
    s.slave.freeFMUstate(restored)
    # reset: the same run again from the start values
    s.slave.reset()
    s.init()
    s.steps(0.0, 50, 0.01)
    assert np.array_equal(s.read(), at_half)
    s.slave.terminate()
    s.slave.freeInstance()


def test_a_step_that_is_not_a_multiple_of_the_base_step_is_discarded_with_the_reason(packed_dir, tmp_path):
    s = _Slave(packed_dir / "SemiActiveCatamaran.fmu", tmp_path)
    logged = s.messages
    s.init()
    s.steps(0.0, 3, 0.01)
    before = s.read()
    with pytest.raises(FMICallException) as err:
        s.slave.doStep(0.03, 0.0015)
    assert err.value.status == 2  # fmi2Discard
    assert any("0.0015 s is not a whole number of the system's base step 0.001 s" in m for m in logged), logged
    assert np.array_equal(s.read(), before)  # nothing was computed
    s.slave.freeInstance()


def test_a_step_of_rounding_only_is_a_whole_number_of_base_steps(packed_dir, tmp_path):
    """OMSimulator ends a run with a step of about 1.7e-13 s: that is 0 base steps (fmi2OK, nothing
    computed), and a step of 10 ms plus rounding is 10 base steps: the run goes on on its grid,
    equal to a run without the rounding."""
    a, b = _Slave(packed_dir / "SemiActiveCatamaran.fmu", tmp_path / "a"), _Slave(
        packed_dir / "SemiActiveCatamaran.fmu", tmp_path / "b")  # fmt: skip
    for s in (a, b):
        s.init()
        s.steps(0.0, 3, 0.01)
    before = a.read()
    a.slave.doStep(0.03, 1.7e-13)  # fmi2OK (fmpy raises on anything else)
    assert np.array_equal(a.read(), before)
    a.slave.doStep(0.03 + 1.7e-13, 0.01 + 3e-15)
    b.slave.doStep(0.03, 0.01)
    assert np.array_equal(a.read(), b.read())
    for s in (a, b):
        s.slave.freeInstance()


def test_a_member_that_rejects_a_value_fails_initialization_with_its_message(packed_dir, tmp_path):
    s = _Slave(packed_dir / "SemiActiveCatamaran.fmu", tmp_path)
    logged = s.messages
    s.slave.setReal([s.vr["vessel.ms"]], [-1.0])
    s.slave.setupExperiment(startTime=0.0)
    with pytest.raises(FMICallException):
        s.slave.enterInitializationMode()
        s.slave.exitInitializationMode()
    assert any("ms = -1" in m and "vessel" in m for m in logged), logged
    s.slave.reset()  # and the instance can be used again
    s.init()
    s.steps(0.0, 2, 0.01)
    assert np.isfinite(s.read()).all()
    s.slave.freeInstance()


def test_the_packed_fmu_runs_as_one_component_in_libcosim_and_ecos(packed_dir, systems_dir, tmp_path):
    from wavecat.orchestrator.cosim.third_party import run_in_subprocess

    stop, h = 1.0, 0.01
    ssd = write_ssd(tmp_path / "one.ssd", "one", [("loop", str(packed_dir / "SemiActiveCatamaran.fmu"), h, {})], [],
                    h, stop)  # fmt: skip
    cols = ["vessel.zs_ddot", "vessel.travel", "pontoon.F", "controller.U_cmd"]
    ref = _reference(systems_dir, "semi_active", stop, h)
    for engine in ("libcosim", "ecos"):
        out = run_in_subprocess(engine, ssd, stop, [f"loop.{c}" for c in cols])
        for c in cols:
            got = out[f"loop.{c}"]
            seen = ~np.isnan(got)  # libcosim's observer may not sample the last step
            assert seen.sum() >= len(ref) - 1, (engine, c)
            assert np.abs(got[seen] - ref[c][seen]).max() <= 1e-12, (engine, c)


def test_the_packed_fmu_runs_in_a_c_host_under_env_i(packed_dir, systems_dir, tmp_path):
    from fuzz_harness import compile_c_host

    host = compile_c_host(tmp_path)
    folder = tmp_path / "dé %41" / "packed"
    with zipfile.ZipFile(packed_dir / "SemiActiveCatamaran.fmu") as z:
        z.extractall(folder)
    root = ET.parse(folder / "modelDescription.xml").getroot()
    outs = [(int(v.get("valueReference")), v.get("name")) for v in root.iter("ScalarVariable")
            if v.get("causality") == "output"]  # fmt: skip
    stop, h = 1.0, 0.01
    csv = tmp_path / "c.csv"
    script = (
        f"instantiate c 1 {root.get('guid')} {(folder / 'resources').as_uri()} 0\nsetup 0 0 0 1 {stop!r}\n"
        f"enter\nexit\nrun 0 {stop!r} {h!r} {','.join(str(vr) for vr, _ in outs)} {csv}\nterminate\nfree\n"
    )
    binary = folder / "binaries" / "linux64" / "SemiActiveCatamaran.so"
    blas = [f"{k}={v}" for k, v in blas_environment().items()]  # env -i, but for the kernels of the reference
    procs = [subprocess.Popen(["env", "-i", *blas, str(host), str(binary)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(3)]  # fmt: skip
    script_of = [script if i == 0 else script.replace(str(csv), str(tmp_path / f"c{i}.csv")) for i in range(3)]
    results = [p.communicate(sc, timeout=300) for p, sc in zip(procs, script_of, strict=True)]
    for p, (out, err) in zip(procs, results, strict=True):  # and every process exits cleanly
        assert p.returncode == 0 and "run 0" in out and out.strip().endswith("end"), out + err
    ours = np.loadtxt(csv, delimiter=",", ndmin=2)
    ref = _reference(systems_dir, "semi_active", stop, h)
    assert ours.shape[0] == len(ref)
    for i, (_, name) in enumerate(outs):
        assert np.abs(ours[:, i + 1] - ref[name]).max() <= 1e-12, name
    for i in (1, 2):
        assert np.array_equal(np.loadtxt(tmp_path / f"c{i}.csv", delimiter=",", ndmin=2), ours)


def test_a_member_with_integer_outputs_and_a_non_finite_output(cli, counter_fmu, tmp_path):
    """Any system: the test counter FMU (an Integer output; y = NaN from t = 0.5 s), packed alone."""
    ssd = write_ssd(tmp_path / "counting.ssd", "counting", [("counter", str(counter_fmu), 0.1, {})], [], 0.1, 1.0)
    target = tmp_path / "Counting.fmu"
    r = cli("pack", ssd, "-o", target, process=True)
    assert r.code == 0, r.err
    s = _Slave(target, tmp_path)
    md = s.md
    assert {v.name: v.type for v in md.modelVariables if v.causality == "output"} == {
        "counter.n": "Integer",
        "counter.y": "Real",
    }
    s.init()
    t = s.steps(0.0, 4, 0.1)
    assert s.slave.getInteger([s.vr["counter.n"]]) == [4]
    assert s.slave.getReal([s.vr["counter.y"]]) == [pytest.approx(0.3)]
    with pytest.raises(FMICallException) as err:  # y turns NaN: the step that makes it fails, naming it
        s.steps(t, 1, 0.1)
    assert err.value.status == 3
    assert any("counter" in m and "output y = nan is not finite" in m for m in s.messages), s.messages
    s.slave.freeInstance()
