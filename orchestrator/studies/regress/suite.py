"""``wavecat regress check`` and ``wavecat regress update``: a folder of cases against its references.

`run_check` reads and checks every case first (a malformed one stops everything before any run:
`MalformedCase`, exit 2), runs them (`runner.run_cases`: `workers` at once, each in its own process
with its own timeout), compares each variable by its rule (`rules.evaluate`), says a line per case
as it ends, and writes JUnit XML and a report with plots when asked. Any failing case: exit 1.

`run_update` runs the cases the same way and rewrites their ``<Name>_ref.csv``, after saying for
each whether it is new, unchanged (the file it would write is the one there, byte for byte) or
changed (how many variables, the worst change and where). ``dry_run`` writes nothing. A case whose
run fails keeps its reference.
"""

from __future__ import annotations

import math
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .. import options
from ..result import StudyResult
from .cases import Case, MalformedCase, read_cases, read_csv_checked
from .report import CaseVerdict, VariableVerdict, verdict_line, write_junit, write_report
from .rules import evaluate
from .runner import CaseRun, run_cases

__all__ = ["judge", "run_check", "run_update"]

Echo = Callable[[str], None]


def _say(line: str) -> None:
    print(line, flush=True)


def judge(run: CaseRun, reference: np.ndarray) -> CaseVerdict:
    """Every variable of a case's run against its reference, by its rule."""
    case = run.case
    if run.error is not None:
        return CaseVerdict(case.name, case.target.text, run.seconds, [], run.error, case.variables)
    out = []
    for var in case.variables:
        rule = case.rules[var]
        outcome = evaluate(rule, reference["time"], reference[var], run.data["time"], run.data[var], case.rel_tol)
        out.append(VariableVerdict(var, rule.describe(), outcome))
    return CaseVerdict(case.name, case.target.text, run.seconds, out, None, case.variables)


def _check_options(workers: int, junit: Path | None, report: Path | None) -> None:
    options.check(workers=workers)
    if junit is not None:
        from ..system_commands import check_output_file

        check_output_file(Path(junit), ".xml")
    if report is not None:
        options.check_folder(Path(report), "report")


def run_check(cases: Path, *, only: Sequence[str] | None = None, fmus: Path | None = None, workers: int = 1,
              junit: Path | None = None, report: Path | None = None, echo: Echo = _say) -> StudyResult:  # fmt: skip
    """Check every case of the folder `cases` against its reference (see the module docstring).

    Parameters
    ----------
    cases : Path
        A folder of cases (`cases.read_cases`).
    only : sequence of str, optional
        These cases only.
    fmus : Path, optional
        A folder of FMUs for targets named by name (and the shipped systems' components).
    workers : int
        Cases run at once, each in its own process.
    junit : Path, optional
        Write JUnit XML here.
    report : Path, optional
        Write report.md, report.json and a plot per failing variable into this folder.
    echo : callable
        Told one line per case as it ends (default: printed).

    Returns
    -------
    StudyResult
        `value` is the list of `CaseVerdict`; `error` names the failing cases.

    Raises
    ------
    MalformedCase
        A case that cannot run as written.
    """
    _check_options(workers, junit, report)
    found = read_cases(Path(cases), only, fmus, need_reference=True)
    refs = {c.name: read_csv_checked(c.reference, c.variables) for c in found}
    verdicts: dict[str, CaseVerdict] = {}
    results: dict[str, tuple[np.ndarray, np.ndarray | None]] = {}

    def done(run: CaseRun) -> None:
        v = judge(run, refs[run.case.name])
        verdicts[run.case.name] = v
        results[run.case.name] = (refs[run.case.name], run.data)
        echo(verdict_line(v))

    run_cases(found, workers, done)
    ordered = [verdicts[c.name] for c in found]
    files: dict[str, Path] = {}
    if junit is not None:
        files["junit"] = write_junit(Path(junit), ordered, suite=f"wavecat regress {Path(cases).name}")
    if report is not None:
        files.update(write_report(Path(report), ordered, results, Path(cases)))
    failed = [v.name for v in ordered if not v.ok]
    n_vars = sum(len(c.variables) for c in found)
    text = (f"regress: {len(found)} cases, {n_vars} variables: all pass" if not failed else
            f"regress: {len(failed)} of {len(found)} cases fail: {', '.join(failed)}")  # fmt: skip
    data = {
        "cases": str(cases),
        "passed": len(found) - len(failed),
        "failed": failed,
        "results": [
            {"case": v.name, "ok": v.ok, "error": v.error, "seconds": v.seconds,
             "variables": {x.variable: {"ok": x.outcome.ok, "rule": x.rule, "message": x.outcome.message}
                           for x in v.variables}}
            for v in ordered
        ],
    }  # fmt: skip
    if files:
        plots = sum(1 for k in files if k.startswith("plot "))
        shown = [str(p) for k, p in files.items() if not k.startswith("plot ")]
        text += "\nwrote " + ", ".join(shown) + (f" and {plots} plots of failing variables" if plots else "")
    error = f"{len(failed)} of {len(found)} cases fail: {', '.join(failed)}" if failed else None
    return StudyResult(data, text, files, error, ordered)


