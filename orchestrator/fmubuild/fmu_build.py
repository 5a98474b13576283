"""Build the wavecat FMUs: pythonfmu, then a complete modelDescription.xml, then the native layer.

``make fmus`` runs ``python -m wavecat.orchestrator.fmubuild.fmu_build --out build/fmus`` (from a source
checkout: it reads fmus/ and pysrc/). For each FMU:

1. Stage the slave script (fmus/), the shared support module, the `wavecat` package and a
   requirements.txt, and build with ``pythonfmu`` (``needsExecutionTool="false"``,
   ``canGetAndSetFMUstate`` and ``canSerializeFMUstate`` true, variable communication steps).
2. Complete modelDescription.xml from the slave's variable table (`complete_model_description`).
   pythonfmu writes no units, no ranges and a ModelStructure without InitialUnknowns or
   dependencies.
3. Install the native layer (fmus/native/) in place of pythonfmu's Linux binary:
   binaries/linux64/<id>.so is the loader (no Python symbols: it finds a Python runtime, see
   docs/fmus.md), binaries/linux64/wavecat_fmi2_python.so the bridge (the FMI 2.0 state
   machine over the slave object, compiled against this Python's headers) and
   binaries/linux64/wavecat_process.so the process object (the locks all copies share);
   resources/wavecat_runtime.txt records the GUID, the slave and the Python the FMU was built
   with. pythonfmu's binaries of other platforms (win64, darwin64) are left out: the project builds and
   tests Linux x86-64 only (docs/fmus.md).

The FMUs run in any host: a Python 3.11 host with the packages of resources/requirements.txt, or
a host without Python, where the loader starts the build's Python (or $WAVECAT_PYTHON_HOME).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import wavecat as _wavecat
import wavecat.fmus as _fmu_sources

from ..cosim import BuildUnavailable
from .native import (
    BRIDGE_FILE,
    PROCESS_FILE,
    WORKER_FILE,
    Native,
    build_native,
)
from .registry import FMUS as REGISTRY
from .sources import checkout

__all__ = [
    "CAPABILITIES",
    "FMUS",
    "UNITS",
    "complete_model_description",
    "BuildUnavailable",
    "Native",
    "build_native",
    "build_fmu",
    "rewrite_fmu",
    "build_all",
    "datasheets_markdown",
    "main",
]

FMU_SOURCES = Path(_fmu_sources.__file__).resolve().parent
"""The slave scripts and the native layer: fmus/ of a checkout, the ``wavecat.fmus`` package data installed."""
LIBRARY_SOURCES = Path(_wavecat.__file__).resolve().parent
"""The `wavecat` package the FMUs bundle (without its orchestrator and fmus subpackages)."""
ORCHESTRATOR_SOURCES = Path(__file__).resolve().parents[1]
"""The `wavecat.orchestrator` package (orchestrator/ of a checkout)."""
CAPABILITIES = {"needsExecutionTool": "false", "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
                "canHandleVariableCommunicationStepSize": "true"}  # fmt: skip
"""What every FMU of the project (plain and packed) says it can do (pythonfmu's builder writes them)."""
RUNTIME_FILE = "wavecat_runtime.txt"
SUPPORT = "wavecat_fmu_support.py"

FMUS = {name: entry.script for name, entry in REGISTRY.items()}
"""modelIdentifier -> slave script in fmus/ (from `wavecat.orchestrator.fmubuild.registry`)."""

UNITS = {
    "kg": {"kg": 1},
    "kg/m3": {"kg": 1, "m": -3},
    "m": {"m": 1},
    "s": {"s": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Pa/m": {"kg": 1, "m": -2, "s": -2},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1},
    "K": {"K": 1},
    "1": {},
    "N.s/m": {"kg": 1, "s": -1},
    "Hz": {"s": -1},
    "1/m2": {"m": -2},
    "s4/m2": {"m": -2, "s": 4},
    "1/N2": {"kg": -2, "m": -2, "s": 4},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "deg": {"rad": 1, "factor": 0.017453292519943295},  # pi / 180
    "m/s1.5": None,  # dose values: no integer exponents of the base units, so no BaseUnit (FMI allows none)
    "m/s1.75": None,
    "m/s2.5": None,  # a random walk of an acceleration: m/s² per √s
}
"""Unit -> exponents of the SI base units (FMI UnitDefinitions/BaseUnit); None: a unit without a BaseUnit."""

# used by the orchestrator only, never by the bundled library
_EXCLUDED_REQUIREMENTS = ("matplotlib", "tqdm", "threadpoolctl", "packaging", "platformdirs", "pyfunnel")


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
            unit = ET.SubElement(units, "Unit", name=u)
            if UNITS[u] is not None:
                ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in UNITS[u].items()})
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


def required_modules(requirements_txt: str) -> str:
    """The top-level modules of a requirements.txt's distributions, comma-separated (numpy,scipy,control)."""
    import re

    names = [re.split(r"[<>=!~;\[ ]", line.strip(), maxsplit=1)[0] for line in requirements_txt.splitlines()]
    return ",".join(n.lower().replace("-", "_") for n in names if n and not n.startswith("#"))


