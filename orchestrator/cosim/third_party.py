"""Third-party co-simulation engines on the same SSP files: libcosim (libcosimpy) and Ecos (ecospy).

They serve as the interoperability proof and the speed reference. The orchestrator's ``libcosim``
and ``ecos`` schedules reproduce their trajectories to rounding error (tests/engine/test_engines.py).

- `run_libcosim`: ``CosimExecution.from_ssp_file`` on the ``.ssd``; the algorithm and the rates come
  from the file's OSP annotations (``numWorkerThreads="0"``: libcosim's fastest setting for Python
  FMUs). Values come from a time-series observer, sampled at each component's own steps.
- `run_ecos`: ``EcosSimulation(ssp_path=<folder with SystemStructure.ssd>)``, then
  ``init(t0, "initial")`` (the common ParameterSet name, see `wavecat.orchestrator.cosim.ssp`) and
  ``step(1)`` per base step, reading values with ``get_real``. ecospy needs PyPI's TBB loaded
  globally before import. TBB runs instances in parallel threads, which fight over the GIL, so the
  process is pinned to one CPU first. Both change the process: `run_in_subprocess` isolates them.

``python -m wavecat.orchestrator.cosim.third_party ENGINE SYSTEM --stop-time T --var comp.var ... --out F.npz``
runs one engine and saves ``time`` (base-step grid) and one array per variable.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time as _time
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .ssp import read_system

__all__ = ["ENGINES", "run_libcosim", "run_ecos", "run_in_subprocess", "main"]

ENGINES = ("libcosim", "ecos")


def run_libcosim(system: Path, stop_time: float, variables: Sequence[str]) -> dict[str, np.ndarray]:
    """Run `system` in libcosim; arrays on the base-step grid (NaN where a component did not step)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    s = read_system(system)
    n = int(round((stop_time - s.start_time) / s.base_step))
    ex = CosimExecution.from_ssp_file(str(system))
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(obs)
    index = {_name(i.name): i.index for i in ex.slave_infos()}
    refs = {c: {_name(v.name): v.reference for v in ex.slave_variables(i)} for c, i in index.items()}
    for var in variables:
        comp, name = var.split(".", 1)
        obs.start_time_series(index[comp], refs[comp][name], CosimVariableType.REAL)
    started = _time.perf_counter()
    ex.simulate_until(int(round(stop_time * 1e9)))
    wall = _time.perf_counter() - started
    out: dict[str, np.ndarray] = {"time": s.start_time + np.arange(n + 1) * s.base_step}
    for var in variables:
        comp, name = var.split(".", 1)
        _times, steps, values = obs.time_series_real_samples(index[comp], refs[comp][name], from_step=0,
                                                              sample_count=n + 2)  # fmt: skip
        arr = np.full(n + 1, np.nan)
        steps = np.asarray(steps, dtype=int)
        keep = steps <= n
        arr[steps[keep]] = np.asarray(values)[keep]
        out[var] = arr
    out["wall_seconds"] = np.array(wall)
    return out


def run_ecos(system: Path, stop_time: float, variables: Sequence[str]) -> dict[str, np.ndarray]:
    """Run `system` in Ecos (changes this process: CPU affinity, TBB loaded); see the module docstring."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    ctypes.CDLL(str(Path(sys.prefix) / "lib" / "libtbb.so.12"), mode=ctypes.RTLD_GLOBAL)
    from ecospy import EcosSimulation

    s = read_system(system)
    n = int(round((stop_time - s.start_time) / s.base_step))
    with tempfile.TemporaryDirectory(prefix="wavecat_ecos_") as tmp:
        folder = Path(tmp)
        if Path(s.file).suffix == ".ssp":  # self-contained: extracted here (Ecos's own extraction is never removed)
            with zipfile.ZipFile(s.file) as z:
                z.extractall(folder)
        else:
            shutil.copy2(s.file if Path(s.file).is_file() else Path(s.file) / "SystemStructure.ssd",
                         folder / "SystemStructure.ssd")  # fmt: skip
            _absolute_sources(folder / "SystemStructure.ssd", s)
        sim = EcosSimulation(ssp_path=str(folder), step_size=s.base_step)
        ids = [v.replace(".", "::", 1) for v in variables]
        rows = np.empty((n + 1, len(ids)))
        started = _time.perf_counter()
        sim.init(s.start_time, "initial")
        rows[0] = [sim.get_real(i) for i in ids]
        for k in range(n):
            sim.step(1)
            rows[k + 1] = [sim.get_real(i) for i in ids]
        wall = _time.perf_counter() - started
        sim.terminate()
        sim.free()
    out = {"time": s.start_time + np.arange(n + 1) * s.base_step}
    out.update({v: rows[:, j] for j, v in enumerate(variables)})
    out["wall_seconds"] = np.array(wall)
    return out


def _absolute_sources(ssd: Path, system) -> None:
    text = ssd.read_text()
    import re

    def repl(m):
        name = m.group(1)
        return f'name="{name}" source="{system.components[name].source}"'

    ssd.write_text(re.sub(r'name="([^"]+)" source="[^"]+"', repl, text))


def _name(raw) -> str:
    return raw.decode() if isinstance(raw, bytes) else str(raw)


def run_in_subprocess(engine: str, system: Path, stop_time: float, variables: Sequence[str],
                      timeout: float = 900.0) -> dict[str, np.ndarray]:  # fmt: skip
    """Run one engine in a fresh Python process and return its arrays."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is invalid: must be one of {', '.join(ENGINES)}")
    with tempfile.TemporaryDirectory(prefix="wavecat_engine_") as tmp:
        out = Path(tmp) / "result.npz"
        cmd = [sys.executable, "-m", "wavecat.orchestrator.cosim.third_party", engine, str(system), "--stop-time",
               repr(float(stop_time)), "--out", str(out), *(a for v in variables for a in ("--var", v))]  # fmt: skip
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        if proc.returncode != 0:
            raise RuntimeError(f"{engine} failed (exit {proc.returncode}): {proc.stderr.strip()[-2000:]}")
        with np.load(out) as data:
            return {k: data[k] for k in data.files}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.cosim.third_party", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("engine", choices=ENGINES)
    p.add_argument("system", type=Path)
    p.add_argument("--stop-time", type=float, required=True)
    p.add_argument("--var", action="append", default=[], help="component.variable to record (repeatable)")
    p.add_argument("--out", type=Path, required=True, help=".npz file")
    args = p.parse_args(argv)
    # (`wavecat` itself is imported already, as this module's package: the installed one before any FMU)
    run = run_libcosim if args.engine == "libcosim" else run_ecos
    result = run(args.system, args.stop_time, args.var)
    np.savez(args.out, **result)
    print(json.dumps({"engine": args.engine, "wall_seconds": float(result["wall_seconds"])}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
