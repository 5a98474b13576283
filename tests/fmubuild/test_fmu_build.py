"""FMU packaging: modelDescription completion, validators, binaries, bundled resources."""

import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest
from fmpy.validation import validate_fmu

from wavecat.fmus.wavecat_fmu_support import Var  # by its package name (issue 33): the test needs no sys.path
from wavecat.orchestrator.fmubuild.fmu_build import FMUS, UNITS, complete_model_description
from wavecat.params import Interval

FMU_NAMES = tuple(FMUS)  # the registry's names (fmu_build.FMUS: name -> slave script)

RAW = """<?xml version="1.0" encoding="utf-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <LogCategories><Category name="logAll"/></LogCategories>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed">
      <Real start="2"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="x" valueReference="3" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3"/><Unknown index="4"/></Outputs></ModelStructure>
</fmiModelDescription>"""

TABLE = (
    Var("k", "parameter", unit="N/m", description="gain", start=2.0, valid=Interval(0.0)),
    Var("u", "input", unit="m", description="in", start=0.0),
    Var("y", "output", unit="N", description="k u", depends_on=("u",)),
    Var("x", "output", unit="m", description="state"),
)


def test_complete_model_description_adds_what_pythonfmu_omits():
    root = ET.fromstring(complete_model_description(RAW, TABLE, "demo"))
    assert root.get("description") == "demo"
    children = [c.tag for c in root]
    assert children.index("UnitDefinitions") == children.index("CoSimulation") + 1
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.iter("Unit")}
    assert units == {"N/m": {"kg": "1", "s": "-2"}, "m": {"m": "1"}, "N": {"kg": "1", "m": "1", "s": "-2"}}
    sv = {s.get("name"): s for s in root.iter("ScalarVariable")}
    assert sv["k"].find("Real").attrib == {"start": "2", "unit": "N/m", "min": "0"}
    assert all(s.get("description") for s in sv.values())
    outputs = {u.get("index"): u.get("dependencies") for u in root.find("ModelStructure/Outputs")}
    assert outputs == {"3": "2", "4": ""}  # y feeds through from u; x depends on the state only
    initial = {u.get("index"): u.get("dependencies") for u in root.find("ModelStructure/InitialUnknowns")}
    assert initial == {"3": "1 2", "4": "1"}  # plus the parameter k


def test_complete_model_description_rejects_mismatch_and_unknown_units():
    with pytest.raises(ValueError, match="does not match"):
        complete_model_description(RAW, TABLE[:3])
    bad = (*TABLE[:3], Var("x", "output", unit="furlong/fortnight"))
    with pytest.raises(ValueError, match="furlong"):
        complete_model_description(RAW, bad)


