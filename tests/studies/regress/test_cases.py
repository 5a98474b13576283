"""`wavecat regress` on case folders made here: malformed cases, failures, JUnit XML, the report,
timeouts, workers and update. The project's own folder is tests/regression (test_project_cases.py)."""

import json
import os
import re
import shutil
from pathlib import Path

import pytest

REF = Path(__file__).resolve().parents[2] / "regression"


def case(root: Path, name: str, toml: str, opt: str = "StartTime, 0.0\nStopTime, 2.0\nStepSize, 0.01\nRelTol, 1e-6\n",
         ref: str | None = None) -> Path:  # fmt: skip
    folder = root / name
    folder.mkdir(parents=True)
    (folder / f"{name}_case.toml").write_text(toml)
    (folder / f"{name}_ref.opt").write_text(opt)
    if ref is not None:
        (folder / f"{name}_ref.csv").write_text(ref)
    return folder


WAVE = 'target = "WaveSource"\nvariables = ["w", "w_dot"]\n'


@pytest.fixture
def wave_case(tmp_path, fmu_dir, cli):
    """A WaveSource case with its reference written by update."""
    root = tmp_path / "cases"
    case(root, "wave", WAVE)
    r = cli("regress", "update", root, "--fmus", fmu_dir)
    assert r.code == 0 and "NEW       wave: new reference: 201 samples of 2 variables" in r.out, r
    return root


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_update_writes_then_check_passes_and_a_dry_run_writes_nothing(wave_case, fmu_dir, cli):
    ref = wave_case / "wave" / "wave_ref.csv"
    before = ref.read_bytes()
    r = cli("regress", "check", wave_case, "--fmus", fmu_dir)
    assert r.code == 0 and r.out.splitlines()[0].startswith("PASS wave (2 variables")
    ref.write_text(before.decode().replace("\n0.01,", "\n0.01,1", 1))  # one sample changed
    r = cli("regress", "update", wave_case, "--fmus", fmu_dir, "--dry-run")
    assert r.code == 0 and "CHANGED   wave: 1 of 2 variables change; the most w by" in r.out, r.out
    assert "check fails on w" in r.out and "dry run: nothing written" in r.out
    assert ref.read_bytes() != before  # the dry run left the edited file
    r = cli("regress", "update", wave_case, "--fmus", fmu_dir)
    assert r.code == 0 and ref.read_bytes() == before
    assert "UNCHANGED wave: unchanged (byte for byte)" in cli("regress", "update", wave_case, "--fmus", fmu_dir).out


MALFORMED = {
    "missing case file": (lambda f: (f / "wave_case.toml").unlink(), r"wave_case\.toml: missing"),
    "missing reference": (lambda f: (f / "wave_ref.csv").unlink(), r"wave_ref\.csv: missing"),
    "not TOML": (lambda f: (f / "wave_case.toml").write_text(WAVE + "rule = [\n"), r"wave_case\.toml:3: not TOML"),
    "unknown key": (lambda f: (f / "wave_case.toml").write_text(WAVE + "stoptime = 3\n"),
                    r"wave_case\.toml:3: unknown key 'stoptime'"),
    "bad .opt": (lambda f: (f / "wave_ref.opt").write_text("StartTime, 0\nStopTime, soon\n"),
                 r"wave_ref\.opt:2: StopTime 'soon' is not a finite number"),
    "unknown variable": (lambda f: (f / "wave_case.toml").write_text('target = "WaveSource"\nvariables = ["w",\n'
                                                                     '  "height"]\n'),
                         r"wave_case\.toml:3: WaveSource has no variable 'height'"),
    "non-monotone time": (lambda f: _edit_row(f, 5, lambda row: ["0.01", *row[1:]]),
                          r"wave_ref\.csv:6: time 0\.01 goes back"),
    "NaN in the reference": (lambda f: _edit_row(f, 3, lambda row: [row[0], "nan", row[2]]),
                             r"wave_ref\.csv:4: w = nan is not finite"),
    "a target that does not load": (lambda f: ((f / "broken.fmu").write_bytes(b"PK not a zip"),
                                               (f / "wave_case.toml").write_text(WAVE.replace('"WaveSource"',
                                                                                               '"broken.fmu"'))),
                                    r"wave_case\.toml:1: target 'broken\.fmu' does not load"),
    "a rule without its tolerance": (lambda f: (f / "wave_case.toml").write_text(WAVE + '[rules.w]\nkind = "funnel"\n'
                                                                                 "atolx = 0.01\n"),
                                     r"wave_case\.toml:3: a funnel needs a tolerance in value"),
    "an unknown target": (lambda f: (f / "wave_case.toml").write_text(WAVE.replace("WaveSource", "Wave")),
                          r"wave_case\.toml:1: target 'Wave' is no file beside the case"),
}  # fmt: skip


def _edit_row(folder: Path, index: int, change) -> None:
    path = folder / "wave_ref.csv"
    lines = path.read_text().splitlines()
    lines[index] = ",".join(change(lines[index].split(",")))
    path.write_text("\n".join(lines) + "\n")


def test_every_malformed_case_is_exit_2_and_one_line_naming_the_file_and_the_line(wave_case, fmu_dir, cli):
    pristine = wave_case.parent / "pristine"
    shutil.copytree(wave_case, pristine)
    for what, (spoil, said) in MALFORMED.items():
        shutil.rmtree(wave_case)
        shutil.copytree(pristine, wave_case)
        spoil(wave_case / "wave")
        r = cli("regress", "check", wave_case, "--fmus", fmu_dir)
        line = one_line(r.err)
        assert r.code == 2 and r.out == "", (what, r)
        assert re.search(said, line) and line.startswith("wavecat regress check: error: "), (what, line)
    # and for update too: a case it cannot run as written is refused before anything runs
    (wave_case / "wave" / "wave_case.toml").write_text(WAVE + "timeout = -1\n")
    r = cli("regress", "update", wave_case, "--fmus", fmu_dir)
    assert r.code == 2 and "wave_case.toml:3: timeout = -1 must be > 0" in one_line(r.err)


