"""The errors of wavecat, in one module (as python-control's ``control/exception.py``).

`InvalidValue` is a value outside its valid set (a `ValueError` naming the field); `ParameterError`
one of a parameter table (`wavecat.params`). The co-simulation engine's errors derive from these
(`wavecat.orchestrator.cosim.errors`). Both are re-exported where they were first used
(`wavecat.params`).
"""

from __future__ import annotations

from typing import Any

__all__ = ["InvalidValue", "ParameterError"]


class InvalidValue(ValueError):
    """A value outside its valid set, naming the offending field.

    The message reads ``"<field> = <value><unit> is invalid: must be <rule>"``; a caller that
    knows the field by another name (a command-line option) rebuilds it from the attributes
    instead of parsing the text.

    Attributes
    ----------
    field : str
        Name of the offending field (e.g. ``"population_size"``).
    value : object
        The rejected value.
    rule : str
        What a valid value is (e.g. ``"in [2, 10000]"``).
    unit : str
        Unit of the value, or "".
    """

    def __init__(self, field: str, value: Any, rule: str, unit: str = ""):
        self.field, self.value, self.rule, self.unit = field, value, rule, unit
        super().__init__(f"{field} = {value!r}{f' {unit}' if unit else ''} is invalid: must be {rule}")


class ParameterError(InvalidValue):
    """A parameter value outside its valid interval: an `InvalidValue` (field, value, rule, unit) that
    also names the table it belongs to (``owner``, e.g. ``"VesselParams"``) and the interval (``valid``)."""

    def __init__(self, owner: str, field: str, value: Any, valid, unit: str):
        self.owner, self.valid = owner, valid
        super().__init__(field, value, f"a finite number in {valid}", unit if unit != "1" else "")
        self.args = (f"{owner}.{self}",)  # the message names the owner: VesselParams.ms = ...
