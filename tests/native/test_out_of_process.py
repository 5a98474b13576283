"""Out-of-process execution (fmus/native/remote/wavecat_remote.c, wavecat_worker.c): the FMUs run wherever
FMI runs, in Python hosts of other versions or without the packages, and in a worker process on request.

The other Pythons are found on this machine (pyenv's, or python3.X on PATH); a venv with only fmpy
is made for each once per run. A machine without them fails the test, unless
WAVECAT_ALLOW_NO_OTHER_PYTHON=1 says that is expected. `make fuzz` runs the long forms (100
instances alive at once, 1000 instantiate/free cycles: WAVECAT_MANY=100 WAVECAT_CYCLES=1000).
"""

from __future__ import annotations

import concurrent.futures
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fuzz_harness import FmuUnderTest, Server, classify, compile_c_host, load_fmu, sequence_trial

from wavecat.orchestrator.fmubuild.native import build_host
from wavecat.orchestrator.fmubuild.registry import FMUS

# The FMUs out of process, in C and Python hosts: make test-hosts, which CI runs.
pytestmark = pytest.mark.hosts

HERE = Path(__file__).resolve().parent
PACKED = ("SemiActiveCatamaran", "PassiveCatamaran")
MANY = int(os.environ.get("WAVECAT_MANY", "3"))
CYCLES = int(os.environ.get("WAVECAT_CYCLES", "3"))
FULL = os.environ.get("WAVECAT_HOSTS_FULL") == "1"
"""make fuzz: every FMU in every other Python, every regression scenario; make test: every FMU in
3.12 (most users' fmpy), two (a plain and a packed one) in 3.13 and the bare 3.11, and the wave
alone plus the multi-rate loop out of process."""
REGRESSION = Path(__file__).resolve().parents[1] / "regression"


