"""The half and whole vessel's FMUs, one table per kind: the vessel body (wavecat.vessels) and what its MIMO
controller (wavecat_fmu_vessel_lqr) shares with it.

Shared by the slave scripts of HalfVesselPlant, WholeVesselPlant, HalfVesselLqr and WholeVesselLqr,
each a few lines naming its kind; bundled into their FMUs beside wavecat_fmu_support. The
cut is the quarter loop's (docs/fmus.md): the vessel FMU holds the cabin, the struts and the pontoon
masses (the linear mechanics, stepped exactly), and one PontoonGasSpring and one WaveSource
instance per pontoon end give its forces, as VesselPlant's one pontoon does.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from wavecat.damper import STRUT_ACTUATORS, damper_force
from wavecat.params import Interval, VesselParams
from wavecat.vessel_body import VesselBodyIntegrator
from wavecat.vessels import LAYOUT_FIELDS, MODEL_LENGTH, Layout, Point, VesselModel, craft_points

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_stops import end_stops, stop_rows
    from .wavecat_fmu_support import TableSlave, Var, field_param, param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_stops import end_stops, stop_rows
    from wavecat_fmu_support import TableSlave, Var, field_param, param

_LAYOUT = {f.name: f for f in dataclasses.fields(Layout)}
_POINTS = {p.name: p for p in craft_points(MODEL_LENGTH)}
_DESCRIBE = {
    "heave": "cabin heave at its centre of mass (up)",
    "pitch": "cabin pitch (bow up)",
    "roll": "cabin roll (port side up)",
}


def slave_model(slave, kind: str, table: tuple[str, ...], points: bool) -> VesselModel:
    """The slave's model from its parameters (Table 1's `table` fields, the layout, the named points if `points`)."""
    vessel = VesselParams(**{n: float(getattr(slave, n)) for n in table})
    layout = Layout(**{n: float(getattr(slave, n)) for n in LAYOUT_FIELDS[kind]})
    if not points:
        return VesselModel(kind, vessel, layout)
    seat = Point("seat", float(slave.seat_x), float(getattr(slave, "seat_y", 0.0)))
    return VesselModel(kind, vessel, layout, (Point("bow", float(slave.bow_x)), seat))


def template_model(kind: str) -> VesselModel:
    return VesselModel(kind, points=tuple(_POINTS.values()))


def layout_rows(kind: str) -> tuple[Var, ...]:
    return tuple(field_param(_LAYOUT[n]) for n in LAYOUT_FIELDS[kind])


def _point_rows(kind: str) -> tuple[Var, ...]:
    bow, seat = _POINTS["bow"], _POINTS["seat"]
    rows = [
        Var("bow_x", "parameter", unit="m", start=bow.x, valid=Interval(),
            description="the bow's x forward of the centre of mass (acc_bow; default: half the 2.4 m pontoon)"),
        Var("seat_x", "parameter", unit="m", start=seat.x, valid=Interval(),
            description="the crew seat's x forward of the centre of mass (acc_seat; default: a sixth of the pontoon)"),
    ]  # fmt: skip
    if kind == "whole":
        rows.append(Var("seat_y", "parameter", unit="m", start=seat.y, valid=Interval(),
                        description="the crew seat's y to port of the centreline (acc_seat)"))  # fmt: skip
    return tuple(rows)


def describe_output(name: str, model: VesselModel) -> str:
    ends = [e.name for e in model.ends]
    for prefix, text in (("acc_", "vertical acceleration of the cabin at "), ("travel_", "strut travel (cabin minus "
                         "pontoon mass) at "), ("zu_dot_", "pontoon mass velocity at "), ("zu_", "pontoon mass "
                         "displacement at "), ("stop_force_", "force of the end stop on the cabin (0 off the stops) "
                         "at "), ("strut_force_", "the strut actuator's force over the last step (U_strut as the "
                         "actuator gave it: a damper's 0 where it would have put energy in) at ")):  # fmt: skip
        if name.startswith(prefix):
            where = name.removeprefix(prefix)
            return text + (f"the {where.replace('_', ' ')} end" if where in ends else f"the {where}")
    dof = name.split("_")[0]
    if name.endswith("_dot"):
        return f"rate of the {_DESCRIBE[dof]}"
    if name.endswith("_acc"):
        return f"acceleration of the {_DESCRIBE[dof]} (depends on the state only)"
    return _DESCRIBE[dof]


def plant_variables(kind: str) -> tuple[Var, ...]:
    """The vessel FMU's table: Table 1, the layout, the named points, the initial attitude; per end F, stiffness,
    added_mass in and the body's outputs (`wavecat.vessel_body.VesselBodyIntegrator.names`) out."""
    model = template_model(kind)
    integ = VesselBodyIntegrator(model)
    ends = [e.name for e in model.ends]
    starts = tuple(Var(f"{d}_start", "parameter", unit=integ.units[i], start=0.01 if d == "heave" else 0.0,
                       valid=Interval(), description=f"initial {_DESCRIBE[d]} from equilibrium"
                       + (" (default: released from 10 mm, as VesselPlant)" if d == "heave" else ""))
                   for i, d in enumerate(model.dofs))  # fmt: skip
    inputs = []
    for e in ends:
        where = e.replace("_", " ")
        inputs += [
            Var(f"F_{e}", "input", unit="N", start=0.0,
                description=f"vertical force of the {where} pontoon on its pontoon mass, held over the step"),
            Var(f"stiffness_{e}", "input", unit="N/m", start=0.0,
                description=f"tangent stiffness -dF/dzu of the {where} pontoon (implicit contact; 0 holds F)"),
            Var(f"added_mass_{e}", "input", unit="kg", start=0.0, valid=Interval(0.0, lo_closed=True),
                description=f"the water's added mass on the {where} pontoon mass (floating mode), implicit"),
            Var(f"U_strut_{e}", "input", unit="N", start=0.0,
                description=f"force of an actuator in the {where} strut, up on the cabin and down on the pontoon "
                "mass, held over the step (from the controller's U_cmd when its force acts in the strut); 0 with the "
                "force on the pontoon"),
        ]  # fmt: skip
    outputs = tuple(Var(n, "output", unit=u, description=describe_output(n, model))
                    for n, u in zip(integ.names, integ.units, strict=True))  # fmt: skip
    actuator = Var("strut_actuator", "parameter", "String", start="active",
                   description="what the actuators in the struts can do with U_strut_*: active, any force; "
                   "dissipative, controllable dampers, each U_strut only where it opposes its strut's relative "
                   "velocity at the step's start, else 0 (wavecat.damper)")  # fmt: skip
    return (*(param(n) for n in ("ms", "mu", "ks", "bs")), *stop_rows(), actuator, *layout_rows(kind),
            *_point_rows(kind), *starts, *inputs, *outputs)  # fmt: skip


