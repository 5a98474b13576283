"""A whole SSP system as one FMI 2.0 Co-Simulation FMU (``wavecat pack``): the slave behind it.

The packed FMU carries, in its resources folder, the system (``system/SystemStructure.ssd`` with
its FMUs in ``system/resources/``), the member FMUs already extracted (``members/<name>/``), the
`wavecat` package with its orchestrator, and ``wavecat_pack.json``: the variable table that
`wavecat.orchestrator.fmubuild.pack` derived from the members when it packed them. Inside, the project's
multi-rate master (`wavecat.orchestrator.cosim.Simulation`) runs the members with their own step
sizes and the schedule of the ``schedule`` parameter; its state is the members' FMU states and the
master's step counter and coupling buffers together.

Outside, the FMU shows:

- every member parameter as ``component.variable`` (start: the system's binding, else the
  member's start), every member output as ``component.variable``, every member input that no
  connection drives as an input ``component.variable``, and the String parameter ``schedule``;
- a communication step that is a whole number of the system's base steps (anything else is
  fmi2Discard with a message that says why, and nothing is computed);
- outputs at a communication point that are the members' outputs after the master's last base
  step: an input set now acts from the next fmi2DoStep (it is set on its member at the step's
  start), so no output feeds through from an input (the ModelStructure says so).

The slave of one packed FMU is a subclass made by `packed_class` in a generated script
(``wavecat_packed_<Name>.py``) whose name is unique, as every FMU module's must be.
"""

from __future__ import annotations

import base64
import ctypes
import json
import math
from pathlib import Path
from typing import Any

from pythonfmu.enums import Fmi2Status

from wavecat.orchestrator.cosim import (
    MAX_BASE_STEPS,
    SCHEDULES,
    STEP_RTOL,
    CosimError,
    Simulation,
    base_steps,
    read_system,
)
from wavecat.params import Interval

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import TableSlave, Var
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import TableSlave, Var

_SYSTEMS: dict[str, Any] = {}  # resources folder -> System (read once per process)


def _var(row: dict[str, Any]) -> Var:
    lo = -math.inf if row.get("min") is None else float(row["min"])
    hi = math.inf if row.get("max") is None else float(row["max"])
    valid = Interval(lo, hi, lo_closed=math.isfinite(lo), hi_closed=math.isfinite(hi)) if row["type"] in (
        "Real", "Integer") else None  # fmt: skip
    return Var(row["name"], row["causality"], row["type"], unit=row.get("unit", ""),
               description=row.get("description", ""), start=row.get("start"), valid=valid)  # fmt: skip


def packed_class(spec_path: Path | str) -> type:
    """The slave class of the packed FMU whose table is the JSON file `spec_path` (its modelIdentifier)."""
    spec = json.loads(Path(spec_path).read_text(encoding="utf-8"))
    return type(spec["name"], (PackedSystem,), {
        "SPEC": spec,
        "VARIABLES": tuple(_var(r) for r in spec["variables"]),
        "description": spec["description"],
        "__module__": f"wavecat_packed_{spec['name']}",
    })  # fmt: skip


