"""PontoonGasSpring FMU: the force of the pontoon on the pontoon mass (wavecat.pontoon)."""

from pythonfmu import DefaultExperiment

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
            depends_on=("U_cmd",),
            description="semi-active force realised by the actuator (ideal actuator: U_cmd)",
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
            depends_on=("w", "zu"),
            description="internal gauge pressure, eq (11) (gas mode; p0 in linear mode)",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._model = _DEFAULT

    def initialize(self):
        if self.mode not in MODES:
            return f"mode = {self.mode!r} is invalid: must be one of {', '.join(MODES)}"
        if self.mode == "linear":
            self._model = LinearPontoon(kp=float(self.kp), static_load=float(self.static_load))
            return None
        if self.geometry not in GEOMETRIES:
            return f"geometry = {self.geometry!r} is invalid: must be one of {', '.join(GEOMETRIES)}"
        params = GasSpringParams(R=float(self.radius), a=float(self.chord), L=float(self.length), p0=float(self.p0),
                                 pa=float(self.p_ambient))  # fmt: skip
        self._model = GasPontoon(GasSpring(params, self.geometry), float(self.static_load))
        eq = self._model.equilibrium
        self.log(f"{self.instance_name}: gas spring at equilibrium x = {eq.x:.6g} m, k = {eq.stiffness:.6g} N/m")
        return None

    def step(self, t, h):
        pass  # static spring, ideal actuator: nothing to integrate

    @property
    def U_act(self):
        return float(self.U_cmd)

    def _checked(self, fn, *args):
        try:
            return fn(*args)
        except ValueError as exc:  # the gas spring compressed beyond its geometric limit
            self.reject(f"{self.instance_name}: {exc}")
            return float("nan")

    @property
    def F(self):
        return self._checked(self._model.force, float(self.zu), float(self.w), self.U_act)

    @property
    def stiffness(self):
        return self._checked(self._model.stiffness, float(self.zu), float(self.w))

    @property
    def compression(self):
        return self._model.compression(float(self.zu), float(self.w))

    @property
    def pressure(self):
        if isinstance(self._model, LinearPontoon):
            return float(self.p0)
        x = self.compression
        return self._checked(self._model.spring.pressure, x) if x > 0.0 else float(self.p0)

    def restore_internal_state(self, state):
        self.initialize()
