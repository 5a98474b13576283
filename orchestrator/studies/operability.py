"""Operability: the highest speed each suspension holds in a sea state under a seakeeping criterion.

A crew slows down until the motions are bearable. `held_speeds` finds, for each suspension of a
sea-state study, the highest speed of a grid (`speed_grid`: 5 kn steps from the study's speed down to
5 kn) at which the co-simulated RMS cabin acceleration (the half and whole vessel's: at the crew seat,
`judged`) meets the criterion (default
`CRITERION` = 0.2 g, NORDFORSK 1987's limit for light manual work; 0.15 g heavy manual work,
0.10 g intellectual work, 0.05 g transit passengers). The linear model's RMS in the same wave
record (`wavecat.analysis.record_rms`, exact and instant) picks the first speed to co-simulate;
the co-simulations alone decide, stepping up while the criterion holds and down while it does not,
so the answer is the co-simulated one whatever the linear model says. Every speed co-simulated is
kept (`HeldSpeed.tried`), for the plot.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from wavecat.analysis import record_rms
from wavecat.indicators import criterion_words
from wavecat.lqr import lqr_gain
from wavecat.params import G, LqrWeights
from wavecat.plant import state_space
from wavecat.spectra import KNOT
from wavecat.vessel_analysis import mimo_lqr
from wavecat.vessel_analysis import record_rms as vessel_record_rms

__all__ = ["CRITERION", "speed_grid", "HeldSpeed", "held_speeds", "held_speeds_of", "operability_markdown",
           "plot_operability"]  # fmt: skip

CRITERION = 0.2 * G
"""RMS vertical acceleration a crew doing light manual work bears [m/s²]: 0.2 g (NORDFORSK 1987)."""
STEP_KN = 5.0
"""The speed grid's step [kn]."""


def speed_grid(top_kn: float) -> tuple[float, ...]:
    """The speeds that may be tried, from `top_kn` down to the lowest multiple of 5 kn above 0 [kn]."""
    n = int(np.floor(top_kn / STEP_KN + 1e-9))
    grid = [top_kn] + [STEP_KN * k for k in range(n, 0, -1) if STEP_KN * k < top_kn - 1e-9]
    return tuple(float(v) for v in grid)


class HeldSpeed(NamedTuple):
    """The speed one suspension holds in one sea state."""

    label: str  #: the suspension (a row of the study)
    speed_kn: float | None  #: the highest speed of the grid meeting the criterion; None: not even the lowest
    acc: float  #: RMS of the `judged` acceleration at that speed (at the lowest speed tried when None) [m/s²]
    tried: dict[float, float]  #: speed [kn] -> its co-simulated RMS [m/s²]
    linear: dict[float, float]  #: speed [kn] -> the linear model's RMS in the same record [m/s²]
    row: Any = None  #: the `SeaStateRow` at that speed (comfort, time in the air, validity)

    def as_dict(self) -> dict[str, Any]:
        r = self.row
        there = None if r is None else {"comfort": r.comfort._asdict(), "air": r.air._asdict(),
                                        "validity": r.validity.as_dict()}  # fmt: skip
        return {"label": self.label, "speed_kn": self.speed_kn, "acc": self.acc,
                "tried": {f"{k:g}": v for k, v in sorted(self.tried.items())},
                "linear": {f"{k:g}": v for k, v in sorted(self.linear.items())}, "there": there}  # fmt: skip


def held_speeds(study, *, criterion: float = CRITERION, loops=None, workers: int = 1) -> list[HeldSpeed]:
    """For each suspension of `study` (a `SeaStateStudy`, its speed the top of the grid): the speed it holds.

    The study's own rows are the runs at its speed; other speeds are co-simulated with the same
    scenario, sea state, heading, seed, water and times (`sea_study.run_row`); `workers` processes search
    the rows side by side (`held_speeds_of`).
    """
    return held_speeds_of([study], criterion=criterion, loops=loops, workers=workers)[0]


