"""What each component of a loop is for: the loop as a value, so that no study names a component.

A study needs to know which component is the vessel, which pontoon and which wave stand at each of its
ends, which component controls them, and which columns of a record hold the paper's indicators at every
end. `roles_of` reads that from the system itself: the vessel is the component whose FMU is one of the
vessel FMUs (`PLANTS`: the quarter, half or whole vessel of section 2.1), the pontoon of an end is the
component that drives the vessel's ``F`` (``F_<end>``), the wave of an end is the one that drives that
pontoon's ``w``, the controller is the one that drives the pontoons' ``U_cmd`` (or, with its force in the
strut, the vessel's ``U_strut``), and a comfort meter is a
component whose ``acc`` the vessel drives. A user's own system, with any component names, has its roles
as long as it is wired as the shipped ones are (docs/architecture.md, "Adding a system").

The indicators of a loop with several ends are the root mean square over its ends of each end's
indicator (the cabin's acceleration above the strut, the strut's travel, the pontoon's displacement
zu - w, the force), as `wavecat.vessel_analysis.group_rms` has them; with one end they are that
end's, exactly.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from wavecat import indicators
from wavecat.analysis import RmsResult, after_transient
from wavecat.indicators import AirTime, Validity
from wavecat.params import InvalidValue
from wavecat.vessels import VesselModel

from ..cosim import System, SystemDescriptionError

__all__ = ["PLANTS", "ROLE_NAMES", "Roles", "roles_of", "end_signals", "loop_rms", "loop_contact", "free_stroke",
           "vessel_parameters", "pontoon_water"]  # fmt: skip

PLANTS = {"VesselPlant": "quarter", "HalfVesselPlant": "half", "WholeVesselPlant": "whole"}
"""The vessel FMUs by modelIdentifier, and the vessel of section 2.1 each is."""

ROLE_NAMES = ("wave", "pontoon", "vessel", "controller", "comfort", "sensors")
"""What a component of a loop is for; ``wave``, ``pontoon`` and ``sensors`` also as ``wave_<end>``, ``pontoon_<end>``,
``sensors_<end>``."""


class Roles(NamedTuple):
    """The components of a loop by what they do, and the record's columns of its indicators."""

    kind: str  #: "quarter", "half" or "whole"
    ends: tuple[str, ...]  #: the pontoon ends ("end" for the quarter vessel)
    vessel: str
    pontoons: dict[str, str]  #: end -> component
    waves: dict[str, str]  #: end -> component
    controller: str | None  #: None: passive
    comfort: str | None
    columns: dict[str, dict[str, str]]  #: end -> {"acc", "travel", "zu", "w"[, "stop"][, "U"]} -> record column
    comfort_input: str | None = None  #: the record column the comfort meter measures (its ``acc``)
    sensors: dict[str, str] | None = None  #: output feedback: end -> the component whose readings the controller takes
    force_at: str = "pontoon"  #: where the controller's force acts: the pontoons' U_cmd, or the vessel's U_strut

    def component(self, role: str) -> str | None:
        """The component of a shipped system's role name (``vessel``, ``controller``, ``comfort``, ``wave``,
        ``pontoon``, ``sensors``, ``wave_<end>``, ``pontoon_<end>``, ``sensors_<end>``), None if the loop has none."""
        if role in ("vessel", "controller", "comfort"):
            return getattr(self, role)
        kind, _, end = role.partition("_")
        table = {"wave": self.waves, "pontoon": self.pontoons, "sensors": self.sensors or {}}.get(kind)
        if table is None:
            return None
        return table.get(end or "end")

    def players(self, name: str) -> tuple[str, ...]:
        """The components a role name stands for: `component`'s, and ``wave`` and ``pontoon`` on a loop of several
        ends stand for every end's (a start value of ``pontoon`` is one of every pontoon); () if none plays it."""
        one = self.component(name)
        if one is not None:
            return (one,)
        table = {"wave": self.waves, "pontoon": self.pontoons, "sensors": self.sensors or {}}.get(name)
        return tuple(table.values()) if table is not None else ()

    @property
    def pontoon_roles(self) -> frozenset[str]:
        """The names that stand for a pontoon: its component's, ``pontoon`` and ``pontoon_<end>``."""
        return frozenset((*self.pontoons.values(), "pontoon", *(f"pontoon_{e}" for e in self.ends)))

    @property
    def seat(self) -> str:
        """The record column a crew's comfort is judged at: the comfort meter's input; without one, the half and
        whole vessel's ``acc_seat``, the quarter vessel's cabin acceleration."""
        if self.comfort_input is not None:
            return self.comfort_input
        return self.columns["end"]["acc"] if self.kind == "quarter" else f"{self.vessel}.acc_seat"

    def expand(
        self, values: dict[str, dict[str, Any]], components, where: str = "overrides"
    ) -> dict[str, dict[str, Any]]:
        """Start values keyed by components or role names (`players`), keyed by components.

        A role no component of this loop plays (the controller of a passive loop) is left out; a name that is
        neither a component of `components` nor a role raises `InvalidValue`, naming both.
        """
        out: dict[str, dict[str, Any]] = {}
        for name, vals in values.items():
            targets = (name,) if name in components else self.players(name)
            if not targets and not _is_role(name, self.ends):
                raise InvalidValue(where, name, f"a component ({', '.join(components)}) or a role "
                                   f"({', '.join(ROLE_NAMES)}, wave_<end>, pontoon_<end>)")  # fmt: skip
            for comp in targets:
                out.setdefault(comp, {}).update(vals)
        return out

    @property
    def record(self) -> list[str]:
        """Every column the indicators need."""
        return list(dict.fromkeys(c for cols in self.columns.values() for c in cols.values()))