def runtime_facts(guid: str, module: str, class_name: str, requires: str = "numpy,scipy,control") -> str:
    """resources/wavecat_runtime.txt: what the loader needs to find the slave and a Python runtime: the
    Python version and library and the modules the slave imports (`requires`), which any suitable
    installation has; and the build's own Python (prefix, site folders), a hint that holds on the
    build's machine (docs/fmus.md: the search order)."""
    paths = sysconfig.get_paths()
    site = [paths["purelib"]] + ([paths["platlib"]] if paths["platlib"] != paths["purelib"] else [])
    facts = {
        "guid": guid,
        "module": module,
        "class": class_name,
        "python_version": f"{sys.version_info.major}.{sys.version_info.minor}",
        "python_library": sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY"),
        "python_home": sys.base_prefix,
        "python_path": ":".join(site),
        "requires": requires,
    }
    return "".join(f"{k}={v}\n" for k, v in facts.items())


def _dependencies() -> list[str]:
    """The project's dependencies: pyproject.toml of a checkout, else the installed distribution's metadata."""
    root = checkout()
    if root is not None and FMU_SOURCES == root / "fmus":
        return tomllib.loads((root / "pyproject.toml").read_text())["project"]["dependencies"]
    from importlib.metadata import requires

    return [r.split(";")[0].strip() for r in requires("wavecat") or [] if "extra ==" not in r]


def requirements(packed: bool = False) -> str:
    """resources/requirements.txt: what the bundled `wavecat` imports (a packed FMU's master also needs fmpy)."""
    deps = _dependencies()
    excluded = _EXCLUDED_REQUIREMENTS + (("pythonfmu",) if packed else ("fmpy", "pythonfmu"))
    keep = [d for d in deps if not d.startswith(excluded)]
    return "\n".join(keep) + "\n"


@contextlib.contextmanager
def staged_imports(*folders: Path):
    """Import from `folders` (a build's stage, the slave scripts) for the duration of the block, and leave the
    process as it was: `sys.path` restored, and every module imported from those folders (the slave
    script, the support module, a bundled ``wavecat``) removed from `sys.modules` again."""
    saved_path, saved_modules = list(sys.path), set(sys.modules)
    roots = [str(Path(f).resolve()) for f in folders]
    sys.path[:0] = [str(f) for f in folders]
    try:
        yield
    finally:
        sys.path[:] = saved_path
        for name in set(sys.modules) - saved_modules:
            where = getattr(sys.modules[name], "__file__", None) or ""
            if any(where.startswith(root) for root in roots) or name.startswith("wavecat_"):
                del sys.modules[name]


def load_slave_class(script: Path, name: str):
    """The slave class `name` of `script` (call it inside `staged_imports`, which also removes the module)."""
    spec = importlib.util.spec_from_file_location(script.stem, script)
    module = importlib.util.module_from_spec(spec)
    sys.modules[script.stem] = module
    spec.loader.exec_module(module)
    return getattr(module, name)


def copy_library(target: Path, orchestrator: bool = False) -> None:
    """Copy the `wavecat` package the FMUs bundle to `target`: the library, and with `orchestrator` the
    co-simulation engine as ``wavecat.orchestrator.cosim`` (a packed FMU's: the engine imports nothing of
    the orchestrator but itself, tests/test_layers.py); never caches or compiled files."""
    skip = shutil.ignore_patterns("__pycache__", "*.so", "*.pyc")
    top = shutil.ignore_patterns("__pycache__", "*.so", "*.pyc", "orchestrator", "fmus")
    shutil.copytree(LIBRARY_SOURCES, target, ignore=lambda d, names: (top if Path(d) == LIBRARY_SOURCES else skip)(
        d, names))  # fmt: skip
    if orchestrator:
        (target / "orchestrator").mkdir()
        shutil.copy2(ORCHESTRATOR_SOURCES / "__init__.py", target / "orchestrator" / "__init__.py")
        shutil.copytree(ORCHESTRATOR_SOURCES / "cosim", target / "orchestrator" / "cosim", ignore=skip)


def build_fmu(name: str, out_dir: Path, native: Native | None) -> Path:
    """Build one FMU (see the module docstring); return the path of ``<out_dir>/<name>.fmu``."""
    from pythonfmu.builder import FmuBuilder

    script_name = FMUS[name]
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"wavecat_{name}_") as tmp:
        stage = Path(tmp)
        script = stage / script_name
        shutil.copy2(FMU_SOURCES / script_name, script)
        shared = (SUPPORT, *REGISTRY[name].shared)
        for module in shared:
            shutil.copy2(FMU_SOURCES / module, stage / module)
        copy_library(stage / "wavecat")
        (stage / "requirements.txt").write_text(requirements())
        with staged_imports(stage):
            slave = load_slave_class(script, name)
            raw = FmuBuilder.build_FMU(
                script,
                dest=stage / "out",
                project_files=[*(stage / m for m in shared), stage / "wavecat", stage / "requirements.txt"],
                **CAPABILITIES,
            )

        def md_fix(xml: str) -> str:
            return complete_model_description(xml, slave.VARIABLES, getattr(slave, "description", None))

        target = rewrite_fmu(raw, out_dir / f"{name}.fmu", name, native, md_fix)
    return target


