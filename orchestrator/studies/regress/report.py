"""What a check tells: a line per case, JUnit XML for CI systems, and a report with plots.

- `verdict_line`: ``PASS name`` / ``FAIL name: variable: worst deviation at t, limit (rule)``.
- `write_junit`: one ``<testcase>`` per case and variable (``classname`` the case, ``name`` the
  variable), a ``<failure>`` whose message holds the worst deviation, its time and the limit; a case
  that did not run fails each of its variables with the reason. The Ant/Jenkins JUnit format that
  GitLab, GitHub (through a JUnit action) and Jenkins render.
- `write_report`: ``report.md`` (a table of every variable, the versions and the platform),
  ``report.json`` (the same for tools), and for every failing variable a PNG of the reference, the
  result, the band or funnel, and the deviation.
"""

from __future__ import annotations

import datetime
import math
import platform
import socket
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..result import write_json
from .rules import Outcome

__all__ = ["CaseVerdict", "VariableVerdict", "environment", "verdict_line", "write_junit", "write_report"]


class VariableVerdict(NamedTuple):
    variable: str
    rule: str  #: `Rule.describe`
    outcome: Outcome


class CaseVerdict(NamedTuple):
    """A case checked: its variables' verdicts, or the error that kept it from running."""

    name: str
    target: str
    seconds: float
    variables: list[VariableVerdict]
    error: str | None = None  #: the run failed, timed out, or its worker died
    all_variables: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.error is None and all(v.outcome.ok for v in self.variables)

    def failures(self) -> list[VariableVerdict]:
        return [v for v in self.variables if not v.outcome.ok]


def verdict_line(v: CaseVerdict) -> str:
    """One line: PASS or FAIL, the case, and for a failure its worst variable or the error."""
    if v.error is not None:
        return f"FAIL {v.name}: {v.error}"
    if v.ok:
        return f"PASS {v.name} ({len(v.variables)} variables, {v.seconds:.1f} s)"
    bad = v.failures()
    first = max(bad, key=lambda f: f.outcome.worst / f.outcome.limit if f.outcome.limit else math.inf)
    more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
    return f"FAIL {v.name}: {first.variable}: {first.outcome.message} [{first.rule.split(' ')[0]}]{more}"


def environment() -> dict[str, str]:
    """The versions and the platform a check ran on."""
    import fmpy

    import wavecat

    try:
        from importlib.metadata import version

        funnel = version("pyfunnel")
    except Exception:  # noqa: BLE001
        funnel = "not installed"
    return {"wavecat": wavecat.__version__, "fmpy": fmpy.__version__, "numpy": np.__version__, "pyfunnel": funnel,
            "python": sys.version.split()[0], "platform": platform.platform()}  # fmt: skip


