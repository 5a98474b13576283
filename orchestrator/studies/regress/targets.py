"""What a case runs, found and checked: an FMU (its variables, start values, inputs) or a system (its
schedule, steps, variables, start values). A shipped system's FMUs are ``--fmus``' own where it has them
(`wavecat.orchestrator.fmubuild.read_installed`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

from .files import CaseFile, MalformedCase, read_csv_checked
from .model import Case, Target

__all__ = ["check_fmu", "check_system", "resolve_target"]


def resolve_target(r: CaseFile, text: str, case_folder: Path, fmus: Path | None) -> Target:
    from ...fmubuild.fmu_home import SYSTEMS_DIR, fmu_path
    from ...fmubuild.registry import FMUS, PACKED
    from ..shipped_systems import SPECS

    p = Path(text)
    if p.suffix in (".fmu", ".ssd", ".ssp") or "/" in text or p.is_absolute():
        path = (case_folder / p).resolve()
        if not path.exists():
            r.fail(f"target {text!r}: no such file ({path})", "target")
        return Target("fmu" if path.suffix == ".fmu" else "system", path, text)
    if fmus is not None and (Path(fmus) / f"{text}.fmu").is_file():
        return Target("fmu", (Path(fmus) / f"{text}.fmu").resolve(), text)
    if text in FMUS or text in PACKED:
        return Target("fmu", fmu_path(text), text)
    if text in SPECS:
        return Target("system", SYSTEMS_DIR / f"{text}.ssd", text)
    r.fail(f"target {text!r} is no file beside the case{', no FMU in --fmus' if fmus else ''}, and no wavecat FMU "
           f"({', '.join([*FMUS, *PACKED])}) or shipped system ({', '.join(SPECS)})", "target")  # fmt: skip
    raise AssertionError  # unreachable


def _not_for(r: CaseFile, doc: dict, keys: Sequence[str], kind: str) -> None:
    for key in keys:
        if key in doc:
            r.fail(f"{key} applies to {'a system' if kind == 'fmu' else 'an FMU'} target, and this one is "
                   f"{'an FMU' if kind == 'fmu' else 'a system'}", key)  # fmt: skip


def check_fmu(r: CaseFile, case: Case, doc: dict, values: dict) -> Case:
    from fmpy import read_model_description

    from ...cosim import BinaryError, check_binary

    _not_for(r, doc, ("schedule", "base_step", "steps"), "fmu")
    try:
        md = read_model_description(str(case.target.path))
    except Exception as exc:  # noqa: BLE001 - any reason it does not load is the case's problem
        r.fail(f"target {case.target.text!r} does not load ({case.target.path}): {type(exc).__name__}: {exc}",
               "target")  # fmt: skip
    if md.coSimulation is None:
        r.fail(f"target {case.target.text!r} is no Co-Simulation FMU", "target")
    try:  # before its run loads it: a damaged library kills the process (SIGBUS) before it could say so
        check_binary(case.target.path, md.coSimulation.modelIdentifier)
    except BinaryError as exc:
        r.fail(f"target {case.target.text!r}: {exc}", "target")
    known = {v.name: v for v in md.modelVariables}
    for var in case.variables:
        if var not in known:
            r.fail(f"{case.target.text} has no variable {var!r}", "variables", var)
    for var, value in values.items():
        if var not in known:
            r.fail(f"start_values: {case.target.text} has no variable {var!r}", "start_values", var)
        kind = known[var].type
        ok = (isinstance(value, str) if kind == "String" else isinstance(value, bool) if kind == "Boolean"
              else isinstance(value, int) and not isinstance(value, bool) if kind in ("Integer", "Enumeration")
              else isinstance(value, int | float) and not isinstance(value, bool))  # fmt: skip
        if not ok:
            r.fail(f"start_values: {var} = {value!r} is not a {kind}", "start_values", var)
    step = None
    if "step_size" in doc:
        step = r.number(doc["step_size"], "step_size", "step_size", positive=True)
    if case.inputs is not None:
        data = read_csv_checked(case.inputs)
        for name in data.dtype.names[1:]:
            if name not in known or known[name].causality != "input":
                raise MalformedCase(case.inputs, 1, f"{name!r} is not an input of {case.target.text}")
    return dataclasses.replace(case, start_values=dict(values), step_size=step)


def check_system(r: CaseFile, case: Case, doc: dict, values: dict) -> Case:
    from ...cosim import SCHEDULES, StartValueError, SystemDescriptionError, retime, typed_start_values
    from ...fmubuild import read_installed

    _not_for(r, doc, ("step_size",), "system")
    if case.inputs is not None:
        raise MalformedCase(case.inputs, None, "inputs are for an FMU target; a system's inputs come from its "
                                               "connections")  # fmt: skip
    schedule = doc.get("schedule", "zero-delay")
    if schedule not in SCHEDULES:
        r.fail(f"schedule {schedule!r} is not one of {', '.join(SCHEDULES)}", "schedule")
    try:
        system = read_installed(case.target.path, fmus=case.fmus)
    except SystemDescriptionError as exc:
        r.fail(f"target {case.target.text!r} does not load: {exc}", "target")
    base = r.number(doc["base_step"], "base_step", "base_step", positive=True) if "base_step" in doc else None
    steps = doc.get("steps", {})
    if not isinstance(steps, dict):
        r.fail("steps must be a table COMPONENT = STEP", "steps")
    steps = {c: r.number(s, f"steps.{c}", "steps", c, positive=True) for c, s in steps.items()}
    try:
        system = retime(system, base, steps)
    except SystemDescriptionError as exc:
        r.fail(str(exc), *(("steps",) if steps else ("base_step",)))
    for var in case.variables:
        comp, dot, name = var.partition(".")
        try:
            if not dot:
                raise KeyError(var)
            system.variable(comp, name)
        except KeyError:
            r.fail(f"{case.target.text} has no variable {var!r} (COMPONENT.VARIABLE; components: "
                   f"{', '.join(system.components)})", "variables", var)  # fmt: skip
    raw: dict[str, dict[str, str]] = {}
    for key, value in values.items():
        comp, dot, name = key.partition(".")
        if not dot or isinstance(value, dict | list):
            r.fail(f'start_values: {key!r} must be "COMPONENT.VARIABLE" = value', "start_values", key)
        raw.setdefault(comp, {})[name] = str(value).lower() if isinstance(value, bool) else repr(value) if isinstance(
            value, float) else str(value)  # fmt: skip
    try:
        typed_start_values(system, raw)
    except StartValueError as exc:
        r.fail(f"start_values: {exc}", "start_values", str(exc.field).partition(".")[0])
    return dataclasses.replace(case, start_values=raw, schedule=schedule, base_step=base, steps=steps)
