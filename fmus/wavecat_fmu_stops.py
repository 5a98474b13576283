"""The struts' stroke and end stops as FMU parameters: shared by VesselPlant and the half and whole vessel's FMUs."""

from __future__ import annotations

import dataclasses

from wavecat.stops import EndStops

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import Var, field_param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import Var, field_param

_STOPS = {f.name: f for f in dataclasses.fields(EndStops)}


def stop_rows() -> tuple[Var, ...]:
    """The struts' stroke and end stops (`wavecat.stops.EndStops`), off by default (eq 2 has none)."""
    return (
        Var("end_stops", "parameter", "Boolean", start=False,
            description="true: every strut has a stroke of +-stroke from its static position with an end stop at "
            "either end (wavecat.stops); false: no stops (eq 2)"),
        field_param(_STOPS["stroke"]),
        field_param(_STOPS["stiffness"], name="stop_stiffness"),
        field_param(_STOPS["damping"], name="stop_damping"),
    )  # fmt: skip


def end_stops(slave) -> EndStops | None:
    """The slave's `EndStops` from its parameters, None when `end_stops` is false."""
    if not slave.end_stops:
        return None
    return EndStops(stroke=float(slave.stroke), stiffness=float(slave.stop_stiffness),
                    damping=float(slave.stop_damping))  # fmt: skip
