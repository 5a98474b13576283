"""Build the wavecat FMUs: pythonfmu, then a complete modelDescription.xml, then the status shim.

``make fmus`` runs ``python -m wavecat.orchestrator.fmu_build --out build/fmus``. For each FMU:

1. Stage the slave script (fmus/), the shared support module, the `wavecat` package and a
   requirements.txt, and build with ``pythonfmu`` (``needsExecutionTool="false"``,
   ``canGetAndSetFMUstate`` and ``canSerializeFMUstate`` true, variable communication steps).
2. Complete modelDescription.xml from the slave's variable table (`complete_model_description`).
   pythonfmu writes no units, no ranges and a ModelStructure without InitialUnknowns or
   dependencies.
3. Install the native shim (fmus/native/wavecat_fmi2_shim.c) as binaries/linux64/<id>.so, with
   pythonfmu's binary beside it as libpythonfmu-export.so. That gives fmi2Error for rejected
   values. The win64 binary is pythonfmu's own: there, a rejected value gives fmi2Discard at
   doStep and fmi2OK with a logged error at initialization.

The FMUs run in any Python 3.11 that has the packages of resources/requirements.txt. pythonfmu
and wavecat are bundled.
"""

from __future__ import annotations

import argparse
import importlib.util
import shutil
import subprocess
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

__all__ = [
    "FMUS",
    "UNITS",
    "complete_model_description",
    "build_shim",
    "build_fmu",
    "rewrite_fmu",
    "build_all",
    "datasheets_markdown",
    "main",
]

REPO = Path(__file__).resolve().parents[1]
FMU_SOURCES = REPO / "fmus"
SHIM_SOURCE = FMU_SOURCES / "native" / "wavecat_fmi2_shim.c"
SUPPORT = "wavecat_fmu_support.py"

FMUS = {
    "WaveSource": "wavecat_fmu_wave_source.py",
    "PontoonGasSpring": "wavecat_fmu_pontoon.py",
    "VesselPlant": "wavecat_fmu_vessel.py",
    "LqrController": "wavecat_fmu_lqr.py",
}
"""modelIdentifier -> slave script in fmus/."""

UNITS = {
    "kg": {"kg": 1},
    "m": {"m": 1},
    "s": {"s": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1},
    "K": {"K": 1},
    "1": {},
    "N.s/m": {"kg": 1, "s": -1},
    "Hz": {"s": -1},
    "1/m2": {"m": -2},
    "s4/m2": {"m": -2, "s": 4},
    "1/N2": {"kg": -2, "m": -2, "s": 4},
}
"""Unit -> exponents of the SI base units (FMI UnitDefinitions/BaseUnit)."""

# used by the orchestrator only, never by the bundled library
_EXCLUDED_REQUIREMENTS = ("matplotlib", "tqdm", "threadpoolctl")


