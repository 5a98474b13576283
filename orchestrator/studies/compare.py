"""Passive vs semi-active co-simulation on the same wave (section 5, Figures 16-17).

`compare_systems` co-simulates ``passive.ssd`` and ``semi_active.ssd`` (a `LoopPair`) with a scenario's
parameters and the same wave seed (common random numbers), and returns the RMS of the three indicators after a
transient, the reductions, and beside them the two exact predictions:

- ``lyapunov``: the continuous model of eq (4) (`wavecat.analysis`);
- ``discrete``: the co-simulated loop itself, with its held force and sampled controller
  (`wavecat.sampled.CoupledLoop`). A long enough co-simulation converges to this value.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from wavecat import indicators
from wavecat.analysis import RmsResult, after_transient, analyze, reduction_pct
from wavecat.craft import get_craft
from wavecat.indicators import EQ19, INDICATORS, AirTime, Validity
from wavecat.params import G, Scenario
from wavecat.presets import DEFAULT_PRESET, PRESETS, REPORTED_REDUCTION_PCT, get_preset
from wavecat.waves import WaveModel

from ..cosim import CosimResult, RunFailed, simulate_system
from ..fmubuild import SYSTEMS_DIR
from . import options
from .loops import LoopPair
from .processes import map_tasks
from .result import StudyResult, write_json
from .roles import Roles, end_signals, free_stroke, loop_contact, loop_rms, pontoon_water
from .shipped_systems import WAVE_SEED, merge_values, strut_actuator_values, system_name

__all__ = [
    "Comparison",
    "signals",
    "indicator_series",
    "indicator_rms",
    "compare_systems",
    "pair_names",
    "write_comparison",
    "comparison_text",
    "run_compare",
]


class Comparison(NamedTuple):
    """Result of `compare_systems`."""

    preset: str
    schedule: str
    stop_time: float
    transient: float
    passive: RmsResult
    controlled: RmsResult
    reduction_pct: dict[str, float]
    lyapunov: dict[str, Any]  #: {"passive", "controlled", "reduction_pct"} of the continuous model
    discrete: dict[str, Any]  #: the same for the exact co-simulated loop
    runs: dict[str, CosimResult]  #: "passive", "controlled"
    e: tuple[float, float, float] = (math.nan, math.nan, math.nan)  #: the LQR weights of the controlled run
    sea: WaveModel | None = None  #: the wave (None: eq 3 of the scenario)
    air: dict[str, AirTime] | None = None  #: time in the air after the transient, "passive", "controlled"
    overrides: dict[str, dict[str, Any]] | None = None  #: start values set on the controlled system (--set)
    validity: dict[str, Validity] | None = None  #: where each run leaves its model, "passive", "controlled"
    roles: dict[str, Roles] | None = None  #: each run's components, "passive", "controlled" (None: the quarter
    #: loop's shipped names)
    seed: int = WAVE_SEED  #: the wave seed of both runs
    points: dict[str, dict[str, float]] | None = None  #: the half and whole vessel: per named point (centre, bow,
    #: seat) its RMS vertical acceleration, "passive", "controlled", "reduction_pct" and the continuous loop's
    #: "lyapunov_passive", "lyapunov_controlled", "lyapunov_reduction_pct"; None for the quarter vessel
    feedback: str = "state"  #: the controller's: "state" (the paper's LQR) or "output" (the sensors' LQG)
    force_at: str = "pontoon"  #: where the controller's force acts: "pontoon" (the paper's) or "strut"
    strut_actuator: str = "active"  #: the strut's actuator: "active" or "dissipative" (a controllable damper)
    controller: str = ""  #: a user's controller FMU's modelIdentifier ("" for wavecat's LQR)
    notes: tuple[str, ...] = ()  #: what the start values set leave unsaid (`system_commands.design_notes`)

    @property
    def kind(self) -> str:
        """The vessel of section 2.1 compared."""
        return "quarter" if self.roles is None else self.roles["controlled"].kind

    @property
    def weights_label(self) -> str:
        """'e = (e1, e2, e3)' to 4 digits, for titles: which weights the controlled run has, and any
        start value set beyond the scenario's ('pontoon.mode = gas')."""
        label = "e = (" + ", ".join(f"{x:.4g}" for x in self.e) + ")"
        return label + "".join(f", {c}.{v} = {x}" for c, vs in (self.overrides or {}).items() for v, x in vs.items())

    def as_dict(self) -> dict[str, Any]:
        def rms(r):
            return {"acc": r.acc, "travel": r.travel, "pontoon": r.pontoon, "U": r.U}

        return {
            "preset": self.preset,
            "e": list(self.e),
            "schedule": self.schedule,
            "stop_time": self.stop_time,
            "transient": self.transient,
            "passive": rms(self.passive),
            "controlled": rms(self.controlled),
            "reduction_pct": self.reduction_pct,
            "paper_reduction_pct": REPORTED_REDUCTION_PCT,
            "lyapunov": self.lyapunov,
            "discrete": self.discrete,
            "wall_seconds": {k: r.wall_seconds for k, r in self.runs.items()},
            "sea": None if self.sea is None else {"model": self.sea.kind, **self.sea.parameters()},
            "air": None if self.air is None else {k: a._asdict() for k, a in self.air.items()},
            "validity": None if self.validity is None else {k: v.as_dict() for k, v in self.validity.items()},
            "overrides": {c: dict(vs) for c, vs in (self.overrides or {}).items()},
            "vessel": self.kind,
            "points": self.points,
            "seed": self.seed,
            "feedback": self.feedback,
            "force_at": self.force_at,
            "strut_actuator": self.strut_actuator,
            "controller": self.controller or None,
            "notes": list(self.notes),
        }