def _simulate(fmpy_cli: Path | str, fmu: Path, out: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    """`fmpy simulate`: the default experiment with make fuzz, its first 2 s with make test."""
    stop = [] if FULL else ["--stop-time", "2"]
    return subprocess.run([str(fmpy_cli), "simulate", str(fmu), "--output-file", str(out), *stop], capture_output=True,
                          text=True, timeout=600, env=env or dict(os.environ, TMPDIR=str(out.parent)))  # fmt: skip


def test_fmpy_simulate_in_other_pythons_equals_the_in_process_run(other_hosts, fmu_dir, packed_dir, tmp_path):
    """`fmpy simulate` of every FMU and both packed FMUs in Python 3.12, 3.13 and a 3.11 without
    numpy/scipy/control: exit 0, a warning that says why it runs out of process, and the CSV of
    the in-process run byte for byte (the same arithmetic runs: the same build, in the worker)."""
    fmus = [fmu_dir / f"{n}.fmu" for n in FMUS] + [packed_dir / f"{n}.fmu" for n in PACKED]
    subset = {fmu_dir / "LqrController.fmu", packed_dir / "SemiActiveCatamaran.fmu"}
    own = Path(sys.executable).with_name("fmpy")

    def one(host: str, fmu: Path) -> tuple[str, str, str | None]:
        folder = tmp_path / host.replace(" ", "-") / fmu.stem
        folder.mkdir(parents=True)
        proc = _simulate(other_hosts[host] if host != "in process" else own, fmu, folder / "out.csv",
                         dict(os.environ, TMPDIR=str(folder)))  # fmt: skip
        if proc.returncode != 0:
            return host, fmu.stem, f"exit {proc.returncode}: {proc.stderr[-2000:]}{proc.stdout[-2000:]}"
        why = "runs out of process" in proc.stdout + proc.stderr
        if (host == "in process") == why:
            return host, fmu.stem, f"out-of-process warning {'present' if why else 'missing'}: {proc.stdout[-500:]}"
        return host, fmu.stem, None

    cases = {h: fmus if FULL or h in ("in process", "3.12") else [f for f in fmus if f in subset]
             for h in ["in process", *other_hosts]}  # fmt: skip
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        problems = [p for p in pool.map(lambda a: one(*a), [(h, f) for h in cases for f in cases[h]]) if p[2]]
    assert not problems, problems
    for host in other_hosts:
        for fmu in cases[host]:
            mine = (tmp_path / "in-process" / fmu.stem / "out.csv").read_bytes()
            theirs = (tmp_path / host.replace(" ", "-") / fmu.stem / "out.csv").read_bytes()
            assert theirs == mine, (host, fmu.stem)


def test_a_refused_in_process_load_says_why(other_hosts, fmu_dir, tmp_path):
    """What was found, what is needed, and that the worker process is used."""
    proc = _simulate(other_hosts["3.12"], fmu_dir / "LqrController.fmu", tmp_path / "a.csv")
    expected = (
        r"runs out of process \(worker pid \d+, frames in shared memory\): "
        r"this FMU runs in process in a Python 3\.11 host "
        r"\(with numpy, scipy and control\), but this process runs Python 3\.12\.\d+\s"
    )
    assert re.search(expected, proc.stdout), proc.stdout
    proc = _simulate(other_hosts["3.11 bare"], fmu_dir / "LqrController.fmu", tmp_path / "b.csv")
    assert "runs out of process" in proc.stdout and "No module named" in proc.stdout, proc.stdout
    env = dict(os.environ, WAVECAT_PROCESS="in", TMPDIR=str(tmp_path))
    proc = _simulate(other_hosts["3.12"], fmu_dir / "LqrController.fmu", tmp_path / "c.csv", env)
    assert proc.returncode != 0 and "WAVECAT_PROCESS=in forbids a worker process" in proc.stdout + proc.stderr


# -- WAVECAT_PROCESS=out in a C host and a Python host --------------------------------------------------------
@pytest.fixture(scope="module")
def extracted(fmu_dir, packed_dir, tmp_path_factory) -> dict[str, FmuUnderTest]:
    root = tmp_path_factory.mktemp("remote")
    sources = {**{n: fmu_dir / f"{n}.fmu" for n in FMUS}, PACKED[0]: packed_dir / f"{PACKED[0]}.fmu"}
    return {n: load_fmu(p, root / n) for n, p in sources.items()}


@pytest.fixture(scope="module")
def stress(tmp_path_factory) -> Path:
    return build_host(tmp_path_factory.mktemp("stress") / "fmi2_stress", source=HERE / "fmi2_stress.c")


def _spec(f: FmuUnderTest) -> str:
    return f"{f.binary},{f.guid},{f.folder}"


OUT = {"PATH": "/usr/bin:/bin", "WAVECAT_PROCESS": "out"}


DEATHS = [
    ("kill", r"ended during fmi2DoStep, killed by signal 9"),
    ("stop", r"did not answer within 1 s \(WAVECAT_WORKER_TIMEOUT\) and was stopped"),
]


@pytest.mark.parametrize("how, what", DEATHS)
def test_a_worker_that_dies_or_hangs_is_an_error_of_that_call(stress, extracted, how, what):
    """SIGKILL of the worker mid-run, or a worker that stops answering: that doStep is fmi2Error with
    a line naming the instance, the call and what happened; later calls are fmi2Error; the host
    frees the instance, the worker is gone, and the host exits cleanly."""
    proc = subprocess.run([str(stress), "worker", how, "0.01", _spec(extracted["VesselPlant"])], env=OUT,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    out = proc.stdout
    assert proc.returncode == 0 and out.rstrip().endswith("end"), out + proc.stderr
    assert [line for line in out.splitlines() if not line.startswith("LOG")][1:] == [
        "exit 0", "step 0", "step 3", "step 3", "getreal 3", "gone 1", "end"]  # fmt: skip
    assert re.search(r"LOG 3 remote: fmi2DoStep: the worker process \(pid \d+\) " + what, out), out


PY_STARTED = """
import os, signal, sys, time
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
guid, folder, name = sys.argv[1:4]
s = FMU2Slave(guid=guid, unzipDirectory=folder, modelIdentifier=name, instanceName="x")
s.instantiate(loggingOn=False)
s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
s.doStep(0.0, 0.01)
kids = [int(p) for p in os.listdir("/proc") if p.isdigit() and os.path.exists(f"/proc/{p}/stat")
        and int(open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()[1]) == os.getpid()]
"""
"""A Python host with one instance out of process, stepped once; `kids`: its worker's pid (the host's children)."""

PY_KILL = (
    PY_STARTED
    + """assert len(kids) == 1, kids  # the instance's worker
os.kill(kids[0], signal.SIGKILL)
for _ in range(2):
    try:
        s.doStep(0.01, 0.01)
        print("no error")
    except FMICallException as e:
        print("error", e.status)
s.freeInstance()
print("gone", not os.path.exists(f"/proc/{kids[0]}"))
"""
)


def test_a_killed_worker_in_a_python_host(extracted):
    """The same in fmpy: FMICallException (fmi2Error) from the steps after the worker's SIGKILL, the
    worker reaped, and a clean exit."""
    f = extracted["VesselPlant"]
    proc = subprocess.run([sys.executable, "-c", PY_KILL, f.guid, str(f.folder), f.name], capture_output=True,
                          text=True, timeout=120, env=dict(os.environ, WAVECAT_PROCESS="out"))  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    replies = [line for line in proc.stdout.splitlines() if not line.startswith("[")]  # fmpy prints the log
    assert replies == ["error 3", "error 3", "gone True"], proc.stdout + proc.stderr
    assert "x: fmi2DoStep: the worker process" in proc.stdout and "killed by signal 9" in proc.stdout


@pytest.mark.long
def test_many_instances_alive_and_cycles_without_growth(stress, extracted):
    """MANY instances alive at once, each in its worker, and CYCLES instantiate/free cycles: every
    call fmi2OK and the host's resident memory after the cycles within 4 kB per cycle of before
    (make fuzz: 100 alive, 1000 cycles; the kB per cycle in its report)."""
    proc = subprocess.run([str(stress), "many", str(MANY), str(CYCLES), "0.01", _spec(extracted["WaveSource"])],
                          env=OUT, capture_output=True, text=True, timeout=3600)  # fmt: skip
    out = proc.stdout
    assert proc.returncode == 0 and out.rstrip().endswith("end"), out[-2000:] + proc.stderr[-2000:]
    assert f"alive {MANY} 0" in out and f"cycles {CYCLES} 0" in out, out[-2000:]
    before, after = (int(x) for x in re.search(r"^rss (\d+) (\d+)$", out, re.M).groups())
    print(f"host RSS {before} -> {after} kB over {CYCLES} cycles: {(after - before) / CYCLES:.2f} kB per cycle")
    assert after - before <= 4 * CYCLES + 64, (before, after)


@pytest.mark.parametrize("kind", ["c", "python"])
def test_random_call_sequences_out_of_process(extracted, tmp_path, kind):
    """The fuzz's random call sequences with every instance in a worker: a clean status for each
    call, never a crash, the same classification as in process (tests/fuzz_harness.py)."""
    import random

    f = extracted["PontoonGasSpring"]
    host = compile_c_host(tmp_path) if kind == "c" else None
    server = Server(kind, f, host, ("WAVECAT_PROCESS=out",), {"WAVECAT_PROCESS": "out"})
    rng = random.Random(1)
    outcomes = [classify(server.run(sequence_trial(f, rng))) for _ in range(3)]
    server.close()
    assert set(outcomes) <= {"ok", "error"}, outcomes


def test_regression_references_out_of_process(fmu_dir, tmp_path):
    """The regression scenarios (FMUs alone and the closed loops, through the project's master) with
    every FMU in a worker process: the stored references (make test: the wave alone and the
    multi-rate loop; make fuzz: all)."""
    only = [] if FULL else ["--only", "WaveSource", "semi_active"]
    proc = subprocess.run([sys.executable, "-m", "wavecat.orchestrator", "regress", "check", str(REGRESSION),
                           "--fmus", str(fmu_dir), "--workers", "2", "--report", str(tmp_path), *only],
                          capture_output=True, text=True,
                          timeout=1800,
                          env=dict(os.environ, WAVECAT_PROCESS="out", TMPDIR=str(tmp_path)))  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]


TRANSPORT_ENVS = {
    "in process": {"WAVECAT_PROCESS": "in"},
    "shared memory": {"WAVECAT_PROCESS": "out"},
    "socket": {"WAVECAT_PROCESS": "out", "WAVECAT_WORKER_CHANNEL": "0"},
}


@pytest.mark.parametrize("kind", ["c", "python"])
def test_the_channel_and_the_socket_carry_the_same_bytes_as_in_process(extracted, tmp_path, kind):
    """One script of calls in process, out of process over the shared-memory channel (the default) and over the
    socket alone (WAVECAT_WORKER_CHANNEL=0): the same replies and values, line for line, and the warning names the
    way the frames went. The script has frames longer than the channel holds both ways (fmi2GetReal naming 300000
    values: 1.2 MB of references, 2.4 MB of values), which go on the socket, and a serialized state."""
    f = extracted["VesselPlant"]
    reals = [v.vr for v in f.variables if v.type == "Real" and v.causality == "output"]
    steps = "".join(f"dostep {k * 0.001:.3f} 0.001\ngetreal {' '.join(map(str, reals))}\n" for k in range(200))
    script = (f"instantiate v 1 {f.guid} {f.uri} 0\nsetup 0 0 0 0 0\nenter\nexit\n{steps}"
              f"getrealmany 300000 {','.join(map(str, reals))}\ngetstate 0\nserialize 0\ndostep 0.2 0.001\n"
              f"deserialize 1\nsetstate 1\ndostep 0.2 0.001\ngetreal {reals[0]}\nfree\n")  # fmt: skip
    host = compile_c_host(tmp_path) if kind == "c" else None
    cmd = [str(host), str(f.binary)] if host else [sys.executable, str(HERE / "fmi2_host.py"), str(f.binary)]
    base = {"PATH": "/usr/bin:/bin"} if host else dict(os.environ)
    replies, warnings = {}, {}
    for name, env in TRANSPORT_ENVS.items():
        proc = subprocess.run(cmd, input=script, capture_output=True, text=True, timeout=300, env={**base, **env})
        assert proc.returncode == 0 and proc.stdout.rstrip().endswith("end"), proc.stdout[-2000:] + proc.stderr
        lines = proc.stdout.splitlines()
        replies[name] = [ln for ln in lines if not ln.startswith("LOG ")]
        warnings[name] = [ln for ln in lines if "runs out of process" in ln]
    assert replies["shared memory"] == replies["in process"] == replies["socket"], replies
    assert sum(ln.startswith("getreal 0") for ln in replies["in process"]) == 201
    assert any(ln.startswith("values ") for ln in replies["in process"]) and "getrealmany 0" in replies["socket"]
    assert warnings["in process"] == []
    assert len(warnings["shared memory"]) == 1 and "frames in shared memory" in warnings["shared memory"][0]
    assert len(warnings["socket"]) == 1 and "frames on its socket" in warnings["socket"][0]


PY_ORPHAN = (
    PY_STARTED
    + """print("kids", *kids, flush=True)
time.sleep(120)
"""
)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended (nobody may be there to reap it)


@pytest.mark.parametrize("transport", ["channel", pytest.param("socket", marks=pytest.mark.long)])
def test_a_worker_ends_when_its_host_dies(extracted, transport):
    """The host killed (SIGKILL: nothing of it runs) while its worker waits for the next call: the worker sees its
    socket closed and ends within a second or two, over the channel (where it sleeps on a futex and looks at the
    socket between slices of 100 ms) as over the socket."""
    f = extracted["WaveSource"]
    env = dict(os.environ, WAVECAT_PROCESS="out", **({"WAVECAT_WORKER_CHANNEL": "0"} if transport == "socket" else {}))
    host = subprocess.Popen([sys.executable, "-c", PY_ORPHAN, f.guid, str(f.folder), f.name], stdout=subprocess.PIPE,
                            text=True, env=env)  # fmt: skip
    try:
        line = host.stdout.readline()
        while line and not line.startswith("kids "):  # (fmpy prints the log first)
            line = host.stdout.readline()
        assert line.startswith("kids "), line
        kids = [int(k) for k in line.split()[1:]]
        assert len(kids) == 1 and _alive(kids[0]), kids
    finally:
        host.kill()
        host.wait(timeout=30)
    deadline = time.monotonic() + 5.0
    while _alive(kids[0]) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(kids[0]), f"worker {kids[0]} outlived its host"
