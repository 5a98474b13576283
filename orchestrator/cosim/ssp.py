"""System descriptions: SSP 1.0 files with Open Simulation Platform step-size annotations.

A system is an SSP 1.0 SystemStructureDescription: an ``.ssd`` file, a folder holding
``SystemStructure.ssd``, or a zipped ``.ssp`` archive holding ``SystemStructure.ssd``. It is read
here and validated against the FMUs' model descriptions. The OSP annotations (namespace
``http://opensimulationplatform.com/SSP/OSPAnnotations``) carry the rates, so that libcosim reads
the same file with the same rates:

- ``<ssd:DefaultExperiment>`` holds ``<osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=.../>``;
- each ``<ssd:Component>`` holds ``<osp:StepSizeHint value=.../>``, an integer multiple of the
  base step (its *decimation factor*).

Components name their FMU by a path relative to the ``.ssd`` file. Parameter values are inline
``ssv:ParameterSet`` bindings. Connections join an output to an input by variable name.

`read_system` raises `SystemDescriptionError` before any simulation, with one message that names
the file, the element and the problem. It rejects: an unknown component or variable, a connection
that does not go from an output to an input, an input connected twice, a type mismatch, a step
that is not a positive integer multiple of the base step, and a parameter that is not a
parameter.
"""

from __future__ import annotations

import atexit
import dataclasses
import math
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmpy import read_model_description

from .binary import BinaryError, check_binary
from .bounded import LIMITS, TooLarge, check_size, read_bounded
from .errors import StartValueError, SystemDescriptionError

__all__ = [
    "retime",
    "base_steps",
    "NS",
    "SystemDescriptionError",
    "Component",
    "Connection",
    "System",
    "read_system",
    "fmi_value",
    "typed_start_values",
    "StartValueError",
    "FMU_TYPE",
]

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_ANNOTATION = "com.opensimulationplatform"
OMS_NAMESPACE = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
FLAVOURS = ("standard", "omsimulator")
"""What `write_ssd` writes for: ``standard`` (SSP 1.0 with the OSP step-size hint of every component,
which libcosim and Ecos read) or ``omsimulator`` (OMSimulator 3.0's reader takes a system's type only
from its own ``org.openmodelica`` annotation and refuses annotations inside components: the system
carries its fixed-step master at the base step, the components no hints; OMSimulator runs single-rate)."""
PARAMETER_SET = "initial"
"""Name of every component's inline ParameterSet. libcosim applies inline sets whatever their name;
Ecos applies the sets of one name, given to its init (``EcosSimulation.init(0, "initial")``)."""
_TYPES = ("Real", "Integer", "Boolean", "String")
FMU_TYPE = "application/x-fmu-sharedlibrary"
"""Every component's ``type`` (SSP 1.0's default, written out: some importers drop a component without it)."""
FMI_INTEGER_MIN, FMI_INTEGER_MAX = -(2**31), 2**31 - 1
"""fmi2Integer is a 32-bit int: a wider value would wrap."""
MIN_BASE_STEP = 1e-9
"""The shortest base step [s] (libcosim's clock counts nanoseconds)."""
MAX_DECIMATION = 10**9
"""The largest step of a component, in base steps."""
STEP_RTOL = 1e-9
"""How near a whole number n of base steps a step must be to count as n steps (relative to n, at least 1)."""


def base_steps(step: float, base: float, most: float = MAX_DECIMATION) -> int | None:
    """The whole number of base steps that `step` is, the one rule of every step, interval and sample period
    (libcosim's ``calculate_decimation_factor``): n = round(step / base) where step / base is within
    `STEP_RTOL` · max(n, 1) of n and 1 <= n <= `most`; None otherwise (NaN and infinity included)."""
    ratio = step / base
    if not (math.isfinite(ratio) and ratio <= most + 0.5):  # before rounding: round(1e300) is a huge int
        return None
    n = round(ratio)
    return n if 1 <= n <= most and abs(ratio - n) <= STEP_RTOL * max(ratio, 1.0) else None


