"""The pontoon: force on the pontoon mass, and its compression.

Linear pontoon (section 2.2, Table 1): the inflatable pontoon replaced by a spring of equivalent
stiffness kp between the pontoon mass and the water surface, plus the semi-active force U that
the controller asks for and the actuator realises (ideal actuator: U_act = U_cmd)::

    F = -kp (zu - w) + U_act                      (the pontoon terms of eq 2, second line)
    compression = x_static - (zu - w),  x_static = static_load / kp

Coordinates zu and w are deviations from the static equilibrium, so the compression is the
static compression under the supported weight plus the dynamic part w - zu. A compression below
zero means the pontoon has left the water: the linear model does not represent that.

Gas-spring pontoon (section 3, `wavecat.gasspring`): the static force F_gas(x) of eqs (5)-(13)
instead of kp, around the static equilibrium x_eq where F_gas(x_eq) = static_load::

    x = x_eq - (zu - w)
    F = F_gas(x) - static_load + U_act          (x > 0; out of the water, x <= 0: F = -static_load + U_act)

Linearised at x_eq this is the linear pontoon with kp = k(x_eq). Its tangent stiffness k(x) is the
stiffness output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .gasspring import GasSpring
from .params import VesselParams

__all__ = ["STANDARD_GRAVITY", "MODES", "default_static_load", "LinearPontoon", "GasPontoon"]

STANDARD_GRAVITY = 9.80665
"""g [m/s^2]."""

MODES = ("linear", "gas")
"""Pontoon models: equivalent linear spring kp, or the gas spring of section 3."""


def default_static_load() -> float:
    """The weight the pontoon carries in the quarter vessel: (ms + mu) g of Table 1 [N]."""
    p = VesselParams()
    return (p.ms + p.mu) * STANDARD_GRAVITY


@dataclass(frozen=True)
class LinearPontoon:
    """Linear pontoon spring kp [N/m] carrying static_load [N] (default (ms + mu) g of Table 1)."""

    kp: float = VesselParams().kp
    static_load: float = default_static_load()

    def __post_init__(self) -> None:
        for name in ("kp", "static_load"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                unit = "N/m" if name == "kp" else "N"
                raise ValueError(f"{name} = {value!r} {unit} is invalid: must be a finite number in (0, inf)")

    @property
    def static_compression(self) -> float:
        """x_static = static_load / kp [m]."""
        return self.static_load / self.kp

    def force(self, zu: float, w: float, u_act: float = 0.0) -> float:
        """F = -kp (zu - w) + U_act [N], the force on the pontoon mass."""
        return -self.kp * (zu - w) + u_act

    def compression(self, zu: float, w: float) -> float:
        """x_static - (zu - w) [m]."""
        return self.static_compression - (zu - w)

    def stiffness(self, zu: float, w: float) -> float:
        """Tangent stiffness -dF/dzu [N/m] (here kp); the vessel uses it to couple F implicitly."""
        return self.kp


class GasPontoon:
    """The gas-spring pontoon around its static equilibrium under static_load [N].

    Parameters
    ----------
    spring : GasSpring
    static_load : float
        Weight carried (default (ms + mu) g of Table 1).

    Raises
    ------
    ValueError
        If the spring cannot carry the load within its geometric limit.
    """

    def __init__(self, spring: GasSpring | None = None, static_load: float = default_static_load()):
        if not (isinstance(static_load, int | float) and math.isfinite(static_load) and static_load > 0):
            raise ValueError(f"static_load = {static_load!r} N is invalid: must be a finite number in (0, inf)")
        self.spring = spring if spring is not None else GasSpring()
        self.static_load = float(static_load)
        self.equilibrium = self.spring.equilibrium(self.static_load)
        self._key: tuple[float, float] | None = None
        self._value = (0.0, 0.0)

    @property
    def static_compression(self) -> float:
        """x_eq, where F_gas = static_load [m]."""
        return self.equilibrium.x

    def compression(self, zu: float, w: float) -> float:
        """x_eq - (zu - w) [m]."""
        return self.equilibrium.x - (zu - w)

    def _force_stiffness(self, zu: float, w: float) -> tuple[float, float]:
        key = (zu, w)
        if key != self._key:  # F and k share one geometry solve
            x = self.compression(zu, w)
            self._value = self.spring.force_and_stiffness(x) if x > 0.0 else (0.0, 0.0)
            self._key = key
        return self._value

    def force(self, zu: float, w: float, u_act: float = 0.0) -> float:
        """F_gas(x) - static_load + U_act [N], the force on the pontoon mass."""
        return self._force_stiffness(zu, w)[0] - self.static_load + u_act

    def stiffness(self, zu: float, w: float) -> float:
        """Tangent stiffness -dF/dzu = k(x) [N/m] (0 out of the water)."""
        return self._force_stiffness(zu, w)[1]
