"""LqrController FMU: U = -K x with K from the LQR design of eqs (14)-(18) (wavecat.lqr), fed back from the
state (the paper's) or from the craft's sensors through the Kalman filter (wavecat.estimator: LQG)."""

import math

from pythonfmu import DefaultExperiment

from wavecat.damper import damper_force
from wavecat.estimator import LqgController, controller_problem, kalman_design, saturate
from wavecat.lqr import control_force, lqr_design
from wavecat.params import Interval, LqrWeights, VesselParams, WaveParams
from wavecat.plant import STATES, state_space
from wavecat.sensors import FILTER_DESIGN, SENSORS, SensorParams, measurement

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import TableSlave, Var, filter_param, param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import TableSlave, Var, filter_param, param

_GAIN_UNITS = {"zs_dot": "N.s/m", "zu_dot": "N.s/m", "zs": "N/m", "zu": "N/m", "w": "N/m"}
_STATE_UNITS = {"zs_dot": "m/s", "zu_dot": "m/s", "zs": "m", "zu": "m", "w": "m"}
_MEASURED = {
    "zs_dot": ("m/s", "cabin velocity"),
    "zu_dot": ("m/s", "pontoon mass velocity"),
    "zs": ("m", "cabin displacement"),
    "zu": ("m", "pontoon mass displacement"),
    "w": ("m", "wave elevation"),
}
_SENSED = {
    "acc": ("m/s2", "the cabin accelerometer's reading (CraftSensors.acc)"),
    "travel": ("m", "the strut travel sensor's reading (CraftSensors.travel)"),
    "deflection": ("m", "the pontoon pressure sensor's reading as deflection zu - w (CraftSensors.deflection)"),
}