def rewrite_fmu(raw: Path, target: Path, name: str, native: Native | None, md_fix=None) -> Path:
    """Copy the FMU `raw` to `target`: modelDescription through `md_fix`; with `native`, the loader
    as binaries/linux64/<name>.so, the bridge beside it and resources/wavecat_runtime.txt in place
    of pythonfmu's Linux binary; no __pycache__ entries."""
    linux_bin = f"binaries/linux64/{name}.so"
    tmp_target = target.with_name(f".{target.name}.tmp")
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(tmp_target, "w", zipfile.ZIP_DEFLATED) as dst:
        md = src.read("modelDescription.xml").decode("utf-8")
        if md_fix is not None:
            md = md_fix(md)
        for item in src.infolist():
            if item.filename == "modelDescription.xml":
                dst.writestr(item, md.encode("utf-8"))
            elif item.filename == linux_bin and native is not None:
                dst.writestr(item, native.loader.read_bytes())
                dst.writestr(f"binaries/linux64/{BRIDGE_FILE}", native.bridge.read_bytes())
                dst.writestr(f"binaries/linux64/{PROCESS_FILE}", native.process.read_bytes())
                worker = zipfile.ZipInfo(f"binaries/linux64/{WORKER_FILE}", item.date_time)
                worker.external_attr = 0o100755 << 16  # a program (hosts that keep the run bit; else ld.so runs it)
                worker.compress_type = zipfile.ZIP_DEFLATED
                dst.writestr(worker, native.worker.read_bytes())
            elif native is not None and item.filename.startswith("binaries/") and not item.filename.startswith(
                    "binaries/linux64/"):  # fmt: skip
                continue  # pythonfmu's own binaries of other platforms: untested, without this layer's contract
            elif "__pycache__" not in item.filename:
                dst.writestr(item, src.read(item))
        if native is not None:
            module = src.read("resources/slavemodule.txt").decode("utf-8").strip()
            guid = ET.fromstring(md).get("guid")
            names = set(src.namelist())
            reqs = src.read("resources/requirements.txt").decode() if "resources/requirements.txt" in names else ""
            requires = required_modules(reqs) or "numpy,scipy,control"
            dst.writestr(f"resources/{RUNTIME_FILE}", runtime_facts(guid, module, name, requires))
    tmp_target.replace(target)
    return target


def sanitized_fmu(fmu: Path, target: Path, native: Native | None = None) -> Path:
    """A copy of `fmu` whose native layer (and its members', for a packed FMU) is built under the
    sanitizers of `build_native(sanitize=True)` (make fuzz). The host must be sanitized too (or load
    libasan first)."""
    if native is None:
        native = build_native(target.parent / ".sanitized-native", sanitize=True)
    target.parent.mkdir(parents=True, exist_ok=True)
    by_file = {BRIDGE_FILE: native.bridge, PROCESS_FILE: native.process, WORKER_FILE: native.worker}
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            folder, _, file = item.filename.rpartition("/")
            if folder.endswith("binaries/linux64") and (file.endswith(".so") or file == WORKER_FILE):
                dst.writestr(item, by_file.get(file, native.loader).read_bytes())
            else:
                dst.writestr(item, src.read(item))
    return target


def build_plain(script: Path, out_dir: Path) -> Path:
    """Build a plain pythonfmu FMU from `script` (no completion, no native layer): test and benchmark FMUs."""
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


def build_all(out_dir: Path, names: Sequence[str] | None = None, native: bool = True) -> list[Path]:
    """Build the named FMUs (default: those of the registry) into out_dir."""
    compiled = build_native(out_dir / "native") if native else None
    return [build_fmu(n, out_dir, compiled) for n in (names or FMUS)]


def datasheets_markdown() -> str:
    """The variable table of every FMU as Markdown (docs/fmus.md shows it; a test keeps it current)."""
    parts = []
    for name, script in FMUS.items():
        with staged_imports(FMU_SOURCES):
            slave = load_slave_class(FMU_SOURCES / script, name)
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
    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.fmubuild.fmu_build", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("names", nargs="*", choices=[*FMUS, []], help="FMUs to build (default: all)")
    root = checkout()
    parser.add_argument("--out", type=Path, default=root / "build" / "fmus" if root else None, required=root is None,
                        help="output folder (default: the checkout's build/fmus)")  # fmt: skip
    parser.add_argument("--no-native", action="store_true", help="keep pythonfmu's Linux binary (for comparisons)")
    parser.add_argument("--datasheets", action="store_true", help="print the variable tables as Markdown and exit")
    args = parser.parse_args(argv)
    if args.datasheets:
        print(datasheets_markdown(), end="")
        return 0
    import wavecat  # noqa: F401  - the installed package first (see docs/fmus.md)

    for path in build_all(args.out, args.names or None, native=not args.no_native):
        print(f"built {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
