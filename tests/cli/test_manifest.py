"""Every results folder says how its results were made (orchestrator/manifest.py), a run that would
overwrite another configuration's results under the same names is refused unless --force, and a
refused command creates no folder."""

import json
import os

import pytest

import wavecat


def _env(fmu_dir=None) -> dict:
    return {**os.environ, **({"WAVECAT_FMU_DIR": str(fmu_dir)} if fmu_dir else {})}


def test_a_run_is_recorded_and_another_configuration_under_the_same_names_is_refused(cli, tmp_path):
    first = cli("kp-sweep", "--points", "3", "--out", "r", cwd=tmp_path, env=_env())
    assert first.code == 0, first.err
    (run,) = json.loads((tmp_path / "r" / "manifest.json").read_text())["runs"]
    assert run["command"] == "kp-sweep" and run["argv"] == ["wavecat", "kp-sweep", "--points", "3", "--out", "r"]
    assert run["settings"]["points"] == 3 and run["settings"]["kp_max"] == 64000.0
    assert run["versions"]["wavecat"] == wavecat.__version__ and {"fmpy", "numpy", "scipy", "python",
                                                                    "control"} <= set(run["versions"])  # fmt: skip
    assert run["blas"] and all(
        b["internal_api"] in ("openblas", "mkl", "blis") and b["architecture"] and b["num_threads"] >= 1
        for b in run["blas"]
    )  # the kernels the GA's path follows
    import hashlib
    import subprocess

    from wavecat.orchestrator.fmubuild import fmu_dir

    head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=wavecat.__file__.rsplit(
        "/", 3)[0]).stdout.strip()  # fmt: skip
    assert run["commit"] == head and isinstance(run["changed"], bool)  # this checkout's commit
    shipped = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in fmu_dir().glob("*.fmu")}
    assert run["fmus"] == shipped and "VesselPlant.fmu" in shipped  # the installation's FMUs, by their bytes
    csv = tmp_path / "r" / "figure3_kp_sweep.csv"
    before = csv.read_bytes()
    other = cli("kp-sweep", "--points", "5", "--out", "r", cwd=tmp_path, env=_env())
    assert other.code == 2 and other.err.count("\n") == 1, other.err
    assert "points: 3 there, 5 now" in other.err and "--force" in other.err
    assert csv.read_bytes() == before  # nothing overwritten
    same = cli("kp-sweep", "--points", "3", "--out", "r", cwd=tmp_path, env=_env())
    assert same.code == 0, same.err  # the same configuration again: its own results
    forced = cli("kp-sweep", "--points", "5", "--out", "r", "--force", cwd=tmp_path, env=_env())
    assert forced.code == 0 and csv.read_bytes() != before
    (run,) = json.loads((tmp_path / "r" / "manifest.json").read_text())["runs"]
    assert run["settings"]["points"] == 5  # the entry now describes what the folder holds


@pytest.mark.long
def test_an_override_is_another_configuration_and_other_presets_live_side_by_side(cli, tmp_path, fmu_dir):
    args = ["compare", "--stop-time", "2", "--transient", "0.5", "--out", "r"]
    assert cli(*args, cwd=tmp_path, env=_env(fmu_dir)).code == 0
    gas = cli(*args, "--set", "pontoon.mode=gas", cwd=tmp_path, env=_env(fmu_dir))
    assert gas.code == 2 and "set: [] there, ['pontoon.mode=gas'] now" in gas.err, gas.err
    reported = cli(*args, "--preset", "paper-reported", cwd=tmp_path, env=_env(fmu_dir))
    assert reported.code == 0, reported.err
    runs = json.loads((tmp_path / "r" / "manifest.json").read_text())["runs"]
    assert sorted(r["identity"]["preset"] for r in runs) == ["paper-as-printed", "paper-reported"]
    elsewhere = cli(*args[:-1], "g", "--set", "pontoon.mode=gas", "--json", cwd=tmp_path, env=_env(fmu_dir))
    assert elsewhere.code == 0, elsewhere.err
    result = json.loads((tmp_path / "g" / "compare_paper-as-printed.json").read_text())
    assert result["overrides"] == {"pontoon": {"mode": "gas"}} == json.loads(elsewhere.out)["overrides"]
    assert json.loads(cli(*args, "--json", cwd=tmp_path, env=_env(fmu_dir)).out)["overrides"] == {}


def test_a_refused_command_creates_no_out_folder(cli, tmp_path):
    for args in (["kp-sweep", "--points", "0"], ["compare", "--stop-time", "-1"], ["seastate", "--state", "9"]):
        proc = cli(*args, "--out", "never/made", cwd=tmp_path, env=_env())
        assert proc.code == 2, (args, proc.err)
    assert list(tmp_path.iterdir()) == []


def test_a_bad_value_is_reported_as_such_even_where_another_run_is_kept(cli, tmp_path):
    """The folder's manifest is consulted after the command's own checks: a bad value gets its own line."""
    assert cli("kp-sweep", "--points", "3", "--out", "r", cwd=tmp_path, env=_env()).code == 0
    bad = cli("kp-sweep", "--points", "1", "--out", "r", cwd=tmp_path, env=_env())
    assert bad.code == 2 and "--points 1: must be an integer in [2," in bad.err, bad.err
