"""`wavecat optimize` on the command line: a killed or interrupted run resumes to the uninterrupted result,
bad options, the analytic run's JSON and files."""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from fmu_util import all_gone

CLI_RUN = ["--population", "8", "--elite", "1", "--generations", "3", "--space", "log10", "--stop-time", "20",
           "--transient", "1", "--no-figures", "--seed", "2"]  # fmt: skip


def _wait_for_generation(proc, ck, g, limit=120.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit:
        if ck.is_file():
            try:
                if json.loads(ck.read_text())["state"]["generation"] >= g:
                    return
            except (ValueError, KeyError):
                pass  # being replaced
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.01)
    raise AssertionError("no checkpoint")


@pytest.mark.parametrize("how", ["kill", pytest.param("ctrl-c", marks=pytest.mark.long)])
def test_cli_killed_or_interrupted_run_resumes_to_the_uninterrupted_result(cli, systems_dir, tmp_path, how):
    args = [*CLI_RUN, "--systems", str(systems_dir)]
    full = cli("optimize", *args, "--out", tmp_path / "full", "--json", process=True)
    assert full.code == 0, full.err
    out = tmp_path / "run"
    killed_tmp = tmp_path / "tmp"  # a SIGKILLed process cannot remove its FMU extractions: keep them in here
    killed_tmp.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "wavecat.orchestrator", "optimize", *args, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(killed_tmp)})  # fmt: skip
    _wait_for_generation(proc, out / "checkpoint.json", 1)
    assert proc.poll() is None  # still running: the run is really cut short
    proc.send_signal(signal.SIGKILL if how == "kill" else signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if how == "kill":
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 130, err
        assert f"--resume {out}" in err
    gen = json.loads((out / "checkpoint.json").read_text())["state"]["generation"]
    assert 1 <= gen < 3
    resumed = cli("optimize", "--resume", out, "--json", "--no-figures", process=True)
    assert resumed.code == 0, resumed.err
    a, b = json.loads(full.out), json.loads(resumed.out)
    assert a["best"] == b["best"] and a["fitness"] == b["fitness"] and a["evaluations"] == b["evaluations"] == 8 + 3 * 7
    assert set(a) == {"best", "fitness", "reduction_pct", "evaluations", "seconds", "files", "notes"}
    assert a["notes"] == []  # no plant value set without its design value (system_commands.design_notes)
    assert b["files"]["folder"] == str(out) and b["files"]["checkpoint"] == str(out / "checkpoint.json")
    assert set(a["reduction_pct"]) == {"acc", "travel", "pontoon"} and set(a["best"]) == {"e1", "e2", "e3"}


@pytest.mark.parametrize(
    "args, text",
    [
        (["--population", "1"], "--population 1: must be in [2, 100000]"),
        (["--population", "10", "--elite", "10"], "--elite 10: must be in [0, population_size - 1 = 9]"),
        (["--bounds", "10", "1"], "--bounds 10 1: must be 0 <= LO < HI"),
        (["--workers", "0"], "--workers 0: must be an integer in [1, 256]"),
        (["--space", "log"], "--space log: must be one of linear, log10"),
        (["--stop-time", "1", "--transient", "2"], "--transient 2: must be in [0, stop_time = 1.0 s)"),
        (
            ["--base-step", "0.004", "--controller-step", "0.01"],
            "--controller-step 0.01: must be a positive integer multiple of",
        ),
        (["--seed", "-2"], "--seed -2: must be an integer in [0, 2147483647]"),
        (["--scheduler", "nowhere"], "--scheduler nowhere: must be tcp://HOST:PORT"),
        (["--stop-after", "-1"], "--stop-after -1: must be an integer in [0, 1000000000]"),
        (["--constraints", "tight"], "--constraints tight: must be one of eq21, craft"),
        (["--constraints", "craft"], "--constraints craft: must be eq21 with the preset 'paper-as-printed'"),
        (["--objective", "wrms"], "--objective wrms: must be eq19 with the analytic fitness without a sea state"),
    ],
)
def test_cli_bad_options_exit_2_with_one_line(cli, tmp_path, args, text):
    r = cli("optimize", *args, "--fitness", "analytic", "--out", tmp_path / "x", "--no-progress")
    assert r.code == 2, r.err
    assert r.err.count("\n") == 1 and text in r.err, r.err


def test_cli_resume_of_nothing_exits_2(cli, tmp_path):
    r = cli("optimize", "--resume", tmp_path / "nothing")
    assert r.code == 2 and "holds no run to resume" in r.err


def test_cli_analytic_run_json_and_files(cli, tmp_path):
    r = cli("optimize", "--fitness", "analytic", "--generations", "3", "--out", tmp_path, "--json", "--no-figures")
    assert r.code == 0, r.err
    s = json.loads(r.out)
    assert s["evaluations"] == 100 + 3 * 90 and math.isfinite(s["fitness"])
    for name in ("optimize.json", "optimize.md", "figure15.png", "generations.csv", "evaluations.csv", "config.json"):
        assert (tmp_path / name).is_file(), name
    # feasible_fraction counts the whole population, as mean_feasible does: both agree in every generation
    rows = list(csv.DictReader((tmp_path / "generations.csv").open()))
    assert len(rows) == 4
    for row in rows:
        fraction, mean = float(row["feasible_fraction"]), float(row["mean_feasible"] or "nan")
        assert 0.0 <= fraction <= 1.0 and (fraction > 0) == math.isfinite(mean), row
    # an analytic run is seconds of work: the same command again replaces it, with the same result
    again = cli("optimize", "--fitness", "analytic", "--generations", "3", "--out", tmp_path, "--json", "--no-figures")
    assert again.code == 0, again.err
    assert json.loads(again.out) == {**s, "seconds": json.loads(again.out)["seconds"]}
    assert len(list(csv.DictReader((tmp_path / "generations.csv").open()))) == 4
    # the folder says how it was made, as every results folder does (issue 35): one entry, the same command's
    (run,) = json.loads((tmp_path / "manifest.json").read_text())["runs"]
    assert run["command"] == "optimize" and run["settings"]["fitness"] == "analytic" and run["fmus"]
    assert {"numpy", "scipy"} <= set(run["versions"]) and run["commit"]


def test_workers_end_when_their_parent_is_killed(systems_dir, tmp_path):
    """Item 18: SIGKILL of the GA parent; its workers must not keep running (and holding its stdout)."""
    out = tmp_path / "run"
    args = [*CLI_RUN, "--generations", "20", "--systems", str(systems_dir), "--workers", "2", "--out", str(out)]
    killed_tmp = tmp_path / "tmp"  # a SIGKILLed process cannot remove its FMU extractions: keep them in here
    killed_tmp.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "wavecat.orchestrator", "optimize", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(killed_tmp)})  # fmt: skip
    _wait_for_generation(proc, out / "checkpoint.json", 1)
    children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
    assert children, "the run should have worker processes"
    proc.send_signal(signal.SIGKILL)
    started = time.monotonic()
    proc.communicate(timeout=30)  # returns only when no process holds the pipes any more
    assert time.monotonic() - started < 30
    assert all_gone(children, within=10), "workers outlived their parent"


