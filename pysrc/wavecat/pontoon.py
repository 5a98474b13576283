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

With its actuator (`ActuatedPontoon`, what the PontoonGasSpring FMU wraps): the ideal actuator
gives U_act = U_cmd (the paper); the pneumatic one (`wavecat.actuator`, Figure 13) changes the
pontoon's gas, U_act = S0 (m - m0) R T / V(x), and the gas spring's stiffness scales with the gas,
k = k(x) m / m0. The internal gauge pressure is eq (11) plus U_act / S0 (ideal; p0 + U_act / S0
in linear mode), or m R T / V - pa (pneumatic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .actuator import ACTUATORS, PneumaticActuator, ValveParams
from .gasspring import GasSpring
from .params import G, VesselParams

__all__ = ["STANDARD_GRAVITY", "MODES", "default_static_load", "LinearPontoon", "GasPontoon", "ActuatedPontoon"]

STANDARD_GRAVITY = G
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


class ActuatedPontoon:
    """A pontoon (linear or gas) with its semi-active actuator (ideal or pneumatic).

    Parameters
    ----------
    mode : {"linear", "gas"}
    kp : float
        Linear mode: the equivalent stiffness [N/m].
    spring : GasSpring, optional
        Gas mode: the spring; in both modes its S0, V0 and p0 serve the pressure and the actuator.
    static_load : float
        Weight carried [N].
    actuator : {"ideal", "pneumatic"}
    valve : ValveParams, optional
        The pneumatic actuator's valve (default ValveParams()).

    Raises
    ------
    ValueError
        For an unknown mode or actuator (naming the value and the choices), or a pontoon that
        cannot carry the load.
    """

    def __init__(
        self,
        mode: str = "linear",
        kp: float | None = None,
        spring: GasSpring | None = None,
        static_load: float | None = None,
        actuator: str = "ideal",
        valve: ValveParams | None = None,
    ):
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r} is invalid: must be one of {', '.join(MODES)}")
        if actuator not in ACTUATORS:
            raise ValueError(f"actuator = {actuator!r} is invalid: must be one of {', '.join(ACTUATORS)}")
        load = default_static_load() if static_load is None else static_load
        self.spring = spring if spring is not None else GasSpring()
        self.mode = mode
        if mode == "linear":
            self.model: LinearPontoon | GasPontoon = LinearPontoon(
                kp=VesselParams().kp if kp is None else kp, static_load=load
            )  # fmt: skip
        else:
            self.model = GasPontoon(self.spring, load)
        self.actuator = None
        if actuator == "pneumatic":
            sp = self.spring
            if mode == "gas":
                volume = sp.volume
            else:
                V0 = sp.V0
                volume = lambda x: V0  # noqa: E731 - the linear spring has no volume model
            self.actuator = PneumaticActuator(valve or ValveParams(), volume, sp.S0, sp.params.p0, sp.params.pa, sp.V0)

    def _x(self, zu: float, w: float) -> float:
        """The compression the actuator's volume sees: within the gas spring's range (0 in linear mode)."""
        if self.mode != "gas":
            return 0.0
        return min(max(self.model.compression(zu, w), 0.0), self.spring.x_max)

    def step(self, zu: float, w: float, u_cmd: float, h: float) -> None:
        """Advance the actuator over a step of h [s], the inputs held."""
        if self.actuator is not None:
            self.actuator.step(self._x(zu, w), u_cmd, h)

    def u_act(self, zu: float, w: float, u_cmd: float) -> float:
        """The semi-active force realised [N]."""
        return u_cmd if self.actuator is None else self.actuator.force(self._x(zu, w))

    def force(self, zu: float, w: float, u_cmd: float) -> float:
        """The force on the pontoon mass [N]."""
        return self.model.force(zu, w, self.u_act(zu, w, u_cmd))

    def stiffness(self, zu: float, w: float) -> float:
        """Tangent stiffness -dF/dzu [N/m], with the pneumatic actuator's gas in the gas mode."""
        k = self.model.stiffness(zu, w)
        if self.actuator is not None and self.mode == "gas":
            k *= self.actuator.gas_ratio()  # the gas spring's stiffness is proportional to its gas
        return k

    def compression(self, zu: float, w: float) -> float:
        """The pontoon's compression [m]; below 0 it has left the water."""
        return self.model.compression(zu, w)

    def pressure(self, zu: float, w: float, u_cmd: float) -> float:
        """Internal gauge pressure [Pa] (see the module docstring)."""
        if self.actuator is not None:
            return self.actuator.pressure(self._x(zu, w))
        p0, S0 = self.spring.params.p0, self.spring.S0
        if self.mode == "linear":
            return p0 + u_cmd / S0
        x = self.compression(zu, w)
        return (self.spring.pressure(x) if x > 0.0 else p0) + u_cmd / S0

    @property
    def valve_position(self) -> float:
        """1 filling from the tank, -1 venting; 0 for the ideal actuator."""
        return 0.0 if self.actuator is None else float(self.actuator.position)

    def get_state(self) -> Any:
        """The actuator's state (None for the ideal one): JSON-safe."""
        return None if self.actuator is None else self.actuator.get_state()

    def set_state(self, state: Any) -> None:
        if self.actuator is not None and state is not None:
            self.actuator.set_state(state)
