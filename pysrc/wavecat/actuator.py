"""Figure 13: the pneumatic semi-active actuator, the pontoon's pressure changed through a valve.

The paper's controller demands a force U and assumes it is realised at once (``ideal``). Figure 13
realises it with a small compressor and storage tank (supply pressure p_s), a check valve, an
electromagnetic two-position three-way valve and the pontoon. The valve has no closed position:
it connects the pontoon either to the tank (fill) or to the ambient air (vent). ``pneumatic``
models that:

Gas (assumption 4 of section 3, isothermal, T constant). The pontoon holds a gas mass m in the
volume V(x) of eqs (5)-(9)::

    p + pa = m R T / V(x)               (gauge p; R = 287.058 J/(kg K) for air)
    U_act = S0 (m - m0) R T / V(x)      the extra force of the extra gas, S0 = a L as in eq (12)

with m0 the gas of the passive pontoon, (p0 + pa) V0 / (R T), so that U_act = 0 without control.

Valve flow, ISO 6358 (sonic conductance C [m^3/(s Pa)], critical pressure ratio b)::

    q = C rho0 p_up sqrt(T0 / T)                              if p_down / p_up <= b (choked)
    q = C rho0 p_up sqrt(T0 / T) sqrt(1 - ((r - b)/(1 - b))^2)   otherwise, r = p_down / p_up

with rho0 = 1.185 kg/m^3 and T0 = 293.15 K (ISO 8778). Fill: from the tank at p_s + pa into the
pontoon, through the check valve (no flow when the pontoon pressure is at or above p_s). Vent:
from the pontoon to pa. So the pressure stays within [0, p_s] gauge.

Valve logic. The pressure that would realise the demand at the present compression is
p_ref = p_nom(x) + U_cmd / S0, with p_nom(x) the passive pontoon's pressure. A relay with
hysteresis (deadband d, Pa) sets the valve: fill if p_ref - p > d, vent if p_ref - p < -d, else
keep the last position. The valve position is decided at the start of each step and held; m is
integrated over the step (RK4, x held: the inputs of a co-simulation step) and kept within the
masses at the tank and the ambient pressure. The valve rests in the vent position.

In the linear pontoon mode the volume is V0 (the linear spring has no volume model).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from .params import NONNEGATIVE, Interval, Validated, param

__all__ = ["ACTUATORS", "R_AIR", "RHO0", "T0", "ValveParams", "iso6358_flow", "PneumaticActuator"]

ACTUATORS = ("ideal", "pneumatic")
R_AIR = 287.058
"""Specific gas constant of dry air [J/(kg K)]."""
RHO0 = 1.185
"""ISO 8778 reference density [kg/m^3]."""
T0 = 293.15
"""ISO 8778 reference temperature [K]."""


@dataclass(frozen=True)
class ValveParams(Validated):
    """The valve, supply and gas of the pneumatic actuator (Figure 13)."""

    conductance: float = param(1e-7, "m3/(s.Pa)", "ISO 6358 sonic conductance C of the valve (1e-8 = 1 dm3/(s bar))")
    critical_ratio: float = param(0.3, "1", "ISO 6358 critical pressure ratio b", Interval(0.0, 1.0))
    p_supply: float = param(3e5, "Pa", "supply (storage tank) gauge pressure")
    deadband: float = param(0.0, "Pa", "relay hysteresis of the valve on the pressure error", NONNEGATIVE)
    temperature: float = param(293.15, "K", "gas temperature (isothermal)")


def iso6358_flow(p_up: float, p_down: float, C: float, b: float, T: float) -> float:
    """Mass flow [kg/s] through a valve from absolute p_up to absolute p_down (0 if p_down >= p_up)."""
    if p_down >= p_up or p_up <= 0.0:
        return 0.0
    q_max = C * RHO0 * p_up * math.sqrt(T0 / T)
    r = p_down / p_up
    if r <= b:
        return q_max
    z = (r - b) / (1.0 - b)
    return q_max * math.sqrt(max(0.0, 1.0 - z * z))


class PneumaticActuator:
    """The gas mass in the pontoon and the valve that changes it.

    Parameters
    ----------
    valve : ValveParams
    volume : callable
        V(x) [m^3] of the pontoon at compression x (held within a step).
    S0 : float
        Saddle chord plane a L of eq (12) [m^2].
    p0, pa : float
        Initial gauge pressure at x = 0 and ambient pressure [Pa].
    V0 : float
        Volume at x = 0 [m^3].
    """

    def __init__(self, valve: ValveParams, volume: Callable[[float], float], S0: float, p0: float, pa: float,
                 V0: float):  # fmt: skip
        self.valve, self.volume, self.S0, self.p0, self.pa = valve, volume, float(S0), float(p0), float(pa)
        self.RT = R_AIR * valve.temperature
        self.m0 = (self.p0 + self.pa) * V0 / self.RT
        self.m = self.m0
        self.position = -1  # vent (the valve's rest position)
        self._vx, self._V = math.nan, math.nan  # the last volume asked for (one geometry solve per x)

    def _volume(self, x: float) -> float:
        if x != self._vx:
            self._vx, self._V = x, self.volume(x)
        return self._V

    def pressure(self, x: float) -> float:
        """Gauge pressure [Pa] of the present gas at compression x."""
        return self.m * self.RT / self._volume(x) - self.pa

    def force(self, x: float) -> float:
        """U_act = S0 (m - m0) R T / V(x) [N]."""
        return self.S0 * (self.m - self.m0) * self.RT / self._volume(x)

    def gas_ratio(self) -> float:
        """m / m0: the stiffness of the gas spring scales with it."""
        return self.m / self.m0

    def _rate(self, m: float, V: float) -> float:
        v = self.valve
        p_abs = m * self.RT / V
        if self.position > 0:
            return iso6358_flow(v.p_supply + self.pa, p_abs, v.conductance, v.critical_ratio, v.temperature)
        return -iso6358_flow(p_abs, self.pa, v.conductance, v.critical_ratio, v.temperature)

    def step(self, x: float, u_cmd: float, h: float) -> None:
        """Set the valve for the demand u_cmd [N] at compression x, and integrate m over h [s]."""
        V = self._volume(x)
        p = self.m * self.RT / V - self.pa
        p_nom = self.m0 * self.RT / V - self.pa
        error = p_nom + u_cmd / self.S0 - p
        if error > self.valve.deadband:
            self.position = 1
        elif error < -self.valve.deadband:
            self.position = -1
        m = self.m
        k1 = self._rate(m, V)
        k2 = self._rate(m + 0.5 * h * k1, V)
        k3 = self._rate(m + 0.5 * h * k2, V)
        k4 = self._rate(m + h * k3, V)
        m_new = m + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        # the flow stops at the tank pressure (filling) or at ambient (venting); RK4 may overshoot
        # by rounding where the subsonic flow law has its infinite slope
        if self.position > 0:
            m_new = min(m_new, max(m, (self.valve.p_supply + self.pa) * V / self.RT))
        else:
            m_new = max(m_new, min(m, self.pa * V / self.RT))
        self.m = m_new

    def get_state(self) -> dict:
        return {"m": self.m, "position": self.position}

    def set_state(self, state: dict) -> None:
        self.m, self.position = float(state["m"]), int(state["position"])