def held_speeds_of(studies, *, criterion: float = CRITERION, loops=None, workers: int = 1) -> list[list[HeldSpeed]]:
    """`held_speeds` of every study of `studies`, each row's search one task of `workers` processes
    (`processes.map_tasks`: each search is that row's alone, so the speeds do not depend on `workers`)."""
    from .loops import LoopPair
    from .processes import map_tasks
    from .sea_study import SYSTEMS

    loops = loops if loops is not None else LoopPair.read(names=SYSTEMS)
    light = [s._replace(runs={}) for s in studies]  # a task carries its study's rows, not its records
    done = iter(map_tasks(_held_task, [(s, i, criterion, loops) for s in light for i in range(len(s.rows))],
                          workers))  # fmt: skip
    return [[next(done) for _ in s.rows] for s in light]


def _held_task(task: tuple) -> HeldSpeed:
    """The speed one row of a study holds (`held_speeds`)."""
    from .sea_study import run_row

    study, i, criterion, loops = task
    row = study.rows[i]
    grid = speed_grid(study.sea.speed / KNOT)
    seas = {kn: dataclasses.replace(study.sea, speed=kn * KNOT) for kn in grid}
    linear_rms = _linear(study, loops)
    linear = {kn: linear_rms(sea, row.e) for kn, sea in seas.items()}
    rows = {grid[0]: row}

    def run(kn: float) -> float:
        rows[kn], _ = run_row(seas[kn], study.scenario, row.label, row.e, loops=loops,
                              stop_time=study.stop_time, transient=study.transient, seed=study.seed,
                              water=study.water, stops=study.stops, force_limit=study.force_limit,
                              strut_actuator=study.strut_actuator)  # fmt: skip
        return judged(rows[kn])

    held = _search(row.label, grid, linear, {grid[0]: judged(row)}, run, criterion)
    return held._replace(row=rows[held.speed_kn if held.speed_kn is not None else grid[-1]])


def judged(row) -> float:
    """The acceleration a row is judged by [m/s²]: the quarter vessel's cabin, the half and whole vessel's crew
    seat (where the crew is, and where NORDFORSK's criteria apply)."""
    return row.motions["acc_seat"] if row.motions else row.rms.acc


def _linear(study, loops):
    """sea, e -> the linear model's RMS of the judged acceleration in the study's record (`judged`)."""
    if loops.kind == "quarter":
        plant = state_space(study.scenario.vessel, study.scenario.wave, loops.force_at)

        def quarter(sea, e):
            K = None if e is None else lqr_gain(plant, _weights(study, e))
            _, w_e, amplitude, _ = sea.components_of(study.seed)
            return record_rms(plant, w_e, amplitude, K).acc

        return quarter
    model = loops.vessel_model(study.scenario)

    def vessel(sea, e):
        K = None if e is None else mimo_lqr(model, _weights(study, e), study.scenario.wave, loops.force_at).K
        return vessel_record_rms(model, sea, study.seed, K, loops.force_at)["acc_seat"]

    return vessel


def _weights(study, e) -> LqrWeights:
    return LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=study.scenario.weights.R)


def _search(label: str, grid, linear: dict, tried: dict, run, criterion: float) -> HeldSpeed:
    """The speed held on `grid` (fastest first): start where the linear model meets the criterion, then step
    by co-simulations (`run(kn)` -> RMS zs''), up while the criterion holds, down while it does not."""

    def acc(kn: float) -> float:
        if kn not in tried:
            tried[kn] = run(kn)
        return tried[kn]

    i = next((k for k, kn in enumerate(grid) if linear[kn] <= criterion), len(grid) - 1)
    if acc(grid[i]) <= criterion:  # step up (faster) while it holds
        while i > 0 and acc(grid[i - 1]) <= criterion:
            i -= 1
        held = grid[i]
    else:  # step down (slower) until it holds
        while i < len(grid) - 1 and acc(grid[i]) > criterion:
            i += 1
        held = grid[i] if acc(grid[i]) <= criterion else None
    at = held if held is not None else grid[-1]
    return HeldSpeed(label, held, tried[at], dict(tried), linear)


