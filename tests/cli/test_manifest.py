"""Every results folder says how its results were made (orchestrator/manifest.py), a run that would
overwrite another configuration's results under the same names is refused unless --force, and a
refused command creates no folder."""

import json
import os
import subprocess
import sys

import wavecat


def _wavecat(tmp_path, *args, fmu_dir=None):
    env = {**os.environ, **({"WAVECAT_FMU_DIR": str(fmu_dir)} if fmu_dir else {})}
    return subprocess.run([sys.executable, "-m", "wavecat.orchestrator.cli", *args], capture_output=True, text=True,
                          cwd=tmp_path, env=env)  # fmt: skip


def test_a_run_is_recorded_and_another_configuration_under_the_same_names_is_refused(tmp_path):
    first = _wavecat(tmp_path, "kp-sweep", "--points", "3", "--out", "r")
    assert first.returncode == 0, first.stderr
    (run,) = json.loads((tmp_path / "r" / "manifest.json").read_text())["runs"]
    assert run["command"] == "kp-sweep" and run["argv"] == ["wavecat", "kp-sweep", "--points", "3", "--out", "r"]
    assert run["settings"]["points"] == 3 and run["settings"]["kp_max"] == 64000.0
    assert run["versions"]["wavecat"] == wavecat.__version__ and {"fmpy", "numpy", "scipy", "python"} <= set(
        run["versions"]
    )
    csv = tmp_path / "r" / "figure3_kp_sweep.csv"
    before = csv.read_bytes()
    other = _wavecat(tmp_path, "kp-sweep", "--points", "5", "--out", "r")
    assert other.returncode == 2 and other.stderr.count("\n") == 1, other.stderr
    assert "points: 3 there, 5 now" in other.stderr and "--force" in other.stderr
    assert csv.read_bytes() == before  # nothing overwritten
    same = _wavecat(tmp_path, "kp-sweep", "--points", "3", "--out", "r")
    assert same.returncode == 0, same.stderr  # the same configuration again: its own results
    forced = _wavecat(tmp_path, "kp-sweep", "--points", "5", "--out", "r", "--force")
    assert forced.returncode == 0 and csv.read_bytes() != before
    (run,) = json.loads((tmp_path / "r" / "manifest.json").read_text())["runs"]
    assert run["settings"]["points"] == 5  # the entry now describes what the folder holds


def test_an_override_is_another_configuration_and_other_presets_live_side_by_side(tmp_path, fmu_dir):
    args = ["compare", "--stop-time", "2", "--transient", "0.5", "--out", "r"]
    assert _wavecat(tmp_path, *args, fmu_dir=fmu_dir).returncode == 0
    gas = _wavecat(tmp_path, *args, "--set", "pontoon.mode=gas", fmu_dir=fmu_dir)
    assert gas.returncode == 2 and "set: [] there, ['pontoon.mode=gas'] now" in gas.stderr, gas.stderr
    reported = _wavecat(tmp_path, *args, "--preset", "paper-reported", fmu_dir=fmu_dir)
    assert reported.returncode == 0, reported.stderr
    runs = json.loads((tmp_path / "r" / "manifest.json").read_text())["runs"]
    assert sorted(r["identity"]["preset"] for r in runs) == ["paper-as-printed", "paper-reported"]
    elsewhere = _wavecat(tmp_path, *args[:-1], "g", "--set", "pontoon.mode=gas", "--json", fmu_dir=fmu_dir)
    assert elsewhere.returncode == 0, elsewhere.stderr
    result = json.loads((tmp_path / "g" / "compare_paper-as-printed.json").read_text())
    assert result["overrides"] == {"pontoon": {"mode": "gas"}} == json.loads(elsewhere.stdout)["overrides"]
    assert json.loads(_wavecat(tmp_path, *args, "--json", fmu_dir=fmu_dir).stdout)["overrides"] == {}


def test_a_refused_command_creates_no_out_folder(tmp_path):
    for args in (["kp-sweep", "--points", "0"], ["compare", "--stop-time", "-1"], ["seastate", "--state", "9"]):
        proc = _wavecat(tmp_path, *args, "--out", "never/made")
        assert proc.returncode == 2, (args, proc.stderr)
    assert list(tmp_path.iterdir()) == []


def test_a_bad_value_is_reported_as_such_even_where_another_run_is_kept(tmp_path):
    """The folder's manifest is consulted after the command's own checks: a bad value gets its own line."""
    assert _wavecat(tmp_path, "kp-sweep", "--points", "3", "--out", "r").returncode == 0
    bad = _wavecat(tmp_path, "kp-sweep", "--points", "1", "--out", "r")
    assert bad.returncode == 2 and "--points 1: must be an integer in [2," in bad.stderr, bad.stderr
