"""The report of a tuning run: Figure 15, best e and K, the RMS table beside the paper's, Figures 16-17.

Figure 15 (convergence), best e and K, the RMS and reduction table beside the paper's values and
the exact predictions, Figures 16-17 from a co-simulation of the optimum; PNG, JSON, CSV and
Markdown.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from wavecat.analysis import PENALTY, analyze, fitness
from wavecat.indicators import EQ19, INDICATORS
from wavecat.presets import PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT, get_preset
from wavecat.sampled import stationary_pair

from .loops import LoopPair
from .optimize import OptimizeResult


def write_report(result: OptimizeResult, *, report_stop_time: float = 300.0, figures: bool = True) -> dict[str, Path]:
    """Figure 15, the RMS table (JSON + Markdown) and Figures 16-17 of the optimum into the run folder."""
    from .plots import plot_convergence

    cfg, out = result.config, result.out
    sc = get_preset(cfg.preset)
    tuned = sc.replace(e1=result.e[0], e2=result.e[1], e3=result.e[2])
    exact = analyze(tuned)
    K = exact.lqr.K.ravel()
    paper_here = analyze(sc)  # the paper's e in this run's scenario
    printed = analyze(PRESETS["paper-as-printed"])
    disc_p, disc_c = stationary_pair(tuned, cfg.cosim.base_step, cfg.cosim.decimation, cfg.cosim.schedule)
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
    objective = cfg.cosim.objective if cfg.fitness == "cosim" else "eq19"
    agreement = {
        "run": ev.value,
        "run_eq19": fitness(result.passive, ev.rms, result.e).value if ev.rms else math.nan,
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
        "objective": objective,
        "sea_state": cfg.cosim.sea_state if cfg.fitness == "cosim" else None,
        "speed_kn": cfg.cosim.speed_kn,
        "heading": cfg.cosim.heading,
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
    cmp = None
    if figures and ev.rms is not None:  # no figures of a candidate that failed
        from .compare import compare_systems

        cmp = compare_systems(tuned, loops=LoopPair.read(cfg.cosim.systems_dir), name=cfg.preset,
                              stop_time=report_stop_time, transient=min(5.0, 0.1 * report_stop_time),
                              seed=cfg.cosim.wave_seed, overrides=cfg.cosim.overrides_for(True),
                              passive_overrides=cfg.cosim.overrides_for(False), sea=cfg.cosim.sea())  # fmt: skip
        report["figures_air"] = {"stop_time": report_stop_time, **{k: a._asdict() for k, a in cmp.air.items()}}
    paths["json"].write_text(json.dumps(report, indent=2))
    paths["markdown"].write_text(report_markdown(report))
    plot_convergence(result.best, result.mean_feasible, paths["figure15"], penalty=PENALTY,
                     title=f"Figure 15 ({cfg.method}, {cfg.fitness} fitness, {cfg.preset}, {cfg.space})")  # fmt: skip
    if cmp is not None:
        from .compare import write_comparison

        for k, p in write_comparison(cmp, out).items():
            paths[k if k.startswith("figure") else f"compare_{k}"] = p
    return paths


def report_markdown(report: dict[str, Any]) -> str:
    """The Markdown of optimize.md: best e, K, the RMS/reduction table and the fitness agreement."""
    b, t, a = report["best"], report["table"], report["fitness_agreement"]
    names = {k: f"{INDICATORS[k].label} [{INDICATORS[k].pretty_unit}]" for k in EQ19}
    objective = report.get("objective", "eq19")
    what = {"eq19": "fitness (19)", "wrms": "objective: Wk-weighted RMS ratio", "msdv": "objective: MSDV ratio"}
    sea = (f", sea state {report['sea_state']} at {report['speed_kn']:g} kn, heading {report['heading']:g}°"
           if report.get("sea_state") is not None else ", wave of eq (3)")  # fmt: skip
    lines = [
        f"# LQR weights tuned by {report['method'].upper()} ({report['fitness_backend']} fitness, "
        f"preset {report['preset']}, {report['space']} space, seed {report['seed']}{sea})",
        "",
        f"Best e = ({b['e1']:.6g}, {b['e2']:.6g}, {b['e3']:.6g}), {what[objective]} = {report['fitness']:.6g} after "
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
        f"| analytic (Lyapunov) at this e | {a['analytic']:.5f} |",
        f"| exact co-simulated loop at this e | {a['discrete_exact']:.5f} |",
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