def _is_role(name: str, ends: tuple[str, ...]) -> bool:
    kind, _, end = name.partition("_")
    return name in ROLE_NAMES or (kind in ("wave", "pontoon", "sensors") and end in ends)


def _identifier(system: System, component: str) -> str:
    md = system.components[component].model_description
    return md.coSimulation.modelIdentifier if md is not None and md.coSimulation is not None else ""


def roles_of(system: System) -> Roles:
    """The roles of `system`'s components (see the module docstring).

    Raises
    ------
    SystemDescriptionError
        No vessel FMU, more than one, or an end whose pontoon or wave is not connected.
    """
    plants = [c for c in system.components if _identifier(system, c) in PLANTS]
    if len(plants) != 1:
        raise SystemDescriptionError(system.file, "System", f"has {len(plants)} vessel components (FMUs "
                                     f"{', '.join(PLANTS)}), not one: {plants}")  # fmt: skip
    vessel = plants[0]
    kind = PLANTS[_identifier(system, vessel)]
    ends = ("end",) if kind == "quarter" else tuple(e.name for e in VesselModel(kind).ends)
    driver = {(c.end, c.input): (c.start, c.output) for c in system.connections}
    md = system.components[vessel].model_description
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}

    def suffix(name: str, end: str) -> str:
        return name if kind == "quarter" else f"{name}_{end}"

    pontoons, waves, columns, controllers, force_at = {}, {}, {}, set(), "pontoon"
    for end in ends:
        found = driver.get((vessel, suffix("F", end)))
        if found is None:
            raise SystemDescriptionError(system.file, "Connections", f"nothing drives {vessel}.{suffix('F', end)}")
        pontoon = pontoons[end] = found[0]
        found = driver.get((pontoon, "w"))
        if found is None:
            raise SystemDescriptionError(system.file, "Connections", f"nothing drives {pontoon}.w")
        waves[end] = found[0]
        cols = {"acc": f"{vessel}.{'zs_ddot' if kind == 'quarter' else f'acc_{end}'}",
                "travel": f"{vessel}.{suffix('travel', end)}", "zu": f"{vessel}.{suffix('zu', end)}",
                "w": f"{found[0]}.{found[1]}"}  # fmt: skip
        if suffix("stop_force", end) in outputs:  # a vessel FMU with a stroke (wavecat.stops)
            cols["stop"] = f"{vessel}.{suffix('stop_force', end)}"
        control = driver.get((pontoon, "U_cmd"))
        strut = driver.get((vessel, suffix("U_strut", end)))
        if strut is not None:  # an actuator in the strut (wavecat.plant.FORCE_AT)
            if control is not None:
                raise SystemDescriptionError(
                    system.file,
                    "Connections",
                    f"both {pontoon}.U_cmd and {vessel}.{suffix('U_strut', end)} are driven: one force, one place",
                )
            control, force_at = strut, "strut"
        if control is not None:
            controllers.add(control[0])
            cols["U"] = f"{control[0]}.{control[1]}"
        columns[end] = cols
    if len(controllers) > 1:
        raise SystemDescriptionError(system.file, "Connections", f"the control forces come from {sorted(controllers)}")
    meter = next((c for c in system.connections if c.start == vessel and c.input == "acc"), None)
    comfort, measured = (None, None) if meter is None else (meter.end, f"{vessel}.{meter.output}")
    controller = next(iter(controllers), None)
    sensors = {}
    for end in ends if controller is not None else ():  # output feedback: what drives the controller's acc(_<end>)
        sensed = driver.get((controller, suffix("acc", end)))
        if sensed is not None and sensed[0] != vessel:
            sensors[end] = sensed[0]
    return Roles(kind, ends, vessel, pontoons, waves, controller, comfort, columns, measured, sensors or None, force_at)


