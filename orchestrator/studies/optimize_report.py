"""The report of a tuning run: Figure 15, best e and K, the RMS table beside the paper's, Figures 16-17.

Figure 15 (convergence), best e and K, the RMS and reduction table beside the paper's values and
the exact predictions, Figures 16-17 from a co-simulation of the optimum; PNG, JSON, CSV and
Markdown.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

from wavecat.analysis import E_BOUNDS, PENALTY, RmsResult, analyze, fitness, fitness_band, reduction_pct
from wavecat.design import gaussian_on_stops
from wavecat.exceptions import InvalidValue
from wavecat.ga import GaOptions
from wavecat.indicators import EQ19, INDICATORS
from wavecat.lqg_loop import EstimatedLoop
from wavecat.params import Scenario
from wavecat.presets import DEFAULT_PRESET, PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT, get_preset
from wavecat.sampled import stationary_pair
from wavecat.vessel_analysis import mimo_lqr

from ..fmubuild import SYSTEMS_DIR
from . import options
from .compare import pair_names
from .cosim_fitness import CosimSettings, VesselAnalytic, design_limits
from .loops import LoopPair
from .optimize import OptimizeConfig, OptimizeResult, run_optimize
from .result import StudyResult, write_json

__all__ = ["report_markdown", "run_optimize_study", "write_report"]


def _value(x: float) -> str:
    return "– (not modelled: the half and whole vessel's sampled loop)" if x != x else f"{x:.5f}"


def _k_line(report: dict[str, Any]) -> str:
    K = report["K"]
    if K and isinstance(K[0], list):  # the MIMO LQR: one row per end
        return (f"K: {len(K)} × {len(K[0])} (one row per pontoon end's force, one column per state of the design "
                "model, `wavecat.vessels.VesselModel.design_model`), in optimize.json.")  # fmt: skip
    return "K = [" + ", ".join(f"{k:.6g}" for k in K) + "] (U = −K x, x = [zs', zu', zs, zu, w])"


def write_report(result: OptimizeResult, *, report_stop_time: float = 300.0, figures: bool = True) -> dict[str, Path]:
    """Figure 15, the RMS table (JSON + Markdown) and Figures 16-17 of the optimum into the run folder."""
    from .plots import plot_convergence

    cfg, out = result.config, result.out
    sc = get_preset(cfg.preset)
    tuned = sc.replace(e1=result.e[0], e2=result.e[1], e3=result.e[2])
    exact, paper_here, printed, discrete, K = _predictions(cfg, sc, tuned)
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
        for k in EQ19
    }
    objective = cfg.cosim.objective
    agreement = {
        "run": ev.value,
        "run_eq19": fitness(result.passive, ev.rms, result.e).value if ev.rms else math.nan,
        "analytic": exact.fitness.value,
        "discrete_exact": discrete,
        "paper_e_analytic": paper_here.fitness.value,
        "paper_reported": REPORTED_FITNESS,
    }
    paths = {"json": out / "optimize.json", "markdown": out / "optimize.md", "figure15": out / "figure15.png"}
    report = {
        **result.summary(),
        "method": cfg.method,
        "fitness_backend": cfg.fitness,
        "objective": objective,
        "sea_state": cfg.cosim.sea_state,
        "constraints": _constraints(cfg, sc, ev),
        "speed_kn": cfg.cosim.speed_kn,
        "heading": cfg.cosim.heading,
        "preset": cfg.preset,
        "vessel": cfg.cosim.vessel,
        "space": cfg.space,
        "seed": cfg.seed,
        "generations": result.generations,
        "stop_reason": result.stop_reason,
        "K": K,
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
    cmp = None
    if figures and ev.rms is not None:  # no figures of a candidate that failed
        from .compare import compare_systems

        loops = LoopPair.read(cfg.cosim.systems_dir, names=pair_names(cfg.cosim.vessel, cfg.cosim.feedback,
                                                                      cfg.cosim.force_at))  # fmt: skip
        cmp = compare_systems(tuned, loops=loops, name=cfg.preset,
                              stop_time=report_stop_time, transient=min(5.0, 0.1 * report_stop_time),
                              seed=cfg.cosim.wave_seed, overrides=cfg.cosim.overrides_for(True),
                              passive_overrides=cfg.cosim.overrides_for(False), sea=cfg.cosim.sea(sc))  # fmt: skip
        report["figures_air"] = {"stop_time": report_stop_time, **{k: a._asdict() for k, a in cmp.air.items()}}
        report["figures_validity"] = {k: v.as_dict() for k, v in cmp.validity.items()}
    write_json(paths["json"], report)
    paths["markdown"].write_text(report_markdown(report))
    plot_convergence(result.best, result.mean_feasible, paths["figure15"], penalty=PENALTY,
                     title=f"Figure 15 ({cfg.method}, {cfg.fitness} fitness, {cfg.preset}, {cfg.space})")  # fmt: skip
    if cmp is not None:
        from .compare import write_comparison

        for k, p in write_comparison(cmp, out).items():
            paths[k if k.startswith("figure") else f"compare_{k}"] = p
    return paths


def _lqg_rms(tuned: Scenario, cfg: OptimizeConfig) -> RmsResult:
    """The exact stationary RMS of the output-feedback loop at the run's steps (inf where it is not stable, nan
    under jacobi, whose sensor stage `EstimatedLoop` does not model)."""
    if cfg.cosim.schedule != "zero-delay":
        return RmsResult(math.nan, math.nan, math.nan, math.nan)
    try:
        return EstimatedLoop(tuned, cfg.cosim.base_step, cfg.cosim.decimation,
                             force_at=cfg.cosim.force_at).stationary_rms()  # fmt: skip
    except ValueError as exc:
        if "not stable" not in str(exc):
            raise
        return RmsResult(math.inf, math.inf, math.inf, math.inf)


def _predictions(cfg: OptimizeConfig, sc: Scenario, tuned: Scenario) -> tuple:
    """The exact predictions beside a run: at its optimum, at the paper's e in its scenario, of the paper-as-printed
    preset (each with .reduction_pct and .fitness), the exact co-simulated loop's fitness and K (a list).

    The quarter vessel: eq (4)'s Lyapunov RMS and the sampled loop at the run's steps (`wavecat.sampled`). The
    half and whole vessel: the continuous loop with the ends' delays (`VesselAnalytic`); their sampled loop is not
    modelled (nan), and K is one row per end over the design model's states.
    """
    if cfg.cosim.vessel == "quarter":
        f = cfg.cosim.force_at
        exact = analyze(tuned, f)
        if f == "strut" and (cfg.cosim.schedule != "zero-delay" or cfg.cosim.strut_actuator != "active"):
            # the strut's loop is modelled under zero-delay, and a damper's is not linear
            disc_p = disc_c = RmsResult(math.nan, math.nan, math.nan, math.nan)
        else:
            disc_p, disc_c = stationary_pair(tuned, cfg.cosim.base_step, cfg.cosim.decimation, cfg.cosim.schedule, f)
        if cfg.cosim.feedback == "output":  # the LQG loop the run co-simulated (zero-delay: wavecat.lqg_loop)
            disc_c = _lqg_rms(tuned, cfg)
        return (exact, analyze(sc, f), analyze(PRESETS[DEFAULT_PRESET], f),
                fitness(disc_p, disc_c, tuned.weights.e).value, exact.lqr.K.ravel().tolist())  # fmt: skip

    def at(scenario: Scenario) -> _Exact:
        backend = VesselAnalytic(scenario, cfg.cosim.vessel, cfg.cosim.force_at)
        ev = backend.evaluate(scenario.weights.e)
        red = reduction_pct(backend.passive, ev.rms) if ev.rms is not None else dict.fromkeys(EQ19, math.nan)
        return _Exact(red, ev.fitness, backend)

    exact = at(tuned)
    K = mimo_lqr(exact.backend.model, tuned.weights, tuned.wave, cfg.cosim.force_at).K
    return exact, at(sc), at(PRESETS[DEFAULT_PRESET]), math.nan, K.tolist()


class _Exact(NamedTuple):
    reduction_pct: dict[str, float]
    fitness: Any
    backend: Any


def _constraints(cfg: OptimizeConfig, sc, ev) -> dict[str, Any]:
    """What the candidates were held to: eq (21), or the craft's limits and the optimum's values of them."""
    limits = design_limits(sc, cfg.cosim.constraints)
    if limits is None:
        return {"kind": "eq21"}
    out = {
        "kind": "craft",
        "force_rms_limit": limits.force_rms,
        "stroke": limits.stroke,
        "on_stops_limit": limits.on_stops,
    }
    if ev.rms is not None:
        out["force_rms"] = ev.rms.U
        if cfg.fitness == "analytic":  # the linear model's Gaussian share; a co-simulated run measured its own
            out["on_stops"] = gaussian_on_stops(ev.rms.travel, limits.stroke)
    return out


def _constraints_lines(report: dict[str, Any]) -> list[str]:
    c = report.get("constraints", {"kind": "eq21"})
    if c["kind"] == "eq21":
        return ["Constraints: eq (21), every RMS ratio below 1 (the paper's).", ""]
    got = "" if "force_rms" not in c else f"; the optimum's {c['force_rms']:.4g} N"
    on = "" if "on_stops" not in c else f"; the optimum's {100 * c['on_stops']:.3g} % (Gaussian, the linear model)"
    return ["Constraints: the craft's (`--constraints craft`, docs/control.md), in place of eq (21):",
            f"- the force budget RMS U <= {c['force_rms_limit']:.4g} N{got};",
            f"- the struts on their end stops (stroke +-{c['stroke']:.4g} m) at most "
            f"{100 * c['on_stops_limit']:.3g} % of the time{on}.", ""]  # fmt: skip


def report_markdown(report: dict[str, Any]) -> str:
    """The Markdown of optimize.md: best e, K, the RMS/reduction table and the fitness agreement."""
    b, t, a = report["best"], report["table"], report["fitness_agreement"]
    names = {k: f"{INDICATORS[k].label} [{INDICATORS[k].pretty_unit}]" for k in EQ19}
    objective = report.get("objective", "eq19")
    what = {"eq19": "fitness (19)", "wrms": "objective: Wk-weighted RMS ratio", "msdv": "objective: MSDV ratio"}
    sea = (f", sea state {report['sea_state']} at {report['speed_kn']:g} kn, heading {report['heading']:g}°"
           if report.get("sea_state") is not None else ", wave of eq (3)")  # fmt: skip
    vessel = report.get("vessel", "quarter")
    which = "" if vessel == "quarter" else f", {vessel} vessel"
    lqg = report["config"]["cosim"].get("feedback", "state") == "output"
    which += ", the LQG on the craft's sensors (output feedback)" if lqg else ""
    which += ", the force in the strut" if report["config"]["cosim"].get("force_at", "pontoon") == "strut" else ""
    which += " (a controllable damper)" if report["config"]["cosim"].get("strut_actuator") == "dissipative" else ""
    lines = [
        f"# LQR weights tuned by {report['method'].upper()} ({report['fitness_backend']} fitness, "
        f"preset {report['preset']}{which}, {report['space']} space, seed {report['seed']}{sea})",
        "",
        f"Best e = ({b['e1']:.6g}, {b['e2']:.6g}, {b['e3']:.6g}), {what[objective]} = {report['fitness']:.6g} after "
        f"{report['generations']} generations, {report['evaluations']} evaluations, {report['seconds']:.1f} s.",
        "",
        _k_line(report),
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
        *_constraints_lines(report),
        "| fitness | value |",
        "|---|---|",
        *(
            [
                f"| this run's objective ({objective}, controlled / passive) | {a['run']:.5f} |",
                f"| this run, eq (19) of its RMS | {a['run_eq19']:.5f} |",
            ]
            if objective != "eq19"
            else [f"| this run ({report['fitness_backend']}) | {a['run']:.5f} |"]
        ),
        f"| analytic (Lyapunov{', full-state LQR' if lqg else ''}) at this e | {a['analytic']:.5f} |",
        f"| exact co-simulated loop{' (the LQG)' if lqg else ''} at this e | {_value(a['discrete_exact'])} |",
        f"| paper's e, same scenario (analytic) | {a['paper_e_analytic']:.5f} |",
        f"| paper reported | {a['paper_reported']:.5f} |",
        "",
    ]
    air = report.get("figures_air")
    cosim = report["config"]["cosim"]
    if report["fitness_backend"] == "cosim":
        lines += [f"\"Reduction, this run\" is over the run's window: {cosim['stop_time']:g} s co-simulated at "
                  f"{cosim['base_step']:g} s / {cosim['controller_step']:g} s, the first {cosim['transient']:g} s "
                  "left out." + (" Figures 16-17 beside this file are of a longer run (below), so their reductions "
                                 "differ by the scatter of the window." if air else ""), ""]  # fmt: skip
    if air:
        a, b = air["passive"], air["controlled"]
        lines += [f"Figures 16-17 ({air['stop_time']:g} s at 1 ms): the pontoon is out of the water (zu − w above "
                  f"{1e3 * a['static_deflection']:.1f} mm) {100 * b['fraction']:.2f} % of the time at the optimum, "
                  f"{b['events']} take-offs (passive: {100 * a['fraction']:.2f} %, {a['events']}).", ""]  # fmt: skip
        for key, label in (("passive", "passive"), ("controlled", "optimum")):
            v = report.get("figures_validity", {}).get(key)
            if v is not None:
                state = "inside the model's limits" if v["ok"] else "outside the model: " + "; ".join(v["problems"])
                lines.append(f"- Validity of the {label} run: RMS(zu − w) / x_s = {v['contact_ratio']:.3g}, RMS U / W "
                             f"= {v['force_ratio']:.3g}: {state} (`wavecat.indicators.validity`).")  # fmt: skip
        lines.append("")
    else:
        lines += ["Figures 16-17: not drawn (`wavecat optimize --figures cosim` co-simulates them for the optimum).",
                  ""]  # fmt: skip
    if report.get("sea_state") is not None:
        lines += ["The run's RMS and objective are of the sea state; the exact (Lyapunov, loop) values are of the "
                  "preset's wave of eq (3), which the LQR is designed on.", ""]  # fmt: skip
    if report.get("overrides"):
        sets = ", ".join(f"{c}.{v} = {x}" for c, v, x in report["overrides"])
        lines += [f"Co-simulated with {sets}; the exact (Lyapunov, loop) values are those of the linear pontoon "
                  "with the ideal actuator.", ""]  # fmt: skip
    return "\n".join(lines)


def run_optimize_study(*, method: str = "ga", fitness: str = "cosim", preset: str = DEFAULT_PRESET,
                       space: str = "linear", bounds: Sequence[float] = E_BOUNDS, ga_seed: int = 0,
                       objective: str = "eq19", constraints: str = "eq21", sea_state: int | None = None,
                       speed_kn: float = 30.0,
                       heading: float = 180.0, vessel: str = "quarter", feedback: str = "state",
                       force_at: str = "pontoon", strut_actuator: str = "active", systems: Path | None = None,
                       set: Sequence[str] = (),  # noqa: A002
                       out: Path = Path("results/optimize"), force: bool = False, resume: Path | None = None,
                       workers: int = 1, scheduler: str | None = None, stop_after: int | None = None,
                       report_stop_time: float = 300.0, figures: str = "auto", progress: bool = True,
                       **settings: Any) -> StudyResult:  # fmt: skip
    """``wavecat optimize``: tune e1, e2, e3 (`run_optimize`) and write the report (`write_report`) into `out`.

    `settings` are the GA options (`wavecat.ga.GaOptions`: population_size, elite_count, ...) and the
    co-simulation settings (`CosimSettings`: base_step, controller_step, stop_time, transient, wave_seed,
    schedule, timeout). With `resume`, the run in that folder continues and its config.json defines it.

    Raises
    ------
    Interrupted
        Ctrl-C or `stop_after`: the checkpoint is kept; the message says how to resume.
    Terminated
        SIGTERM: the run stops at once, the checkpoint of the last finished generation kept (the message says how
        to resume).
    RunFailed
        A co-simulation the run needs whole failed (the passive baseline), or a worker is stuck.
    """
    import shutil

    from ..cosim import RUN_PROGRESS
    from .executors import Interrupted, Stuck
    from .processes import Terminated
    from .system_commands import design_notes, start_values

    ga_fields = {f.name for f in dataclasses.fields(GaOptions)}
    cosim_fields = {"base_step", "controller_step", "stop_time", "transient", "wave_seed", "schedule", "timeout"}
    unknown = {*settings} - ga_fields - cosim_fields
    if unknown:
        raise TypeError(f"run_optimize_study() got unexpected keyword arguments: {', '.join(sorted(unknown))}")
    options.check(figures=figures, stop_after=stop_after, workers=workers, report_stop_time=report_stop_time)
    options.check_bounds(bounds)
    if scheduler is not None:
        host, sep, port = scheduler.removeprefix("tcp://").rpartition(":")
        if not (scheduler.startswith("tcp://") and sep and host and port.isdigit() and 0 < int(port) < 65536):
            raise InvalidValue("scheduler", scheduler, "tcp://HOST:PORT")
    options.check(vessel=vessel, feedback=feedback, force_at=force_at)
    pair = pair_names(vessel, feedback, force_at)
    if feedback == "output" and fitness != "cosim":
        raise InvalidValue("fitness", fitness, "cosim with --feedback output (the analytic fitness is the "
                           "full-state LQR's)")  # fmt: skip
    folder = Path(systems or SYSTEMS_DIR)
    overrides: tuple = ()
    notes: list[str] = []
    if set:
        loops = LoopPair.read(folder, names=pair)
        typed = start_values(loops.controlled, set, loops.roles())
        notes = design_notes(loops.controlled, typed, loops.roles())
        overrides = tuple(sorted((c, v, x) for c, vals in typed.items() for v, x in vals.items()))
    cosim = CosimSettings(systems_dir=str(folder), vessel=vessel, feedback=feedback, force_at=force_at,
                          strut_actuator=strut_actuator, overrides=overrides,
                          objective=objective, constraints=constraints,
                          sea_state=sea_state, speed_kn=speed_kn, heading=heading,
                          **{k: v for k, v in settings.items() if k in cosim_fields})  # fmt: skip
    ga = GaOptions(**{k: v for k, v in settings.items() if k in ga_fields})
    config = OptimizeConfig(method=method, fitness=fitness, preset=preset, space=space, bounds=tuple(bounds),
                            seed=ga_seed, ga=ga, cosim=cosim, figures=figures,
                            report_stop_time=report_stop_time)  # fmt: skip
    where = resume if resume is not None else out
    if force and resume is None and where.exists():
        shutil.rmtree(where)
    token = RUN_PROGRESS.set(None)  # the GA has its own bar per generation, not one per candidate
    try:
        result = run_optimize(config, where, resume=resume is not None, workers=workers, scheduler=scheduler,
                              progress=progress, stop_after=stop_after)  # fmt: skip
    except Interrupted:
        raise Interrupted(f"interrupted; the checkpoint is kept: wavecat optimize --resume {where}") from None
    except Terminated:
        raise Terminated(f"terminated; the checkpoint is kept: wavecat optimize --resume {where}") from None
    except Stuck as exc:
        raise Stuck(exc.what, f"{exc.error}; resume it: wavecat optimize --resume {where}") from None
    finally:
        RUN_PROGRESS.reset(token)  # the report's Figures 16-17 show theirs
    out_dir = Path(result.out)
    names = {"config": "config.json", "checkpoint": "checkpoint.json", "generations": "generations.csv",
             "evaluations": "evaluations.csv"}  # fmt: skip
    logs = {"folder": out_dir, **{k: out_dir / f for k, f in names.items() if (out_dir / f).is_file()}}
    if not result.evaluation.fitness.feasible:
        why = ("every loop diverged or failed" if fitness_band(result.evaluation.value) == "failed" else
               f"none meets the constraints {config.cosim.constraints}")  # fmt: skip
        error = (f"no feasible candidate in {result.evaluations} evaluations ({why}; the best fitness is the penalty "
                 f"{result.evaluation.value:.4g}); the run is kept in {result.out}")  # fmt: skip
        return StudyResult(result.summary(), "", logs, error, result)
    run = result.config  # a resumed run's own: its figures as its first command asked for them
    cosim_figures = run.figures == "cosim" or (run.figures == "auto" and run.fitness == "cosim")
    paths = write_report(result, report_stop_time=run.report_stop_time, figures=cosim_figures)
    text = paths["markdown"].read_text() + "\nwrote " + ", ".join(str(p) for p in paths.values())
    text += "".join(f"\nnote: {n}" for n in notes)
    return StudyResult({**result.summary(), "notes": notes}, text, {**logs, **paths}, None, result)
