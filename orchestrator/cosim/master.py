"""The multi-rate co-simulation master: an explicit coupling schedule over an integer time grid.

Time is an integer count k of base steps h (t_k = t0 + k h, no float accumulation). Component i
steps every d_i base steps (its decimation factor). At base step k the *active* components are
those with k mod d_i = 0; they are at a communication point. Connections transfer values only
into active components, on communication points (libcosim's convention).

Schedules (docs/coupling.md has the timing diagrams):

``zero-delay`` (default, Gauss-Seidel)
    Active components take their inputs in *dependency order*: a component whose output feeds
    through from its inputs is served after its own sources. A sampled-data controller whose
    samples are taken at t_k therefore acts over its whole step from t_k, and the pontoon force
    at t_k uses zu(t_k), w(t_k) and U(t_k). Then every active component steps from t_k. The
    coupling delay is zero; what remains is the hold of each value over its consumer's step.

``jacobi``
    All values transferred at step k are read *before* any input is set at step k: every
    component steps on the values of the previous exchange, so feedthrough outputs arrive one
    step late (the order-independent scheme of parallel masters).

``libcosim``
    libcosim's fixed-step algorithm (libcosim 0.11, as libcosimpy 0.0.6 runs it), reproduced so
    that its results can be checked to rounding error. Values are cached: outputs are read right
    after a component's step, and inputs are written right before its next step. After base step n,
    a connection transfers the cached output to the cached input when (n + 1) is a multiple of
    lcm(d_source, d_target). Initialization: every component enters initialization mode, N
    rounds (N = number of components) of "write pending inputs, read outputs, transfer all"
    follow, every component leaves initialization mode, its outputs are read, and every
    connection transfers once. A 10 ms controller feeding a 1 ms pontoon thus acts 10 ms late.

``ecos``
    Ecos's algorithm (ecospy 0.7.2), reproduced the same way. Also cached, but after every base
    step *every* connection transfers, and then every component, stepped or not, gets its pending
    inputs written and its outputs read. Feedthrough outputs therefore follow their inputs every
    base step (a 10 ms controller's U follows the 1 ms plant), and every connection carries a
    one-step delay. Ecos hands each component the *base* step in fmi2DoStep, whatever its
    decimation. Its initialization is libcosim's, followed by one more "write inputs, read
    outputs" of every component.

The schedule repeats with period L = lcm(d_i). It is precomputed as one list of transfers and one
list of steps per phase k mod L, so the loop only calls preallocated raw fmi2 functions.
"""

from __future__ import annotations

import contextvars
import ctypes
import logging
import math
import shutil
import time as _time
from math import lcm
from typing import Any, NamedTuple

import numpy as np

from .errors import CosimError, InvalidValue, RunFailed
from .fmu_instance import FmuInstance
from .ssp import System, SystemDescriptionError
from .stepper import stepper

__all__ = ["SCHEDULES", "CosimResult", "RunFailed", "Simulation", "feedthrough_order", "simulate_system"]

SCHEDULES = ("zero-delay", "jacobi", "libcosim", "ecos")
MAX_BASE_STEPS = 10**9
"""The longest run, in base steps (about 4 h of wall time at 13 us per step)."""
MAX_RECORDED_ROWS = 2 * 10**7
"""The most rows a run records (the record is held in memory)."""
CACHED_SCHEDULES = ("libcosim", "ecos")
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


def feedthrough_order(system: System) -> list[str]:
    """Components in dependency order: sources of feedthrough outputs before their consumers.

    Raises
    ------
    SystemDescriptionError
        If the feedthrough connections form a cycle (an algebraic loop).
    """
    names = list(system.components)
    feeds = {n: _feedthrough_outputs(system, n) for n in names}
    after: dict[str, set[str]] = {n: set() for n in names}
    for con in system.connections:
        if con.output in feeds[con.start] and con.start != con.end:
            after[con.end].add(con.start)
    order: list[str] = []
    visiting: set[str] = set()

    def visit(n: str, path: tuple[str, ...]) -> None:
        if n in order:
            return
        if n in visiting:
            cycle = " -> ".join((*path[path.index(n) :], n))
            raise SystemDescriptionError(system.file, "Connections", f"algebraic loop through feedthrough: {cycle}")
        visiting.add(n)
        for m in sorted(after[n], key=names.index):
            visit(m, (*path, n))
        visiting.discard(n)
        order.append(n)

    for n in names:
        visit(n, ())
    return order