Resolver = Callable[[Path, str], "Path | None"]
"""``resolve(ssd_file, source)``: the FMU a component's source names, or None to take the source relative to
the file (SSP 1.0's rule). `read_system` asks the one it is given; the FMU build layer has the one for the
shipped systems (`wavecat.orchestrator.fmubuild.fmu_home.read_installed`)."""


def _resolve_source(ssd: Path, source: str, resolve: Resolver | None) -> Path:
    found = resolve(ssd, source) if resolve is not None else None
    return found if found is not None else (ssd.parent / source).resolve()


@dataclass
class Component:
    """One FMU instance of a system."""

    name: str
    source: Path  #: absolute path of the FMU
    step: float  #: communication step [s]
    parameters: dict[str, Any] = field(default_factory=dict)  #: start values by variable name
    decimation: int = 1  #: step / base step
    model_description: Any = None  #: fmpy ModelDescription


@dataclass(frozen=True)
class Connection:
    """An output of one component driving an input of another."""

    start: str  #: component name
    output: str  #: variable name
    end: str  #: component name
    input: str  #: variable name

    def __str__(self) -> str:
        return f"{self.start}.{self.output} -> {self.end}.{self.input}"


@dataclass
class System:
    """A validated system: components in file order, connections, base step, default experiment."""

    name: str
    file: Path
    base_step: float
    start_time: float
    stop_time: float
    components: dict[str, Component]
    connections: list[Connection]

    def variable(self, component: str, name: str):
        """The fmpy ScalarVariable `name` of `component`."""
        return _variables(self.components[component])[name]


def retime(system: System, base_step: float | None = None, steps: dict[str, float] | None = None) -> System:
    """A copy of `system` with another base step and component steps (default: each component's own).

    Raises
    ------
    SystemDescriptionError
        If a step is not a positive integer multiple of the base step, or names no component.
    """
    base = system.base_step if base_step is None else float(base_step)
    if not (math.isfinite(base) and base > 0):
        raise SystemDescriptionError(system.file, "base step", f"{base!r} s must be > 0")
    steps = dict(steps or {})
    for name in steps:
        if name not in system.components:
            raise SystemDescriptionError(system.file, "steps", f"unknown component {name!r}")
    comps = {}
    for name, c in system.components.items():
        step = float(steps.get(name, c.step))
        d = base_steps(step, base)
        if d is None:
            raise SystemDescriptionError(
                system.file,
                f"Component {name!r}",
                f"step {step!r} s is not a positive integer multiple of the base step {base!r} s",
            )
        comps[name] = dataclasses.replace(c, step=step, decimation=d, parameters=dict(c.parameters))
    return dataclasses.replace(system, base_step=base, components=comps, connections=list(system.connections))


def _variables(c: Component) -> dict[str, Any]:
    return {v.name: v for v in c.model_description.modelVariables}


def _tag(prefix: str, name: str) -> str:
    return f"{{{NS[prefix]}}}{name}"


def _osp(parent: ET.Element, name: str) -> ET.Element | None:
    for ann in parent.iterfind("ssd:Annotations/ssc:Annotation", NS):
        if ann.get("type") == OSP_ANNOTATION:
            found = ann.find(f".//osp:{name}", NS)
            if found is not None:
                return found
    return None


def _float(file: Path, element: str, attr: str, text: str | None) -> float:
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SystemDescriptionError(file, element, f"{attr} = {text!r} is not a number") from None
    if not math.isfinite(value):
        raise SystemDescriptionError(file, element, f"{attr} = {text!r} is not finite")
    return value