def test_cli_analytic_tuning_of_the_craft_in_its_sea_within_its_limits(cli, tmp_path):
    """One command tunes the strut's LQR of the 12 m craft for comfort at the seat in sea state 4, within its
    force budget and stroke; its best candidate, evaluated again by the library, is what the run reports."""
    from wavecat.craft import WAMV_12M
    from wavecat.design import craft_limits, gaussian_on_stops
    from wavecat.presets import PRESETS
    from wavecat.tuning import AnalyticFitness

    r = cli("optimize", "--fitness", "analytic", "--preset", "wamv-12m", "--sea-state", "4", "--objective", "wrms",
            "--constraints", "craft", "--force-at", "strut", "--space", "log10", "--generations", "4", "--out",
            tmp_path, "--json", "--no-figures")  # fmt: skip
    assert r.code == 0, r.err
    best = json.loads(r.out)
    e = (best["best"]["e1"], best["best"]["e2"], best["best"]["e3"])
    lim = craft_limits(WAMV_12M)
    again = AnalyticFitness(PRESETS["wamv-12m"], "strut", sea=WAMV_12M.design_sea(), objective="wrms", limits=lim)
    ev = again.evaluate(e)
    assert ev.fitness.feasible and best["fitness"] == pytest.approx(ev.value, rel=1e-12)
    report = json.loads((tmp_path / "optimize.json").read_text())
    c = report["constraints"]
    assert c["kind"] == "craft" and c["force_rms"] <= c["force_rms_limit"] == pytest.approx(lim.force_rms)
    assert c["on_stops"] == pytest.approx(gaussian_on_stops(ev.rms.travel, lim.stroke)) and c["on_stops"] <= 0.01
    assert "the force budget RMS U <=" in (tmp_path / "optimize.md").read_text()


def test_a_resumed_run_keeps_the_figures_its_first_command_chose(cli, systems_dir, tmp_path):
    """`--no-figures` (or `--report-stop-time`) is the run's: stored in config.json, a resume keeps it."""
    out = tmp_path / "run"
    args = ["--population", "8", "--elite", "1", "--generations", "1", "--space", "log10", "--seed", "2",
            "--stop-time", "2", "--transient", "0.5", "--systems", str(systems_dir), "--no-figures",
            "--report-stop-time", "7", "--out", str(out)]  # fmt: skip
    first = cli("optimize", *args, "--stop-after", "0", "--no-progress")
    assert first.code == 130 and "--resume" in first.err, first.err
    config = json.loads((out / "config.json").read_text())["config"]
    assert (config["figures"], config["report_stop_time"]) == ("none", 7.0)
    resumed = cli("optimize", "--resume", out, "--json", "--no-progress")  # no --no-figures here
    assert resumed.code == 0, resumed.err
    assert not (out / "figure16.png").exists() and (out / "figure15.png").is_file()


def test_sigterm_stops_the_run_keeps_its_checkpoint_and_leaves_nothing_behind(systems_dir, tmp_path):
    """SIGTERM (a `kill`, a CI job's timeout) is a second Ctrl-C, not a death: exit 143 with the resume line, the
    checkpoint of a finished generation kept, no worker left and no FMU extraction left in the run's own TMPDIR
    (the command's and its workers': Python's default on SIGTERM would have left the command's there)."""
    out, tmp = tmp_path / "run", tmp_path / "tmp"
    tmp.mkdir()
    args = [*CLI_RUN, "--generations", "20", "--systems", str(systems_dir), "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "wavecat.orchestrator", "optimize", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(tmp)})  # fmt: skip
    _wait_for_generation(proc, out / "checkpoint.json", 0)
    children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
    assert children and any(tmp.iterdir()), "the run should have workers and extractions"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == f"wavecat optimize: terminated; the checkpoint is kept: wavecat optimize " \
                                           f"--resume {out}"  # fmt: skip
    assert "Traceback" not in err
    assert 0 <= json.loads((out / "checkpoint.json").read_text())["state"]["generation"] < 20
    assert all_gone(children, within=10), "workers outlived the run"
    assert sorted(p.name for p in tmp.iterdir()) == []
