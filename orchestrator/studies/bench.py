"""Benchmarks (``make bench``): speed figures measured side by side in one run, as JSON + Markdown.

Machines here are noisy: every figure is the median of several repeats, and comparisons are
reported as ratios of runs made in the same process, one after the other.

Usage: ``python -m wavecat.orchestrator.studies.bench [--out DIR] [--quick]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import wavecat
from wavecat.analysis import analyze
from wavecat.indicators import EQ19
from wavecat.presets import PRESETS
from wavecat.timedomain import long_run_rms, propagate, zoh_matrices
from wavecat.waves import WaveGenerator, step_coefficients


def _median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _fmu_io() -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Per FMU of the registry: the inputs it takes and the outputs it gives in the semi-active
    loop (what the master sets and reads each step); the do-nothing FMU's u and y."""
    from ..build.registry import FMUS
    from .shipped_systems import connections

    cons = connections(controlled=True)
    io = {"NullSlave": (("u",), ("y",))}
    for name, entry in FMUS.items():
        ins = tuple(dict.fromkeys(i for _, _, end, i in cons if end == entry.component))
        outs = tuple(dict.fromkeys(o for start, o, _, _ in cons if start == entry.component))
        io[name] = (ins, outs)
    return io


def _null_fmu(out_dir: Path) -> Path:
    """Build the do-nothing pythonfmu FMU (plain pythonfmu: its own binary, no wavecat) for the baseline."""
    from ..build.fmu_build import FMU_SOURCES, build_plain

    return build_plain(FMU_SOURCES / "wavecat_fmu_null.py", out_dir)


def fmu_costs(fmu_dir: Path, n: int, reps: int) -> dict:
    """Microseconds per doStep, and per setReal(inputs) + doStep + getReal(outputs), via FMU2Slave."""
    paths = {"NullSlave": _null_fmu(fmu_dir / "bench")}
    paths.update({name: fmu_dir / f"{name}.fmu" for name in _fmu_io() if name != "NullSlave"})
    out = {name: _fmu_cost(name, path, n, reps) for name, path in paths.items()}
    base = out["NullSlave"]["set_doStep_get_us"]
    for v in out.values():
        v["ratio_to_null"] = v["set_doStep_get_us"] / base
    return out


def _fmu_cost(name: str, path: Path, n: int, reps: int) -> dict:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins, outs = _fmu_io()[name]
    vin, vout = [vr[v] for v in ins], [vr[v] for v in outs]
    values = [0.001] * len(vin)
    unzip = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=name, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = 1e-3
    clock = [0.0]

    def step_only():
        t = clock[0]
        for k in range(n):
            fmu.doStep(t + k * h, h)
        clock[0] = t + n * h

    def step_io():
        t = clock[0]
        for k in range(n):
            if vin:
                fmu.setReal(vin, values)
            fmu.doStep(t + k * h, h)
            fmu.getReal(vout)
        clock[0] = t + n * h

    cost = {
        "doStep_us": 1e6 * _median_seconds(step_only, reps) / n,
        "set_doStep_get_us": 1e6 * _median_seconds(step_io, reps) / n,
    }
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    return cost


