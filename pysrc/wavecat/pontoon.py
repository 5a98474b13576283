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

Floating pontoon (``mode = "floating"``, beyond the paper; `wavecat.hydro`): the pontoon is a
circular cylinder floating at the draft d0 where its buoyancy carries static_load, at immersion
d = d0 + w - zu. The water's force on it only pushes::

    F_water = max(0, rho g L A(d) + m_a(d) w'' + F_entry - s(d) mu_r + U_act)   (d > 0; 0 out of the water)
    F = F_water - static_load

with the radiation memory mu_r (Cummins, the fitted state space of `wavecat.hydro_coefficients`,
driven by the relative velocity zu' - w'), the water-entry force ``F_entry = dm_a/dd d'^2`` while
the immersion grows (d' > 0) and the added mass m_a(d) = min(rho pi k R d L / 2, A_inf) is still
growing (Wagner, k = 4), and s(d) = m_a(d) / A_inf the wetted share. The added mass m_a(d) itself
is an output for the vessel, which integrates the pontoon mass as mu + m_a (implicitly: the model
pontoon's A_inf is twice mu). ``m_a(d) w''`` is the diffraction force of the relative-motion strip
theory (Gerritsma and Beukelman 1967; Salvesen, Tuck and Faltinsen 1970: the section's hydrodynamic
force is -m_a (zu'' - w'') - B (zu' - w') + buoyancy, so the added mass acts on the *relative*
acceleration as the radiation damping acts on the relative velocity): -m_a zu'' is the vessel's
mass, m_a w'' the force the accelerating water exerts. w'' is the surface's vertical acceleration at
the pontoon (`wavecat.waves.WaveRecord.acceleration`); the Smith correction exp(-k T) of the
orbital motion at the section's depth is left out (above 0.93 for the seas of docs/seas.md), and
eq (3)'s record has no w'' (its rate is white noise), so the term acts in spectral seas.
``diffraction = False`` leaves it out (the suite's water before it had the term). With
``radiation = "none"``: buoyancy only (no added mass, no memory, no entry force, no diffraction).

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

import numpy as np

from .actuator import ACTUATORS, PneumaticActuator, ValveParams
from .gasspring import GasSpring
from .params import G, VesselParams

__all__ = [
    "MODES",
    "RADIATION",
    "STANDARD_GRAVITY",
    "ActuatedPontoon",
    "GasPontoon",
    "LinearPontoon",
    "WaterPontoon",
    "default_static_load",
]

STANDARD_GRAVITY = G
"""g [m/s^2]."""

MODES = ("linear", "gas", "floating")
"""Pontoon models: equivalent linear spring kp, the gas spring of section 3, or floating on the water."""
RADIATION = ("bem", "none")
"""The floating pontoon's radiation: the boundary-element solver's fit (wavecat.hydro_coefficients), or none."""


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


class WaterPontoon:
    """The pontoon floating on the water (see the module docstring): the water only pushes.

    Parameters
    ----------
    section : wavecat.hydro.Section
        The pontoon's radius, length and the water.
    static_load : float
        Weight carried [N]; the draft d0 carries it.
    radiation : {"bem", "none"}
        "bem": the fitted radiation of the boundary-element solver's table made for this R, L, water and
        load (`wavecat.hydro.pontoon_radiation`).
    diffraction : bool
        The diffraction force m_a(d) w'' of the accelerating water (see the module docstring).

    Raises
    ------
    ValueError
        A load the pontoon cannot carry, or a radiation table made for another pontoon.
    """

    def __init__(self, section, static_load: float = default_static_load(), radiation: str = "bem",
                 diffraction: bool = True):  # fmt: skip
        from .hydro import ENTRY_THEORIES, pontoon_radiation

        if radiation not in RADIATION:
            raise ValueError(f"radiation = {radiation!r} is invalid: must be one of {', '.join(RADIATION)}")
        self.section, self.static_load, self.diffraction = section, float(static_load), bool(diffraction)
        self.d0 = section.draft(self.static_load)
        self.radiation = pontoon_radiation(section, self.static_load) if radiation == "bem" else None
        self.A_inf = self.radiation.A_inf if self.radiation is not None else 0.0
        self.dm = section.rho * math.pi * ENTRY_THEORIES["wagner"] * section.R * section.L / 2.0  # dm_a/dd
        self.x = np.zeros(self.radiation.order if self.radiation is not None else 0)
        self._zoh: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def static_compression(self) -> float:
        """The draft d0 [m]."""
        return self.d0

    def compression(self, zu: float, w: float) -> float:
        """The immersion d = d0 + w - zu [m]; at or below 0 the pontoon is out of the water."""
        return self.d0 - (zu - w)

    def added_mass(self, zu: float, w: float) -> float:
        """m_a(d) = min(dm d, A_inf) [kg] (0 out of the water or without radiation)."""
        d = self.compression(zu, w)
        return min(self.dm * d, self.A_inf) if d > 0.0 else 0.0

    def _share(self, d: float) -> float:
        return min(self.dm * d / self.A_inf, 1.0) if d > 0.0 and self.A_inf > 0.0 else 0.0

    def _free_force(self, zu: float, w: float, zu_dot: float, w_dot: float, u_act: float, w_ddot: float) -> float:
        """What the water and the actuator would push with, before the water's limit of pushing only."""
        d = self.compression(zu, w)
        if d <= 0.0:
            return 0.0
        f = float(self.section.buoyancy(d)) + u_act
        if self.radiation is not None:
            rate = w_dot - zu_dot  # d'
            m_a = min(self.dm * d, self.A_inf)
            if rate > 0.0 and m_a < self.A_inf:
                f += self.dm * rate * rate  # the water entry: d/dt(m_a) d'
            if self.diffraction:
                f += m_a * w_ddot  # the accelerating water: the relative acceleration's share of m_a
            f -= self._share(d) * self.radiation.memory_force(self.x)
        return f

    def water_force(self, zu: float, w: float, zu_dot: float = 0.0, w_dot: float = 0.0, u_act: float = 0.0,
                    w_ddot: float = 0.0) -> float:  # fmt: skip
        """The force through the pontoon's skin [N]: >= 0, and 0 out of the water."""
        return max(0.0, self._free_force(zu, w, zu_dot, w_dot, u_act, w_ddot))

    def force(self, zu: float, w: float, u_act: float = 0.0, zu_dot: float = 0.0, w_dot: float = 0.0,
              w_ddot: float = 0.0) -> float:  # fmt: skip
        """F_water - static_load [N], the force on the pontoon mass (deviation coordinates)."""
        return self.water_force(zu, w, zu_dot, w_dot, u_act, w_ddot) - self.static_load

    def stiffness(self, zu: float, w: float) -> float:
        """Tangent stiffness -dF/dzu [N/m]: the waterline's rho g L 2c(d) (0 out of the water)."""
        return float(self.section.stiffness(self.compression(zu, w)))

    def step(self, zu: float, w: float, zu_dot: float, w_dot: float, h: float) -> None:
        """Advance the radiation memory over h [s], the relative velocity (times the wetted share) held."""
        if self.radiation is None:
            return
        mats = self._zoh.get(h)
        if mats is None:
            from .plant import zoh_discretize

            if len(self._zoh) > 64:
                self._zoh.clear()
            mats = self._zoh[h] = zoh_discretize(self.radiation.a, self.radiation.b, h)
        phi, gam = mats
        self.x = phi @ self.x + gam * (self._share(self.compression(zu, w)) * (zu_dot - w_dot))

    def get_state(self) -> list[float]:
        return [float(v) for v in self.x]

    def set_state(self, state) -> None:
        if state is not None:
            self.x = np.array(state, dtype=float).reshape(self.x.shape)


class ActuatedPontoon:
    """A pontoon (linear or gas) with its semi-active actuator (ideal or pneumatic).

    Parameters
    ----------
    mode : {"linear", "gas", "floating"}
    kp : float
        Linear mode: the equivalent stiffness [N/m].
    spring : GasSpring, optional
        Gas mode: the spring; in every mode its S0, V0 and p0 serve the pressure and the actuator, and
        its R and L are the floating pontoon's.
    static_load : float
        Weight carried [N].
    actuator : {"ideal", "pneumatic"}
    valve : ValveParams, optional
        The pneumatic actuator's valve (default ValveParams()).
    rho : float
        Floating mode: the water's density [kg/m^3].
    radiation : {"bem", "none"}
        Floating mode: `WaterPontoon`'s.
    diffraction : bool
        Floating mode: `WaterPontoon`'s (the force m_a w'' of the accelerating water).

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
        rho: float | None = None,
        radiation: str = "bem",
        diffraction: bool = True,
    ):
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r} is invalid: must be one of {', '.join(MODES)}")
        if actuator not in ACTUATORS:
            raise ValueError(f"actuator = {actuator!r} is invalid: must be one of {', '.join(ACTUATORS)}")
        load = default_static_load() if static_load is None else static_load
        self.spring = spring if spring is not None else GasSpring()
        self.mode = mode
        if mode == "linear":
            self.model: LinearPontoon | GasPontoon | WaterPontoon = LinearPontoon(
                kp=VesselParams().kp if kp is None else kp, static_load=load
            )  # fmt: skip
        elif mode == "gas":
            self.model = GasPontoon(self.spring, load)
        else:
            from .hydro import RHO_SEA, Section

            section = Section(self.spring.params.R, self.spring.params.L, RHO_SEA if rho is None else rho)
            self.model = WaterPontoon(section, load, radiation, diffraction)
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

    def step(self, zu: float, w: float, u_cmd: float, h: float, zu_dot: float = 0.0, w_dot: float = 0.0) -> None:
        """Advance the actuator (and the floating pontoon's radiation) over a step of h [s], the inputs held."""
        if self.actuator is not None:
            self.actuator.step(self._x(zu, w), u_cmd, h)
        if isinstance(self.model, WaterPontoon):
            self.model.step(zu, w, zu_dot, w_dot, h)

    def u_act(self, zu: float, w: float, u_cmd: float) -> float:
        """The semi-active force realised [N]."""
        return u_cmd if self.actuator is None else self.actuator.force(self._x(zu, w))

    def force(self, zu: float, w: float, u_cmd: float, zu_dot: float = 0.0, w_dot: float = 0.0,
              w_ddot: float = 0.0) -> float:  # fmt: skip
        """The force on the pontoon mass [N] (the velocities and w'' serve the floating pontoon only)."""
        if isinstance(self.model, WaterPontoon):
            return self.model.force(zu, w, self.u_act(zu, w, u_cmd), zu_dot, w_dot, w_ddot)
        return self.model.force(zu, w, self.u_act(zu, w, u_cmd))

    def added_mass(self, zu: float, w: float) -> float:
        """The water's added mass on the pontoon mass [kg]: the floating pontoon's m_a(d); 0 otherwise."""
        return self.model.added_mass(zu, w) if isinstance(self.model, WaterPontoon) else 0.0

    def in_contact(self, zu: float, w: float, u_cmd: float, zu_dot: float = 0.0, w_dot: float = 0.0,
                   w_ddot: float = 0.0) -> bool:  # fmt: skip
        """Whether the pontoon pushes on the water (its compression or immersion > 0, and for the floating
        pontoon a force > 0): False is a flight."""
        if isinstance(self.model, WaterPontoon):
            return self.model.water_force(zu, w, zu_dot, w_dot, self.u_act(zu, w, u_cmd), w_ddot) > 0.0
        return self.model.compression(zu, w) > 0.0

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
        if self.mode != "gas":  # the linear and the floating pontoon have no volume model
            return p0 + u_cmd / S0
        x = self.compression(zu, w)
        return (self.spring.pressure(x) if x > 0.0 else p0) + u_cmd / S0

    @property
    def valve_position(self) -> float:
        """1 filling from the tank, -1 venting; 0 for the ideal actuator."""
        return 0.0 if self.actuator is None else float(self.actuator.position)

    def get_state(self) -> Any:
        """The actuator's state (None for the ideal one), and the floating pontoon's radiation memory: JSON-safe."""
        actuator = None if self.actuator is None else self.actuator.get_state()
        if isinstance(self.model, WaterPontoon):
            return {"actuator": actuator, "radiation": self.model.get_state()}
        return actuator

    def set_state(self, state: Any) -> None:
        if isinstance(self.model, WaterPontoon) and isinstance(state, dict):
            self.model.set_state(state.get("radiation"))
            state = state.get("actuator")
        if self.actuator is not None and state is not None:
            self.actuator.set_state(state)
