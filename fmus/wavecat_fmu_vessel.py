"""VesselPlant FMU: cabin and pontoon masses of eq (2) under the pontoon force (wavecat.plant)."""

from pythonfmu import DefaultExperiment

from wavecat.damper import STRUT_ACTUATORS, damper_force
from wavecat.params import Interval, VesselParams
from wavecat.plant import VesselIntegrator

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_stops import end_stops, stop_rows
    from .wavecat_fmu_support import TableSlave, Var, param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_stops import end_stops, stop_rows
    from wavecat_fmu_support import TableSlave, Var, param

_STATE = ("zs_dot", "zu_dot", "zs", "zu")


class VesselPlant(TableSlave):
    """ms zs'' = -ks (zs - zu) - bs (zs' - zu') + f + U;  mu zu'' = ks (zs - zu) + bs (zs' - zu') - f - U + F(t).

    f: the end stop's force (`wavecat.stops`), 0 without stops (eq 2); U: an actuator's force in the strut
    (U_strut), 0 with the force on the pontoon (the paper's).
    """

    description = "Quarter-vessel 2-DOF model (eq 2) driven by the pontoon force; exact ZOH steps of any size"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=0.001)
    VARIABLES = (
        param("ms"),
        param("mu"),
        param("ks"),
        param("bs"),
        *stop_rows(),
        Var(
            "strut_actuator",
            "parameter",
            "String",
            start="active",
            description="what the actuator in the strut can do with U_strut: active, any force; dissipative, a "
            "controllable damper, U_strut only where it opposes the strut's relative velocity at the step's start, "
            "else 0 (wavecat.damper)",
        ),
        Var(
            "zs_start",
            "parameter",
            unit="m",
            start=0.01,
            valid=Interval(),
            description="initial cabin displacement from equilibrium (default: released from 10 mm)",
        ),
        Var(
            "zu_start",
            "parameter",
            unit="m",
            start=0.0,
            valid=Interval(),
            description="initial pontoon mass displacement from equilibrium",
        ),
        Var(
            "zs_dot_start",
            "parameter",
            unit="m/s",
            start=0.0,
            valid=Interval(),
            description="initial cabin velocity",
        ),
        Var(
            "zu_dot_start",
            "parameter",
            unit="m/s",
            start=0.0,
            valid=Interval(),
            description="initial pontoon mass velocity",
        ),
        Var(
            "F",
            "input",
            unit="N",
            start=0.0,
            description="vertical force of the pontoon on the pontoon mass, held over the step (from PontoonGasSpring)",
        ),
        Var(
            "stiffness",
            "input",
            unit="N/m",
            start=0.0,
            description="tangent stiffness -dF/dzu of the pontoon: within a step the force is F - stiffness "
            "(zu(t) - zu(t_k)), an implicit contact; 0 holds F",
        ),
        Var(
            "added_mass",
            "input",
            unit="kg",
            start=0.0,
            valid=Interval(0.0, lo_closed=True),
            description="the water's added mass on the pontoon mass, integrated implicitly (mu + added_mass over the "
            "step; from PontoonGasSpring.added_mass in floating mode); 0 is eq (2)",
        ),
        Var(
            "U_strut",
            "input",
            unit="N",
            start=0.0,
            description="force of an actuator in the strut, up on the cabin and down on the pontoon mass, held over "
            "the step (from LqrController.U_cmd when the force acts in the strut); 0 with the force on the pontoon",
        ),
        Var("zs", "output", unit="m", description="cabin displacement"),
        Var("zu", "output", unit="m", description="pontoon mass displacement"),
        Var("zs_dot", "output", unit="m/s", description="cabin velocity"),
        Var("zu_dot", "output", unit="m/s", description="pontoon mass velocity"),
        Var(
            "zs_ddot",
            "output",
            unit="m/s2",
            description="cabin acceleration: the state's, the end stop's and the strut force's over the last step "
            "(no feed-through of U_strut)",
        ),
        Var("travel", "output", unit="m", description="suspension travel zs - zu"),
        Var("stop_force", "output", unit="N", description="force of the end stop on the cabin (0 off the stops)"),
        Var(
            "strut_force",
            "output",
            unit="N",
            description="the strut actuator's force over the last step: U_strut as the actuator gave it (a damper's "
            "0 where U_strut would have put energy in)",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._integ = VesselIntegrator(VesselParams(), self._x0())

    def _x0(self):
        return [
            float(self.zs_dot_start),
            float(self.zu_dot_start),
            float(self.zs_start),
            float(self.zu_start),
        ]

    def initialize(self):
        if self.strut_actuator not in STRUT_ACTUATORS:
            return f"strut_actuator = {self.strut_actuator!r} is invalid: must be one of {', '.join(STRUT_ACTUATORS)}"
        vessel = VesselParams(ms=self.ms, mu=self.mu, ks=self.ks, bs=self.bs)
        self._integ = VesselIntegrator(vessel, self._x0(), end_stops(self))
        return None

    def step(self, t, h):
        u, x = float(self.U_strut), self._integ.x
        if self.strut_actuator == "dissipative":
            u = damper_force(u, float(x[0] - x[1]))
        self._integ.step(float(self.F), h, float(self.stiffness), float(self.added_mass), u)

    zs_dot = property(lambda self: float(self._integ.x[0]))
    zu_dot = property(lambda self: float(self._integ.x[1]))
    zs = property(lambda self: float(self._integ.x[2]))
    zu = property(lambda self: float(self._integ.x[3]))
    zs_ddot = property(lambda self: self._integ.acceleration())
    travel = property(lambda self: float(self._integ.x[2] - self._integ.x[3]))
    stop_force = property(lambda self: self._integ.stop_force())
    strut_force = property(lambda self: self._integ.strut)

    def internal_state(self):
        return {"x": [float(v) for v in self._integ.x], "strut": self._integ.strut}

    def restore_internal_state(self, state):
        self.initialize()
        self._integ.x[:] = state["x"]
        self._integ.strut = float(state["strut"])
