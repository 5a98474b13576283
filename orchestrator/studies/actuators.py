"""Where the controller's force acts and what its actuator can do, side by side: one table per craft and sea.

A designer's question (issue 32): what does a controller that I can build buy on my craft, and where should its
force act? `actuator_study` answers it for the controllers `CASES` names, in every sea state asked for, on one
wave record per state (common random numbers: every row meets the same sea):

- the force in the pontoon's air (the paper's) or in the suspension strut (`wavecat.plant.FORCE_AT`);
- fed back from the state (the paper's LQR) or from the craft's sensors through the Kalman filter (LQG);
- an active actuator or, in the strut, a controllable damper that only takes energy out (`wavecat.damper`);

each within the same force budget (`force_limit`, a share of the weight on the pontoon), with the weights e1, e2,
e3 tuned for it (`tuned_weights`: `make tune`, `actuator_tuning`, on another wave record) or, ``tuned=False``, the
preset's for every controller. Every row is one co-simulation of the shipped
comfort systems (`sea_study.run_row`); `workers` processes run them side by side, and the result does not
depend on how many did. `actuators_markdown` is the README's table (`make readme`).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

from wavecat.indicators import criterion_words
from wavecat.params import G, InvalidValue
from wavecat.presets import PRESETS
from wavecat.spectra import KNOT

from ..fmubuild import SYSTEMS_DIR
from . import options
from .operability import judged
from .processes import map_tasks
from .result import StudyResult, write_json
from .units import csv_record, units_of

__all__ = ["ACTUATORS_BEGIN", "ACTUATORS_END", "CASES", "Case", "ActuatorStudy", "actuator_study",
           "actuators_markdown", "run_actuators", "tuned_weights", "write_actuators", "TUNING", "TUNING_SEED",
           "case_key"]  # fmt: skip

ACTUATORS_BEGIN = "<!-- wavecat actuators: begin (make readme writes this table) -->"
ACTUATORS_END = "<!-- wavecat actuators: end -->"


class Case(NamedTuple):
    """One controller of the table."""

    label: str
    feedback: str  #: state or output (`wavecat.estimator.FEEDBACK`)
    force_at: str  #: pontoon or strut (`wavecat.plant.FORCE_AT`)
    strut_actuator: str = "active"  #: active or dissipative (`wavecat.damper.STRUT_ACTUATORS`)


CASES = (
    Case("LQR, force in the pontoon", "state", "pontoon"),
    Case("LQG, force in the pontoon", "output", "pontoon"),
    Case("LQR, force in the strut", "state", "strut"),
    Case("LQR, a damper in the strut", "state", "strut", "dissipative"),
    Case("LQG, force in the strut", "output", "strut"),
    Case("LQG, a damper in the strut", "output", "strut", "dissipative"),
)
"""The controllers of the table, after the passive suspension."""

PASSIVE = Case("passive", "state", "pontoon")

TUNING_SEED = 2
"""The wave record the weights are tuned on (the table's rows are on record 1)."""

TUNING: dict[str, Any] = {"state": 4, "speed_kn": 30.0, "heading": 180.0, "water": "floating", "force_limit": 1 / 3,
                          "stop_time": 55.0, "transient": 5.0, "population": 16, "generations": 6, "ga_seed": 0,
                          "objective": "wrms", "constraints": "craft", "space": "log10"}  # fmt: skip
"""How every case is tuned: its design sea (sea state 4 head on at 30 kn), the table's water and budget, a 50 s
window per candidate (55 s less 5 s of transient), 16 candidates over 6 generations (106 co-simulations, about
4 min per case on two cores) in the log10 space."""


def case_key(case) -> str:
    """The name of a case's weights in `tuned.py`: ``<feedback>-<force_at>-<strut_actuator>``."""
    return f"{case.feedback}-{case.force_at}-{case.strut_actuator}"


class ActuatorStudy(NamedTuple):
    """The rows of every sea state: (state, label) -> `sea_study.SeaStateRow`, and how they were run."""

    rows: dict[tuple[int, str], Any]
    settings: dict[str, Any]  #: preset, water, speed_kn, heading, force_limit, stop_time, transient, seed, ...
    held: dict[tuple[int, str], Any] | None = None  #: with operability: (state, label) -> `operability.HeldSpeed`


def _one(task: tuple) -> Any:
    """One row in a worker (numpy's BLAS on one thread, `processes.one_blas_thread`), and with operability
    the speed its suspension holds (`operability.held_speeds`, the row's study of one row)."""
    from wavecat.waves import SpectralSea

    from .operability import held_speeds
    from .processes import one_blas_thread
    from .sea_study import SeaStateStudy, run_row, sea_scale, study_loops

    case, code, s, systems, e = task
    scenario = PRESETS[s["preset"]]
    sea = SpectralSea.from_sea_state(code, speed=s["speed_kn"] * KNOT, heading=s["heading"],
                                     **sea_scale(s["preset"], None))  # fmt: skip
    controlled = case.label != PASSIVE.label
    with one_blas_thread():
        loops = study_loops(Path(systems), s["preset"], s.get("vessel", "quarter"), case.feedback, case.force_at)
        row, _ = run_row(sea, scenario, case.label, e if controlled else None, loops=loops,
                         stop_time=s["stop_time"], transient=s["transient"], seed=s["seed"], water=s["water"],
                         force_limit=s["force_limit"] if controlled else None,
                         strut_actuator=case.strut_actuator)  # fmt: skip
        if not s["operability"]:
            return row, None
        study = SeaStateStudy(code, sea, scenario, s["stop_time"], s["transient"], s["seed"], [row], {},
                              water=s["water"], force_limit=s["force_limit"] if controlled else None,
                              feedback=case.feedback, force_at=case.force_at,
                              strut_actuator=case.strut_actuator)  # fmt: skip
        return row, held_speeds(study, loops=loops)[0]


def actuator_study(states: Sequence[int], *, preset: str = "wamv-12m", water: str = "floating",
                   speed_kn: float = 30.0, heading: float = 180.0, force_limit: float | None = 1.0 / 3.0,
                   stop_time: float = 200.0, transient: float = 10.0, seed: int = 1, systems: Path | None = None,
                   workers: int = 1, cases: Sequence[Case] = CASES, tuned: bool = True,
                   operability: bool = False, vessel: str = "quarter") -> ActuatorStudy:  # fmt: skip
    """The passive suspension and every controller of `cases` in each sea state of `states` (see the module).

    `vessel`: the quarter vessel of eq (2), or the half or whole vessel with the controller's sensors and force at
    every end (judged at the crew seat); the whole vessel's controllers have the quarter's tuned weights (the same
    weight on each indicator's group: `wavecat.vessel_analysis.mimo_lqr`).
    """
    options.check(
        state=list(states),
        preset=preset,
        water=water,
        speed_kn=speed_kn,
        heading=heading,
        force_limit=force_limit,
        stop_time=stop_time,
        transient=transient,
        seed=seed,
        workers=workers,
        vessel=vessel,
    )
    options.check_window(transient, stop_time)
    settings = {"preset": preset, "water": water, "speed_kn": float(speed_kn), "heading": float(heading),
                "force_limit": force_limit, "stop_time": float(stop_time), "transient": float(transient),
                "seed": int(seed), "tuned": bool(tuned), "operability": bool(operability),
                "vessel": vessel}  # fmt: skip
    weights = {c.label: tuned_weights(preset, c) if tuned else PRESETS[preset].weights.e for c in cases}
    settings["weights"] = {label: list(e) for label, e in weights.items()}
    keys = [(int(c), case) for c in states for case in (PASSIVE, *cases)]
    tasks = [(case, c, settings, str(systems or SYSTEMS_DIR), weights.get(case.label)) for c, case in keys]
    done = map_tasks(_one, tasks, workers)
    rows = {(c, case.label): row for (c, case), (row, _) in zip(keys, done, strict=True)}
    held = {(c, case.label): h for (c, case), (_, h) in zip(keys, done, strict=True)} if operability else None
    return ActuatorStudy(rows, settings, held)


def tuned_weights(preset: str, case: Case) -> tuple[float, float, float]:
    """The weights `make tune` stored for `case` on `preset` (`tuned.py`, `actuator_tuning`)."""
    from .tuned import TUNED

    entry = TUNED.get(preset, {}).get("cases", {}).get(case_key(case))
    if entry is None:
        raise InvalidValue("preset", preset, "a preset with weights tuned for every controller (" +
                           ", ".join(TUNED) + "; make tune), or untuned")  # fmt: skip
    return tuple(float(x) for x in entry["e"])


def _where(study: ActuatorStudy) -> str:
    return "zs''" if study.settings.get("vessel", "quarter") == "quarter" else "at the seat"


def _cell(x: float, fmt: str) -> str:
    return "—" if not math.isfinite(x) else fmt.format(x)


def actuators_markdown(study: ActuatorStudy) -> str:
    """The table: per sea state and controller, the cabin's RMS acceleration, ISO 2631's weighted RMS and MSI, the
    travel, the time on the stops and in the air, the force, each against passive where it is a cut, and validity."""
    from .operability import CRITERION
    from .seastate_tables import valid_cell

    s = study.settings
    held_head = f" speed held at {CRITERION / G:.2g} g [kn] |" if study.held else ""
    limit = "no force limit" if s["force_limit"] is None else f"the force clipped at {s['force_limit']:.3g} W"
    vessel = s.get("vessel", "quarter")
    which = "" if vessel == "quarter" else f"the {vessel} vessel (the sensors and the force at every end), "
    lines = [f"{s['preset']}, {which}{s['water']} water, {s['speed_kn']:g} kn, heading {s['heading']:g}°, {limit}, "
             f"{_weights_words(s)}; {s['stop_time']:g} s per row, one wave record per sea state "
             "(`wavecat actuators`):", "",
             f"| sea state | suspension | RMS {_where(study)} [m/s²] | vs passive | a_w (Wk) [m/s²] | MSI 2 h [%] | "
             "RMS zs − zu [mm] | on stops [%] | in the air [%] | RMS U / W | valid |" + held_head,
             "|---|---|---|---|---|---|---|---|---|---|---|" + "---|" * bool(held_head)]  # fmt: skip
    states = sorted({c for c, _ in study.rows})
    for code in states:
        passive = study.rows[(code, PASSIVE.label)]
        for (c, label), r in study.rows.items():
            if c != code:
                continue
            acc = judged(r)
            cut = "" if label == PASSIVE.label else f"{100 * (acc / judged(passive) - 1):+.0f} %"
            lines.append(f"| {code} | {label} | {_cell(acc, '{:.2f}')} | {cut} | "
                         f"{_cell(r.comfort.wrms, '{:.2f}')} | {_cell(r.comfort.msi, '{:.1f}')} | "
                         f"{_cell(1e3 * r.rms.travel, '{:.0f}')} | {_cell(100 * r.validity.on_stops, '{:.1f}')} | "
                         f"{_cell(100 * r.air.fraction, '{:.1f}')} | {_cell(r.validity.force_ratio, '{:.2f}')} | "
                         f"{valid_cell(r.validity)} |"
                         + (f" {_held(study.held[(c, label)])} |" if held_head else ""))  # fmt: skip
    if held_head:
        lines += ["", f"Speed held: the highest of {s['speed_kn']:g} kn and below in 5 kn steps at which the "
                  f"co-simulated RMS {_where(study)} is at most {CRITERION:.3g} m/s² ({criterion_words(CRITERION)}), "
                  "on the same "
                  "record (`wavecat.orchestrator.studies.operability`)."]  # fmt: skip
    return "\n".join(lines)


def _held(h) -> str:
    return f"{h.speed_kn:g}" if h.speed_kn is not None else f"< {min(h.tried):g}"


def _weights_words(s: dict[str, Any]) -> str:
    if not s.get("tuned", False):
        return "the preset's weights e1, e2, e3 for every controller"
    return (f"each controller's weights tuned for it (`make tune`: the GA over co-simulations in sea state "
            f"{TUNING['state']} at {TUNING['speed_kn']:g} kn on wave record {TUNING_SEED}, for {TUNING['objective']} "
            f"at the seat, within the craft's force budget and stroke: docs/control.md)")  # fmt: skip


def _records(study: ActuatorStudy) -> list[dict[str, Any]]:
    out = []
    for (code, label), r in study.rows.items():
        case = next((c for c in CASES if c.label == label), PASSIVE)
        out.append({"sea_state": code, "suspension": label, "feedback": case.feedback if label != "passive" else None,
                    "force_at": case.force_at if label != "passive" else None,
                    "strut_actuator": case.strut_actuator if label != "passive" else None,
                    "weights": study.settings.get("weights", {}).get(label), "rms_acc": r.rms.acc,
                    "rms_travel": r.rms.travel, "rms_pontoon": r.rms.pontoon, "rms_U": r.rms.U,
                    "wrms": r.comfort.wrms, "msi": r.comfort.msi, "on_stops": r.validity.on_stops,
                    "air": r.air.fraction, "force_ratio": r.validity.force_ratio, "valid": r.validity.ok,
                    "problems": "; ".join(r.validity.problems),
                    **({} if study.held is None else
                       {"speed_held_kn": study.held[(code, label)].speed_kn})})  # fmt: skip
    return out


def write_actuators(study: ActuatorStudy, out: Path) -> dict[str, Path]:
    """The table (Markdown), its rows (CSV, JSON) and a bar plot of the cabin's acceleration into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    paths = {"table": out / "actuators.md", "csv": out / "actuators.csv", "json": out / "actuators.json",
             "png": out / "actuators.png"}  # fmt: skip
    paths["table"].write_text(actuators_markdown(study) + "\n")
    records = _records(study)
    with paths["csv"].open("w", newline="") as fh:  # SI, each column's unit in its name (`units`)
        w = csv.DictWriter(fh, fieldnames=list(csv_record(records[0])))
        w.writeheader()
        w.writerows(csv_record(rec) for rec in records)
    write_json(paths["json"], {"settings": study.settings, "rows": records, "units": units_of(records[0])}, indent=1)
    _plot(study, paths["png"])
    return paths


def _plot(study: ActuatorStudy, path: Path) -> None:
    from .plots import plt

    states = sorted({c for c, _ in study.rows})
    labels = [PASSIVE.label, *(c.label for c in CASES)]
    fig, ax = plt.subplots(figsize=(11, 4.5))
    width = 0.8 / len(labels)
    for i, label in enumerate(labels):
        rows = [study.rows.get((c, label)) for c in states]
        heights = [judged(r) if r is not None else math.nan for r in rows]
        bars = ax.bar([k + (i - (len(labels) - 1) / 2) * width for k in range(len(states))], heights, width,
                      label=label)  # fmt: skip
        for bar, r in zip(bars, rows, strict=True):
            if r is not None and not r.validity.ok:  # outside the model: hatched
                bar.set_hatch("//")
    from .operability import CRITERION

    ax.axhline(CRITERION, color="k", lw=1, ls="--", label=f"{criterion_words(CRITERION)}")
    ax.set_xticks(range(len(states)), [f"sea state {c}" for c in states])
    ax.set_ylabel(f"RMS cabin acceleration {_where(study)} [m/s²]")
    weights = "weights tuned per controller" if study.settings.get("tuned") else "the preset's weights"
    ax.set_title(f"{study.settings['preset']}: where the force acts, what the actuator can do ({weights}; hatched: "
                 "not valid)", fontsize=10)  # fmt: skip
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_actuators(*, preset: str = "wamv-12m", state: Sequence[int] = (4,), speed_kn: float = 30.0,
                  heading: float = 180.0, water: str = "floating", force_limit: float | None = 1.0 / 3.0,
                  stop_time: float = 200.0, transient: float = 10.0, seed: int = 1, systems: Path | None = None,
                  untuned: bool = False, operability: bool = False, workers: int = 1, out: Path = Path("results"),
                  readme: Path | None = None, vessel: str = "quarter") -> StudyResult:  # fmt: skip
    """``wavecat actuators``: `actuator_study`, its table, CSV, JSON and plot in `out` (with `readme`, the table also
    between that file's actuator markers, `ACTUATORS_BEGIN`)."""
    from .readme import read_readme, replace_block

    text = read_readme(readme, ACTUATORS_BEGIN, ACTUATORS_END, "actuator")
    study = actuator_study(state, preset=preset, water=water, speed_kn=speed_kn, heading=heading,
                           force_limit=force_limit, stop_time=stop_time, transient=transient, seed=seed,
                           systems=systems, workers=workers, tuned=not untuned, operability=operability,
                           vessel=vessel)  # fmt: skip
    paths = write_actuators(study, out)
    table = paths["table"].read_text()
    if text is not None:
        Path(readme).write_text(replace_block(text, table, ACTUATORS_BEGIN, ACTUATORS_END))
        paths["readme"] = Path(readme)
    data = json.loads(paths["json"].read_text())
    return StudyResult(data, table + "\nwrote " + ", ".join(str(p) for p in paths.values()), paths, None, study)
