"""The commands on one system and on the FMUs: `wavecat export`, `wavecat pack`, `wavecat fmus`, `--version`, `-v`."""

import json
import os
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from wavecat.orchestrator.cosim import read_system, schema_problems, simulate_system
from wavecat.orchestrator.cosim.ssp import NS


def test_cli_export_of_a_shipped_name_and_its_errors(cli, tmp_path, fmu_dir):
    target = tmp_path / "out" / "sa.ssp"
    r = cli("export", "semi_active", "-o", target, cwd=tmp_path)
    assert r.code == 0 and "SSP 1.0 schema: valid" in r.out, r.err
    assert schema_problems(target) == [] and read_system(target).name == "semi_active"
    bad = [(["nowhere.ssd"], "does not exist"), (["semi_active", "-o", "x.zip"], "--output x.zip: must be a file name"),
           (["semi-active"], "not a shipped system (did you mean semi_active or "),
           (["qqq"], "(the shipped ones: passive, semi_active, ")]  # fmt: skip
    for argv, needle in bad:
        r = cli("export", *argv, cwd=tmp_path)
        assert r.code == 2 and needle in r.err and r.err.count("\n") == 1, r.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing else written


def test_the_omsimulator_flavour(cli, systems_dir, tmp_path):
    """`wavecat export --for omsimulator`: SSP 1.0 still; the system carries OMSimulator's own
    annotation (a fixed-step master at the base step) and no component carries annotations (its
    reader refuses them); read back, every component steps at the base step, and the run equals the
    shipped single-rate system's bit for bit."""
    target = tmp_path / "om.ssp"
    r = cli("export", "semi_active", "--for", "omsimulator", "-o", target, cwd=tmp_path)
    assert r.code == 0 and "runs single-rate, every component at the base step 0.001 s" in r.out, r.out + r.err
    assert schema_problems(target) == []
    with zipfile.ZipFile(target) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    oms = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"
    master = root.find(f"ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/{oms}Annotations/"
                       f"{oms}SimulationInformation/{oms}FixedStepMaster", NS)  # fmt: skip
    assert master is not None and float(master.get("stepSize")) == 0.001
    assert all(c.find("ssd:Annotations", NS) is None
               for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS))  # fmt: skip
    system = read_system(target)
    assert {c.step for c in system.components.values()} == {system.base_step}
    single = simulate_system(read_system(systems_dir / "semi_active_single_rate.ssd"), stop_time=2.0)
    mine = simulate_system(system, stop_time=2.0)
    assert mine.error is None and single.error is None
    assert all(np.array_equal(mine.data[k], single.data[k]) for k in single.data.dtype.names), "not bit for bit"