def _csv_bytes(data: np.ndarray) -> bytes:
    """What ``<Name>_ref.csv`` holds for `data` (fmpy's writer)."""
    from fmpy.util import write_csv

    with tempfile.TemporaryDirectory(prefix="wavecat-update-") as tmp:
        path = Path(tmp) / "ref.csv"
        write_csv(str(path), data)
        return path.read_bytes()


def _change(case: Case, new: np.ndarray, text: bytes) -> tuple[str, str]:
    """("new" | "unchanged" | "changed", what changed) of a case's reference."""
    if not case.reference.is_file():
        return "new", f"new reference: {len(new)} samples of {len(case.variables)} variables"
    if case.reference.read_bytes() == text:
        return "unchanged", "unchanged (byte for byte)"
    try:
        old = read_csv_checked(case.reference, case.variables)
    except MalformedCase as exc:
        return "changed", f"replaces a reference that does not read ({exc.message})"
    if len(old) != len(new) or not np.array_equal(old["time"], new["time"]):
        return "changed", f"another time grid: {len(new)} samples where the reference has {len(old)}"
    worst = (0.0, "", math.nan)
    changed = 0
    for var in case.variables:
        dev = np.abs(np.asarray(new[var], dtype=float) - old[var])
        if np.any(dev > 0):
            changed += 1
            i = int(np.argmax(dev))
            rel = dev[i] / (np.ptp(old[var]) or 1.0)
            if rel >= worst[0]:
                worst = (rel, f"{var} by {dev[i]:.3g}", float(old["time"][i]))
    if not changed:
        return "unchanged", "the same numbers, written anew"
    failing = [v for v in case.variables
               if not evaluate(case.rules[v], old["time"], old[v], new["time"], new[v], case.rel_tol).ok]  # fmt: skip
    verdict = f"check fails on {', '.join(failing)}" if failing else "check passes on the old reference"
    return "changed", (f"{changed} of {len(case.variables)} variables change; the most {worst[1]} at t = "
                       f"{worst[2]:g} s ({worst[0]:.3g} of its range); {verdict}")  # fmt: skip


def run_update(cases: Path, *, only: Sequence[str] | None = None, fmus: Path | None = None, workers: int = 1,
               dry_run: bool = False, echo: Echo = _say) -> StudyResult:  # fmt: skip
    """Recompute the cases and rewrite their references, after saying what changes (see the module docstring).

    Parameters are those of `run_check`, and `dry_run`: say what would change, write nothing.
    """
    options.check(workers=workers)
    found = read_cases(Path(cases), only, fmus, need_reference=False)
    planned: list[tuple[Case, bytes | None, str, str]] = []

    def done(run: CaseRun) -> None:
        if run.error is not None:
            planned.append((run.case, None, "failed", f"did not run, its reference stays: {run.error}"))
        else:
            text = _csv_bytes(run.data)
            planned.append((run.case, text, *_change(run.case, run.data, text)))
        case, _, status, what = planned[-1]
        echo(f"{status.upper():9s} {case.name}: {what}")

    run_cases(found, workers, done)
    written: dict[str, Path] = {}
    if not dry_run:
        for case, text, status, _ in planned:
            if text is not None and status != "unchanged":
                case.reference.write_bytes(text)
                written[case.name] = case.reference
    failed = [c.name for c, _, status, _ in planned if status == "failed"]
    counts = {s: sum(1 for p in planned if p[2] == s) for s in ("new", "changed", "unchanged", "failed")}
    summary = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
    text = f"regress update: {summary}" + (" (dry run: nothing written)" if dry_run else
                                           f"; wrote {len(written)} references" if written else "")  # fmt: skip
    data = {"cases": str(cases), "dry_run": dry_run, **counts,
            "changes": {c.name: {"status": status, "what": what} for c, _, status, what in planned}}  # fmt: skip
    error = f"{len(failed)} cases did not run: {', '.join(failed)}" if failed else None
    return StudyResult(data, text, written, error, planned)


def to_stderr(line: str) -> None:
    """`echo` for ``--json`` (stdout holds one JSON object)."""
    print(line, file=sys.stderr, flush=True)
