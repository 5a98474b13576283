"""The native FMI layer (fmus/native) under a hostile host: threads, re-entrant loggers, huge steps,
foreign FMU states, and the pure C helpers (tests/native/test_wavecat_util.c).

The hosts are C programs with no Python in the process (tests/native/fmi2_stress.c, the scripted
orchestrator/fmubuild/c/fmi2_host.c) and the same script in a Python host (tests/native/fmi2_host.py).
Every case must end with a status and a log line, never a signal. `make fuzz` runs the same cases
with 50 thread rounds, and again with the layer under AddressSanitizer and UndefinedBehaviorSanitizer
(WAVECAT_SANITIZE=1, 10 rounds).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from fuzz_harness import FmuUnderTest, compile_c_host, load_fmu

from wavecat.orchestrator.fmubuild.fmu_build import sanitized_fmu
from wavecat.orchestrator.fmubuild.native import NATIVE_SOURCES, SANITIZE, build_host, sanitizer_env
from wavecat.orchestrator.fmubuild.registry import FMUS

# The native layer under hostile hosts (threads, re-entrant loggers, sanitizers): make test-hosts, which CI runs.
pytestmark = pytest.mark.hosts

HERE = Path(__file__).resolve().parent
SANITIZED = os.environ.get("WAVECAT_SANITIZE") == "1"
ROUNDS = int(os.environ.get("WAVECAT_THREAD_ROUNDS", "3"))
PACKED = "SemiActiveCatamaran"
#: What a sanitizer report looks like on stderr (make fuzz: zero of them).
SANITIZER_REPORT = re.compile(r"ERROR: AddressSanitizer|runtime error:|ERROR: LeakSanitizer|UndefinedBehaviorSanitizer")


def _env() -> dict[str, str]:
    """A C host's environment: nothing of this process (env -i), sanitizer options when sanitized."""
    return {"PATH": "/usr/bin:/bin", **(sanitizer_env() if SANITIZED else {})}


def _run(cmd: list[str], timeout: float = 600, env: dict | None = None) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env or _env())
    assert not SANITIZER_REPORT.search(proc.stderr), proc.stderr[-4000:]
    return proc


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("hosts")
    return {
        "stress": build_host(out / "fmi2_stress", sanitize=SANITIZED, source=HERE / "fmi2_stress.c"),
        "c": compile_c_host(out, sanitize=SANITIZED),
    }


@pytest.fixture(scope="module")
def extracted(fmu_dir, packed_dir, tmp_path_factory) -> dict[str, FmuUnderTest]:
    """Every FMU extracted once, and WaveSource and the packed FMU a second time in other folders."""
    root = tmp_path_factory.mktemp("hostile")
    sources = {n: fmu_dir / f"{n}.fmu" for n in FMUS} | {PACKED: packed_dir / f"{PACKED}.fmu"}
    if SANITIZED:
        sources = {n: sanitized_fmu(p, root / "sanitized" / p.name) for n, p in sources.items()}
    fmus = {n: load_fmu(p, root / n) for n, p in sources.items()}
    fmus["WaveSource#2"] = load_fmu(sources["WaveSource"], root / "second" / "WaveSource")
    fmus[f"{PACKED}#2"] = load_fmu(sources[PACKED], root / "second" / PACKED)
    return fmus


def _spec(f: FmuUnderTest) -> str:
    return f"{f.binary},{f.guid},{f.folder}"


def _threads(hosts, fmus: list[FmuUnderTest], rounds: int, h: float = 0.01) -> str:
    proc = _run([str(hosts["stress"]), "threads", str(rounds), repr(h), *map(_spec, fmus)])
    summary = proc.stdout.strip().splitlines()[-1]
    assert summary == f"threads {rounds} {rounds} 0 0", proc.stdout[-3000:] + proc.stderr[-2000:]
    return proc.stdout


# -- 1. threads: the first instantiation of the process from several threads at once ----------------
def test_every_fmu_from_its_own_thread_at_once(hosts, extracted):
    """A C host starts every FMU of the registry from as many threads at once, in a new process
    each round (so each round is the process's first fmi2Instantiate): every call fmi2OK."""
    _threads(hosts, [extracted[n] for n in FMUS], ROUNDS)


def test_one_fmu_from_two_folders_at_once(hosts, extracted):
    _threads(hosts, [extracted["WaveSource"], extracted["WaveSource#2"]], ROUNDS)