def signals(data: np.ndarray, roles: Roles) -> dict[str, np.ndarray]:
    """The signals of a recorded co-simulation under the model's names (`wavecat.indicators`): the first end's of
    a loop of several (its leading end)."""
    return next(iter(end_signals(data, roles).values()))


def indicator_series(data: np.ndarray, roles: Roles) -> dict[str, np.ndarray]:
    """acc = zs'', travel = zs - zu, pontoon = zu - w, U from a recorded co-simulation (`signals`' end)."""
    return indicators.series(signals(data, roles))


def indicator_rms(data: np.ndarray, transient: float, roles: Roles) -> RmsResult:
    """RMS of acc, travel, pontoon and U over the samples at t >= transient of a co-simulation, over its ends
    (`roles.loop_rms`)."""
    return loop_rms(data, roles, transient)


def _pack(passive: RmsResult, controlled: RmsResult) -> dict[str, Any]:
    return {
        "passive": dict(zip(EQ19, passive.indicators().tolist(), strict=True)),
        "controlled": dict(zip(EQ19, controlled.indicators().tolist(), strict=True)),
        "reduction_pct": reduction_pct(passive, controlled),
    }


def compare_systems(
    scenario: Scenario | None = None,
    *,
    loops: LoopPair | None = None,
    name: str | None = None,
    stop_time: float = 300.0,
    transient: float = 5.0,
    schedule: str = "zero-delay",
    seed: int = WAVE_SEED,
    overrides: dict[str, dict[str, Any]] | None = None,
    passive_overrides: dict[str, dict[str, Any]] | None = None,
    sea: WaveModel | None = None,
    workers: int = 1,
) -> Comparison:
    """Co-simulate the passive and the semi-active system with `scenario`'s parameters on the same wave.

    Parameters
    ----------
    scenario : Scenario, optional
        Vessel, wave and LQR weights (default: the `paper-as-printed` preset). The exact
        predictions use the same scenario.
    loops : LoopPair, optional
        The two systems (default: the shipped ones, `LoopPair.read()`).
    name : str, optional
        Label of the result and its files (default: the scenario's name).
    seed : int
        The wave FMU's seed, the same for both runs (common random numbers).
    sea : WaveModel, optional
        The wave (default: eq 3 with the scenario's f0, G0, v); the exact predictions are of eq 3.
    overrides, passive_overrides : dict, optional
        Start values {component: {variable: value}} for both systems; `passive_overrides`, if
        given, replaces them for the passive one.
    workers : int
        Local processes that co-simulate the two systems side by side (`processes.map_tasks`; the same result).
    """
    options.check_window(transient, stop_time)
    options.check(workers=workers)
    sc = scenario if scenario is not None else PRESETS[DEFAULT_PRESET]
    loops = loops if loops is not None else LoopPair.read()
    runs: dict[str, CosimResult] = {}
    waters: dict[str, str] = {}
    started: dict[str, dict[str, dict[str, Any]]] = {}
    tasks = []
    for key, controlled in (("passive", False), ("controlled", True)):
        chosen = overrides if controlled or passive_overrides is None else passive_overrides
        values = started[key] = loops.start_values(sc, controlled, seed=seed, overrides=chosen, sea=sea)
        system = loops.system(controlled)
        waters[key] = pontoon_water(system, loops.roles(controlled), values)
        tasks.append((system, stop_time, schedule, values))
    for key, run in zip(("passive", "controlled"), map_tasks(_simulate_task, tasks, workers), strict=True):
        runs[key] = run
        if run.error:
            raise RunFailed(run.system, run.error)
    roles = {"passive": loops.roles(False), "controlled": loops.roles(True)}
    damper = bool(started["controlled"].get(roles["controlled"].controller, {}).get("dissipative", False))
    passive, controlled = (indicator_rms(runs[k].data, transient, roles[k]) for k in ("passive", "controlled"))
    reductions = reduction_pct(passive, controlled)
    points = None
    if loops.kind == "quarter":
        a = analyze(sc, loops.force_at)
        pair = None if damper else loops.exact(sc, schedule)  # a damper's loop is not linear: no exact loop
        unknown = RmsResult(math.nan, math.nan, math.nan, math.nan)  # a user's controller: no LQR to predict
        continuous = _pack(a.passive, a.controlled if loops.own_controller else unknown)
        exact = None if pair is None else _pack(*pair)
    else:  # the half and whole vessel: the continuous loop with the ends' delays (their sampled loop is not modelled)
        continuous, exact = _pack(*loops.continuous(sc)), None
        points = _points(loops, sc, runs, roles, transient)
    weight = (sc.vessel.ms + sc.vessel.mu) * G
    craft = get_craft(sc.name)
    air, valid = {}, {}
    for k, r in runs.items():
        floating = waters[k] == "floating"
        threshold = indicators.contact_threshold(sc.vessel, "floating" if floating else "linear",
                                                 craft.section() if craft is not None else None)  # fmt: skip
        air[k], valid[k] = loop_contact(r.data, roles[k], transient, threshold, weight, unilateral=floating,
                                        stroke=free_stroke(loops.system(k == "controlled"), roles[k],
                                                           started[k]))  # fmt: skip
    return Comparison(name or sc.name, schedule, stop_time, transient, passive, controlled, reductions,
                      continuous, exact, runs, sc.weights.e, sea, air,
                      {c: dict(vs) for c, vs in (overrides or {}).items()}, valid, roles, int(seed),
                      points, loops.feedback, loops.force_at, "dissipative" if damper else "active",
                      "" if loops.own_controller else loops.controller_name)  # fmt: skip