def cosim_speed(system_file: Path, stop_time: float) -> dict:
    """Stepping cost of one system, side by side: the orchestrator (each schedule), the bare FMU
    calls the orchestrator makes (replayed in a loop with no master logic), libcosim and Ecos."""
    import ctypes

    from ..cosim import FmuInstance, read_system, run_in_subprocess
    from ..cosim.master import _Direct, feedthrough_order, simulate_system

    system = read_system(system_file)
    n = int(round(stop_time / system.base_step))
    out: dict[str, float] = {}

    from ..cosim import stepper as stepping

    for schedule in ("zero-delay", "jacobi", "libcosim", "ecos"):
        r = simulate_system(system, stop_time=stop_time, schedule=schedule, output_interval=stop_time,
                            record=["vessel.zs"])  # fmt: skip
        out[f"orchestrator_{schedule}"] = r.wall_seconds / stop_time
    os.environ["WAVECAT_NATIVE"] = "0"  # the same plan through the Python loop
    stepping.stepper.cache_clear()
    try:
        r = simulate_system(system, stop_time=stop_time, output_interval=stop_time, record=["vessel.zs"])
        out["orchestrator_zero-delay_python_loop"] = r.wall_seconds / stop_time
    finally:
        del os.environ["WAVECAT_NATIVE"]
        stepping.stepper.cache_clear()
    order = feedthrough_order(system)
    insts = [FmuInstance(c, system.components[c].source, system.components[c].model_description) for c in order]
    try:
        for inst in insts:
            inst.enter_initialization(0.0, stop_time, system.components[inst.name].parameters)
        plan = _Direct(system, order, insts, zero_delay=True)
        plan.initialize(0.0)
        calls = []
        for ops, steps in plan.phases:
            seq = []
            for op in ops:
                i, inst = op[1], insts[op[1]]
                if op[0] == "get":
                    seq.append(
                        (inst.get_real, (inst.c, plan.out_vr[i][op[2]], plan.out_n[i][op[2]], plan.out_buf[i][op[2]]))
                    )
                else:
                    seq.append((inst.set_real, (inst.c, plan.in_vr[i], plan.in_n[i], plan.in_buf[i])))
            calls.append((seq, steps))
        period = len(calls)
        t0 = time.perf_counter()
        for k in range(n):
            seq, steps = calls[k % period]
            for f, a in seq:
                f(*a)
            ct = ctypes.c_double(k * system.base_step)
            for inst, h in steps:
                inst.do_step(inst.c, ct, h, 1)
        out["raw_fmu_calls"] = (time.perf_counter() - t0) / stop_time
    finally:
        for inst in insts:
            inst.close()
    for engine in ("libcosim", "ecos"):
        r = run_in_subprocess(engine, system_file, stop_time, ["vessel.zs"])
        out[engine] = float(r["wall_seconds"]) / stop_time
    return {
        "system": system.name,
        "simulated_seconds": stop_time,
        "base_steps": n,
        "wall_seconds_per_simulated_second": out,
        "orchestrator_vs_libcosim": out["orchestrator_zero-delay"] / out["libcosim"],
        "orchestrator_overhead_over_raw_calls": out["orchestrator_zero-delay"] / out["raw_fmu_calls"] - 1,
        "python_loop_vs_libcosim": out["orchestrator_zero-delay_python_loop"] / out["libcosim"],
    }


def _packed_host_loop(fmu: Path, stop_time: float, interval: float) -> float:
    """Wall time of a minimal host running the packed FMU end to end: extract, instantiate,
    initialize, then per communication step fmi2DoStep and fmi2GetReal of every output into a
    preallocated record, then free (the calls of fmpy simulate without its Python loop around them)."""
    import ctypes
    import tempfile

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    started = time.perf_counter()
    md = read_model_description(str(fmu), validate=False)
    with tempfile.TemporaryDirectory(prefix="wavecat_bench_") as tmp:
        folder = extract(str(fmu), unzipdir=tmp)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName="bench")  # fmt: skip
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=stop_time)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        raw = ctypes.CDLL(slave.dll._name)
        do_step, get_real = raw.fmi2DoStep, raw.fmi2GetReal
        c, h = ctypes.c_void_p(slave.component), ctypes.c_double(interval)
        vr, n, buf = (ctypes.c_uint * len(outs))(*outs), ctypes.c_size_t(len(outs)), (ctypes.c_double * len(outs))()
        steps = int(round(stop_time / interval))
        rows = np.empty((steps + 1, len(outs)))
        get_real(c, vr, n, buf)
        rows[0] = buf
        for k in range(steps):
            if do_step(c, ctypes.c_double(k * interval), h, 1) != 0 or get_real(c, vr, n, buf) != 0:
                raise RuntimeError(f"the packed FMU failed at step {k}")
            rows[k + 1] = buf
        slave.terminate()
        slave.freeInstance()
    return time.perf_counter() - started


