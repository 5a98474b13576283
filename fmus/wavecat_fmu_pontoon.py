"""PontoonGasSpring FMU: the force of the pontoon on the pontoon mass (wavecat.pontoon)."""

from pythonfmu import DefaultExperiment

from wavecat.actuator import ACTUATORS, PneumaticActuator, ValveParams
from wavecat.gasspring import GEOMETRIES, GasSpring, GasSpringParams
from wavecat.params import Interval
from wavecat.pontoon import MODES, GasPontoon, LinearPontoon

from wavecat_fmu_support import TableSlave, Var, param

_DEFAULT = LinearPontoon()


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
            description="pontoon model: linear (equivalent stiffness kp) or gas (the gas spring of section 3, "
            "eqs 5-13, around its static equilibrium under static_load)",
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
            start=_DEFAULT.static_load,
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
        param("valve_conductance", source=ValveParams, field="conductance"),
        param("valve_critical_ratio", source=ValveParams, field="critical_ratio"),
        param("p_supply", source=ValveParams),
        param("valve_deadband", source=ValveParams, field="deadband"),
        param("gas_temperature", source=ValveParams, field="temperature"),
        Var("w", "input", unit="m", start=0.0, description="wave elevation (from WaveSource)"),
        Var("zu", "input", unit="m", start=0.0, description="pontoon mass displacement (from VesselPlant)"),
        Var("U_cmd", "input", unit="N", start=0.0, description="semi-active force demanded by the controller"),
        Var(
            "F",
            "output",
            unit="N",
            depends_on=("w", "zu", "U_cmd"),
            description="force on the pontoon mass: -kp (zu - w) + U_act (linear) or F_gas(x) - static_load + U_act "
            "(gas)",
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
            description="pontoon compression x = x_static - (zu - w); below 0 the pontoon leaves the water",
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
        self._model = _DEFAULT
        self._act = None
        self._S0 = 1.0

    def initialize(self):
        if self.mode not in MODES:
            return f"mode = {self.mode!r} is invalid: must be one of {', '.join(MODES)}"
        if self.actuator not in ACTUATORS:
            return f"actuator = {self.actuator!r} is invalid: must be one of {', '.join(ACTUATORS)}"
        if self.geometry not in GEOMETRIES:
            return f"geometry = {self.geometry!r} is invalid: must be one of {', '.join(GEOMETRIES)}"
        params = GasSpringParams(R=float(self.radius), a=float(self.chord), L=float(self.length), p0=float(self.p0),
                                 pa=float(self.p_ambient))  # fmt: skip
        spring = GasSpring(params, self.geometry)
        self._S0 = spring.S0
        if self.mode == "linear":
            self._model = LinearPontoon(kp=float(self.kp), static_load=float(self.static_load))
        else:
            self._model = GasPontoon(spring, float(self.static_load))
            eq = self._model.equilibrium
            self.log(f"{self.instance_name}: gas spring at equilibrium x = {eq.x:.6g} m, k = {eq.stiffness:.6g} N/m")
        self._act = None
        if self.actuator == "pneumatic":
            valve = ValveParams(
                conductance=float(self.valve_conductance),
                critical_ratio=float(self.valve_critical_ratio),
                p_supply=float(self.p_supply),
                deadband=float(self.valve_deadband),
                temperature=float(self.gas_temperature),
            )
            if self.mode == "gas":
                volume = spring.volume
            else:
                V0 = spring.V0
                volume = lambda x: V0  # noqa: E731 - the linear spring has no volume model
            self._act = PneumaticActuator(valve, volume, spring.S0, params.p0, params.pa, spring.V0)
        return None

    def _x(self) -> float:
        """Compression for the actuator's volume, within the gas spring's range."""
        x = self._model.compression(float(self.zu), float(self.w))
        return min(max(x, 0.0), self._model.spring.x_max) if isinstance(self._model, GasPontoon) else 0.0

    def step(self, t, h):
        if self._act is not None:  # the valve and the gas over the step, inputs held
            self._act.step(self._x(), float(self.U_cmd), h)

    @property
    def U_act(self):
        if self._act is None:
            return float(self.U_cmd)
        return self._act.force(self._x())

    @property
    def valve_position(self):
        return 0.0 if self._act is None else float(self._act.position)

    @property
    def F(self):
        return self._model.force(float(self.zu), float(self.w), self.U_act)

    @property
    def stiffness(self):
        k = self._model.stiffness(float(self.zu), float(self.w))
        if self._act is not None and isinstance(self._model, GasPontoon):
            k *= self._act.gas_ratio()  # the gas spring's stiffness is proportional to its gas
        return k

    @property
    def compression(self):
        return self._model.compression(float(self.zu), float(self.w))

    @property
    def pressure(self):
        if self._act is not None:
            return self._act.pressure(self._x())
        if isinstance(self._model, LinearPontoon):
            return float(self.p0) + self.U_act / self._S0
        x = self.compression
        base = self._model.spring.pressure(x) if x > 0.0 else float(self.p0)
        return base + self.U_act / self._S0

    def internal_state(self):
        return {"actuator": None if self._act is None else self._act.get_state()}

    def restore_internal_state(self, state):
        self.initialize()
        if self._act is not None and state.get("actuator") is not None:
            self._act.set_state(state["actuator"])
