"""The fitness of eq (19) from co-simulations of the FMUs: the ``cosim`` backend of the GA.

Each evaluation is a co-simulation of the semi-active system of the chosen vessel (``semi_active.ssd``,
``half_semi_active.ssd`` or ``whole_semi_active.ssd``: the waves, pontoons, vessel and the LQR
controller FMU, whose e1, e2, e3 are set as parameters), as a user of FMI tools tunes a
controller. The loop's components are known by their roles (`wavecat.orchestrator.studies.roles`):
the indicators are those of `roles.loop_rms` (over the ends), the comfort objectives are measured
at `Roles.seat`, and the divergence watch looks at every end.

Every candidate sees the same wave (the wave FMU's seed is fixed: common random numbers), so the
differences between candidates are not drowned in sampling noise; the passive baseline is
co-simulated once, by the parent process, and handed to every worker. The systems are retimed
(`CosimSettings`): by default the wave, pontoon and vessel FMUs step at 5 ms and the controller at
10 ms (the shipped 10 ms controller), 50 s per candidate of which the first 2 s are discarded. A
candidate whose loop diverges is stopped when its states leave `wavecat.tuning.DIVERGENCE_BOUND`.
docs/ga.md gives the coupling bias of these steps and the statistical error of the reductions over
48 s. The ``analytic`` backend is `analytic_backend`: `wavecat.tuning.AnalyticFitness`, the exact
stationary RMS of eq (4), for the quarter vessel, `VesselAnalytic` for the half and whole;
`FitnessSpec` names either, and a worker builds it once (`evaluate_chunk`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from wavecat.analysis import RmsResult, after_transient, fitness
from wavecat.craft import CRAFTS, get_craft
from wavecat.design import DesignLimits, craft_limits
from wavecat.indicators import comfort, on_stops_share
from wavecat.params import InvalidValue, Scenario
from wavecat.spectra import DEFAULT_SCALE, KNOT, time_scale
from wavecat.tuning import (
    AnalyticFitness,
    Evaluation,
    divergence_time,
    diverging,
    failed_evaluation,
)
from wavecat.vessel_analysis import VesselFitness, group_rms
from wavecat.waves import SpectralSea

from ..cosim import MAX_BASE_STEPS, MAX_DECIMATION, MIN_BASE_STEP, RunFailed, Simulation, base_steps
from ..fmubuild import SYSTEMS_DIR
from . import options
from .compare import pair_names
from .loops import LoopPair
from .processes import one_blas_thread
from .roles import Roles, end_signals, loop_rms
from .shipped_systems import strut_actuator_values, vessel_model

__all__ = [
    "BACKENDS",
    "Baseline",
    "CosimFitness",
    "CosimSettings",
    "FitnessSpec",
    "VesselAnalytic",
    "analytic_backend",
    "design_limits",
    "on_stops",
    "close_backends",
    "cosim_baseline",
    "evaluate_chunk",
]

BACKENDS = options.OPTIONS["fitness"].valid
log = logging.getLogger("wavecat.optimize")


_ACTUATOR_VARIABLES = ("actuator", "valve_conductance", "valve_critical_ratio", "p_supply", "valve_deadband",
                       "gas_temperature")  # fmt: skip


@dataclass(frozen=True)
class CosimSettings:
    """How one candidate is co-simulated (the `cosim` backend)."""

    systems_dir: str = str(SYSTEMS_DIR)  #: folder with the vessel's passive and semi-active systems (`pair_names`)
    vessel: str = "quarter"  #: the vessel of section 2.1: quarter, half or whole
    base_step: float = 0.005  #: step of the wave, pontoon and vessel FMUs [s]
    controller_step: float = 0.01  #: step of the controller FMU [s]
    stop_time: float = 50.0  #: co-simulated time per candidate [s]
    transient: float = 2.0  #: start discarded from the RMS [s]
    wave_seed: int = 1  #: the wave FMU's seed, the same for every candidate
    schedule: str = "zero-delay"  #: coupling schedule (wavecat.orchestrator.cosim.algorithm)
    timeout: float = 120.0  #: wall-clock limit of one candidate's co-simulation [s]
    #: start values ((component or role, variable, value), ...) for the systems, e.g. the pontoon's mode and
    #: actuator (``pontoon``: every end's); the passive baseline gets the pontoons' but not their actuator's
    overrides: tuple[tuple[str, str, Any], ...] = ()
    objective: str = "eq19"  #: what the GA minimises (`wavecat.analysis.OBJECTIVES`)
    constraints: str = "eq21"  #: eq (21) (the paper's) or the craft's force budget and stroke (`wavecat.design`)
    sea_state: int | None = None  #: the candidates' sea: None, eq (3); a code, that spectral sea
    speed_kn: float = 30.0  #: full-scale speed in the sea state [kn]
    heading: float = 180.0  #: heading in the sea state [deg] (180: head seas)
    feedback: str = "state"  #: the controller's: the state (the paper's) or the craft's sensors (LQG)
    force_at: str = "pontoon"  #: where the controller's force acts: the pontoon (the paper's) or the strut
    strut_actuator: str = "active"  #: with the force in the strut: active, or dissipative (a controllable damper)

    def __post_init__(self) -> None:
        def bad(name: str, rule: str) -> InvalidValue:
            return InvalidValue(name, getattr(self, name), rule)

        options.check(base_step=self.base_step, controller_step=self.controller_step, stop_time=self.stop_time,
                      transient=self.transient, timeout=self.timeout, wave_seed=self.wave_seed,
                      objective=self.objective, sea_state=self.sea_state, speed_kn=self.speed_kn,
                      heading=self.heading, vessel=self.vessel, feedback=self.feedback,
                      force_at=self.force_at, strut_actuator=self.strut_actuator,
                      constraints=self.constraints)  # fmt: skip
        strut_actuator_values(self.strut_actuator, self.force_at)  # a damper needs the force in the strut
        if self.base_step < MIN_BASE_STEP:
            raise bad("base_step", f">= {MIN_BASE_STEP:g} s")
        if not self.stop_time / self.base_step <= MAX_BASE_STEPS:
            raise bad("stop_time", f"at most {MAX_BASE_STEPS:.0e} base steps of {self.base_step!r} s")
        if base_steps(self.controller_step, self.base_step) is None:
            raise bad("controller_step", f"a positive integer multiple of base_step = {self.base_step!r} s (at most "
                      f"{MAX_DECIMATION:.0e} of them)")  # fmt: skip
        if self.schedule not in ("zero-delay", "jacobi"):
            raise bad("schedule", "zero-delay or jacobi (the GA's candidates run the shipped master's schedules)")
        object.__setattr__(self, "overrides", tuple(tuple(o) for o in self.overrides))
        for o in self.overrides:
            if len(o) != 3 or not isinstance(o[0], str) or not isinstance(o[1], str):
                raise ValueError(f"override {o!r} is invalid: must be (component or role, variable, value), of "
                                 "a component of the systems or a role (wave, pontoon, vessel, ...)")  # fmt: skip

    @property
    def decimation(self) -> int:
        """The controller's step in base steps."""
        return base_steps(self.controller_step, self.base_step)

    def loops(self) -> LoopPair:
        """The vessel's passive and semi-active systems, retimed to these steps (read once per process)."""
        return LoopPair.read(self.systems_dir, base_step=self.base_step, controller_step=self.controller_step,
                             names=pair_names(self.vessel, self.feedback, self.force_at))  # fmt: skip

    def overrides_for(self, controlled: bool) -> dict[str, dict[str, Any]]:
        """The overrides by component or role (the strut's damper's first: `strut_actuator_values`); the passive
        system's pontoons keep the ideal actuator."""
        pontoons = self.loops().roles(controlled).pontoon_roles
        out = strut_actuator_values(self.strut_actuator, self.force_at) if controlled else {}
        for comp, var, value in self.overrides:
            if controlled or not (comp in pontoons and var in _ACTUATOR_VARIABLES):
                out.setdefault(comp, {})[var] = value
        return out

    def sea(self, scenario: Scenario) -> SpectralSea | None:
        """The candidates' sea: the spectral sea of `sea_state` (at the scale of the scenario's vessel: a
        full-scale craft meets it at 1:1 on its half pontoon, `sea_study.sea_scale`), or None for eq (3)."""
        from .sea_study import sea_scale

        if self.sea_state is None:
            return None
        return SpectralSea.from_sea_state(self.sea_state, speed=self.speed_kn * KNOT, heading=self.heading,
                                          **sea_scale(scenario.name, None))  # fmt: skip

    def start_values(self, scenario: Scenario, controlled: bool) -> dict[str, dict[str, Any]]:
        """The scenario's start values for one system, on the candidates' wave, with the overrides."""
        return self.loops().start_values(scenario, controlled, seed=self.wave_seed, sea=self.sea(scenario),
                                         overrides=self.overrides_for(controlled))  # fmt: skip

    def record(self, controlled: bool) -> list[str]:
        """The columns a run records every base step: the indicators' (`Roles.record`) and the seat's."""
        roles = self.loops().roles(controlled)
        return list(dict.fromkeys([*roles.record, *([roles.seat] if self.objective != "eq19" else [])]))

    def measure(self, data: np.ndarray, roles: Roles, scenario: Scenario) -> float | None:
        """The comfort measure of the objective (wrms or msdv, at full scale) at the seat of a recorded run
        (`Roles.seat`); None for eq19."""
        if self.objective == "eq19":
            return None
        sea = self.sea(scenario)
        ts = sea.time_scale if sea is not None else time_scale(DEFAULT_SCALE)
        c = comfort(data[roles.seat], self.base_step, transient=self.transient, time_scale=ts)
        return float(getattr(c, self.objective))


