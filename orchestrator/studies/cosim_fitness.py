"""The fitness of eq (19) from co-simulations of the FMUs: the ``cosim`` backend of the GA.

Each evaluation is a co-simulation of ``semi_active.ssd`` (wave, pontoon, vessel and the LQR
controller FMU, whose e1, e2, e3 are set as parameters), as a user of FMI tools tunes a
controller. Every candidate sees the same wave (the wave FMU's seed is fixed: common random
numbers), so the differences between candidates are not drowned in sampling noise; the passive
baseline is co-simulated once, by the parent process, and handed to every worker. The systems are
retimed (`CosimSettings`): by default the wave, pontoon and vessel FMUs step at 5 ms and the
controller at 10 ms (the shipped 10 ms controller), 50 s per candidate of which the first 2 s are
discarded. A candidate whose loop diverges is stopped when its states leave
`wavecat.tuning.DIVERGENCE_BOUND`. docs/ga.md gives the coupling bias of these steps and the
statistical error of the reductions over 48 s. The ``analytic`` backend is
`wavecat.tuning.AnalyticFitness`, the exact stationary RMS of eq (4); `FitnessSpec` names either,
and a worker builds it once (`evaluate_chunk`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from wavecat.analysis import RmsResult, fitness
from wavecat.indicators import comfort
from wavecat.params import InvalidValue, Scenario
from wavecat.spectra import DEFAULT_SCALE, KNOT, time_scale
from wavecat.tuning import (
    AnalyticFitness,
    Evaluation,
    divergence_time,
    diverging,
    failed_evaluation,
)
from wavecat.waves import SpectralSea

from ..build import SYSTEMS_DIR
from ..cosim import MAX_BASE_STEPS, MAX_DECIMATION, MIN_BASE_STEP, RunFailed, Simulation
from . import options
from .compare import indicator_rms
from .loops import LoopPair

__all__ = [
    "BACKENDS",
    "RECORD",
    "Baseline",
    "CosimFitness",
    "CosimSettings",
    "FitnessSpec",
    "close_backends",
    "cosim_baseline",
    "evaluate_chunk",
    "one_blas_thread",
]

BACKENDS = options.OPTIONS["fitness"].valid
RECORD = ["vessel.zs_ddot", "vessel.travel", "vessel.zu", "wave.w"]  # every base step
log = logging.getLogger("wavecat.optimize")


_ACTUATOR_VARIABLES = ("actuator", "valve_conductance", "valve_critical_ratio", "p_supply", "valve_deadband",
                       "gas_temperature")  # fmt: skip


@dataclass(frozen=True)
class CosimSettings:
    """How one candidate is co-simulated (the `cosim` backend)."""

    systems_dir: str = str(SYSTEMS_DIR)  #: folder with passive.ssd and semi_active.ssd
    base_step: float = 0.005  #: step of the wave, pontoon and vessel FMUs [s]
    controller_step: float = 0.01  #: step of the controller FMU [s]
    stop_time: float = 50.0  #: co-simulated time per candidate [s]
    transient: float = 2.0  #: start discarded from the RMS [s]
    wave_seed: int = 1  #: the wave FMU's seed, the same for every candidate
    schedule: str = "zero-delay"  #: coupling schedule (wavecat.orchestrator.cosim.master)
    timeout: float = 120.0  #: wall-clock limit of one candidate's co-simulation [s]
    #: start values ((component, variable, value), ...) for the systems, e.g. the pontoon's mode and
    #: actuator; the passive baseline gets the pontoon's but not its actuator's
    overrides: tuple[tuple[str, str, Any], ...] = ()
    objective: str = "eq19"  #: what the GA minimises (`wavecat.analysis.OBJECTIVES`)
    sea_state: int | None = None  #: the candidates' sea: None, eq (3); a code, that spectral sea
    speed_kn: float = 30.0  #: full-scale speed in the sea state [kn]
    heading: float = 180.0  #: heading in the sea state [deg] (180: head seas)

    def __post_init__(self) -> None:
        def bad(name: str, rule: str) -> InvalidValue:
            return InvalidValue(name, getattr(self, name), rule)

        options.check(base_step=self.base_step, controller_step=self.controller_step, stop_time=self.stop_time,
                      transient=self.transient, timeout=self.timeout, wave_seed=self.wave_seed,
                      objective=self.objective, sea_state=self.sea_state, speed_kn=self.speed_kn,
                      heading=self.heading)  # fmt: skip
        if self.base_step < MIN_BASE_STEP:
            raise bad("base_step", f">= {MIN_BASE_STEP:g} s")
        if not self.stop_time / self.base_step <= MAX_BASE_STEPS:
            raise bad("stop_time", f"at most {MAX_BASE_STEPS:.0e} base steps of {self.base_step!r} s")
        ratio = self.controller_step / self.base_step
        if not ratio <= MAX_DECIMATION or round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise bad("controller_step", f"a positive integer multiple of base_step = {self.base_step!r} s (at most "
                      f"{MAX_DECIMATION:.0e} of them)")  # fmt: skip
        if self.schedule not in ("zero-delay", "jacobi"):
            raise bad("schedule", "zero-delay or jacobi (the GA's candidates run the shipped master's schedules)")
        object.__setattr__(self, "overrides", tuple(tuple(o) for o in self.overrides))
        for o in self.overrides:
            if len(o) != 3 or o[0] not in ("wave", "pontoon", "vessel", "controller"):
                raise ValueError(f"override {o!r} is invalid: must be (component, variable, value) of wave, pontoon, "
                                 "vessel or controller")  # fmt: skip

    @property
    def decimation(self) -> int:
        """The controller's step in base steps."""
        return round(self.controller_step / self.base_step)

    def loops(self) -> LoopPair:
        """The passive and semi-active systems, retimed to these steps (read once per process)."""
        return LoopPair.read(self.systems_dir, base_step=self.base_step, controller_step=self.controller_step)

    def overrides_for(self, controlled: bool) -> dict[str, dict[str, Any]]:
        """The overrides by component; the passive system's pontoon keeps the ideal actuator."""
        out: dict[str, dict[str, Any]] = {}
        for comp, var, value in self.overrides:
            if controlled or not (comp == "pontoon" and var in _ACTUATOR_VARIABLES):
                out.setdefault(comp, {})[var] = value
        return out

    def sea(self) -> SpectralSea | None:
        """The candidates' sea: the spectral sea of `sea_state`, or None for eq (3) of the scenario."""
        if self.sea_state is None:
            return None
        return SpectralSea.from_sea_state(self.sea_state, speed=self.speed_kn * KNOT, heading=self.heading)

    def start_values(self, scenario: Scenario, controlled: bool) -> dict[str, dict[str, Any]]:
        """The scenario's start values for one system, on the candidates' wave, with the overrides."""
        return self.loops().start_values(scenario, controlled, seed=self.wave_seed, sea=self.sea(),
                                         overrides=self.overrides_for(controlled))  # fmt: skip

    def measure(self, data: np.ndarray) -> float | None:
        """The comfort measure of the objective (wrms or msdv, at full scale) of a recorded run; None for eq19."""
        if self.objective == "eq19":
            return None
        sea = self.sea()
        ts = sea.time_scale if sea is not None else time_scale(DEFAULT_SCALE)
        c = comfort(data["vessel.zs_ddot"], self.base_step, transient=self.transient, time_scale=ts)
        return float(getattr(c, self.objective))


