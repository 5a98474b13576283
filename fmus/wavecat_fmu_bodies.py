"""The half and whole vessel's FMUs, one table per kind: the vessel body and its MIMO LQR (wavecat.vessels).

Shared by the slave scripts of HalfVesselPlant, WholeVesselPlant, HalfVesselLqr and WholeVesselLqr,
each a few lines naming its kind; bundled into every wavecat FMU beside wavecat_fmu_support. The
cut is the quarter loop's (docs/fmus.md): the vessel FMU holds the cabin, the struts and the pontoon
masses (the linear mechanics, stepped exactly), and one PontoonGasSpring and one WaveSource
instance per pontoon end give its forces, as VesselPlant's one pontoon does.
"""

from __future__ import annotations

import dataclasses

from wavecat.lqr import control_force
from wavecat.params import Interval, LqrWeights, VesselParams, WaveParams
from wavecat.vessel_analysis import mimo_lqr
from wavecat.vessel_body import VesselBodyIntegrator
from wavecat.vessels import LAYOUT_FIELDS, MODEL_LENGTH, Layout, Point, VesselModel, craft_points

from wavecat_fmu_stops import end_stops, stop_rows
from wavecat_fmu_support import TableSlave, Var, field_param, param

_LAYOUT = {f.name: f for f in dataclasses.fields(Layout)}
_POINTS = {p.name: p for p in craft_points(MODEL_LENGTH)}
_DESCRIBE = {
    "heave": "cabin heave at its centre of mass (up)",
    "pitch": "cabin pitch (bow up)",
    "roll": "cabin roll (port side up)",
}


def _model(slave, kind: str, table: tuple[str, ...], points: bool) -> VesselModel:
    """The slave's model from its parameters (Table 1's `table` fields, the layout, the named points if `points`)."""
    vessel = VesselParams(**{n: float(getattr(slave, n)) for n in table})
    layout = Layout(**{n: float(getattr(slave, n)) for n in LAYOUT_FIELDS[kind]})
    if not points:
        return VesselModel(kind, vessel, layout)
    seat = Point("seat", float(slave.seat_x), float(getattr(slave, "seat_y", 0.0)))
    return VesselModel(kind, vessel, layout, (Point("bow", float(slave.bow_x)), seat))


def _template(kind: str) -> VesselModel:
    return VesselModel(kind, points=tuple(_POINTS.values()))


def _layout_rows(kind: str) -> tuple[Var, ...]:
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


def _describe_output(name: str, model: VesselModel) -> str:
    ends = [e.name for e in model.ends]
    for prefix, text in (("acc_", "vertical acceleration of the cabin at "), ("travel_", "strut travel (cabin minus "
                         "pontoon mass) at "), ("zu_dot_", "pontoon mass velocity at "), ("zu_", "pontoon mass "
                         "displacement at "), ("stop_force_", "force of the end stop on the cabin (0 off the stops) "
                         "at ")):  # fmt: skip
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
    model = _template(kind)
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
        ]  # fmt: skip
    outputs = tuple(Var(n, "output", unit=u, description=_describe_output(n, model))
                    for n, u in zip(integ.names, integ.units, strict=True))  # fmt: skip
    return (*(param(n) for n in ("ms", "mu", "ks", "bs")), *stop_rows(), *_layout_rows(kind), *_point_rows(kind),
            *starts, *inputs, *outputs)  # fmt: skip


