"""The project's own regression, tests/regression: a folder of cases like any user's, checked with
``wavecat regress check`` (as ``make regression``); and the funnel and statistic rules on the
project's systems: another step size, another seed."""

import json
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest

from wavecat.orchestrator.studies.regress import read_cases

REF = Path(__file__).resolve().parents[2] / "regression"


@pytest.mark.long
def test_the_project_cases_pass_and_their_junit_reads_back(fmu_dir, cli, tmp_path):
    from junitparser import JUnitXml

    junit = tmp_path / "junit.xml"
    r = cli("regress", "check", REF, "--fmus", fmu_dir, "--workers", 2, "--junit", junit)
    cases = read_cases(REF, fmus=fmu_dir)
    assert r.code == 0, r.out + r.err
    assert [ln.split(" (")[0] for ln in r.out.splitlines()[:-2]] == [f"PASS {c.name}" for c in cases]
    n = sum(len(c.variables) for c in cases)
    assert f"regress: {len(cases)} cases, {n} variables: all pass" in r.out
    xml = JUnitXml.fromfile(str(junit))
    assert xml.tests == n and xml.failures == 0 and xml.errors == 0
    assert not list(tmp_path.glob("*.png"))


def test_the_project_cases_follow_the_cross_check_layout_and_cover_every_fmu(fmu_dir):
    from wavecat.orchestrator.fmubuild.registry import FMUS

    cases = read_cases(REF, fmus=fmu_dir)
    for c in cases:
        assert c.reference.stat().st_size <= 1_000_000, c.name
        assert [ln.split(",")[0] for ln in c.opt.read_text().splitlines()] == ["StartTime", "StopTime", "StepSize",
                                                                               "RelTol"]  # fmt: skip
        assert 1 <= len(c.variables) <= 10 and c.rel_tol == 1e-6
        assert all(r.kind == "exact" for r in c.rules.values())
    assert {c.target.text for c in cases if c.target.kind == "fmu"} == set(FMUS)
    assert {c.target.text for c in cases if c.target.kind == "system"} >= {"passive", "semi_active"}


def test_an_update_of_the_project_cases_would_write_the_same_bytes(fmu_dir, cli):
    """The references stay bit for bit: a dry run finds those it can rebuild to the byte unchanged, and
    every other within the exact rule (last-digit rounding of another numerical stack); it writes nothing."""
    before = {p: p.read_bytes() for p in REF.rglob("*_ref.csv")}
    r = cli("regress", "update", REF, "--fmus", fmu_dir, "--only", "WaveSource", "PontoonGasSpring", "passive",
            "--dry-run")  # fmt: skip
    assert r.code == 0, r.err
    lines = r.out.splitlines()
    assert lines[0].startswith("UNCHANGED PontoonGasSpring: unchanged (byte for byte)")
    assert lines[1].startswith("UNCHANGED WaveSource: unchanged (byte for byte)")
    assert lines[2].startswith(("UNCHANGED passive", "CHANGED   passive")) and "check fails" not in r.out
    assert {p: p.read_bytes() for p in REF.rglob("*_ref.csv")} == before


def _loop_case(root: Path, steps: dict[str, float], extra: str = "") -> Path:
    """The LQR loop for 5 s on a 0.25 ms base step, the wave at its own 1 ms (its white noise is drawn per
    step: another wave step is another sea), the cabin acceleration and travel compared in a funnel."""
    folder = root / "loop"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "loop_ref.opt").write_text("StartTime, 0.0\nStopTime, 5.0\nStepSize, 0.01\nRelTol, 1e-6\n")
    rows = "\n".join(f"{c} = {s!r}" for c, s in steps.items())
    (folder / "loop_case.toml").write_text(
        f'target = "semi_active"\nvariables = ["vessel.zs_ddot", "vessel.travel"]\nbase_step = 0.00025\n{extra}\n'
        f'[steps]\n{rows}\n\n[rule]\nkind = "funnel"\natolx = 0.002\nrtoly = 0.002\n'
    )  # fmt: skip
    return folder


