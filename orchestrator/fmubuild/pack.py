"""Pack a whole SSP system into one FMI 2.0 Co-Simulation FMU (``wavecat pack``).

`pack_system` turns a system (``.ssd``, ``.ssp`` or the folder form) into one FMU whose slave
(fmus/wavecat_fmu_packed.py) runs the project's multi-rate master over the member FMUs, with
their own step sizes and the schedule given by the String parameter ``schedule`` (zero-delay by
default). The variable table is derived here from the members' modelDescriptions:

========================  =========  ===========================================================
variable                  causality  from
========================  =========  ===========================================================
``schedule``              parameter  the master's schedule (`wavecat.orchestrator.cosim.SCHEDULES`)
``<component>.<param>``   parameter  every member parameter; start: the system's binding, else the
                                     member's start; unit, range and description of the member
``<component>.<input>``   input      every member input that no connection drives (set on the
                                     member at the start of each step)
``<component>.<output>``  output     every member output (no direct feedthrough: the value after
                                     the master's last base step)
========================  =========  ===========================================================

The default experiment is the system's (start and stop time), with the step of its slowest member
(a whole number of base steps). The packed FMU is built like the others (pythonfmu, the completed
modelDescription, the native FMI layer; `wavecat.orchestrator.fmubuild.fmu_build`), so it needs a source
checkout of wavecat, gcc and the Python headers.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import tempfile
import zipfile
from math import lcm
from pathlib import Path
from typing import Any

from ..cosim import SCHEDULES, System, read_system, write_package
from . import fmu_build
from .registry import PACKED as REGISTRY_PACKED

__all__ = ["IDENTIFIER", "PACKED", "pack_spec", "pack_system"]

PACKED = {name: entry.system for name, entry in REGISTRY_PACKED.items()}
"""The packed FMUs that ``make fmus`` builds: modelIdentifier -> shipped system (from `.registry`)."""

SLAVE = "wavecat_fmu_packed.py"
SPEC_FILE = "wavecat_pack.json"
"""The packed FMU's table in its resources folder (`pack_spec`), which the generated script hands the slave."""
LAYOUT = {"system": "system", "members": "members"}
"""The folders of the packed FMU's resources: the system (``.ssd`` and its FMUs) and the members extracted. The
table carries them (its ``layout``): the slave reads its folders from there, so they are written here alone."""
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _typed_start(var) -> Any:
    text = var.start
    if text is None:
        return None
    if var.type == "Real":
        return float(text)
    if var.type == "Integer":
        return int(text)
    if var.type == "Boolean":
        return text in ("true", "1", True)
    return str(text)


def _bound(text) -> float | None:
    if text is None:
        return None
    value = float(text)
    return value if math.isfinite(value) else None


def pack_spec(system: System, name: str, schedule: str = "zero-delay") -> dict[str, Any]:
    """The packed FMU's table (written as resources/wavecat_pack.json); see the module docstring."""
    if schedule not in SCHEDULES:
        raise ValueError(f"schedule = {schedule!r} is invalid: must be one of {', '.join(SCHEDULES)}")
    driven = {(c.end, c.input) for c in system.connections}
    rows: list[dict[str, Any]] = [{
        "name": "schedule",
        "causality": "parameter",
        "type": "String",
        "start": schedule,
        "description": f"co-simulation schedule of the members: one of {', '.join(SCHEDULES)} (docs/coupling.md)",
    }]  # fmt: skip
    taken = {"schedule"}
    for comp in system.components.values():
        md = comp.model_description
        for var in md.modelVariables:
            if var.causality not in ("parameter", "input", "output"):
                continue
            if var.causality == "input" and (comp.name, var.name) in driven:
                continue
            if var.type not in ("Real", "Integer", "Boolean", "String"):
                raise ValueError(f"{comp.name}.{var.name}: type {var.type} cannot be packed")
            outer = f"{comp.name}.{var.name}"
            if outer in taken:
                raise ValueError(f"two variables of the packed FMU would be named {outer!r}")
            taken.add(outer)
            row: dict[str, Any] = {
                "name": outer,
                "causality": var.causality,
                "type": var.type,
                "component": comp.name,
                "variable": var.name,
                "description": f"{comp.name} ({md.coSimulation.modelIdentifier}): {var.description or var.name}",
            }
            if var.type == "Real" and var.unit:
                row["unit"] = var.unit
            if var.type in ("Real", "Integer"):
                row["min"], row["max"] = _bound(var.min), _bound(var.max)
            if var.causality != "output":
                row["start"] = comp.parameters.get(var.name, _typed_start(var))
            rows.append(row)
    period = lcm(*(c.decimation for c in system.components.values()))
    members = ", ".join(f"{c.name} ({c.model_description.coSimulation.modelIdentifier}, {c.step:g} s)"
                        for c in system.components.values())  # fmt: skip
    return {
        "name": name,
        "system": system.name,
        "layout": LAYOUT,
        "description": f"the SSP system {system.name} as one multi-rate FMU (wavecat pack): {members} on a base "
        f"step of {system.base_step:g} s; communication steps must be whole numbers of base steps",
        "base_step": system.base_step,
        "start_time": system.start_time,
        "stop_time": system.stop_time,
        "step_size": period * system.base_step,
        "variables": rows,
    }