def end_signals(data: np.ndarray, roles: Roles) -> dict[str, dict[str, np.ndarray]]:
    """Per end, the signals of `wavecat.indicators` (``time``, ``zs_ddot``, ``travel``, ``zu``, ``w``, ``stop``, ``U``;
    the last two where the loop has them)."""
    out = {}
    for end, cols in roles.columns.items():
        s = {"time": data["time"], "zs_ddot": data[cols["acc"]], "travel": data[cols["travel"]],
             "zu": data[cols["zu"]], "w": data[cols["w"]]}  # fmt: skip
        for key in ("stop", "U"):
            if key in cols:
                s[key] = data[cols[key]]
        out[end] = s
    return out


def loop_rms(data: np.ndarray, roles: Roles, transient: float) -> RmsResult:
    """The paper's indicators and U of a record: each end's RMS after `transient`, and over the ends their root mean
    square (one end: its own, exactly)."""
    per = [indicators.rms(s, transient) for s in end_signals(data, roles).values()]
    if len(per) == 1:
        return per[0]
    return RmsResult(*(math.sqrt(sum(getattr(r, k) ** 2 for r in per) / len(per)) for k in RmsResult._fields))


def loop_contact(data: np.ndarray, roles: Roles, transient: float, threshold: float, weight: float,
                 msi: float = math.nan, unilateral: bool = False, *, stroke: float | None = None,
                 crest: float = math.nan) -> tuple[AirTime, Validity]:  # fmt: skip
    """The time in the air and the validity of a record after `transient`, over the loop's ends.

    One end: `wavecat.indicators.air_time` and `validity` of its zu - w, U and strut travel (against `stroke`,
    the struts' stroke when the loop has no end stops at it, `free_stroke`; `crest`, the comfort meter's).
    Several: the share of the time in the air is the mean over the ends and the take-offs their sum; the
    validity is that of the worst end (every ratio its largest over the ends), each problem naming its end,
    for a limit must hold at every end.
    """
    airs, valids = [], {}
    for end, s in end_signals(data, roles).items():
        keep = after_transient(s["time"], transient)
        gap = (s["zu"] - s["w"])[keep]
        airs.append(indicators.air_time(gap, threshold))
        valids[end] = indicators.validity(gap, threshold, s["U"][keep] if "U" in s else None, weight, msi, unilateral,
                                          s["stop"][keep] if "stop" in s else None, roles.force_at,
                                          travel=s["travel"][keep], stroke=stroke, crest=crest)  # fmt: skip
    if len(airs) == 1:
        return airs[0], valids["end"]
    air = AirTime(float(np.mean([a.fraction for a in airs])), sum(a.events for a in airs), airs[0].static_deflection)
    ratios = ("contact_ratio", "beyond_contact", "force_ratio", "peak_force_ratio", "on_stops", "past_stroke",
              "emergence")  # fmt: skip
    worst = next(iter(valids.values()))._replace(**{k: max(getattr(v, k) for v in valids.values()) for k in ratios})
    failed = [k for k in indicators.VALIDITY_LIMITS if any(k in v.failed for v in valids.values())]
    problems = []
    for key in failed:  # each limit once: as the end furthest past it says it
        end, v = max(((e, v) for e, v in valids.items() if key in v.failed), key=lambda ev: getattr(ev[1], key))
        problems.append(f"{v.problems[v.failed.index(key)]} (at {end.replace('_', ' ')}, the worst of {len(valids)} "
                        "ends)")  # fmt: skip
    return air, worst._replace(problems=tuple(problems), failed=tuple(failed))


def free_stroke(system: System, roles: Roles, values: dict[str, dict[str, Any]] | None = None) -> float | None:
    """The struts' stroke [m] when the loop's vessel has no end stops at it (eq 2's suspension: `validity` holds its
    travel to it), None when it has them (their contacts are modelled: `validity`'s ``on_stops``). From the start
    `values`, else the system's bindings, else the vessel FMU's starts; None for a vessel without a stroke."""
    given = {**vessel_parameters(system, roles), **(values or {}).get(roles.vessel, {})}
    if "stroke" not in given or str(given.get("end_stops", False)).lower() in ("true", "1"):
        return None
    return float(given["stroke"])


def vessel_parameters(system: System, roles: Roles) -> dict[str, Any]:
    """The vessel component's parameters: the FMU's start values, then the system's bindings."""
    comp = system.components[roles.vessel]
    md = comp.model_description
    values = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    return {**values, **comp.parameters}


def pontoon_water(system: System, roles: Roles, values: dict[str, dict[str, Any]] | None = None) -> str:
    """The water the loop's pontoons stand on (their ``mode``: the start `values`, else the system's binding,
    else the FMU's start); ``floating`` if any end's pontoon floats (its contact is one-sided)."""
    modes = set()
    for comp in roles.pontoons.values():
        c = system.components[comp]
        mode = (values or {}).get(comp, {}).get("mode", c.parameters.get("mode"))
        if mode is None:
            mode = next((v.start for v in c.model_description.modelVariables if v.name == "mode"), "linear")
        modes.add(str(mode))
    return "floating" if "floating" in modes else next(iter(sorted(modes)), "linear")
