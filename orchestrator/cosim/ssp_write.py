"""System descriptions written: ``.ssd`` files (`write_ssd`), self-contained ``.ssp`` archives (`export_ssp`,
`write_package`) and their check against the SSP 1.0 schema (`schema_problems`). The reader is `ssp`.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

from .ssp import FLAVOURS, FMU_TYPE, NS, OMS_NAMESPACE, OSP_ANNOTATION, PARAMETER_SET, System, _tag, read_system

__all__ = ["export_ssp", "schema_problems", "write_package", "write_ssd"]


def write_ssd(
    path: Path,
    name: str,
    components: list[tuple[str, str, float, dict[str, Any]]],
    connections: list[tuple[str, str, str, str]],
    base_step: float,
    stop_time: float,
    start_time: float = 0.0,
    flavour: str = "standard",
) -> Path:
    """Write an SSP 1.0 ``.ssd`` with OSP rate annotations (the shipped systems are made by this).

    Parameters
    ----------
    components : list of (name, source relative to the file, step [s], {parameter: value})
    connections : list of (start component, output, end component, input)
    flavour : {"standard", "omsimulator"}
        See `FLAVOURS`.
    """
    if flavour not in FLAVOURS:
        raise ValueError(f"flavour = {flavour!r} is invalid: must be one of {', '.join(FLAVOURS)}")
    for prefix, uri in {**NS, "oms": OMS_NAMESPACE}.items():
        ET.register_namespace(prefix, uri)
    root = ET.Element(_tag("ssd", "SystemStructureDescription"), {"version": "1.0", "name": name})
    system = ET.SubElement(root, _tag("ssd", "System"), {"name": name})
    elements = ET.SubElement(system, _tag("ssd", "Elements"))
    used: dict[str, dict[str, str]] = {}  # component -> {connector: kind}, in order of first use
    for s, o, e, i in connections:
        used.setdefault(s, {})[o] = "output"
        used.setdefault(e, {})[i] = "input"
    for comp_name, source, step, params in components:
        c = ET.SubElement(elements, _tag("ssd", "Component"), {"name": comp_name, "source": source, "type": FMU_TYPE})
        if used.get(comp_name):
            conns = ET.SubElement(c, _tag("ssd", "Connectors"))
            for var, kind in used[comp_name].items():
                cn = ET.SubElement(conns, _tag("ssd", "Connector"), {"name": var, "kind": kind})
                ET.SubElement(cn, _tag("ssc", "Real"))
        if params:
            bindings = ET.SubElement(c, _tag("ssd", "ParameterBindings"))
            pv = ET.SubElement(ET.SubElement(bindings, _tag("ssd", "ParameterBinding")), _tag("ssd", "ParameterValues"))
            pset = ET.SubElement(pv, _tag("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
            plist = ET.SubElement(pset, _tag("ssv", "Parameters"))
            for pname, value in params.items():
                p = ET.SubElement(plist, _tag("ssv", "Parameter"), {"name": pname})
                if isinstance(value, bool):
                    ET.SubElement(p, _tag("ssv", "Boolean"), {"value": "true" if value else "false"})
                elif isinstance(value, int):
                    ET.SubElement(p, _tag("ssv", "Integer"), {"value": str(value)})
                elif isinstance(value, float):
                    ET.SubElement(p, _tag("ssv", "Real"), {"value": repr(value)})
                else:
                    ET.SubElement(p, _tag("ssv", "String"), {"value": str(value)})
        if flavour == "standard":
            ann = ET.SubElement(ET.SubElement(c, _tag("ssd", "Annotations")), _tag("ssc", "Annotation"),
                                {"type": OSP_ANNOTATION})  # fmt: skip
            ET.SubElement(ann, _tag("osp", "StepSizeHint"), {"value": repr(float(step))})
    cons = ET.SubElement(system, _tag("ssd", "Connections"))
    for s, o, e, i in connections:
        ET.SubElement(cons, _tag("ssd", "Connection"),
                      {"startElement": s, "startConnector": o, "endElement": e, "endConnector": i})  # fmt: skip
    if flavour == "omsimulator":
        ann = ET.SubElement(ET.SubElement(system, _tag("ssd", "Annotations")), _tag("ssc", "Annotation"),
                            {"type": "org.openmodelica"})  # fmt: skip
        info = ET.SubElement(ET.SubElement(ann, f"{{{OMS_NAMESPACE}}}Annotations"),
                             f"{{{OMS_NAMESPACE}}}SimulationInformation")  # fmt: skip
        ET.SubElement(info, f"{{{OMS_NAMESPACE}}}FixedStepMaster", {"description": "oms-ma",
                      "stepSize": repr(float(base_step)), "absoluteTolerance": "0.0001",
                      "relativeTolerance": "0.0001"})  # fmt: skip
    exp = ET.SubElement(root, _tag("ssd", "DefaultExperiment"), {"startTime": repr(float(start_time)),
                                                                 "stopTime": repr(float(stop_time))})  # fmt: skip
    ann = ET.SubElement(ET.SubElement(exp, _tag("ssd", "Annotations")), _tag("ssc", "Annotation"),
                        {"type": OSP_ANNOTATION})  # fmt: skip
    algo = ET.SubElement(ann, _tag("osp", "Algorithm"))
    ET.SubElement(algo, _tag("osp", "FixedStepAlgorithm"), {"baseStepSize": repr(float(base_step)),
                                                            "numWorkerThreads": "0"})  # fmt: skip
    ET.indent(root, space="  ")
    path = Path(path)
    path.write_text(ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n")
    return path


def export_ssp(system: System | Path | str, target: Path | str, flavour: str = "standard") -> Path:
    """Write `system` as a self-contained SSP 1.0 archive.

    The archive holds ``SystemStructure.ssd`` and ``resources/<Name>.fmu`` for every FMU the system
    uses. Every component's ``source`` is ``resources/<Name>.fmu`` with its ``type``; the parameter
    bindings are inline; the OSP step-size annotations and the default experiment are kept. The
    result reads back through `read_system` to the same system, and it validates against the SSP
    1.0 schema (`schema_problems`).

    Parameters
    ----------
    system : System or path
        A system, or a file `read_system` reads (``.ssd``, folder, ``.ssp``).
    target : path
        The ``.ssp`` file to write (replaced atomically).
    flavour : {"standard", "omsimulator"}
        See `FLAVOURS` (omsimulator: no component step hints, OMSimulator's own system annotation).
    """
    if not isinstance(system, System):
        system = read_system(system)
    target = Path(target)
    with tempfile.TemporaryDirectory(prefix="wavecat_export_") as tmp:
        write_package(system, Path(tmp), flavour)
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(f".{target.name}.tmp")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(Path(tmp).rglob("*")):
                if f.is_file():
                    z.write(f, f.relative_to(tmp).as_posix())
        partial.replace(target)
    return target


def write_package(system: System, folder: Path | str, flavour: str = "standard") -> dict[Path, str]:
    """Write `system` in the SSP folder form: ``folder/SystemStructure.ssd`` and
    ``folder/resources/<Name>.fmu`` (what `export_ssp` zips); return {FMU file: its entry name}."""
    folder = Path(folder)
    names: dict[Path, str] = {}  # FMU file -> its entry in resources/ (distinct files, distinct names)
    for comp in system.components.values():
        if comp.source not in names:
            stem, n = comp.source.stem, 2
            entry = f"{stem}.fmu"
            while entry in names.values():
                entry, n = f"{stem}_{n}.fmu", n + 1
            names[comp.source] = entry
    (folder / "resources").mkdir(parents=True, exist_ok=True)

    def bound(c) -> dict[str, Any]:  # OMSimulator 3.0 reads no String binding (and logs an error for each)
        return {k: v for k, v in c.parameters.items() if flavour != "omsimulator" or not isinstance(v, str)}

    write_ssd(
        folder / "SystemStructure.ssd",
        system.name,
        [(c.name, f"resources/{names[c.source]}", c.step, bound(c)) for c in system.components.values()],
        [(k.start, k.output, k.end, k.input) for k in system.connections],
        system.base_step,
        system.stop_time,
        system.start_time,
        flavour,
    )
    for source, entry in names.items():
        shutil.copyfile(source, folder / "resources" / entry)
    return names


def string_bindings(system: System) -> list[tuple[str, str, str, bool]]:
    """The String parameters `system` binds: (component, parameter, value, whether the component binds the Integer
    ``<parameter>_number`` that chooses the same without a String, e.g. WaveSource's ``wave_model_number``). The
    ``omsimulator`` flavour writes none of them (OMSimulator 3.0 does not pass String parameters to an FMU)."""
    return [(c.name, k, v, f"{k}_number" in c.parameters) for c in system.components.values()
            for k, v in c.parameters.items() if isinstance(v, str)]  # fmt: skip


def schema_problems(path: Path | str) -> list[str]:
    """Problems of a system file against the SSP 1.0 XML schema (fmpy ships the XSDs); [] when valid."""
    from fmpy.ssp import ssd as fmpy_ssd
    from lxml import etree

    path = Path(path)
    if path.suffix == ".ssp":
        with zipfile.ZipFile(path) as z:
            root = etree.fromstring(z.read("SystemStructure.ssd"))
    else:
        root = etree.parse(str(path if path.is_file() else path / "SystemStructure.ssd")).getroot()
    schema = etree.XMLSchema(file=str(Path(fmpy_ssd.__file__).parent / "schema" / "SystemStructureDescription.xsd"))
    if schema.validate(root):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]
