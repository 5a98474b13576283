"""The co-simulation engine's errors, in one module (as python-control's ``control/exception.py``).

Each is re-exported where it was first defined (`ssp`, `fmu_instance`, `execution`, `fmu_home`), so
that ``from wavecat.orchestrator.cosim.ssp import SystemDescriptionError`` keeps working.

- `InvalidValue` (from `wavecat.exceptions`): a value outside its valid set.
- `SystemDescriptionError`: a system file that cannot be simulated (file, element, problem).
- `StartValueError`: a start value given as text that the system cannot take.
- `CosimError`: a failed co-simulation (instance, time, call or variable).
- `RunFailed`: a co-simulation that a study needs whole stopped with an error.
- `BuildUnavailable`: what building (the stepping kernel here, the FMUs in the build layer) needs and lacks.
"""

from __future__ import annotations

from pathlib import Path

from wavecat.exceptions import InvalidValue

__all__ = [
    "BuildUnavailable",
    "CosimError",
    "InvalidValue",
    "RunFailed",
    "StartValueError",
    "SystemDescriptionError",
]


class SystemDescriptionError(ValueError):
    """A system file that cannot be simulated; the message names file, element and problem."""

    def __init__(self, file: Path | str, element: str, problem: str):
        self.file, self.element, self.problem = str(file), element, problem
        super().__init__(f"{file}: {element}: {problem}")


class StartValueError(InvalidValue):
    """A start value given as text that the system cannot take; `field` is ``component.variable``.

    The message reads ``"component.variable=text: why"``.
    """

    def __init__(self, field: str, value: str, why: str):
        super().__init__(field, value, why)
        self.args = (f"{field}={value}: {why}",)


class CosimError(RuntimeError):
    """A failed co-simulation: the message names the instance, the time and the variable or call."""

    def __init__(self, instance: str, time: float, what: str, detail: str = ""):
        self.instance, self.time, self.what, self.detail = instance, time, what, detail
        text = f"{instance} at t = {time:.6g} s: {what}"
        super().__init__(f"{text}: {detail}" if detail else text)


class RunFailed(RuntimeError):
    """A co-simulation that a study needs whole stopped with an error (its `CosimResult.error`).

    Attributes
    ----------
    what : str
        Which run (for example ``"passive"`` or ``"seed 3, passive"``).
    error : str
        The run's error: the instance, the time and the variable or call.
    """

    def __init__(self, what: str, error: str):
        self.what, self.error = what, error
        super().__init__(f"{what}: {error}")


class BuildUnavailable(RuntimeError):
    """Building needs what this machine lacks (a C compiler, the Python headers); the message says what."""
