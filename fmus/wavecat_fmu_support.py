"""Shared machinery of the wavecat FMUs: the variable table, registration, validation, FMU state.

Each FMU's slave script declares one table of `Var` rows (name, causality, type, unit, range,
description, start, direct feedthrough). That table drives the variables pythonfmu registers, the
checks at initialization and at each step, and the modelDescription.xml post-processing at build
time (`wavecat.orchestrator.fmubuild.fmu_build`). No physics here: the slaves call `wavecat`.

Status rule (see fmus/native/bridge/bridge_*.c, the bridge that calls these methods): a
rejected value is logged once, with Fmi2Status.error, naming the variable, its value and the
valid range; the callback then returns without raising, and the bridge makes the call fmi2Error.

- Setters check every value before they assign any: a rejected fmi2Set* changes nothing and the
  instance stays in its state. Rejected: a value reference that is not a settable variable of the
  setter's type, a non-finite Real, a parameter (variability fixed) after initialization.
- A failed computation (initialization, a step, an output) is fmi2Error and the bridge puts the
  instance in the error state (get values, get/set FMU state, reset, free). A step is atomic: a
  rejected step leaves the state where it was. No output is ever returned non-finite with fmi2OK.
- An unexpected exception is caught here and reported with the callback's name and the values
  involved; the bridge also catches anything that escapes, as fmi2Error. Nothing is fmi2Fatal.

This module is bundled into every wavecat FMU under this one name, like the `wavecat` package
itself: FMUs of one build share it in a process, so FMUs of different wavecat versions must not be
loaded into one process (`SUPPORT_VERSION` is checked against `wavecat.__version__`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

import wavecat
from wavecat.params import Interval, field_info
from wavecat.sensors import SensorParams

SUPPORT_VERSION = "0.1.0"
TINY_STEP = 1e-9
"""[s] A communication step this short is a host's rounding, not a step: fmi2OK with nothing computed (the state, the
outputs and their derivatives stay as they are: a difference quotient over 1e-13 s would be noise over nothing). The
packed FMUs take a step within 1e-9 of a base step of their grid the same way."""
if wavecat.__version__ != SUPPORT_VERSION:  # pragma: no cover - guards mixed installations
    raise ImportError(f"wavecat_fmu_support {SUPPORT_VERSION} does not match wavecat {wavecat.__version__}")

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
}


@contextlib.contextmanager
def _quiet():
    """No warnings on the host's stderr: a numerical failure is reported through the FMI logger."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        yield


def _finite(state: Any) -> bool:
    """Every float in a nested internal state is finite (the fast test of each step: plain loops)."""
    kind = type(state)
    if kind is float:
        return state - state == 0.0  # False for nan and +-inf
    if kind is dict:
        state = state.values()
    elif kind is not list and kind is not tuple:
        return True
    for value in state:
        if not _finite(value):
            return False
    return True


def _non_finite(state: Any, path: str = "state") -> str | None:
    """'state x[2] = nan is not finite' for the first non-finite float in a nested internal state, else None."""
    if isinstance(state, float):
        return None if math.isfinite(state) else f"{path} = {state!r} is not finite"
    if isinstance(state, dict):
        items = state.items()
    elif isinstance(state, list | tuple):
        items = enumerate(state)
    else:
        return None
    for key, value in items:
        found = _non_finite(value, f"{path}.{key}" if isinstance(key, str) else f"{path}[{key}]")
        if found:
            return found
    return None


@dataclass(frozen=True)
class Var:
    """One row of an FMU's variable table.

    Attributes
    ----------
    name : str
        Variable name, also the slave attribute that holds its value.
    causality : {"parameter", "input", "output"}
    type : {"Real", "Integer", "Boolean", "String"}
    unit : str
        SI unit ('' for none); Real only.
    description : str
    start : Any
        Start value (parameters and inputs).
    valid : Interval, optional
        Valid range (Real and Integer). modelDescription.xml gets its finite ends as min/max
        (FMI bounds are closed: an open end is written as its closure).
    depends_on : tuple of str
        Outputs only: the inputs that feed through to this output at the same communication point.
    """

    name: str
    causality: str
    type: str = "Real"
    unit: str = ""
    description: str = ""
    start: Any = None
    valid: Interval | None = None
    depends_on: tuple[str, ...] = ()

    @property
    def min(self) -> float | None:
        return self.valid.lo if self.valid is not None and math.isfinite(self.valid.lo) else None

    @property
    def max(self) -> float | None:
        return self.valid.hi if self.valid is not None and math.isfinite(self.valid.hi) else None

    @property
    def variability(self) -> str:
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"