def read_system(path: Path | str, *, resolve: Resolver | None = None) -> System:
    """Read and validate an SSP 1.0 system (``.ssd`` file or ``.ssp`` archive).

    Parameters
    ----------
    path
        An ``.ssd`` file, a folder with a ``SystemStructure.ssd``, or an ``.ssp`` archive.
    resolve
        Asked first for each component's FMU (`Resolver`); None, or a None answer, takes the source
        relative to the file.

    Raises
    ------
    SystemDescriptionError
        For any problem, before simulation (see the module docstring).
    """
    path = Path(path)
    try:
        exists = path.exists()
    except OSError as exc:  # a name too long for the file system, ...
        raise SystemDescriptionError(Path(str(path)[:80] + "..."), "file", exc.strerror or str(exc)) from None
    if not exists:
        raise SystemDescriptionError(path, "file", "does not exist")
    if path.is_dir():  # the folder form: <folder>/SystemStructure.ssd (what Ecos reads)
        if not (path / "SystemStructure.ssd").is_file():
            raise SystemDescriptionError(path, "folder", "has no SystemStructure.ssd")
        return _read_ssd(path / "SystemStructure.ssd", shown=path, resolve=resolve)
    if path.suffix == ".ssp":
        try:
            check_size(path, "system")
        except TooLarge as exc:
            raise SystemDescriptionError(path, "archive", str(exc)) from None
        tmp = Path(tempfile.mkdtemp(prefix="wavecat_ssp_"))
        atexit.register(shutil.rmtree, tmp, True)  # the FMUs are used from there until the process ends
        try:
            with zipfile.ZipFile(path) as z:
                big = [i for i in z.infolist() if i.file_size > LIMITS["archive member"]]
                if big:  # a member unpacked past its bound (a zip bomb) is refused before it is written
                    raise SystemDescriptionError(
                        path,
                        "archive",
                        f"its {big[0].filename} unpacks to "
                        f"{big[0].file_size} bytes, more than {LIMITS['archive member']}",
                    )
                z.extractall(tmp)
        except zipfile.BadZipFile:
            raise SystemDescriptionError(path, "archive", "is not a zip file") from None
        ssd = tmp / "SystemStructure.ssd"
        if not ssd.exists():
            raise SystemDescriptionError(path, "archive", "has no SystemStructure.ssd")
        return _read_ssd(ssd, shown=path, resolve=resolve)
    return _read_ssd(path, shown=path, resolve=resolve)


