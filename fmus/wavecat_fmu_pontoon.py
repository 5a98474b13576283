"""PontoonGasSpring FMU: the force of the pontoon on the pontoon mass (`wavecat.pontoon.ActuatedPontoon`).

The physics (the linear, gas or floating pontoon, the ideal or pneumatic actuator, the pressure) is
in `wavecat.pontoon` and `wavecat.hydro`; this script maps the FMU's variables onto it."""

from pythonfmu import DefaultExperiment

from wavecat.actuator import ValveParams
from wavecat.gasspring import GEOMETRIES, GasSpring, GasSpringParams
from wavecat.hydro import RHO_SEA
from wavecat.params import Interval
from wavecat.pontoon import RADIATION, ActuatedPontoon

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import TableSlave, Var, param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import TableSlave, Var, param

_DEFAULT = ActuatedPontoon()  # linear, ideal actuator: the outputs before initialization


class PontoonGasSpring(TableSlave):
    """The pontoon terms of eq (2): F = -kp (zu - w) + U_act (linear) or F_gas(x) - static_load + U_act
    (gas, eqs 5-13); the actuator realises U_cmd."""

    description = (
        "Inflatable pontoon between the pontoon mass and the water: linear spring or the gas spring of "
        "section 3 (eqs 5-13), with the semi-active force (eq 2)"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)
    VARIABLES = (
        Var(
            "mode",
            "parameter",
            "String",
            start="linear",
            description="pontoon model: linear (equivalent stiffness kp), gas (the gas spring of section 3, "
            "eqs 5-13, around its static equilibrium under static_load), or floating (a cylinder of radius and length "
            "floating at the draft that carries static_load: buoyancy that only pushes, radiation, water entry, "
            "diffraction; connect zu_dot, w_dot, w_ddot and added_mass; docs/seas.md)",
        ),
        param("kp"),
        param("radius", source=GasSpringParams, field="R"),
        param("chord", source=GasSpringParams, field="a"),
        param("length", source=GasSpringParams, field="L"),
        param("p0", source=GasSpringParams),
        param("p_ambient", source=GasSpringParams, field="pa"),
        Var(
            "geometry",
            "parameter",
            "String",
            start="closed",
            description="gas mode: cross-section geometry, closed (eq 7' closes the section) or paper (eqs 7-8 as "
            "printed); docs/gas-spring.md",
        ),
        Var(
            "static_load",
            "parameter",
            unit="N",
            start=_DEFAULT.model.static_load,
            valid=Interval(0.0),
            description="weight carried by the pontoon; static compression: static_load / kp (linear) or where "
            "F_gas = static_load (gas)",
        ),
        Var(
            "actuator",
            "parameter",
            "String",
            start="ideal",
            description="semi-active actuator: ideal (U_act = U_cmd, the paper) or pneumatic (the valve of "
            "Figure 13 changes the pontoon's gas; wavecat.actuator)",
        ),
        Var(
            "radiation",
            "parameter",
            "String",
            start="bem",
            description="floating mode: bem (the added mass and damping of the boundary-element solver, fitted: "
            "wavecat.hydro_coefficients, a table per pontoon: the default radius, length and static_load, and each "
            "full-scale craft's, wavecat.craft) or none (buoyancy only)",
        ),
        Var(
            "diffraction",
            "parameter",
            "Boolean",
            start=True,
            description="floating mode: the diffraction force added_mass * w_ddot of the accelerating water "
            "(relative-motion strip theory; false: left out, as before it was modelled)",
        ),
        Var(
            "water_density",
            "parameter",
            unit="kg/m3",
            start=RHO_SEA,
            valid=Interval(0.0),
            description="floating mode: density of the water",
        ),
        param("valve_conductance", source=ValveParams, field="conductance"),
        param("valve_critical_ratio", source=ValveParams, field="critical_ratio"),
        param("p_supply", source=ValveParams),
        param("valve_deadband", source=ValveParams, field="deadband"),
        param("gas_temperature", source=ValveParams, field="temperature"),
        Var("w", "input", unit="m", start=0.0, description="wave elevation (from WaveSource)"),
        Var("zu", "input", unit="m", start=0.0, description="pontoon mass displacement (from VesselPlant)"),
        Var("U_cmd", "input", unit="N", start=0.0, description="semi-active force demanded by the controller"),
        Var(
            "zu_dot",
            "input",
            unit="m/s",
            start=0.0,
            description="floating mode: pontoon mass velocity (from VesselPlant)",
        ),
        Var(
            "w_dot",
            "input",
            unit="m/s",
            start=0.0,
            description="floating mode: rate of the wave elevation (from WaveSource)",
        ),
        Var(
            "w_ddot",
            "input",
            unit="m/s2",
            start=0.0,
            description="floating mode: vertical acceleration of the water surface (from WaveSource)",
        ),
        Var(
            "F",
            "output",
            unit="N",
            depends_on=("w", "zu", "U_cmd", "zu_dot", "w_dot", "w_ddot"),
            description="force on the pontoon mass: -kp (zu - w) + U_act (linear), F_gas(x) - static_load + U_act "
            "(gas), or max(0, buoyancy + added_mass w_ddot + entry - radiation memory + U_act) - static_load "
            "(floating)",
        ),
        Var(
            "U_act",
            "output",
            unit="N",
            depends_on=("w", "zu", "U_cmd"),
            description="semi-active force realised by the actuator: U_cmd (ideal), or S0 (m - m0) R T / V(x) of the "
            "gas added or vented (pneumatic)",
        ),
        Var(
            "stiffness",
            "output",
            unit="N/m",
            depends_on=("w", "zu"),
            description="tangent stiffness -dF/dzu; connect to VesselPlant.stiffness for an implicit contact",
        ),
        Var(
            "compression",
            "output",
            unit="m",
            depends_on=("w", "zu"),
            description="pontoon compression x = x_static - (zu - w) (floating mode: the immersion of the keel); "
            "below 0 the pontoon leaves the water",
        ),
        Var(
            "added_mass",
            "output",
            unit="kg",
            depends_on=("w", "zu"),
            description="floating mode: the water's added mass on the pontoon mass (0 out of the water); connect to "
            "VesselPlant.added_mass",
        ),
        Var(
            "contact",
            "output",
            unit="1",
            depends_on=("w", "zu", "U_cmd", "zu_dot", "w_dot", "w_ddot"),
            description="1 while the pontoon pushes on the water; 0 in the air (a flight), or in the water where it "
            "would have to pull",
        ),
        Var(
            "pressure",
            "output",
            unit="Pa",
            depends_on=("w", "zu", "U_cmd"),
            description="internal gauge pressure: eq (11) plus U_act / S0 (ideal; p0 + U_act / S0 in linear mode), "
            "or m R T / V - pa (pneumatic)",
        ),
        Var(
            "valve_position",
            "output",
            unit="1",
            description="pneumatic actuator: 1 filling from the tank, -1 venting; 0 for the ideal actuator",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._pontoon = _DEFAULT

    def initialize(self):
        if self.geometry not in GEOMETRIES:
            return f"geometry = {self.geometry!r} is invalid: must be one of {', '.join(GEOMETRIES)}"
        if self.radiation not in RADIATION:
            return f"radiation = {self.radiation!r} is invalid: must be one of {', '.join(RADIATION)}"
        params = GasSpringParams(R=float(self.radius), a=float(self.chord), L=float(self.length), p0=float(self.p0),
                                 pa=float(self.p_ambient))  # fmt: skip
        valve = ValveParams(
            conductance=float(self.valve_conductance),
            critical_ratio=float(self.valve_critical_ratio),
            p_supply=float(self.p_supply),
            deadband=float(self.valve_deadband),
            temperature=float(self.gas_temperature),
        )
        self._pontoon = ActuatedPontoon(self.mode, float(self.kp), GasSpring(params, self.geometry),
                                        float(self.static_load), self.actuator, valve, float(self.water_density),
                                        self.radiation, bool(self.diffraction))  # fmt: skip
        if self.mode == "gas":
            eq = self._pontoon.model.equilibrium
            self.log(f"{self.instance_name}: gas spring at equilibrium x = {eq.x:.6g} m, k = {eq.stiffness:.6g} N/m")
        return None

    def step(self, t, h):  # the valve's gas and the radiation memory, the inputs held
        self._pontoon.step(float(self.zu), float(self.w), float(self.U_cmd), h, float(self.zu_dot), float(self.w_dot))

    @property
    def U_act(self):
        return self._pontoon.u_act(float(self.zu), float(self.w), float(self.U_cmd))

    @property
    def valve_position(self):
        return self._pontoon.valve_position

    @property
    def F(self):
        return self._pontoon.force(float(self.zu), float(self.w), float(self.U_cmd), float(self.zu_dot),
                                   float(self.w_dot), float(self.w_ddot))  # fmt: skip

    @property
    def added_mass(self):
        return self._pontoon.added_mass(float(self.zu), float(self.w))

    @property
    def contact(self):
        args = (float(self.zu), float(self.w), float(self.U_cmd), float(self.zu_dot), float(self.w_dot),
                float(self.w_ddot))  # fmt: skip
        return 1.0 if self._pontoon.in_contact(*args) else 0.0

    @property
    def stiffness(self):
        return self._pontoon.stiffness(float(self.zu), float(self.w))

    @property
    def compression(self):
        return self._pontoon.compression(float(self.zu), float(self.w))

    @property
    def pressure(self):
        return self._pontoon.pressure(float(self.zu), float(self.w), float(self.U_cmd))

    def internal_state(self):
        return {"actuator": self._pontoon.get_state()}

    def restore_internal_state(self, state):
        self.initialize()
        self._pontoon.set_state(state.get("actuator"))
