"""The half and whole vessel's MIMO controller, one table per kind: the LQR on the state, or the LQG on the sensors.

Shared by the slave scripts of HalfVesselLqr and WholeVesselLqr (bundled into their FMUs beside
wavecat_fmu_bodies). The quarter vessel's LqrController for every end at once: one force per end, designed for
where it acts (``force_at``: the pontoons' air or the struts, `wavecat.vessel_analysis.mimo_lqr`), fed back from
the state and every end's wave elevation (``feedback = state``, the paper's) or from the craft's sensors at every
end, an accelerometer on the cabin above the strut, the strut's travel and the pontoon's pressure as its deflection
(``feedback = output``: the Kalman filter of `wavecat.estimator` on `wavecat.sensors.vessel_measurement`), within a
force limit (``saturate``) and, in the struts, as controllable dampers (``dissipative``).
"""

from __future__ import annotations

import math

from wavecat.damper import damper_force
from wavecat.estimator import LqgController, controller_problem, kalman_design, saturate
from wavecat.lqr import control_force
from wavecat.params import Interval, LqrWeights, WaveParams
from wavecat.sensors import FILTER_DESIGN, SENSORS, SensorParams, vessel_measurement
from wavecat.vessel_analysis import mimo_lqr
from wavecat.vessel_body import VesselBodyIntegrator

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_bodies import TableOutputs, describe_output, layout_rows, slave_model, template_model
    from .wavecat_fmu_support import TableSlave, Var, filter_param, param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_bodies import TableOutputs, describe_output, layout_rows, slave_model, template_model
    from wavecat_fmu_support import TableSlave, Var, filter_param, param

_SENSED = {
    "acc": ("m/s2", "the cabin accelerometer's reading above the {} strut (CraftSensors.acc)"),
    "travel": ("m", "the {} strut's travel sensor's reading (CraftSensors.travel)"),
    "deflection": ("m", "the {} pontoon's pressure sensor's reading as deflection zu - w (CraftSensors.deflection)"),
}


def _sensor_names(model) -> list[str]:
    """The sensors' inputs in `wavecat.sensors.vessel_measurement`'s order: every end's acc, then travel, deflection."""
    return [f"{s}_{e.name}" for s in SENSORS for e in model.ends]


def lqr_variables(kind: str) -> tuple[Var, ...]:
    """The MIMO controller's table: the weights, Table 1 and the layout of its design model, what it feeds back and
    where its force acts, the force limit, the Kalman filter's design; the body's state and each end's elevation
    (state feedback) and each end's sensors (output feedback) in; one force demand per end out."""
    model = template_model(kind)
    ends = [e.name for e in model.ends]
    integ = VesselBodyIntegrator(model)
    units = dict(zip(integ.names, integ.units, strict=True))
    measured = [*model.states, *(f"w_{e}" for e in ends)]
    sensed = _sensor_names(model)
    inputs = tuple(Var(n, "input", unit=units.get(n, "m"), start=0.0,
                       description="measured " + (f"wave elevation at the {n[2:].replace('_', ' ')} end"
                                                  if n.startswith("w_") else describe_output(n, model)))
                   for n in measured)  # fmt: skip
    sensors = []
    for s in SENSORS:
        unit, text = _SENSED[s]
        sensors += [Var(f"{s}_{e}", "input", unit=unit, start=0.0, description="output feedback: "
                        + text.format(e.replace("_", " "))) for e in ends]  # fmt: skip
    outputs = tuple(Var(f"U_cmd_{e}", "output", unit="N", depends_on=(*measured, *sensed),
                        description=f"force demand at the {e.replace('_', ' ')} end, -K x (state) or -K x_est "
                        "(output) from the inputs of the current communication point, held over the step")
                    for e in ends)  # fmt: skip
    options = (
        Var("enable", "parameter", "Boolean", start=True, description="false: every U_cmd = 0 (passive)"),
        Var("saturate", "parameter", "Boolean", start=False, description="true: every force is limited to "
            "+-force_limit (U_cmd clipped; with output feedback the estimate follows the clipped forces)"),
        Var("force_limit", "parameter", unit="N", start=1000.0, valid=Interval(0.0),
            description="the actuators' force limit when saturate is true"),
        Var("feedback", "parameter", "String", start="state", description="state: U = -K x from the vessel's state "
            "and every end's wave elevation (the paper's full-state feedback); output: U = -K x_est, x_est the Kalman "
            "filter's estimate from every end's acc, travel, deflection inputs only (wavecat.estimator)"),
        Var("force_at", "parameter", "String", start="pontoon", description="where the forces act, which the LQR "
            "(and the Kalman filter) is designed for: pontoon, in every pontoon's air (the paper's; connect "
            "U_cmd_<end> to that pontoon's U_cmd); strut, in every strut (connect it to the vessel's U_strut_<end>)"),
        Var("dissipative", "parameter", "Boolean", start=False, description="true: the forces are controllable "
            "dampers' in the struts (force_at = strut): each U_cmd only where it opposes its strut's relative "
            "velocity (from the inputs, or the estimate), else 0 (wavecat.damper)"),
        Var("sample_period", "parameter", unit="s", start=0.01, valid=Interval(0.0), description="output feedback: "
            "the period the Kalman filter is designed for; every communication step must be this long"),
        param("G0"),
        param("v"),
        *(filter_param(f) for f in FILTER_DESIGN),
        Var("latency", "parameter", "Integer", start=0, valid=Interval(0, 1, True, True), description="output "
            "feedback: 0, U from the estimate that includes this sample; 1, from the one before it"),
    )  # fmt: skip
    return (*(param(n) for n in ("e1", "e2", "e3", "R", "ms", "mu", "ks", "bs", "kp", "f0")), *layout_rows(kind),
            *options, *inputs, *sensors, *outputs)  # fmt: skip


