"""Section 4.3 with FMUs: the GA tunes the controller FMU's e1, e2, e3 over co-simulations.

Each fitness evaluation is a co-simulation of ``semi_active.ssd`` (wave, pontoon, vessel and the
LQR controller FMU, whose e1, e2, e3 are set as parameters), as a user of FMI tools tunes a
controller. The pieces:

Backends (`FitnessSpec`)
    ``cosim`` (default): `CosimFitness`. Every candidate sees the same wave (the wave FMU's seed
    is fixed: common random numbers), so the differences between candidates are not drowned in
    sampling noise; the passive baseline is co-simulated once, by the parent process, and handed
    to every worker. The systems are retimed (`CosimSettings`): by default the wave, pontoon and
    vessel FMUs step at 5 ms and the controller at 10 ms (the shipped 10 ms controller), 50 s per
    candidate of which the first 2 s are discarded. docs/ga.md gives the coupling bias of these
    steps and the statistical error of the reductions over 48 s.
    ``analytic``: `wavecat.tuning.AnalyticFitness`, the exact stationary RMS of eq (4).

Executors
    In process (``workers=1``), local processes (``workers=N``, fork), or a Dask distributed
    cluster (``scheduler="tcp://HOST:PORT"``). A worker builds its backend once, on its first
    chunk of candidates (for ``cosim``: extracts and instantiates the FMUs), keeps it for the
    whole run and resets the FMUs between candidates. Results do not depend on the executor.

Run driver (`run_optimize`)
    A progress bar per generation, a log per generation (``generations.csv`` / ``.json``) and per
    candidate (``evaluations.csv``), a checkpoint after every generation (``checkpoint.json``,
    written atomically), ``resume=True`` to continue a killed run with the same result, and
    Ctrl-C: the running generation is abandoned, the checkpoint of the last finished one is kept
    and the run exits (resume it later). A candidate whose co-simulation fails (FMU error,
    non-finite output, timeout) gets `wavecat.analysis.FAILED_FITNESS`, is logged, and the run
    goes on.

Report (`write_report`)
    Figure 15 (convergence), best e and K, the RMS and reduction table beside the paper's values
    and the exact predictions, Figures 16-17 from a co-simulation of the optimum; PNG, JSON, CSV
    and Markdown.
"""

from __future__ import annotations

import csv
import ctypes
import dataclasses
import json
import logging
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from tqdm import tqdm

from wavecat.analysis import E_BOUNDS, PENALTY, RmsResult, analyze, fitness, reduction_pct
from wavecat.ga import GaOptions, GaState, ga
from wavecat.lqr import lqr_design
from wavecat.params import Scenario
from wavecat.plant import state_space
from wavecat.presets import PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT, get_preset
from wavecat.sampled import CoupledLoop
from wavecat.tuning import (
    SPACES,
    AnalyticFitness,
    Evaluation,
    SearchSpace,
    differential_evolution,
    diverging,
    failed_evaluation,
)

from ..cosim.master import MAX_BASE_STEPS, Simulation
from ..cosim.shipped_systems import SYSTEMS_DIR, components
from ..cosim.ssp import MAX_DECIMATION, MIN_BASE_STEP, read_system, retime
from .compare import INDICATORS, indicator_rms

__all__ = [
    "BACKENDS",
    "METHODS",
    "CosimSettings",
    "CosimFitness",
    "FitnessSpec",
    "OptimizeConfig",
    "OptimizeResult",
    "Interrupted",
    "run_optimize",
    "write_report",
    "evaluate_chunk",
    "cosim_baseline",
    "fitness_noise",
    "report_markdown",
]

