"""Benchmarks (``make bench``): speed figures measured side by side in one run, as JSON + Markdown.

Machines here are noisy: every figure is the median of several repeats, and comparisons are
reported as ratios of runs made in the same process, one after the other.

Usage: ``python -m wavecat.orchestrator.bench [--out DIR] [--quick]``
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import wavecat
from wavecat.analysis import analyze
from wavecat.presets import PRESETS
from wavecat.simulate import _propagate, long_run_rms, zoh_matrices
from wavecat.waves import WaveGenerator, step_coefficients


def _median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


_FMU_IO = {
    "NullSlave": (("u",), ("y",)),
    "WaveSource": ((), ("w", "w_dot")),
    "PontoonGasSpring": (("w", "zu", "U_cmd"), ("F", "U_act", "compression")),
    "VesselPlant": (("F",), ("zs", "zu", "zs_dot", "zu_dot", "zs_ddot", "travel")),
    "LqrController": (("zs_dot", "zu_dot", "zs", "zu", "w"), ("U_cmd",)),
}


def _null_fmu(out_dir: Path) -> Path:
    """Build the do-nothing pythonfmu FMU (plain pythonfmu: no shim, no wavecat) for the baseline."""
    script = Path(__file__).resolve().parents[1] / "fmus" / "wavecat_fmu_null.py"
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "--no-external-tool",
                    "-d", str(out_dir)], check=True, capture_output=True)  # fmt: skip
    return out_dir / "NullSlave.fmu"


def fmu_costs(fmu_dir: Path, n: int, reps: int) -> dict:
    """Microseconds per doStep, and per setReal(inputs) + doStep + getReal(outputs), via FMU2Slave."""
    paths = {"NullSlave": _null_fmu(fmu_dir / "bench")}
    paths.update({name: fmu_dir / f"{name}.fmu" for name in _FMU_IO if name != "NullSlave"})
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
    ins, outs = _FMU_IO[name]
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
    t_block = _median_seconds(lambda: _propagate(Phi, Gam, w, np.zeros(4)), reps)
    err = float(np.abs(naive() - _propagate(Phi, Gam, w, np.zeros(4))).max())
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
            "",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.bench", description=__doc__)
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
