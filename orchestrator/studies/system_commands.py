"""One system of FMUs as entry points: ``wavecat simulate``, ``wavecat export``, ``wavecat pack``.

A system is named by a file (``.ssd``, ``.ssp``, a folder) or by a shipped system's name
(`SHIPPED`); start values come as ``COMPONENT.VARIABLE=VALUE`` texts typed by the system's own
model descriptions (`start_values`).
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wavecat.exceptions import InvalidValue

from ..cosim import (
    System,
    SystemDescriptionError,
    export_ssp,
    schema_problems,
    simulate_system,
    string_bindings,
    typed_start_values,
)
from ..fmubuild import IDENTIFIER, SYSTEMS_DIR, pack_system, read_installed
from . import options
from .result import StudyResult
from .roles import Roles
from .shipped_systems import SPECS

__all__ = [
    "design_notes",
    "SHIPPED",
    "check_output_file",
    "resolve_system",
    "run_export",
    "run_fmus",
    "run_pack",
    "run_simulate",
    "run_systems",
    "start_values",
]

SHIPPED = tuple(SPECS)
"""The shipped systems' names (orchestrator/systems/<name>.ssd)."""


def resolve_system(system: System | str | Path) -> System:
    """A shipped system's name or a system file, read (`SystemDescriptionError` for a bad one)."""
    if isinstance(system, System):
        return system
    name = str(system)
    if name in SPECS:
        return read_installed(SYSTEMS_DIR / f"{name}.ssd")
    if not Path(name).exists() and not name.endswith((".ssd", ".ssp")) and "/" not in name:
        near = difflib.get_close_matches(name.replace("-", "_"), SPECS, n=3, cutoff=0.6)
        hint = f"did you mean {' or '.join(near)}? " if near else ""
        raise SystemDescriptionError(name, "system", f"does not exist: not a file, and not a shipped system ({hint}the "
                                     f"shipped ones: {', '.join(SPECS)})")  # fmt: skip
    return read_installed(Path(name))


def start_values(system: System, items: Sequence[str], roles: Roles | None = None) -> dict[str, dict[str, Any]]:
    """``COMPONENT.VARIABLE=VALUE`` texts as typed start values of `system` (`StartValueError` for a bad one).

    With `roles`, COMPONENT may also be a role name (`Roles.players`: ``pontoon`` sets every end's pontoon).
    """
    raw: dict[str, dict[str, str]] = {}
    for item in items:
        target, sep, value = item.partition("=")
        comp, dot, var = target.partition(".")
        if not sep or not dot or not comp or not var:
            raise InvalidValue("set", item, "COMPONENT.VARIABLE=VALUE")
        raw.setdefault(comp, {})[var] = value
    if roles is not None:
        raw = roles.expand(raw, system.components, "set")
    return typed_start_values(system, raw)


def design_notes(system: System, values: dict[str, dict[str, Any]], roles: Roles) -> list[str]:
    """Where start values set on the plant (a wave, pontoon or vessel) leave the controller's design model behind.

    A preset (or a model option of ``wavecat analyze``) moves the plant and the controller's design model together;
    a start value moves the one component it names. For each plant variable set that the controller also takes as a
    parameter (its design model: ms, mu, ks, bs, kp of Table 1, f0 of eq 3) while the controller's is not set, one
    note names both: the LQR is then designed for another plant than it drives (what a robustness study wants, and
    a mistake otherwise).
    """
    ctrl = roles.controller
    if ctrl is None or ctrl not in system.components:
        return []
    md = system.components[ctrl].model_description
    design = {v.name for v in md.modelVariables if v.causality == "parameter"} if md is not None else set()
    plant = {roles.vessel, *roles.pontoons.values(), *roles.waves.values()}
    notes = []
    for comp in sorted(set(values) & plant):
        for var, value in values[comp].items():
            if var in design and var not in values.get(ctrl, {}):
                shown = f"{value:g}" if isinstance(value, float) else str(value)
                notes.append(f"{comp}.{var} = {shown} changes the plant only: the controller's design model "
                             f"keeps its own {var} (--set {ctrl}.{var}={shown} too designs the LQR for this "
                             "plant)")  # fmt: skip
    return notes


def check_output_file(target: Path, suffix: str) -> None:
    """An output file: ending in `suffix`, not an existing folder, in a folder that exists or can be made."""
    if target.suffix != suffix:
        raise InvalidValue("output", target, f"a file name ending in {suffix}")
    if target.exists() and not target.is_file():
        raise InvalidValue("output", target, "a file (it exists and is not one)")
    options.check_folder(target.parent, "output")


def run_simulate(system: System | str | Path, *, stop_time: float | None = None, output_interval: float | None = None,
                 set: Sequence[str] = (), schedule: str = "zero-delay", out: Path = Path("results")) -> StudyResult:  # noqa: A002  # fmt: skip
    """``wavecat simulate``: one co-simulation of `system`, its outputs as CSV (fmpy's format) in `out` and their RMS.

    A run that stops (an FMU fails, an output is not finite) keeps what it recorded, and the result's
    `error` says why.
    """
    from fmpy.util import write_csv

    options.check(stop_time=stop_time, output_interval=output_interval, schedule=schedule)
    system = resolve_system(system)
    values = start_values(system, set)
    result = simulate_system(system, stop_time=stop_time, schedule=schedule, output_interval=output_interval,
                             start_values=values)  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / f"{system.name}.csv"
    write_csv(str(csv_path), result.data)
    d = result.data
    rms = {n: float(np.sqrt(np.mean(d[n] ** 2))) for n in d.dtype.names[1:]} if len(d) else {}
    data = {
        "system": system.name,
        "schedule": result.schedule,
        "stop_time": float(d["time"][-1]) if len(d) else None,
        "steps": result.steps,
        "wall_seconds": result.wall_seconds,
        "csv": str(csv_path),
        "rms": rms,
        "error": result.error,
    }
    per = f" ({1e6 * result.wall_seconds / result.steps:.1f} us/step)" if result.steps else ""
    lines = [f"{system.name}: {result.steps} base steps of {system.base_step:g} s ({result.schedule}) in "
             f"{result.wall_seconds:.2f} s{per}; wrote {csv_path}"]  # fmt: skip
    lines += [f"  RMS {name:24s} {value:.6g}" for name, value in rms.items()]
    if result.error:
        lines.append(f"stopped: {result.error}")
    return StudyResult(data, "\n".join(lines), {}, result.error, result)


