"""The pontoon: force on the pontoon mass, and its compression.

Linear pontoon (section 2.2, Table 1): the inflatable pontoon replaced by a spring of equivalent
stiffness kp between the pontoon mass and the water surface, plus the semi-active force U that
the controller asks for and the actuator realises (ideal actuator: U_act = U_cmd)::

    F = -kp (zu - w) + U_act                      (the pontoon terms of eq 2, second line)
    compression = x_static - (zu - w),  x_static = static_load / kp

Coordinates zu and w are deviations from the static equilibrium, so the compression is the
static compression under the supported weight plus the dynamic part w - zu. A compression below
zero means the pontoon has left the water: the linear model does not represent that.

The gas-spring model of section 3 (eqs 5-13) and the pneumatic actuator of Figure 13 come later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import VesselParams

__all__ = ["STANDARD_GRAVITY", "MODES", "LinearPontoon"]

STANDARD_GRAVITY = 9.80665
"""g [m/s^2]."""

MODES = ("linear",)
"""Pontoon models available (the gas spring of section 3 is to come)."""


def _default_static_load() -> float:
    p = VesselParams()
    return (p.ms + p.mu) * STANDARD_GRAVITY


@dataclass(frozen=True)
class LinearPontoon:
    """Linear pontoon spring kp [N/m] carrying static_load [N] (default (ms + mu) g of Table 1)."""

    kp: float = VesselParams().kp
    static_load: float = _default_static_load()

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