def _simulate_task(task: tuple) -> CosimResult:
    system, stop_time, schedule, values = task
    return simulate_system(system, stop_time=stop_time, schedule=schedule, start_values=values)


def _points(loops: LoopPair, sc: Scenario, runs: dict[str, CosimResult], roles: dict[str, Roles],
            transient: float) -> dict[str, dict[str, float]]:  # fmt: skip
    """The half or whole vessel's named points (`LoopPair.vessel_model`): co-simulated RMS vertical acceleration,
    passive and controlled, its reduction, and the continuous loop's (`LoopPair.continuous_outputs`)."""
    model = loops.vessel_model(sc)
    exact = loops.continuous_outputs(sc)
    out = {}
    for p in model.points:
        rms = {}
        for k, r in runs.items():
            d = r.data
            column = f"{roles[k].vessel}.acc_{p.name}"
            rms[k] = float(np.sqrt(np.mean(d[column][after_transient(d["time"], transient)] ** 2)))
        lp, lc = exact[0][f"acc_{p.name}"], exact[1][f"acc_{p.name}"]
        out[p.name] = {"passive": rms["passive"], "controlled": rms["controlled"],
                       "reduction_pct": 100.0 * (1.0 - rms["controlled"] / rms["passive"]),
                       "lyapunov_passive": lp, "lyapunov_controlled": lc,
                       "lyapunov_reduction_pct": 100.0 * (1.0 - lc / lp)}  # fmt: skip
    return out


