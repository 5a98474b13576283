"""``wavecat seastate``: each sea state met at a speed and heading, passive vs LQR by plain RMS, ISO 2631-1 comfort and
the time in the air (`run_seastate`).

The rows are `sea_study`'s (one sea state co-simulated: the comfort systems on one wave record, the water under the
pontoon linear or floating, the validity of each run); their tables and files are `seastate_tables`'; with
``--operability`` the speed each suspension holds is `operability`'s, with several headings `headings` runs them all.
The table of all states goes into ``seastates.md`` and, with ``--readme``, between the README's seastate markers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from wavecat.presets import DEFAULT_PRESET, PRESETS

from ..fmubuild import SYSTEMS_DIR
from . import options
from .operability import CRITERION, held_speeds_of, operability_markdown, plot_operability
from .readme import read_readme, replace_block
from .result import StudyResult
from .sea_study import sea_scale, seastate_studies, study_loops
from .seastate_tables import sea_states_markdown, seastate_markdown, write_seastate
from .shipped_systems import strut_actuator_values

__all__ = ["README_BEGIN", "README_END", "run_seastate"]

README_BEGIN = "<!-- wavecat seastate: begin (make readme writes this table) -->"
README_END = "<!-- wavecat seastate: end -->"


def run_seastate(*, state: Sequence[int] = (4,), speed_kn: float = 30.0, headings: Sequence[float] = (180.0,),
                 scale: float | None = None, stop_time: float = 200.0, transient: float = 10.0, seed: int = 1,
                 systems: Path | None = None, out: Path = Path("results"), readme: Path | None = None,
                 water: str = "linear", preset: str = DEFAULT_PRESET, operability: bool = False,
                 criterion: float = CRITERION, vessel: str = "quarter", workers: int = 1,
                 stops: str = "craft", feedback: str = "state", force_at: str = "pontoon",
                 strut_actuator: str = "active", force_limit: float | None = None) -> StudyResult:  # fmt: skip
    """``wavecat seastate``: each sea state of `state` met at `speed_kn` and `heading`, passive vs LQR (plain RMS,
    ISO 2631-1, time in the air): per state a table, CSV, JSON and plots in `out`, and the table of all states
    (``seastates.md``; with `readme`, also between the seastate markers of that file).

    `preset`: the paper's model (met at Froude scale 1:`scale`, default 5) or a full-scale craft
    (``wamv-12m``, `wavecat.craft`: at 1:1). With `operability`, also the speed each suspension holds in
    each state under `criterion` (RMS zs'' [m/s²]; `operability.held_speeds`), a table and a plot.

    The JSON (`StudyResult.data`) is the study's `as_dict` for one state; for several, ``{"states": [...]}``,
    each with its own files. With several `headings`, `headings.run_headings` (every state in every heading,
    the half and whole vessel with the quarter beside it). `workers` local processes co-simulate the rows (and
    search the speeds held) side by side, the result the same (`processes.map_tasks`). `feedback`: the controller's,
    state (the paper's) or output (the LQG on the craft's sensors, at every end of the half and whole vessel, its
    filter designed for each sea's variance: `wavecat.estimator.design_wave`). `force_at`: where the controller's
    force acts, the pontoon (the paper's) or the strut.
    """
    options.check(state=list(state), speed_kn=speed_kn, headings=list(headings), scale=scale, stop_time=stop_time,
                  transient=transient, seed=seed, water=water, preset=preset, criterion=criterion,
                  vessel=vessel, workers=workers, stops=stops, feedback=feedback, force_at=force_at,
                  strut_actuator=strut_actuator, force_limit=force_limit)  # fmt: skip
    strut_actuator_values(strut_actuator, force_at)  # a damper needs the force in the strut: say so first
    sea_scale(preset, scale)  # a scale that does not fit the preset: say so before anything runs
    if len(headings) > 1:
        from .headings import run_headings

        return run_headings(state=state, speed_kn=speed_kn, headings=headings, scale=scale, stop_time=stop_time,
                            transient=transient, seed=seed, systems=systems, out=out, readme=readme, water=water,
                            preset=preset, operability=operability, criterion=criterion, vessel=vessel,
                            workers=workers, stops=stops, feedback=feedback, force_at=force_at,
                            strut_actuator=strut_actuator, force_limit=force_limit)  # fmt: skip
    heading = float(headings[0])
    text = read_readme(readme, README_BEGIN, README_END, "seastate")
    loops = study_loops(systems or SYSTEMS_DIR, preset, vessel, feedback, force_at)
    scenario = PRESETS[preset]
    files, parts, each = {}, [], []
    studies = seastate_studies(state, speed_kn=speed_kn, heading=heading, scale=scale, scenario=scenario,
                               loops=loops, stop_time=stop_time, transient=transient, seed=seed, water=water,
                               stops=stops, force_limit=force_limit, strut_actuator=strut_actuator,
                               workers=workers)  # fmt: skip
    if operability:
        held = held_speeds_of(studies, criterion=criterion, loops=loops, workers=workers)
        studies = [s._replace(held=h) for s, h in zip(studies, held, strict=True)]
    for code, study in zip(state, studies, strict=True):
        paths = write_seastate(study, out)
        files.update({f"{key}_{code}" if len(state) > 1 else key: p for key, p in paths.items()})
        each.append({**study.as_dict(), "files": {k: str(p) for k, p in paths.items()}})
        parts.append(seastate_markdown(study) + "\n\nwrote " + ", ".join(str(p) for p in paths.values()))
    table = sea_states_markdown(studies)
    if operability:
        table += "\n\n" + operability_markdown(studies, criterion)
        files["operability"] = plot_operability(studies, out, criterion)
    (out / "seastates.md").write_text(table + "\n")
    files["table"] = out / "seastates.md"
    if text is not None:
        Path(readme).write_text(replace_block(text, table, README_BEGIN, README_END))
        files["readme"] = Path(readme)
    if len(studies) > 1 or readme is not None or operability:
        also = f" and the table in {readme}" if readme is not None else ""
        parts.append(f"{table}\n\nwrote {files['table']}{also}")
    data = studies[0].as_dict() if len(studies) == 1 else {"states": each}
    return StudyResult(data, "\n\n".join(parts), files, None, studies)