class VesselLqrSlave(TableOutputs, TableSlave):
    """U_cmd = -K [x, w] (or -K x_est) with K the MIMO LQR of the half or whole vessel (`KIND`), one force per end."""

    KIND = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        model = template_model(self.KIND)
        self._measured = [*model.states, *(f"w_{e.name}" for e in model.ends)]
        self._sensed = _sensor_names(model)
        self._K = [[0.0] * len(self._measured) for _ in model.ends]
        self._rates = model.strut_rates().tolist()
        self._lqg = None
        self._held = None  # output feedback, after a step: the last sample's forces until new inputs are set
        self._u = None  # the demands of the current inputs, computed on the first read

    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        self._u = None
        if self._held is not None and any(self._real_names.get(vr) in self._sensed for vr in vrs):
            self._held = None  # the next sample's measurements: outputs from them

    def initialize(self):
        problem = controller_problem(self.feedback, self.force_at, bool(self.dissipative))
        if problem is not None:
            return problem
        model = slave_model(self, self.KIND, ("ms", "mu", "ks", "bs", "kp"), points=False)  # the design weighs the ends
        weights = LqrWeights(e1=self.e1, e2=self.e2, e3=self.e3, R=self.R)
        wave = WaveParams(f0=self.f0, G0=self.G0, v=self.v)
        K = mimo_lqr(model, weights, wave, self.force_at).K
        self._K = [[float(k) for k in row] for row in K]
        self._rates = model.strut_rates().tolist()
        self._lqg = self._held = self._u = None
        if self.feedback == "output":
            sensors = SensorParams(**{f: float(getattr(self, f)) for f in FILTER_DESIGN}, latency=int(self.latency))
            T = float(self.sample_period)
            meas = vessel_measurement(model, sensors, T, self.force_at)
            kalman = kalman_design(model.design_model(wave, self.force_at), meas, T)
            self._lqg = LqgController(K, kalman, sensors.latency, self._limit(), meas.D, bool(self.dissipative),
                                      model.strut_rates())  # fmt: skip
            self.log(f"{self.instance_name}: Kalman filter for T = {T:g} s on {len(self._sensed)} sensors, error poles "
                     f"|z| <= {max(abs(kalman.poles)):.6g}")  # fmt: skip
        self.log(
            f"{self.instance_name}: K ({len(self._K)} x {len(self._measured)}) for x = [{', '.join(self._measured)}]"
        )
        return None

    def _limit(self) -> float:
        return float(self.force_limit) if self.saturate else math.inf

    def _readings(self) -> list[float]:
        return [float(getattr(self, n)) for n in self._sensed]

    def step(self, t, h):
        if self._lqg is None:
            return  # state feedback: the outputs are functions of the sampled inputs; nothing to integrate
        if abs(h - self.sample_period) > 1e-9 * self.sample_period:
            raise ValueError(f"communication step h = {h!r} s is invalid: output feedback needs h = sample_period = "
                             f"{self.sample_period!r} s (the Kalman filter's period)")  # fmt: skip
        u = self._lqg.step(self._readings(), None if self.enable else [0.0] * len(self._K))
        self._held = [float(v) for v in u] if self.enable else [0.0] * len(self._K)
        self._u = None

    def _output_values(self):
        if self._u is not None:
            return self._u
        if not self.enable:
            self._u = [0.0] * len(self._K)
        elif self._lqg is not None:
            self._u = list(self._held) if self._held is not None else [float(v) for v in
                                                                       self._lqg.forces(self._readings())]  # fmt: skip
        else:
            x = [float(getattr(self, n)) for n in self._measured]
            u = [saturate(control_force(row, x), self._limit()) for row in self._K]
            if self.dissipative:  # each strut's relative velocity from the vessel's state (x without the elevations)
                rel = [sum(a * b for a, b in zip(r, x[: len(r)], strict=True)) for r in self._rates]
                u = [damper_force(ui, v) for ui, v in zip(u, rel, strict=True)]
            self._u = u
        return self._u

    def internal_state(self):
        state = {"K": [list(r) for r in self._K]}
        if self._lqg is not None:
            state.update(xp=self._lqg.get_state(), held=None if self._held is None else list(self._held))
        return state

    def restore_internal_state(self, state):
        if "xp" in state and self._lqg is None:  # a state of output feedback set into a fresh instance
            self.initialize()
        self._K = [[float(k) for k in r] for r in state["K"]]
        if self._lqg is not None and "xp" in state:
            self._lqg.set_state(state["xp"])
            self._held = None if state["held"] is None else [float(x) for x in state["held"]]
        self._u = None
