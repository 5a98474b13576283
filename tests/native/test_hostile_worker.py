"""Out of process, the host does not trust its worker (fmus/native/remote/wavecat_remote.c): a worker that answers
wrongly, floods, stalls at start-up or dies is refused at once, within the stated bounds, never with fmi2OK and values
left unwritten; and an argument the bridge refuses in process is refused on the host's side, the instance going on.

The misbehaving worker is the FMU's own behind a relay (tests/native/hostile_worker.py), in a C host (no Python in
the process, env -i) and in a Python host, both forced out of process (WAVECAT_PROCESS=out), over both ways a frame
crosses: the socket, and the shared-memory channel (fmus/native/remote/wavecat_channel.h) where the relay, as any
worker, can write into the host's memory file at any time and try to shrink it.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from fuzz_harness import FmuUnderTest, compile_c_host, load_fmu

# A hostile worker out of process: make test-hosts (CI runs it after make test).
pytestmark = pytest.mark.hosts

HERE = Path(__file__).resolve().parent
HOSTS = ("c", "python")
TRANSPORTS = {"socket": {}, "channel": {"WAVECAT_HOSTILE_CHANNEL": "1"}}


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    return compile_c_host(tmp_path_factory.mktemp("hostile_worker_host"))


@pytest.fixture(scope="module")
def wave(fmu_dir, tmp_path_factory) -> FmuUnderTest:
    """WaveSource extracted once, its worker replaced by the relay (the real one beside it)."""
    fmu = load_fmu(fmu_dir / "WaveSource.fmu", tmp_path_factory.mktemp("hostile_worker") / "WaveSource")
    folder = fmu.folder / "binaries" / "linux64"
    (folder / "wavecat_worker").rename(folder / "wavecat_worker.real")
    (folder / "wavecat_worker.real").chmod(0o755)
    relay = folder / "wavecat_worker"
    relay.write_text(f"#!{sys.executable}\n" + (HERE / "hostile_worker.py").read_text())
    relay.chmod(relay.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return fmu


def _run(host: str, c_host: Path, fmu: FmuUnderTest, script: str, env: dict[str, str]) -> tuple[str, float]:
    if host == "c":
        cmd, base = [str(c_host), str(fmu.binary)], {"PATH": "/usr/bin:/bin"}
    else:
        cmd, base = [sys.executable, str(HERE / "fmi2_host.py"), str(fmu.binary)], dict(os.environ)
    started = time.monotonic()
    proc = subprocess.run(cmd, input=textwrap.dedent(script), capture_output=True, text=True, timeout=120,
                          env={**base, "WAVECAT_PROCESS": "out", **env})  # fmt: skip
    assert proc.returncode == 0 and proc.stdout.rstrip().endswith("end"), proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout, time.monotonic() - started


def _begin(fmu: FmuUnderTest) -> str:
    return f"""
        instantiate w 1 {fmu.guid} {fmu.uri} 0
        setup 0 0 0 0 0
        enter
        exit
        """


def _vr(fmu: FmuUnderTest, name: str) -> int:
    return next(v.vr for v in fmu.variables if v.name == name)


# the channel is the default way; the socket's cases (as before the channel) run with the long ones (make test-long)
@pytest.mark.parametrize("transport", ["channel", pytest.param("socket", marks=pytest.mark.long)])
@pytest.mark.parametrize("host", HOSTS)
@pytest.mark.parametrize(
    ("mode", "call", "says"),
    [
        ("empty:10", "getreal", "a reply shorter than its call's results"),
        ("extra:24", "dostep", "a reply longer than its call's results"),
        ("flood:24", "dostep", "a reply of 1048576 messages (at most 1000)"),
        ("huge:24", "dostep", "a reply longer than a reply can be"),
        ("die:24", "dostep", "ended during fmi2DoStep"),
    ],
)
def test_a_reply_that_does_not_answer_its_call_is_fmi2error_and_the_instance_is_done(
    wave, c_host, host, transport, mode, call, says, tmp_path
):
    """The misbehaving reply's call is fmi2Error (3) with a message naming it, within seconds (not the 600 s call
    bound); fmi2GetReal never says fmi2OK with its values unwritten; every later call is fmi2Error, and freeing it
    is clean; in the channel as on the socket."""
    w = _vr(wave, "w")
    first = "getreal" if call == "getreal" else "dostep"
    script = _begin(wave) + (f"getreal {w}\n" if call == "getreal" else "dostep 0 0.01\n") + f"getreal {w}\nfree\n"
    report = tmp_path / "relay.txt"
    env = {"WAVECAT_HOSTILE": mode, "WAVECAT_HOSTILE_REPORT": str(report), **TRANSPORTS[transport]}
    out, seconds = _run(host, c_host, wave, script, env)
    assert (
        ("channel mapped" in report.read_text()) == (transport == "channel")
        if report.exists()
        else transport == "socket"
    )
    replies = [ln for ln in out.splitlines() if not ln.startswith("LOG ")]
    assert any(ln.startswith(f"{first} 3") for ln in replies), out
    assert not any(ln.startswith("getreal 0") for ln in replies), out  # never fmi2OK after it
    assert replies[-3:-1] == ["getreal 3", "free done"] or replies[-2] == "free done", out
    assert says in out and "only fmi2FreeInstance is useful now" in out, out
    assert seconds < 30, seconds


@pytest.mark.parametrize("host", HOSTS)
@pytest.mark.parametrize(("mode", "bound", "says"), [
    ("hello-garbage", None, "its first frame is longer than a hello can be"),
    ("hello-silent", "3", "no hello within the start-up bound (WAVECAT_WORKER_START_TIMEOUT)"),
    ("claim", None, "its hello says it mapped a channel it was not given"),
])  # fmt: skip
def test_a_worker_that_does_not_start_is_refused_within_the_start_up_bound(wave, c_host, host, mode, bound, says):
    """Garbage or silence instead of the worker's first frame, or a hello that claims a channel the host never gave:
    fmi2Instantiate gives NULL and says why, at once for garbage and a false claim, at the start-up bound (here 3 s;
    60 s by default) for silence, not the 600 s of a call."""
    env = {"WAVECAT_HOSTILE": mode, **({"WAVECAT_WORKER_START_TIMEOUT": bound} if bound else {})}
    if mode == "claim":
        env["WAVECAT_WORKER_CHANNEL"] = "0"  # the host makes no channel
    out, seconds = _run(host, c_host, wave, f"instantiate w 1 {wave.guid} {wave.uri} 0\n", env)
    assert "instantiate null" in out and says in out, out
    assert seconds < (10 if bound is None else 15), seconds


@pytest.mark.parametrize("host", HOSTS)
def test_a_state_of_the_wrong_size_is_refused_on_the_hosts_side_and_the_instance_goes_on(wave, c_host, host):
    """fmi2DeSerializeFMUstate with SIZE_MAX or 2**32 for a buffer of a real state: fmi2Error with the in-process
    message, refused before anything is sent (the worker lives), and the instance steps on; the same in process."""
    script = (
        _begin(wave)
        + """
        dostep 0 0.01
        getstate 0
        serialize 0
        deserializesize 1 18446744073709551615
        deserializesize 1 4294967296
        dostep 0.01 0.01
        deserialize 1
        setstate 1
        dostep 0.01 0.01
        free
        """
    )
    out, _ = _run(host, c_host, wave, script, {})
    inside, _ = _run(host, c_host, wave, script, {"WAVECAT_PROCESS": "in"})
    for text in (out, inside):
        replies = [ln for ln in text.splitlines() if not ln.startswith("LOG ")]
        assert replies.count("deserializesize 3") == 2 and replies.count("dostep 0") == 3, text
        assert "deserialize 0" in replies and "setstate 0" in replies, text

    def refusals(text):
        return [ln.split("fmi2DeSerializeFMUstate: ", 1)[1] for ln in text.splitlines()
                if ln.startswith("LOG 3") and "fmi2DeSerializeFMUstate" in ln]  # fmt: skip

    assert refusals(out) == refusals(inside) and len(refusals(out)) == 2, (out, inside)
    assert "runs out of process" in out and "runs out of process" not in inside


@pytest.mark.parametrize("host", HOSTS)
def test_a_count_of_values_past_the_bound_is_refused_alike_in_and_out_of_process(wave, c_host, host):
    """fmi2GetReal naming 2**24 + 1 values (the host's array holds them: a real, huge call) is fmi2Error with one
    message, the same in process and out (where it is refused before it is sent), and the instance goes on."""
    n = (1 << 24) + 1
    script = _begin(wave) + f"getrealmany {n}\ndostep 0 0.01\nfree\n"
    out, _ = _run(host, c_host, wave, script, {})
    inside, _ = _run(host, c_host, wave, script, {"WAVECAT_PROCESS": "in"})
    for text in (out, inside):
        replies = [ln for ln in text.splitlines() if not ln.startswith("LOG ")]
        assert "getrealmany 3" in replies and "dostep 0" in replies, text
    said = [[ln for ln in t.splitlines() if ln.startswith("LOG 3") and "16777217 values" in ln] for t in (out, inside)]
    assert said[0] and said[0] == said[1], said


def _steps(fmu: FmuUnderTest, n: int) -> str:
    w = _vr(fmu, "w")
    return _begin(fmu) + "".join(f"dostep {k * 0.01:.2f} 0.01\ngetreal {w}\n" for k in range(n)) + "free\n"


@pytest.mark.parametrize("host", HOSTS)
def test_a_worker_that_scribbles_on_the_channel_never_crashes_or_hangs_the_host(wave, c_host, host, tmp_path):
    """The relay overwrites the reply area and the reply's length with random bytes for a second after every
    fmi2GetReal reply: the host copied each frame before it checked it, so every call is fmi2OK or a clean
    fmi2Error (a malformed reply), the host never faults, and the run ends."""
    report = tmp_path / "relay.txt"
    env = {"WAVECAT_HOSTILE": "scribble:10", "WAVECAT_HOSTILE_REPORT": str(report), **TRANSPORTS["channel"]}
    out, seconds = _run(host, c_host, wave, _steps(wave, 3), env)
    assert "channel mapped" in report.read_text()
    replies = [ln for ln in out.splitlines() if not ln.startswith("LOG ")]
    calls = [ln for ln in replies if ln.startswith(("dostep", "getreal"))]
    assert len(calls) == 6 and all(ln.split()[1] in ("0", "3") for ln in calls), out
    assert "free done" in replies and seconds < 60, (out, seconds)


@pytest.mark.parametrize("host", HOSTS)
def test_the_channel_is_sealed_a_worker_cannot_shrink_it_under_the_host(wave, c_host, host, tmp_path):
    """The relay truncates the channel's memory file to nothing before its hello, then relays faithfully: the file
    is sealed (its size cannot change), so the host, which writes every request into it, goes on, with the values
    of a faithful worker over the socket (a host that mapped a shrunk file would die of SIGBUS)."""
    report = tmp_path / "relay.txt"
    env = {"WAVECAT_HOSTILE": "shrink", "WAVECAT_HOSTILE_REPORT": str(report), **TRANSPORTS["channel"]}
    out, _ = _run(host, c_host, wave, _steps(wave, 3), env)
    assert report.read_text().splitlines() == [
        "channel mapped, capacity 1048576",
        "shrink refused: Operation not permitted",
    ]
    plain, _ = _run(host, c_host, wave, _steps(wave, 3), {"WAVECAT_WORKER_CHANNEL": "0"})

    def values(text):
        return [ln for ln in text.splitlines() if ln.startswith(("dostep", "getreal"))]

    assert values(out) == values(plain) and len(values(out)) == 6, (out, plain)
    assert all(ln.split()[1] == "0" for ln in values(out)), out
