"""The open question of the paper's conclusion: how much does the lag of air-pressure control cost?

`actuator_lag_study` co-simulates the shipped systems (1 ms plant, 10 ms LQR controller) with the
pontoon as a gas spring (or linear), once passive and then with the LQR acting through the ideal
actuator (the paper) and through the pneumatic actuator of Figure 13 at several valve
conductances (ISO 6358 sonic conductance C: the flow capacity of the valve), all on the same
wave. For each setting it reports the three RMS reductions against the passive suspension, the
RMS of the demanded and the realised force, and the tracking error RMS(U_act - U_cmd) / RMS(U_cmd).

It runs on any loop (`wavecat.orchestrator.studies.roles`): on the half and whole vessel every end's
pontoon gets the actuator, the reductions are those of `roles.loop_rms`, and the forces' RMS and the
tracking error are taken over every end's samples together.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from wavecat.analysis import after_transient, reduction_pct
from wavecat.indicators import EQ19
from wavecat.params import Scenario
from wavecat.presets import DEFAULT_PRESET, PRESETS, get_preset

from ..cosim import RunFailed, Simulation
from ..fmubuild import SYSTEMS_DIR
from . import options
from .compare import pair_names
from .loops import LoopPair
from .processes import map_tasks
from .result import StudyResult, write_json
from .roles import Roles, loop_rms

__all__ = ["DEFAULT_CONDUCTANCES", "LagRow", "actuator_lag_study", "lag_markdown", "run_lag_study", "write_lag_study"]

DEFAULT_CONDUCTANCES = (3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8)
"""Valve sonic conductances [m^3/(s Pa)]: 300 down to 1 dm^3/(s bar)."""


def _forces(roles: Roles) -> list[tuple[str, str]]:
    """(demanded, realised) force columns of every end."""
    return [(cols["U"], f"{roles.pontoons[end]}.U_act") for end, cols in roles.columns.items()]


class LagRow(NamedTuple):
    """One actuator setting of the study."""

    actuator: str  #: "ideal" or "pneumatic"
    conductance: float  #: valve sonic conductance [m^3/(s Pa)] (nan for ideal)
    reduction_pct: dict[str, float]  #: acc, travel, pontoon vs passive
    rms_u_cmd: float  #: demanded force [N]
    rms_u_act: float  #: realised force [N]
    tracking: float  #: RMS(U_act - U_cmd) / RMS(U_cmd)


def actuator_lag_study(
    scenario: Scenario | None = None,
    conductances=DEFAULT_CONDUCTANCES,
    *,
    mode: str = "gas",
    loops: LoopPair | None = None,
    stop_time: float = 120.0,
    transient: float = 5.0,
    seed: int = 1,
    deadband: float = 0.0,
    workers: int = 1,
) -> dict[str, Any]:
    """Reductions vs valve conductance (see the module docstring); returns rows and the passive RMS.

    `scenario` (default: the `paper-as-printed` preset) gives the vessel, the wave and the LQR
    weights; `loops` the two systems (default: the shipped ones); `workers` local processes run the
    settings side by side (`processes.map_tasks`; the same result).
    """
    options.check(stop_time=stop_time, transient=transient, conductances=list(conductances), mode=mode,
                  deadband=deadband, seed=seed, workers=workers)  # fmt: skip
    sc = scenario if scenario is not None else PRESETS[DEFAULT_PRESET]
    loops = loops if loops is not None else LoopPair.read()
    mode_only = {"pontoon": {"mode": mode}}
    passive_roles, roles = loops.roles(False), loops.roles(True)
    forces = _forces(roles)
    settings = [("ideal", math.nan)] + [("pneumatic", float(c)) for c in conductances]
    runs = [("passive", False, loops.start_values(sc, False, seed=seed, overrides=mode_only))]
    for actuator, c in settings:
        pontoon = {"mode": mode, "actuator": actuator}
        if actuator == "pneumatic":
            pontoon.update(valve_conductance=c, valve_deadband=float(deadband))
        values = loops.start_values(sc, True, seed=seed, overrides={"pontoon": pontoon})
        runs.append((f"{actuator} (C = {c:g})", True, values))
    record = {False: passive_roles.record, True: [*roles.record, *(act for _, act in forces)]}
    size = math.ceil(len(runs) / workers)  # contiguous chunks, one per worker: each loads its systems once
    chunks = [(loops, record, stop_time, runs[i : i + size]) for i in range(0, len(runs), size)]
    results = [r for chunk in map_tasks(_runs_task, chunks, workers) for r in chunk]
    for (label, _, _), r in zip(runs, results, strict=True):
        if r.error:
            raise RunFailed(label, r.error)
    passive = loop_rms(results[0].data, passive_roles, transient)
    rows: list[LagRow] = []
    for (actuator, c), r in zip(settings, results[1:], strict=True):
        rms = loop_rms(r.data, roles, transient)
        keep = after_transient(r.data["time"], transient)
        u_cmd, u_act = (np.concatenate([r.data[f[i]][keep] for f in forces]) for i in (0, 1))
        ru = float(np.sqrt(np.mean(u_cmd**2)))
        rows.append(LagRow(actuator, c, reduction_pct(passive, rms), ru, float(np.sqrt(np.mean(u_act**2))),
                           float(np.sqrt(np.mean((u_act - u_cmd) ** 2))) / ru))  # fmt: skip
    return {"preset": sc.name, "vessel": roles.kind, "mode": mode, "stop_time": stop_time, "transient": transient,
            "seed": seed, "weights": list(sc.weights.e), "deadband": deadband,
            "passive": passive._asdict(), "rows": rows}  # fmt: skip


def _runs_task(task: tuple) -> list:
    """Runs of one chunk of the study in one process, each system loaded once (`Simulation`); it stops at the
    first run that fails (the caller says which)."""
    loops, record, stop_time, runs = task
    sims, out = {}, []
    try:
        for _, controlled, values in runs:
            if controlled not in sims:
                sims[controlled] = Simulation(loops.system(controlled), record=record[controlled])
            out.append(sims[controlled].run(stop_time=stop_time, start_values=values))
            if out[-1].error:
                break
    finally:
        for sim in sims.values():
            sim.close()
    return out


def lag_markdown(study: dict[str, Any]) -> str:
    """The study's table (Markdown)."""
    lines = [
        "| actuator | valve C [m³/(s·Pa)] | C [dm³/(s·bar)] | acc | travel | pontoon | RMS U_cmd [N] | RMS U_act [N] "
        "| tracking error |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in study["rows"]:
        c = "–" if r.actuator == "ideal" else f"{r.conductance:.0e}"
        cd = "–" if r.actuator == "ideal" else f"{r.conductance * 1e8:g}"
        red = r.reduction_pct
        cells = [r.actuator, c, cd, *(f"{red[k]:.2f} %" for k in EQ19), f"{r.rms_u_cmd:.1f}",
                 f"{r.rms_u_act:.1f}", f"{100 * r.tracking:.1f} %"]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_lag_study(study: dict[str, Any], out: Path) -> dict[str, Path]:
    """CSV, JSON, Markdown and the plot (reductions vs conductance) into `out`."""
    from .plots import plot_lag_study

    out.mkdir(parents=True, exist_ok=True)
    vessel = study.get("vessel", "quarter")
    stem = f"actuator_lag_{study['preset']}_{study['mode']}" + ("" if vessel == "quarter" else f"_{vessel}")
    paths = {k: out / f"{stem}.{k}" for k in ("csv", "json", "md")}
    paths["png"] = out / f"{stem}.png"
    with paths["csv"].open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["actuator", "conductance_m3_per_s_Pa", *(f"reduction_{k}_pct" for k in EQ19),
                    "rms_u_cmd_N", "rms_u_act_N", "tracking_error"])  # fmt: skip
        for r in study["rows"]:
            w.writerow([r.actuator, repr(r.conductance), *(f"{r.reduction_pct[k]:.6g}" for k in EQ19),
                        f"{r.rms_u_cmd:.6g}", f"{r.rms_u_act:.6g}", f"{r.tracking:.6g}"])  # fmt: skip
    d = {**study, "rows": [r._asdict() for r in study["rows"]]}
    write_json(paths["json"], d)
    paths["md"].write_text(lag_markdown(study) + "\n")
    plot_lag_study(study, paths["png"])
    return paths