def packed_speed(packed_fmu: Path, system_file: Path, stop_time: float, repeats: int) -> dict:
    """The packed FMU beside ``wavecat simulate`` (simulate_system) on the same system, every output
    recorded at the same interval, end to end (extraction and instantiation included), the runs
    alternating, medians of `repeats`: in a minimal host (`_packed_host_loop`) and in
    ``fmpy simulate`` (fmpy.simulate_fmu, whose Python loop around the calls is fmpy's own cost)."""
    from fmpy import simulate_fmu

    from ..cosim import read_system, simulate_system

    out: dict[str, dict] = {}
    for interval in (0.01, 0.001):  # the packed FMU's default experiment step, and every base step
        walls: dict[str, list[float]] = {"wavecat_simulate": [], "packed_fmu_minimal_host": [],
                                         "packed_fmu_fmpy_simulate": []}  # fmt: skip
        for _ in range(repeats):
            t0 = time.perf_counter()
            simulate_system(read_system(system_file), stop_time=stop_time, output_interval=interval)
            walls["wavecat_simulate"].append(time.perf_counter() - t0)
            walls["packed_fmu_minimal_host"].append(_packed_host_loop(packed_fmu, stop_time, interval))
            t0 = time.perf_counter()
            simulate_fmu(str(packed_fmu), stop_time=stop_time, output_interval=interval)
            walls["packed_fmu_fmpy_simulate"].append(time.perf_counter() - t0)
        med = {k: float(np.median(v)) / stop_time for k, v in walls.items()}
        base = med["wavecat_simulate"]
        out[f"{interval:g}"] = {
            "wall_seconds_per_simulated_second": med,
            "ratio_packed_vs_wavecat_simulate": med["packed_fmu_minimal_host"] / base,
            "ratio_fmpy_simulate_vs_wavecat_simulate": med["packed_fmu_fmpy_simulate"] / base,
        }
    return {"fmu": packed_fmu.name, "simulated_seconds": stop_time, "repeats": repeats, "by_output_interval": out,
            "limit": 1.15}  # fmt: skip