def param(name: str, start: Any = None, source: Any = None, field: str | None = None) -> Var:
    """A Real parameter row taken from a wavecat parameter table (unit, description, range, default).

    By default from `wavecat.params` (field `name`); with `source`, from the fields of that
    dataclass (field `field`, default `name`), for example `wavecat.gasspring.GasSpringParams`.
    """
    if source is None:
        row = next(r for r in field_info() if r["name"] == name)
        return Var(name, "parameter", unit=row["unit"], description=row["doc"],
                   start=row["default"] if start is None else start, valid=row["valid"])  # fmt: skip
    f = next(f for f in dataclasses.fields(source) if f.name == (field or name))
    return field_param(f, name=name, start=start)


def field_param(f: dataclasses.Field, name: str | None = None, start: Any = None) -> Var:
    """A Real parameter row from one field of a wavecat parameter table (its metadata: unit, doc, valid)."""
    m = f.metadata
    return Var(name or f.name, "parameter", unit=m["unit"], description=m["doc"],
               start=f.default if start is None else start, valid=m["valid"])  # fmt: skip


def filter_param(name: str) -> Var:
    """A controller's row for one of the sensors' fields its Kalman filter is designed from
    (`wavecat.sensors.FILTER_DESIGN`)."""
    var = field_param(SensorParams.__dataclass_fields__[name])
    return dataclasses.replace(var, description=f"output feedback, what the Kalman filter assumes: {var.description}")


