"""Running the cases: each in its own worker process, `workers` at a time, each stopped at its timeout.

A worker (``python -m wavecat.orchestrator.studies.regress.runner SPEC.json OUT.npy``) runs one case
(`compute`) and saves the recorded structured array, bit for bit, for the parent to compare or
write. A worker that fails says why on the last line of its stderr and exits 1; one that crashes
(a native FMU taking its process down) or outlives the case's timeout (its process group is
killed) is a failed case, never a failed command.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .model import Case

__all__ = ["CaseRun", "compute", "run_cases"]


class CaseRun(NamedTuple):
    """What one worker gave: the data, or why there is none."""

    case: Case
    data: np.ndarray | None
    error: str | None
    seconds: float


def compute(spec: dict[str, Any]) -> np.ndarray:
    """Run the case of `spec` (`Case.spec`): a structured array, ``time`` and the case's variables."""
    if spec["kind"] == "fmu":
        from fmpy import simulate_fmu
        from fmpy.util import read_csv

        inputs = read_csv(spec["inputs"]) if spec["inputs"] else None
        data = simulate_fmu(spec["path"], start_time=spec["start_time"], stop_time=spec["stop_time"],
                            output_interval=spec["output_interval"], step_size=spec["step_size"], input=inputs,
                            output=spec["variables"], start_values=spec["start_values"])  # fmt: skip
        return data[["time", *spec["variables"]]]
    from ...cosim import RunFailed, retime, simulate_system, typed_start_values
    from ...fmubuild import read_installed

    system = read_installed(spec["path"], fmus=spec["fmus"])
    system = retime(system, spec["base_step"], spec["steps"])
    if spec["start_time"] != system.start_time:
        raise RunFailed(spec["name"], f"StartTime {spec['start_time']:g} s: a system starts at its own "
                                      f"start time, {system.start_time:g} s")  # fmt: skip
    result = simulate_system(system, stop_time=spec["stop_time"], schedule=spec["schedule"],
                             output_interval=spec["output_interval"], record=spec["variables"],
                             start_values=typed_start_values(system, spec["start_values"]))  # fmt: skip
    if result.error:
        raise RunFailed(spec["name"], result.error)
    return result.data[["time", *spec["variables"]]]


def _worker(argv: Sequence[str]) -> int:
    spec_file, out = argv
    try:
        data = compute(json.loads(Path(spec_file).read_text()))
        np.save(out, np.ascontiguousarray(data), allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - told to the parent on one line
        print(f"\n{type(exc).__name__}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    return 0


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1] if lines else ""


def run_cases(cases: Sequence[Case], workers: int = 1, done: Callable[[CaseRun], None] | None = None) -> list[CaseRun]:
    """Run every case in a worker process, `workers` at once; `done(run)` for each as it ends, in case order.

    Returns the runs in the order of `cases`.
    """
    runs: dict[int, CaseRun] = {}
    told = 0
    pending = list(enumerate(cases))
    running: dict[int, tuple[subprocess.Popen, float, float, Path]] = {}
    with tempfile.TemporaryDirectory(prefix="wavecat-regress-") as tmp:
        try:
            while pending or running:
                while pending and len(running) < max(1, workers):
                    i, case = pending.pop(0)
                    spec, out = Path(tmp) / f"{i}.json", Path(tmp) / f"{i}.npy"
                    spec.write_text(json.dumps(case.spec()))
                    err = open(Path(tmp) / f"{i}.err", "w+")  # noqa: SIM115 - closed when the worker ends
                    scratch = Path(tmp) / f"{i}.tmp"  # its FMU extractions: removed with this folder, even when the
                    scratch.mkdir()  # worker is killed at its timeout before it can remove them itself
                    proc = subprocess.Popen([sys.executable, "-m", __name__, str(spec), str(out)],
                                            stdout=subprocess.DEVNULL, stderr=err, start_new_session=True,
                                            env={**os.environ, "TMPDIR": str(scratch)})  # fmt: skip
                    proc.err = err  # type: ignore[attr-defined]
                    start = time.perf_counter()
                    running[i] = (proc, start, start + case.timeout, out)
                for i, (proc, start, deadline, out) in list(running.items()):
                    code = proc.poll()
                    now = time.perf_counter()
                    if code is None and now < deadline:
                        continue
                    case = cases[i]
                    if code is None:
                        _kill(proc)
                        run = CaseRun(case, None, f"timed out: stopped after its timeout of {case.timeout:g} s",
                                      now - start)  # fmt: skip
                    else:
                        proc.err.seek(0)  # type: ignore[attr-defined]
                        said = _last_line(proc.err.read())  # type: ignore[attr-defined]
                        if code == 0 and out.is_file():
                            run = CaseRun(case, np.load(out, allow_pickle=False), None, now - start)
                        elif code < 0:
                            run = CaseRun(
                                case,
                                None,
                                f"the worker died of signal {-code} ({signal.Signals(-code).name}) {said}".strip(),
                                now - start,
                            )
                        else:
                            run = CaseRun(case, None, said or f"the worker exited with {code}", now - start)
                    proc.err.close()  # type: ignore[attr-defined]
                    del running[i]
                    runs[i] = run
                    while told in runs:
                        if done is not None:
                            done(runs[told])
                        told += 1
                if running:
                    time.sleep(0.02)
        finally:
            for proc, *_ in running.values():
                _kill(proc)
                proc.err.close()  # type: ignore[attr-defined]
    return [runs[i] for i in range(len(cases))]


def _kill(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.wait()


if __name__ == "__main__":
    import warnings

    warnings.simplefilter("ignore")  # an FMU's numerical warnings are not the verdict
    # (running as wavecat.orchestrator.studies.regress.runner imported wavecat.orchestrator first, which
    # makes the shipped systems take the FMUs of this installation)
    raise SystemExit(_worker(sys.argv[1:]))