def ga_speed(systems: Path, quick: bool) -> dict:
    """The full GA of Table 2 with analytic fitness, and with co-simulation fitness on 1 and on 2
    worker processes, one after the other; then the noise of the co-simulation fitness."""
    import tempfile

    from wavecat.ga import GaOptions

    from ..cosim import RunFailed
    from .cosim_fitness import CosimSettings
    from .optimize import OptimizeConfig, run_optimize

    ga = GaOptions(max_generations=2) if quick else GaOptions()
    settings = CosimSettings(systems_dir=str(systems))
    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        runs = [("analytic", "analytic", 1), ("cosim_1_worker", "cosim", 1), ("cosim_2_workers", "cosim", 2)]
        for key, backend, workers in runs:
            t0 = time.perf_counter()
            r = run_optimize(OptimizeConfig(fitness=backend, ga=ga, cosim=settings), Path(tmp) / key,
                             workers=workers, progress=False)  # fmt: skip
            wall = time.perf_counter() - t0
            out[key] = {"wall_seconds": wall, "optimisation_seconds": r.seconds, "evaluations": r.evaluations,
                        "seconds_per_evaluation": r.seconds / r.evaluations, "fitness": r.evaluation.value,
                        "e": list(r.e), "workers": workers}  # fmt: skip
    seeds = range(1, 6 if quick else 21)
    try:
        noise = fitness_noise("paper-as-printed", settings, out["cosim_2_workers"]["e"], seeds,
                              reference=out["analytic"]["e"])  # fmt: skip
    except RunFailed as exc:  # a candidate unstable on some wave
        noise = {"error": str(exc)}
    return {
        "runs": out,
        "speedup_2_vs_1_workers": out["cosim_1_worker"]["optimisation_seconds"]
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
    from .compare import indicator_rms
    from .cosim_fitness import RECORD

    sc = get_preset(preset)
    cands = [tuple(float(x) for x in e)] + ([tuple(float(x) for x in reference)] if reference is not None else [])
    red, fit = [], []
    loops = settings.loops()
    with (
        Simulation(loops.passive, schedule=settings.schedule, record=RECORD) as ps,
        Simulation(loops.controlled, schedule=settings.schedule, record=RECORD) as cs,
    ):
        for seed in seeds:
            s = dataclasses.replace(settings, wave_seed=int(seed))
            r = ps.run(stop_time=s.stop_time, start_values=s.start_values(sc, False), timeout=s.timeout)
            if r.error:
                raise RunFailed(f"seed {seed}, passive", r.error)
            passive = indicator_rms(r.data, s.transient)
            row_f = []
            for c in cands:
                values = s.start_values(sc.replace(e1=c[0], e2=c[1], e3=c[2]), True)
                r = cs.run(stop_time=s.stop_time, start_values=values, timeout=s.timeout)
                if r.error:
                    raise RunFailed(f"seed {seed}, e = {c}", r.error)
                rms = indicator_rms(r.data, s.transient)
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
    sc = PRESETS["paper-as-printed"]
    a = analyze(sc)
    results: dict[str, dict] = {}

    # 1. analytic fitness evaluation (the GA's fast path): LQR design + two Lyapunov solves
    n_eval = 50 if quick else 200
    t = _median_seconds(lambda: [analyze(sc) for _ in range(n_eval)], reps) / n_eval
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

    t_naive = _median_seconds(naive, reps)
    t_block = _median_seconds(lambda: propagate(Phi, Gam, w, np.zeros(4)), reps)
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

    t_loop = _median_seconds(wave_loop, reps)
    t_gen = _median_seconds(lambda: WaveGenerator(sc.wave, seed=1).advance(h, n), reps)
    results["wave_sampling"] = {
        "steps": n,
        "loop_us_per_step": 1e6 * t_loop / n,
        "generator_us_per_step": 1e6 * t_gen / n,
        "speedup_generator_vs_loop": t_loop / t_gen,
    }

    # 4. long-run time-domain RMS: simulated seconds per wall-clock second
    dur = 300.0 if quick else 1200.0
    t = _median_seconds(
        lambda: long_run_rms(a.plant, WaveGenerator(sc.wave, seed=2), step=h, duration=dur, K=a.lqr.K),
        max(1, reps // 2),
    )
    results["long_run_rms"] = {"simulated_seconds": dur, "wall_seconds": t, "realtime_factor": dur / t}

    if fmu_dir is not None:
        results["fmu_step"] = fmu_costs(fmu_dir, n=500 if quick else 3000, reps=reps)
        from .shipped_systems import write_systems

        systems = fmu_dir / "bench" / "systems"
        write_systems(systems, fmu_prefix=str(fmu_dir.resolve()))
        results["cosim"] = cosim_speed(systems / "semi_active.ssd", 2.0 if quick else 20.0)
        packed = fmu_dir / "SemiActiveCatamaran.fmu"
        if packed.is_file():
            results["packed"] = packed_speed(packed, systems / "semi_active.ssd", 2.0 if quick else 20.0, reps)
        results["ga"] = ga_speed(systems, quick)
        from .bench_process import process_speed

        names = [*_fmu_io()][1:] + ["SemiActiveCatamaran"]  # (not the null FMU: plain pythonfmu)
        results["process"] = process_speed(fmu_dir, [n for n in names if (fmu_dir / f"{n}.fmu").is_file()],
                                           reps=2 if quick else 5, n=500 if quick else 3000, tmp=systems)  # fmt: skip

    return {
        "wavecat": wavecat.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "numpy": np.__version__,
        "repeats": reps,
        "results": results,
    }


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
    if "ga" in r:
        g = r["ga"]
        st = g["settings"]
        names = {"analytic": "analytic (Lyapunov)", "cosim_1_worker": "co-simulation, 1 worker",
                 "cosim_2_workers": "co-simulation, 2 worker processes"}  # fmt: skip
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
            f"Speed-up of 2 worker processes over 1: **{g['speedup_2_vs_1_workers']:.2f}×**.",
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
    (args.out / "bench.json").write_text(json.dumps(report, indent=2))
    md = to_markdown(report)
    (args.out / "bench.md").write_text(md)
    print(md)
    print(f"wrote {args.out / 'bench.json'} and {args.out / 'bench.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
