"""PontoonGasSpring FMU: the force of the pontoon on the pontoon mass (wavecat.pontoon)."""

from pythonfmu import DefaultExperiment

from wavecat.params import Interval
from wavecat.pontoon import MODES, LinearPontoon

from wavecat_fmu_support import TableSlave, Var, param

_DEFAULT = LinearPontoon()


class PontoonGasSpring(TableSlave):
    """F = -kp (zu - w) + U_act: the pontoon terms of eq (2); the actuator realises U_cmd."""

    description = "Inflatable pontoon between the pontoon mass and the water, with the semi-active force (eq 2)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)
    VARIABLES = (
        Var(
            "mode",
            "parameter",
            "String",
            start="linear",
            description="pontoon model: linear (equivalent stiffness kp; the gas spring of section 3 is to come)",
        ),
        param("kp"),
        Var(
            "static_load",
            "parameter",
            unit="N",
            start=_DEFAULT.static_load,
            valid=Interval(0.0),
            description="weight carried by the pontoon; static compression = static_load / kp",
        ),
        Var("w", "input", unit="m", start=0.0, description="wave elevation (from WaveSource)"),
        Var("zu", "input", unit="m", start=0.0, description="pontoon mass displacement (from VesselPlant)"),
        Var("U_cmd", "input", unit="N", start=0.0, description="semi-active force demanded by the controller"),
        Var(
            "F",
            "output",
            unit="N",
            depends_on=("w", "zu", "U_cmd"),
            description="force on the pontoon mass: -kp (zu - w) + U_act",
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
            description="pontoon compression: static_load / kp - (zu - w); below 0 the pontoon leaves the water",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._model = _DEFAULT

    def initialize(self):
        if self.mode not in MODES:
            return f"mode = {self.mode!r} is invalid: must be one of {', '.join(MODES)}"
        self._model = LinearPontoon(kp=float(self.kp), static_load=float(self.static_load))
        return None

    def step(self, t, h):
        pass  # static spring, ideal actuator: nothing to integrate

    @property
    def U_act(self):
        return float(self.U_cmd)

    @property
    def F(self):
        return self._model.force(float(self.zu), float(self.w), self.U_act)

    @property
    def stiffness(self):
        return self._model.stiffness(float(self.zu), float(self.w))

    @property
    def compression(self):
        return self._model.compression(float(self.zu), float(self.w))

    def restore_internal_state(self, state):
        self.initialize()