BACKENDS = ("cosim", "analytic")
METHODS = ("ga", "de")
RECORD = ["vessel.zs_ddot", "vessel.travel", "vessel.zu", "wave.w"]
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

    def __post_init__(self) -> None:
        def bad(name: str, rule: str) -> ValueError:
            return ValueError(f"{name} = {getattr(self, name)!r} is invalid: must be {rule}")

        for name in ("base_step", "controller_step", "stop_time", "timeout"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise bad(name, "a number > 0")
        if self.base_step < MIN_BASE_STEP:
            raise bad("base_step", f">= {MIN_BASE_STEP:g} s")
        if not self.stop_time / self.base_step <= MAX_BASE_STEPS:
            raise bad("stop_time", f"at most {MAX_BASE_STEPS:.0e} base steps of {self.base_step!r} s")
        ratio = self.controller_step / self.base_step
        if not ratio <= MAX_DECIMATION or round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise bad("controller_step", f"a positive integer multiple of base_step = {self.base_step!r} s (at most "
                      f"{MAX_DECIMATION:.0e} of them)")  # fmt: skip
        if not 0.0 <= self.transient < self.stop_time:
            raise bad("transient", f"in [0, stop_time = {self.stop_time!r} s)")
        if self.schedule not in ("zero-delay", "jacobi"):
            raise bad("schedule", "zero-delay or jacobi")
        if isinstance(self.wave_seed, bool) or not isinstance(self.wave_seed, int) or not 0 <= self.wave_seed < 2**31:
            raise bad("wave_seed", "an integer in [0, 2147483647]")
        object.__setattr__(self, "overrides", tuple(tuple(o) for o in self.overrides))
        for o in self.overrides:
            if len(o) != 3 or o[0] not in ("wave", "pontoon", "vessel", "controller"):
                raise ValueError(f"override {o!r} is invalid: must be (component, variable, value) of wave, pontoon, "
                                 "vessel or controller")  # fmt: skip

    def systems(self) -> dict[str, Any]:
        """The passive and semi-active systems, retimed to these steps."""
        d = Path(self.systems_dir)
        out = {}
        for name in ("passive", "semi_active"):
            s = read_system(d / f"{name}.ssd")
            steps = {c: (self.controller_step if c == "controller" else self.base_step) for c in s.components}
            out[name] = retime(s, self.base_step, steps)
        return out

    def overrides_for(self, controlled: bool) -> dict[str, dict[str, Any]]:
        """The overrides by component; the passive system's pontoon keeps the ideal actuator."""
        out: dict[str, dict[str, Any]] = {}
        for comp, var, value in self.overrides:
            if controlled or not (comp == "pontoon" and var in _ACTUATOR_VARIABLES):
                out.setdefault(comp, {})[var] = value
        return out

    def start_values(self, scenario: Scenario, controlled: bool) -> dict[str, dict[str, Any]]:
        values = {c: dict(p) for c, _, _, p in components(scenario, self.controller_step if controlled else None)}
        values["wave"]["seed"] = int(self.wave_seed)
        for comp, vals in self.overrides_for(controlled).items():
            if comp in values:  # no controller in the passive system
                values[comp].update(vals)
        return values


def _diverging(rows: np.ndarray) -> str | None:
    """The watch of a candidate's run (columns: time, then RECORD): `wavecat.tuning.diverging`."""
    return diverging(rows[:, 2], rows[:, 3] - rows[:, 4])


class CosimFitness:
    """Fitness of eq (19) from co-simulations of the FMUs (the `cosim` backend).

    Parameters
    ----------
    preset : str
        Scenario preset (vessel, wave, R); the candidates' e replace its weights.
    settings : CosimSettings
    passive : RmsResult, optional
        The passive baseline on the same wave; co-simulated here if not given.
    """

    def __init__(self, preset: str, settings: CosimSettings, passive: RmsResult | None = None):
        self.scenario, self.settings = get_preset(preset), settings
        self.passive = passive if passive is not None else cosim_baseline(preset, settings)
        self.values = settings.start_values(self.scenario, controlled=True)
        self.sim = Simulation(settings.systems()["semi_active"], schedule=settings.schedule, record=RECORD)

    def evaluate(self, e) -> Evaluation:
        started = time.perf_counter()
        e = tuple(float(x) for x in e)
        values = {c: dict(v) for c, v in self.values.items()}
        values["controller"].update(e1=e[0], e2=e[1], e3=e[2])
        s = self.settings
        r = self.sim.run(stop_time=s.stop_time, start_values=values, timeout=s.timeout, watch=_diverging)
        if r.error:
            log.info("candidate e = (%r, %r, %r) failed: %s", *e, r.error)
            t_last = float(r.data["time"][-1]) if len(r.data) else 0.0
            return failed_evaluation(e, r.error, time.perf_counter() - started, t_last / s.stop_time)
        rms = indicator_rms(r.data, s.transient)
        return Evaluation(e, fitness(self.passive, rms, e), rms, None, time.perf_counter() - started)

    def __call__(self, E) -> list[Evaluation]:
        return [self.evaluate(row) for row in np.atleast_2d(E)]

    def close(self) -> None:
        self.sim.close()


def cosim_baseline(preset: str, settings: CosimSettings) -> RmsResult:
    """RMS of the passive system co-simulated on the candidates' wave."""
    sc = get_preset(preset)
    with Simulation(settings.systems()["passive"], schedule=settings.schedule, record=RECORD) as sim:
        r = sim.run(stop_time=settings.stop_time, start_values=settings.start_values(sc, controlled=False),
                    timeout=settings.timeout)  # fmt: skip
    if r.error:
        raise RuntimeError(f"the passive baseline failed: {r.error}")
    return indicator_rms(r.data, settings.transient)


@dataclass(frozen=True)
class FitnessSpec:
    """What a worker needs to build its backend (hashable, picklable)."""

    backend: str
    preset: str
    cosim: CosimSettings | None = None
    passive: tuple[float, ...] | None = None  #: the cosim passive baseline (RmsResult fields)

    def build(self):
        if self.backend == "analytic":
            return AnalyticFitness(get_preset(self.preset))
        return CosimFitness(self.preset, self.cosim, RmsResult(*self.passive) if self.passive else None)


_BACKEND: dict[FitnessSpec, Any] = {}


def evaluate_chunk(spec: FitnessSpec, E: np.ndarray) -> list[Evaluation]:
    """Evaluate the rows of E with the worker's backend for `spec` (built on first use, then kept)."""
    backend = _BACKEND.get(spec)
    if backend is None:
        _one_blas_thread()  # in a Dask worker: for its life (threadpoolctl limits stay until undone)
        for old in _BACKEND.values():
            if hasattr(old, "close"):
                old.close()
        _BACKEND.clear()
        backend = _BACKEND[spec] = spec.build()
    return backend(E)


def _close_backends() -> None:
    for b in _BACKEND.values():
        if hasattr(b, "close"):
            b.close()
    _BACKEND.clear()


class Interrupted(Exception):
    """Ctrl-C during a run: the last checkpoint is kept."""


class _Sigint:
    """While active, the first Ctrl-C only sets a flag (checked between candidates), the second raises."""

    def __init__(self):
        self.flag = threading.Event()
        self._old = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._old = signal.getsignal(signal.SIGINT)
            signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.flag.is_set():
            raise KeyboardInterrupt
        self.flag.set()
        print("\ninterrupt: stopping after the running candidates (Ctrl-C again to abort)", file=sys.stderr)

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)

    def check(self) -> None:
        if self.flag.is_set():
            raise Interrupted