def design_limits(scenario: Scenario, constraints: str) -> DesignLimits | None:
    """The design limits of ``constraints = "craft"``: those of the scenario's full-scale craft
    (`wavecat.design.craft_limits`); None for eq (21). A scenario without a craft has no stroke or budget."""
    if constraints == "eq21":
        return None
    craft = get_craft(scenario.name)
    if craft is None:
        raise InvalidValue("constraints", constraints, f"eq21 with the preset {scenario.name!r} (the craft's limits "
                           "need a full-scale craft: " + ", ".join(CRAFTS) + ")")  # fmt: skip
    return craft_limits(craft)


def on_stops(data: np.ndarray, roles: Roles, transient: float) -> float:
    """The largest share of the time, over the ends, a strut is on its end stops after `transient` (0 without
    stops: `wavecat.indicators.validity`'s ``on_stops``)."""
    shares = [on_stops_share(s["stop"][after_transient(s["time"], transient)]) if "stop" in s else 0.0
              for s in end_signals(data, roles).values()]  # fmt: skip
    return max(shares)


def _watch(record: list[str], roles: Roles):
    """The watch of a candidate's run (columns: time, then `record`): `wavecat.tuning.diverging` at every end."""
    at = {c: 1 + i for i, c in enumerate(record)}
    ends = [(at[c["travel"]], at[c["zu"]], at[c["w"]]) for c in roles.columns.values()]

    def watch(rows: np.ndarray) -> str | None:
        for travel, zu, w in ends:
            problem = diverging(rows[:, travel], rows[:, zu] - rows[:, w])
            if problem is not None:
                return problem
        return None

    return watch


