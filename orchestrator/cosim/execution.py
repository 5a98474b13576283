"""The execution of a co-simulation: `Simulation` (FMUs loaded once, runs recorded or driven by the caller).

A `Simulation` holds the plan of its schedule (`algorithm`, pure data), instantiates the FMUs, and
for each run builds the kernel (`kernel`: C or Python, chosen by the ``kernel`` argument) and the
recorder (`observer`). Both kinds of run advance through the kernel's one ``advance``, so a recorded
run and a caller-driven one make the same FMI calls in the same order. The schedules themselves are
described in `wavecat.orchestrator.cosim.algorithm`.
"""

from __future__ import annotations

import contextvars
import logging
import math
import shutil
import time as _time
from typing import Any, NamedTuple

import numpy as np

from .algorithm import plan
from .driven import DrivenRun
from .errors import CosimError, InvalidValue, RunFailed
from .fmu_instance import FmuInstance
from .kernel import KERNELS, CachedKernel, DirectKernel, make_kernel
from .observer import Recorder
from .ssp import System, base_steps

__all__ = ["MAX_BASE_STEPS", "RUN_PROGRESS", "SCHEDULES", "WATCH_STEPS", "CosimResult", "RunFailed", "Simulation",
           "simulate_system"]  # fmt: skip

SCHEDULES = ("zero-delay", "jacobi", "libcosim", "ecos")
MAX_BASE_STEPS = 10**9
"""The longest run, in base steps (about 4 h of wall time at 13 us per step)."""
MAX_RECORDED_ROWS = 2 * 10**7
"""The most rows a run records (the record is held in memory)."""
WATCH_STEPS = 200
"""Base steps between two calls of a run's `watch`."""
RUN_PROGRESS: contextvars.ContextVar = contextvars.ContextVar("wavecat_run_progress", default=None)
"""``progress(system_name, steps_done, n_steps)``, called by every `Simulation.run` in this context after
each chunk of steps (and once at its end), or None. The command line sets a progress bar here
(`wavecat.orchestrator.progress`); the master itself prints nothing."""
log = logging.getLogger("wavecat.orchestrator")


class CosimResult(NamedTuple):
    """Result of `simulate_system`."""

    data: np.ndarray  #: structured array: time, then "<component>.<variable>" per recorded output
    system: str
    schedule: str
    steps: int  #: base steps completed
    wall_seconds: float  #: wall time of the stepping loop (recording included)
    setup_seconds: float  #: wall time of loading, instantiating and initializing the FMUs
    error: str | None  #: None, or the CosimError message that stopped the run