def _one_blas_thread():
    """A context in which numpy's BLAS (OpenBLAS) uses one thread.

    The FMUs call numpy on 4x4 matrices every step; an idle OpenBLAS pool per process spins on
    the cores, so that two worker processes on two cores each ran 1.7x slower than one alone
    (measured: 2 workers gave 0.9x the speed of 1; with one BLAS thread, 1.96x).
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


MAX_WORKERS = 256
"""The most local worker processes (each holds its own FMU instances)."""


def _worker_init(parent: int | None = None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, _terminate_worker)
    _die_with_parent(parent)


def _terminate_worker(*_) -> None:
    """SIGTERM in a worker (its parent died, or the pool ends): remove the FMU extractions, then exit at once."""
    from ..cosim.fmu_instance import remove_extractions

    remove_extractions()
    os._exit(1)


def _die_with_parent(parent: int | None) -> None:
    """Linux: SIGTERM when the parent dies (even by SIGKILL), so no worker outlives it holding its output."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the pool's own shutdown is all there is
        return
    if parent is not None and os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)
    _one_blas_thread()  # for the life of the worker process


class _Executor:
    """Evaluates a batch of candidates in chunks, in order, on one of three kinds of workers."""

    def __init__(self, workers: int = 1, scheduler: str | None = None):
        if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
            raise ValueError(f"workers = {workers!r} is invalid: must be an integer in [1, {MAX_WORKERS}]")
        self.workers, self.scheduler = workers, scheduler
        self.pool = self.client = None
        if scheduler is not None:
            try:
                from distributed import Client
            except ImportError:
                raise ValueError("--scheduler needs the 'distributed' package: pip install 'wavecat[dask]'") from None
            try:
                self.client = Client(scheduler, timeout="10s", set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"scheduler = {scheduler!r}: cannot connect ({exc})") from None
            self.workers = max(1, sum(self.client.nthreads().values()))
        elif workers > 1:
            ctx = multiprocessing.get_context("fork")
            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                            initargs=(os.getpid(),))  # fmt: skip

    def evaluate(self, spec: FitnessSpec, E: np.ndarray, sigint: _Sigint, on_done: Callable[[int], None]) -> list:
        m = E.shape[0]
        if self.pool is None and self.client is None:
            out = []
            for row in E:
                sigint.check()
                out += evaluate_chunk(spec, row[None, :])
                on_done(1)
            return out
        size = max(1, math.ceil(m / (4 * self.workers)))
        chunks = [E[i : i + size] for i in range(0, m, size)]
        if self.client is not None:
            futures = [self.client.submit(evaluate_chunk, spec, c, pure=False) for c in chunks]
        else:
            futures = [self.pool.submit(evaluate_chunk, spec, c) for c in chunks]
        index = {id(f): i for i, f in enumerate(futures)}
        results: list = [None] * len(chunks)
        pending = set(futures)
        try:
            while pending:
                if self.client is not None:  # Dask futures: poll (no default client to wait on)
                    done = {f for f in pending if f.done()}
                    if not done:
                        time.sleep(0.02)
                else:
                    done, _ = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for f in done:
                    results[index[id(f)]] = f.result()
                    on_done(len(chunks[index[id(f)]]))
                pending -= set(done)
                sigint.check()
        except BaseException:
            for f in pending:
                f.cancel()
            raise
        return [ev for chunk in results for ev in chunk]

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None
        if self.client is not None:
            self.client.close()
            self.client = None
        _close_backends()