def test_unit_table_is_dimensionally_consistent():
    # N = kg m / s2 and the derived units follow from it
    assert UNITS["N/m"] == {"kg": 1, "s": -2} and UNITS["N.s/m"] == {"kg": 1, "s": -1}
    assert UNITS["1/N2"] == {"kg": -2, "m": -2, "s": 4}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_validate_reports_nothing(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmutool_check_is_clean(fmu_dir, name):
    exe = __import__("pathlib").Path(sys.executable).with_name("fmutool")
    proc = subprocess.run([str(exe), "-input", str(fmu_dir / f"{name}.fmu"), "-check"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "No semantic error" in proc.stdout + proc.stderr


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_description_is_complete(fmus, name):
    md = fmus[name].md
    cs = md.coSimulation
    assert cs.modelIdentifier == name == md.modelName
    assert not cs.needsExecutionTool
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert md.defaultExperiment is not None and md.defaultExperiment.stepSize
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit, v.name
    assert {u.variable.name for u in md.initialUnknowns} == {o.variable.name for o in md.outputs}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_zip_layout(fmu_dir, name):
    names = set(zipfile.ZipFile(fmu_dir / f"{name}.fmu").namelist())
    assert f"binaries/linux64/{name}.so" in names and "binaries/linux64/wavecat_fmi2_python.so" in names
    assert "binaries/linux64/libpythonfmu-export.so" not in names  # pythonfmu's Linux binary is replaced
    assert "resources/wavecat_runtime.txt" in names
    assert f"resources/{FMUS[name]}" in names and "resources/wavecat_fmu_support.py" in names
    assert "resources/wavecat/plant.py" in names and "resources/requirements.txt" in names
    assert not any("__pycache__" in n for n in names)
    reqs = zipfile.ZipFile(fmu_dir / f"{name}.fmu").read("resources/requirements.txt").decode().split()
    assert {r.split(">")[0] for r in reqs} == {"numpy", "scipy", "control"}


def _undefined_symbols(data: bytes, tmp_path) -> set[str]:
    lib = tmp_path / "lib.so"
    lib.write_bytes(data)
    out = subprocess.run(["nm", "-D", "--undefined-only", str(lib)], capture_output=True, text=True, check=True)
    return {line.split()[-1].split("@")[0] for line in out.stdout.splitlines() if line.strip()}


def test_loader_is_the_fmu_binary_and_needs_no_python(fmu_dir, tmp_path):
    with zipfile.ZipFile(fmu_dir / "VesselPlant.fmu") as z:
        loader = z.read("binaries/linux64/VesselPlant.so")
        bridge = z.read("binaries/linux64/wavecat_fmi2_python.so")
        md = z.read("modelDescription.xml").decode()
        facts = dict(line.split("=", 1) for line in z.read("resources/wavecat_runtime.txt").decode().splitlines())
    assert not {s for s in _undefined_symbols(loader, tmp_path) if s.startswith(("Py", "_Py"))}  # any host loads it
    assert {"PyGILState_Ensure", "Py_InitializeFromConfig"} <= _undefined_symbols(bridge, tmp_path)
    assert (
        f'guid="{facts["guid"]}"' in md and facts["module"] == "wavecat_fmu_vessel" and facts["class"] == "VesselPlant"
    )
    assert facts["python_version"] == f"{sys.version_info.major}.{sys.version_info.minor}"
    assert facts["requires"] == "numpy,scipy,control"  # what any suitable runtime must hold (wavecat_search.c)
    assert Path(facts["python_home"], "lib", facts["python_library"]).is_file()


def test_direct_feedthrough_declarations(fmus):
    def deps(name):
        md = fmus[name].md
        return {o.variable.name: sorted(d.name for d in (o.dependencies or [])) for o in md.outputs}

    assert deps("PontoonGasSpring") == {
        # the velocities: the floating pontoon's radiation and entry; w_ddot: its diffraction force
        "F": ["U_cmd", "w", "w_ddot", "w_dot", "zu", "zu_dot"],
        "U_act": ["U_cmd", "w", "zu"],
        "stiffness": ["w", "zu"],
        "compression": ["w", "zu"],
        "added_mass": ["w", "zu"],
        "contact": ["U_cmd", "w", "w_ddot", "w_dot", "zu", "zu_dot"],
        "pressure": ["U_cmd", "w", "zu"],
        "valve_position": [],
    }
    every_input = sorted(["zs_dot", "zu_dot", "zs", "zu", "w", "acc", "travel", "deflection"])  # state or output
    assert deps("LqrController") == {n: every_input for n in ("U_cmd", "est_zs_dot", "est_zu_dot", "est_zs", "est_zu",
                                                              "est_w")}  # fmt: skip
    assert deps("CraftSensors") == {"acc": ["acc_true"], "travel": ["travel_true"], "deflection": ["w", "zu"]}
    assert all(d == [] for d in deps("VesselPlant").values())  # no algebraic loop through the plant
    assert all(d == [] for d in deps("WaveSource").values())


def test_the_makefile_reads_its_fmu_lists_from_the_registry(repo):
    from wavecat.orchestrator.fmubuild.registry import FMUS, PACKED

    out = subprocess.run(["make", "-s", "--no-print-directory", "list-fmus"], cwd=repo, capture_output=True,
                         text=True, check=True).stdout.split()  # fmt: skip
    assert out == [*FMUS, *PACKED]


def test_every_slave_script_imports_by_its_package_name_and_names_its_slave():
    """wavecat.fmus.* import as a package (an installed wavecat, a user's own tests of a slave), each the slave class
    the registry builds, and nothing of them is loaded as a top-level module then (that form is the FMU's alone)."""
    code = "\n".join([
        "import importlib, pkgutil, sys",
        "import wavecat.fmus as f",
        "from wavecat.orchestrator.fmubuild.registry import FMUS",
        "for m in pkgutil.iter_modules(f.__path__):",
        "    importlib.import_module('wavecat.fmus.' + m.name)",
        "for name, row in FMUS.items():",
        "    assert isinstance(getattr(sys.modules['wavecat.fmus.' + row.script[:-3]], name), type), name",
        "print(sorted(m for m in sys.modules if m.startswith('wavecat_fmu')))",
    ])  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
