"""A folder of regression cases, read and checked before anything runs.

A case is a folder ``<Name>/`` in the FMI Cross-Check layout that the FMI project and Reference-FMUs
use, plus one declarative file:

- ``<Name>_case.toml``: the target, its variables, start values, schedule and comparison rules
  (the keys are in `CASE_KEYS`; docs/regression.md explains each);
- ``<Name>_ref.opt``: ``StartTime``, ``StopTime``, ``StepSize`` (the recording grid) and ``RelTol``;
- ``<Name>_ref.csv``: the reference, ``time`` first, then the case's variables (``update`` writes it);
- ``<Name>_in.csv`` (optional): the inputs of an FMU target, as fmpy reads them.

`read_cases` reads every case of a folder and checks all of it: the TOML, the experiment, the
reference (names, finite numbers, time that does not go back), the inputs, and the target itself
(it must load, and every variable and start value must be one of its own). The first problem
raises `MalformedCase`, whose text is one line naming the file and the line.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .files import DEFAULT_REL_TOL, CaseFile, MalformedCase, read_csv_checked, read_opt, read_text
from .model import DEFAULT_TIMEOUT, Case, Rule, Target
from .targets import check_fmu, check_system, resolve_target

__all__ = [
    "CASE_KEYS",
    "DEFAULT_TIMEOUT",
    "RULE_KEYS",
    "STATISTICS",
    "Case",
    "MalformedCase",
    "Rule",
    "Target",
    "read_cases",
    "read_csv_checked",
]

CASE_KEYS = ("description", "target", "variables", "start_values", "schedule", "base_step", "steps", "step_size",
             "timeout", "rule", "rules")  # fmt: skip
"""The keys of ``<Name>_case.toml``."""
RULE_KEYS = {
    "exact": ("rel_tol", "abs_tol"),
    "funnel": ("atolx", "atoly", "ltolx", "ltoly", "rtolx", "rtoly"),
    "statistic": ("statistics", "rel_tol", "abs_tol", "window"),
}
"""The comparison rules and the keys each takes (the funnel's are pyfunnel's own)."""
STATISTICS = ("rms", "mean", "std")
"""What the statistic rule compares."""
# ----------------------------------------------------------------------------------------------- the case file


def _rule(r: CaseFile, table: Any, base: Rule | None, where: tuple[str, ...],
          window_limits: tuple[float, float]) -> Rule:  # fmt: skip
    """A ``[rule]`` or ``[rules."VAR"]`` table checked; a variable's table without ``kind`` adds to `base`."""
    if not isinstance(table, dict):
        r.fail(f"{'.'.join(where)} must be a table", *where)
    kind = table.get("kind", base.kind if base else "exact")
    if kind not in RULE_KEYS:
        r.fail(f"rule kind {kind!r} is not one of {', '.join(RULE_KEYS)}", *where, "kind")
    inherited = base if base is not None and base.kind == kind and "kind" not in table else None
    tol = dict(inherited.tol) if inherited else {}
    statistics = inherited.statistics if inherited else ()
    window = inherited.window if inherited else None
    for key, value in table.items():
        if key == "kind":
            continue
        if key not in RULE_KEYS[kind]:
            r.fail(f"{key!r} is not a key of the {kind} rule; its keys are {', '.join(RULE_KEYS[kind])}",
                   *where, key)  # fmt: skip
        if key == "statistics":
            if (not isinstance(value, list) or not value or any(s not in STATISTICS for s in value)
                    or len(set(value)) != len(value)):  # fmt: skip
                r.fail(f"statistics = {value!r} must be a list of distinct {', '.join(STATISTICS)}", *where,
                       key)  # fmt: skip
            statistics = tuple(value)
        elif key == "window":
            lo, hi = window_limits
            if (not isinstance(value, list) or len(value) != 2
                    or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
                    or not lo <= value[0] < value[1] <= hi):  # fmt: skip
                r.fail(f"window = {value!r} must be [t0, t1] with {lo:g} <= t0 < t1 <= {hi:g} s", *where, key)
            window = (float(value[0]), float(value[1]))
        else:
            tol[key] = r.number(value, key, *where, key)
    if kind == "funnel" and not any(tol.get(k, 0) > 0 for k in ("atoly", "ltoly", "rtoly")):
        r.fail("a funnel needs a tolerance in value > 0 (atoly, ltoly or rtoly): one of zero height is "
                  "the exact rule", *where)  # fmt: skip
    if kind == "statistic":
        if not statistics:
            r.fail("the statistic rule needs statistics = [...] (of rms, mean, std)", *where)
        if "rel_tol" not in tol and "abs_tol" not in tol:
            r.fail("the statistic rule needs rel_tol (of the reference's RMS) or abs_tol", *where)
    return Rule(kind, tol, statistics, window)