class PackedSystem(TableSlave):
    """The slave of a packed system (see the module docstring); `packed_class` makes one per FMU."""

    SPEC: dict[str, Any] = {}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._resources = Path(kwargs.get("resources") or ".")
        rows = self.SPEC["variables"]
        by_name = {v.name: vr for vr, v in self.vars.items()}
        # value reference -> (component, variable) of the member it stands for
        self._member = {by_name[r["name"]]: (r["component"], r["variable"]) for r in rows if "component" in r}
        self._member_vr: dict[int, tuple[Any, int]] = {}  # outer vr -> (live FmuInstance, inner vr), after start
        self._inputs = [by_name[r["name"]] for r in rows if r["causality"] == "input"]  # undriven member inputs
        self._input_plan: list[tuple] = []  # per member with Real inputs: how to set them (_bind)
        self._other_inputs: list[tuple] = []
        self._picks: dict[tuple[int, ...], list] = {}  # fmi2GetReal's value references -> where each value is
        self._sim: Simulation | None = None
        self._start_time, self._stop_time = 0.0, None
        self._base = float(self.SPEC["base_step"])
        self._running = False  # between a successful initialization and a failure/reset

    # -- the members ------------------------------------------------------------------------------
    def _system(self):
        key = str(self._resources)
        if key not in _SYSTEMS:
            _SYSTEMS[key] = read_system(self._resources / self.SPEC["layout"]["system"])
        return _SYSTEMS[key]

    def _simulation(self) -> Simulation:
        if self._sim is None or self._sim.schedule != self.schedule:
            if self._sim is not None:
                self._sim.close()
                self._sim = None
            system = self._system()
            members = self._resources / self.SPEC["layout"]["members"]
            extracted = {str(c.source): str(members / c.source.stem) for c in system.components.values()}
            self._sim = Simulation(system, schedule=self.schedule, extracted=extracted, on_log=self._member_log)
        return self._sim

    def _member_log(self, member: str, status: int, text: str) -> None:
        """A member's message goes to this FMU's host. Errors are not repeated: the call that failed
        reports them (the master's error names the member and carries its last error message)."""
        if status < 3:
            level = Fmi2Status(status) if 0 <= status <= 2 else Fmi2Status.warning
            self.log(f"{self.instance_name}: {member}: {text}", level)

    def _start_values(self) -> dict[str, dict[str, Any]]:
        values: dict[str, dict[str, Any]] = {}
        for vr, (comp, var) in self._member.items():
            v = self.vars[vr]
            if v.name in self._table and self._table[v.name].causality != "output":
                values.setdefault(comp, {})[var] = getattr(self, v.name)
        return values

    def _bind(self) -> None:
        """Outer value reference -> the live member instance and its value reference; the input plan."""
        sim = self._sim
        self._member_vr = {}
        for vr, (comp, var) in self._member.items():
            inst = sim.driven.instance(comp)
            self._member_vr[vr] = (inst, inst.vars[var].valueReference)
        by_inst: dict[int, tuple[Any, list[int], list[str]]] = {}
        self._other_inputs = [(sim.driven.instance(self._member[vr][0]), self._member[vr][1], self.vars[vr].name)
                              for vr in self._inputs if self.vars[vr].__class__.__name__ != "Real"]  # fmt: skip
        for vr in self._inputs:
            if self.vars[vr].__class__.__name__ != "Real":
                continue
            inst, inner = self._member_vr[vr]
            entry = by_inst.setdefault(id(inst), (inst, [], []))
            entry[1].append(inner)
            entry[2].append(self.vars[vr].name)
        self._input_plan = [
            (
                inst,
                (ctypes.c_uint * len(refs))(*refs),
                ctypes.c_size_t(len(refs)),
                (ctypes.c_double * len(refs))(),
                names,
            )
            for inst, refs, names in by_inst.values()
        ]
        self._picks.clear()

    def _fail(self, what: str, exc: Exception) -> None:
        self._running = False
        self.reject(f"{self.instance_name}: {what}: {exc}")

    @property
    def max_step_size(self) -> float:
        """The longest communication step [s]: MAX_BASE_STEPS base steps (the native bridge refuses a
        longer one before it runs, and the instance stays as it was)."""
        return MAX_BASE_STEPS * self._base

    # -- FMI callbacks ----------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None):
        self._start_time = float(start_time)
        self._stop_time = None if stop_time is None else float(stop_time)

    def enter_initialization_mode(self):
        if self.schedule not in SCHEDULES:
            self.reject(f"{self.instance_name}: parameter schedule = {self.schedule!r} is invalid: must be one of "
                        f"{', '.join(SCHEDULES)}")  # fmt: skip
            return
        try:
            sim = self._simulation()
            sim.driven.start(start_time=self._start_time, stop_time=self._stop_time, start_values=self._start_values())
            self._bind()
        except (CosimError, ValueError) as exc:
            self._fail("entering initialization", exc)

    def exit_initialization_mode(self):
        if self._sim is None or not self._member_vr:
            self.reject(f"{self.instance_name}: the members did not enter initialization (see the earlier error)")
            return
        try:
            self._set_inputs()
            self._sim.driven.initialize()
        except (CosimError, RuntimeError) as exc:
            self._fail("leaving initialization", exc)
            return
        self.initialized = self._running = True
        self._stale = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self._running:
            self.reject(f"{self.instance_name}: doStep at t = {current_time!r} s: the system is not initialized, "
                        "or failed earlier (fmi2Reset, or fmi2SetFMUstate to a saved state)")  # fmt: skip
            return False
        ratio = step_size / self._base
        if not ratio <= MAX_BASE_STEPS + 0.5:  # checked before rounding: round(1e19) overflows the kernel's count
            self.reject(f"{self.instance_name}: doStep(t = {current_time!r} s, h = {step_size!r} s) is refused: "
                        f"a step is at most {MAX_BASE_STEPS:.0e} base steps of {self._base!r} s "
                        f"({MAX_BASE_STEPS * self._base:g} s); nothing was computed")  # fmt: skip
            return False
        # A step within rounding of a whole number of base steps (the engine's `base_steps`: 1e-9 of a base step,
        # or of the step count above 1) is that number, zero included: OMSimulator ends a run with a step of
        # about 1.7e-13 s.
        if abs(ratio) <= STEP_RTOL:
            return True  # nothing to compute: the members stay on their integer grid
        n = base_steps(step_size, self._base, most=MAX_BASE_STEPS)
        if n is None:
            n = max(round(ratio), 1)
            self.log(f"{self.instance_name}: communication step {step_size!r} s is not a whole number of the "
                     f"system's base step {self._base!r} s (the members step on that grid; use a multiple such as "
                     f"{n * self._base!r} s): nothing was computed", Fmi2Status.discard)  # fmt: skip
            return False
        try:
            self._set_inputs()
            self._sim.driven.advance(n)
        except (CosimError, RuntimeError, ValueError) as exc:
            self._fail(f"doStep(t = {current_time!r} s, h = {step_size!r} s)", exc)
            return False
        return True

    def terminate(self):
        pass  # the members are terminated when the instance is freed or reset

    def _set_inputs(self) -> None:
        """The outer inputs onto their members (at the start of a step and at the end of initialization)."""
        for inst, refs, n, buf, names in self._input_plan:
            for j, name in enumerate(names):
                buf[j] = getattr(self, name)
            status = inst.set_real(inst.c, refs, n, buf)
            if status > 1:
                inst.check(status, self._sim.driven.time, "fmi2SetReal")
        for inst, var, name in self._other_inputs:  # Integer, Boolean, String inputs (none in the shipped systems)
            inst.set_values({var: getattr(self, name)}, self._sim.driven.time)

    # -- values -----------------------------------------------------------------------------------
    def get_real(self, vrs):
        key = tuple(vrs)
        pick = self._picks.get(key)
        if pick is None:
            pick = self._pick(key)
            if pick is None:
                return [0.0] * len(key)
            self._picks[key] = pick
        row = None
        if self._running:  # the outputs the master read after its last step (in the same call into its kernel)
            row = self._sim.driven.probe
        elif any(name is None for name, _ in pick):  # initialization mode, or after a failure: read them now
            try:
                row = self._sim.driven.read_probe()
            except (CosimError, RuntimeError) as exc:
                self.reject(f"{self.instance_name}: reading the members' outputs: {exc}")
                return [0.0] * len(key)
        return [row[col] if name is None else float(getattr(self, name)) for name, col in pick]

    def _pick(self, key: tuple[int, ...]) -> list | None:
        """Per requested value: (None, its column of the master's probe) for a member output, (its
        name, None) for a parameter or input of this FMU; None (and the error logged) if there is none."""
        for vr in key:
            var = self.vars.get(vr)
            if var is None or var.__class__.__name__ != "Real":
                self.reject(f"{self.instance_name}: fmi2GetReal: {self._describe_vr(vr)} is not a Real variable")
                return None
            if self._table[var.name].causality == "output" and not self._member_vr:
                self.reject(f"{self.instance_name}: output {var.name} is defined only after "
                            "fmi2EnterInitializationMode")  # fmt: skip
                return None
        columns = {c: j + 1 for j, c in enumerate(self._sim.columns)} if self._sim is not None else {}
        pick = []
        for vr in key:
            name = self.vars[vr].name
            if self._table[name].causality == "output":
                comp, var = self._member[vr]
                pick.append((None, columns[f"{comp}.{var}"]))
            else:
                pick.append((name, None))
        return pick

    def _value_of(self, var, kind: str):
        if self._table[var.name].causality != "output":
            return getattr(self, var.name)
        inst, inner = self._member_vr.get(var.value_reference, (None, None))
        if inst is None:
            raise LookupError(f"output {var.name} is defined only after fmi2EnterInitializationMode")
        return getattr(inst.slave, f"get{kind}")([inner])[0]

    def set_real(self, vrs, values):
        self._set_and_forward(super().set_real, vrs, values)

    def _set_typed(self, kind: str, vrs, values) -> None:
        self._set_and_forward(lambda v, x: super(PackedSystem, self)._set_typed(kind, v, x), vrs, values)

    def _set_and_forward(self, setter, vrs, values) -> None:
        """Set (with the table's checks); in initialization mode, parameters then go to their members
        at once, so that their checks apply (a rejected one is restored here too). Before
        initialization they are applied at fmi2EnterInitializationMode; inputs at each step."""
        forward = []
        if self._member_vr and not self.initialized:
            forward = [
                vr for vr in vrs if vr in self._member and self._table[self.vars[vr].name].causality == "parameter"
            ]
        before = {vr: getattr(self, self.vars[vr].name) for vr in forward}
        setter(vrs, values)
        for vr in forward:
            name = self.vars[vr].name
            comp, var = self._member[vr]
            try:
                self._sim.driven.instance(comp).set_values({var: getattr(self, name)}, self._start_time)
            except CosimError as exc:
                setattr(self, name, before[vr])
                self._fail(f"setting {name}", exc)
                return

    # -- FMU state: the members' states and the master's together ---------------------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        state = super()._get_fmu_state()
        state["running"] = self._running
        state["time"] = [self._start_time, self._stop_time]
        if self._sim is not None and self._member_vr:
            run = self._sim.driven.save_state()
            run["fmus"] = {k: base64.b64encode(v).decode("ascii") for k, v in run["fmus"].items()}
            state["run"] = run
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        run = state.get("run")
        if run is not None:
            if self._sim is None or not self._member_vr:
                raise RuntimeError("this state was taken after fmi2EnterInitializationMode: enter initialization "
                                   "before restoring it")  # fmt: skip
            run = {**run, "fmus": {k: base64.b64decode(v) for k, v in run["fmus"].items()}}
            self._sim.driven.restore_state(run)
        for name, value in state["vars"].items():
            setattr(self, name, value)
        self.initialized = state["initialized"]
        self._running = bool(state.get("running")) and run is not None
        self._start_time, self._stop_time = state["time"]
        self._stale = False

    # -- bridge hooks (fmus/native/bridge/bridge.h: HOOK_RESET, HOOK_RELEASE, MAX_STEP) ------------------
    def _wavecat_reset(self) -> None:
        """fmi2Reset: start values back, the members kept (reset at the next initialization)."""
        for var in self.VARIABLES:
            if var.causality != "output":
                setattr(self, var.name, var.start)
        self.initialized = self._running = False
        self._member_vr = {}
        self._input_plan, self._other_inputs = [], []
        self._picks.clear()
        self._start_time, self._stop_time = 0.0, None

    def _wavecat_release(self) -> None:
        """fmi2FreeInstance (and a failed reset): free the members."""
        if self._sim is not None:
            self._sim.close()
            self._sim = None
        self._member_vr = {}