class _Outputs:
    """Output properties made from the table: each reads its row of the current output vector."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "KIND" not in cls.__dict__:
            return
        names = [v.name for v in cls.VARIABLES if v.causality == "output"]
        for i, name in enumerate(names):
            setattr(cls, name, property(lambda self, i=i: float(self._output_values()[i])))


class VesselBodySlave(_Outputs, TableSlave):
    """The half or whole vessel (`KIND`): M q'' = T^T f over the struts, mu zu_i'' = -f_i + F_i (wavecat.vessels)."""

    KIND = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        ends = [e.name for e in _template(self.KIND).ends]
        self._forces = tuple(tuple(f"{k}_{e}" for e in ends) for k in ("F", "stiffness", "added_mass"))
        self._integ = VesselBodyIntegrator(_template(self.KIND))
        self._y = None

    def _x0(self, model: VesselModel):
        x = [0.0] * (2 * (len(model.dofs) + len(model.ends)))
        for i, d in enumerate(model.dofs):
            x[len(model.dofs) + len(model.ends) + i] = float(getattr(self, f"{d}_start"))
        return x

    def initialize(self):
        model = _model(self, self.KIND, ("ms", "mu", "ks", "bs"), points=True)  # no kp: the pontoons give F
        self._integ = VesselBodyIntegrator(model, self._x0(model), end_stops(self))
        self._y = None
        return None

    def step(self, t, h):
        F, k, m = ([float(getattr(self, n)) for n in names] for names in self._forces)
        self._integ.step(F, h, k, m)
        self._y = None

    def _output_values(self):
        if self._y is None:
            self._y = self._integ.outputs()
        return self._y

    def internal_state(self):
        return {"x": [float(v) for v in self._integ.x]}

    def restore_internal_state(self, state):
        self.initialize()
        self._integ.x[:] = state["x"]
        self._y = None


def lqr_variables(kind: str) -> tuple[Var, ...]:
    """The MIMO LQR's table: the weights, Table 1 and the layout of its design model, enable; the body's state and
    each end's elevation in, one force demand per end out."""
    model = _template(kind)
    ends = [e.name for e in model.ends]
    integ = VesselBodyIntegrator(model)
    units = dict(zip(integ.names, integ.units, strict=True))
    measured = [*model.states, *(f"w_{e}" for e in ends)]
    inputs = tuple(Var(n, "input", unit=units.get(n, "m"), start=0.0,
                       description="measured " + (f"wave elevation at the {n[2:].replace('_', ' ')} end"
                                                  if n.startswith("w_") else _describe_output(n, model)))
                   for n in measured)  # fmt: skip
    outputs = tuple(Var(f"U_cmd_{e}", "output", unit="N", depends_on=tuple(measured),
                        description=f"force demand at the {e.replace('_', ' ')} end, -K x from the inputs of the "
                        "current communication point, held over the step") for e in ends)  # fmt: skip
    return (*(param(n) for n in ("e1", "e2", "e3", "R", "ms", "mu", "ks", "bs", "kp", "f0")), *_layout_rows(kind),
            Var("enable", "parameter", "Boolean", start=True, description="false: every U_cmd = 0 (passive)"),
            *inputs, *outputs)  # fmt: skip


class VesselLqrSlave(_Outputs, TableSlave):
    """U_cmd = -K [x, w] with K the MIMO LQR of the half or whole vessel (`KIND`; wavecat.vessel_analysis.mimo_lqr)."""

    KIND = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        model = _template(self.KIND)
        self._measured = [*model.states, *(f"w_{e.name}" for e in model.ends)]
        self._K = [[0.0] * len(self._measured) for _ in model.ends]
        self._u = None  # the demands of the current inputs, computed on the first read

    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        self._u = None

    def initialize(self):
        model = _model(self, self.KIND, ("ms", "mu", "ks", "bs", "kp"), points=False)  # the design weighs the ends
        weights = LqrWeights(e1=self.e1, e2=self.e2, e3=self.e3, R=self.R)
        self._K = [[float(k) for k in row] for row in mimo_lqr(model, weights, WaveParams(f0=self.f0)).K]
        self._u = None
        self.log(
            f"{self.instance_name}: K ({len(self._K)} x {len(self._measured)}) for x = [{', '.join(self._measured)}]"
        )
        return None

    def step(self, t, h):
        pass  # the outputs are functions of the sampled inputs; nothing to integrate

    def _output_values(self):
        if self._u is None:
            x = [float(getattr(self, n)) for n in self._measured]
            self._u = [control_force(row, x) if self.enable else 0.0 for row in self._K]
        return self._u

    def internal_state(self):
        return {"K": [list(r) for r in self._K]}

    def restore_internal_state(self, state):
        self._K = [[float(k) for k in r] for r in state["K"]]
        self._u = None
