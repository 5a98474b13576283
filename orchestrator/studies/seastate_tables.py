"""The sea-state study's tables in Markdown: one study (`seastate_markdown`), several (`sea_states_markdown`, the
README's), and the words every table's notes share (the water, the limits, the scale, the struts' stroke); and a
study's files (`write_seastate`: JSON, CSV, Markdown and three plots: the spectrum at encounter frequency, the
weighted vs the raw acceleration, and the MSDV over time)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from wavecat.craft import get_craft
from wavecat.indicators import EQ19, Comfort, Validity
from wavecat.spectra import KNOT

from .result import write_json
from .sea_study import MOTIONS, SeaStateStudy
from .units import UNITS, csv_record

__all__ = ["ROW_UNITS", "seastate_record", "write_seastate", "motions_markdown", "seastate_markdown",
           "sea_states_markdown", "scale_words", "stroke_words", "valid_cell", "WATER_WORDS",
           "LIMIT_WORDS"]  # fmt: skip


def motions_markdown(study: SeaStateStudy) -> str:
    """The half or whole vessel's motions per row (Markdown): RMS heave, pitch, roll and the vertical acceleration
    at the centre, the bow and the crew seat; '' for the quarter vessel."""
    rows = [r for r in study.rows if r.motions]
    if not rows:
        return ""
    names = [m for m in MOTIONS if m in rows[0].motions]
    head = {"heave": "heave [mm]", "pitch": "pitch [deg]", "roll": "roll [deg]", "acc_centre": "centre [m/s²]",
            "acc_bow": "bow [m/s²]", "acc_seat": "seat [m/s²]"}  # fmt: skip
    scale = {"heave": 1e3, "pitch": 180 / np.pi, "roll": 180 / np.pi}
    lines = ["| suspension | " + " | ".join(f"RMS {head[m]}" for m in names) + " |", "|---" * (len(names) + 1) + "|"]
    for r in rows:
        lines.append(f"| {r.label} | " + " | ".join(f"{r.motions[m] * scale.get(m, 1.0):.3g}" for m in names) + " |")
    return "\n".join(lines)


def seastate_markdown(study: SeaStateStudy) -> str:
    """The study's table (Markdown)."""
    s = study.sea
    head = (f"Sea state {study.code} (Hs {s.Hs:g} m, Tp {s.Tp:g} s) at {s.speed / KNOT:g} kn, heading "
            f"{s.heading:g}°, {scale_words(study)}; {WATER_WORDS[study.water]}")  # fmt: skip
    past = "in the air" if study.water == "floating" else "spring pulls"
    lines = [
        head,
        "",
        "| suspension | RMS zs'' [m/s²] | RMS zs−zu [mm] | RMS zu−w [mm] | a_w (Wk) [m/s²] | crest | VDV [m/s^1.75] "
        f"| MSDV [m/s^1.5] | MSI 2 h [%] | {past} [%] | take-offs | on stops [%] | RMS(zu−w) / x_s | RMS U / W "
        "| valid |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in study.rows:
        c, a, v = r.comfort, r.air, r.validity
        lines.append(f"| {r.label} | {r.rms.acc:.3g} | {1e3 * r.rms.travel:.3g} | {1e3 * r.rms.pontoon:.3g} "
                     f"| {c.wrms:.3g} | {c.crest:.3g} | {c.vdv:.3g} | {c.msdv:.3g} | {c.msi:.3g} "
                     f"| {100 * a.fraction:.2f} | {a.events} | {100 * v.on_stops:.1f} | {v.contact_ratio:.2f} "
                     f"| {v.force_ratio:.2f} | {valid_cell(v)} |")  # fmt: skip
    p = study.rows[0]
    kept = study.stop_time - study.transient
    what = "the draft" if study.water == "floating" else "the static deflection"
    model = f" ({kept:g} s at model scale)" if s.scale != 1.0 else ""
    lines += ["", f"Full-scale exposure of the doses: {p.comfort.duration:.0f} s{model}; MSI for "
              f"{p.comfort.exposure / 3600:g} h at the weighted RMS; {past}: zu − w above x_s = "
              f"{1e3 * p.air.static_deflection:.1f} mm ({what}); W the weight on the pontoon, U the force the LQR "
              f"asks for. {stroke_words(study)}"]  # fmt: skip
    motions = motions_markdown(study)
    if motions:
        lines += ["", f"The {study.roles.kind} vessel: RMS zs'', zs−zu and zu−w over its {len(study.roles.ends)} ends "
                  "(above each strut), a_w and the doses at the crew seat; its motions:", "", motions]  # fmt: skip
    problems = [f"- {r.label}: " + "; ".join(r.validity.problems) for r in study.rows if r.validity.problems]
    if problems:
        lines += ["", "Outside the model (`wavecat.indicators.validity`):", *problems]
    return "\n".join(lines)


WATER_WORDS = {
    "linear": "the paper's pontoon, a linear spring on the water (it pulls when the pontoon rises past its deflection)",
    "floating": "the floating pontoon: buoyancy that only pushes, radiation, diffraction, water entry (it flies past "
    "its draft)",
}


LIMIT_WORDS = {
    "linear": "x_s: the static deflection; W: the weight on the pontoon; U: the force the LQR asks for. valid: "
    "inside the model's limits (RMS(zu−w) < x_s / 3, the spring pulling < 1 % of the time, RMS U < W / 3, MSI < "
    "100 %, on the end stops, or past a stroke without them, < 1 % of the time, the crest factor ≤ 9; "
    "`wavecat.indicators.validity`).",
    "floating": "x_s: the draft (past it the pontoon is in the air); W: the weight on the pontoon; U: the force the "
    "LQR asks for. valid: inside the model's limits (take-offs in < 3 % of the cycles, RMS U < W / 3, MSI < 100 %, "
    "on the end stops, or past a stroke without them, < 1 % of the time, the crest factor ≤ 9; "
    "`wavecat.indicators.validity`).",
}


def scale_words(study: SeaStateStudy) -> str:
    """How the vessel meets the sea: the paper's model at Froude scale, or a craft at full scale."""
    craft = get_craft(study.scenario.name)
    if craft is not None:
        return (f"the {craft.length:g} m craft {study.scenario.name} at full scale: {craft.mass / 1000:.2f} t, "
                f"suspension mode {craft.suspension_hz:g} Hz")  # fmt: skip
    return f"{study.scenario.name}, full scale met at Froude scale 1:{study.sea.scale:g}"


def stroke_words(study: SeaStateStudy) -> str:
    """What the struts' stroke is: a full-scale craft's end stops (`wavecat.craft.Craft.end_stops`), or none."""
    craft = get_craft(study.scenario.name)
    actuator = ""
    if study.force_limit is not None:
        actuator = f" The actuator clips the controller's force at {study.force_limit:g} W."
    if study.feedback == "output":
        actuator += (" LQG: the LQR on the Kalman estimate from the craft's accelerometer, strut travel and pontoon "
                     "pressure (docs/control.md).")  # fmt: skip
    if study.force_at == "strut":
        actuator += " The controller's force acts in the strut, between cabin and pontoon (docs/control.md)"
        actuator += (", a controllable damper's: only where it takes energy out." if study.strut_actuator ==
                     "dissipative" else ".")  # fmt: skip
    if craft is None or study.stops == "none":
        return "The struts have no stroke (eq 2: no end stops)." + actuator
    stops = craft.end_stops()
    return (f"The struts: a stroke of ±{stops.stroke:.2f} m from the static position to end stops of "
            f"{craft.stop_ratio:g} ks with damping ratio {craft.stop_zeta:g} (`wavecat.stops`); on stops: the share "
            "of the time a strut is on one (the worst strut)." + actuator)  # fmt: skip


def valid_cell(v: Validity) -> str:
    """The table's validity cell: yes, or no and the limits that fail, a word each (`Validity.words`)."""
    return "yes" if v.ok else "**no**: " + v.words


def sea_states_markdown(studies: list[SeaStateStudy]) -> str:
    """One table of several sea states (the README's): per state and suspension the plain and ISO 2631-1 figures."""
    first = studies[0]
    lines = [
        "| sea state (Hs, Tp) | suspension | RMS zs'' [m/s²] | a_w (Wk) [m/s²] | VDV [m/s^1.75] | MSDV [m/s^1.5] "
        f"| MSI 2 h [%] | {'in the air' if first.water == 'floating' else 'spring pulls'} [%] | take-offs "
        "| RMS zs−zu [mm] | on stops [%] | RMS(zu−w) / x_s | RMS U / W | valid |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for st in studies:
        for r in st.rows:
            c, v = r.comfort, r.validity
            lines.append(f"| {st.code} ({st.sea.Hs:g} m, {st.sea.Tp:g} s) | {r.label} | {r.rms.acc:.3g} | {c.wrms:.3g} "
                         f"| {c.vdv:.3g} | {c.msdv:.3g} | {c.msi:.3g} | {100 * r.air.fraction:.1f} "
                         f"| {r.air.events} | {1e3 * r.rms.travel:.3g} | {100 * v.on_stops:.1f} "
                         f"| {v.contact_ratio:.2f} | {v.force_ratio:.2f} | {valid_cell(v)} |")  # fmt: skip
    s = first.sea
    if s.scale != 1.0:
        window = (f"{first.stop_time - first.transient:g} s of model time after a {first.transient:g} s transient "
                  f"({first.rows[0].comfort.duration:.0f} s at full scale)")  # fmt: skip
    else:
        window = f"{first.stop_time - first.transient:g} s after a {first.transient:g} s transient"
    craft = get_craft(first.scenario.name)
    if craft is not None:
        window += (f"; the LQR: its e with R = {first.scenario.weights.R:.3g} 1/N², for RMS U = "
                   f"{craft.force_budget:.2g} W in sea state {craft.design_state:g} at {craft.design_speed_kn:g} kn "
                   "(`wavecat.craft`)")  # fmt: skip
    lines += ["", f"At {s.speed / KNOT:g} kn, heading {s.heading:g}° ({scale_words(first)}), {window}, "
              f"wave seed {first.seed}; MSDV over that "
              f"time, MSI for 2 h at its weighted RMS. Water: {WATER_WORDS[first.water]}. {LIMIT_WORDS[first.water]} "
              f"{stroke_words(first)}"]  # fmt: skip
    return "\n".join(lines)


ROW_UNITS = {**{f"rms/{k}": UNITS[f"rms_{k}"] for k in (*EQ19, "U")},
             **{f"comfort/{f}": UNITS[f] for f in Comfort._fields},
             "air/fraction": "1", "air/events": "1", "air/static_deflection": "m",
             **{f"validity/{f}": UNITS.get(f, "1") for f in Validity._fields if f not in ("problems", "failed")},
             **{f"motions/{m}": UNITS[f"rms_{m}"] for m in MOTIONS}}  # fmt: skip
"""The units of a row of the JSON (`SeaStateStudy.as_dict`), by the path of each figure in the row (JSON Pointer's
``/`` between the keys)."""


def seastate_record(r) -> dict:
    """A row of the study for its CSV: SI values, keyed as `units.UNITS`."""
    v = r.validity
    return {"suspension": r.label, **{f"rms_{k}": x for k, x in zip((*EQ19, "U"), r.rms, strict=True)},
            **r.comfort._asdict(), "air": r.air.fraction, "air_events": r.air.events, "on_stops": v.on_stops,
            "past_stroke": v.past_stroke, "emergence": v.emergence, "contact_ratio": v.contact_ratio,
            "force_ratio": v.force_ratio, "peak_force_ratio": v.peak_force_ratio, "valid": int(v.ok),
            "problems": "; ".join(v.problems)}  # fmt: skip


def write_seastate(study: SeaStateStudy, out: Path, window: float = 10.0) -> dict[str, Path]:
    """JSON, CSV (per row), Markdown and the three plots into `out`."""
    from .plots import plot_seastate

    out.mkdir(parents=True, exist_ok=True)
    stem = f"seastate{study.code}_{study.sea.speed / KNOT:g}kn_{study.sea.heading:g}deg"
    paths = {"json": out / f"{stem}.json", "csv": out / f"{stem}.csv", "md": out / f"{stem}.md"}
    write_json(paths["json"], {**study.as_dict(), "units": ROW_UNITS})
    paths["md"].write_text(seastate_markdown(study) + "\n")
    records = [seastate_record(r) for r in study.rows]
    with paths["csv"].open("w", newline="") as fh:  # SI, each column's unit in its name (`units`)
        w = csv.DictWriter(fh, fieldnames=list(csv_record(records[0])))
        w.writeheader()
        w.writerows(csv_record(rec) for rec in records)
    paths.update(plot_seastate(study, out, stem, window=window))
    return paths
