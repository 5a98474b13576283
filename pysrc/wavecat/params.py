"""Parameters of the quarter-vessel model, the wave and the LQR design, with validation.

Holds Table 1 of the paper (`VesselParams`), the parameters of the filtered-white-noise wave of
eq (3) (`WaveParams`, which the paper leaves unspecified), the LQR weights of eqs (14)-(15)
(`LqrWeights`) and a `Scenario` bundling the three.

Every field carries its SI unit, a description and its valid interval in the dataclass field
metadata; that one table drives validation, the command-line options and the documentation.
A value outside its interval raises `ParameterError` (a `ValueError`) naming the field, the value
and the valid range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from .exceptions import InvalidValue, ParameterError

__all__ = [
    "G",
    "Interval",
    "InvalidValue",
    "ParameterError",
    "VesselParams",
    "WaveParams",
    "LqrWeights",
    "Scenario",
    "field_info",
    "param",
    "Validated",
    "POSITIVE",
    "NONNEGATIVE",
]


@dataclass(frozen=True)
class Interval:
    """A real interval; open or closed at each end. Infinite ends are always open."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_closed: bool = False
    hi_closed: bool = False

    def __contains__(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        above = value >= self.lo if self.lo_closed else value > self.lo
        below = value <= self.hi if self.hi_closed else value < self.hi
        return above and below

    def __str__(self) -> str:
        left = "[" if self.lo_closed else "("
        right = "]" if self.hi_closed else ")"
        return f"{left}{_fmt(self.lo)}, {_fmt(self.hi)}{right}"


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(float(v))


G = 9.80665
"""Standard gravity [m/s²] (the static loads, the deep-water dispersion k = w² / g)."""

POSITIVE = Interval(0.0, math.inf)
NONNEGATIVE = Interval(0.0, math.inf, lo_closed=True)


def param(default: float, unit: str, doc: str, valid: Interval = POSITIVE) -> Any:
    return field(default=default, metadata={"unit": unit, "doc": doc, "valid": valid})


class Validated:
    """Mixin: validate every field against its metadata interval after construction."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            valid = f.metadata["valid"]
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ParameterError(type(self).__name__, f.name, value, valid, f.metadata["unit"]) from None
            if isinstance(value, bool) or number not in valid:
                raise ParameterError(type(self).__name__, f.name, value, valid, f.metadata["unit"])
            object.__setattr__(self, f.name, number)


@dataclass(frozen=True)
class VesselParams(Validated):
    """Table 1: the quarter-vessel two-degree-of-freedom model (Figure 2, eq 2).

    Table 1 prints the damping unit as "Nm/s"; the unit of a viscous damping coefficient is
    N s/m, which is what eq (2) needs (see docs/paper-notes.md).
    """

    ms: float = param(13.5, "kg", "mass of the quarter payload (sprung mass, cabin)")
    mu: float = param(36.0, "kg", "mass of half a pontoon (unsprung mass)")
    ks: float = param(4500.0, "N/m", "suspension spring stiffness")
    bs: float = param(294.0, "N.s/m", "suspension damping coefficient")
    kp: float = param(16000.0, "N/m", "pontoon equivalent (linearised) stiffness")


@dataclass(frozen=True)
class WaveParams(Validated):
    """Eq (3): filtered white noise, w' = -2 pi f0 w + 2 pi sqrt(G0 v) omega(t).

    The paper gives no values. Defaults (see docs/paper-notes.md): v = 30 kn, the speed the paper
    names for small rescue vessels; f0 = n00 v with the lower cut-off wavenumber n00 = 0.011 1/m of
    the filtered-white-noise excitation model; G0 such that the pontoon keeps contact with the
    water (3 x RMS(zu - w) below the static compression (ms + mu) g / kp = 30 mm).
    RMS *ratios* (reductions, fitness) do not depend on G0 v, but they do depend on f0.
    """

    f0: float = param(0.17, "Hz", "lower cut-off frequency of the wave filter")
    G0: float = param(1.0e-6, "m", "wave elevation spectral coefficient (G0 v is the noise intensity)")
    v: float = param(15.43, "m/s", "vessel speed (30 kn)")


@dataclass(frozen=True)
class LqrWeights(Validated):
    """Eqs (14)-(15): output weights E = diag(e3, e1, e2) on y = [zs'', zs - zu, zu - w], and R.

    Defaults: the GA optimum reported in section 5 and the printed R = 0.01.
    """

    e1: float = param(951632.4648260964, "1/m2", "weight on the suspension travel zs - zu", NONNEGATIVE)
    e2: float = param(6.581172322675923, "1/m2", "weight on the pontoon displacement zu - w", NONNEGATIVE)
    e3: float = param(15.251, "s4/m2", "weight on the cabin acceleration zs''", NONNEGATIVE)
    R: float = param(0.01, "1/N2", "weight on the control force U")

    @property
    def e(self) -> tuple[float, float, float]:
        """(e1, e2, e3), the weights the GA tunes (eq 20); the defaults are the paper's optimum."""
        return (self.e1, self.e2, self.e3)


_GROUPS = {"vessel": VesselParams, "wave": WaveParams, "weights": LqrWeights}


@dataclass(frozen=True)
class Scenario:
    """A complete analysis case: vessel (Table 1), wave (eq 3) and LQR weights (eqs 14-15)."""

    vessel: VesselParams = field(default_factory=VesselParams)
    wave: WaveParams = field(default_factory=WaveParams)
    weights: LqrWeights = field(default_factory=LqrWeights)
    name: str = "custom"

    def replace(self, **overrides: float) -> Scenario:
        """Return a copy with fields of any group replaced by name (``kp=..., f0=..., e1=...``).

        Raises
        ------
        TypeError
            For a name that is no field of any group.
        ParameterError
            For a value outside its valid interval.
        """
        groups = {g: {} for g in _GROUPS}
        for key, value in overrides.items():
            group = _FIELD_GROUP.get(key)
            if group is None:
                raise TypeError(f"unknown scenario parameter {key!r}; known: {', '.join(_FIELD_GROUP)}")
            groups[group][key] = value
        changes = {g: dataclasses.replace(getattr(self, g), **kw) for g, kw in groups.items() if kw}
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """Flat mapping field -> value of all groups."""
        out: dict[str, float] = {}
        for g in _GROUPS:
            out.update(dataclasses.asdict(getattr(self, g)))
        return out


_FIELD_GROUP = {f.name: g for g, cls in _GROUPS.items() for f in dataclasses.fields(cls)}


def field_info() -> list[dict[str, Any]]:
    """The parameter table: one row per field with group, name, default, unit, description, valid range."""
    rows = []
    for g, cls in _GROUPS.items():
        for f in dataclasses.fields(cls):
            rows.append(
                {
                    "group": g,
                    "name": f.name,
                    "default": f.default,
                    "unit": f.metadata["unit"],
                    "doc": f.metadata["doc"],
                    "valid": f.metadata["valid"],
                }
            )
    return rows
