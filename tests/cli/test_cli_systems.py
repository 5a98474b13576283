"""The commands on one system and on the FMUs: `wavecat export`, `wavecat pack`, `wavecat fmus`, `--version`, `-v`."""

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
