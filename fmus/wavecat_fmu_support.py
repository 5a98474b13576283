"""Shared machinery of the wavecat FMUs: the variable table, registration, validation, FMU state.

Each FMU's slave script declares one table of `Var` rows (name, causality, type, unit, range,
description, start, direct feedthrough). That table drives the variables pythonfmu registers, the
checks at initialization and at each step, and the modelDescription.xml post-processing at build
time (`wavecat.orchestrator.fmu_build`). No physics here: the slaves call `wavecat`.

Status rule (see fmus/native/wavecat_fmi2_shim.c): a rejected value is logged once, with
Fmi2Status.error, naming the variable, its value and the valid range; the callback then returns
without raising. The native shim turns that call's status into fmi2Error; the instance stays
alive for fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance. Python exceptions never escape a
callback on purpose; an unexpected one still becomes fmi2Fatal (pythonfmu's own mapping).

This module is bundled into every wavecat FMU under this one name, like the `wavecat` package
itself: FMUs of one build share it in a process, so FMUs of different wavecat versions must not be
loaded into one process (`SUPPORT_VERSION` is checked against `wavecat.__version__`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

import wavecat
from wavecat.params import Interval, field_info

SUPPORT_VERSION = "0.1.0"
if wavecat.__version__ != SUPPORT_VERSION:  # pragma: no cover - guards mixed installations
    raise ImportError(f"wavecat_fmu_support {SUPPORT_VERSION} does not match wavecat {wavecat.__version__}")

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
}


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
    else:
        f = next(f for f in dataclasses.fields(source) if f.name == (field or name))
        row = {"default": f.default, "unit": f.metadata["unit"], "doc": f.metadata["doc"], "valid": f.metadata["valid"]}
    start = row["default"] if start is None else start
    return Var(name, "parameter", unit=row["unit"], description=row["doc"], start=start, valid=row["valid"])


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
            self.register_variable(cls(var.name, **kw))
        self._inputs = tuple(v.name for v in self.VARIABLES if v.causality == "input" and v.type == "Real")
        self._stale = True  # outputs read before initialization ends are computed from the start values
        for kind in ("integer", "boolean", "string"):
            setattr(self, f"set_{kind}", self._mark(getattr(self, f"set_{kind}")))
        # fast paths of fmi2GetReal/fmi2SetReal (the hot path of every master): no per-value type
        # checks or lambdas; a value reference that is not a Real raises TypeError as in pythonfmu
        self._real_names = {vr: v.name for vr, v in self.vars.items() if isinstance(v, Real)}
        outputs = {v.name for v in self.VARIABLES if v.causality == "output"}
        self._real_settable = {vr: n for vr, n in self._real_names.items() if n not in outputs}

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
        try:
            return [float(getattr(self, names[vr])) for vr in vrs]
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not of type Real!") from None

    def set_real(self, vrs, values):
        names = self._real_settable
        for vr, value in zip(vrs, values, strict=True):
            name = names.get(vr)
            if name is None:
                what = f"output {self._real_names[vr]}" if vr in self._real_names else f"valueReference {vr}"
                self.reject(f"{self.instance_name}: {what} cannot be set (not a Real parameter or input)")
                continue
            setattr(self, name, value)
        if not self.initialized:
            self._stale = True

    def _preview(self) -> None:
        """Before initialization ends, outputs follow the current start values (FMI InitialUnknowns)."""
        self._stale = False
        if self.check_parameters() is None:
            try:
                self.initialize()
            except ValueError:
                pass  # reported once, at fmi2ExitInitializationMode

    def _mark(self, setter):
        def set_values(vrs, values):
            setter(vrs, values)
            if not self.initialized:
                self._stale = True

        return set_values

    # -- errors ----------------------------------------------------------------------------------
    def reject(self, message: str) -> None:
        """Log one error message; the native shim turns the current call's status into fmi2Error."""
        self.log(message.replace("%", " percent"), Fmi2Status.error)

    def check_parameters(self) -> str | None:
        """Range checks of the table; returns the first problem (variable, value, range) or None."""
        for var in self.VARIABLES:
            if var.causality == "parameter" and var.valid is not None:
                value = getattr(self, var.name)
                if isinstance(value, bool) or not isinstance(value, int | float) or value not in var.valid:
                    unit = f" {var.unit}" if var.unit else ""
                    return f"{var.name} = {value!r}{unit} is invalid: must be a finite number in {var.valid}"
        return None

    # -- FMI callbacks ---------------------------------------------------------------------------
    def exit_initialization_mode(self):
        problem = self.check_parameters()
        if problem is None:
            try:
                problem = self.initialize()
            except ValueError as exc:  # wavecat's ParameterError and friends name field, value, range
                problem = str(exc)
        if problem is not None:
            self.reject(f"{self.instance_name}: {problem}")
            self.initialized = False
            return
        self.initialized = True
        self._stale = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self.initialized:
            self.reject(f"{self.instance_name}: doStep at t = {current_time!r} s before a successful initialization")
            return False
        if not (math.isfinite(step_size) and step_size > 0.0):
            self.reject(f"{self.instance_name}: communication step {step_size!r} s is invalid: must be in (0, inf)")
            return False
        for name in self._inputs:
            value = getattr(self, name)
            if not math.isfinite(value):
                self.reject(
                    f"{self.instance_name}: input {name} = {value!r} at t = {current_time!r} s is invalid: "
                    "must be a finite number"
                )
                return False
        self.step(current_time, step_size)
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
        self.restore_internal_state(state["internal"])
        self._stale = False