class TableSlave(Fmi2Slave):
    """pythonfmu slave driven by a `VARIABLES` table; subclasses add the physics calls.

    Subclass contract:

    - ``VARIABLES``: tuple of `Var`.
    - ``initialize()``: build the wavecat objects from the parameters; return an error message
      (str) to reject them, None to accept.
    - ``step(t, h)``: advance; inputs have been checked for finiteness.
    - outputs: attributes or properties named like the output variables.
    - ``internal_state()`` / ``restore_internal_state(d)``: JSON-safe state beyond the variables.
    """

    VARIABLES: tuple[Var, ...] = ()
    author = "wavecat"
    license = "MIT"
    version = SUPPORT_VERSION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.initialized = False
        for var in self.VARIABLES:
            if var.causality != "output":
                setattr(self, var.name, var.start)
        for var in self.VARIABLES:
            cls = _TYPES[var.type]
            kw: dict[str, Any] = {
                "causality": _CAUSALITY[var.causality],
                "variability": getattr(Fmi2Variability, var.variability),
                "description": var.description or None,
            }
            if var.causality == "output":
                kw["initial"] = Fmi2Initial.calculated
                kw["getter"] = self._getter(var.name)
                kw["setter"] = None
            self.register_variable(cls(var.name, **kw), nested=False)
        self._inputs = tuple(v.name for v in self.VARIABLES if v.causality == "input" and v.type == "Real")
        self._stale = True  # outputs read before initialization ends are computed from the start values
        self._table = {v.name: v for v in self.VARIABLES}
        # fast paths of fmi2GetReal/fmi2SetReal (the hot path of every master): no per-value type
        # checks or lambdas; a value reference that is not a Real raises TypeError as in pythonfmu
        self._real_names = {vr: v.name for vr, v in self.vars.items() if isinstance(v, Real)}
        outputs = {v.name for v in self.VARIABLES if v.causality == "output"}
        self._real_settable = {vr: n for vr, n in self._real_names.items() if n not in outputs}
        self._outputs = tuple(v.name for v in self.VARIABLES if v.causality == "output" and v.type == "Real")

    def _getter(self, name: str):
        def get():
            if self._stale:
                self._preview()
            return getattr(self, name)

        return get

    def get_real(self, vrs):
        if self._stale:
            self._preview()
        names = self._real_names
        values = []
        for vr in vrs:
            name = names.get(vr)
            if name is None:
                self.reject(f"{self.instance_name}: fmi2GetReal: {self._describe_vr(vr)} is not a Real variable")
                return [0.0] * len(vrs)
            try:
                value = float(getattr(self, name))
            except Exception as exc:  # noqa: BLE001 - a model error, reported with the values behind it
                self.reject(f"{self.instance_name}: output {name} cannot be computed from {self._operating_point()}: "
                            f"{exc}")  # fmt: skip
                return [0.0] * len(vrs)
            if not math.isfinite(value):
                self.reject(f"{self.instance_name}: {name} = {value!r} is not finite for {self._operating_point()}")
                return [0.0] * len(vrs)
            values.append(value)
        return values

    def set_real(self, vrs, values):
        names = self._real_settable
        checked = []
        for vr, value in zip(vrs, values, strict=True):
            name = names.get(vr)
            if name is None:
                what = f"output {self._real_names[vr]}" if vr in self._real_names else self._describe_vr(vr)
                self.reject(f"{self.instance_name}: {what} cannot be set (not a Real parameter or input)")
                return
            if not math.isfinite(value):
                var = self._table[name]
                unit = f" {var.unit}" if var.unit not in ("", "1") else ""
                where = f" in {var.valid}" if var.valid is not None else ""
                self.reject(f"{self.instance_name}: {var.causality} {name} = {value!r}{unit} is invalid: must be a "
                            f"finite number{where}")  # fmt: skip
                return
            if self._fixed_now(name, value):
                return
            checked.append((name, value))
        for name, value in checked:
            setattr(self, name, value)
        if not self.initialized:
            self._stale = True

    def set_integer(self, vrs, values):
        self._set_typed("Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._set_typed("Boolean", vrs, values)

    def set_string(self, vrs, values):
        self._set_typed("String", vrs, values)

    def get_integer(self, vrs):
        return self._get_typed("Integer", vrs, 0)

    def get_boolean(self, vrs):
        return self._get_typed("Boolean", vrs, False)

    def get_string(self, vrs):
        return self._get_typed("String", vrs, "")

    def _set_typed(self, kind: str, vrs, values) -> None:
        checked = []
        for vr, value in zip(vrs, values, strict=True):
            var = self.vars.get(vr)
            if var is None or var.__class__.__name__ != kind or var.causality == Fmi2Causality.output:
                self.reject(f"{self.instance_name}: fmi2Set{kind}: {self._describe_vr(vr)} is not a settable {kind} "
                            "variable")  # fmt: skip
                return
            if self._fixed_now(var.name, value):
                return
            checked.append((var.name, value))
        for name, value in checked:
            setattr(self, name, value)
        if not self.initialized:
            self._stale = True

    def _get_typed(self, kind: str, vrs, blank):
        values = []
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None or var.__class__.__name__ != kind:
                self.reject(f"{self.instance_name}: fmi2Get{kind}: {self._describe_vr(vr)} is not a {kind} variable")
                return [blank] * len(vrs)
            try:
                values.append(self._value_of(var, kind))
            except LookupError as exc:
                self.reject(f"{self.instance_name}: {exc}")
                return [blank] * len(vrs)
        return values

    def _value_of(self, var, kind: str):
        """The value of an Integer, Boolean or String variable; LookupError(message) if there is none
        (a slave whose outputs live elsewhere, the packed FMU's, overrides this)."""
        return getattr(self, var.name)

    def _fixed_now(self, name: str, value) -> bool:
        """A parameter (variability fixed) set after initialization: rejected, nothing changes."""
        if self.initialized and self._table[name].causality == "parameter":
            self.reject(
                f"{self.instance_name}: parameter {name} = {value!r} cannot be set after initialization "
                "(variability fixed): set it before fmi2ExitInitializationMode, or fmi2Reset first"
            )
            return True
        return False

    def _describe_vr(self, vr) -> str:
        var = self.vars.get(vr)
        return f"valueReference {vr}" + (f" ({var.name}, {var.__class__.__name__})" if var is not None else "")

    def _operating_point(self) -> str:
        """The values behind the outputs, for messages: every input, and the parameters not at their start value."""

        def fmt(n):
            v, unit = getattr(self, n), self._table[n].unit
            return f"{n} = {v:.6g}{' ' + unit if unit else ''}" if isinstance(v, float) else f"{n} = {v!r}"

        inputs = ", ".join(fmt(v.name) for v in self.VARIABLES if v.causality == "input")
        changed = [v.name for v in self.VARIABLES if v.causality == "parameter" and getattr(self, v.name) != v.start]
        params = ", ".join(fmt(n) for n in changed) if changed else "all at their start values"
        return f"inputs {inputs or '(none)'}; parameters {params}"

    def _preview(self) -> None:
        """Before initialization ends, outputs follow the current start values (FMI InitialUnknowns)."""
        self._stale = False
        if self.check_parameters() is None:
            try:
                with _quiet():
                    self.initialize()
            except Exception:  # noqa: BLE001
                pass  # reported once, at fmi2ExitInitializationMode

    # -- errors ----------------------------------------------------------------------------------
    def reject(self, message: str) -> None:
        """Log one error message; the native bridge turns the current call's status into fmi2Error."""
        self.log(message, Fmi2Status.error)

    def check_parameters(self) -> str | None:
        """Range checks of the table; returns the first problem (variable, value, range) or None."""
        for var in self.VARIABLES:
            if var.causality == "parameter" and var.valid is not None:
                value = getattr(self, var.name)
                if isinstance(value, bool) or not isinstance(value, int | float) or value not in var.valid:
                    unit = f" {var.unit}" if var.unit not in ("", "1") else ""
                    return f"{var.name} = {value!r}{unit} is invalid: must be a finite number in {var.valid}"
        return None

    # -- FMI callbacks ---------------------------------------------------------------------------
    def exit_initialization_mode(self):
        with _quiet():
            self._exit_initialization_mode()

    def _exit_initialization_mode(self):
        problem = self.check_parameters()
        if problem is None:
            try:
                problem = self.initialize()
            except ValueError as exc:  # wavecat's ParameterError and friends name field, value, range
                problem = str(exc)
            except Exception as exc:  # noqa: BLE001 - numerical failure: name the parameters behind it
                problem = f"the model cannot be built from {self._operating_point()}: {type(exc).__name__}: {exc}"
        if problem is None:
            problem = self._non_finite_outputs()
        if problem is not None:
            self.reject(f"{self.instance_name}: {problem}")
            self.initialized = False
            return
        self.initialized = True
        self._stale = False

    def _non_finite_outputs(self) -> str | None:
        """The first output that is not finite (or cannot be computed) now, as a message; None if all are."""
        for name in self._outputs:
            try:
                value = float(getattr(self, name))
            except Exception as exc:  # noqa: BLE001
                return f"output {name} cannot be computed from {self._operating_point()}: {exc}"
            if not math.isfinite(value):
                return f"output {name} = {value!r} is not finite for {self._operating_point()}"
        return None

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self.initialized:
            self.reject(f"{self.instance_name}: doStep at t = {current_time!r} s before a successful initialization")
            return False
        if not (math.isfinite(step_size) and step_size > 0.0):
            self.reject(f"{self.instance_name}: communication step {step_size!r} s is invalid: must be in (0, inf)")
            return False
        if step_size <= TINY_STEP:  # a host's rounding (OMSimulator ends a run with ~1e-13 s): nothing to compute
            return True
        for name in self._inputs:
            value = getattr(self, name)
            if not math.isfinite(value):
                self.reject(
                    f"{self.instance_name}: input {name} = {value!r} at t = {current_time!r} s is invalid: "
                    "must be a finite number"
                )
                return False
        saved = self.internal_state()
        try:
            self.step(current_time, step_size)
            state = self.internal_state()
            problem = None if _finite(state) else _non_finite(state)
        except Exception as exc:  # noqa: BLE001 - reported with the values behind it
            problem = f"{type(exc).__name__}: {exc}"
        if problem is not None:  # outputs are checked where they are read (get_real): here the new state
            self.restore_internal_state(saved)  # the step is atomic: the state stays at t
            self.reject(f"{self.instance_name}: doStep(t = {current_time!r} s, h = {step_size!r} s) is rejected and "
                        f"the state kept at t: {problem} for {self._operating_point()}")  # fmt: skip
            return False
        return True

    def initialize(self) -> str | None:  # pragma: no cover - overridden
        return None

    def step(self, t: float, h: float) -> None:  # pragma: no cover - overridden
        pass

    # -- FMU state: the variables that can be set plus the internal state --------------------------
    def internal_state(self) -> dict[str, Any]:
        return {}

    def restore_internal_state(self, state: dict[str, Any]) -> None:
        pass

    def _get_fmu_state(self) -> dict[str, Any]:
        settable = {v.name: getattr(self, v.name) for v in self.VARIABLES if v.causality != "output"}
        return {"vars": settable, "initialized": self.initialized, "internal": self.internal_state()}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        for name, value in state["vars"].items():
            setattr(self, name, value)
        self.initialized = state["initialized"]
        if self.initialized:
            self.restore_internal_state(state["internal"])
            self._stale = False
        else:  # taken before a successful initialization: the start values alone (nothing to rebuild)
            self._stale = True
