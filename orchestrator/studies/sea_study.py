"""One sea state met at a speed and heading, co-simulated: passive vs LQR by plain RMS, ISO 2631-1 comfort and the
time in the air (the rows of `wavecat seastate`, `wavecat actuators` and the operability and headings studies).

`seastate_study` co-simulates ``passive_comfort.ssd`` and ``semi_active_comfort.ssd`` (wave, pontoon,
vessel, (controller,) and the ComfortMeter FMU on the cabin acceleration) in one irregular sea
(`wavecat.waves.SpectralSea`: a sea state code at full scale, Froude-scaled to the model), with
the same wave record for every run, three times: passive, the LQR with the paper's weights, and
the LQR with the project's co-simulated GA optimum (`wavecat.presets.TUNED_WEIGHTS`). For each it
reports the plain RMS of the paper's indicators (model scale), the ISO 2631-1 measures at full
scale (from the ComfortMeter's weighted outputs after the transient, `wavecat.indicators`), how
often and how long the pontoon is past its contact with the water (zu - w above its static
deflection), and the result's validity (`wavecat.indicators.validity`: where the run leaves the
model that made it). ``water`` chooses the water under the pontoon: ``linear``, the paper's
spring (bilateral: past the contact it pulls), or ``floating`` (`wavecat.pontoon.WaterPontoon`:
buoyancy that only pushes, radiation, diffraction, water entry; past the contact the pontoon flies).
Its tables and files are `seastate_tables`'; the command is `seastate.run_seastate`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from wavecat import indicators
from wavecat.analysis import RmsResult, after_transient
from wavecat.craft import get_craft
from wavecat.indicators import AirTime, Comfort, Validity
from wavecat.params import G, InvalidValue, Scenario
from wavecat.presets import DEFAULT_PRESET, PRESETS, TUNED_WEIGHTS
from wavecat.spectra import KNOT
from wavecat.waves import SpectralSea

from ..cosim import CosimResult, RunFailed, simulate_system
from ..fmubuild import SYSTEMS_DIR
from . import options
from .loops import LoopPair
from .processes import map_tasks
from .roles import Roles, free_stroke, loop_contact, loop_rms
from .shipped_systems import merge_values, strut_actuator_values, system_name

__all__ = ["CRAFT_BASE_STEP", "MOTIONS", "SYSTEMS", "SeaStateRow", "SeaStateStudy", "clip_values", "comfort_pair",
           "dose_curve", "run_row", "sea_scale", "seastate_studies", "seastate_study",
           "study_loops"]  # fmt: skip

MOTIONS = ("heave", "pitch", "roll", "acc_centre", "acc_bow", "acc_seat")
"""The half and whole vessel's motions a row reports (the vessel FMU's outputs): heave [m], pitch and roll [rad],
the vertical acceleration at the centre, the bow and the crew seat [m/s²]."""


SYSTEMS = ("passive_comfort", "semi_active_comfort")
"""The pair of shipped systems the study runs for the quarter vessel (`comfort_pair`)."""


def comfort_pair(vessel: str = "quarter", feedback: str = "state", force_at: str = "pontoon") -> tuple[str, str]:
    """The shipped comfort systems of a vessel (`wavecat.vessels.KINDS`; the half and whole vessel's meter on the
    crew seat) whose controller feeds back `feedback` and puts its force at `force_at` (`system_name`)."""
    options.check(vessel=vessel, feedback=feedback, force_at=force_at)
    return (system_name(vessel, False, comfort=True),
            system_name(vessel, feedback=feedback, force_at=force_at, comfort=True))  # fmt: skip


CRAFT_BASE_STEP = 0.002
"""The base step of a full-scale craft's runs [s] (the controller keeps its 10 ms): its modes are sqrt(5)
slower than the model's, and on the 12 m craft in sea state 4 at 30 kn 2 ms gives the RMS cabin
acceleration and the MSDV of 1 ms within 0.2 % and the time in the air within 0.1 points (docs/seas.md)."""


class SeaStateRow(NamedTuple):
    """One suspension in the sea."""

    label: str  #: "passive", "LQR, paper's e", "LQR, GA optimum"
    e: tuple[float, float, float] | None  #: the LQR weights (None: passive)
    rms: RmsResult  #: plain RMS after the transient (model scale)
    comfort: Comfort  #: ISO 2631-1 at full scale, after the transient
    air: AirTime  #: time past the contact (in the air), after the transient
    validity: Validity  #: where the run leaves its model
    motions: dict[str, float] | None = None  #: the half and whole vessel: RMS of `MOTIONS` after the transient


class SeaStateStudy(NamedTuple):
    """Result of `seastate_study`."""

    code: int
    sea: SpectralSea
    scenario: Scenario
    stop_time: float  #: model-scale time co-simulated [s]
    transient: float  #: model-scale start left out [s]
    seed: int
    rows: list[SeaStateRow]
    runs: dict[str, CosimResult]  #: by row label
    water: str = "linear"  #: the water under the pontoon: linear (the paper's spring) or floating
    held: list | None = None  #: with operability: the speed each row's suspension holds (`operability.HeldSpeed`)
    roles: Roles | None = None  #: the semi-active system's components
    stops: str = "craft"  #: the struts' end stops: the craft's (`wavecat.craft.Craft.end_stops`) or none
    force_limit: float | None = None  #: the actuator's force limit [W, the weight on the pontoon]; None: none
    feedback: str = "state"  #: the controller's: the state (LQR) or the craft's sensors (LQG)
    force_at: str = "pontoon"  #: where the controller's force acts: the pontoon (the paper's) or the strut
    strut_actuator: str = "active"  #: the strut's actuator: active, or dissipative (a controllable damper)

    def column(self, what: str) -> str:
        """The record's column of the comfort meter's ``a_wk``, ``a_wf`` or of the acceleration it measures
        (``acc``)."""
        if self.roles is None or self.roles.comfort is None:
            raise ValueError(f"the study of sea state {self.code} has no comfort meter to read {what!r} from")
        return self.roles.comfort_input if what == "acc" else f"{self.roles.comfort}.{what}"

    def as_dict(self) -> dict[str, Any]:
        hs, tp, u = self.sea.model_scale
        return {
            "sea_state": self.code,
            "full_scale": {
                "Hs_m": self.sea.Hs,
                "Tp_s": self.sea.Tp,
                "speed_kn": self.sea.speed / KNOT,
                "heading_deg": self.sea.heading,
                "gamma": self.sea.gamma,
            },  # fmt: skip
            "scale": self.sea.scale,
            "model_scale": {"Hs_m": hs, "Tp_s": tp, "speed_m_s": u},
            "stop_time": self.stop_time,
            "transient": self.transient,
            "seed": self.seed,
            "water": self.water,
            "stops": self.stops,
            "force_limit": self.force_limit,
            "feedback": self.feedback,
            "force_at": self.force_at,
            "strut_actuator": self.strut_actuator,
            "rows": [
                {
                    "label": r.label,
                    "e": list(r.e) if r.e else None,
                    "rms": r.rms._asdict(),
                    "comfort": r.comfort._asdict(),
                    "air": r.air._asdict(),
                    "validity": r.validity.as_dict(),
                    "motions": r.motions,
                }
                for r in self.rows
            ],  # fmt: skip
            **({"operability": [h.as_dict() for h in self.held]} if self.held is not None else {}),
        }


def seastate_study(
    code: int = 4,
    *,
    speed_kn: float = 30.0,
    heading: float = 180.0,
    scale: float | None = None,
    scenario: Scenario | None = None,
    loops: LoopPair | None = None,
    stop_time: float = 300.0,
    transient: float = 10.0,
    seed: int = 1,
    weights: dict[str, tuple[float, float, float]] | None = None,
    water: str = "linear",
    stops: str = "craft",
    force_limit: float | None = None,
    strut_actuator: str = "active",
    workers: int = 1,
) -> SeaStateStudy:
    """Passive vs LQR in sea state `code` met at `speed_kn` (full scale) and `heading` [deg].

    Parameters
    ----------
    code : int
        Sea state code (`wavecat.spectra.SEA_STATES`).
    speed_kn, heading, scale
        Full-scale speed [kn], heading (180 head ... 0 following seas) and the Froude scale
        (default `wavecat.spectra.DEFAULT_SCALE`).
    scenario : Scenario, optional
        Vessel and LQR R (default: `paper-as-printed`).
    loops : LoopPair, optional
        The two comfort systems (default: the shipped ones).
    stop_time, transient : float
        Model-scale time co-simulated and left out at the start [s].
    weights : dict, optional
        The LQR rows: label -> (e1, e2, e3) (default: the paper's and the GA optimum).
    water : {"linear", "floating"}
        The pontoon on the water: the paper's linear spring, or floating (`wavecat.pontoon.WaterPontoon`).
    stops : {"craft", "none"}
        The struts' end stops: a full-scale craft's (`wavecat.craft.Craft.end_stops`; the paper's model has
        none), or none (eq 2's suspension, without end: as the linear model has it).
    force_limit : float, optional
        The actuator clips the controller's force at this fraction of the weight on the pontoon (default: no
        limit, the paper's force as the LQR asks for it).
    strut_actuator : {"active", "dissipative"}
        With the force in the strut: any force, or a controllable damper's (`shipped_systems.strut_actuator_values`).
    workers : int
        Local processes that co-simulate the rows side by side (`processes.map_tasks`; the result is the same).
    """
    return seastate_studies((code,), speed_kn=speed_kn, heading=heading, scale=scale, scenario=scenario, loops=loops,
                            stop_time=stop_time, transient=transient, seed=seed, weights=weights, water=water,
                            stops=stops, force_limit=force_limit, strut_actuator=strut_actuator,
                            workers=workers)[0]  # fmt: skip


def seastate_studies(codes: Sequence[int], *, speed_kn: float = 30.0, heading: float = 180.0,
                     scale: float | None = None, scenario: Scenario | None = None, loops: LoopPair | None = None,
                     stop_time: float = 300.0, transient: float = 10.0, seed: int = 1,
                     weights: dict[str, tuple[float, float, float]] | None = None, water: str = "linear",
                     stops: str = "craft", force_limit: float | None = None, strut_actuator: str = "active",
                     workers: int = 1) -> list[SeaStateStudy]:  # fmt: skip
    """`seastate_study` of each sea state of `codes` (its parameters), every row of every state one task of
    `workers` processes (`processes.map_tasks`): the studies are those of one state at a time, in order."""
    options.check(state=list(codes), stop_time=stop_time, transient=transient, speed_kn=speed_kn, heading=heading,
                  scale=scale, seed=seed, water=water, stops=stops, force_limit=force_limit,
                  strut_actuator=strut_actuator, workers=workers)  # fmt: skip
    sc = scenario if scenario is not None else PRESETS[DEFAULT_PRESET]
    craft = get_craft(sc.name)
    loops = loops if loops is not None else study_loops(SYSTEMS_DIR, sc.name)
    if weights is None and not loops.own_controller:  # a user's controller: one row, its own gains
        weights = {f"{loops.controller_name} (a user's controller)": sc.weights.e}
    if weights is None:
        law = "LQG" if loops.feedback == "output" else "LQR"  # output feedback: the LQR on the Kalman estimate
        weights = {f"{law}, paper's e": sc.weights.e}
        if sc.name in TUNED_WEIGHTS or craft is None:
            weights[f"{law}, GA optimum"] = TUNED_WEIGHTS.get(sc.name, TUNED_WEIGHTS[DEFAULT_PRESET])
    cases = [("passive", None)] + list(weights.items())
    seas = [SpectralSea.from_sea_state(int(code), speed=float(speed_kn) * KNOT, heading=float(heading),
                                       **sea_scale(sc.name, scale)) for code in codes]  # fmt: skip
    kw = {"loops": loops, "stop_time": stop_time, "transient": transient, "seed": seed, "water": water,
          "stops": stops, "force_limit": force_limit, "strut_actuator": strut_actuator}  # fmt: skip
    done = iter(map_tasks(_row_task, [(sea, sc, label, e, kw) for sea in seas for label, e in cases], workers))
    studies = []
    for code, sea in zip(codes, seas, strict=True):
        rows, runs = [], {}
        for label, _ in cases:
            row, runs[label] = next(done)
            rows.append(row)
        studies.append(SeaStateStudy(int(code), sea, sc, stop_time, transient, seed, rows, runs, water,
                                     roles=loops.roles(), stops=stops, force_limit=force_limit,
                                     feedback=loops.feedback, force_at=loops.force_at,
                                     strut_actuator=strut_actuator))  # fmt: skip
    return studies


def _row_task(task: tuple) -> tuple[SeaStateRow, CosimResult]:
    sea, scenario, label, e, kw = task
    return run_row(sea, scenario, label, e, **kw)


def study_loops(folder: Path, preset: str, vessel: str = "quarter", feedback: str = "state",
                force_at: str = "pontoon") -> LoopPair:  # fmt: skip
    """The comfort systems of `folder` for `preset`, `vessel`, the controller's `feedback` and `force_at`: as they
    are, or retimed to `CRAFT_BASE_STEP` for a craft."""
    craft = get_craft(preset) is not None
    return LoopPair.read(folder, names=comfort_pair(vessel, feedback, force_at),
                         base_step=CRAFT_BASE_STEP if craft else None)  # fmt: skip


def clip_values(scenario: Scenario, force_limit: float) -> dict[str, Any]:
    """The controller's start values of a force clipped at `force_limit` times the weight on the pontoon."""
    weight = (scenario.vessel.ms + scenario.vessel.mu) * G
    return {"saturate": True, "force_limit": force_limit * weight}


def run_row(sea: SpectralSea, scenario: Scenario, label: str, e: tuple[float, float, float] | None, *, loops: LoopPair,
            stop_time: float, transient: float, seed: int, water: str,
            stops: str = "craft", force_limit: float | None = None,
            strut_actuator: str = "active") -> tuple[SeaStateRow, CosimResult]:  # fmt: skip
    """One suspension (passive: `e` None; else the LQR of weights `e`) of `scenario` in `sea`: its row and run.

    A full-scale craft (`wavecat.craft.CRAFTS`) stands on its own pontoon (radius, half length, weight,
    water: `shipped_systems.components`), whose radiation table `wavecat.hydro_bem` made for it.
    """
    craft = get_craft(scenario.name)
    weight = (scenario.vessel.ms + scenario.vessel.mu) * G
    # past it: the spring pulls, or the pontoon is in the air
    threshold = indicators.contact_threshold(scenario.vessel, water, craft.section() if craft is not None else None)
    pontoon = {"mode": water} if water != "linear" else {}  # a craft's own pontoon: `shipped_systems.components`
    controlled = e is not None
    tuned = scenario.replace(e1=e[0], e2=e[1], e3=e[2]) if controlled else scenario
    system, roles = loops.system(controlled), loops.roles(controlled)
    overrides = {"pontoon": pontoon} if pontoon else {}
    if stops == "none" and craft is not None:  # the craft's struts without their end stops
        overrides[roles.vessel] = {"end_stops": False}
    if controlled and force_limit is not None:
        overrides[roles.controller] = clip_values(scenario, force_limit)
    if controlled:
        overrides = merge_values(overrides, strut_actuator_values(strut_actuator, loops.force_at))
    values = loops.start_values(tuned, controlled, seed=seed, sea=sea, overrides=overrides or None)
    r = simulate_system(system, stop_time=stop_time, start_values=values)
    if r.error:
        raise RunFailed(f"{system.name} ({label})", r.error)
    d = r.data
    keep = after_transient(d["time"], transient)
    h_full = system.base_step * sea.time_scale
    meter = roles.comfort
    comfort = indicators.weighted_comfort(d[f"{meter}.a_wk"][keep], d[f"{meter}.a_wf"][keep], h_full)
    air, valid = loop_contact(d, roles, transient, threshold, weight, comfort.msi, unilateral=water == "floating",
                              stroke=free_stroke(system, roles, values), crest=comfort.crest)  # fmt: skip
    cols = {m: f"{roles.vessel}.{m}" for m in MOTIONS if f"{roles.vessel}.{m}" in d.dtype.names}
    motions = (
        {m: float(np.sqrt(np.mean(d[c][keep] ** 2))) for m, c in cols.items()} if roles.kind != "quarter" else None
    )
    row = SeaStateRow(label, tuple(e) if controlled else None, loop_rms(d, roles, transient), comfort, air, valid,
                      motions)  # fmt: skip
    return row, r


def sea_scale(preset: str, scale: float | None) -> dict[str, float]:
    """The sea's Froude scale and pontoon length for `preset`: the paper's model meets the sea at 1:`scale`
    (default `DEFAULT_SCALE`); a full-scale craft (`wavecat.craft.CRAFTS`) at 1:1, on its half pontoon.

    Raises
    ------
    InvalidValue
        A scale other than 1 for a full-scale craft.
    """
    craft = get_craft(preset)
    if craft is None:
        return {} if scale is None else {"scale": float(scale)}
    if scale is not None and float(scale) != 1.0:
        raise InvalidValue("scale", scale, f"1 (or unset): the preset {preset} is a craft at full scale")
    return {"scale": 1.0, "length": craft.half_length}


def dose_curve(study: SeaStateStudy, label: str) -> tuple[np.ndarray, np.ndarray]:
    """The motion sickness dose of one suspension over the table's window: (full-scale time after the
    transient [s], MSDV so far [m/s^1.5]); it ends at the table's MSDV (the same sum)."""
    d = study.runs[label].data
    keep = after_transient(d["time"], study.transient)
    h_full = float(d["time"][1] - d["time"][0]) * study.sea.time_scale
    dose = np.sqrt(np.cumsum(d[study.column("a_wf")][keep] ** 2) * h_full)
    return (d["time"][keep] - study.transient) * study.sea.time_scale, dose
