"""The FMI 2.0 contract under any input and in any host (tests/fuzz_harness.py).

Property-based (hypothesis): random values for every variable of every FMU, before and after
initialization, and random call sequences, each trial in its own forked process of a C host (no
Python in the process, ``env -i``) and of a Python host. Every trial must end in a clean fmi2Error
(with a message) or an accepted value with finite outputs, with the same statuses in both hosts.
A bounded number of examples here (WAVECAT_FUZZ_EXAMPLES, default 20); ``make fuzz`` runs the
whole grid and prints the table, and runs these tests once more with WAVECAT_FUZZ_PROCESS=out:
every instance of both hosts in a worker process (WAVECAT_PROCESS=out), the same properties.
"""

from __future__ import annotations

import math
import os
import random
import subprocess
import urllib.parse
from pathlib import Path

import numpy as np
import pytest
from fuzz_harness import (
    Server,
    classify,
    compile_c_host,
    configurations,
    load_fmu,
    sequence_trial,
    value_cases,
    value_trial,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wavecat.orchestrator.fmubuild.registry import FMUS

# The fuzz of every FMU in a Python and a C host, each trial in a subprocess: make test-hosts, which CI runs.
pytestmark = pytest.mark.hosts

FMU_NAMES = tuple(FMUS)

EXAMPLES = int(os.environ.get("WAVECAT_FUZZ_EXAMPLES", "20"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])  # fmt: skip
ODD_FOLDER = "dé %41 folder"  # a non-ASCII character and a '%' in the path, as the TMPDIR=/tmp/dé


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    return compile_c_host(tmp_path_factory.mktemp("host"))


PACKED = "SemiActiveCatamaran"  # the closed loop as one FMU (wavecat pack): the same contract


@pytest.fixture(scope="module")
def fuzz_fmus(fmu_dir, packed_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz") / ODD_FOLDER
    fmus = {n: load_fmu(fmu_dir / f"{n}.fmu", root / n) for n in FMU_NAMES}
    fmus[PACKED] = load_fmu(packed_dir / f"{PACKED}.fmu", root / PACKED)
    return fmus


PROCESS = os.environ.get("WAVECAT_FUZZ_PROCESS")  # WAVECAT_PROCESS of both hosts' trials (None: the default)


@pytest.fixture(scope="module")
def servers(fuzz_fmus, c_host):
    started: dict[tuple[str, str], Server] = {}
    c_env, py_env = ((f"WAVECAT_PROCESS={PROCESS}",), {"WAVECAT_PROCESS": PROCESS}) if PROCESS else ((), None)

    def get(name: str, kind: str) -> Server:
        if (name, kind) not in started:
            server = started[name, kind] = Server(kind, fuzz_fmus[name], c_host, c_env, py_env)
            if PROCESS == "out":  # the trials do run in a worker: its instantiate says so
                fmu = fuzz_fmus[name]
                lines = server.run([f"instantiate probe 1 {fmu.guid} {fmu.uri} 0", "free"]).lines
                assert any("runs out of process (worker pid" in line for line in lines), (kind, name, lines)
        return started[name, kind]

    yield get
    for server in started.values():
        server.close()


def _statuses(lines: list[str]) -> list[str]:
    return [" ".join(line.split()[:2]) for line in lines if not line.startswith("LOG ")]


def _both(servers, name, script, acceptable=True):
    trials = {kind: servers(name, kind).run(script) for kind in ("c", "python")}
    for kind, trial in trials.items():
        outcome = classify(trial, acceptable)
        assert outcome in ("ok", "error"), (kind, outcome, script, trial.lines)
    assert _statuses(trials["c"].lines) == _statuses(trials["python"].lines), script
    return trials


@FUZZ
@given(data=st.data())
def test_any_value_of_any_variable_is_accepted_or_a_clean_error(servers, fuzz_fmus, data):
    fmu = fuzz_fmus[data.draw(st.sampled_from(FMU_NAMES), label="fmu")]
    where, config = data.draw(st.sampled_from(configurations(fmu)), label="model")
    var = data.draw(st.sampled_from([v for v in fmu.variables if v.causality != "output"]), label="variable")
    label, value, acceptable = data.draw(st.sampled_from(value_cases(var)), label="value")
    phase = data.draw(st.sampled_from(["before", "after"]), label="phase")
    _both(servers, fmu.name, value_trial(fmu, var, value, phase, config), acceptable)


@FUZZ
@given(name=st.sampled_from(FMU_NAMES), seed=st.integers(0, 2**32 - 1))
def test_any_call_sequence_is_legal_or_a_clean_error(servers, fuzz_fmus, name, seed):
    _both(servers, name, sequence_trial(fuzz_fmus[name], random.Random(seed)))


def test_the_grid_runs_each_fmu_in_every_model_it_can_be(fuzz_fmus):
    assert [w for w, _ in configurations(fuzz_fmus["PontoonGasSpring"])] == ["", "mode=gas", "mode=floating"]
    assert [w for w, _ in configurations(fuzz_fmus[PACKED])] == ["", "pontoon.mode=gas", "pontoon.mode=floating",
                                                                 "vessel.strut_actuator=dissipative"]  # fmt: skip
    assert [w for w, _ in configurations(fuzz_fmus["VesselPlant"])] == ["", "strut_actuator=dissipative"]
    assert [w for w, _ in configurations(fuzz_fmus["LqrController"])] == ["", "feedback=output", "force_at=strut"]


@pytest.mark.parametrize("name", ["zu", "w", "zu_dot", "w_dot", "U_cmd"])
@pytest.mark.parametrize("value", ["1e300", "-1e300", "1e160", "nan"])
def test_the_floating_pontoon_meets_any_input_in_the_water_and_out_of_it(servers, fuzz_fmus, name, value):
    """On the floating water the velocities matter (radiation, the slam of re-entry): an extreme one, near the
    draft (zu = 0.1 m: the slam's shallow immersion) or at it, is a finite force or a clean fmi2Error
    ("F = inf is not finite ..."), the same in both hosts."""
    fmu = fuzz_fmus["PontoonGasSpring"]
    ((_, floating),) = [c for c in configurations(fmu) if c[0] == "mode=floating"]
    var = {v.name: v for v in fmu.variables}
    for zu in ("0", "0.1"):
        script = value_trial(fmu, var[name], value, "after", [*floating, f"setreal {var['zu'].vr} {zu}"])
        _both(servers, fmu.name, script, acceptable=value != "nan")


PACKED_FUZZ = settings(FUZZ, max_examples=max(10, EXAMPLES // 2))


@PACKED_FUZZ
@given(data=st.data())
def test_any_value_of_any_packed_fmu_variable_is_accepted_or_a_clean_error(servers, fuzz_fmus, data):
    fmu = fuzz_fmus[PACKED]
    where, config = data.draw(st.sampled_from(configurations(fmu)), label="model")
    var = data.draw(st.sampled_from([v for v in fmu.variables if v.causality != "output"]), label="variable")
    label, value, acceptable = data.draw(st.sampled_from(value_cases(var)), label="value")
    phase = data.draw(st.sampled_from(["before", "after"]), label="phase")
    _both(servers, PACKED, value_trial(fmu, var, value, phase, config), acceptable)


@PACKED_FUZZ
@given(seed=st.integers(0, 2**32 - 1))
def test_any_call_sequence_on_the_packed_fmu_is_legal_or_a_clean_error(servers, fuzz_fmus, seed):
    _both(servers, PACKED, sequence_trial(fuzz_fmus[PACKED], random.Random(seed)))


# -- resourceLocation (item 1) --------------------------------------------------------------------------
def _uri_forms(resources: Path) -> dict[str, tuple[str, bool]]:
    path = str(resources)
    quoted = urllib.parse.quote(path)
    return {
        "as_uri (percent-encoded)": (resources.as_uri(), True),
        "file://localhost/": ("file://localhost" + quoted, True),
        "file:/ (no authority)": ("file:" + quoted, True),
        "upper-case scheme, trailing slash": ("FILE://" + quoted + "/", True),
        "every byte of every segment encoded": (
            "file://" + "/".join("".join(f"%{b:02X}" for b in seg.encode()) for seg in path.split("/")),
            True,
        ),
        "an encoded slash in the authority": ("file://%2F" + quoted[1:], False),
        "http scheme": ("http://localhost" + quoted, False),
        "another host": ("file://example.com" + quoted, False),
        "relative": ("file:resources", False),
        "plain path": (quoted, False),
        "bad percent": ("file://" + quoted + "%zz", False),
        "encoded NUL": ("file://" + quoted + "%00x", False),
        "query": ("file://" + quoted + "?x=1", False),
        "empty path": ("file:", False),
        "NULL": ("-", False),
        "no such folder": ((resources.parent / "nowhere").as_uri(), False),
    }


@pytest.mark.parametrize("kind", ["c", "python"])
def test_resource_location_forms(servers, fuzz_fmus, kind):
    fmu = fuzz_fmus["VesselPlant"]
    for label, (uri, legal) in _uri_forms(fmu.folder / "resources").items():
        script = [f"instantiate u 1 {fmu.guid} {uri} 0", "setup 0 0 0 0 0", "enter", "exit", f"dostep 0 {fmu.step!r}",
                  "free"]  # fmt: skip
        trial = servers("VesselPlant", kind).run(script)
        assert classify(trial) in ("ok", "error"), (label, trial.lines)
        logs = [line for line in trial.lines if line.startswith("LOG 3")]
        if legal:
            assert "instantiate ptr" in trial.lines and "dostep 0" in trial.lines and not logs, (label, trial.lines)
        else:
            assert "instantiate null" in trial.lines and len(logs) == 1, (label, trial.lines)
            assert "resourceLocation" in logs[0] or "cannot be read" in logs[0], (label, logs)


def test_an_unencoded_utf8_path_is_accepted(servers, fuzz_fmus, fmu_dir, tmp_path):
    fmu = load_fmu(fmu_dir / "VesselPlant.fmu", tmp_path / "dé_folder" / "VesselPlant")  # no '%': unambiguous
    for kind in ("c", "python"):
        trial = servers("VesselPlant", kind).run([f"instantiate r 1 {fmu.guid} file://{fmu.folder}/resources 0",
                                                  "free"])  # fmt: skip
        assert "instantiate ptr" in trial.lines, trial.lines


# -- the state machine (item 9), FMU states (item 10) ----------------------------------------------------
def _run(servers, fmu, lines, kind="c"):
    return servers(fmu.name, kind).run([f"instantiate s 1 {fmu.guid} {fmu.uri} 0", *lines, "free"]).lines


def _status_of(lines, cmd):
    return [int(line.split()[1]) for line in lines if line.split()[0] == cmd]


@pytest.mark.parametrize("kind", ["c", "python"])
def test_illegal_calls_are_errors_with_a_message(servers, fuzz_fmus, kind):
    fmu = fuzz_fmus["VesselPlant"]
    h = fmu.step
    cases = {
        "exit without enter": (["setup 0 0 0 0 0", "exit"], "exit"),
        "enter twice": (["setup 0 0 0 0 0", "enter", "enter"], "enter"),
        "doStep before initialization": ([f"dostep 0 {h}"], "dostep"),
        "doStep after terminate": (["setup 0 0 0 0 0", "enter", "exit", "terminate", f"dostep 0 {h}"], "dostep"),
        "doStep at NaN": (["setup 0 0 0 0 0", "enter", "exit", f"dostep nan {h}"], "dostep"),
        "doStep at inf": (["setup 0 0 0 0 0", "enter", "exit", f"dostep inf {h}"], "dostep"),
        "doStep past stopTime": (
            ["setup 0 0 0 1 0.002", "enter", "exit", "dostep 0 0.001", "dostep 0.001 0.0011"],
            "dostep",
        ),  # fmt: skip
        "setupExperiment in initialization mode": (["setup 0 0 0 0 0", "enter", "setup 0 0 0 0 0"], "setup"),
        "Boolean 2 for noSetFMUStatePriorToCurrentPoint": (
            ["setup 0 0 0 0 0", "enter", "exit", f"dostep 0 {h} 2"],
            "dostep",
        ),  # fmt: skip
    }
    for label, (lines, cmd) in cases.items():
        out = _run(servers, fmu, lines, kind)
        assert _status_of(out, cmd)[-1] == 3, (label, out)
        assert any(line.startswith("LOG 3") for line in out), (label, out)


@pytest.mark.parametrize("kind", ["c", "python"])
def test_calls_on_a_freed_handle_and_a_double_free_do_not_crash(servers, fuzz_fmus, kind):
    fmu = fuzz_fmus["VesselPlant"]
    script = [f"instantiate a 1 {fmu.guid} {fmu.uri} 0", "setup 0 0 0 0 0", "enter", "exit", "freekeep",
              f"dostep 0 {fmu.step}", "getreal 10", "getstate 0", "terminate", "freekeep", "free",
              f"instantiate b 1 {fmu.guid} {fmu.uri} 0", "setup 0 0 0 0 0", "enter", "exit",
              f"dostep 0 {fmu.step}", "free"]  # fmt: skip
    trial = servers("VesselPlant", kind).run(script)
    assert trial.signal == 0 and trial.code == 0 and "end" in trial.lines, trial.lines
    assert _status_of(trial.lines, "dostep") == [3, 0]  # the stale handle: fmi2Error; the new instance runs
    assert _status_of(trial.lines, "getreal") == [3] and _status_of(trial.lines, "terminate") == [3]


@pytest.mark.parametrize("kind", ["c", "python"])
def test_wrong_guid_and_model_exchange_give_null_and_one_line(servers, fuzz_fmus, kind):
    fmu = fuzz_fmus["WaveSource"]
    for script in ([f"instantiate g 1 {'0' * 8} {fmu.uri} 0"], [f"instantiate m 0 {fmu.guid} {fmu.uri} 0"],
                   [f"instantiate - 1 {fmu.guid} {fmu.uri} 0"]):  # fmt: skip
        trial = servers("WaveSource", kind).run([*script, "setup 0 0 0 0 0", "dostep 0 0.01", "free"])
        assert "instantiate null" in trial.lines, trial.lines
        assert len([line for line in trial.lines if line.startswith("LOG 3")]) == 1, trial.lines
        assert _status_of(trial.lines, "setup") == [3] and _status_of(trial.lines, "dostep") == [3]  # a NULL instance
        assert classify(trial) == "error"


def test_a_communication_point_off_the_fmu_time_is_a_warning_once(servers, fuzz_fmus):
    fmu = fuzz_fmus["WaveSource"]
    out = _run(servers, fmu, ["setup 0 0 0 0 0", "enter", "exit", "dostep 0 0.01", "dostep 0.05 0.01",
                              "dostep 0.5 0.01", "getreal 6"])  # fmt: skip
    assert _status_of(out, "dostep") == [0, 1, 1]
    assert len([line for line in out if line.startswith("LOG 1")]) == 1  # reported once per instance
    out = _run(servers, fmu, ["setup 0 0 0 0 0", "enter", "exit", "dostep 0 0.01", "dostep 0.5 0.01", "status 2"])
    ((last,),) = [line.split()[2:] for line in out if line.startswith("status 0")]
    assert float(last) == pytest.approx(0.51, rel=1e-15)  # the FMU takes the master's clock


@pytest.mark.parametrize("kind", ["c", "python"])
def test_fmu_state_rules(servers, fuzz_fmus, kind):
    fmu = fuzz_fmus["VesselPlant"]
    ms = next(v.vr for v in fmu.variables if v.name == "ms")
    zs = next(v.vr for v in fmu.variables if v.name == "zs")
    # a snapshot taken after a rejected initialization restores (item 10): back to initialization mode
    out = _run(servers, fmu, ["setup 0 0 0 0 0", "enter", f"setreal {ms} -1", "exit", "getstate 0", "setstate 0",
                              f"setreal {ms} 13.5", "exit", f"dostep 0 {fmu.step}", f"getreal {zs}"], kind)  # fmt: skip
    assert _status_of(out, "exit") == [3, 0] and _status_of(out, "setstate") == [0] and _status_of(out, "dostep") == [0]
    # freeFMUstate sets the host's pointer to NULL; an unknown or freed state is an error, not a crash
    out = _run(servers, fmu, ["getstate 1", "freestate 1", "setstate 1", "freestate 1", "setstate 5"], kind)
    assert "freestate 0 null" in out and _status_of(out, "setstate") == [3, 3]
    # serialization round trip into a fresh instance equals the original
    out = servers(fmu.name, kind).run([f"instantiate a 1 {fmu.guid} {fmu.uri} 0", "setup 0 0 0 0 0", "enter", "exit",
                                       f"dostep 0 {fmu.step}", "getstate 2", "serialize 2", f"getreal {zs}", "free",
                                       f"instantiate b 1 {fmu.guid} {fmu.uri} 0", "deserialize 3", "setstate 3",
                                       f"getreal {zs}", f"dostep {fmu.step} {fmu.step}", "free"]).lines  # fmt: skip
    gets = [line for line in out if line.startswith("getreal")]
    assert len(gets) == 2 and gets[0] == gets[1] and _status_of(out, "dostep") == [0, 0], out


def test_get_fmu_state_into_an_existing_state_does_not_leak(servers, fuzz_fmus):
    fmu = fuzz_fmus["PontoonGasSpring"]
    lines = ["setup 0 0 0 0 0", "enter", "exit", "getstate 0", *(["getstate 0"] * 300), "rss",
             *(["getstate 0"] * 3000), "rss"]  # fmt: skip
    out = _run(servers, fmu, lines)
    before, after = (int(line.split()[1]) for line in out if line.startswith("rss"))
    assert after - before < 300, (before, after)  # 1 kB per call (the old leak) would be 3000 kB


def test_memory_per_instance_cycle_is_below_the_do_nothing_pythonfmu_fmu(fuzz_fmus, tmp_path):
    """Item 12: instantiate, 100 steps, free, 500 times in one Python host, beside pythonfmu's null FMU."""
    from wavecat.orchestrator.fmubuild.fmu_build import build_plain

    null = load_fmu(build_plain(Path(__file__).resolve().parents[2] / "fmus" / "wavecat_fmu_null.py", tmp_path),
                    tmp_path / "null")  # fmt: skip
    growth = {}
    for fmu in (fuzz_fmus["VesselPlant"], null):
        server = Server("python", fmu)
        cyc = f"cycles {{}} {fmu.guid} {fmu.uri} 0.001"
        out = server.run([cyc.format(20), "rss", cyc.format(500), "rss"]).lines
        server.close()
        assert "cycles 0" in out, out
        before, after = (int(line.split()[1]) for line in out if line.startswith("rss"))
        growth[fmu.name] = (after - before) / 500
    assert growth["VesselPlant"] <= growth["NullSlave"], growth


# -- the C host's process exit (item 5) -------------------------------------------------------------------
EXIT_RUNS = int(os.environ.get("WAVECAT_EXIT_RUNS", "8"))


@pytest.mark.long
def test_clean_runs_in_a_c_host_exit_cleanly(fuzz_fmus, c_host, tmp_path):
    fmu = fuzz_fmus["LqrController"]
    script = f"instantiate x 1 {fmu.guid} {fmu.uri} 0\nsetup 0 0 0 0 0\nenter\nexit\ndostep 0 0.01\nterminate\nfree\n"
    codes, outputs = [], []
    cmd = ["env", "-i", str(c_host), str(fmu.binary)]
    for start in range(0, EXIT_RUNS, 4):  # four processes at a time
        batch = range(min(4, EXIT_RUNS - start))
        procs = [subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for _ in batch]
        outputs += [p.communicate(script, timeout=120)[0] for p in procs]
        codes += [p.returncode for p in procs]
    assert codes == [0] * EXIT_RUNS, codes
    assert all(out.strip().endswith("end") and "dostep 0" in out for out in outputs)


# -- issue 12 item 2: the C host under env -i equals fmpy ------------------------------------------------
@pytest.mark.parametrize("name", FMU_NAMES)
def test_c_host_under_env_i_equals_fmpy(fuzz_fmus, c_host, fmu_dir, name, tmp_path):
    from fmpy import simulate_fmu

    fmu = fuzz_fmus[name]
    outputs = fmu.outputs
    stop = 200 * fmu.step
    csv = tmp_path / "c.csv"
    vrs = ",".join(str(v.vr) for v in outputs)
    script = (f"instantiate c 1 {fmu.guid} {fmu.uri} 0\nsetup 0 0 0 1 {stop!r}\nenter\nexit\n"
              f"run 0 {stop!r} {fmu.step!r} {vrs} {csv}\nterminate\nfree\n")  # fmt: skip
    nowrite = tmp_path / "readonly"
    nowrite.mkdir()
    nowrite.chmod(0o555)  # a working directory with no write permission, HOME unset (env -i)
    proc = subprocess.run(["env", "-i", str(c_host), str(fmu.binary)], input=script, capture_output=True, text=True,
                          cwd=nowrite, timeout=120)  # fmt: skip
    nowrite.chmod(0o755)
    assert proc.returncode == 0 and "run 0" in proc.stdout, proc.stdout + proc.stderr
    ours = np.loadtxt(csv, delimiter=",", ndmin=2)
    ref = simulate_fmu(str(fmu_dir / f"{name}.fmu"), stop_time=stop, output_interval=fmu.step,
                       output=[v.name for v in outputs])  # fmt: skip
    assert ours.shape[0] == len(ref) and np.allclose(ours[:, 0], ref["time"], rtol=0, atol=1e-12)
    for i, v in enumerate(outputs):
        scale = max(1.0, float(np.abs(ref[v.name]).max()))
        assert np.abs(ours[:, i + 1] - ref[v.name]).max() <= 1e-12 * scale, v.name
    assert math.isfinite(ours[-1, 1])
