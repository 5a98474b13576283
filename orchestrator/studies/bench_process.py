"""Benchmark: the FMUs in process vs out of process (a worker process per instance, docs/fmus.md).

Side by side in one run, alternating the three ways an FMU can run: in process, out of process with the frames in the
shared-memory channel (the default), and out of process with the frames on the socket alone
(WAVECAT_WORKER_CHANNEL=0). For every FMU, through fmpy's FMU2Slave: microseconds per step of setReal(inputs) +
doStep + getReal(outputs), and per fmi2GetReal of one output (the fixed cost of a call), each the median of blocks of
calls; the time to instantiate and initialize (out of process: the worker's start-up). For the closed loop: `wavecat
simulate semi_active` (four FMUs, each in its worker out of process) as seconds per simulated second (two stop times,
so that the start-up drops out), and `fmpy simulate` of the packed loop. Each measurement runs in a fresh Python
process.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["MODES", "markdown", "process_speed"]

#: The ways an FMU runs, as the environment that asks for each.
MODES = {
    "in": {"WAVECAT_PROCESS": "in"},
    "channel": {"WAVECAT_PROCESS": "out"},
    "socket": {"WAVECAT_PROCESS": "out", "WAVECAT_WORKER_CHANNEL": "0"},
}

CHILD = """
import json, statistics, sys, time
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
steps, gets, k, block = [], [], 0, max(1, n // 10)
for _ in range(10):
    a = time.perf_counter()
    for _ in range(block):
        if ins:
            s.setReal(ins, values)
        s.doStep(k * h, h)
        k += 1
        s.getReal(outs)
    b = time.perf_counter()
    for _ in range(block):
        s.getReal(outs[:1])
    steps.append((b - a) / block)
    gets.append((time.perf_counter() - b) / block)
s.terminate()
s.freeInstance()
import shutil; shutil.rmtree(unzip, ignore_errors=True)
print(json.dumps({"start_s": t1 - t0, "step_us": 1e6 * statistics.median(steps),
                  "get_us": 1e6 * statistics.median(gets)}))
"""


def _env(mode: str, tmp: Path) -> dict[str, str]:
    return dict(os.environ, TMPDIR=str(tmp), **MODES[mode])


def _child(fmu: Path, mode: str, n: int, h: float, tmp: Path) -> dict:
    proc = subprocess.run([sys.executable, "-c", CHILD, str(fmu), str(n), repr(h)], capture_output=True, text=True,
                          env=_env(mode, tmp), timeout=1800, check=True)  # fmt: skip
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _seconds(cmd: list[str], mode: str, tmp: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=_env(mode, tmp), timeout=3600)
    return time.perf_counter() - t0


def _loop(system: Path, mode: str, stop: float, tmp: Path) -> float:
    cli = [sys.executable, "-m", "wavecat.orchestrator", "-q", "simulate", str(system), "--stop-time", repr(stop),
           "--out", str(tmp / f"loop-{mode}"), "--force"]  # fmt: skip
    return _seconds(cli, mode, tmp)


def process_speed(fmu_dir: Path, names: list[str], reps: int, n: int, tmp: Path, system: Path | None = None,
                  stops: tuple[float, float] = (2.0, 10.0)) -> dict:  # fmt: skip
    """The figures of the module docstring; medians of `reps` runs, the modes alternating within each."""
    rows: dict[str, dict] = {}
    for name in names:
        fmu = fmu_dir / f"{name}.fmu"
        h = 0.01 if name.endswith("Catamaran") else 1e-3  # the packed FMUs step on whole 1 ms base steps
        runs: dict[str, list[dict]] = {m: [] for m in MODES}
        for _ in range(reps):
            for mode in MODES:
                runs[mode].append(_child(fmu, mode, n, h, tmp))
        med = {m: {k: statistics.median(r[k] for r in runs[m]) for k in ("start_s", "step_us", "get_us")} for m in runs}
        rows[name] = {"step": h, **med, **{f"{m}_ratio": med[m]["step_us"] / med["in"]["step_us"] for m in MODES}}
    result: dict = {"fmus": rows, "repeats": reps, "steps": n}
    if system is not None:
        per: dict[str, list[float]] = {m: [] for m in MODES}
        for _ in range(reps):
            for mode in MODES:
                short, long = (_loop(system, mode, s, tmp) for s in stops)
                per[mode].append((long - short) / (stops[1] - stops[0]))
        loop = {m: statistics.median(v) for m, v in per.items()}
        result["loop"] = {"system": system.stem, "stops": list(stops), "s_per_s": loop,
                          "ratio": {m: loop[m] / loop["in"] for m in MODES}}  # fmt: skip
    packed = fmu_dir / "SemiActiveCatamaran.fmu"
    fmpy_cli = str(Path(sys.executable).with_name("fmpy"))
    sim: dict[str, list[float]] = {m: [] for m in MODES}
    for _ in range(reps):
        for mode in MODES:
            sim[mode].append(_seconds([fmpy_cli, "simulate", str(packed), "--output-file", str(tmp / "sim.csv")],
                                      mode, tmp))  # fmt: skip
    result["fmpy_simulate_semi_active_s"] = {m: statistics.median(v) for m, v in sim.items()}
    return result


def markdown(r: dict) -> list[str]:
    lines = [
        "",
        f"In process vs out of process (a worker process per instance), side by side, median of {r['repeats']}: "
        f"setReal(inputs) + doStep + getReal(outputs) per step over {r['steps']} steps, and one fmi2GetReal of one "
        "output (a call's fixed cost), through fmpy's FMU2Slave; out of process with the frames in the shared-memory "
        "channel (the default) and on the socket alone (WAVECAT_WORKER_CHANNEL=0); the ratio is the step's out of "
        "process over in process; start: instantiate and initialize (out of process: the worker's start-up).",
        "",
        "| FMU | step | in [µs/step] | channel [µs/step] | socket [µs/step] | channel ratio | socket ratio "
        "| get in / channel / socket [µs] | start in / out [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, v in r["fmus"].items():
        lines.append(
            f"| {name} | {v['step'] * 1e3:g} ms | {v['in']['step_us']:.1f} | {v['channel']['step_us']:.1f} | "
            f"{v['socket']['step_us']:.1f} | {v['channel_ratio']:.2f}× | {v['socket_ratio']:.2f}× | "
            f"{v['in']['get_us']:.1f} / {v['channel']['get_us']:.1f} / {v['socket']['get_us']:.1f} | "
            f"{v['in']['start_s']:.2f} / {v['channel']['start_s']:.2f} |"
        )
    if "loop" in r:
        lp = r["loop"]
        s, q = lp["s_per_s"], lp["ratio"]
        lines += ["", f"`wavecat simulate {lp['system']}` (its FMUs in one process, or each in its worker), wall "
                  f"seconds per simulated second (stop times {lp['stops'][0]:g} and {lp['stops'][1]:g} s, start-up "
                  f"dropped out): in process {s['in']:.3f}, channel {s['channel']:.3f} ({q['channel']:.2f}×), "
                  f"socket {s['socket']:.3f} ({q['socket']:.2f}×)."]  # fmt: skip
    s = r["fmpy_simulate_semi_active_s"]
    lines += ["", f"`fmpy simulate SemiActiveCatamaran.fmu` (its default experiment, start-up included): "
              f"{s['in']:.2f} s in process, {s['channel']:.2f} s out of process over the channel, "
              f"{s['socket']:.2f} s over the socket."]  # fmt: skip
    return lines
