"""A craft in head, bow-quartering and beam seas: the half or whole vessel of section 2.1, the quarter vessel beside it.

`heading_studies` runs `sea_study.seastate_study` for every sea state and heading of the study (with
`operability`, also the speed each suspension holds, `operability.held_speeds`), for the vessel asked
for and, when that is the half or whole vessel, for the quarter vessel in the same seas (the figures the
suite gave before it had the others). The studies are independent: `workers` processes run them side
by side, each writing its own files (``<out>/<vessel>_<heading>deg/``), and the result does not depend
on how many ran at once (each run is deterministic). `headings_markdown` is the table a naval architect
reads (the README's: `make readme`): per sea state, heading and suspension the RMS heave, pitch and
roll, the vertical acceleration at the centre, the bow and the crew seat, the strut travel, MSI at the
seat, the speed held and the validity, and the quarter vessel's cabin acceleration, MSI and speed held
beside them. `plot_headings` draws the seat's acceleration against the heading.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

from wavecat.presets import DEFAULT_PRESET, PRESETS
from wavecat.spectra import HEADINGS, KNOT

from ..fmubuild import SYSTEMS_DIR
from .operability import CRITERION, judged
from .processes import map_tasks
from .result import StudyResult, write_json
from .units import csv_record, units_of

__all__ = ["HEADING_BEGIN", "HEADING_END", "HeadingStudies", "heading_studies", "headings_markdown",
           "plot_headings", "run_headings", "write_headings"]  # fmt: skip

HEADING_BEGIN = "<!-- wavecat seastate headings: begin (make readme writes this table) -->"
HEADING_END = "<!-- wavecat seastate headings: end -->"


class HeadingStudies(NamedTuple):
    """The studies of every (sea state, heading): the vessel's and, for the half and whole vessel, the quarter's."""

    vessel: str  #: quarter, half or whole
    studies: dict[tuple[int, float], Any]  #: (state, heading) -> `SeaStateStudy` of the vessel (its runs dropped)
    quarter: dict[tuple[int, float], Any]  #: the same for the quarter vessel ({} when the vessel is the quarter)
    criterion: float | None  #: the operability criterion [m/s²] (None: no speeds held)


def _one(task: tuple) -> Any:
    """One study in a worker: run it, write its files, return it without its records (they stay in the files).

    numpy's BLAS gets one thread (`processes.one_blas_thread`): the FMUs call it on small matrices every
    step, and an idle OpenBLAS pool per process spins on the cores the other workers need.
    """
    from .operability import held_speeds
    from .processes import one_blas_thread
    from .sea_study import seastate_study, study_loops
    from .seastate_tables import write_seastate

    vessel, code, heading, kw, operability, criterion, systems, out, control = task
    with one_blas_thread():
        loops = study_loops(Path(systems), kw["scenario"].name, vessel, *control)
        study = seastate_study(code, heading=heading, loops=loops, **kw)
        if operability:
            study = study._replace(held=held_speeds(study, criterion=criterion, loops=loops))
        write_seastate(study, Path(out) / f"{vessel}_{heading:g}deg")
    return study._replace(runs={})


def heading_studies(states: Sequence[int], headings: Sequence[float], *, vessel: str = "whole",
                    preset: str = "wamv-12m", water: str = "floating", speed_kn: float = 30.0,
                    stop_time: float = 200.0, transient: float = 10.0, seed: int = 1, scale: float | None = None,
                    operability: bool = True, criterion: float = CRITERION, systems: Path | None = None,
                    out: Path = Path("results"), workers: int = 1, stops: str = "craft", feedback: str = "state",
                    force_at: str = "pontoon", strut_actuator: str = "active",
                    force_limit: float | None = None) -> HeadingStudies:  # fmt: skip
    """Every (sea state, heading) of `vessel` and, for the half and whole vessel, of the quarter vessel, each with
    the controller `feedback`, `force_at`, `strut_actuator` and `force_limit` say (the half and whole vessel's at
    every end).

    Parameters as `seastate.run_seastate`'s; `workers` processes run the studies side by side.
    """
    kw = {"speed_kn": speed_kn, "scale": scale, "scenario": PRESETS[preset], "stop_time": stop_time,
          "transient": transient, "seed": seed, "water": water, "stops": stops, "force_limit": force_limit,
          "strut_actuator": strut_actuator}  # fmt: skip
    kinds = [vessel] if vessel == "quarter" else [vessel, "quarter"]
    keys = [(k, int(c), float(h)) for k in kinds for c in states for h in headings]
    control = (feedback, force_at)
    tasks = [(k, c, h, kw, operability, criterion, str(systems or SYSTEMS_DIR), str(out), control)
             for k, c, h in keys]  # fmt: skip
    done = map_tasks(_one, tasks, workers)
    found: dict[str, dict] = {k: {} for k in ("quarter", vessel)}
    for (k, c, h), study in zip(keys, done, strict=True):
        found[k][(c, h)] = study
    return HeadingStudies(vessel, found[vessel], found["quarter"] if vessel != "quarter" else {},
                          criterion if operability else None)  # fmt: skip


MOTION_CELLS = {
    "heave": ("heave [mm]", "{:.0f}", 1e3),
    "pitch": ("pitch [deg]", "{:.2f}", 180.0 / math.pi),
    "roll": ("roll [deg]", "{:.2f}", 180.0 / math.pi),
    "acc_centre": ("centre [m/s²]", "{:.2f}", 1.0),
    "acc_bow": ("bow [m/s²]", "{:.2f}", 1.0),
    "acc_seat": ("seat [m/s²]", "**{:.2f}**", 1.0),
}
"""The motions a row of the half or whole vessel shows: column, format, scale (`sea_study.MOTIONS`)."""


def _heading(h: float) -> str:
    name = next((n for n, deg in HEADINGS.items() if deg == float(h)), None)
    return f"{h:g}° ({name})" if name else f"{h:g}°"


def _held(h) -> str:
    if h is None:
        return "–"
    return f"{h.speed_kn:g}" if h.speed_kn is not None else "< " + f"{min(h.tried):g}"


def _rows(hs: HeadingStudies):
    """(state, heading, suspension label, the vessel's row, its held speed, the quarter's row, its held speed)."""
    for (code, heading), st in hs.studies.items():
        q = hs.quarter.get((code, heading))
        for i, r in enumerate(st.rows):
            held = st.held[i] if st.held is not None else None
            qr = q.rows[i] if q is not None else None
            qheld = q.held[i] if q is not None and q.held is not None else None
            yield code, heading, st, r, held, qr, qheld


def headings_markdown(hs: HeadingStudies) -> str:
    """The table of every sea state, heading and suspension (see the module docstring)."""
    from .seastate_tables import scale_words, stroke_words, valid_cell

    whole = hs.vessel != "quarter"
    head = ["sea state (Hs, Tp)", "heading", "suspension"]
    first = next(iter(hs.studies.values()))
    motions = [m for m in MOTION_CELLS if whole and m in first.rows[0].motions]  # the half vessel does not roll
    if whole:
        head += [MOTION_CELLS[m][0] for m in motions]
    else:
        head += ["cabin zs'' [m/s²]"]
    head += ["strut travel [mm]", "on stops [%]", "MSI 2 h [%]"]
    if hs.criterion is not None:
        head.append("speed held [kn]")
    head.append("valid")
    if whole:
        head += ["quarter: cabin [m/s²]", "quarter: MSI [%]"] + (["quarter: held [kn]"] if hs.criterion else [])
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for code, heading, st, r, held, qr, qheld in _rows(hs):
        cells = [f"{code} ({st.sea.Hs:g} m, {st.sea.Tp:g} s)", _heading(heading), r.label]
        if whole:
            cells += [MOTION_CELLS[m][1].format(r.motions[m] * MOTION_CELLS[m][2]) for m in motions]
        else:
            cells.append(f"**{r.rms.acc:.2f}**")
        cells += [f"{1e3 * r.rms.travel:.3g}", f"{100 * r.validity.on_stops:.1f}", f"{r.comfort.msi:.3g}"]
        if hs.criterion is not None:
            cells.append(_held(held))
        cells.append(valid_cell(r.validity))
        if whole:
            cells += [f"{qr.rms.acc:.2f}", f"{qr.comfort.msi:.3g}"] + ([_held(qheld)] if hs.criterion else [])
        lines.append("| " + " | ".join(cells) + " |")
    s = first.sea
    motions = (
        "heave, pitch and roll of the cabin at its centre of mass and the vertical acceleration at the centre, "
        "the bow and the crew seat (RMS); the strut travel RMS over the struts; "
        if whole
        else ""
    )
    note = (f"At {s.speed / KNOT:g} kn ({scale_words(first)}), {first.stop_time - first.transient:g} s after a "
            f"{first.transient:g} s transient, wave seed {first.seed}, the {first.water} water. The {hs.vessel} "
            f"vessel: {motions}MSI for 2 h at the {'seat' if whole else 'cabin'}'s Wf-weighted RMS. "
            f"{stroke_words(first)}")  # fmt: skip
    if hs.criterion is not None:
        note += (f" Speed held: the highest of the grid at which the RMS acceleration at the "
                 f"{'crew seat' if whole else 'cabin'} stays within {hs.criterion:.3g} m/s² "
                 f"({hs.criterion / 9.80665:.3g} g; `wavecat seastate --operability`).")  # fmt: skip
    if whole:
        note += (
            " The quarter vessel (eq 2, the cabin over one pontoon end) in the same seas is beside it: its "
            "cabin acceleration, MSI and speed held, the figures the suite gave before it had the whole vessel."
        )
    return "\n".join(lines) + "\n\n" + note


def plot_headings(hs: HeadingStudies, out: Path) -> Path:
    """RMS acceleration at the crew seat (the quarter vessel's cabin dashed) against the heading, a panel per sea
    state, a line per suspension; a red ring round a run outside its model's validity. Returns the PNG's path."""
    from .plots import INVALID, plt

    codes = sorted({c for c, _ in hs.studies})
    fig, axes = plt.subplots(1, len(codes), figsize=(4.2 * len(codes), 3.8), sharey=True, squeeze=False)
    for ax, code in zip(axes[0], codes, strict=True):
        ringed = False
        keys = sorted((k for k in hs.studies if k[0] == code), key=lambda k: -k[1])
        labels = [r.label for r in hs.studies[keys[0]].rows]
        for i, label in enumerate(labels):
            hd = [k[1] for k in keys]
            rows = [hs.studies[k].rows[i] for k in keys]
            ax.plot(hd, [judged(r) for r in rows], "o-", color=f"C{i}", label=f"{hs.vessel}: {label}")
            bad = [(h, judged(r)) for h, r in zip(hd, rows, strict=True) if not r.validity.ok]
            if bad:  # a red ring round every run outside its model's validity
                ax.plot(*zip(*bad, strict=True), "o", ms=11, markerfacecolor="none", markeredgecolor=INVALID,
                        markeredgewidth=1.5, label=None if ringed else "outside validity")  # fmt: skip
                ringed = True
            if hs.quarter:
                ax.plot(hd, [hs.quarter[k].rows[i].rms.acc for k in keys], "s--", color=f"C{i}", alpha=0.6,
                        label=f"quarter: {label}")  # fmt: skip
        if hs.criterion is not None:
            ax.axhline(hs.criterion, color="k", lw=0.8, ls=":", label="criterion")
        ax.set_xlabel("heading [deg] (180 head, 90 beam)")
        ax.set_title(f"sea state {code}")
        ax.invert_xaxis()
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("RMS vertical acceleration [m/s²]\n(seat; quarter vessel: cabin)")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    path = out / "headings.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_headings(hs: HeadingStudies, out: Path) -> dict[str, Path]:
    """The table (Markdown), its rows (CSV, JSON) and the plot into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    paths = {"table": out / "headings.md", "csv": out / "headings.csv", "json": out / "headings.json"}
    paths["table"].write_text(headings_markdown(hs) + "\n")
    records = []
    for code, heading, _st, r, held, qr, qheld in _rows(hs):
        records.append({"sea_state": code, "heading_deg": heading, "suspension": r.label, "vessel": hs.vessel,
                        **{f"rms_{k}": v for k, v in (r.motions or {}).items()}, "rms_acc": r.rms.acc,
                        "rms_travel": r.rms.travel, "on_stops": r.validity.on_stops, "rms_pontoon": r.rms.pontoon,
                        "msi": r.comfort.msi,
                        "wrms": r.comfort.wrms, "held_kn": None if held is None else held.speed_kn,
                        "valid": r.validity.ok, "problems": "; ".join(r.validity.problems),
                        "quarter_rms_acc": None if qr is None else qr.rms.acc,
                        "quarter_msi": None if qr is None else qr.comfort.msi,
                        "quarter_held_kn": None if qheld is None else qheld.speed_kn})  # fmt: skip
    with paths["csv"].open("w", newline="") as fh:  # SI, each column's unit in its name (`units`)
        w = csv.DictWriter(fh, fieldnames=list(csv_record(records[0])))
        w.writeheader()
        w.writerows(csv_record(rec) for rec in records)
    write_json(paths["json"], {"vessel": hs.vessel, "criterion": hs.criterion, "rows": records,
                               "units": {"criterion": "m/s2", **units_of(records[0])}}, indent=1)  # fmt: skip
    paths["png"] = plot_headings(hs, out)
    return paths


def run_headings(*, state: Sequence[int], headings: Sequence[float], speed_kn: float = 30.0,
                 scale: float | None = None, stop_time: float = 200.0, transient: float = 10.0, seed: int = 1,
                 systems: Path | None = None, out: Path = Path("results"), readme: Path | None = None,
                 water: str = "linear", preset: str = DEFAULT_PRESET, operability: bool = False,
                 criterion: float = CRITERION, vessel: str = "quarter", workers: int = 1,
                 stops: str = "craft", feedback: str = "state", force_at: str = "pontoon",
                 strut_actuator: str = "active", force_limit: float | None = None) -> StudyResult:  # fmt: skip
    """``wavecat seastate --heading H1 H2 ...``: `heading_studies`, their table, CSV, JSON and plot in `out` (with
    `readme`, the table also between that file's heading markers, `HEADING_BEGIN`)."""
    from .readme import read_readme, replace_block

    text = read_readme(readme, HEADING_BEGIN, HEADING_END, "seastate heading")
    hs = heading_studies(state, headings, vessel=vessel, preset=preset, water=water, speed_kn=speed_kn,
                         stop_time=stop_time, transient=transient, seed=seed, scale=scale, operability=operability,
                         criterion=criterion, systems=systems, out=out, workers=workers, stops=stops,
                         feedback=feedback, force_at=force_at, strut_actuator=strut_actuator,
                         force_limit=force_limit)  # fmt: skip
    paths = write_headings(hs, out)
    table = paths["table"].read_text()
    if text is not None:
        Path(readme).write_text(replace_block(text, table, HEADING_BEGIN, HEADING_END))
        paths["readme"] = Path(readme)
    data = json.loads(paths["json"].read_text())
    return StudyResult(data, table + "\nwrote " + ", ".join(str(p) for p in paths.values()), paths, None, hs)
