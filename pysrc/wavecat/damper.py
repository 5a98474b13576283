"""The actuator in the strut that can only take energy out: a controllable damper (semi-active in the strict sense).

An actuator in the suspension strut (`wavecat.plant.FORCE_AT` = ``strut``) pushes the cabin up and the pontoon
mass down with its force U. The power it gives the two masses is ``U (zs' - zu')``. An active actuator (a
hydraulic or electric ram with a power supply) gives any U within its force limit. A controllable damper (a
magnetorheological or valve-controlled damper, the semi-active suspension of road vehicles and of some
wave-adaptive craft) has no supply: its force opposes the strut's relative velocity, ``U = -c (zs' - zu')`` with a
damping coefficient ``c >= 0`` that the controller sets. Given a demand U (the LQR's), the damper realises the
clipped-optimal law (Dyke, Spencer, Sain and Carlson 1996)::

    U_applied = U   if U (zs' - zu') < 0      (the demand takes energy out: the damper can give it)
              = 0   otherwise                  (it would put energy in: the damper gives none)

with no bound on c (an ideal damper; the force limit of the controller, `wavecat.estimator.saturate`, still
applies). The passive damper bs of eq (2) stays in parallel. At zero relative velocity a damper gives no force.

Where it is decided. The vessel (the VesselPlant FMU, ``strut_actuator = dissipative``) applies the law at the
start of each of its steps with the strut's true relative velocity and holds the force over the step, as the
pneumatic valve of Figure 13 decides its position (`wavecat.actuator`): within a 1 ms step the velocity can
change sign, and the damper then does work of order h. The controller (LqrController ``dissipative``) applies
the same law to its command with the relative velocity it knows (its input, or its Kalman estimate), so that
its filter propagates with the force the damper gives.
"""

from __future__ import annotations

from .params import InvalidValue

__all__ = ["STRUT_ACTUATORS", "check_strut_actuator", "damper_force"]

STRUT_ACTUATORS = ("active", "dissipative")
"""What the actuator in the strut can do: any force (active) or only take energy out (a controllable damper)."""


def check_strut_actuator(kind: str) -> str:
    """`kind` if it is one of `STRUT_ACTUATORS`; `InvalidValue` naming it otherwise."""
    if kind not in STRUT_ACTUATORS:
        raise InvalidValue("strut_actuator", kind, f"one of {', '.join(STRUT_ACTUATORS)}")
    return kind


def damper_force(u: float, relative_velocity: float) -> float:
    """The force a controllable damper gives for the demand `u` [N] at the strut's relative velocity zs' - zu' [m/s]:
    `u` where it opposes the velocity (takes energy out), else 0 (nan stays nan)."""
    if u != u:
        return u
    return u if u * relative_velocity < 0.0 else 0.0