@dataclass(frozen=True)
class OptimizeConfig:
    """Everything that defines a tuning run (saved as config.json in its folder)."""

    method: str = "ga"  #: "ga" (Table 2) or "de" (scipy differential evolution, the cross-check)
    fitness: str = "cosim"  #: "cosim" or "analytic"
    preset: str = "paper-as-printed"
    space: str = "linear"  #: "linear" (the paper) or "log10"
    bounds: tuple[float, float] = E_BOUNDS  #: eq (20)
    seed: int = 0
    ga: GaOptions = field(default_factory=GaOptions)
    cosim: CosimSettings = field(default_factory=CosimSettings)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method = {self.method!r} is invalid: must be one of {', '.join(METHODS)}")
        if self.fitness not in BACKENDS:
            raise ValueError(f"fitness = {self.fitness!r} is invalid: must be one of {', '.join(BACKENDS)}")
        if self.space not in SPACES:
            raise ValueError(f"space = {self.space!r} is invalid: must be one of {', '.join(SPACES)}")
        get_preset(self.preset)
        SearchSpace(self.space, self.bounds)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed = {self.seed!r} is invalid: must be an integer >= 0")

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["bounds"] = list(self.bounds)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> OptimizeConfig:
        d = dict(d)
        d["ga"] = GaOptions(**d["ga"])
        d["cosim"] = CosimSettings(**{**d["cosim"], "overrides": tuple(tuple(o) for o in d["cosim"]["overrides"])})
        d["bounds"] = tuple(d["bounds"])
        return cls(**d)


class OptimizeResult(NamedTuple):
    """Result of `run_optimize`."""

    config: OptimizeConfig
    e: tuple[float, float, float]  #: the best weights
    evaluation: Evaluation  #: the best candidate's fitness and RMS under the run's backend
    passive: RmsResult  #: the baseline of the run's backend
    generations: int
    evaluations: int
    seconds: float  #: wall time of the optimisation (all sessions of a resumed run)
    stop_reason: str
    best: np.ndarray  #: best fitness per generation (Figure 15)
    mean: np.ndarray  #: mean fitness per generation
    mean_feasible: np.ndarray  #: mean over the feasible members (fitness < PENALTY) per generation
    out: Path

    @property
    def reduction_pct(self) -> dict[str, float]:
        return reduction_pct(self.passive, self.evaluation.rms) if self.evaluation.rms else {}

    def summary(self) -> dict[str, Any]:
        """The object ``wavecat optimize --json`` prints."""
        return {
            "best": dict(zip(("e1", "e2", "e3"), self.e, strict=True)),
            "fitness": self.evaluation.value,
            "reduction_pct": self.reduction_pct,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
        }


_EVAL_FIELDS = ["generation", "e1", "e2", "e3", "fitness", "objective", "feasible", "ratio_acc", "ratio_travel",
                "ratio_pontoon", "seconds", "error"]  # fmt: skip