def write_comparison(cmp: Comparison, out: Path, window: float = 10.0) -> dict[str, Path]:
    """JSON, CSV (indicator time histories) and Figures 16-17 as PNG into `out`."""
    from .plots import plot_comparison_bars, plot_time_histories

    out.mkdir(parents=True, exist_ok=True)
    stem = f"compare_{cmp.preset}"
    paths = {
        "json": out / f"{stem}.json",
        "csv": out / f"{stem}.csv",
        "figure16": out / f"figure16_{cmp.preset}.png",
        "figure17": out / f"figure17_{cmp.preset}.png",
    }
    write_json(paths["json"], cmp.as_dict())
    p, c = (indicator_series(cmp.runs[k].data, (cmp.roles or {}).get(k)) for k in ("passive", "controlled"))
    with paths["csv"].open("w", newline="") as fh:
        w = csv.writer(fh)
        units = {k: INDICATORS[k].unit for k in (*EQ19, "U")}
        w.writerow(["time [s]", *(f"passive.{k} [{units[k]}]" for k in EQ19),
                    *(f"controlled.{k} [{units[k]}]" for k in EQ19), f"controlled.U [{units['U']}]"])  # fmt: skip
        for i in range(len(p["time"])):
            w.writerow([f"{p['time'][i]:.6f}", *(f"{p[k][i]:.9g}" for k in EQ19),
                        *(f"{c[k][i]:.9g}" for k in EQ19), f"{c['U'][i]:.9g}"])  # fmt: skip
    title = f"Figure 16 ({cmp.preset}, {cmp.weights_label}, co-simulation, {cmp.schedule})"
    plot_time_histories(p, c, paths["figure16"], window=(cmp.transient, cmp.transient + window), title=title)
    plot_comparison_bars(cmp, paths["figure17"])
    return paths


def _law(cmp: Comparison) -> str:
    return cmp.controller[:10] if cmp.controller else "LQR" if cmp.feedback == "state" else "LQG"


def comparison_text(cmp: Comparison) -> str:
    """The RMS table of a comparison beside the exact loop, Lyapunov and the paper (fixed width)."""
    fed = ", output feedback: the LQG on the craft's sensors" if cmp.feedback == "output" else ""
    fed = f", a user's controller {cmp.controller}" if cmp.controller else fed
    fed += ", the force in the strut" if cmp.force_at == "strut" else ""
    fed += " (a controllable damper: only energy out)" if cmp.strut_actuator == "dissipative" else ""
    lines = [f"Co-simulation {cmp.preset} ({cmp.schedule}{fed}, {cmp.stop_time:g} s, RMS after {cmp.transient:g} s):",
             f"{'indicator':34s} {'passive':>10s} {_law(cmp):>10s} "
             f"{'reduction':>10s} {'exact loop':>11s} "
             f"{'Lyapunov':>9s} {'paper':>7s}"]  # fmt: skip
    for key in EQ19:
        label = f"{INDICATORS[key].plain_label} [{INDICATORS[key].unit}]"
        loop = f"{cmp.discrete['reduction_pct'][key]:10.2f}%" if cmp.discrete is not None else f"{'n/a':>11s}"
        lyap = cmp.lyapunov["reduction_pct"][key]
        lyap = f"{lyap:8.2f}%" if math.isfinite(lyap) else f"{'n/a':>9s}"
        lines.append(f"{label:34s} {getattr(cmp.passive, key):10.4g} {getattr(cmp.controlled, key):10.4g}"
                     f" {cmp.reduction_pct[key]:9.2f}% {loop} {lyap} {REPORTED_REDUCTION_PCT[key]:6.2f}%")  # fmt: skip
    lines.append(f"{'control force U [N]':34s} {cmp.passive.U:10.4g} {cmp.controlled.U:10.4g}")
    if cmp.kind != "quarter":
        lines.append(f"the {cmp.kind} vessel: each indicator is the root mean square over its "
                     f"{len(cmp.roles['controlled'].ends)} ends; Lyapunov: the continuous loop under eq (3) with the "
                     "ends' delays and the MIMO LQR" + (" on the state (what the LQG would give if it knew it)"
                                                        if cmp.feedback == "output" else ""))  # fmt: skip
    if cmp.points:
        lines += ["", f"{'vertical acceleration [m/s2] at':34s} {'passive':>10s} {_law(cmp):>10s} {'reduction':>10s} "
                  f"{'Lyapunov':>22s}"]  # fmt: skip
        for name, p in cmp.points.items():
            lines.append(f"{name:34s} {p['passive']:10.4g} {p['controlled']:10.4g} {p['reduction_pct']:9.2f}% "
                         f"{p['lyapunov_passive']:6.4g} -> {p['lyapunov_controlled']:6.4g} "
                         f"{p['lyapunov_reduction_pct']:6.2f}%")  # fmt: skip
    lines += [f"note: {n}" for n in cmp.notes]
    return "\n".join(lines)