def _script(name: str) -> str:
    return (
        f'"""Packed FMU {name} (wavecat pack): its table is {SPEC_FILE} beside this script."""\n\n'
        "from pathlib import Path\n\n"
        "from wavecat_fmu_packed import packed_class\n\n"
        f'{name} = packed_class(Path(__file__).with_name("{SPEC_FILE}"))\n'
    )


def pack_system(
    system: System | Path | str,
    target: Path | str,
    *,
    name: str | None = None,
    schedule: str = "zero-delay",
    native: fmu_build.Native | None = None,
) -> Path:
    """Build one FMU from `system` (see the module docstring); return its path.

    Parameters
    ----------
    system : System or path
        A system, or a file `read_system` reads (``.ssd``, folder, ``.ssp``).
    target : path
        The ``.fmu`` to write (replaced atomically).
    name : str, optional
        The modelIdentifier (default: the stem of `target`); a C identifier.
    schedule : str
        The start value of the ``schedule`` parameter.
    native : fmu_build.Native, optional
        The compiled native layer (default: compiled here).

    Raises
    ------
    ValueError
        For a name that is not a C identifier, an unknown schedule, or a member variable that
        cannot be packed.
    """
    if not isinstance(system, System):
        system = read_system(system)
    target = Path(target)
    name = target.stem if name is None else name
    if not IDENTIFIER.match(name):
        raise ValueError(
            f"name = {name!r} is invalid: the modelIdentifier must be a C identifier ([A-Za-z_][A-Za-z0-9_]*)"
        )
    spec = pack_spec(system, name, schedule)
    from pythonfmu.builder import FmuBuilder

    from ..cosim import compile_beside

    with tempfile.TemporaryDirectory(prefix=f"wavecat_pack_{name}_") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        if native is None:
            native = fmu_build.build_native(Path(tmp) / "native")
        script = stage / f"wavecat_packed_{name}.py"
        script.write_text(_script(name))
        for module in (fmu_build.SUPPORT, SLAVE):
            shutil.copy2(fmu_build.FMU_SOURCES / module, stage / module)
        fmu_build.copy_library(stage / "wavecat", orchestrator=True)
        compile_beside(stage / "wavecat" / "orchestrator" / "cosim" / "c")
        names = write_package(system, stage / LAYOUT["system"])
        for entry in names.values():
            with zipfile.ZipFile(stage / LAYOUT["system"] / "resources" / entry) as z:
                z.extractall(stage / LAYOUT["members"] / Path(entry).stem)
        (stage / SPEC_FILE).write_text(json.dumps(spec, indent=1) + "\n", encoding="utf-8")
        (stage / "requirements.txt").write_text(fmu_build.requirements(packed=True))
        project = [stage / n for n in (fmu_build.SUPPORT, SLAVE, "wavecat", *LAYOUT.values(), SPEC_FILE,
                                       "requirements.txt")]  # fmt: skip
        with fmu_build.staged_imports(stage):
            slave = fmu_build.load_slave_class(script, name)
            raw = FmuBuilder.build_FMU(
                script,
                dest=stage / "out",
                project_files=project,
                **fmu_build.CAPABILITIES,
            )

        def md_fix(xml: str) -> str:
            return _default_experiment(fmu_build.complete_model_description(xml, slave.VARIABLES, spec["description"]),
                                       spec)  # fmt: skip

        target.parent.mkdir(parents=True, exist_ok=True)
        return fmu_build.rewrite_fmu(raw, target, name, native, md_fix)


def _default_experiment(xml_text: str, spec: dict[str, Any]) -> str:
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml_text)
    for old in root.findall("DefaultExperiment"):
        root.remove(old)
    exp = ET.Element("DefaultExperiment", {"startTime": repr(spec["start_time"]), "stopTime": repr(spec["stop_time"]),
                                           "stepSize": repr(spec["step_size"])})  # fmt: skip
    tags = [el.tag for el in root]
    after = max(tags.index(t) for t in ("CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories")
                if t in tags)  # fmt: skip
    root.insert(after + 1, exp)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m wavecat.orchestrator.fmubuild.pack --out build/fmus``: the packed FMUs of `PACKED`
    (``make fmus``)."""
    import argparse

    from .sources import SYSTEMS_DIR, checkout, shipped_name

    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.fmubuild.pack", description=main.__doc__)
    root = checkout()
    parser.add_argument("--out", type=Path, default=root / "build" / "fmus" if root else None, required=root is None,
                        help="output folder (default: the checkout's build/fmus)")  # fmt: skip
    args = parser.parse_args(argv)
    native = fmu_build.build_native(args.out / "native")

    # the shipped systems' FMUs: those of --out alone (not fmu_home.shipped_source, which falls back to the
    # installation's FMUs, and which pack may not import: fmu_home builds the packed FMUs through this module)
    def members(ssd: Path, source: str) -> Path | None:
        name = shipped_name(ssd, source)
        return None if name is None else args.out / f"{name}.fmu"

    for name, system in PACKED.items():
        loop = read_system(SYSTEMS_DIR / f"{system}.ssd", resolve=members)
        print(f"built {pack_system(loop, args.out / f'{name}.fmu', native=native)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