_GEN_FIELDS = ["generation", "evaluations", "best", "mean", "mean_feasible", "e1", "e2", "e3", "feasible_fraction",
               "failed", "seconds"]  # fmt: skip


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class _RunFiles:
    """The run folder: config, baseline, checkpoint, per-generation and per-candidate logs."""

    def __init__(self, out: Path):
        self.out = out
        self.config, self.checkpoint = out / "config.json", out / "checkpoint.json"
        self.generations_csv, self.generations_json = out / "generations.csv", out / "generations.json"
        self.evaluations_csv = out / "evaluations.csv"

    def start(self, config: OptimizeConfig, passive: RmsResult) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        _write_atomic(self.config, json.dumps({"config": config.to_dict(), "passive": passive._asdict()}, indent=2))
        with self.evaluations_csv.open("w", newline="") as fh:
            csv.writer(fh).writerow(_EVAL_FIELDS)

    def load(self) -> tuple[OptimizeConfig, RmsResult, dict[str, Any]]:
        if not self.checkpoint.is_file() or not self.config.is_file():
            raise ValueError(f"{self.out} holds no run to resume (no config.json and checkpoint.json)")
        cfg = json.loads(self.config.read_text())
        ck = json.loads(self.checkpoint.read_text())
        # drop candidates logged after the checkpoint (the abandoned generation)
        keep_gen = ck["state"]["generation"]
        with self.evaluations_csv.open(newline="") as fh:
            rows = [r for r in csv.reader(fh)]
        with self.evaluations_csv.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(_EVAL_FIELDS)
            w.writerows(r for r in rows[1:] if r and int(r[0]) <= keep_gen)
        return OptimizeConfig.from_dict(cfg["config"]), RmsResult(**cfg["passive"]), ck

    def log_evaluations(self, generation: int, evs: list[Evaluation]) -> None:
        with self.evaluations_csv.open("a", newline="") as fh:
            w = csv.writer(fh)
            for ev in evs:
                f = ev.fitness
                w.writerow([generation, *(repr(x) for x in ev.e), repr(f.value), repr(f.objective), int(f.feasible),
                            *(repr(r) for r in f.ratios), f"{ev.seconds:.4f}", ev.error or ""])  # fmt: skip

    def save(self, state: GaState, rows: list[dict], seconds: float) -> None:
        _write_atomic(self.checkpoint, json.dumps({"state": json.loads(state.to_json()), "log": rows,
                                                   "seconds": seconds}))  # fmt: skip
        self.write_log(rows)

    def write_log(self, rows: list[dict]) -> None:
        with self.generations_csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=_GEN_FIELDS)
            w.writeheader()
            w.writerows(rows)
        _write_atomic(self.generations_json, json.dumps(rows, indent=1))


def _passive(config: OptimizeConfig) -> RmsResult:
    if config.fitness == "analytic":
        return AnalyticFitness(get_preset(config.preset)).passive
    return cosim_baseline(config.preset, config.cosim)