def test_unknown_case_name_and_empty_folder(wave_case, fmu_dir, cli, tmp_path):
    r = cli("regress", "check", wave_case, "--only", "nope", "--fmus", fmu_dir)
    assert r.code == 2 and "no case nope; the cases are wave" in one_line(r.err)
    (tmp_path / "empty").mkdir()
    assert cli("regress", "check", tmp_path / "empty").code == 2


def test_failures_exit_1_with_junit_a_report_and_plots(tmp_path, fmu_dir, cli):
    """The 1 % parameter changes of the project's cases, as a user's folder: each fails the exact rule far
    outside its band; the JUnit file reads back with a JUnit reader; the report plots each failure."""
    from junitparser import Failure, JUnitXml

    root = tmp_path / "cases"
    for name, key, value in [("VesselPlant", "ms", 13.5 * 1.01), ("PontoonGasSpring_gas", "p0", 24860.0 * 1.01),
                             ("passive", '"vessel.ms"', 13.5 * 1.01)]:  # fmt: skip
        shutil.copytree(REF / name, root / name)
        toml = root / name / f"{name}_case.toml"
        text = toml.read_text()
        toml.write_text(text + f"\n[start_values]\n{key} = {value!r}\n" if "[start_values]" not in text
                        else text.replace("[start_values]\n", f"[start_values]\n{key} = {value!r}\n"))  # fmt: skip
    junit, report = tmp_path / "out" / "junit.xml", tmp_path / "out" / "report"
    r = cli("regress", "check", root, "--fmus", fmu_dir, "--workers", 2, "--junit", junit, "--report", report, "--json")
    assert r.code == 1, r
    data = json.loads(r.out)
    assert data["failed"] == ["PontoonGasSpring_gas", "VesselPlant", "passive"] and data["passed"] == 0
    assert [ln.split(":")[0] for ln in r.err.splitlines()[:3]] == ["FAIL PontoonGasSpring_gas", "FAIL VesselPlant",
                                                                   "FAIL passive"]  # fmt: skip
    xml = JUnitXml.fromfile(str(junit))
    cases = [c for suite in xml for c in suite]
    assert len(cases) == 5 + 6 + 6 and xml.tests == 17
    failed = {(c.classname, c.name): c.result[0] for c in cases if c.result}
    assert all(isinstance(f, Failure) for f in failed.values())
    zs = failed[("VesselPlant", "zs")]
    m = re.match(r"worst \|y - y_ref\| = (\S+) at t = (\S+) s, limit (\S+) ", zs.message)
    assert m and float(m.group(1)) > 100 * float(m.group(3)) and 0 < float(m.group(2)) <= 3.0
    assert xml.failures == len(failed) >= 3
    md = (report / "report.md").read_text()
    assert "0 of 3 cases pass" in md and "fmpy" in md and "numpy" in md
    plots = sorted(p.name for p in report.glob("*.png"))
    assert "VesselPlant__zs.png" in plots and len(plots) == len(failed)
    assert json.loads((report / "report.json").read_text())["environment"]["wavecat"]


def test_a_case_that_outlives_its_timeout_is_stopped_and_fails(tmp_path, fmu_dir, cli):
    root = tmp_path / "cases"
    case(root, "long", WAVE + "timeout = 3\n", opt="StartTime, 0\nStopTime, 1e6\nStepSize, 0.01\n",
         ref='"time","w","w_dot"\n0,0,0\n1e6,0,0\n')  # fmt: skip
    case(root, "short", WAVE)
    assert cli("regress", "update", root, "--fmus", fmu_dir, "--only", "short").code == 0
    junit, scratch = tmp_path / "j.xml", tmp_path / "tmp"
    scratch.mkdir()
    r = cli("regress", "check", root, "--fmus", fmu_dir, "--workers", 2, "--junit", junit,
            env={**os.environ, "TMPDIR": str(scratch)})  # fmt: skip
    assert r.code == 1
    assert "FAIL long: timed out: stopped after its timeout of 3 s" in r.out and "PASS short" in r.out
    assert 'type="run"' in junit.read_text() and "timed out" in junit.read_text()
    assert not list(scratch.iterdir())  # the killed worker's FMU extraction went with the runner's folder


def test_a_system_file_and_an_ssp_archive_beside_the_case_are_targets(tmp_path, fmu_dir, systems_dir, cli):
    """The passive loop as the user's own .ssd (sources by absolute path) and as a self-contained .ssp
    (wavecat export): both reproduce the project's passive reference, as the shipped system does."""
    root = tmp_path / "cases"
    for name, target in (("as_ssd", "passive.ssd"), ("as_ssp", "passive.ssp")):
        folder = root / name
        shutil.copytree(REF / "passive", folder)
        for p in folder.iterdir():
            p.rename(p.with_name(p.name.replace("passive", name)))
        toml = folder / f"{name}_case.toml"
        toml.write_text(toml.read_text().replace('target = "passive"', f'target = "{target}"'))
    shutil.copy(systems_dir / "passive.ssd", root / "as_ssd" / "passive.ssd")
    assert cli("export", systems_dir / "passive.ssd", "-o", root / "as_ssp" / "passive.ssp").code == 0
    r = cli("regress", "check", root, "--workers", 2)
    assert r.code == 0 and "PASS as_ssd" in r.out and "PASS as_ssp" in r.out, r.out + r.err
