"""Section 4.3 with FMUs: the GA tunes the controller FMU's e1, e2, e3 over co-simulations.

The run driver (`run_optimize`): the backend (`wavecat.orchestrator.studies.cosim_fitness`) on
an executor (`wavecat.orchestrator.studies.executors`), a progress bar per generation, a log per
generation (``generations.csv`` / ``.json``) and per candidate (``evaluations.csv``), a checkpoint
after every generation (``checkpoint.json``, written atomically), ``resume=True`` to continue a
killed run with the same result, and Ctrl-C: the running generation is abandoned, the checkpoint
of the last finished one is kept and the run exits (resume it later). A candidate whose
co-simulation fails (FMU error, non-finite output, timeout, divergence) gets its graded failure
fitness, is logged, and the run goes on. The report is `wavecat.orchestrator.studies.optimize_report`.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import logging
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from tqdm import tqdm

from wavecat.analysis import E_BOUNDS, PENALTY, RmsResult, reduction_pct
from wavecat.ga import GaOptions, GaState, ga
from wavecat.params import InvalidValue
from wavecat.presets import DEFAULT_PRESET, get_preset
from wavecat.tuning import (
    Evaluation,
    SearchSpace,
    differential_evolution,
)

from ..cosim import read_bounded
from . import options
from .cosim_fitness import (
    Baseline,
    CosimSettings,
    FitnessSpec,
    analytic_backend,
    cosim_baseline,
    design_limits,
)
from .executors import Executor, Interrupted, Sigint
from .processes import one_blas_thread
from .result import write_atomic, write_json

__all__ = ["METHODS", "OptimizeConfig", "OptimizeResult", "OptimizeRun", "generation_line", "run_optimize"]

log = logging.getLogger("wavecat.optimize")

METHODS = options.OPTIONS["method"].valid


@dataclass(frozen=True)
class OptimizeConfig:
    """Everything that defines a tuning run (saved as config.json in its folder)."""

    method: str = "ga"  #: "ga" (Table 2) or "de" (scipy differential evolution, the cross-check)
    fitness: str = "cosim"  #: "cosim" or "analytic"
    preset: str = DEFAULT_PRESET
    space: str = "linear"  #: "linear" (the paper) or "log10"
    bounds: tuple[float, float] = E_BOUNDS  #: eq (20)
    seed: int = 0
    ga: GaOptions = field(default_factory=GaOptions)
    cosim: CosimSettings = field(default_factory=CosimSettings)
    figures: str = "auto"  #: the report's Figures 16-17 (`--figures`): kept here so that a resumed run keeps them
    report_stop_time: float = 300.0  #: co-simulated time of Figures 16-17 [s]

    def __post_init__(self) -> None:
        options.check(method=self.method, fitness=self.fitness, space=self.space, preset=self.preset,
                      ga_seed=self.seed, figures=self.figures, report_stop_time=self.report_stop_time)  # fmt: skip
        SearchSpace(self.space, self.bounds)
        if self.fitness == "analytic" and self.cosim.objective != "eq19" and self.cosim.sea_state is None:
            raise InvalidValue("objective", self.cosim.objective, "eq19 with the analytic fitness without a sea "
                               "state (the comfort measures are of a sea record: give --sea-state)")  # fmt: skip
        if self.fitness == "analytic" and self.cosim.strut_actuator != "active":
            raise InvalidValue("fitness", self.fitness, "cosim with --strut-actuator dissipative (a damper's loop is "
                               "not linear: no analytic fitness)")  # fmt: skip
        design_limits(get_preset(self.preset), self.cosim.constraints)  # the craft's limits need a craft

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


class _RunFiles:
    """The run folder: config, baseline, checkpoint, per-generation and per-candidate logs."""

    def __init__(self, out: Path):
        self.out = out
        self.config, self.checkpoint = out / "config.json", out / "checkpoint.json"
        self.generations_csv, self.generations_json = out / "generations.csv", out / "generations.json"
        self.evaluations_csv = out / "evaluations.csv"

    def start(self, config: OptimizeConfig, baseline: Baseline) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        saved = {"config": config.to_dict(), "passive": baseline.rms._asdict(), "passive_measure": baseline.measure}
        write_atomic(self.config, json.dumps(saved, indent=2))
        with self.evaluations_csv.open("w", newline="") as fh:
            csv.writer(fh).writerow(_EVAL_FIELDS)

    def fitness_of_saved_run(self) -> str | None:
        """The fitness backend of the run saved in the folder (None if its config.json cannot be read)."""
        try:
            return json.loads(self.config.read_text())["config"]["fitness"]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def load(self) -> tuple[OptimizeConfig, Baseline, dict[str, Any]]:
        if not self.checkpoint.is_file() or not self.config.is_file():
            raise ValueError(f"{self.out} holds no run to resume (no config.json and checkpoint.json)")
        cfg = json.loads(read_bounded(self.config, "text"))
        ck = json.loads(read_bounded(self.checkpoint, "text"))
        # drop candidates logged after the checkpoint (the abandoned generation)
        keep_gen = ck["state"]["generation"]
        with io.StringIO(read_bounded(self.evaluations_csv, "table").decode(), newline="") as fh:
            rows = [r for r in csv.reader(fh)]
        with self.evaluations_csv.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(_EVAL_FIELDS)
            w.writerows(r for r in rows[1:] if r and int(r[0]) <= keep_gen)
        baseline = Baseline(RmsResult(**cfg["passive"]), cfg.get("passive_measure"))
        return OptimizeConfig.from_dict(cfg["config"]), baseline, ck

    def log_evaluations(self, generation: int, evs: list[Evaluation]) -> None:
        with self.evaluations_csv.open("a", newline="") as fh:
            w = csv.writer(fh)
            for ev in evs:
                f = ev.fitness
                w.writerow([generation, *(repr(x) for x in ev.e), repr(f.value), repr(f.objective), int(f.feasible),
                            *(repr(r) for r in f.ratios), f"{ev.seconds:.4f}", ev.error or ""])  # fmt: skip

    def save(self, state: GaState, rows: list[dict], seconds: float) -> None:
        write_atomic(self.checkpoint, json.dumps({"state": json.loads(state.to_json()), "log": rows,
                                                   "seconds": seconds}))  # fmt: skip
        self.write_log(rows)

    def write_log(self, rows: list[dict]) -> None:
        with self.generations_csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=_GEN_FIELDS)
            w.writeheader()
            w.writerows(rows)
        write_json(self.generations_json, rows, indent=1, atomic=True)  # a result file: NaN (no feasible one) null


def _baseline(config: OptimizeConfig) -> Baseline:
    if config.fitness == "analytic":
        backend = analytic_backend(get_preset(config.preset), config.cosim)
        return Baseline(backend.passive, getattr(backend, "passive_measure", None))
    return cosim_baseline(get_preset(config.preset), config.cosim)


def generation_line(row: dict[str, Any], feasible: int, population: int) -> str:
    """The progress line of one generation: the best, how many members are feasible and their mean
    (the plain mean would mix in the failure penalties of 10^6), the best e, evaluations and time."""
    if feasible:
        members = f"{feasible}/{population} feasible, mean {row['mean_feasible']:.6g}"
    else:
        members = f"none of {population} feasible (best is a penalty)"
    return (
        f"generation {row['generation']:3d}: best {row['best']:.6g}  {members}  e = ({row['e1']:.6g}, "
        f"{row['e2']:.6g}, {row['e3']:.6g})  [{row['evaluations']} evaluations, {row['seconds']:.1f} s]"
    )


class OptimizeRun:
    """One tuning run: its folder (`_RunFiles`), the backend on an executor, and the log of its generations.

    `OptimizeRun.new` starts a run, `OptimizeRun.resume` continues one from its checkpoint, and
    `execute` runs the optimiser to the end (see `run_optimize`).
    """

    def __init__(self, config: OptimizeConfig, files: _RunFiles, baseline: Baseline, state: GaState | None = None,
                 rows: list[dict] | None = None, seconds_before: float = 0.0):  # fmt: skip
        self.config, self.files, self.passive, self.state = config, files, baseline.rms, state
        self.rows, self.seconds_before = rows if rows is not None else [], seconds_before
        self.space = SearchSpace(config.space, config.bounds)
        cosim = config.fitness == "cosim"
        self.spec = FitnessSpec(config.fitness, get_preset(config.preset), config.cosim, baseline if cosim else None)
        self.generation = 0 if state is None else state.generation + 1
        self.evs: list[Evaluation] = []  #: the running generation's candidates
        self.best: Evaluation | None = None  #: the best candidate evaluated in this session

    @classmethod
    def new(cls, config: OptimizeConfig, out: Path) -> OptimizeRun:
        """A fresh run in `out`; a folder holding a co-simulated run's checkpoint is refused, an analytic one's
        replaced (it takes seconds to recompute)."""
        files = _RunFiles(out)
        if files.checkpoint.exists():
            if files.fitness_of_saved_run() != "analytic":
                raise ValueError(f"{files.out} already holds a run (checkpoint.json): resume it (--resume), discard "
                                 "it (--force) or choose another folder")  # fmt: skip
            files.checkpoint.unlink()
        baseline = _baseline(config)
        files.start(config, baseline)
        return cls(config, files, baseline)

    @classmethod
    def resume(cls, out: Path) -> OptimizeRun:
        """The run in `out`, after the generation of its checkpoint."""
        files = _RunFiles(out)
        config, baseline, ck = files.load()
        if config.method != "ga":
            raise ValueError("only GA runs can be resumed (method = ga)")
        state = GaState.from_json(json.dumps(ck["state"]))
        log.info("resuming %s after generation %d", files.out, state.generation)
        return cls(config, files, baseline, state, ck["log"], float(ck["seconds"]))

    def evaluate(self, Y: np.ndarray) -> np.ndarray:
        """The fitness of the rows of Y (points of the search space): one generation, with a progress bar."""
        E = self.space.weights(Y)
        g = self.generation
        # disable=None: off when stderr is no terminal
        bar = tqdm(total=len(E), desc=f"generation {g:3d}", unit="eval", file=sys.stderr, leave=False,
                   disable=None if self.progress else True, dynamic_ncols=True)  # fmt: skip
        with bar:
            self.evs = self.executor.evaluate(self.spec, E, self.sigint, bar.update)
        for ev in self.evs:
            if ev.error:
                log.info("generation %d: candidate e = %s failed: %s", g, ev.e, ev.error)
            if self.best is None or ev.value < self.best.value:
                self.best = ev
        return np.array([ev.value for ev in self.evs])

    def finish_generation(self, g: int, best: float, mean: float, x_best: np.ndarray, scores) -> None:
        """Log generation g (its candidates and a row of generations.csv) and print its line."""
        evs, rows = self.evs, self.rows
        self.files.log_evaluations(g, evs)
        e = self.space.weights(x_best)[0]
        ok = [v for v in scores if v < PENALTY]  # feasible members of the generation
        rows.append({"generation": g, "evaluations": (rows[-1]["evaluations"] if rows else 0) + len(evs),
                     "best": best, "mean": mean, "mean_feasible": float(np.mean(ok)) if ok else math.nan,
                     "e1": float(e[0]), "e2": float(e[1]), "e3": float(e[2]),
                     "feasible_fraction": len(ok) / len(scores) if len(scores) else math.nan,  # the population
                     "failed": sum(ev.error is not None for ev in evs),
                     "seconds": self.seconds_before + time.perf_counter() - self.started})  # fmt: skip
        if self.progress:
            print(generation_line(rows[-1], len(ok), len(scores)), file=sys.stderr)
        self.generation = g + 1

    def _ga(self, stop_after: int | None):
        def on_generation(st: GaState) -> bool:
            self.finish_generation(st.generation, st.best[-1], st.mean[-1], np.array(st.best_x[-1]), st.scores)
            self.files.save(st, self.rows, self.rows[-1]["seconds"])
            return stop_after is not None and st.generation >= stop_after

        c = self.config
        res = ga(self.evaluate, self.space.lb, self.space.ub, c.ga, seed=c.seed, state=self.state,
                 callback=on_generation)  # fmt: skip
        if res.stop_reason == "callback":
            raise Interrupted
        return res.x, res.generations, res.evaluations, res.stop_reason, res.best, res.mean

    def _de(self):
        means: list[float] = []

        def on_generation(g: int, best: float, x: np.ndarray) -> None:
            vals = [ev.value for ev in self.evs]
            finite = [v for v in vals if math.isfinite(v)]
            means.append(float(np.mean(finite)) if finite else math.inf)
            self.finish_generation(g, best, means[-1], x, vals)
            self.files.write_log(self.rows)

        c = self.config
        de = differential_evolution(self.evaluate, self.space.lb, self.space.ub, population_size=c.ga.population_size,
                                    generations=c.ga.max_generations, seed=c.seed, callback=on_generation)  # fmt: skip
        return de.x, de.generations, de.evaluations, "generations", de.best, np.array(means)

    def execute(self, *, workers: int = 1, scheduler: str | None = None, progress: bool = True,
                stop_after: int | None = None) -> OptimizeResult:  # fmt: skip
        """Run the optimiser to its end on `workers` processes (or a Dask `scheduler`); see `run_optimize`."""
        self.progress, self.executor = progress, Executor(workers, scheduler)
        self.started = time.perf_counter()
        try:
            with Sigint() as self.sigint, one_blas_thread():
                if self.config.method == "ga":
                    x_best, gens, n_evals, reason, best_hist, mean_hist = self._ga(stop_after)
                else:
                    x_best, gens, n_evals, reason, best_hist, mean_hist = self._de()
        finally:
            self.executor.close()
        e_best = tuple(float(v) for v in self.space.weights(x_best)[0])
        ev = self.best
        if ev is None or ev.e != e_best:  # resumed: the best was evaluated in an earlier session
            backend = self.spec.build()
            try:
                ev = backend.evaluate(e_best)
            finally:
                if hasattr(backend, "close"):
                    backend.close()
        rows = self.rows
        seconds = rows[-1]["seconds"] if rows else self.seconds_before + time.perf_counter() - self.started
        return OptimizeResult(self.config, e_best, ev, self.passive, gens, n_evals, seconds, reason,
                              np.asarray(best_hist), np.asarray(mean_hist),
                              np.array([r["mean_feasible"] for r in rows]), self.files.out)  # fmt: skip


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
        Run folder: config.json, checkpoint.json, generations.csv/.json, evaluations.csv. A folder
        that holds a co-simulated run's checkpoint is refused (resume it, or remove it); one that
        holds an analytic run is replaced, since it takes seconds to compute again.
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
        Bad options, a folder that already holds a co-simulated run, or nothing to resume.
    Interrupted
        After Ctrl-C (or `stop_after`); the checkpoint of the last finished generation is kept.
    """
    run = OptimizeRun.resume(Path(out)) if resume else OptimizeRun.new(config or OptimizeConfig(), Path(out))
    return run.execute(workers=workers, scheduler=scheduler, progress=progress, stop_after=stop_after)
