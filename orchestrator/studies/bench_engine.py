"""The engine's and the FMUs' speed figures of ``make bench``: FMU step costs, the co-simulation per base step
beside libcosim, Ecos and the bare FMU calls, the packed FMU beside ``wavecat simulate``, the recorder.

Every figure is the median of several repeats; comparisons are runs of the same process, one after the other.
"""

from __future__ import annotations

import shutil
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from wavecat.presets import DEFAULT_PRESET, PRESETS

__all__ = ["cosim_speed", "fmu_costs", "fmu_io", "median_seconds", "packed_speed", "recorder_speed"]


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def fmu_io() -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Per FMU of the registry: the inputs it takes and the outputs it gives in the semi-active
    loop (what the master sets and reads each step); the do-nothing FMU's u and y."""
    from ..fmubuild.registry import FMUS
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
    from ..fmubuild.fmu_build import FMU_SOURCES, build_plain

    return build_plain(FMU_SOURCES / "wavecat_fmu_null.py", out_dir)


def fmu_costs(fmu_dir: Path, n: int, reps: int, work: Path) -> dict:
    """Microseconds per doStep, and per setReal(inputs) + doStep + getReal(outputs), via FMU2Slave (the
    do-nothing FMU of the baseline is built into `work`)."""
    paths = {"NullSlave": _null_fmu(work)}
    paths.update({name: fmu_dir / f"{name}.fmu" for name in fmu_io() if name != "NullSlave"})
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
    ins, outs = fmu_io()[name]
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
        "doStep_us": 1e6 * median_seconds(step_only, reps) / n,
        "set_doStep_get_us": 1e6 * median_seconds(step_io, reps) / n,
    }
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    return cost


def cosim_speed(system_file: Path, stop_time: float) -> dict:
    """Stepping cost of one system, side by side: the orchestrator (each schedule), the bare FMU
    calls the orchestrator makes (replayed in a loop with no master logic), libcosim and Ecos."""
    import ctypes

    from ..cosim import FmuInstance, make_kernel, plan, run_in_subprocess, simulate_system
    from ..fmubuild import read_installed
    from .roles import roles_of

    system = read_installed(system_file)
    record = [next(iter(roles_of(system).columns.values()))["travel"]]  # one column: the stepping is measured
    n = int(round(stop_time / system.base_step))
    out: dict[str, float] = {}
    for schedule in ("zero-delay", "jacobi", "libcosim", "ecos"):
        r = simulate_system(system, stop_time=stop_time, schedule=schedule, output_interval=stop_time,
                            record=record)  # fmt: skip
        out[f"orchestrator_{schedule}"] = r.wall_seconds / stop_time
    r = simulate_system(system, stop_time=stop_time, output_interval=stop_time, record=record, kernel="python")
    out["orchestrator_zero-delay_python_loop"] = r.wall_seconds / stop_time
    schedule_plan = plan(system, "zero-delay")
    insts = [FmuInstance(c, system.components[c].source, system.components[c].model_description)
             for c in schedule_plan.order]  # fmt: skip
    try:
        for inst in insts:
            inst.enter_initialization(0.0, stop_time, system.components[inst.name].parameters)
        kernel = make_kernel(schedule_plan, insts, system.base_step, "python")  # its buffers, the same calls
        kernel.initialize(0.0)
        calls = []
        for phase in schedule_plan.phases:
            seq = []
            for op in phase.ops:
                i, inst = op.component, insts[op.component]
                if op.what == "get":
                    args = (inst.c, kernel.out_vr[i][op.kind], kernel.out_n[i][op.kind], kernel.out_buf[i][op.kind])
                    seq.append((inst.get_real, args))
                else:
                    seq.append((inst.set_real, (inst.c, kernel.in_vr[i], kernel.in_n[i], kernel.in_buf[i])))
            calls.append((seq, [(insts[i], kernel.h[i]) for i in phase.steps]))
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
        r = run_in_subprocess(engine, system_file, stop_time, record)
        out[engine] = float(r["wall_seconds"]) / stop_time
    return {
        "system": system.name,
        "fmus": len(system.components),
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

    from ..cosim import simulate_system
    from ..fmubuild import read_installed

    out: dict[str, dict] = {}
    for interval in (0.01, 0.001):  # the packed FMU's default experiment step, and every base step
        walls: dict[str, list[float]] = {"wavecat_simulate": [], "packed_fmu_minimal_host": [],
                                         "packed_fmu_fmpy_simulate": []}  # fmt: skip
        for _ in range(repeats):
            t0 = time.perf_counter()
            simulate_system(read_installed(system_file), stop_time=stop_time, output_interval=interval)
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


def recorder_speed(systems: Path, quick: bool, reps: int) -> dict:
    """One GA candidate's co-simulation (the cosim fitness's settings and record), the recorder sharing the
    kernel's fetched values or fetching every column itself, alternating, medians of `reps`: wall seconds
    per evaluation and microseconds per base step, C kernel and Python loop."""
    from ..cosim import Simulation
    from .cosim_fitness import CosimSettings

    settings = CosimSettings(systems_dir=str(systems), stop_time=10.0 if quick else 50.0)
    system = settings.loops().controlled
    values = settings.start_values(PRESETS[DEFAULT_PRESET], True)
    n = round(settings.stop_time / settings.base_step)
    record = settings.record(True)
    out: dict[str, dict] = {}
    for kernel in ("c", "python"):
        sims = {share: Simulation(system, record=record, kernel=kernel, share=share) for share in (True, False)}
        times: dict[bool, list[float]] = {True: [], False: []}
        data = {}
        try:
            for _ in range(reps):
                for share, sim in sims.items():
                    r = sim.run(stop_time=settings.stop_time, start_values=values)
                    times[share].append(r.wall_seconds)
                    data[share] = r.data
        finally:
            for sim in sims.values():
                sim.close()
        same = all(np.array_equal(data[True][c], data[False][c]) for c in data[True].dtype.names)
        shared, fetched = statistics.median(times[True]), statistics.median(times[False])
        out[kernel] = {"shared_seconds": shared, "fetched_seconds": fetched, "base_steps": n,
                       "shared_us_per_step": 1e6 * shared / n, "fetched_us_per_step": 1e6 * fetched / n,
                       "speedup_shared_vs_fetched": fetched / shared, "identical": same}  # fmt: skip
    return {"record": record, "simulated_seconds": settings.stop_time, "kernels": out}