class LqrController(TableSlave):
    """Sampled-data LQR U_cmd = -K x (eqs 16-17): x the state (feedback = state) or its Kalman estimate from the
    accelerometer, strut travel and pontoon pressure (feedback = output)."""

    description = (
        "LQR semi-active controller (eqs 14-18): K designed from e1, e2, e3, R when initialization ends; full-state "
        "feedback, or output feedback through a Kalman filter on the craft's sensors (LQG)"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)
    VARIABLES = (
        param("e1"),
        param("e2"),
        param("e3"),
        param("R"),
        *(param(n) for n in ("ms", "mu", "ks", "bs", "kp", "f0")),
        Var("enable", "parameter", "Boolean", start=True, description="false: U_cmd = 0 (passive suspension)"),
        Var(
            "saturate",
            "parameter",
            "Boolean",
            start=False,
            description="true: the actuator's force is limited to +-force_limit (U_cmd clipped; with output feedback "
            "the estimate follows the clipped force)",
        ),
        Var(
            "force_limit",
            "parameter",
            unit="N",
            start=1000.0,
            valid=Interval(0.0),
            description="the actuator's force limit when saturate is true",
        ),  # fmt: skip
        Var(
            "use_K",
            "parameter",
            "Boolean",
            start=False,
            description="true: use the gains K_* instead of designing K from e1, e2, e3, R",
        ),
        *(
            Var(
                f"K_{s}",
                "parameter",
                unit=_GAIN_UNITS[s],
                start=0.0,
                valid=Interval(),
                description=f"feedback gain on {s} used when use_K is true (U = -K x)",
            )
            for s in STATES
        ),
        Var(
            "feedback",
            "parameter",
            "String",
            start="state",
            description="state: U = -K x from the inputs zs_dot, zu_dot, zs, zu, w (the paper's full-state feedback); "
            "output: U = -K x_est, x_est the Kalman filter's estimate from the inputs acc, travel, deflection only "
            "(wavecat.estimator, docs/control.md)",
        ),
        Var(
            "force_at",
            "parameter",
            "String",
            start="pontoon",
            description="where U_cmd acts, which the LQR (and the Kalman filter) is designed for: pontoon, in the "
            "pontoon's air (the paper's; connect it to PontoonGasSpring.U_cmd); strut, in the suspension strut "
            "(connect it to VesselPlant.U_strut)",
        ),
        Var(
            "dissipative",
            "parameter",
            "Boolean",
            start=False,
            description="true: the force is a controllable damper's in the strut (force_at = strut): U_cmd only where "
            "it opposes the relative velocity zs_dot - zu_dot (its input, or its estimate), else 0 (wavecat.damper)",
        ),
        Var(
            "sample_period",
            "parameter",
            unit="s",
            start=0.01,
            valid=Interval(0.0),
            description="output feedback: the period the Kalman filter is designed for; every communication step "
            "must be this long",
        ),
        param("G0"),
        param("v"),
        *(filter_param(f) for f in FILTER_DESIGN),
        Var(
            "latency",
            "parameter",
            "Integer",
            start=0,
            valid=Interval(0, 1, True, True),
            description="output feedback: 0, U from the estimate that includes this sample; 1, from the one before "
            "it (one sample of computing delay)",
        ),
        *(Var(s, "input", unit=u, start=0.0, description=f"measured {d}") for s, (u, d) in _MEASURED.items()),
        *(Var(s, "input", unit=u, start=0.0, description=d) for s, (u, d) in _SENSED.items()),
        Var(
            "U_cmd",
            "output",
            unit="N",
            depends_on=STATES + SENSORS,
            description="force demand -K x (state) or -K x_est (output) from the inputs of the current communication "
            "point, held over the step (output feedback: held after the step until the next sample's inputs are set)",
        ),
        *(
            Var(
                f"est_{s}",
                "output",
                unit=_STATE_UNITS[s],
                depends_on=STATES + SENSORS,
                description=f"the controller's {s}: its input (state feedback) or the Kalman filter's estimate at "
                "this sample (output feedback)",
            )
            for s in STATES
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._K = [0.0] * 5
        self._lqg = None
        self._held = None  # output feedback, after a step: [U, estimate] of the last sample until new inputs are set

    def initialize(self):
        problem = controller_problem(self.feedback, self.force_at, bool(self.dissipative))
        if problem is not None:
            return problem
        vessel = VesselParams(ms=self.ms, mu=self.mu, ks=self.ks, bs=self.bs, kp=self.kp)
        plant = state_space(vessel, WaveParams(f0=self.f0, G0=self.G0, v=self.v), self.force_at)
        if self.use_K:
            self._K = [float(getattr(self, f"K_{s}")) for s in STATES]
        else:
            weights = LqrWeights(e1=self.e1, e2=self.e2, e3=self.e3, R=self.R)
            self._K = [float(k) for k in lqr_design(plant, weights).K.ravel()]
        self._lqg = self._held = None
        if self.feedback == "output":
            sensors = SensorParams(**{f: float(getattr(self, f)) for f in FILTER_DESIGN}, latency=int(self.latency))
            meas = measurement(vessel, sensors, float(self.sample_period), self.force_at)
            kalman = kalman_design(plant, meas, float(self.sample_period))
            self._lqg = LqgController(self._K, kalman, sensors.latency, self._limit(), meas.D, bool(self.dissipative))
            self.log(f"{self.instance_name}: Kalman filter for T = {self.sample_period:g} s, error poles |z| <= "
                     f"{max(abs(kalman.poles)):.6g}, for sensor noise RMS {[float(s) for s in meas.std]}")  # fmt: skip
        self.log(f"{self.instance_name}: K = {self._K} for x = [zs', zu', zs, zu, w]")
        return None

    def _limit(self) -> float:
        return float(self.force_limit) if self.saturate else math.inf

    def _measured(self) -> list[float]:
        return [float(getattr(self, s)) for s in SENSORS]

    def step(self, t, h):
        if self._lqg is None:
            return  # state feedback: the output is a function of the sampled inputs; nothing to integrate
        if abs(h - self.sample_period) > 1e-9 * self.sample_period:
            raise ValueError(f"communication step h = {h!r} s is invalid: output feedback needs h = sample_period = "
                             f"{self.sample_period!r} s (the Kalman filter's period)")  # fmt: skip
        u = self._lqg.update(self._measured(), None if self.enable else 0.0)
        self._held = [u if self.enable else 0.0, *(float(x) for x in self._lqg.estimate[:5])]

    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        if self._held is not None and any(self._real_names.get(vr) in SENSORS for vr in vrs):
            self._held = None  # the next sample's measurements: outputs from them

    def _sample_estimate(self, y):
        return self._lqg.xp if self._lqg.latency == 1 else self._lqg.filtered(y)

    @property
    def U_cmd(self):
        if not self.enable:
            return 0.0
        if self._lqg is None:
            x = [float(getattr(self, s)) for s in STATES]
            u = saturate(control_force(self._K, x), self._limit())
            return damper_force(u, x[0] - x[1]) if self.dissipative else u
        if self._held is not None:
            return self._held[0]
        return self._lqg.output(self._measured())

    def _estimate(self, i: int) -> float:
        if self._lqg is None:
            return float(getattr(self, STATES[i]))
        if self._held is not None:
            return self._held[1 + i]
        return float(self._sample_estimate(self._measured())[i])

    est_zs_dot = property(lambda self: self._estimate(0))
    est_zu_dot = property(lambda self: self._estimate(1))
    est_zs = property(lambda self: self._estimate(2))
    est_zu = property(lambda self: self._estimate(3))
    est_w = property(lambda self: self._estimate(4))

    def internal_state(self):
        state = {"K": list(self._K)}
        if self._lqg is not None:
            state.update(xp=self._lqg.get_state(), held=None if self._held is None else list(self._held))
        return state

    def restore_internal_state(self, state):
        if "xp" in state and self._lqg is None:  # a state of output feedback set into a fresh instance
            self.initialize()
        self._K = [float(k) for k in state["K"]]
        if self._lqg is not None and "xp" in state:
            self._lqg.set_state(state["xp"])
            self._held = None if state["held"] is None else [float(x) for x in state["held"]]