def run_export(system: System | str | Path, *, output: Path | None = None, flavour: str = "standard") -> StudyResult:
    """``wavecat export``: `system` as one self-contained SSP 1.0 archive (default results/<name>.ssp)."""
    options.check(flavour=flavour)
    system = resolve_system(system)
    target = output or Path("results") / f"{system.name}.ssp"
    check_output_file(target, ".ssp")
    export_ssp(system, target, flavour)
    problems = schema_problems(target)
    data = {"ssp": str(target), "components": len(system.components), "schema_problems": problems}
    if problems:  # a defect of this writer, not of the user's input
        return StudyResult(data, "", {}, f"{target} does not validate against SSP 1.0: {problems[0]}")
    text = f"wrote {target} ({len(system.components)} components, SSP 1.0 schema: valid)"
    if flavour == "omsimulator":
        rates = sorted({c.step for c in system.components.values()})
        text += (f"\nfor OMSimulator: it runs single-rate, every component at the base step {system.base_step:g} s"
                 + (f" (this system's components step at {', '.join(f'{r:g}' for r in rates)} s in wavecat, "
                    "libcosim and Ecos)" if len(rates) > 1 or rates[0] != system.base_step else ""))  # fmt: skip
        strings = string_bindings(system)
        data["dropped_strings"] = [f"{c}.{k}" for c, k, _, _ in strings]
        kept = [f"{c}.{k} = {v!r} (its {k}_number is bound)" for c, k, v, twin in strings if twin]
        lost = [f"{c}.{k} = {v!r}" for c, k, v, twin in strings if not twin]
        if kept:
            text += "\nnot written, for OMSimulator 3.0 passes no String parameter: " + ", ".join(kept)
        if lost:
            text += ("\nwarning: OMSimulator 3.0 passes no String parameter, so the archive leaves out "
                     + ", ".join(lost) + ": there these run at their FMUs' start values")  # fmt: skip
    return StudyResult(data, text, {}, None, target)


def run_pack(system: System | str | Path, *, output: Path, name: str | None = None,
             schedule: str = "zero-delay") -> StudyResult:  # fmt: skip
    """``wavecat pack``: `system` as one FMI 2.0 Co-Simulation FMU (`wavecat.orchestrator.fmubuild.pack_system`)."""
    options.check(schedule=schedule)
    if output.suffix != ".fmu":  # checked before the system is read: the cheap mistakes first
        raise InvalidValue("output", output, "a file name ending in .fmu")
    name = output.stem if name is None else name
    if not IDENTIFIER.match(name):
        raise InvalidValue("name", name, "a C identifier ([A-Za-z_][A-Za-z0-9_]*), the modelIdentifier")
    system = resolve_system(system)
    check_output_file(output, ".fmu")
    fmu = pack_system(system, output, name=name, schedule=schedule)
    text = (f"wrote {fmu} ({name}: {len(system.components)} members of {system.name} on a base step of "
            f"{system.base_step:g} s)")  # fmt: skip
    return StudyResult({"fmu": str(fmu), "name": name, "members": len(system.components)}, text, {}, None, fmu)


def run_systems() -> StudyResult:
    """``wavecat systems``: the shipped systems (orchestrator/systems/), one row each: the vessel, the controller
    (its step, what it feeds back, where its force acts), the sea and the comfort meter; the names every command
    that takes a SYSTEM accepts."""
    from .shipped_systems import SPECS

    rows = []
    for name, spec in SPECS.items():
        law = "LQR on the sensors (LQG)" if spec.feedback == "output" else "LQR"
        control = "passive" if not spec.controlled else (f"{law} every {spec.controller_step * 1e3:g} ms, force in "
                                                         f"the {spec.force_at}")  # fmt: skip
        sea = "eq (3)" if spec.sea == "eq3" else f"sea state {spec.sea.removeprefix('ss')}"
        rows.append((name, spec.kind, control, sea, spec.comfort))
    lines = ["| system | vessel | controller | sea | ComfortMeter |", "|---|---|---|---|---|"]
    lines += [f"| {n} | {kind} | {c} | {sea} | {'yes' if meter else 'no'} |" for n, kind, c, sea, meter in rows]
    text = "\n".join(lines) + f"\n\n{len(rows)} systems in {SYSTEMS_DIR}: wavecat simulate NAME, export NAME, pack NAME"
    keys = ("name", "vessel", "controller", "sea", "comfort")
    return StudyResult({"systems": [dict(zip(keys, r, strict=True)) for r in rows], "folder": str(SYSTEMS_DIR)}, text)


def run_fmus(*, packed: bool = False) -> StudyResult:
    """``wavecat fmus``: the folder of this installation's FMUs, built on first use (`build.fmu_dir`)."""
    from ..fmubuild import fmu_dir

    folder = fmu_dir(packed=packed)
    return StudyResult({"folder": str(folder)}, str(folder), {}, None, folder)