class TableOutputs:
    """Output properties made from the table: each reads its row of the current output vector."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "KIND" not in cls.__dict__:
            return
        names = [v.name for v in cls.VARIABLES if v.causality == "output"]
        for i, name in enumerate(names):
            setattr(cls, name, property(lambda self, i=i: float(self._output_values()[i])))


class VesselBodySlave(TableOutputs, TableSlave):
    """The half or whole vessel (`KIND`): M q'' = T^T f over the struts, mu zu_i'' = -f_i + F_i (wavecat.vessels)."""

    KIND = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        ends = [e.name for e in template_model(self.KIND).ends]
        self._forces = tuple(tuple(f"{k}_{e}" for e in ends) for k in ("F", "stiffness", "added_mass", "U_strut"))
        self._integ = VesselBodyIntegrator(template_model(self.KIND))
        self._y = None

    def _x0(self, model: VesselModel):
        x = [0.0] * (2 * (len(model.dofs) + len(model.ends)))
        for i, d in enumerate(model.dofs):
            x[len(model.dofs) + len(model.ends) + i] = float(getattr(self, f"{d}_start"))
        return x

    def initialize(self):
        if self.strut_actuator not in STRUT_ACTUATORS:
            return f"strut_actuator = {self.strut_actuator!r} is invalid: must be one of {', '.join(STRUT_ACTUATORS)}"
        model = slave_model(self, self.KIND, ("ms", "mu", "ks", "bs"), points=True)  # no kp: the pontoons give F
        self._integ = VesselBodyIntegrator(model, self._x0(model), end_stops(self))
        self._rates = model.strut_rates()
        self._y = None
        return None

    def step(self, t, h):
        F, k, m, u = ([float(getattr(self, n)) for n in names] for names in self._forces)
        if self.strut_actuator == "dissipative":  # each damper: only the force that opposes its strut's velocity
            u = [damper_force(ui, float(r @ self._integ.x)) for ui, r in zip(u, self._rates, strict=True)]
        self._integ.step(F, h, k, m, u if any(u) else None)
        self._y = None

    def _output_values(self):
        if self._y is None:
            self._y = self._integ.outputs()
        return self._y

    def internal_state(self):
        return {"x": [float(v) for v in self._integ.x], "strut": [float(v) for v in self._integ.strut]}

    def restore_internal_state(self, state):
        self.initialize()
        self._integ.x[:] = state["x"]
        self._integ.strut = np.array(state.get("strut", self._integ.strut), dtype=float)
        self._y = None