@pytest.mark.long
def test_a_funnel_passes_another_step_size_and_fails_a_one_percent_parameter_change(fmu_dir, cli, tmp_path):
    """Reference: pontoon and vessel at 0.25 ms. At 0.5 ms the exact rule fails and the funnel (2 ms, 0.2 %
    of the range) passes; a 1 % heavier cabin at 0.25 ms fails both."""
    root = tmp_path / "cases"
    fine = {"pontoon": 0.00025, "vessel": 0.00025}
    _loop_case(root, fine)
    assert cli("regress", "update", root, "--fmus", fmu_dir).code == 0
    toml = root / "loop" / "loop_case.toml"

    def check(steps, extra="", exact=False):
        _loop_case(root, steps, extra)
        if exact:
            toml.write_text(toml.read_text().split("[rule]")[0] + '[rule]\nkind = "exact"\n')
        r = cli("regress", "check", root, "--fmus", fmu_dir, "--json")
        return r.code, json.loads(r.out)["results"][0]["variables"]

    coarse = {"pontoon": 0.0005, "vessel": 0.0005}
    heavier = '\n[start_values]\n"vessel.ms" = 13.635\n'
    assert check(coarse)[0] == 0
    code, variables = check(coarse, exact=True)
    assert code == 1 and not any(v["ok"] for v in variables.values())
    for exact in (False, True):
        code, variables = check(fine, heavier, exact=exact)
        assert code == 1 and not any(v["ok"] for v in variables.values()), (exact, variables)


@pytest.mark.long
def test_a_stochastic_case_passes_the_statistic_rule_across_seeds_where_the_exact_rule_fails(fmu_dir, cli, tmp_path):
    """The wave of a spectral sea, 300 s: seed 2 is the reference; seeds 3 and 4 are other records of the same sea,
    nothing alike sample by sample, the same RMS and mean within 5 % of its RMS."""
    root = tmp_path / "cases"
    shutil.copytree(REF / "WaveSource_spectral", root / "sea")
    for p in (root / "sea").iterdir():
        p.rename(p.with_name(p.name.replace("WaveSource_spectral", "sea")))
    (root / "sea" / "sea_ref.opt").write_text("StartTime, 0.0\nStopTime, 300.0\nStepSize, 0.05\nRelTol, 1e-6\n")
    toml = root / "sea" / "sea_case.toml"
    doc = tomllib.loads(toml.read_text())
    assert doc["start_values"]["seed"] == 2
    base = toml.read_text()
    toml.write_text(base + '\n[rules.w]\nkind = "statistic"\nstatistics = ["rms", "mean"]\nrel_tol = 0.05\n'
                    '\n[rules.w_dot]\nkind = "statistic"\nstatistics = ["rms"]\nrel_tol = 0.05\n'
                    '\n[rules.w_ddot]\nkind = "statistic"\nstatistics = ["rms"]\nrel_tol = 0.05\n')  # fmt: skip
    stat = toml.read_text()
    assert cli("regress", "update", root, "--fmus", fmu_dir).code == 0
    for seed in (3, 4):
        toml.write_text(stat.replace("seed = 2", f"seed = {seed}"))
        r = cli("regress", "check", root, "--fmus", fmu_dir)
        assert r.code == 0, (seed, r.out)
        toml.write_text(base.replace("seed = 2", f"seed = {seed}"))
        r = cli("regress", "check", root, "--fmus", fmu_dir, "--json")
        assert r.code == 1 and not any(v["ok"] for v in json.loads(r.out)["results"][0]["variables"].values())
    # the rule is not blind: a sea 10 % higher fails it (w scaled by hand in the reference)
    toml.write_text(stat)
    ref = root / "sea" / "sea_ref.csv"
    data = np.genfromtxt(ref, delimiter=",", names=True)
    lines = ref.read_text().splitlines()
    ref.write_text("\n".join([lines[0]] + [f"{t!r},{1.1 * w!r},{wd!r},{wdd!r}" for t, w, wd, wdd in data.tolist()])
                   + "\n")  # fmt: skip
    r = cli("regress", "check", root, "--fmus", fmu_dir)
    assert r.code == 1 and "FAIL sea: w: rms" in r.out


@pytest.mark.parametrize("name", ["passive"])
def test_a_users_own_fmu_replaces_a_component_of_a_shipped_system(fmu_dir, cli, tmp_path, name):
    """--fmus DIR with a PontoonGasSpring.fmu of the user's: the shipped loop runs it. Here it is the same
    FMU in another folder; the run must name that file (its copy is what the worker loads)."""
    from wavecat.orchestrator.fmubuild import read_installed

    mine = tmp_path / "mine"
    mine.mkdir()
    shutil.copy(fmu_dir / "PontoonGasSpring.fmu", mine)
    case = read_cases(REF, only=[name], fmus=mine)[0]
    system = read_installed(case.target.path, fmus=case.fmus)
    assert system.components["pontoon"].source == (mine / "PontoonGasSpring.fmu").resolve()
    assert system.components["vessel"].source != (mine / "VesselPlant.fmu").resolve()
    shutil.copytree(REF / name, tmp_path / "cases" / name)
    assert cli("regress", "check", tmp_path / "cases", "--fmus", mine).code == 0