class Simulation:
    """A system whose FMUs stay loaded between runs: extracted and instantiated once, reset after.

    `simulate_system` is one run of a Simulation. Repeated runs, as an optimiser makes them, cost
    no extraction and no instantiation: after the first run each FMU gets ``fmi2Reset`` and its
    start values again. A run that fails frees its instances; the next run instantiates anew.

    Parameters
    ----------
    system : System
        From `wavecat.orchestrator.cosim.ssp.read_system`.
    schedule : {"zero-delay", "jacobi", "libcosim", "ecos"}
    record : list of str, optional
        ``"component.variable"`` names of Real variables to record (default: every Real output of
        every component).
    extracted : dict, optional
        ``{FMU source: folder}``: FMUs already extracted (for example inside a packed FMU's
        resources), used as they are and never removed.
    on_log : callable, optional
        ``on_log(component, status, text)`` for the FMUs' log messages instead of Python logging
        (`wavecat.orchestrator.cosim.fmu_instance.FmuInstance`).
    kernel : {"auto", "c", "python"}
        Who runs the base steps (`wavecat.orchestrator.cosim.kernel`): the C kernel where it is
        available (default), or by name; the results are bit-identical.
    share : bool
        The recorder copies what the kernel's leading gets fetched (default); False fetches every
        recorded column itself (the benchmark compares the two).

    A run is either `run` (from the start time to a stop time, recorded) or driven by the caller
    through ``driven`` (a `DrivenRun`): `start`, then `initialize`, then `advance` by whole base
    steps, with `save_state` and `restore_state` between steps (what the packed FMU of `wavecat
    pack` does). Both make the same
    FMI calls in the same order, so their results are bit-identical.

    Examples
    --------
    >>> with Simulation(read_system("orchestrator/systems/semi_active.ssd")) as sim:  # doctest: +SKIP
    ...     for e3 in (10.0, 20.0):
    ...         r = sim.run(stop_time=5.0, start_values={"controller": {"e3": e3}})
    """

    def __init__(
        self,
        system: System,
        *,
        schedule: str = "zero-delay",
        record: list[str] | None = None,
        extracted: dict[str, str] | None = None,
        on_log=None,
        kernel: str = "auto",
        share: bool = True,
    ):
        if schedule not in SCHEDULES:
            raise InvalidValue("schedule", schedule, f"one of {', '.join(SCHEDULES)}")
        if kernel not in KERNELS:
            raise InvalidValue("kernel", kernel, f"one of {', '.join(KERNELS)}")
        self.system, self.schedule, self.kernel, self.share = system, schedule, kernel, share
        self.plan = plan(system, schedule)
        self.order = list(self.plan.order)
        self.columns = record or [f"{n}.{u.variable.name}" for n in system.components
                                  for u in system.components[n].model_description.outputs
                                  if u.variable.type == "Real"]  # fmt: skip
        for col in self.columns:
            comp, _, var = col.partition(".")
            found = {v.name: v for v in system.components[comp].model_description.modelVariables} if (
                comp in system.components) else {}  # fmt: skip
            if var not in found:
                raise ValueError(f"cannot record {col!r}: no such component variable")
            if found[var].type != "Real":
                raise ValueError(f"cannot record {col!r}: a {found[var].type} variable (the record holds Reals)")
        self.runs = 0
        self._instances: list[FmuInstance] | None = None
        self._dirs: dict[str, str] = {}  # FMU source -> extraction, shared by its instances
        self._given_dirs = {str(k): str(v) for k, v in (extracted or {}).items()}  # never removed here
        self._on_log = on_log
        self.driven = DrivenRun(self)  #: the caller-driven run (`DrivenRun`: start, initialize, advance, ...)

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _instantiate(self) -> list[FmuInstance]:
        instances = []
        try:
            for name in self.order:
                comp = self.system.components[name]
                given = self._given_dirs.get(str(comp.source)) or self._dirs.get(str(comp.source))
                inst = FmuInstance(name, comp.source, comp.model_description, given, on_log=self._on_log)
                if inst.owns_dir:
                    self._dirs[str(comp.source)] = inst.unzip_dir
                    inst.owns_dir = False  # removed in close()
                instances.append(inst)
        except BaseException:
            for inst in instances:
                inst.close()
            raise
        return instances

    def _free(self) -> None:
        for inst in self._instances or []:
            inst.close()
        self._instances = None

    def close(self) -> None:
        """Free every instance and remove the extracted FMUs."""
        self.driven.stop()
        self._free()
        for d in self._dirs.values():
            shutil.rmtree(d, ignore_errors=True)
        self._dirs.clear()

    def run(
        self,
        *,
        stop_time: float | None = None,
        output_interval: float | None = None,
        start_values: dict[str, dict[str, Any]] | None = None,
        timeout: float | None = None,
        watch=None,
    ) -> CosimResult:
        """One co-simulation from the system's start time to `stop_time`.

        Parameters
        ----------
        stop_time : float, optional
            Default: the system's DefaultExperiment stopTime.
        output_interval : float, optional
            Recording interval, an integer multiple of the base step (default: the base step).
        start_values : dict, optional
            ``{component: {variable: value}}`` applied after the system's parameter bindings.
        timeout : float, optional
            Wall-clock limit of the stepping loop [s]; a run over it stops with an error.
        watch : callable, optional
            ``watch(rows) -> str | None``, called every `WATCH_STEPS` base steps with the rows
            recorded since its last call (2-D: time, then `columns`); a message stops the run
            there with that error (an optimiser stops a diverging candidate this way). The FMUs
            stay loaded.

        Returns
        -------
        CosimResult
            If an FMU fails, produces a non-finite output or the timeout passes, the run stops,
            `error` names the instance, the time and the variable, and `data` holds what was
            recorded up to then.
        """
        system = self.system
        base, t0 = system.base_step, system.start_time
        stop = system.stop_time if stop_time is None else float(stop_time)
        span = (stop - t0) / base if math.isfinite(stop) else math.nan
        if not (math.isfinite(span) and 1 <= round(span) <= MAX_BASE_STEPS):
            raise InvalidValue("stop_time", stop, f"finite and after the start time {t0!r} s by 1 to "
                               f"{MAX_BASE_STEPS:.0e} base steps of {base!r} s", "s")  # fmt: skip
        n_steps = int(round(span))
        every = 1 if output_interval is None else base_steps(float(output_interval), base, most=n_steps)
        if every is None:
            raise InvalidValue("output_interval", output_interval, f"a positive multiple of the base step {base!r} s "
                               "and at most the run's length", "s")  # fmt: skip
        if n_steps // every + 1 > MAX_RECORDED_ROWS:
            raise ValueError(
                f"output_interval = {output_interval!r} s records {n_steps // every + 1:.3g} rows over "
                f"{stop - t0:g} s: at most {MAX_RECORDED_ROWS:.0e}; choose a longer interval"
            )
        if timeout is not None and not timeout > 0:
            raise InvalidValue("timeout", timeout, "> 0", "s")
        overrides = self.check_start_values(start_values)
        columns = self.columns
        started = _time.perf_counter()
        rows = np.empty((-(-n_steps // every) + 1, len(columns) + 1))
        n_rows, k, error, setup, loop_started = 0, 0, None, 0.0, 0.0
        self.driven.stop()
        try:
            instances = self.enter_initialization(t0, stop, overrides)
            kernel = self.new_kernel(instances)
            kernel.initialize(t0)
            rec = self.new_recorder(kernel, instances)
            n_rows = rec.record_all(rows, 0, t0)
            setup = _time.perf_counter() - started
            loop_started = _time.perf_counter()
            deadline = math.inf if timeout is None else loop_started + timeout
            chunk = max(1, min(n_steps, WATCH_STEPS if watch is not None else 2000))
            watched = 0  # rows handed to watch so far
            progress = RUN_PROGRESS.get()
            for k in range(0, n_steps, chunk):
                try:
                    n_rows = kernel.advance(rec, rows, n_rows, k, min(chunk, n_steps - k), t0, every, n_steps)
                except CosimError:
                    n_rows = kernel.rows_done  # what was recorded before the failure
                    raise
                k_done = min(k + chunk, n_steps)
                if progress is not None:
                    progress(system.name, k_done, n_steps)
                t = t0 + k_done * base
                if _time.perf_counter() > deadline:
                    raise CosimError(system.name, t, f"timeout: the run took over {timeout:g} s")
                if watch is not None and n_rows > watched:
                    message = watch(rows[watched:n_rows])
                    watched = n_rows
                    if message:
                        raise _Stopped(system.name, t, message)
            k = n_steps
        except _Stopped as exc:  # the FMUs are sound: they stay loaded for the next run
            error = str(exc)
            log.info("co-simulation of %s stopped: %s", system.name, error)
        except CosimError as exc:
            error = str(exc)
            log.info("co-simulation of %s stopped: %s", system.name, error)
            self._free()
        except BaseException:
            self._free()
            raise
        dtype = [("time", "f8")] + [(c, "f8") for c in columns]
        data = np.zeros(n_rows, dtype=dtype)
        for j, (name, _) in enumerate(dtype):
            data[name] = rows[:n_rows, j]
        loop = _time.perf_counter() - loop_started if loop_started else 0.0
        return CosimResult(data, system.name, self.schedule, k, loop, setup if loop_started else 0.0, error)

    # -- shared by run() and the caller-driven run (`driven.RunHost`) ---------------------------------
    def check_start_values(self, start_values: dict[str, dict[str, Any]] | None) -> dict[str, dict[str, Any]]:
        overrides = start_values or {}
        system = self.system
        for comp, values in overrides.items():
            if comp not in system.components:
                raise ValueError(
                    f"unknown component {comp!r} in start values; components: {', '.join(system.components)}"
                )
            for name in values:
                if name not in {v.name for v in system.components[comp].model_description.modelVariables}:
                    raise ValueError(f"{comp} has no variable {name!r}")
        return overrides

    def enter_initialization(self, t0: float, stop: float | None, overrides: dict) -> list[FmuInstance]:
        """Instantiate (first run) or reset every FMU, set up the experiment, apply the start values
        (the system's bindings, then `overrides`) and enter initialization mode."""
        if self._instances is None:
            self._instances = self._instantiate()
        else:
            for inst in self._instances:
                inst.reset(t0)
        self.runs += 1
        for inst in self._instances:
            inst.enter_initialization(t0, stop, {**self.system.components[inst.name].parameters,
                                                 **overrides.get(inst.name, {})})  # fmt: skip
        return self._instances

    def new_kernel(self, instances: list[FmuInstance]) -> DirectKernel | CachedKernel:
        return make_kernel(self.plan, instances, self.system.base_step, self.kernel)

    def new_recorder(self, kernel: DirectKernel | CachedKernel, instances: list[FmuInstance]) -> Recorder:
        if isinstance(kernel, DirectKernel):
            return Recorder(self.columns, instances, self.plan, kernel.out_buf, share=self.share)
        return Recorder(self.columns, instances)


class _Stopped(CosimError):
    """A run stopped by its watch (the FMUs are sound)."""


def simulate_system(
    system: System,
    *,
    stop_time: float | None = None,
    schedule: str = "zero-delay",
    output_interval: float | None = None,
    start_values: dict[str, dict[str, Any]] | None = None,
    record: list[str] | None = None,
    timeout: float | None = None,
    kernel: str = "auto",
) -> CosimResult:
    """Co-simulate `system` once from its start time to `stop_time` (a one-run `Simulation`).

    Parameters
    ----------
    system : System
        From `wavecat.orchestrator.cosim.ssp.read_system`.
    stop_time : float, optional
        Default: the system's DefaultExperiment stopTime.
    schedule : {"zero-delay", "jacobi", "libcosim", "ecos"}
    output_interval : float, optional
        Recording interval, an integer multiple of the base step (default: the base step).
    start_values : dict, optional
        ``{component: {variable: value}}`` applied after the system's parameter bindings.
    record : list of str, optional
        ``"component.variable"`` names to record (default: every output of every component).
    timeout : float, optional
        Wall-clock limit of the stepping loop [s].
    kernel : {"auto", "c", "python"}
        Who runs the base steps (`Simulation`).

    Returns
    -------
    CosimResult
        If an FMU fails or produces a non-finite output, the run stops, every FMU is terminated
        and freed, `error` names the instance, the time and the variable, and `data` holds what
        was recorded up to then.
    """
    with Simulation(system, schedule=schedule, record=record, kernel=kernel) as sim:
        return sim.run(stop_time=stop_time, output_interval=output_interval, start_values=start_values,
                       timeout=timeout)  # fmt: skip