def pair_names(vessel: str, feedback: str = "state", force_at: str = "pontoon") -> tuple[str, str]:
    """The passive and the semi-active shipped system of a vessel (`wavecat.vessels.KINDS`) whose controller feeds
    back `feedback` and puts its force at `force_at` (`shipped_systems.system_name`)."""
    options.check(vessel=vessel, feedback=feedback, force_at=force_at)
    return (system_name(vessel, False), system_name(vessel, feedback=feedback, force_at=force_at))


def run_compare(*, preset: str = DEFAULT_PRESET, vessel: str = "quarter", feedback: str = "state",
                force_at: str = "pontoon", strut_actuator: str = "active", systems: Path | None = None,
                stop_time: float = 300.0, transient: float = 5.0, seed: int | None = None,
                set: Sequence[str] = (),  # noqa: A002
                schedule: str = "zero-delay", out: Path = Path("results"),
                workers: int = 1) -> StudyResult:  # fmt: skip
    """``wavecat compare``: passive vs semi-active co-simulated with a preset on one wave; JSON, CSV, Figures 16-17.

    Parameters
    ----------
    preset : str
    vessel : {"quarter", "half", "whole"}
        The vessel of section 2.1: which pair of systems of the folder (`pair_names`).
    feedback : {"state", "output"}
        The controller's: the whole state (the paper's) or the craft's sensors (``semi_active_output``).
    force_at : {"pontoon", "strut"}
        Where the controller's force acts: the pontoon's air (the paper's) or the strut (``semi_active_strut``).
    strut_actuator : {"active", "dissipative"}
        With the force in the strut: any force, or a controllable damper's (`shipped_systems.strut_actuator_values`).
    systems : path, optional
        Folder with the pair (default: the shipped ones).
    stop_time, transient : float
        Co-simulated time and the start left out of the RMS [s].
    seed : int, optional
        The wave seed (default: the systems').
    set : sequence of str
        ``COMPONENT.VARIABLE=VALUE`` start values for both systems.
    schedule : str
    out : path
    workers : int
        Local processes: 2 co-simulate the passive and the semi-active system side by side (the same result).
    """
    from .system_commands import design_notes, start_values

    options.check(preset=preset, vessel=vessel, stop_time=stop_time, transient=transient, seed=seed, schedule=schedule,
                  strut_actuator=strut_actuator, workers=workers)  # fmt: skip
    damper = strut_actuator_values(strut_actuator, force_at)
    loops = LoopPair.read(systems or SYSTEMS_DIR, names=pair_names(vessel, feedback, force_at))
    given = start_values(loops.controlled, set, loops.roles())
    overrides = merge_values(damper, given)
    seeded = {} if seed is None else {"seed": seed}
    cmp = compare_systems(get_preset(preset), loops=loops, stop_time=stop_time, transient=transient,
                          schedule=schedule, overrides=overrides, workers=workers, **seeded)  # fmt: skip
    cmp = cmp._replace(notes=tuple(design_notes(loops.controlled, given, loops.roles())))
    paths = write_comparison(cmp, out)
    return StudyResult(cmp.as_dict(), comparison_text(cmp), paths, None, cmp)