def _divergence_time(data: np.ndarray, roles: Roles) -> float | None:
    """The first time any end left the bound (`wavecat.tuning.divergence_time`); None if none did."""
    times = [divergence_time(data["time"], data[c["travel"]], data[c["zu"]] - data[c["w"]])
             for c in roles.columns.values()]  # fmt: skip
    times = [t for t in times if t is not None]
    return min(times) if times else None


class Baseline(NamedTuple):
    """The passive suspension on the candidates' wave: its RMS, and the objective's comfort measure."""

    rms: RmsResult
    measure: float | None = None  #: `CosimSettings.measure` (None for eq19)


class CosimFitness:
    """Fitness of eq (19) (or the settings' objective) from co-simulations of the FMUs (the `cosim` backend).

    Parameters
    ----------
    scenario : Scenario
        Vessel, wave and R; the candidates' e replace its weights.
    settings : CosimSettings
    passive : Baseline, optional
        The passive baseline on the same wave; co-simulated here if not given.
    """

    def __init__(self, scenario: Scenario, settings: CosimSettings, passive: Baseline | None = None):
        self.scenario, self.settings = scenario, settings
        self.baseline = passive if passive is not None else cosim_baseline(scenario, settings)
        self.passive = self.baseline.rms
        self.values = settings.start_values(self.scenario, controlled=True)
        self.roles = settings.loops().roles(controlled=True)
        record = settings.record(controlled=True)
        self.watch = _watch(record, self.roles)
        self.sim = Simulation(settings.loops().controlled, schedule=settings.schedule, record=record)
        self.limits = design_limits(scenario, settings.constraints)

    def evaluate(self, e) -> Evaluation:
        started = time.perf_counter()
        e = tuple(float(x) for x in e)
        values = {c: dict(v) for c, v in self.values.items()}
        values[self.roles.controller].update(e1=e[0], e2=e[1], e3=e[2])
        s = self.settings
        r = self.sim.run(stop_time=s.stop_time, start_values=values, timeout=s.timeout, watch=self.watch)
        if r.error:
            log.info("candidate e = (%r, %r, %r) failed: %s", *e, r.error)
            t_out = None
            if len(r.data):  # how long the loop stayed within the bound, to the base step
                t_out = _divergence_time(r.data, self.roles)
                t_out = float(r.data["time"][-1]) if t_out is None else t_out
            return failed_evaluation(e, r.error, time.perf_counter() - started, (t_out or 0.0) / s.stop_time)
        rms = loop_rms(r.data, self.roles, s.transient)
        measures = (
            None if s.objective == "eq19" else (self.baseline.measure, s.measure(r.data, self.roles, self.scenario))
        )
        limits = (
            None if self.limits is None else self.limits.constraints(rms, on_stops(r.data, self.roles, s.transient))
        )
        f = fitness(self.passive, rms, e, objective=s.objective, measures=measures, constraints=limits)
        return Evaluation(e, f, rms, None, time.perf_counter() - started)

    def __call__(self, E) -> list[Evaluation]:
        return [self.evaluate(row) for row in np.atleast_2d(E)]

    def close(self) -> None:
        self.sim.close()