def complete_model_description(xml_text: str, variables: Sequence, description: str | None = None) -> str:
    """Add what pythonfmu leaves out of modelDescription.xml, from the FMU's variable table.

    Parameters
    ----------
    xml_text : str
        modelDescription.xml as written by pythonfmu.
    variables : sequence of wavecat_fmu_support.Var
        The FMU's table: name, causality, unit, valid range, description, direct feedthrough.
    description : str, optional
        Model description (root attribute).

    Returns
    -------
    str
        The completed XML: UnitDefinitions and a unit on every Real that has one; a description
        on every variable; min/max from the valid ranges; a ModelStructure whose Outputs list
        their direct-feedthrough inputs as ``dependencies`` and whose InitialUnknowns hold every
        output, depending on those inputs and on the parameters.

    Raises
    ------
    ValueError
        If the table and the XML do not name the same variables, or a unit is not in `UNITS`.
    """
    root = ET.fromstring(xml_text)
    if description:
        root.set("description", description)
    mv = root.find("ModelVariables")
    scalars = list(mv.findall("ScalarVariable"))
    by_name = {v.name: v for v in variables}
    xml_names = [sv.get("name") for sv in scalars]
    if sorted(xml_names) != sorted(by_name):
        raise ValueError(f"variable table {sorted(by_name)} does not match modelDescription {sorted(xml_names)}")
    index = {name: i + 1 for i, name in enumerate(xml_names)}

    used_units: list[str] = []
    for sv in scalars:
        var = by_name[sv.get("name")]
        if var.description:
            sv.set("description", var.description)
        typed = sv[0]
        if var.type == "Real" and var.unit:
            if var.unit not in UNITS:
                raise ValueError(f"unit {var.unit!r} of {var.name} is not in UNITS")
            typed.set("unit", var.unit)
            if var.unit not in used_units:
                used_units.append(var.unit)
        if var.type in ("Real", "Integer"):
            fmt = (lambda x: f"{x:.17g}") if var.type == "Real" else (lambda x: str(int(x)))
            if var.min is not None:
                typed.set("min", fmt(var.min))
            if var.max is not None:
                typed.set("max", fmt(var.max))

    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if used_units:
        units = ET.Element("UnitDefinitions")
        for u in used_units:
            ET.SubElement(ET.SubElement(units, "Unit", name=u), "BaseUnit", {k: str(e) for k, e in UNITS[u].items()})
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, units)

    for old in root.findall("ModelStructure"):
        root.remove(old)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]
    params = [v.name for v in variables if v.causality == "parameter"]
    if outputs:
        node = ET.SubElement(structure, "Outputs")
        for v in sorted(outputs, key=lambda v: index[v.name]):
            ET.SubElement(node, "Unknown", index=str(index[v.name]), dependencies=_deps(index, v.depends_on))
        node = ET.SubElement(structure, "InitialUnknowns")
        for v in sorted(outputs, key=lambda v: index[v.name]):
            ET.SubElement(
                node, "Unknown", index=str(index[v.name]), dependencies=_deps(index, (*v.depends_on, *params))
            )
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _deps(index: dict[str, int], names: Iterable[str]) -> str:
    return " ".join(str(i) for i in sorted({index[n] for n in names}))