def operability_markdown(studies, criterion: float = CRITERION) -> str:
    """The table of the speeds held: per sea state and suspension."""
    from .seastate_tables import valid_cell

    quarter = studies[0].roles is None or studies[0].roles.kind == "quarter"
    acc, where = ("RMS zs''", "cabin") if quarter else ("RMS seat acc", "crew seat")
    lines = [
        f"| sea state (Hs, Tp) | suspension | speed held [kn] | {acc} there [m/s²] | MSI 2 h there [%] "
        f"| in the air there [%] | valid there | {acc} at {studies[0].sea.speed / KNOT:g} kn [m/s²] "
        "| speeds co-simulated [kn] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for st in studies:
        for h in st.held:
            speed = f"{h.speed_kn:g}" if h.speed_kn is not None else f"< {min(h.tried):g}"
            top = max(h.tried)
            r = h.row
            lines.append(
                f"| {st.code} ({st.sea.Hs:g} m, {st.sea.Tp:g} s) | {h.label} | {speed} | {h.acc:.3g} "
                f"| {r.comfort.msi:.3g} | {100 * r.air.fraction:.1f} | {valid_cell(r.validity)} "
                f"| {h.tried[top]:.3g} | {', '.join(f'{k:g}' for k in sorted(h.tried, reverse=True))} |"
            )
    grid = ", ".join(f"{k:g}" for k in speed_grid(studies[0].sea.speed / KNOT))
    lines += ["", f"Speed held: the highest of {grid} kn (there: at that speed, or at the lowest when none holds) "
              f"at which the co-simulated RMS {where} "
              f"acceleration is at most {criterion:.3g} m/s² "
              f"({criterion_words(criterion)}), same sea record, heading and "
              "water; `wavecat.orchestrator.studies.operability`."]  # fmt: skip
    return "\n".join(lines)


def plot_operability(studies, out, criterion: float = CRITERION):
    """RMS cabin acceleration vs speed, per sea state and suspension: co-simulated points, the linear model's
    curve, the criterion; the speed held marked (a hollow red star, and the limits in the legend, where that run is
    outside its model's validity). Returns the PNG's path."""
    from .plots import INVALID, invalid_words, plt

    path = out / "operability.png"
    fig, axes = plt.subplots(1, len(studies), figsize=(max(6.5, 4.2 * len(studies)), 4.4), sharey=True,
                             squeeze=False)  # fmt: skip
    for ax, st in zip(axes[0], studies, strict=True):
        for i, h in enumerate(st.held):
            c = f"C{i}"
            ks = sorted(h.linear)
            ax.plot(ks, [h.linear[k] for k in ks], color=c, ls=":", lw=1)
            kt = sorted(h.tried)
            held = f"{h.speed_kn:g} kn" if h.speed_kn is not None else "none"
            there = None if h.row is None else h.row.validity  # the run at the speed held (or the lowest tried)
            ax.plot(kt, [h.tried[k] for k in kt], "o-", color=c, label=f"{h.label}: {held}{invalid_words(there)}")
            if h.speed_kn is not None:  # a hollow star in red: that run is outside its model's validity
                bad = there is not None and not there.ok
                ax.plot([h.speed_kn], [h.acc], "*", ms=14, color=c, markerfacecolor="none" if bad else c,
                        markeredgecolor=INVALID if bad else c)  # fmt: skip
        ax.axhline(criterion, color="k", lw=1, ls="--")
        ax.set_title(f"sea state {st.code} (Hs {st.sea.Hs:g} m, Tp {st.sea.Tp:g} s)", fontsize=10)
        ax.set_xlabel(f"speed [kn], heading {st.sea.heading:g}°" + (" (head seas)" if st.sea.heading == 180 else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, title="speed held", title_fontsize=8)
    axes[0][0].set_ylabel("RMS cabin acceleration [m/s²]\n(points: co-simulated; dotted: linear model)")
    fig.suptitle(f"Operability: the speed held at RMS zs'' ≤ {criterion:.3g} m/s² (dashed)\n"
                 f"{criterion_words(criterion)}", fontsize=10)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