def test_the_packed_fmu_from_two_threads_at_once(hosts, extracted):
    """The closed loop as one FMU, from one folder and from two (its members are FMUs too)."""
    one, two = extracted[PACKED], extracted[f"{PACKED}#2"]
    _threads(hosts, [one, one], max(1, ROUNDS // 4))
    _threads(hosts, [one, two], max(1, ROUNDS // 4))


# -- 2. a logger that calls the instance again ---------------------------------------------------------
@pytest.mark.parametrize("depth", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("name", ["VesselPlant", PACKED])
def test_a_logger_that_calls_the_instance_again(hosts, extracted, name, depth):
    """While a call hands over its messages the logger calls the instance again (fmi2GetReal of an
    unknown value reference, fmi2DoStep with h = -1), nested `depth` deep: each nested call gets
    fmi2Error with its line, the outer calls return, and the instance still steps."""
    proc = _run([str(hosts["stress"]), "reentrant", str(depth), "0.01", _spec(extracted[name])])
    out = proc.stdout
    assert proc.returncode == 0 and out.rstrip().endswith("end"), out[-3000:] + proc.stderr[-2000:]
    nested = re.findall(r"^nested (\d+) getreal (\d+) dostep (\d+)$", out, re.M)
    assert {int(level) for level, _, _ in nested} == set(range(1, depth + 1))
    assert all(g == "3" and s == "3" for _, g, s in nested)  # every nested call: fmi2Error
    # a nested fmi2DoStep is refused (it would change the instance under the outer call), with one line
    assert "was called from the host's logger during fmi2" in out
    assert re.search(r"^outer dostep 3$", out, re.M) and re.search(r"^outer getreal 3$", out, re.M)
    assert re.search(r"^after dostep 0$", out, re.M), out[-2000:]  # the instance was left intact


@pytest.mark.parametrize("name", ["VesselPlant", PACKED])
def test_a_logger_that_frees_the_instance(hosts, extracted, name):
    """fmi2FreeInstance from the logger during a call: the call returns, the handle is dead at once."""
    proc = _run([str(hosts["stress"]), "freeinlogger", "0.01", _spec(extracted[name])])
    out = proc.stdout
    assert proc.returncode == 0 and out.rstrip().endswith("end"), out[-3000:] + proc.stderr[-2000:]
    assert "freed in the logger" in out
    assert re.search(r"^outer getreal 3$", out, re.M)
    assert re.search(r"^after getreal 3$", out, re.M) and re.search(r"^after dostep 3$", out, re.M)


# -- 3 and 4: scripts in the C and the Python host -------------------------------------------------------
def _script(hosts, fmu: FmuUnderTest, script: str, kind: str) -> str:
    if kind == "c":
        cmd, env = [str(hosts["c"]), str(fmu.binary)], _env()
    else:
        cmd = [sys.executable, str(HERE / "fmi2_host.py"), str(fmu.binary)]
        env = dict(os.environ, **(sanitizer_env(preload=True) if SANITIZED else {}))
    proc = subprocess.run(cmd, input=textwrap.dedent(script), capture_output=True, text=True, timeout=300, env=env)
    assert not SANITIZER_REPORT.search(proc.stderr), proc.stderr[-4000:]
    assert proc.returncode == 0 and proc.stdout.rstrip().endswith("end"), proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def _replies(out: str) -> list[str]:
    return [line for line in out.splitlines() if not line.startswith("LOG ")]


@pytest.mark.parametrize("kind", ["c", "python"])
def test_a_huge_step_of_the_packed_fmu_is_refused_and_changes_nothing(hosts, extracted, kind):
    """With no stop time, fmi2DoStep(0, 1e16) and (0, 1e18) are fmi2Error naming the bound (1e9 base
    steps per call), before anything runs; the FMU's time stays 0 and the next step works."""
    f = extracted[PACKED]
    out = _script(hosts, f, f"""
        instantiate x 1 {f.guid} {f.uri} 0
        setup 0 0 0 0 0
        enter
        exit
        dostep 0 1e16
        status 2
        dostep 0 1e18
        dostep 0 0.01
        status 2
        free
        """, kind)  # fmt: skip
    replies = _replies(out)
    assert replies[4:9] == ["dostep 3", "status 0 0.0" if kind == "python" else "status 0 0", "dostep 3", "dostep 0",
                            "status 0 0.01"], out  # fmt: skip
    refusals = [line for line in out.splitlines() if line.startswith("LOG 3") and "longest step" in line]
    assert len(refusals) == 2 and all("1000000 s" in line for line in refusals), out  # 1e9 x 1 ms


@pytest.mark.parametrize("kind", ["c", "python"])
def test_another_fmus_or_another_formats_state_is_refused(hosts, extracted, kind):
    """Serialized bytes carry the FMU's GUID and the format version: PontoonGasSpring refuses a
    WaveSource state, and its own state with another version number; its own bytes restore."""
    wave, pontoon = extracted["WaveSource"], extracted["PontoonGasSpring"]
    begin = "setup 0 0 0 0 0\n        enter\n        exit\n        dostep 0 0.001"
    out = _script(hosts, wave, f"""
        instantiate w 1 {wave.guid} {wave.uri} 0
        {begin}
        getstate 0
        serialize 0
        free
        instantiate p 1 {pontoon.guid} {pontoon.uri} 0
        {begin}
        deserialize 1
        getstate 2
        serialize 2
        patch 8 04000000
        deserialize 3
        getstate 2
        serialize 2
        deserialize 4
        setstate 4
        free
        """, kind)  # fmt: skip
    replies = [r for r in _replies(out) if r.split()[0] in ("deserialize", "setstate")]
    assert replies == ["deserialize 3", "deserialize 3", "deserialize 0", "setstate 0"], out
    assert re.search(r"LOG 3 \S+ p: fmi2DeSerializeFMUstate: a state of another FMU \(GUID '" + re.escape(wave.guid),
                     out), out  # fmt: skip
    assert "a state of serialization format 4 (this FMU reads format 3)" in out


# -- the bridge leaves a Python host's sys.path alone -------------------------------------------------------
SYS_PATH_HOST = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
before = list(sys.path)
for path in sys.argv[1:]:
    md = read_model_description(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="x")
    s.instantiate()
    s.freeInstance()
    assert sys.path == before, (path, [p for p in sys.path if p not in before])
print("unchanged", len(sys.argv) - 1)
"""


def test_sys_path_of_a_python_host_is_unchanged(fmu_dir, packed_dir, tmp_path):
    fmus = [str(fmu_dir / f"{n}.fmu") for n in FMUS] + [str(packed_dir / f"{PACKED}.fmu")]
    proc = subprocess.run([sys.executable, "-c", SYS_PATH_HOST, *fmus], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, TMPDIR=str(tmp_path)))  # fmt: skip
    assert proc.returncode == 0 and f"unchanged {len(fmus)}" in proc.stdout, proc.stdout + proc.stderr[-3000:]


# -- the pure C helpers ------------------------------------------------------------------------------------
def test_the_c_helpers(tmp_path):
    """URI decoding, the UTF-8 check, '%' escaping, the state header and the live sets from four threads
    (tests/native/test_wavecat_util.c),
    under AddressSanitizer and UndefinedBehaviorSanitizer."""
    exe = tmp_path / "test_wavecat_util"
    subprocess.run(["gcc", "-g", "-Wall", "-Wextra", "-Werror", *SANITIZE, f"-I{NATIVE_SOURCES}", "-o", str(exe),
                    str(HERE / "test_wavecat_util.c"), str(NATIVE_SOURCES / "common" / "wavecat_util.c"), "-lm",
                    "-pthread"], check=True)  # fmt: skip
    proc = _run([str(exe)], timeout=60)
    assert proc.returncode == 0 and re.search(r"checks (\d+) failed 0", proc.stdout), proc.stdout + proc.stderr
    assert int(re.search(r"checks (\d+)", proc.stdout).group(1)) > 100


# -- the bounded part of make fuzz's sanitized run, in make test-long ------------------------------------
@pytest.mark.long
def test_a_bounded_fuzz_under_sanitizers(fmu_dir, tmp_path):
    """The layer built under AddressSanitizer and UndefinedBehaviorSanitizer, in a sanitized C host:
    two FMUs from two threads at once, a logger re-entering 3 deep, and 20 random call sequences
    (tests/fuzz_harness.py): no crash, no unlogged error, no sanitizer report (make fuzz: all FMUs,
    the whole grid, both hosts)."""
    import random

    from fuzz_harness import Server, classify, sequence_trial

    from wavecat.orchestrator.fmubuild.native import build_native

    native = build_native(tmp_path / "native", sanitize=True)
    fmus = {n: load_fmu(sanitized_fmu(fmu_dir / f"{n}.fmu", tmp_path / "s" / f"{n}.fmu", native), tmp_path / n)
            for n in ("VesselPlant", "WaveSource")}  # fmt: skip
    stress = build_host(tmp_path / "stress", sanitize=True, source=HERE / "fmi2_stress.c")
    env = {"PATH": "/usr/bin:/bin", **sanitizer_env()}
    threads = _run([str(stress), "threads", "1", "0.01", *map(_spec, fmus.values())], env=env)
    assert threads.stdout.strip().endswith("threads 1 1 0 0"), threads.stdout[-2000:] + threads.stderr[-3000:]
    nested = _run([str(stress), "reentrant", "3", "0.01", _spec(fmus["VesselPlant"])], env=env)
    assert nested.returncode == 0 and nested.stdout.rstrip().endswith("end"), nested.stderr[-3000:]
    log = tmp_path / "c-host.stderr"
    server = Server("c", fmus["VesselPlant"], compile_c_host(tmp_path, sanitize=True),
                    tuple(f"{k}={v}" for k, v in sanitizer_env().items()), stderr=log)  # fmt: skip
    rng = random.Random(0)
    outcomes = [classify(server.run(sequence_trial(fmus["VesselPlant"], rng))) for _ in range(20)]
    server.close()
    assert set(outcomes) <= {"ok", "error"}, outcomes
    assert not SANITIZER_REPORT.search(log.read_text(errors="replace")), log.read_text()[-4000:]


# -- the same in a Python host (fmpy's FMU2Slave through ctypes: the GIL is released in each call) -------------
PY_THREADS = """
import sys, threading
from fmpy.fmi2 import FMU2Slave
specs = [s.split(",") for s in sys.argv[1:]]
barrier, failures = threading.Barrier(len(specs)), []
def life(binary, guid, folder):
    name = binary.rsplit("/", 1)[-1][:-3]
    s = FMU2Slave(guid=guid, unzipDirectory=folder, modelIdentifier=name, instanceName=f"t-{name}")
    barrier.wait()
    try:
        s.instantiate()
        s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
        for k in range(10):
            s.doStep(k * 0.01, 0.01)
        s.terminate(); s.freeInstance()
    except Exception as exc:  # noqa: BLE001
        failures.append(f"{name}: {exc!r}")
threads = [threading.Thread(target=life, args=spec) for spec in specs]
[t.start() for t in threads]; [t.join() for t in threads]
print("failures", failures)
"""


def test_every_fmu_from_its_own_thread_in_a_python_host(extracted, tmp_path):
    """fmpy in threads, every FMU and the packed one at once, in a new process each round (each
    round imports the FMUs' modules for the first time)."""
    specs = [_spec(extracted[n]) for n in [*FMUS, PACKED]]
    for _ in range(max(1, ROUNDS // 2)):
        proc = subprocess.run([sys.executable, "-c", PY_THREADS, *specs], capture_output=True, text=True,
                              timeout=600, env=dict(os.environ, TMPDIR=str(tmp_path)))  # fmt: skip
        assert proc.returncode == 0 and "failures []" in proc.stdout, proc.stdout[-3000:] + proc.stderr[-3000:]


PY_REENTRANT = """
import ctypes, sys
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE
from fmpy.fmi2 import fmi2CallbackFreeMemoryTYPE, calloc, free
binary, guid, folder = sys.argv[1].split(","); depth_max = int(sys.argv[2])
name = binary.rsplit("/", 1)[-1][:-3]
s = FMU2Slave(guid=guid, unzipDirectory=folder, modelIdentifier=name, instanceName="r")
depth, nested = [0], []
def log(env, inst, status, category, message):
    if depth[0] >= depth_max:
        return
    depth[0] += 1
    vr = (ctypes.c_uint * 1)(987654321); out = (ctypes.c_double * 1)()
    g = s.dll.fmi2GetReal(s.component, vr, 1, out)  # the raw calls: fmpy's wrappers raise on errors
    d = s.dll.fmi2DoStep(s.component, ctypes.c_double(0.01), ctypes.c_double(-1.0), 1)
    nested.append((depth[0], g, d))
    depth[0] -= 1
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(log)
cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
s.instantiate(callbacks=cb)
s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
s.doStep(0.0, 0.01)
outer = s.dll.fmi2DoStep(s.component, ctypes.c_double(0.01), ctypes.c_double(-1.0), 1)
keep, depth_max = depth_max, 0
after = s.dll.fmi2DoStep(s.component, ctypes.c_double(0.01), ctypes.c_double(0.01), 1)
s.freeInstance()
print("outer", outer, "after", after, "levels", sorted({d for d, _, _ in nested}),
      "statuses", sorted({(g, d) for _, g, d in nested}))
"""


@pytest.mark.parametrize("name", ["VesselPlant", PACKED])
def test_a_logger_that_calls_the_instance_again_in_a_python_host(extracted, name):
    proc = subprocess.run([sys.executable, "-c", PY_REENTRANT, _spec(extracted[name]), "5"], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert proc.stdout.strip().splitlines()[-1] == "outer 3 after 0 levels [1, 2, 3, 4, 5] statuses [(3, 3)]", (
        proc.stdout[-2000:])  # fmt: skip