def test_the_omsimulator_flavour_binds_no_string_and_keeps_the_comfort_systems_sea(cli, systems_dir, tmp_path):
    """OMSimulator 3.0 passes no String parameter: its archive binds none, says which it leaves out, and the comfort
    system's spectral sea stays chosen by WaveSource's Integer wave_model_number (read back, the archive without the
    String runs the same sea bit for bit); a String with no Integer twin (the LQG's feedback) is a warning."""
    target = tmp_path / "comfort.ssp"
    r = cli("export", str(systems_dir / "semi_active_comfort.ssd"), "--for", "omsimulator", "-o", target, cwd=tmp_path)
    assert r.code == 0, r.err
    assert (
        "not written, for OMSimulator 3.0 passes no String parameter: wave.wave_model = 'spectral' (its "
        "wave_model_number is bound)" in r.out
    ), r.out
    with zipfile.ZipFile(target) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    assert root.find(".//ssv:String", {**NS, "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}) \
        is None  # fmt: skip
    system = read_system(target)
    assert "wave_model" not in system.components["wave"].parameters
    assert system.components["wave"].parameters["wave_model_number"] == 2
    loose = read_system(systems_dir / "semi_active_comfort.ssd")
    a = simulate_system(system, stop_time=1.0, schedule="zero-delay")
    b = simulate_system(loose, stop_time=1.0)
    assert a.error is None and np.array_equal(a.data["wave.w"], b.data["wave.w"])
    warned = cli("export", str(systems_dir / "semi_active_output.ssd"), "--for", "omsimulator", "-o",
                 tmp_path / "lqg.ssp", cwd=tmp_path)  # fmt: skip
    assert warned.code == 0 and "warning: OMSimulator 3.0 passes no String parameter" in warned.out
    assert "controller.feedback = 'output'" in warned.out, warned.out


@pytest.mark.parametrize(
    "args, says",
    [
        (["semi_active", "-o", "{tmp}/X.zip"], "--output {tmp}/X.zip: must be a file name ending in .fmu"),
        (["semi_active", "-o", "{tmp}/X.fmu", "--name", "1bad"], "--name 1bad: must be a C identifier"),
        (["semi_active", "-o", "{tmp}/X.fmu", "--schedule", "gauss"], "--schedule gauss: must be one of zero-delay"),
        (["{tmp}/missing.ssd", "-o", "{tmp}/X.fmu"], "does not exist"),
    ],
)
def test_pack_command_rejects_bad_input_in_one_line(cli, tmp_path, args, says):
    r = cli("pack", *(a.format(tmp=tmp_path) for a in args))
    assert r.code == 2 and says.format(tmp=tmp_path) in r.err and len(r.err.strip().splitlines()) == 1, r.err
    assert not list(tmp_path.iterdir())


def test_pack_command_packs_an_ssp_archive_with_its_schedule(cli, systems_dir, tmp_path):
    from fmpy.validation import validate_fmu

    from wavecat.orchestrator.cosim import export_ssp

    archive = export_ssp(systems_dir / "passive.ssd", tmp_path / "in" / "passive.ssp")  # the .ssd form: make fmus
    target = tmp_path / "out" / "Loop.fmu"
    target.parent.mkdir()
    r = cli("pack", archive, "-o", target, "--schedule", "jacobi", process=True)  # (it builds: a clean interpreter)
    assert r.code == 0 and "wrote" in r.out, r.err
    md = read_model_description(str(target))
    assert md.coSimulation.modelIdentifier == "Loop" and validate_fmu(str(target)) == []
    assert {v.name: v.start for v in md.modelVariables}["schedule"] == "jacobi"
    assert [p.name for p in target.parent.iterdir()] == ["Loop.fmu"]  # nothing else written
    ours = simulate_fmu(str(target), stop_time=0.5, output_interval=0.01)
    ref = simulate_system(read_system(systems_dir / "passive.ssd"), stop_time=0.5, output_interval=0.01,
                          schedule="jacobi").data  # fmt: skip
    assert np.abs(ours["vessel.zs"] - ref["vessel.zs"]).max() <= 1e-12


def test_cli_fmus_version_and_verbose_after_the_subcommand(cli, fmu_dir, tmp_path):
    env = {**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir)}
    where = cli("fmus", env=env, cwd=tmp_path)
    assert where.code == 0 and Path(where.out.strip()) == fmu_dir, where.err
    import wavecat

    version = cli("--version")
    assert version.code == 0 and version.out.startswith(f"wavecat {wavecat.__version__} (Python ")
    sim = ["simulate", "semi_active", "--stop-time", "0.01", "--out", "o"]
    quiet, loud = cli(*sim, cwd=tmp_path, env=env), cli(*sim, "-vv", cwd=tmp_path, env=env)
    assert quiet.code == loud.code == 0, loud.err
    assert "controller: K =" not in quiet.err and "controller: K =" in loud.err  # -vv after it: FMU logging
    empty = tmp_path / "empty"
    empty.mkdir()
    missing = cli("fmus", cwd=tmp_path, env={**env, "WAVECAT_FMU_DIR": str(empty)})
    assert missing.code == 1 and missing.err.count("\n") == 1 and "has no WaveSource.fmu" in missing.err


def _damaged(fmu_dir: Path, folder: Path, how: str) -> Path:
    """The shipped systems over copies of the FMUs, VesselPlant's binary damaged `how`: cut inside its loadable
    segments (a truncated download), or marked as built for AArch64."""
    import struct

    from wavecat.orchestrator.studies.shipped_systems import write_systems

    fmus = folder / "fmus"
    fmus.mkdir(parents=True)
    for f in fmu_dir.glob("*.fmu"):
        if f.name != "VesselPlant.fmu":
            (fmus / f.name).symlink_to(f)
    member = "binaries/linux64/VesselPlant.so"
    with zipfile.ZipFile(fmu_dir / "VesselPlant.fmu") as src, zipfile.ZipFile(fmus / "VesselPlant.fmu", "w") as z:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == member:
                data = data[:20000] if how == "truncated" else data[:18] + struct.pack("<H", 183) + data[20:]
            z.writestr(info, data)
    write_systems(folder / "systems", fmu_prefix=str(fmus))
    return folder / "systems"


@pytest.mark.parametrize("how, says", [("truncated", "is truncated: its loadable segment"),
                                       ("foreign", "is built for AArch64, not this machine's x86-64")])  # fmt: skip
def test_a_damaged_fmu_binary_is_exit_2_and_one_line_before_anything_loads_it(cli, fmu_dir, tmp_path, how, says):
    """A truncated binary would kill the process with SIGBUS when the loader maps it (shown here in a child), a
    foreign one fail to load: simulate, pack and regress refuse both first, naming the FMU and what is wrong."""
    import subprocess
    import sys

    systems = _damaged(fmu_dir, tmp_path, how)
    if how == "truncated":  # what the check prevents: the loader's SIGBUS (or its refusal), not a message of ours
        lib = tmp_path / "cut.so"
        with zipfile.ZipFile(tmp_path / "fmus" / "VesselPlant.fmu") as z:
            lib.write_bytes(z.read("binaries/linux64/VesselPlant.so"))
        child = subprocess.run([sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(lib)!r})"],
                               capture_output=True, text=True, timeout=60)  # fmt: skip
        assert child.returncode != 0
    cases, fmus = Path(__file__).resolve().parents[1] / "regression", str(tmp_path / "fmus")
    for argv in (["simulate", str(systems / "passive.ssd"), "--stop-time", "0.01", "--out", str(tmp_path / "o")],
                 ["pack", str(systems / "passive.ssd"), "-o", str(tmp_path / "P.fmu")],
                 ["regress", "check", str(cases), "--only", "VesselPlant", "--fmus", fmus]):  # fmt: skip
        r = cli(*argv, cwd=tmp_path)
        assert r.code == 2 and r.err.count("\n") == 1, r.err
        assert "VesselPlant.fmu" in r.err and says in r.err, r.err
    assert not (tmp_path / "P.fmu").exists()