def _feedthrough_outputs(system: System, component: str) -> set[str]:
    md = system.components[component].model_description
    return {u.variable.name for u in md.outputs if u.dependencies is None or len(u.dependencies) > 0}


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

    A run is either `run` (from the start time to a stop time, recorded) or driven by the caller:
    `start`, then `initialize`, then `advance` by whole base steps, with `save_state` and
    `restore_state` between steps (what the packed FMU of `wavecat pack` does). Both make the same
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
    ):
        if schedule not in SCHEDULES:
            raise InvalidValue("schedule", schedule, f"one of {', '.join(SCHEDULES)}")
        self.system, self.schedule = system, schedule
        self.order = feedthrough_order(system)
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
        self._live: _Live | None = None  # the run that `start` began (the caller advances it)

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
        self._live = None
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
        ratio = 1.0 if output_interval is None else float(output_interval) / base
        if not (math.isfinite(ratio) and 1 <= round(ratio) <= n_steps):
            raise InvalidValue("output_interval", output_interval, f"a positive multiple of the base step {base!r} s "
                               "and at most the run's length", "s")  # fmt: skip
        every = int(round(ratio))
        if abs(every * base - (output_interval or base)) > 1e-9 * base * every:
            raise InvalidValue("output_interval", output_interval, f"a positive multiple of the base step {base!r} s",
                               "s")  # fmt: skip
        if n_steps // every + 1 > MAX_RECORDED_ROWS:
            raise ValueError(
                f"output_interval = {output_interval!r} s records {n_steps // every + 1:.3g} rows over "
                f"{stop - t0:g} s: at most {MAX_RECORDED_ROWS:.0e}; choose a longer interval"
            )
        if timeout is not None and not timeout > 0:
            raise InvalidValue("timeout", timeout, "> 0", "s")
        overrides = self._checked_overrides(start_values)
        columns = self.columns
        started = _time.perf_counter()
        rows = np.empty((-(-n_steps // every) + 1, len(columns) + 1))
        n_rows, k, error, setup, loop_started = 0, 0, None, 0.0, 0.0
        self._live = None
        try:
            instances = self._enter_initialization(t0, stop, overrides)
            coupling = self._coupling(instances)
            coupling.initialize(t0)
            groups = _record_groups(instances, self.order, columns)
            n_rows = _record(groups, rows, 0, t0)
            setup = _time.perf_counter() - started
            loop_started = _time.perf_counter()
            deadline = math.inf if timeout is None else loop_started + timeout
            kernel = stepper() if isinstance(coupling, _Direct) else None
            chunk = max(1, min(n_steps, WATCH_STEPS if watch is not None else 2000))
            watched = 0  # rows handed to watch so far
            progress = RUN_PROGRESS.get()

            def check(k_done: int) -> None:
                nonlocal watched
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

            if kernel is not None:  # the same calls from C (bit-identical), recording included
                run = coupling.native(kernel, groups, rows, every, n_steps)
                for k in range(0, n_steps, chunk):
                    try:
                        n_rows = run(k, min(chunk, n_steps - k), t0, n_rows)
                    except CosimError:
                        n_rows = run.rows_done.value  # what the kernel recorded before the failure
                        raise
                    check(min(k + chunk, n_steps))
            else:
                step = coupling.step
                for k in range(n_steps):
                    step(k, t0 + k * base)
                    if (k + 1) % every == 0 or k + 1 == n_steps:
                        n_rows = _record(groups, rows, n_rows, t0 + (k + 1) * base)
                    if (k + 1) % chunk == 0 or k + 1 == n_steps:
                        check(k + 1)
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

    # -- shared by run() and the caller-driven run -------------------------------------------------
    def _checked_overrides(self, start_values: dict[str, dict[str, Any]] | None) -> dict[str, dict[str, Any]]:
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

    def _enter_initialization(self, t0: float, stop: float | None, overrides: dict) -> list[FmuInstance]:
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

    def _coupling(self, instances: list[FmuInstance]) -> _Cached | _Direct:
        if self.schedule in CACHED_SCHEDULES:
            return _Cached(self.system, self.order, instances, ecos=self.schedule == "ecos")
        return _Direct(self.system, self.order, instances, zero_delay=self.schedule == "zero-delay")

    # -- a run driven by the caller ----------------------------------------------------------------
    def start(
        self,
        *,
        start_time: float | None = None,
        stop_time: float | None = None,
        start_values: dict[str, dict[str, Any]] | None = None,
    ) -> None:
        """Begin a run that the caller advances: instantiate (or reset) the FMUs, set up the experiment,
        apply the start values and enter initialization mode. Values can then be set with
        `instance(name).set_values`; `initialize` ends initialization.

        Parameters
        ----------
        start_time : float, optional
            Default: the system's start time. Base step k is at ``start_time + k * base_step``.
        stop_time : float, optional
            Given to every FMU's fmi2SetupExperiment (None: no stop time defined).
        start_values : dict, optional
            ``{component: {variable: value}}`` applied after the system's parameter bindings.

        Raises
        ------
        CosimError
            If an FMU rejects the set-up or a start value (the instances stay, for `start` again).
        """
        t0 = self.system.start_time if start_time is None else float(start_time)
        if not math.isfinite(t0):
            raise InvalidValue("start_time", start_time, "finite", "s")
        if stop_time is not None and not (math.isfinite(stop_time) and stop_time > t0):
            raise InvalidValue("stop_time", stop_time, f"finite and after {t0!r} s", "s")
        overrides = self._checked_overrides(start_values)
        self._live = None
        instances = self._enter_initialization(t0, stop_time, overrides)
        live = self._live = _Live(t0, instances)
        live.probe_groups = _record_groups(instances, self.order, self.columns)
        live.probe = np.zeros((1, len(self.columns) + 1))

    def _running(self, what: str) -> _Live:
        live = self._live
        if live is None:
            raise RuntimeError(f"{what}: no run was started (call start first)")
        return live

    def instance(self, name: str) -> FmuInstance:
        """The live instance of component `name` (after `start`)."""
        live = self._running("instance")
        return live.instances[self.order.index(name)]

    def initialize(self) -> None:
        """End initialization: every FMU leaves initialization mode and the schedule's initial exchange runs.

        Raises
        ------
        CosimError
            If an FMU fails; the run stays failed until `start` or `restore_state`.
        """
        live = self._running("initialize")
        live.coupling = self._coupling(live.instances)
        try:
            live.coupling.initialize(live.t0)
            self._probe_runner(live)
            self.read_probe()
        except CosimError:
            live.failed = True
            raise

    def _probe_runner(self, live: _Live) -> None:
        """The C kernel's runner, which also records the probe after the last base step of each advance."""
        kernel = stepper() if isinstance(live.coupling, _Direct) else None
        live.runner = None
        if kernel is not None:  # records the probe after the last base step of each advance
            live.runner = live.coupling.native(kernel, live.probe_groups, live.probe, 1 << 62, 0)

    @property
    def probe(self) -> np.ndarray:
        """Time and the recorded columns (`columns`) after the last `advance` (or `initialize`): the
        same fmi2GetReal calls a recorded run makes, checked finite, from one call into the kernel."""
        return self._running("probe").probe[0]

    def read_probe(self) -> np.ndarray:
        """Read the recorded columns now into the probe and return it (in initialization mode, where
        start values change the outputs, or after a failure).

        Raises
        ------
        CosimError
            If an FMU fails the read or an output is not finite.
        """
        live = self._running("read_probe")
        _record(live.probe_groups, live.probe, 0, live.t0 + live.k * self.system.base_step)
        return live.probe[0]

    @property
    def steps(self) -> int:
        """Base steps done in the caller-driven run."""
        return self._running("steps").k

    @property
    def time(self) -> float:
        """The time the caller-driven run stands at (start time + steps * base step)."""
        live = self._running("time")
        return live.t0 + live.k * self.system.base_step

    def advance(self, n_steps: int) -> None:
        """Advance the caller-driven run by `n_steps` base steps (the calls `run` makes for them).

        Raises
        ------
        CosimError
            If an FMU fails or an output is not finite; the run is then failed (`restore_state`
            returns to a saved point, `start` begins again).
        """
        live = self._running("advance")
        if live.coupling is None:
            raise RuntimeError("advance: the run is still in initialization (call initialize first)")
        if live.failed:
            raise RuntimeError("advance: the run failed earlier (restore a saved state or start again)")
        n_steps = int(n_steps)
        if not 1 <= n_steps <= MAX_BASE_STEPS:
            raise ValueError(f"n_steps = {n_steps} is invalid: must be in [1, {MAX_BASE_STEPS:.0e}] per call")
        k0, t0 = live.k, live.t0
        try:
            if live.runner is not None:
                live.runner(k0, n_steps, t0, 0, k0 + n_steps)
            else:
                step, base = live.coupling.step, self.system.base_step
                for k in range(k0, k0 + n_steps):
                    step(k, t0 + k * base)
                _record(live.probe_groups, live.probe, 0, t0 + (k0 + n_steps) * base)
        except CosimError:
            live.failed = True
            raise
        live.k = k0 + n_steps

    def save_state(self) -> dict[str, Any]:
        """The whole state of the caller-driven run: every FMU's serialized FMU state, the master's
        step counter and its coupling buffers (JSON-safe but for the FMU states, which are bytes)."""
        live = self._running("save_state")
        fmus = {}
        for inst in live.instances:
            state = inst.slave.getFMUstate()
            try:
                fmus[inst.name] = bytes(inst.slave.serializeFMUstate(state))
            finally:
                inst.slave.freeFMUstate(state)
        coupling = live.coupling
        return {
            "t0": live.t0,
            "k": live.k,
            "initialized": coupling is not None,
            "fmus": fmus,
            "buffers": [list(b) for b in coupling.buffers()] if coupling is not None else [],
            "pending": list(getattr(coupling, "pending", [])),
        }

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return the caller-driven run to a state of `save_state` (of this Simulation's system).

        Raises
        ------
        ValueError
            If `state` does not fit this system.
        CosimError
            If an FMU rejects its state.
        """
        live = self._running("restore_state")
        if set(state["fmus"]) != {inst.name for inst in live.instances}:
            raise ValueError(f"the state holds components {sorted(state['fmus'])}, not those of {self.system.name}")
        for inst in live.instances:
            try:
                fmu_state = inst.slave.deSerializeFMUstate(state["fmus"][inst.name])
                try:
                    inst.slave.setFMUstate(fmu_state)
                finally:
                    inst.slave.freeFMUstate(fmu_state)
            except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException
                raise CosimError(inst.name, live.t0 + live.k * self.system.base_step, "fmi2SetFMUstate",
                                 inst.last_error or str(exc)) from None  # fmt: skip
            inst.failed = False
            inst.initialized = state["initialized"]
        if state["initialized"]:
            if live.coupling is None:
                live.coupling = self._coupling(live.instances)
                self._probe_runner(live)
            buffers = live.coupling.buffers()
            if [len(b) for b in buffers] != [len(b) for b in state["buffers"]]:
                raise ValueError("the state's coupling buffers do not fit this system and schedule")
            for buf, values in zip(buffers, state["buffers"], strict=True):
                buf[:] = [float(v) for v in values]
            if hasattr(live.coupling, "pending"):
                live.coupling.pending[:] = [bool(p) for p in state["pending"]]
        else:
            live.coupling, live.runner = None, None
        live.t0, live.k, live.failed = float(state["t0"]), int(state["k"]), False
        if live.coupling is not None:
            self.read_probe()


class _Stopped(CosimError):
    """A run stopped by its watch (the FMUs are sound)."""


class _Live:
    """The caller-driven run of a Simulation: its instances, coupling, kernel runner and step count."""

    def __init__(self, t0: float, instances: list[FmuInstance]):
        self.t0, self.instances = t0, instances
        self.k = 0
        self.coupling: _Cached | _Direct | None = None
        self.runner = None
        self.failed = False
        self.probe = np.zeros((1, 1))
        self.probe_groups: list[tuple] = []


def simulate_system(
    system: System,
    *,
    stop_time: float | None = None,
    schedule: str = "zero-delay",
    output_interval: float | None = None,
    start_values: dict[str, dict[str, Any]] | None = None,
    record: list[str] | None = None,
    timeout: float | None = None,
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

    Returns
    -------
    CosimResult
        If an FMU fails or produces a non-finite output, the run stops, every FMU is terminated
        and freed, `error` names the instance, the time and the variable, and `data` holds what
        was recorded up to then.
    """
    with Simulation(system, schedule=schedule, record=record) as sim:
        return sim.run(stop_time=stop_time, output_interval=output_interval, start_values=start_values,
                       timeout=timeout)  # fmt: skip


class _Cached:
    """Cached value transfer as libcosim does it (see the module docstring)."""

    def __init__(self, system: System, order: list[str], instances: list[FmuInstance], ecos: bool = False):
        self.ecos = ecos
        self.instances = instances
        self.base = system.base_step
        index = {n: i for i, n in enumerate(order)}
        self.dec = [system.components[n].decimation for n in order]
        outs: list[list[str]] = [[] for _ in order]
        ins: list[list[str]] = [[] for _ in order]
        for con in system.connections:
            if con.output not in outs[index[con.start]]:
                outs[index[con.start]].append(con.output)
            ins[index[con.end]].append(con.input)
        self.out_names = outs
        self.out_vr = [inst.vr(o) for inst, o in zip(instances, outs, strict=True)]
        self.in_vr = [inst.vr(i) for inst, i in zip(instances, ins, strict=True)]
        self.out_cache = [(ctypes.c_double * len(o))() for o in outs]
        self.in_cache = [(ctypes.c_double * len(i))() for i in ins]
        self.out_n = [ctypes.c_size_t(len(o)) for o in outs]
        self.in_n = [ctypes.c_size_t(len(i)) for i in ins]
        self.links = []  # (period, src, src position, dst, dst position)
        for con in system.connections:
            s, d = index[con.start], index[con.end]
            self.links.append((lcm(self.dec[s], self.dec[d]), s, outs[s].index(con.output), d,
                               ins[d].index(con.input)))  # fmt: skip
        self.pending = [False] * len(order)

    def buffers(self) -> list:
        """The value caches (the master's own state between steps)."""
        return [*self.out_cache, *self.in_cache]

    def _read(self, i: int, t: float) -> None:
        inst, n = self.instances[i], len(self.out_names[i])
        if n:
            st = inst.get_real(inst.c, self.out_vr[i], self.out_n[i], self.out_cache[i])
            if st > 1:
                inst.check(st, t, "fmi2GetReal")
            _finite(inst, tuple(self.out_names[i]), self.out_cache[i], t)

    def _write(self, i: int, t: float) -> None:
        inst, n = self.instances[i], len(self.in_cache[i])
        if n and self.pending[i]:
            st = inst.set_real(inst.c, self.in_vr[i], self.in_n[i], self.in_cache[i])
            if st > 1:
                inst.check(st, t, "fmi2SetReal")

    def _transfer(self, n_next: int | None) -> None:
        for period, s, sp, d, dp in self.links:
            if n_next is None or n_next % period == 0:
                self.in_cache[d][dp] = self.out_cache[s][sp]
                self.pending[d] = True

    def initialize(self, t0: float) -> None:
        for _ in range(len(self.instances)):
            for i in range(len(self.instances)):
                self._write(i, t0)
                self._read(i, t0)
            self._transfer(None)
        for i, inst in enumerate(self.instances):
            inst.exit_initialization(t0)
            self._read(i, t0)
        self._transfer(None)
        if self.ecos:
            self._refresh_all(t0)

    def _refresh_all(self, t: float) -> None:
        for i in range(len(self.instances)):
            self._write(i, t)
            self._read(i, t)

    def step(self, n: int, t: float) -> None:
        for i, inst in enumerate(self.instances):
            if n % self.dec[i] == 0:
                self._write(i, t)
                h = self.base if self.ecos else self.dec[i] * self.base
                status = inst.do_step(inst.c, ctypes.c_double(t), ctypes.c_double(h), 1)
                if status > 1:
                    inst.check(status, t, f"fmi2DoStep(t = {t:.6g} s, h = {h:g} s)")
                self._read(i, t)
        if self.ecos:
            self._transfer(None)
            self._refresh_all(t + self.base)
        else:
            self._transfer(n + 1)


class _Direct:
    """zero-delay and jacobi: at most one fmi2SetReal and one fmi2GetReal per component and base step.

    Each component's connected outputs are split into state-only ones (no declared dependency on
    an input) and feedthrough ones, each with a buffer. Inputs are gathered from those buffers
    into one buffer per component. A phase of the schedule is a list of operations:
    ("get", i, feedthrough?) and ("set", i), followed by the steps of the active components.
    """

    def __init__(self, system: System, order: list[str], instances: list[FmuInstance], zero_delay: bool):
        self.instances = instances
        self.base = system.base_step
        n = len(order)
        index = {name: i for i, name in enumerate(order)}
        self.dec = [system.components[name].decimation for name in order]
        feeds = [_feedthrough_outputs(system, name) for name in order]
        outs: list[list[list[str]]] = [[[], []] for _ in order]  # [state-only, feedthrough]
        ins: list[list[str]] = [[] for _ in order]
        for con in system.connections:
            s, d = index[con.start], index[con.end]
            group = outs[s][1 if con.output in feeds[s] else 0]
            if con.output not in group:
                group.append(con.output)
            ins[d].append(con.input)
        self.out_names = outs
        self.out_vr = [[inst.vr(g) for g in og] for inst, og in zip(instances, outs, strict=True)]
        self.out_buf = [[(ctypes.c_double * len(g))() for g in og] for og in outs]
        self.out_n = [[ctypes.c_size_t(len(g)) for g in og] for og in outs]
        self.in_vr = [inst.vr(i) for inst, i in zip(instances, ins, strict=True)]
        self.in_buf = [(ctypes.c_double * len(i))() for i in ins]
        self.in_n = [ctypes.c_size_t(len(i)) for i in ins]
        self.route: list[list[tuple]] = [[] for _ in order]  # (input position, source buffer, position)
        for con in system.connections:
            s, d = index[con.start], index[con.end]
            kind = 1 if con.output in feeds[s] else 0
            self.route[d].append((ins[d].index(con.input), self.out_buf[s][kind], outs[s][kind].index(con.output)))
        period = lcm(*self.dec)
        self.phases = []
        for p in range(period):
            active = [i for i in range(n) if p % self.dec[i] == 0]
            stepped = [i for i in range(n) if (p - 1) % period % self.dec[i] == 0]  # active one base step ago
            ops: list[tuple] = []
            if zero_delay:
                ops += [("get", i, 0) for i in stepped if outs[i][0]]
                for i in active:  # dependency order
                    if ins[i]:
                        ops.append(("set", i))
                    if outs[i][1]:
                        ops.append(("get", i, 1))
            else:
                ops += [("get", i, kind) for i in stepped for kind in (0, 1) if outs[i][kind]]
                ops += [("set", i) for i in active if ins[i]]
            steps = [(instances[i], ctypes.c_double(self.dec[i] * self.base)) for i in active]
            self.phases.append((ops, steps))
        self.all_ops = [("get", i, 0) for i in range(n) if outs[i][0]]
        for i in range(n):
            if ins[i]:
                self.all_ops.append(("set", i))
            if outs[i][1]:
                self.all_ops.append(("get", i, 1))

    def buffers(self) -> list:
        """The value buffers (the master's own state between steps)."""
        return [*(b for bufs in self.out_buf for b in bufs), *self.in_buf]

    def initialize(self, t0: float) -> None:
        for inst in self.instances:
            inst.exit_initialization(t0)
        # initial exchange: every connection once, in dependency order, so that no component
        # starts from the start values of its inputs (matters for jacobi)
        self._run(self.all_ops, t0)

    def _run(self, ops: list[tuple], t: float) -> None:
        for op in ops:
            i = op[1]
            inst = self.instances[i]
            if op[0] == "get":
                kind = op[2]
                buf = self.out_buf[i][kind]
                st = inst.get_real(inst.c, self.out_vr[i][kind], self.out_n[i][kind], buf)
                if st > 1:
                    inst.check(st, t, f"fmi2GetReal({', '.join(self.out_names[i][kind])})")
                total = sum(buf)
                if total - total != 0.0:  # NaN or +-inf among the values
                    _finite(inst, tuple(self.out_names[i][kind]), buf, t)
            else:
                buf = self.in_buf[i]
                for pos, src, src_pos in self.route[i]:
                    buf[pos] = src[src_pos]
                st = inst.set_real(inst.c, self.in_vr[i], self.in_n[i], buf)
                if st > 1:
                    inst.check(st, t, "fmi2SetReal")

    def native(self, kernel, groups: list[tuple], rows: np.ndarray, every: int, n_total: int):
        """A runner of n base steps from k through the C kernel (same calls as `step`), which
        records into `rows` (C-contiguous float64) as `_record` does."""
        from .stepper import WsOp

        flat, starts, keep = [], [0], []
        for ops, steps in self.phases:
            for op in ops:
                i, inst = op[1], self.instances[op[1]]
                w = WsOp()
                w.component = inst.c.value
                w.tag = len(flat)
                if op[0] == "get":
                    kind = op[2]
                    w.kind, w.fn = 0, ctypes.cast(inst.get_real, ctypes.c_void_p).value
                    vr, buf = self.out_vr[i][kind], self.out_buf[i][kind]
                else:
                    w.kind, w.fn = 1, ctypes.cast(inst.set_real, ctypes.c_void_p).value
                    vr, buf = self.in_vr[i], self.in_buf[i]
                    pos = (ctypes.c_int * len(self.route[i]))(*[r[0] for r in self.route[i]])
                    src = (ctypes.c_void_p * len(self.route[i]))(
                        *[ctypes.addressof(r[1]) + 8 * r[2] for r in self.route[i]]
                    )
                    w.n_route, w.route_pos, w.route_src = (
                        len(self.route[i]),
                        ctypes.addressof(pos),
                        ctypes.addressof(src),
                    )
                    keep += [pos, src]
                w.vr, w.n, w.buf = ctypes.addressof(vr), len(buf), ctypes.addressof(buf)
                flat.append((w, op))
            for inst, h in steps:
                w = WsOp()
                w.kind, w.tag, w.fn = 2, len(flat), ctypes.cast(inst.do_step, ctypes.c_void_p).value
                w.component, w.h = inst.c.value, h.value
                flat.append((w, ("step", self.instances.index(inst))))
            starts.append(len(flat))
        ops_array = (WsOp * len(flat))(*[w for w, _ in flat])
        starts_array = (ctypes.c_int * len(starts))(*starts)
        fail_k, fail_j = ctypes.c_long(), ctypes.c_int()
        n_phases, base = len(self.phases), self.base
        meta = [op for _, op in flat]
        assert rows.flags.c_contiguous and rows.dtype == np.float64
        rec_ops = (WsOp * max(1, len(groups)))()
        for r, (inst, vr, n, buf, cols, _) in enumerate(groups):
            pos = (ctypes.c_int * len(cols))(*cols)
            keep.append(pos)
            w = rec_ops[r]
            w.kind, w.tag, w.fn = 0, -1 - r, ctypes.cast(inst.get_real, ctypes.c_void_p).value
            w.component, w.vr, w.n, w.buf = inst.c.value, ctypes.addressof(vr), n.value, ctypes.addressof(buf)
            w.route_pos = ctypes.addressof(pos)
        stride, rows_ptr, n_rows = rows.shape[1], rows.ctypes.data, ctypes.c_long()

        def run(k0: int, n: int, t0: float, rows_done: int, k_total: int | None = None) -> int:
            n_rows.value = rows_done
            last = n_total if k_total is None else k_total  # a row is also recorded after base step last - 1
            st = kernel(ops_array, starts_array, n_phases, k0, n, t0, base, rec_ops, len(groups), every, last,
                        rows_ptr, stride, ctypes.byref(n_rows), ctypes.byref(fail_k), ctypes.byref(fail_j))  # fmt: skip
            if st == 0:
                return n_rows.value
            t = t0 + fail_k.value * base
            if fail_j.value < 0:  # a recording call
                inst, _, _, buf, _, names = groups[-1 - fail_j.value]
                if st < 0:
                    _finite(inst, names, buf, t)
                inst.check(st, t, "fmi2GetReal (recording)")
            op = meta[fail_j.value]
            i = op[1]
            inst = self.instances[i]
            if op[0] == "get":
                names = tuple(self.out_names[i][op[2]])
                if st < 0:
                    _finite(inst, names, self.out_buf[i][op[2]], t)
                inst.check(st, t, f"fmi2GetReal({', '.join(names)})")
            elif op[0] == "set":
                inst.check(st, t, "fmi2SetReal")
            h = self.dec[i] * base
            inst.check(st, t, f"fmi2DoStep(t = {t:.6g} s, h = {h:g} s)")

        run.rows_done = n_rows
        run.keep = (ops_array, starts_array, keep, rec_ops, rows)  # the kernel reads these buffers
        return run

    def step(self, k: int, t: float) -> None:
        ops, steps = self.phases[k % len(self.phases)]
        self._run(ops, t)
        ct = ctypes.c_double(t)
        for inst, h in steps:
            status = inst.do_step(inst.c, ct, h, 1)
            if status > 1:
                inst.check(status, t, f"fmi2DoStep(t = {t:.6g} s, h = {h.value:g} s)")


def _finite(src: FmuInstance, names: tuple[str, ...], buf, t: float) -> None:
    for j in range(len(names)):
        x = buf[j]
        if x - x != 0.0:  # NaN or +-inf
            raise CosimError(src.name, t, f"output {names[j]} = {x!r} is not finite")


def _record_groups(instances: list[FmuInstance], order: list[str], columns: list[str]) -> list[tuple]:
    """Per recorded component: (instance, vr array, count, buffer, row columns, names)."""
    by_comp: dict[str, list[tuple[int, str]]] = {}
    for j, col in enumerate(columns):
        comp, _, var = col.partition(".")
        by_comp.setdefault(comp, []).append((j, var))
    groups = []
    for comp, items in by_comp.items():
        inst = instances[order.index(comp)]
        n = len(items)
        names = tuple(v for _, v in items)
        cols = [j + 1 for j, _ in items]
        groups.append((inst, inst.vr(names), ctypes.c_size_t(n), (ctypes.c_double * n)(), cols, names))
    return groups


def _record(groups: list[tuple], rows: np.ndarray, i: int, t: float) -> int:
    rows[i, 0] = t
    for inst, vr, n, buf, cols, names in groups:
        st = inst.get_real(inst.c, vr, n, buf)
        if st > 1:
            inst.check(st, t, "fmi2GetReal (recording)")
        _finite(inst, names, buf, t)
        rows[i, cols] = buf
    return i + 1