def run_lag_study(*, preset: str = DEFAULT_PRESET, mode: str = "gas", conductances: Sequence[float] | None = None,
                  weights: Sequence[float] | None = None, deadband: float = 0.0, stop_time: float = 120.0,
                  seed: int = 1, vessel: str = "quarter", systems: Path | None = None,
                  out: Path = Path("results"), workers: int = 1) -> StudyResult:  # fmt: skip
    """``wavecat pontoon lag-study``: the reductions against the valve's conductance; table, CSV, JSON, plot in `out`.

    The transient left out of the RMS is 5 s, or a tenth of a shorter run.
    """
    options.check(preset=preset, mode=mode, conductances=conductances, weights=weights, deadband=deadband,
                  stop_time=stop_time, seed=seed, vessel=vessel, workers=workers)  # fmt: skip
    loops = LoopPair.read(systems or SYSTEMS_DIR, names=pair_names(vessel))
    sc = get_preset(preset)
    if weights:
        sc = sc.replace(e1=weights[0], e2=weights[1], e3=weights[2])
    study = actuator_lag_study(sc, tuple(conductances or DEFAULT_CONDUCTANCES), mode=mode, loops=loops,
                               stop_time=stop_time, transient=min(5.0, 0.1 * stop_time), seed=seed,
                               deadband=deadband, workers=workers)  # fmt: skip
    paths = write_lag_study(study, out)
    which = "" if vessel == "quarter" else f"{vessel} vessel, "
    head = (f"Actuator lag ({study['preset']}, {which}{study['mode']} pontoon, {study['stop_time']:g} s, wave seed "
            f"{study['seed']}): reductions vs passive")  # fmt: skip
    data = {"rows": [r._asdict() for r in study["rows"]]}
    return StudyResult(data, head + "\n" + lag_markdown(study), paths, None, study)