def run_optimize(
    config: OptimizeConfig | None = None,
    out: Path | str = "results/optimize",
    *,
    resume: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    stop_after: int | None = None,
) -> OptimizeResult:
    """Tune e1, e2, e3 (GA or DE) with co-simulation or analytic fitness; files go to `out`.

    Parameters
    ----------
    config : OptimizeConfig, optional
        The run (default: Table 2, cosim fitness, paper-as-printed). Ignored with `resume`.
    out : path
        Run folder: config.json, checkpoint.json, generations.csv/.json, evaluations.csv.
    resume : bool
        Continue the run in `out` from its checkpoint (GA only); the result equals that of an
        uninterrupted run.
    workers : int
        Local worker processes (1: evaluate in this process).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://HOST:PORT``); overrides `workers`.
    progress : bool
        Progress bar per generation on stderr.
    stop_after : int, optional
        Stop (as Ctrl-C would, with the checkpoint kept) after this generation.

    Raises
    ------
    ValueError
        Bad options, a folder that already holds a run, or nothing to resume.
    Interrupted
        After Ctrl-C (or `stop_after`); the checkpoint of the last finished generation is kept.
    """
    files = _RunFiles(Path(out))
    if resume:
        config, passive, ck = files.load()
        if config.method != "ga":
            raise ValueError("only GA runs can be resumed (method = ga)")
        state = GaState.from_json(json.dumps(ck["state"]))
        rows, seconds_before = ck["log"], float(ck["seconds"])
        log.info("resuming %s after generation %d", files.out, state.generation)
    else:
        config = config if config is not None else OptimizeConfig()
        if files.checkpoint.exists():
            raise ValueError(f"{files.out} already holds a run (checkpoint.json): resume it or choose another folder")
        passive = _passive(config)
        files.start(config, passive)
        state, rows, seconds_before = None, [], 0.0
    space = SearchSpace(config.space, config.bounds)
    spec = FitnessSpec(config.fitness, config.preset, config.cosim if config.fitness == "cosim" else None,
                       tuple(passive) if config.fitness == "cosim" else None)  # fmt: skip
    executor = _Executor(workers, scheduler)
    started = time.perf_counter()
    current: dict[str, Any] = {"generation": 0 if state is None else state.generation + 1, "evs": []}
    all_best: dict[str, Any] = {"ev": None}

    def evaluate(Y: np.ndarray) -> np.ndarray:
        E = space.weights(Y)
        g = current["generation"]
        bar = tqdm(
            total=len(E),
            desc=f"generation {g:3d}",
            unit="eval",
            file=sys.stderr,
            leave=False,
            disable=None if progress else True,
            dynamic_ncols=True,
        )  # off when stderr is no terminal
        with bar:
            evs = executor.evaluate(spec, E, sigint, bar.update)
        current["evs"] = evs
        for ev in evs:
            if ev.error:
                log.info("generation %d: candidate e = %s failed: %s", g, ev.e, ev.error)
            if all_best["ev"] is None or ev.value < all_best["ev"].value:
                all_best["ev"] = ev
        return np.array([ev.value for ev in evs])

    def finish_generation(g: int, best: float, mean: float, x_best: np.ndarray, scores) -> None:
        evs = current["evs"]
        files.log_evaluations(g, evs)
        e = space.weights(x_best)[0]
        ok = [v for v in scores if v < PENALTY]  # feasible members of the generation
        rows.append({"generation": g, "evaluations": (rows[-1]["evaluations"] if rows else 0) + len(evs),
                     "best": best, "mean": mean, "mean_feasible": float(np.mean(ok)) if ok else math.nan,
                     "e1": float(e[0]), "e2": float(e[1]), "e3": float(e[2]),
                     "feasible_fraction": len(ok) / len(scores) if len(scores) else math.nan,  # the population
                     "failed": sum(ev.error is not None for ev in evs),
                     "seconds": seconds_before + time.perf_counter() - started})  # fmt: skip
        if progress:
            r = rows[-1]
            print(f"generation {g:3d}: best {best:.6g}  mean {mean:.6g}  e = ({e[0]:.6g}, {e[1]:.6g}, {e[2]:.6g})"
                  f"  [{r['evaluations']} evaluations, {r['seconds']:.1f} s]", file=sys.stderr)  # fmt: skip
        current["generation"] = g + 1

    def on_ga(st: GaState) -> bool:
        finish_generation(st.generation, st.best[-1], st.mean[-1], np.array(st.best_x[-1]), st.scores)
        files.save(st, rows, rows[-1]["seconds"])
        return stop_after is not None and st.generation >= stop_after

    try:
        with _Sigint() as sigint, _one_blas_thread():
            if config.method == "ga":
                res = ga(evaluate, space.lb, space.ub, config.ga, seed=config.seed, state=state, callback=on_ga)
                if res.stop_reason == "callback":
                    raise Interrupted
                x_best, gens, n_evals, reason = res.x, res.generations, res.evaluations, res.stop_reason
                best_hist, mean_hist = res.best, res.mean
            else:
                means: list[float] = []

                def on_de(g: int, best: float, x: np.ndarray) -> None:
                    vals = [ev.value for ev in current["evs"]]
                    finite = [v for v in vals if math.isfinite(v)]
                    means.append(float(np.mean(finite)) if finite else math.inf)
                    finish_generation(g, best, means[-1], x, vals)
                    files.write_log(rows)

                de = differential_evolution(evaluate, space.lb, space.ub, population_size=config.ga.population_size,
                                            generations=config.ga.max_generations, seed=config.seed,
                                            callback=on_de)  # fmt: skip
                x_best, gens, n_evals, reason = de.x, de.generations, de.evaluations, "generations"
                best_hist, mean_hist = de.best, np.array(means)
    finally:
        executor.close()
    e_best = tuple(float(v) for v in space.weights(x_best)[0])
    ev = all_best["ev"]
    if ev is None or ev.e != e_best:  # resumed: the best was evaluated in an earlier session
        backend = spec.build()
        try:
            ev = backend.evaluate(e_best)
        finally:
            if hasattr(backend, "close"):
                backend.close()
    seconds = rows[-1]["seconds"] if rows else seconds_before + time.perf_counter() - started
    return OptimizeResult(config, e_best, ev, passive, gens, n_evals, seconds, reason, np.asarray(best_hist),
                          np.asarray(mean_hist), np.array([r["mean_feasible"] for r in rows]), files.out)  # fmt: skip