def _read_ssd(ssd: Path, shown: Path, resolve: Resolver | None) -> System:
    try:
        root = ET.fromstring(read_bounded(ssd, "system"))
    except (TooLarge, OSError) as exc:
        raise SystemDescriptionError(shown, "file", str(exc) if isinstance(exc, TooLarge) else
                                     f"cannot read: {exc.strerror or exc}") from None  # fmt: skip
    except ET.ParseError as exc:
        raise SystemDescriptionError(shown, "XML", str(exc)) from None
    if root.tag != _tag("ssd", "SystemStructureDescription"):
        raise SystemDescriptionError(shown, root.tag, "is not an SSP 1.0 SystemStructureDescription")
    system = root.find("ssd:System", NS)
    if system is None:
        raise SystemDescriptionError(shown, "SystemStructureDescription", "has no System")
    experiment = root.find("ssd:DefaultExperiment", NS)
    if experiment is None:
        raise SystemDescriptionError(shown, "SystemStructureDescription", "has no DefaultExperiment")
    algo = _osp(experiment, "FixedStepAlgorithm")
    if algo is None:
        raise SystemDescriptionError(shown, "DefaultExperiment", "has no osp:FixedStepAlgorithm baseStepSize")
    base = _float(shown, "osp:FixedStepAlgorithm", "baseStepSize", algo.get("baseStepSize"))
    if not MIN_BASE_STEP <= base:
        raise SystemDescriptionError(
            shown, "osp:FixedStepAlgorithm", f"baseStepSize = {base!r} s must be >= {MIN_BASE_STEP:g} s"
        )
    start = _float(shown, "DefaultExperiment", "startTime", experiment.get("startTime", "0"))
    stop = _float(shown, "DefaultExperiment", "stopTime", experiment.get("stopTime"))

    components: dict[str, Component] = {}
    for el in system.iterfind("ssd:Elements/ssd:Component", NS):
        name = el.get("name")
        where = f"Component {name!r}"
        if not name or name in components:
            raise SystemDescriptionError(shown, where, "needs a unique name")
        source = el.get("source")
        if not source:
            raise SystemDescriptionError(shown, where, "has no source")
        try:
            fmu = _resolve_source(ssd, source, resolve)
            found = fmu.is_file()
        except OSError as exc:  # a name too long for the file system, ...
            raise SystemDescriptionError(shown, where, f"source {source[:80]!r}...: {exc.strerror}") from None
        if not found:
            raise SystemDescriptionError(shown, where, f"source {source!r} not found (looked for {fmu})")
        hint = _osp(el, "StepSizeHint")
        step = base if hint is None else _float(shown, where, "StepSizeHint", hint.get("value"))
        ratio = step / base
        if not ratio <= MAX_DECIMATION:
            raise SystemDescriptionError(
                shown, where, f"StepSizeHint {step!r} s is more than {MAX_DECIMATION:.0e} base steps of {base!r} s"
            )
        decimation = base_steps(step, base)
        if decimation is None:
            raise SystemDescriptionError(
                shown, where, f"step {step!r} s is not a positive integer multiple of the base step {base!r} s"
            )
        comp = Component(name, fmu, step, decimation=decimation)
        try:
            comp.model_description = read_model_description(str(fmu))
        except Exception as exc:  # noqa: BLE001 - any unreadable FMU is a description error
            raise SystemDescriptionError(shown, where, f"cannot read {fmu.name}: {exc}") from None
        if comp.model_description.coSimulation is None:
            raise SystemDescriptionError(shown, where, f"{fmu.name} is not a Co-Simulation FMU")
        try:  # before anything loads it: a damaged library kills the process (SIGBUS) before it could say so
            check_binary(fmu, comp.model_description.coSimulation.modelIdentifier)
        except BinaryError as exc:
            raise SystemDescriptionError(shown, where, str(exc)) from None
        comp.parameters = _parameters(shown, where, el, comp)
        components[name] = comp

    if not components:
        raise SystemDescriptionError(shown, "System", "has no components (ssd:Elements/ssd:Component)")
    connections: list[Connection] = []
    driven: dict[tuple[str, str], Connection] = {}
    for el in system.iterfind("ssd:Connections/ssd:Connection", NS):
        con = Connection(el.get("startElement", ""), el.get("startConnector", ""), el.get("endElement", ""),
                         el.get("endConnector", ""))  # fmt: skip
        where = f"Connection {con}"
        for comp_name, var_name, want in ((con.start, con.output, "output"), (con.end, con.input, "input")):
            if comp_name not in components:
                raise SystemDescriptionError(shown, where, f"unknown component {comp_name!r}")
            var = _variables(components[comp_name]).get(var_name)
            if var is None:
                raise SystemDescriptionError(shown, where, f"{comp_name} has no variable {var_name!r}")
            if var.causality != want:
                article = "an" if var.causality[0] in "aeiou" else "a"
                problem = f"{comp_name}.{var_name} is {article} {var.causality}, not an {want}"
                raise SystemDescriptionError(shown, where, problem)
        t_out = _variables(components[con.start])[con.output].type
        t_in = _variables(components[con.end])[con.input].type
        if t_out != t_in:
            raise SystemDescriptionError(shown, where, f"type mismatch: {t_out} output to {t_in} input")
        key = (con.end, con.input)
        if key in driven:
            raise SystemDescriptionError(
                shown, where, f"input {con.end}.{con.input} is already driven by {driven[key]}"
            )
        driven[key] = con
        connections.append(con)
    return System(root.get("name") or system.get("name") or ssd.stem, shown, base, start, stop, components, connections)