def write_junit(path: Path, verdicts: Sequence[CaseVerdict], suite: str) -> Path:
    """JUnit XML of `verdicts` (a ``<testsuites>`` with one ``<testsuite>`` named `suite`)."""
    cases = []
    failures = 0
    for v in verdicts:
        names = [x.variable for x in v.variables] if v.error is None else list(v.all_variables)
        per = f"{v.seconds / max(1, len(names)):.3f}"
        for i, name in enumerate(names):
            tc = ET.Element("testcase", classname=v.name, name=name, time=per)
            if v.error is not None:  # a case that did not run: each of its variables fails with the reason
                f = ET.SubElement(tc, "failure", message=v.error, type="run")
                f.text = f"{v.name} ({v.target}) did not run: {v.error}"
            elif not v.variables[i].outcome.ok:
                x = v.variables[i]
                f = ET.SubElement(tc, "failure", message=x.outcome.message, type=x.rule.split(" ")[0])
                f.text = f"{v.name}.{name} against its reference, rule {x.rule}:\n{x.outcome.message}"
            failures += len(tc) > 0
            cases.append(tc)
    total = sum(v.seconds for v in verdicts)
    root = ET.Element("testsuites", name="wavecat regress", tests=str(len(cases)), failures=str(failures), errors="0",
                      time=f"{total:.3f}")  # fmt: skip
    ts = ET.SubElement(root, "testsuite", name=suite, tests=str(len(cases)), failures=str(failures), errors="0",
                       skipped="0", time=f"{total:.3f}", hostname=socket.gethostname(),
                       timestamp=datetime.datetime.now().replace(microsecond=0).isoformat())  # fmt: skip
    props = ET.SubElement(ts, "properties")
    for k, val in environment().items():
        ET.SubElement(props, "property", name=k, value=val)
    ts.extend(cases)
    ET.indent(root)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def _plot(case: str, var: str, ref: np.ndarray, data: np.ndarray | None, x: VariableVerdict, path: Path) -> Path:
    from ..plots import plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    t_ref, y_ref = ref["time"], ref[var]
    band = x.outcome.band
    if band is not None:
        a1.fill_between(band[0], band[1], band[2], color="C0", alpha=0.25, lw=0,
                        label="funnel" if x.rule.startswith("funnel") else "band")  # fmt: skip
    a1.plot(t_ref, y_ref, label="reference", lw=1.6, color="C0")
    if data is not None:
        a1.plot(data["time"], data[var], label="result", lw=1, color="C3")
        y_on_ref = np.interp(t_ref, data["time"], data[var])
        a2.plot(t_ref, y_on_ref - y_ref, color="C3", lw=1, label="result − reference")
        if band is not None:
            a2.fill_between(band[0], band[1] - y_ref, band[2] - y_ref, color="C0", alpha=0.25, lw=0,
                            label="allowed")  # fmt: skip
    if math.isfinite(x.outcome.at_time):
        a2.axvline(x.outcome.at_time, color="k", lw=0.8, ls=":", label="worst")
    a1.set_ylabel(var)
    a1.legend(fontsize=8)
    a2.set_ylabel("deviation")
    a2.set_xlabel("time [s]")
    a2.legend(fontsize=8)
    fig.suptitle(f"{case}: {var} — {x.rule}\n{x.outcome.message}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def write_report(folder: Path, verdicts: Sequence[CaseVerdict], data: dict[str, tuple[np.ndarray, np.ndarray | None]],
                 cases_folder: Path) -> dict[str, Path]:  # fmt: skip
    """``report.md``, ``report.json`` and a PNG per failing variable into `folder`; `data` maps a case to
    (reference, result)."""
    folder.mkdir(parents=True, exist_ok=True)
    env = environment()
    rows: list[dict[str, Any]] = []
    lines = [f"# wavecat regress: {cases_folder}", "",
             f"{sum(v.ok for v in verdicts)} of {len(verdicts)} cases pass "
             f"({datetime.datetime.now().replace(microsecond=0).isoformat()}).", "",
             "| " + " | ".join(f"{k} {val}" for k, val in env.items()) + " |", "|" + "---|" * len(env), "",
             "| case | variable | rule | result | worst deviation | at t [s] | limit | plot |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    written: dict[str, Path] = {}
    for v in verdicts:
        if v.error is not None:
            lines.append(f"| {v.name} | (all) | | **FAIL** | {v.error} | | | |")
            rows.append({"case": v.name, "target": v.target, "ok": False, "error": v.error, "seconds": v.seconds})
            continue
        ref, result = data[v.name]
        for x in v.variables:
            o = x.outcome
            plot = ""
            if not o.ok:
                png = _plot(v.name, x.variable, ref, result, x, folder / f"{_safe(v.name)}__{_safe(x.variable)}.png")
                written[f"{v.name}.{x.variable}"] = png
                plot = f"[plot]({png.name})"
            at = f"{o.at_time:g}" if math.isfinite(o.at_time) else ""
            lines.append(f"| {v.name} | {x.variable} | {x.rule} | {'pass' if o.ok else '**FAIL**'} | {o.worst:.3g} | "
                         f"{at} | {o.limit:.3g} | {plot} |")  # fmt: skip
            rows.append({"case": v.name, "target": v.target, "variable": x.variable, "rule": x.rule, "ok": o.ok,
                         "worst": o.worst if math.isfinite(o.worst) else None,
                         "at_time": o.at_time if math.isfinite(o.at_time) else None, "limit": o.limit,
                         "message": o.message, "seconds": v.seconds})  # fmt: skip
    md = folder / "report.md"
    md.write_text("\n".join(lines) + "\n")
    js = folder / "report.json"
    write_json(js, {"cases": str(cases_folder), "environment": env, "results": rows}, indent=1)
    return {"report": md, "report_json": js, **{f"plot {k}": p for k, p in written.items()}}