def fitness_noise(preset: str, settings: CosimSettings, e, seeds=range(1, 21), reference=None) -> dict[str, Any]:
    """How far the `cosim` fitness of one candidate strays over waves: the spread over `seeds`.

    Each seed is a co-simulation of passive and controlled on one wave of `settings.stop_time`,
    as one fitness evaluation of a GA run. Returns, per indicator, the mean and the standard
    deviation of the reductions and of the fitness over the seeds, beside their exact values for
    the co-simulated loop (`wavecat.sampled.CoupledLoop`, the limit of a long run) and for the
    continuous model (Lyapunov). With `reference` (other weights), also the spread of the fitness
    difference e - reference on the same waves: what a GA with common random numbers compares.
    """
    sc = get_preset(preset)
    cands = [tuple(float(x) for x in e)] + ([tuple(float(x) for x in reference)] if reference is not None else [])
    red, fit = [], []
    systems = settings.systems()
    with (
        Simulation(systems["passive"], schedule=settings.schedule, record=RECORD) as ps,
        Simulation(systems["semi_active"], schedule=settings.schedule, record=RECORD) as cs,
    ):
        for seed in seeds:
            s = dataclasses.replace(settings, wave_seed=int(seed))
            r = ps.run(stop_time=s.stop_time, start_values=s.start_values(sc, False), timeout=s.timeout)
            if r.error:
                raise RuntimeError(f"seed {seed}, passive: {r.error}")
            passive = indicator_rms(r.data, s.transient)
            row_f = []
            for c in cands:
                values = s.start_values(sc.replace(e1=c[0], e2=c[1], e3=c[2]), True)
                r = cs.run(stop_time=s.stop_time, start_values=values, timeout=s.timeout)
                if r.error:
                    raise RuntimeError(f"seed {seed}, e = {c}: {r.error}")
                rms = indicator_rms(r.data, s.transient)
                row_f.append(fitness(passive, rms, c).value)
                if c is cands[0]:
                    red.append([reduction_pct(passive, rms)[k] for k in INDICATORS])
            fit.append(row_f)
    red_a, fit_a = np.array(red), np.array(fit)
    d = round(settings.controller_step / settings.base_step)

    def exact(c):
        tuned = sc.replace(e1=c[0], e2=c[1], e3=c[2])
        dp = CoupledLoop(tuned, settings.base_step, 1, settings.schedule, controlled=False).stationary_rms()
        dc = CoupledLoop(tuned, settings.base_step, d, settings.schedule, controlled=True).stationary_rms()
        return dp, dc, analyze(tuned)

    dp, dc, lyap = exact(cands[0])
    out = {
        "e": list(cands[0]),
        "seeds": len(fit),
        "analysed_seconds": settings.stop_time - settings.transient,
        "reduction_pct": {
            k: {
                "mean": float(red_a[:, i].mean()),
                "sd": float(red_a[:, i].std(ddof=1)),
                "exact_loop": reduction_pct(dp, dc)[k],
                "lyapunov": lyap.reduction_pct[k],
            }
            for i, k in enumerate(INDICATORS)
        },  # fmt: skip
        "fitness": {
            "mean": float(fit_a[:, 0].mean()),
            "sd": float(fit_a[:, 0].std(ddof=1)),
            "exact_loop": fitness(dp, dc, cands[0]).value,
            "lyapunov": lyap.fitness.value,
        },  # fmt: skip
    }
    if reference is not None:
        rp, rc, rl = exact(cands[1])
        diff = fit_a[:, 0] - fit_a[:, 1]
        out["reference"] = list(cands[1])
        out["difference"] = {"mean": float(diff.mean()), "sd": float(diff.std(ddof=1)),
                             "exact_loop": fitness(dp, dc, cands[0]).value - fitness(rp, rc, cands[1]).value,
                             "lyapunov": lyap.fitness.value - rl.fitness.value}  # fmt: skip
    return out


