"""A run driven by its caller: `DrivenRun`, a `Simulation`'s ``driven`` (the packed FMU's slave uses it).

`start` instantiates (or resets) the FMUs and enters initialization mode, `initialize` ends it,
`advance` goes on by whole base steps through the kernel's one ``advance`` (the same calls a
recorded `Simulation.run` makes), `probe` holds the recorded columns after the last advance, and
`save_state` / `restore_state` hold the whole state: every FMU's serialized state, the step count and
the kernel's coupling state.

A DrivenRun holds its host (the `Simulation`) by the interface `RunHost` states: the system, the order and
the recorded columns, and the four steps a run shares with a recorded `Simulation.run`; the kernels by
theirs (`coupling_state`, `set_coupling_state`, `initialize`, `advance`).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from .errors import CosimError, InvalidValue
from .fmu_instance import FmuInstance
from .kernel import CachedKernel, DirectKernel
from .observer import Recorder

__all__ = ["DrivenRun", "RunHost"]

MAX_ADVANCE = 10**9
"""The most base steps of one `DrivenRun.advance`."""


class RunHost(Protocol):
    """What a `DrivenRun` needs of its host (a `Simulation`): the steps a recorded run makes too."""

    system: Any  #: the `System`
    order: list[str]  #: the components in the order of the instances
    columns: list[str]  #: the recorded ``component.variable`` columns

    def check_start_values(self, start_values: dict[str, dict[str, Any]] | None) -> dict[str, dict[str, Any]]: ...

    def enter_initialization(self, t0: float, stop: float | None, overrides: dict) -> list[FmuInstance]: ...

    def new_kernel(self, instances: list[FmuInstance]) -> DirectKernel | CachedKernel: ...

    def new_recorder(self, kernel: DirectKernel | CachedKernel, instances: list[FmuInstance]) -> Recorder: ...


class DrivenRun:
    """The caller-driven run of a `Simulation` (``sim.driven``): one run at a time, begun by `start`.

    Parameters
    ----------
    host : RunHost
        The Simulation whose FMUs, order and columns the run uses.
    """

    def __init__(self, host: RunHost):
        self.host = host
        self._live: _Live | None = None

    def stop(self) -> None:
        """Forget the run (the host's FMUs are the host's: it resets or frees them)."""
        self._live = None

    @property
    def columns(self) -> list[str]:
        """The recorded columns of the probe (the host's)."""
        return self.host.columns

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
        t0 = self.host.system.start_time if start_time is None else float(start_time)
        if not math.isfinite(t0):
            raise InvalidValue("start_time", start_time, "finite", "s")
        if stop_time is not None and not (math.isfinite(stop_time) and stop_time > t0):
            raise InvalidValue("stop_time", stop_time, f"finite and after {t0!r} s", "s")
        overrides = self.host.check_start_values(start_values)
        self._live = None
        instances = self.host.enter_initialization(t0, stop_time, overrides)
        live = self._live = _Live(t0, instances)
        live.probe = np.zeros((1, len(self.columns) + 1))

    def _running(self, what: str) -> _Live:
        live = self._live
        if live is None:
            raise RuntimeError(f"{what}: no run was started (call start first)")
        return live

    def instance(self, name: str) -> FmuInstance:
        """The live instance of component `name` (after `start`)."""
        live = self._running("instance")
        return live.instances[self.host.order.index(name)]

    def initialize(self) -> None:
        """End initialization: every FMU leaves initialization mode and the schedule's initial exchange runs.

        Raises
        ------
        CosimError
            If an FMU fails; the run stays failed until `start` or `restore_state`.
        """
        live = self._running("initialize")
        self._bind(live)
        try:
            live.kernel.initialize(live.t0)
            self.read_probe()
        except CosimError:
            live.failed = True
            raise

    def _bind(self, live: _Live) -> None:
        """The caller-driven run's kernel, and its recorder of the probe (one row, after each advance)."""
        live.kernel = self.host.new_kernel(live.instances)
        live.recorder = self.host.new_recorder(live.kernel, live.instances)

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
        if live.recorder is None:  # in initialization mode: no kernel yet
            live.recorder = Recorder(self.columns, live.instances)
        live.recorder.record_all(live.probe, 0, live.t0 + live.k * self.host.system.base_step)
        return live.probe[0]

    @property
    def steps(self) -> int:
        """Base steps done in the caller-driven run."""
        return self._running("steps").k

    @property
    def time(self) -> float:
        """The time the caller-driven run stands at (start time + steps * base step)."""
        live = self._running("time")
        return live.t0 + live.k * self.host.system.base_step

    def advance(self, n_steps: int) -> None:
        """Advance the caller-driven run by `n_steps` base steps (the calls `run` makes for them).

        Raises
        ------
        CosimError
            If an FMU fails or an output is not finite; the run is then failed (`restore_state`
            returns to a saved point, `start` begins again).
        """
        live = self._running("advance")
        if live.kernel is None:
            raise RuntimeError("advance: the run is still in initialization (call initialize first)")
        if live.failed:
            raise RuntimeError("advance: the run failed earlier (restore a saved state or start again)")
        n_steps = int(n_steps)
        if not 1 <= n_steps <= MAX_ADVANCE:
            raise ValueError(f"n_steps = {n_steps} is invalid: must be in [1, {MAX_ADVANCE:.0e}] per call")
        k0, t0 = live.k, live.t0
        try:  # the probe: one row, after the last base step (every = a period no advance reaches)
            live.kernel.advance(live.recorder, live.probe, 0, k0, n_steps, t0, 1 << 62, k0 + n_steps)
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
        coupling = live.kernel.coupling_state() if live.kernel is not None else {"buffers": [], "pending": []}
        return {"t0": live.t0, "k": live.k, "initialized": live.kernel is not None, "fmus": fmus, **coupling}

    def restore_state(self, state: dict[str, Any]) -> None:
        """Return the caller-driven run to a state of `save_state` (of its host's system).

        Raises
        ------
        ValueError
            If `state` does not fit this system.
        CosimError
            If an FMU rejects its state.
        """
        live = self._running("restore_state")
        if set(state["fmus"]) != {inst.name for inst in live.instances}:
            raise ValueError(f"the state holds components {sorted(state['fmus'])}, not those of "
                             f"{self.host.system.name}")  # fmt: skip
        for inst in live.instances:
            try:
                fmu_state = inst.slave.deSerializeFMUstate(state["fmus"][inst.name])
                try:
                    inst.slave.setFMUstate(fmu_state)
                finally:
                    inst.slave.freeFMUstate(fmu_state)
            except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException
                raise CosimError(inst.name, live.t0 + live.k * self.host.system.base_step, "fmi2SetFMUstate",
                                 inst.last_error or str(exc)) from None  # fmt: skip
            inst.failed = False
            inst.initialized = state["initialized"]
        if state["initialized"]:
            if live.kernel is None:
                self._bind(live)
            live.kernel.set_coupling_state(state)
        else:
            live.kernel, live.recorder = None, None
        live.t0, live.k, live.failed = float(state["t0"]), int(state["k"]), False
        if live.kernel is not None:
            self.read_probe()


class _Live:
    """The caller-driven run of a Simulation: its instances, kernel, probe recorder and step count."""

    def __init__(self, t0: float, instances: list[FmuInstance]):
        self.t0, self.instances = t0, instances
        self.k = 0
        self.kernel: DirectKernel | CachedKernel | None = None
        self.recorder: Recorder | None = None
        self.failed = False
        self.probe = np.zeros((1, 1))
