"""Benchmarks (``make bench``): speed figures measured side by side in one run, as JSON + Markdown.

Machines here are noisy: every figure is the median of several repeats, and comparisons are
reported as ratios of runs made in the same process, one after the other.

Usage: ``python -m wavecat.orchestrator.studies.bench [--out DIR] [--quick]``
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from pathlib import Path

import numpy as np

import wavecat
from wavecat.analysis import analyze
from wavecat.indicators import EQ19
from wavecat.presets import DEFAULT_PRESET, PRESETS
from wavecat.timedomain import long_run_rms, propagate, zoh_matrices
from wavecat.waves import WaveGenerator, step_coefficients

from .bench_engine import cosim_speed, fmu_costs, fmu_io, median_seconds, packed_speed, recorder_speed
from .result import write_json

__all__ = ["fitness_noise", "ga_speed", "main", "run", "to_markdown"]


def ga_speed(systems: Path, quick: bool) -> dict:
    """The full GA of Table 2 with analytic fitness, and with co-simulation fitness on 1 and on 2
    worker processes, one after the other; the same GA on the whole vessel (analytic, and co-simulated on
    2 workers: section 2.1's 7 DOF, ten FMUs); then the noise of the co-simulation fitness."""
    import tempfile

    from wavecat.ga import GaOptions

    from ..cosim import RunFailed
    from .cosim_fitness import CosimSettings
    from .optimize import OptimizeConfig, run_optimize

    ga = GaOptions(max_generations=2) if quick else GaOptions()
    settings = CosimSettings(systems_dir=str(systems))
    whole = dataclasses.replace(settings, vessel="whole")
    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        runs = [("analytic", "analytic", 1, settings), ("cosim_1_worker", "cosim", 1, settings),
                ("cosim_2_workers", "cosim", 2, settings), ("whole_analytic", "analytic", 1, whole),
                ("whole_cosim_2_workers", "cosim", 2, whole)]  # fmt: skip
        for key, backend, workers, cosim in runs:
            t0 = time.perf_counter()
            r = run_optimize(OptimizeConfig(fitness=backend, ga=ga, cosim=cosim), Path(tmp) / key,
                             workers=workers, progress=False)  # fmt: skip
            wall = time.perf_counter() - t0
            out[key] = {"wall_seconds": wall, "optimisation_seconds": r.seconds, "evaluations": r.evaluations,
                        "seconds_per_evaluation": r.seconds / r.evaluations, "fitness": r.evaluation.value,
                        "e": list(r.e), "workers": workers}  # fmt: skip
    seeds = range(1, 6 if quick else 21)
    try:
        noise = fitness_noise(DEFAULT_PRESET, settings, out["cosim_2_workers"]["e"], seeds,
                              reference=out["analytic"]["e"])  # fmt: skip
    except RunFailed as exc:  # a candidate unstable on some wave
        noise = {"error": str(exc)}
    return {
        "runs": out,
        "speedup_2_vs_1_workers": out["cosim_1_worker"]["optimisation_seconds"]
        / out["cosim_2_workers"]["optimisation_seconds"],
        "whole_vs_quarter_cosim": out["whole_cosim_2_workers"]["optimisation_seconds"]
        / out["cosim_2_workers"]["optimisation_seconds"],
        "generations": ga.max_generations,
        "settings": {k: v for k, v in settings.__dict__.items() if k != "systems_dir"},
        "noise": noise,
    }


def fitness_noise(preset: str, settings, e, seeds=range(1, 21), reference=None) -> dict:
    """How far the `cosim` fitness of one candidate strays over waves: the spread over `seeds`.

    Each seed is a co-simulation of passive and controlled on one wave of `settings.stop_time`,
    as one fitness evaluation of a GA run. Returns, per indicator, the mean and the standard
    deviation of the reductions and of the fitness over the seeds, beside their exact values for
    the co-simulated loop (`wavecat.sampled.CoupledLoop`, the limit of a long run) and for the
    continuous model (Lyapunov). With `reference` (other weights), also the spread of the fitness
    difference e - reference on the same waves: what a GA with common random numbers compares.
    """
    import dataclasses

    from wavecat.analysis import fitness, reduction_pct
    from wavecat.presets import get_preset

    from ..cosim import RunFailed, Simulation
    from .roles import loop_rms

    sc = get_preset(preset)
    cands = [tuple(float(x) for x in e)] + ([tuple(float(x) for x in reference)] if reference is not None else [])
    red, fit = [], []
    loops = settings.loops()
    roles = {k: loops.roles(k) for k in (False, True)}
    with (
        Simulation(loops.passive, schedule=settings.schedule, record=settings.record(False)) as ps,
        Simulation(loops.controlled, schedule=settings.schedule, record=settings.record(True)) as cs,
    ):
        for seed in seeds:
            s = dataclasses.replace(settings, wave_seed=int(seed))
            r = ps.run(stop_time=s.stop_time, start_values=s.start_values(sc, False), timeout=s.timeout)
            if r.error:
                raise RunFailed(f"seed {seed}, passive", r.error)
            passive = loop_rms(r.data, roles[False], s.transient)
            row_f = []
            for c in cands:
                values = s.start_values(sc.replace(e1=c[0], e2=c[1], e3=c[2]), True)
                r = cs.run(stop_time=s.stop_time, start_values=values, timeout=s.timeout)
                if r.error:
                    raise RunFailed(f"seed {seed}, e = {c}", r.error)
                rms = loop_rms(r.data, roles[True], s.transient)
                row_f.append(fitness(passive, rms, c).value)
                if c is cands[0]:
                    red.append([reduction_pct(passive, rms)[k] for k in EQ19])
            fit.append(row_f)
    red_a, fit_a = np.array(red), np.array(fit)

    def exact(c):
        tuned = sc.replace(e1=c[0], e2=c[1], e3=c[2])
        return (*loops.exact(tuned, settings.schedule), analyze(tuned))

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
            for i, k in enumerate(EQ19)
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


def run(quick: bool = False, fmu_dir: Path | None = None) -> dict:
    reps = 3 if quick else 7
    sc = PRESETS[DEFAULT_PRESET]
    a = analyze(sc)
    results: dict[str, dict] = {}

    # 1. analytic fitness evaluation (the GA's fast path): LQR design + two Lyapunov solves
    n_eval = 50 if quick else 200
    t = median_seconds(lambda: [analyze(sc) for _ in range(n_eval)], reps) / n_eval
    results["analyze"] = {"seconds_per_evaluation": t, "evaluations_per_second": 1.0 / t}

    # 2. ZOH recursion: block-vectorised vs step-by-step Python loop, same matrices and input
    h, n = 1e-3, (20_000 if quick else 100_000)
    Phi, Gam = zoh_matrices(a.plant, h, a.lqr.K)
    w = WaveGenerator(sc.wave, seed=1).advance(h, n)

    def naive():
        x = np.zeros(4)
        out = np.empty((n, 4))
        for k in range(n):
            x = Phi @ x + Gam * w[k]
            out[k] = x
        return out

    t_naive = median_seconds(naive, reps)
    t_block = median_seconds(lambda: propagate(Phi, Gam, w, np.zeros(4)), reps)
    err = float(np.abs(naive() - propagate(Phi, Gam, w, np.zeros(4))).max())
    results["zoh_recursion"] = {
        "steps": n,
        "naive_us_per_step": 1e6 * t_naive / n,
        "block_us_per_step": 1e6 * t_block / n,
        "speedup_block_vs_naive": t_naive / t_block,
        "max_abs_difference": err,
    }

    # 3. wave sampling: lfilter block vs per-sample Python loop (bit-identical by test)
    phi, sigma = step_coefficients(sc.wave, h)
    xi = np.random.default_rng(0).standard_normal(n)

    def wave_loop():
        out = np.empty(n)
        v = 0.0
        for k in range(n):
            v = phi * v + sigma * xi[k]
            out[k] = v
        return out

    t_loop = median_seconds(wave_loop, reps)
    t_gen = median_seconds(lambda: WaveGenerator(sc.wave, seed=1).advance(h, n), reps)
    results["wave_sampling"] = {
        "steps": n,
        "loop_us_per_step": 1e6 * t_loop / n,
        "generator_us_per_step": 1e6 * t_gen / n,
        "speedup_generator_vs_loop": t_loop / t_gen,
    }

    # 4. long-run time-domain RMS: simulated seconds per wall-clock second
    dur = 300.0 if quick else 1200.0
    t = median_seconds(
        lambda: long_run_rms(a.plant, WaveGenerator(sc.wave, seed=2), step=h, duration=dur, K=a.lqr.K),
        max(1, reps // 2),
    )
    results["long_run_rms"] = {"simulated_seconds": dur, "wall_seconds": t, "realtime_factor": dur / t}

    if fmu_dir is not None:
        results.update(_fmu_results(fmu_dir, quick, reps))
    return {
        "wavecat": wavecat.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "numpy": np.__version__,
        "repeats": reps,
        "results": results,
    }


def _fmu_results(fmu_dir: Path, quick: bool, reps: int) -> dict:
    """The figures of the FMUs and the engine; their scratch files in a temporary folder, not beside the FMUs."""
    import tempfile

    from .shipped_systems import write_systems

    results: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="wavecat_bench_") as tmp:
        work = Path(tmp)
        results["fmu_step"] = fmu_costs(fmu_dir, n=500 if quick else 3000, reps=reps, work=work)
        systems = work / "systems"
        write_systems(systems, fmu_prefix=str(fmu_dir.resolve()))
        results["cosim"] = cosim_speed(systems / "semi_active.ssd", 2.0 if quick else 20.0)
        results["cosim_whole"] = cosim_speed(systems / "whole_semi_active.ssd", 2.0 if quick else 20.0)
        packed = fmu_dir / "SemiActiveCatamaran.fmu"
        if packed.is_file():
            results["packed"] = packed_speed(packed, systems / "semi_active.ssd", 2.0 if quick else 20.0, reps)
        results["recorder"] = recorder_speed(systems, quick, reps)
        results["ga"] = ga_speed(systems, quick)
        from .bench_process import process_speed

        names = [*fmu_io()][1:] + ["SemiActiveCatamaran"]  # (not the null FMU: plain pythonfmu)
        results["process"] = process_speed(fmu_dir, [n for n in names if (fmu_dir / f"{n}.fmu").is_file()],
                                           reps=2 if quick else 5, n=500 if quick else 3000, tmp=work,
                                           system=systems / "semi_active.ssd",
                                           stops=(1.0, 3.0) if quick else (2.0, 10.0))  # fmt: skip
    return results


def whole_vs_quarter_lines(q: dict, wh: dict) -> list[str]:
    """The whole vessel's stepping cost beside the quarter's (two `cosim_speed` results), Markdown lines."""
    qw, ww = q["wall_seconds_per_simulated_second"], wh["wall_seconds_per_simulated_second"]
    return [
        f"The whole vessel (`{wh['system']}`, {wh['fmus']} FMUs) beside the quarter (`{q['system']}`, {q['fmus']} "
        "FMUs), the same base step, measured one after the other in this run:",
        "",
        "| runner | quarter [µs / base step] | whole [µs / base step] | whole / quarter |",
        "|---|---|---|---|",
        *(f"| {k} | {1e6 * qw[k] / 1000:.1f} | {1e6 * ww[k] / 1000:.1f} | {ww[k] / qw[k]:.2f}× |" for k in qw),
        "",
        f"FMUs: {wh['fmus'] / q['fmus']:.2f}× as many. The master's overhead over its bare FMU calls: quarter "
        f"{100 * q['orchestrator_overhead_over_raw_calls']:+.0f} %, whole "
        f"{100 * wh['orchestrator_overhead_over_raw_calls']:+.0f} % (it must not grow with the number of FMUs).",
    ]


def to_markdown(report: dict) -> str:
    r = report["results"]
    z, wv, lr, an = r["zoh_recursion"], r["wave_sampling"], r["long_run_rms"], r["analyze"]
    fmu_lines = []
    if "fmu_step" in r:
        fmu_lines = [
            "",
            "FMU step cost through fmpy's FMU2Slave (1 ms steps; inputs set and outputs read each step):",
            "",
            "| FMU | doStep [µs] | setReal + doStep + getReal [µs] | vs do-nothing pythonfmu FMU |",
            "|---|---|---|---|",
            *(
                f"| {name} | {v['doStep_us']:.1f} | {v['set_doStep_get_us']:.1f} | {v['ratio_to_null']:.2f}× |"
                for name, v in r["fmu_step"].items()
            ),
        ]
    if "cosim" in r:
        c = r["cosim"]
        w = c["wall_seconds_per_simulated_second"]
        fmu_lines += [
            "",
            f"Co-simulation of `{c['system']}` ({c['simulated_seconds']:g} s, {c['base_steps']} base steps of 1 ms; "
            "wall seconds per simulated second, measured one after the other in this run):",
            "",
            "| runner | s / simulated s | µs / base step |",
            "|---|---|---|",
            *(f"| {k} | {v:.4f} | {1e6 * v / 1000:.1f} |" for k, v in w.items()),
            "",
            f"Orchestrator (zero-delay) / libcosim: **{c['orchestrator_vs_libcosim']:.2f}×**; "
            "orchestrator overhead over its bare FMU calls through ctypes: "
            f"**{100 * c['orchestrator_overhead_over_raw_calls']:+.0f} %** (negative: the C kernel makes the "
            "same calls without ctypes); the Python loop alone: "
            f"{c['python_loop_vs_libcosim']:.2f}× libcosim.",
        ]
    if "cosim" in r and "cosim_whole" in r:
        fmu_lines += ["", *whole_vs_quarter_lines(r["cosim"], r["cosim_whole"])]
    if "packed" in r:
        pk = r["packed"]
        fmu_lines += [
            "",
            f"The packed FMU `{pk['fmu']}` (wavecat pack) beside `wavecat simulate` on the same system "
            f"({pk['simulated_seconds']:g} s, every output recorded; end to end, extraction and instantiation "
            f"included; alternating, median of {pk['repeats']}). Minimal host: fmi2DoStep and fmi2GetReal of every "
            "output per communication step into a preallocated record; `fmpy simulate` adds its own Python loop:",
            "",
            "| output interval [s] | wavecat simulate [s / sim. s] | packed FMU, minimal host | ratio | "
            "packed FMU in fmpy simulate | ratio |",
            "|---|---|---|---|---|---|",
            *(f"| {k} | {v['wall_seconds_per_simulated_second']['wavecat_simulate']:.4f} | "
              f"{v['wall_seconds_per_simulated_second']['packed_fmu_minimal_host']:.4f} | "
              f"**{v['ratio_packed_vs_wavecat_simulate']:.2f}×** | "
              f"{v['wall_seconds_per_simulated_second']['packed_fmu_fmpy_simulate']:.4f} | "
              f"{v['ratio_fmpy_simulate_vs_wavecat_simulate']:.2f}× |" for k, v in pk["by_output_interval"].items()),
            "",
            f"Limit for the packed FMU: {pk['limit']}× at its default experiment step (0.01 s). At 0.001 s every base "
            "step is also a communication step of the host.",
        ]  # fmt: skip
    if "recorder" in r:
        rc = r["recorder"]
        fmu_lines += [
            "",
            f"The recorder on one GA candidate (`semi_active`, {rc['simulated_seconds']:g} s at the GA's 5 ms / 10 ms, "
            f"recording {', '.join(rc['record'])}): the columns a leading get of the kernel has just fetched copied "
            "from its buffers, or every column fetched by the recorder (as before the split); alternating, medians:",
            "",
            "| kernel | shared [s] | fetched [s] | shared [µs / base step] | fetched [µs / base step] | speed-up | "
            "identical rows |",
            "|---|---|---|---|---|---|---|",
            *(f"| {k} | {v['shared_seconds']:.3f} | {v['fetched_seconds']:.3f} | {v['shared_us_per_step']:.2f} | "
              f"{v['fetched_us_per_step']:.2f} | **{v['speedup_shared_vs_fetched']:.3f}×** | {v['identical']} |"
              for k, v in rc["kernels"].items()),
        ]  # fmt: skip
    if "ga" in r:
        g = r["ga"]
        st = g["settings"]
        names = {"analytic": "analytic (Lyapunov)", "cosim_1_worker": "co-simulation, 1 worker",
                 "cosim_2_workers": "co-simulation, 2 worker processes", "whole_analytic": "whole vessel, analytic "
                 "(continuous loop, ends' delays)", "whole_cosim_2_workers": "whole vessel, co-simulation, 2 worker "
                 "processes"}  # fmt: skip
        fmu_lines += [
            "",
            f"GA of Table 2 ({g['generations']} generations, paper-as-printed, linear space, seed 0); co-simulation "
            f"fitness: {st['stop_time']:g} s per candidate (RMS after {st['transient']:g} s), wave/pontoon/vessel "
            f"at {1e3 * st['base_step']:g} ms, controller at {1e3 * st['controller_step']:g} ms; one after the other:",
            "",
            "| fitness | wall [s] | optimisation [s] | evaluations | ms / evaluation | best fitness |",
            "|---|---|---|---|---|---|",
            *(f"| {names[k]} | {v['wall_seconds']:.1f} | {v['optimisation_seconds']:.1f} | {v['evaluations']} | "
              f"{1e3 * v['seconds_per_evaluation']:.2f} | {v['fitness']:.5f} |" for k, v in g["runs"].items()),
            "",
            f"Speed-up of 2 worker processes over 1: **{g['speedup_2_vs_1_workers']:.2f}×**."
            + (f" The whole vessel's co-simulated GA takes **{g['whole_vs_quarter_cosim']:.2f}×** the quarter's time "
               "(same settings, 2 workers each)." if "whole_vs_quarter_cosim" in g else ""),
        ]  # fmt: skip
        nz = g["noise"]
        if "error" not in nz:
            fmu_lines += [
                "",
                f"Noise of the co-simulation fitness at the co-simulated GA's optimum, over {nz['seeds']} waves of "
                f"{nz['analysed_seconds']:g} s analysed (mean ± sd, then the exact values of the co-simulated loop "
                "and of the continuous model):",
                "",
                "| quantity | mean | sd | exact loop | Lyapunov |",
                "|---|---|---|---|---|",
                *(f"| reduction {k} [%] | {v['mean']:.2f} | {v['sd']:.2f} | {v['exact_loop']:.2f} | "
                  f"{v['lyapunov']:.2f} |" for k, v in nz["reduction_pct"].items()),
                f"| fitness (19) | {nz['fitness']['mean']:.4f} | {nz['fitness']['sd']:.4f} | "
                f"{nz['fitness']['exact_loop']:.4f} | {nz['fitness']['lyapunov']:.4f} |",
                f"| fitness minus that of the analytic GA's optimum, same waves | {nz['difference']['mean']:.5f} | "
                f"{nz['difference']['sd']:.5f} | {nz['difference']['exact_loop']:.5f} | "
                f"{nz['difference']['lyapunov']:.5f} |",
            ]  # fmt: skip
    return "\n".join(
        [
            f"# wavecat benchmarks (Python {report['python']}, {report['machine']}, median of {report['repeats']})",
            "",
            "| what | figure |",
            "|---|---|",
            "| analytic evaluation (LQR + 2 Lyapunov), GA fast path "
            f"| {1e3 * an['seconds_per_evaluation']:.3f} ms"
            f" ({an['evaluations_per_second']:.0f}/s) |",
            f"| ZOH recursion, step-by-step loop | {z['naive_us_per_step']:.3f} µs/step |",
            f"| ZOH recursion, block-vectorised | {z['block_us_per_step']:.3f} µs/step "
            f"(**{z['speedup_block_vs_naive']:.1f}×**, max diff {z['max_abs_difference']:.1e}) |",
            f"| wave sampling, per-sample loop | {wv['loop_us_per_step']:.3f} µs/step |",
            f"| wave sampling, WaveGenerator | {wv['generator_us_per_step']:.3f} µs/step "
            f"(**{wv['speedup_generator_vs_loop']:.1f}×**) |",
            f"| long-run RMS at 1 ms (LQR) | {lr['realtime_factor']:.0f}× real time "
            f"({lr['simulated_seconds']:.0f} s in {lr['wall_seconds']:.2f} s) |",
            *fmu_lines,
            *(_process_lines(r["process"]) if "process" in r else []),
            "",
        ]
    )


def _process_lines(r: dict) -> list[str]:
    from .bench_process import markdown

    return markdown(r)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.studies.bench", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results/bench"))
    parser.add_argument("--quick", action="store_true", help="fewer repeats, shorter runs")
    parser.add_argument("--fmus", type=Path, default=None, help="folder with the built FMUs (make fmus)")
    args = parser.parse_args(argv)
    report = run(args.quick, args.fmus)
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "bench.json", report)
    md = to_markdown(report)
    (args.out / "bench.md").write_text(md)
    print(md)
    print(f"wrote {args.out / 'bench.json'} and {args.out / 'bench.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