def _parameters(shown: Path, where: str, el: ET.Element, comp: Component) -> dict[str, Any]:
    variables = _variables(comp)
    values: dict[str, Any] = {}
    for p in el.iterfind("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet/"
                         "ssv:Parameters/ssv:Parameter", NS):  # fmt: skip
        name = p.get("name")
        var = variables.get(name)
        if var is None:
            raise SystemDescriptionError(
                shown, f"{where} parameter {name!r}", f"{comp.source.name} has no such variable"
            )
        if var.causality not in ("parameter", "input"):
            raise SystemDescriptionError(shown, f"{where} parameter {name!r}", f"is a {var.causality}, not a parameter")
        typed = next((c for c in p if c.tag in {_tag("ssv", t) for t in _TYPES}), None)
        if typed is None:
            raise SystemDescriptionError(shown, f"{where} parameter {name!r}", "has no typed value")
        kind = typed.tag.split("}")[1]
        if kind != var.type:
            raise SystemDescriptionError(
                shown, f"{where} parameter {name!r}", f"type mismatch: {kind} value for a {var.type}"
            )
        values[name] = _typed(shown, f"{where} parameter {name!r}", kind, typed.get("value"))
    return values


def fmi_value(kind: str, text: str | None) -> Any:
    """The value of an FMI 2.0 variable of type `kind` written as `text` (xs:boolean for Boolean).

    Raises
    ------
    ValueError
        Text that is no value of that type, or an Integer outside fmi2Integer's 32 bits; the
        message says why.
    """
    if kind == "Real":
        try:
            return float(text)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(f"value {text!r} is not a number") from None
    if kind == "Integer":
        try:
            value = int(text)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(f"value {text!r} is not an integer") from None
        if not FMI_INTEGER_MIN <= value <= FMI_INTEGER_MAX:
            raise ValueError(f"value {value} is outside the FMI Integer range [{FMI_INTEGER_MIN}, {FMI_INTEGER_MAX}]")
        return value
    if kind == "Boolean":
        if text not in ("true", "false", "1", "0"):
            raise ValueError(f"value {text!r} is not a boolean (true, false, 1 or 0)")
        return text in ("true", "1")
    return text or ""


def _typed(shown: Path, where: str, kind: str, text: str | None) -> Any:
    if kind == "Real":
        return _float(shown, where, "value", text)
    try:
        return fmi_value(kind, text)
    except ValueError as exc:
        raise SystemDescriptionError(shown, where, str(exc)) from None


def typed_start_values(system: System, text: dict[str, dict[str, str]]) -> dict[str, dict[str, Any]]:
    """Start values given as text ({component: {variable: text}}) converted to their FMI types.

    This is what a user's ``--set COMP.VAR=VALUE`` becomes: the component and the variable must
    exist in `system`, and the text must be a value of the variable's type (`fmi_value`; a
    Boolean also as True/False in any case).

    Raises
    ------
    StartValueError
        An unknown component or variable, or text of the wrong type; `field` names it.
    """
    typed: dict[str, dict[str, Any]] = {}
    for comp, values in text.items():
        if comp not in system.components:
            var, value = next(iter(values.items()), ("*", ""))
            raise StartValueError(f"{comp}.{var}", value, f"unknown component {comp!r}; components: "
                                  f"{', '.join(system.components)}")  # fmt: skip
        variables = _variables(system.components[comp])
        for var, value in values.items():
            if var not in variables:
                raise StartValueError(f"{comp}.{var}", value, f"{comp} has no variable {var!r}")
            kind = variables[var].type
            try:
                typed.setdefault(comp, {})[var] = fmi_value(kind, value.lower() if kind == "Boolean" else value)
            except ValueError as exc:
                raise StartValueError(f"{comp}.{var}", value, f"not a valid {kind}: {exc}") from None
    return typed