def build_shim(out_dir: Path) -> Path:
    """Compile the native status shim (gcc); return the shared library's path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / "wavecat_fmi2_shim.so"
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise RuntimeError("building the FMU status shim needs a C compiler (gcc or cc) on PATH")
    cmd = [cc, "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-fvisibility=hidden",
           "-Wl,-z,nodelete", "-o", str(target), str(SHIM_SOURCE), "-ldl"]  # fmt: skip
    subprocess.run(cmd, check=True)
    return target


def _requirements() -> str:
    deps = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    keep = [d for d in deps if not d.startswith(_EXCLUDED_REQUIREMENTS + ("fmpy", "pythonfmu"))]
    return "\n".join(keep) + "\n"


def _load_slave_class(script: Path, name: str):
    spec = importlib.util.spec_from_file_location(script.stem, script)
    module = importlib.util.module_from_spec(spec)
    sys.modules[script.stem] = module
    spec.loader.exec_module(module)
    return getattr(module, name)


def build_fmu(name: str, out_dir: Path, shim: Path | None) -> Path:
    """Build one FMU (see the module docstring); return the path of ``<out_dir>/<name>.fmu``."""
    from pythonfmu.builder import FmuBuilder

    script_name = FMUS[name]
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"wavecat_{name}_") as tmp:
        stage = Path(tmp)
        script = stage / script_name
        shutil.copy2(FMU_SOURCES / script_name, script)
        shutil.copy2(FMU_SOURCES / SUPPORT, stage / SUPPORT)
        shutil.copytree(REPO / "pysrc" / "wavecat", stage / "wavecat", ignore=shutil.ignore_patterns("__pycache__"))
        (stage / "requirements.txt").write_text(_requirements())
        if str(stage) not in sys.path:
            sys.path.insert(0, str(stage))
        slave = _load_slave_class(script, name)
        raw = FmuBuilder.build_FMU(
            script,
            dest=stage / "out",
            project_files=[stage / SUPPORT, stage / "wavecat", stage / "requirements.txt"],
            needsExecutionTool="false",
            canGetAndSetFMUstate="true",
            canSerializeFMUstate="true",
            canHandleVariableCommunicationStepSize="true",
        )
        sys.path.remove(str(stage))

        def md_fix(xml: str) -> str:
            return complete_model_description(xml, slave.VARIABLES, getattr(slave, "description", None))

        target = rewrite_fmu(raw, out_dir / f"{name}.fmu", name, shim, md_fix)
    return target


def rewrite_fmu(raw: Path, target: Path, name: str, shim: Path | None, md_fix=None) -> Path:
    """Copy the FMU `raw` to `target`: modelDescription through `md_fix`, the status shim installed
    as binaries/linux64/<name>.so with pythonfmu's binary beside it, no __pycache__ entries."""
    linux_bin = f"binaries/linux64/{name}.so"
    tmp_target = target.with_name(f".{target.name}.tmp")
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(tmp_target, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml" and md_fix is not None:
                dst.writestr(item, md_fix(data.decode("utf-8")).encode("utf-8"))
            elif item.filename == linux_bin and shim is not None:
                dst.writestr("binaries/linux64/libpythonfmu-export.so", data)
                dst.writestr(item, shim.read_bytes())
            elif "__pycache__" not in item.filename:
                dst.writestr(item, data)
    tmp_target.replace(target)
    return target


def build_plain(script: Path, out_dir: Path) -> Path:
    """Build a plain pythonfmu FMU from `script` (no completion, no shim): test and benchmark FMUs."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="wavecat_plain_") as tmp:
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "--no-external-tool", "-d", tmp]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"pythonfmu build of {script.name} failed: {proc.stderr.strip()[-1000:]}")
        (fmu,) = Path(tmp).glob("*.fmu")
        target = out_dir / fmu.name
        shutil.move(str(fmu), target)
    return target


def build_all(out_dir: Path, names: Sequence[str] | None = None, shim: bool = True) -> list[Path]:
    """Build the named FMUs (default: all four) into out_dir."""
    shim_path = build_shim(out_dir / "native") if shim else None
    return [build_fmu(n, out_dir, shim_path) for n in (names or FMUS)]


def datasheets_markdown() -> str:
    """The variable table of every FMU as Markdown (docs/fmus.md shows it; a test keeps it current)."""
    if str(FMU_SOURCES) not in sys.path:
        sys.path.insert(0, str(FMU_SOURCES))
    parts = []
    for name, script in FMUS.items():
        slave = _load_slave_class(FMU_SOURCES / script, name)
        ex = slave.default_experiment
        parts += [
            f"### {name}",
            "",
            f"{slave.description}. Slave script `fmus/{script}`; default experiment 0 to {ex.stop_time:g} s, "
            f"step {ex.step_size:g} s.",
            "",
            "| variable | causality | type | unit | start | valid range | feeds through from | description |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for v in slave.VARIABLES:
            start = "" if v.start is None else (f"{v.start:.10g}" if isinstance(v.start, float) else str(v.start))
            valid = "" if v.valid is None else str(v.valid)
            ft = ", ".join(v.depends_on) if v.causality == "output" else ""
            if v.causality == "output" and not ft:
                ft = "(none: state only)"
            parts.append(
                f"| `{v.name}` | {v.causality} | {v.type} | {v.unit} | {start} | {valid} | {ft} | {v.description} |"
            )
        parts.append("")
    return "\n".join(parts).rstrip() + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.fmu_build", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("names", nargs="*", choices=[*FMUS, []], help="FMUs to build (default: all)")
    parser.add_argument("--out", type=Path, default=REPO / "build" / "fmus", help="output folder")
    parser.add_argument("--no-shim", action="store_true", help="keep pythonfmu's binary (no fmi2Error)")
    parser.add_argument("--datasheets", action="store_true", help="print the variable tables as Markdown and exit")
    args = parser.parse_args(argv)
    if args.datasheets:
        print(datasheets_markdown(), end="")
        return 0
    import wavecat  # noqa: F401  - the installed package first (see docs/fmus.md)

    for path in build_all(args.out, args.names or None, shim=not args.no_shim):
        print(f"built {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