def _inputs(tmp_path: Path, source: Path) -> dict[str, list[str]]:
    """Every kind of file a command reads, each `source` (a device without end, or a gigabyte)."""
    case = tmp_path / "cases" / "X"
    case.mkdir(parents=True)
    (case / "X_case.toml").symlink_to(source)
    resume = tmp_path / "run"
    resume.mkdir()
    for name in ("config.json", "checkpoint.json"):
        (resume / name).symlink_to(source)
    (tmp_path / "big.ssd").symlink_to(source)
    return {
        "system": ["simulate", str(tmp_path / "big.ssd"), "--out", str(tmp_path / "o")],
        "measured curve": ["pontoon", "compare", "--measured", str(source), "--out", str(tmp_path / "o")],
        "regression case": ["regress", "check", str(tmp_path / "cases")],
        "readme": [
            "seastate",
            "--readme",
            str(source),
            "--stop-time",
            "1",
            "--transient",
            "0",
            "--out",
            str(tmp_path / "o"),
        ],
        "checkpoint": ["optimize", "--resume", str(resume), "--out", str(tmp_path / "o2")],
    }


@pytest.mark.parametrize("what", ["system", "measured curve", "regression case", "readme", "checkpoint"])
@pytest.mark.parametrize("source", ["/dev/zero", "a gigabyte"])
def test_an_endless_or_huge_input_file_is_exit_2_within_seconds(cli, tmp_path, what, source):
    import time

    if source == "a gigabyte":
        big = tmp_path / "gigabyte"
        with open(big, "wb") as f:  # sparse: a gigabyte in size, nothing on the disk
            f.truncate(1 << 30)
        path = big
    else:
        path = Path(source)
    argv = _inputs(tmp_path, path)[what]
    started = time.monotonic()
    r = cli(*argv, cwd=tmp_path)
    assert r.code == 2 and r.err.count("\n") == 1, (what, r.err)
    assert time.monotonic() - started < 30.0
    # past its bound (MiB named); a device as a run's or a case's file is not such a file at all, and said so
    assert "MiB" in r.err or "holds no run to resume" in r.err or "no cases" in r.err, r.err


def test_wavecat_systems_lists_every_shipped_file_with_what_it_holds(cli):
    from wavecat.orchestrator.fmubuild import SYSTEMS_DIR

    r = cli("systems", "--json")
    assert r.code == 0, r.err
    rows = {row["name"]: row for row in json.loads(r.out)["systems"]}
    assert set(rows) == {p.stem for p in SYSTEMS_DIR.glob("*.ssd")}
    assert rows["passive"]["controller"] == "passive" and rows["whole_semi_active_strut_output_comfort"] == {
        "name": "whole_semi_active_strut_output_comfort", "vessel": "whole",
        "controller": "LQR on the sensors (LQG) every 10 ms, force in the strut", "sea": "sea state 4",
        "comfort": True}  # fmt: skip
    table = cli("systems")
    assert table.code == 0 and "| semi_active | quarter | LQR every 10 ms, force in the pontoon | eq (3) | no |" in (
        table.out)  # fmt: skip