def cosim_baseline(scenario: Scenario, settings: CosimSettings) -> Baseline:
    """The passive system co-simulated on the candidates' wave: its RMS and the objective's measure."""
    roles = settings.loops().roles(controlled=False)
    with Simulation(settings.loops().passive, schedule=settings.schedule, record=settings.record(False)) as sim:
        r = sim.run(stop_time=settings.stop_time, start_values=settings.start_values(scenario, controlled=False),
                    timeout=settings.timeout)  # fmt: skip
    if r.error:
        raise RunFailed("the passive baseline", r.error)
    return Baseline(loop_rms(r.data, roles, settings.transient), settings.measure(r.data, roles, scenario))


class VesselAnalytic:
    """The ``analytic`` backend on the half or whole vessel: `wavecat.vessel_analysis.VesselFitness` (the
    continuous loop under eq 3, every end meeting the wave with its delay; eq 21 on every strut and end), its
    evaluations as the GA's (the groups' RMS over the ends, `group_rms`, as `roles.loop_rms` forms them)."""

    def __init__(self, scenario: Scenario, vessel: str, force_at: str = "pontoon"):
        self.model = vessel_model(vessel, scenario)
        self.fitness = VesselFitness(self.model, scenario.weights.R, scenario.wave, force_at=force_at)
        self.passive = group_rms(self.model, self.fitness.passive)

    def evaluate(self, e) -> Evaluation:
        v = self.fitness.evaluate(e)
        return Evaluation(v.e, v.fitness, None if v.rms is None else group_rms(self.model, v.rms), v.error, v.seconds)

    def __call__(self, E) -> list[Evaluation]:
        return [self.evaluate(row) for row in np.atleast_2d(E)]


def analytic_backend(scenario: Scenario, settings: CosimSettings | None = None) -> AnalyticFitness | VesselAnalytic:
    """The exact fitness of the linear model on the vessel of section 2.1 for the run's settings (its vessel, force
    location, sea state, wave seed, objective and constraints): `wavecat.tuning.AnalyticFitness` for the quarter
    vessel (eq (4)'s Lyapunov RMS under eq (3), or the exact RMS of the sea state's record), `VesselAnalytic`
    (eq 3) for the half and whole."""
    s = CosimSettings() if settings is None else settings
    if s.vessel != "quarter":
        for name, quarter in (("sea_state", None), ("objective", "eq19"), ("constraints", "eq21")):
            if getattr(s, name) != quarter:
                raise InvalidValue(name, getattr(s, name), f"{quarter} with the analytic fitness of the {s.vessel} "
                                   "vessel (eq 3 and eq 21: co-simulate it with fitness cosim)")  # fmt: skip
        return VesselAnalytic(scenario, s.vessel, s.force_at)
    return AnalyticFitness(scenario, s.force_at, sea=s.sea(scenario), seed=s.wave_seed, objective=s.objective,
                           limits=design_limits(scenario, s.constraints))  # fmt: skip


@dataclass(frozen=True)
class FitnessSpec:
    """What a worker needs to build its backend (hashable, picklable)."""

    backend: str
    scenario: Scenario
    cosim: CosimSettings | None = None  #: the run's settings (the analytic backend reads its sea and objective)
    passive: Baseline | None = None  #: the cosim passive baseline

    def build(self):
        if self.backend == "analytic":
            return analytic_backend(self.scenario, self.cosim)
        return CosimFitness(self.scenario, self.cosim, self.passive)


_BACKEND: dict[FitnessSpec, Any] = {}


def evaluate_chunk(spec: FitnessSpec, E: np.ndarray) -> list[Evaluation]:
    """Evaluate the rows of E with the worker's backend for `spec` (built on first use, then kept)."""
    backend = _BACKEND.get(spec)
    if backend is None:
        one_blas_thread()  # in a Dask worker: for its life (threadpoolctl limits stay until undone)
        for old in _BACKEND.values():
            if hasattr(old, "close"):
                old.close()
        _BACKEND.clear()
        backend = _BACKEND[spec] = spec.build()
    return backend(E)


def close_backends() -> None:
    for b in _BACKEND.values():
        if hasattr(b, "close"):
            b.close()
    _BACKEND.clear()
