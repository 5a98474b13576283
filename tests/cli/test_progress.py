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