def write_report(result: OptimizeResult, *, report_stop_time: float = 300.0, figures: bool = True) -> dict[str, Path]:
    """Figure 15, the RMS table (JSON + Markdown) and Figures 16-17 of the optimum into the run folder."""
    from .plots import plot_convergence

    cfg, out = result.config, result.out
    sc = get_preset(cfg.preset)
    tuned = sc.replace(e1=result.e[0], e2=result.e[1], e3=result.e[2])
    plant = state_space(tuned.vessel, tuned.wave)
    K = lqr_design(plant, tuned.weights).K.ravel()
    exact = analyze(tuned)
    paper_here = analyze(sc)  # the paper's e in this run's scenario
    printed = analyze(PRESETS["paper-as-printed"])
    d = round(cfg.cosim.controller_step / cfg.cosim.base_step)
    disc_p = CoupledLoop(tuned, cfg.cosim.base_step, 1, cfg.cosim.schedule, controlled=False).stationary_rms()
    try:
        disc_c = CoupledLoop(tuned, cfg.cosim.base_step, d, cfg.cosim.schedule, controlled=True).stationary_rms()
    except ValueError:  # the sampled loop is unstable at this e
        disc_c = RmsResult(math.inf, math.inf, math.inf, math.inf)
    ev = result.evaluation
    table = {
        k: {
            "passive_rms": getattr(result.passive, k),
            "optimum_rms": getattr(ev.rms, k) if ev.rms else math.nan,
            "reduction_pct": result.reduction_pct.get(k, math.nan),
            "exact_reduction_pct": exact.reduction_pct[k],
            "paper_e_reduction_pct": paper_here.reduction_pct[k],
            "paper_as_printed_pct": printed.reduction_pct[k],
            "paper_reported_pct": REPORTED_REDUCTION_PCT[k],
        }
        for k in INDICATORS
    }
    agreement = {
        "run": ev.value,
        "analytic": exact.fitness.value,
        "discrete_exact": fitness(disc_p, disc_c, result.e).value,
        "paper_e_analytic": paper_here.fitness.value,
        "paper_reported": REPORTED_FITNESS,
    }
    paths = {"json": out / "optimize.json", "markdown": out / "optimize.md", "figure15": out / "figure15.png"}
    report = {
        **result.summary(),
        "method": cfg.method,
        "fitness_backend": cfg.fitness,
        "preset": cfg.preset,
        "space": cfg.space,
        "seed": cfg.seed,
        "generations": result.generations,
        "stop_reason": result.stop_reason,
        "K": K.tolist(),
        "table": table,
        "fitness_agreement": agreement,
        "config": cfg.to_dict(),
        "overrides": [list(o) for o in cfg.cosim.overrides],
        "history": {
            "best": result.best.tolist(),
            "mean": result.mean.tolist(),
            "mean_feasible": result.mean_feasible.tolist(),
        },  # fmt: skip
    }
    paths["json"].write_text(json.dumps(report, indent=2))
    paths["markdown"].write_text(report_markdown(report))
    plot_convergence(result.best, result.mean_feasible, paths["figure15"], penalty=PENALTY,
                     title=f"Figure 15 ({cfg.method}, {cfg.fitness} fitness, {cfg.preset}, {cfg.space})")  # fmt: skip
    if figures and ev.rms is not None:  # no figures of a candidate that failed
        from .compare import compare_systems, write_comparison

        cmp = compare_systems(cfg.preset, systems_dir=Path(cfg.cosim.systems_dir), stop_time=report_stop_time,
                              transient=min(5.0, 0.1 * report_stop_time), seed=cfg.cosim.wave_seed,
                              scenario=tuned, overrides=cfg.cosim.overrides_for(True),
                              passive_overrides=cfg.cosim.overrides_for(False))  # fmt: skip
        for k, p in write_comparison(cmp, out).items():
            paths[k if k.startswith("figure") else f"compare_{k}"] = p
    return paths


def report_markdown(report: dict[str, Any]) -> str:
    """The Markdown of optimize.md: best e, K, the RMS/reduction table and the fitness agreement."""
    b, t, a = report["best"], report["table"], report["fitness_agreement"]
    names = {"acc": "cabin acceleration zs'' [m/s²]", "travel": "suspension travel zs − zu [m]",
             "pontoon": "pontoon displacement zu − w [m]"}  # fmt: skip
    lines = [
        f"# LQR weights tuned by {report['method'].upper()} ({report['fitness_backend']} fitness, "
        f"preset {report['preset']}, {report['space']} space, seed {report['seed']})",
        "",
        f"Best e = ({b['e1']:.6g}, {b['e2']:.6g}, {b['e3']:.6g}), fitness (19) = {report['fitness']:.6g} after "
        f"{report['generations']} generations, {report['evaluations']} evaluations, {report['seconds']:.1f} s.",
        "",
        "K = [" + ", ".join(f"{k:.6g}" for k in report["K"]) + "] (U = −K x, x = [zs', zu', zs, zu, w])",
        "",
        "| indicator | passive RMS | optimum RMS | reduction, this run | exact (Lyapunov) at this e | paper's e, "
        "same scenario | paper-as-printed preset | paper reported |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, row in t.items():
        lines.append(
            f"| {names[k]} | {row['passive_rms']:.4g} | {row['optimum_rms']:.4g} | {row['reduction_pct']:.2f} % | "
            f"{row['exact_reduction_pct']:.2f} % | {row['paper_e_reduction_pct']:.2f} % | "
            f"{row['paper_as_printed_pct']:.2f} % | {row['paper_reported_pct']:.2f} % |"
        )
    lines += [
        "",
        "| fitness (19) | value |",
        "|---|---|",
        f"| this run ({report['fitness_backend']}) | {a['run']:.5f} |",
        f"| analytic (Lyapunov) at this e | {a['analytic']:.5f} |",
        f"| exact co-simulated loop at this e | {a['discrete_exact']:.5f} |",
        f"| paper's e, same scenario (analytic) | {a['paper_e_analytic']:.5f} |",
        f"| paper reported | {a['paper_reported']:.5f} |",
        "",
    ]
    if report.get("overrides"):
        sets = ", ".join(f"{c}.{v} = {x}" for c, v, x in report["overrides"])
        lines += [f"Co-simulated with {sets}; the exact (Lyapunov, loop) values are those of the linear pontoon "
                  "with the ideal actuator.", ""]  # fmt: skip
    return "\n".join(lines)
