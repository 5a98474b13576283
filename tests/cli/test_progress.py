"""Long phases show progress (orchestrator/progress.py): a bar per co-simulation on stderr, off when
stderr is no terminal unless --progress, and off with --quiet."""

import io
import os
import subprocess
import sys

from wavecat.orchestrator.cosim import RUN_PROGRESS, Simulation
from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.orchestrator.progress import run_progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_every_run_in_the_context_reports_its_steps(systems_dir):
    calls = []
    token = RUN_PROGRESS.set(lambda name, done, total: calls.append((name, done, total)))
    try:
        with Simulation(read_system(systems_dir / "passive.ssd")) as sim:
            sim.run(stop_time=5.0)  # 5000 base steps of 1 ms: chunks of 2000
    finally:
        RUN_PROGRESS.reset(token)
    assert calls == [("passive", 2000, 5000), ("passive", 4000, 5000), ("passive", 5000, 5000)]


def test_a_bar_on_a_terminal_and_none_elsewhere(systems_dir):
    tty, log = _Tty(), io.StringIO()
    for stream in (tty, log):
        with run_progress(None, file=stream), Simulation(read_system(systems_dir / "passive.ssd")) as sim:
            sim.run(stop_time=5.0)
    assert "co-simulating passive" in tty.getvalue() and "/5.00k [" in tty.getvalue()  # the total: 5000 steps
    assert log.getvalue() == ""  # not a terminal: no bar
    assert RUN_PROGRESS.get() is None  # the context is undone


def test_cli_progress_forced_on_and_quiet(fmu_dir, tmp_path):
    env = {**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir)}
    base = [sys.executable, "-m", "wavecat.orchestrator.cli", "simulate", "passive", "--stop-time", "3"]
    runs = {k: subprocess.run([*base, "--out", k, *flags], capture_output=True, text=True, cwd=tmp_path, env=env)
            for k, flags in {"plain": [], "forced": ["--progress"], "quiet": ["--progress", "-q"]}.items()}  # fmt: skip
    assert all(r.returncode == 0 for r in runs.values()), [r.stderr for r in runs.values()]
    assert "co-simulating passive" in runs["forced"].stderr
    assert "co-simulating" not in runs["plain"].stderr and "co-simulating" not in runs["quiet"].stderr


def test_into_a_log_a_long_run_gets_a_plain_line_every_period_and_a_short_one_none():
    """Not a terminal (a log, CI): a line per `every` seconds of a run and one at its end; a run shorter than the
    period says nothing (a GA's candidates stay silent)."""
    from wavecat.orchestrator.progress import RunBars

    now = [0.0]
    log = io.StringIO()
    bars = RunBars(None, file=log, every=30.0, clock=lambda: now[0])
    for done, t in ((2000, 0.0), (4000, 31.0), (6000, 45.0), (8000, 62.0), (10000, 70.0)):
        now[0] = t
        bars("seastate", done, 10000)
    lines = log.getvalue().splitlines()
    assert lines == ["co-simulating seastate: 40 % (4000/10000 steps, 31 s, about 46 s left)",
                     "co-simulating seastate: 80 % (8000/10000 steps, 62 s, about 16 s left)",
                     "co-simulated seastate: 10000 steps in 70 s"]  # fmt: skip
    short = io.StringIO()
    bars = RunBars(None, file=short, every=30.0, clock=lambda: now[0])
    for done in (2000, 4000):
        now[0] += 1.0
        bars("candidate", done, 4000)
    assert short.getvalue() == ""
    off = io.StringIO()
    RunBars(False, file=off, every=0.0)("quiet", 10, 10)  # --quiet: nothing at all
    assert off.getvalue() == ""


def test_the_command_line_writes_progress_lines_into_a_log(fmu_dir, tmp_path):
    env = {**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir), "WAVECAT_PROGRESS_EVERY": "0"}
    base = [sys.executable, "-m", "wavecat.orchestrator.cli", "simulate", "passive", "--stop-time", "5"]
    plain = subprocess.run([*base, "--out", "a"], capture_output=True, text=True, cwd=tmp_path, env=env)
    quiet = subprocess.run([*base, "--out", "b", "-q"], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert plain.returncode == 0 and quiet.returncode == 0, plain.stderr + quiet.stderr
    assert "co-simulating passive: 40 % (2000/5000 steps" in plain.stderr
    assert "co-simulated passive: 5000 steps in" in plain.stderr and "\r" not in plain.stderr
    assert "co-simulat" not in quiet.stderr
