"""Benchmark: the FMUs in process vs out of process (a worker process per instance, docs/fmus.md).

Side by side in one run, alternating the two modes: microseconds per setReal(inputs) + doStep +
getReal(outputs) of every FMU and of the packed loop through fmpy's FMU2Slave, the time to
instantiate and initialize (out of process: the worker's start-up, its Python and imports), and
`fmpy simulate` of the semi-active loop at its default step. Each measurement runs in a fresh
Python process with WAVECAT_PROCESS=in or =out.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

__all__ = ["markdown", "process_speed"]

CHILD = """
import json, sys, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path, n, h = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
md = read_model_description(path)
unzip = extract(path)
t0 = time.perf_counter()
s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="bench")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
t1 = time.perf_counter()
ins = [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
values = [0.0] * len(ins)
for k in range(n):
    if ins:
        s.setReal(ins, values)
    s.doStep(k * h, h)
    s.getReal(outs)
t2 = time.perf_counter()
s.terminate()
s.freeInstance()
import shutil; shutil.rmtree(unzip, ignore_errors=True)

print(json.dumps({"start_s": t1 - t0, "step_us": 1e6 * (t2 - t1) / n}))
"""


def _child(fmu: Path, mode: str, n: int, h: float) -> dict:
    env = dict(os.environ, WAVECAT_PROCESS=mode)
    proc = subprocess.run([sys.executable, "-c", CHILD, str(fmu), str(n), repr(h)], capture_output=True, text=True,
                          env=env, timeout=1800, check=True)  # fmt: skip
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _simulate(fmu: Path, mode: str, out: Path) -> float:
    import time

    fmpy_cli = Path(sys.executable).with_name("fmpy")
    t0 = time.perf_counter()
    subprocess.run([str(fmpy_cli), "simulate", str(fmu), "--output-file", str(out)], check=True, capture_output=True,
                   env=dict(os.environ, WAVECAT_PROCESS=mode), timeout=1800)  # fmt: skip
    return time.perf_counter() - t0


def process_speed(fmu_dir: Path, names: list[str], reps: int, n: int, tmp: Path) -> dict:
    """The in/out-of-process figures (module docstring); medians of `reps` alternating runs."""
    rows: dict[str, dict] = {}
    for name in names:
        fmu = fmu_dir / f"{name}.fmu"
        h = 0.01 if name.endswith("Catamaran") else 1e-3  # the packed FMUs step on whole 1 ms base steps
        runs: dict[str, list[dict]] = {"in": [], "out": []}
        for _ in range(reps):
            for mode in ("in", "out"):
                runs[mode].append(_child(fmu, mode, n, h))
        med = {m: {k: statistics.median(r[k] for r in runs[m]) for k in ("start_s", "step_us")} for m in runs}
        rows[name] = {"step": h, "in": med["in"], "out": med["out"],
                      "step_ratio": med["out"]["step_us"] / med["in"]["step_us"]}  # fmt: skip
    loop = fmu_dir / "SemiActiveCatamaran.fmu"
    sim = {"in": [], "out": []}
    for _ in range(reps):
        for mode in ("in", "out"):
            sim[mode].append(_simulate(loop, mode, tmp / f"sim-{mode}.csv"))
    simulate = {m: statistics.median(v) for m, v in sim.items()}
    simulate["ratio"] = simulate["out"] / simulate["in"]
    return {"fmus": rows, "fmpy_simulate_semi_active_s": simulate, "repeats": reps, "steps": n}


def markdown(r: dict) -> list[str]:
    lines = [
        "",
        f"In process vs out of process (a worker process per instance), side by side, median of {r['repeats']}: "
        f"setReal(inputs) + doStep + getReal(outputs) over {r['steps']} steps through fmpy's FMU2Slave, and the "
        "time to instantiate and initialize (out of process: the worker's start-up).",
        "",
        "| FMU | step | in process [µs/step] | out of process [µs/step] | ratio | start in [s] | start out [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, v in r["fmus"].items():
        lines.append(f"| {name} | {v['step'] * 1e3:g} ms | {v['in']['step_us']:.1f} | {v['out']['step_us']:.1f} | "
                     f"{v['step_ratio']:.2f}× | {v['in']['start_s']:.2f} | {v['out']['start_s']:.2f} |")  # fmt: skip
    s = r["fmpy_simulate_semi_active_s"]
    lines += ["", f"`fmpy simulate SemiActiveCatamaran.fmu` (its default experiment): {s['in']:.2f} s in process, "
              f"{s['out']:.2f} s out of process ({s['ratio']:.2f}×, start-up included)."]  # fmt: skip
    return lines