def _case_names(folder: Path) -> list[str]:
    names = []
    for sub in sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith((".", "_"))):
        if (sub / f"{sub.name}_case.toml").is_file():
            names.append(sub.name)
        elif (sub / f"{sub.name}_ref.csv").is_file() or (sub / f"{sub.name}_ref.opt").is_file():
            raise MalformedCase(sub / f"{sub.name}_case.toml", None, "missing: every case folder needs its case "
                                                                     "file (docs/regression.md)")  # fmt: skip
    return names


def read_cases(folder: Path, only: Sequence[str] | None = None, fmus: Path | None = None,
               need_reference: bool = True) -> list[Case]:  # fmt: skip
    """Every case of `folder` (or those named in `only`), read and checked.

    Parameters
    ----------
    folder : Path
        Holds one sub-folder per case (``<Name>/<Name>_case.toml`` and the files beside it).
    only : sequence of str, optional
        Case names; an unknown one is an error.
    fmus : Path, optional
        A folder of FMUs: a target named ``X`` is ``X.fmu`` there when it exists, and the shipped
        systems take their components from it where it holds them.
    need_reference : bool
        ``check``: every case must have its reference; ``update`` writes them.

    Raises
    ------
    MalformedCase
        The first problem, in the words ``FILE:LINE: what``.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise MalformedCase(folder, None, "not a folder of cases")
    if fmus is not None and not Path(fmus).is_dir():
        raise MalformedCase(Path(fmus), None, "--fmus: not a folder")
    names = _case_names(folder)
    if not names:
        raise MalformedCase(folder, None, "no cases: a case is a folder NAME holding NAME_case.toml "
                                          "(docs/regression.md)")  # fmt: skip
    if only:
        unknown = [n for n in only if n not in names]
        if unknown:
            raise MalformedCase(folder, None, f"no case {', '.join(unknown)}; the cases are {', '.join(names)}")
        names = [n for n in names if n in only]
    return [read_case(folder / n, fmus, need_reference) for n in names]


def read_case(case_folder: Path, fmus: Path | None = None, need_reference: bool = True) -> Case:
    """One case folder, read and checked (`read_cases`)."""
    name = case_folder.name
    path = case_folder / f"{name}_case.toml"
    text = read_text(path, "case")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at line (\d+)", str(exc))
        line = int(m.group(1)) if m else len(text.splitlines()) or 1 if "end of document" in str(exc) else None
        raise MalformedCase(path, line, f"not TOML: {re.sub(r' [(]at (line|end).*', '', str(exc))}") from None
    r = CaseFile(path, text)
    for key in doc:
        if key not in CASE_KEYS:
            r.fail(f"unknown key {key!r}; the keys are {', '.join(CASE_KEYS)}", key)
    opt = read_opt(case_folder / f"{name}_ref.opt")
    start, stop = opt["StartTime"], opt["StopTime"]
    if not isinstance(doc.get("target"), str) or not doc["target"]:
        r.fail("target = \"...\" is required: an .fmu, .ssd or .ssp beside the case, an FMU in --fmus, or the "
               "name of a wavecat FMU or shipped system", *(("target",) if "target" in doc else ()))  # fmt: skip
    variables = doc.get("variables")
    if (not isinstance(variables, list) or not variables or not all(isinstance(v, str) and v for v in variables)
            or len(set(variables)) != len(variables)):  # fmt: skip
        r.fail("variables = [...] must list the compared variables, each once",
               *(("variables",) * ("variables" in doc)))  # fmt: skip
    timeout = r.number(doc.get("timeout", DEFAULT_TIMEOUT), "timeout", "timeout", positive=True)
    base = _rule(r, doc.get("rule", {}), None, ("rule",), (start, stop))
    rules = {v: base for v in variables}
    extra = doc.get("rules", {})
    if not isinstance(extra, dict):
        r.fail('rules must be a table of tables, [rules."VARIABLE"]', "rules")
    for var, table in extra.items():
        if var not in variables:
            r.fail(f"rules.{var}: {var!r} is not one of the case's variables", "rules", var)
        rules[var] = _rule(r, table, base, ("rules", var), (start, stop))
    inputs = case_folder / f"{name}_in.csv"
    target = resolve_target(r, doc["target"], case_folder, fmus)
    values = doc.get("start_values", {})
    if not isinstance(values, dict):
        r.fail("start_values must be a table", "start_values")
    case = Case(
        name=name,
        folder=case_folder,
        target=target,
        variables=tuple(variables),
        start_time=start,
        stop_time=stop,
        output_interval=opt["StepSize"],
        rel_tol=opt.get("RelTol", DEFAULT_REL_TOL),
        rules=rules,
        timeout=timeout,
        inputs=inputs if inputs.is_file() else None,
        description=str(doc.get("description", "")),
        fmus=Path(fmus).resolve() if fmus else None,
    )
    if target.kind == "fmu":
        case = check_fmu(r, case, doc, values)
    else:
        case = check_system(r, case, doc, values)
    if need_reference:
        read_csv_checked(case.reference, case.variables)
    return case