def _diverging(rows: np.ndarray) -> str | None:
    """The watch of a candidate's run (columns: time, then RECORD): `wavecat.tuning.diverging`."""
    return diverging(rows[:, 2], rows[:, 3] - rows[:, 4])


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
        self.sim = Simulation(settings.loops().controlled, schedule=settings.schedule, record=RECORD)

    def evaluate(self, e) -> Evaluation:
        started = time.perf_counter()
        e = tuple(float(x) for x in e)
        values = {c: dict(v) for c, v in self.values.items()}
        values["controller"].update(e1=e[0], e2=e[1], e3=e[2])
        s = self.settings
        r = self.sim.run(stop_time=s.stop_time, start_values=values, timeout=s.timeout, watch=_diverging)
        if r.error:
            log.info("candidate e = (%r, %r, %r) failed: %s", *e, r.error)
            t_out = None
            if len(r.data):  # how long the loop stayed within the bound, to the base step
                d = r.data
                t_out = divergence_time(d["time"], d["vessel.travel"], d["vessel.zu"] - d["wave.w"])
                t_out = float(d["time"][-1]) if t_out is None else t_out
            return failed_evaluation(e, r.error, time.perf_counter() - started, (t_out or 0.0) / s.stop_time)
        rms = indicator_rms(r.data, s.transient)
        measures = None if s.objective == "eq19" else (self.baseline.measure, s.measure(r.data))
        f = fitness(self.passive, rms, e, objective=s.objective, measures=measures)
        return Evaluation(e, f, rms, None, time.perf_counter() - started)

    def __call__(self, E) -> list[Evaluation]:
        return [self.evaluate(row) for row in np.atleast_2d(E)]

    def close(self) -> None:
        self.sim.close()


def cosim_baseline(scenario: Scenario, settings: CosimSettings) -> Baseline:
    """The passive system co-simulated on the candidates' wave: its RMS and the objective's measure."""
    with Simulation(settings.loops().passive, schedule=settings.schedule, record=RECORD) as sim:
        r = sim.run(stop_time=settings.stop_time, start_values=settings.start_values(scenario, controlled=False),
                    timeout=settings.timeout)  # fmt: skip
    if r.error:
        raise RunFailed("the passive baseline", r.error)
    return Baseline(indicator_rms(r.data, settings.transient), settings.measure(r.data))


@dataclass(frozen=True)
class FitnessSpec:
    """What a worker needs to build its backend (hashable, picklable)."""

    backend: str
    scenario: Scenario
    cosim: CosimSettings | None = None
    passive: Baseline | None = None  #: the cosim passive baseline

    def build(self):
        if self.backend == "analytic":
            return AnalyticFitness(self.scenario)
        return CosimFitness(self.scenario, self.cosim, self.passive)


def one_blas_thread():
    """A context in which numpy's BLAS (OpenBLAS) uses one thread.

    The FMUs call numpy on 4x4 matrices every step; an idle OpenBLAS pool per process spins on
    the cores, so that two worker processes on two cores each ran 1.7x slower than one alone
    (measured: 2 workers gave 0.9x the speed of 1; with one BLAS thread, 1.96x).
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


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
