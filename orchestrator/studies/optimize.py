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
import json
import logging
import math
import os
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
from wavecat.presets import get_preset
from wavecat.tuning import (
    SPACES,
    AnalyticFitness,
    Evaluation,
    SearchSpace,
    differential_evolution,
)

from .cosim_fitness import BACKENDS, CosimSettings, FitnessSpec, cosim_baseline, one_blas_thread
from .executors import Executor, Interrupted, Sigint

log = logging.getLogger("wavecat.optimize")

METHODS = ("ga", "de")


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
            raise InvalidValue("method", self.method, f"one of {', '.join(METHODS)}")
        if self.fitness not in BACKENDS:
            raise InvalidValue("fitness", self.fitness, f"one of {', '.join(BACKENDS)}")
        if self.space not in SPACES:
            raise InvalidValue("space", self.space, f"one of {', '.join(SPACES)}")
        get_preset(self.preset)
        SearchSpace(self.space, self.bounds)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InvalidValue("seed", self.seed, "an integer >= 0")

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
    executor = Executor(workers, scheduler)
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
        with Sigint() as sigint, one_blas_thread():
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
