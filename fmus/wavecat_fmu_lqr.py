"""LqrController FMU: U = -K x with K from the LQR design of eqs (14)-(18) (wavecat.lqr)."""

from pythonfmu import DefaultExperiment

from wavecat.lqr import control_force, lqr_design
from wavecat.params import Interval, LqrWeights, VesselParams, WaveParams
from wavecat.plant import STATES, state_space

from wavecat_fmu_support import TableSlave, Var, param

_GAIN_UNITS = {"zs_dot": "N.s/m", "zu_dot": "N.s/m", "zs": "N/m", "zu": "N/m", "w": "N/m"}
_MEASURED = {
    "zs_dot": ("m/s", "cabin velocity"),
    "zu_dot": ("m/s", "pontoon mass velocity"),
    "zs": ("m", "cabin displacement"),
    "zu": ("m", "pontoon mass displacement"),
    "w": ("m", "wave elevation"),
}


class LqrController(TableSlave):
    """Sampled-data full-state feedback U_cmd = -K [zs', zu', zs, zu, w] (eqs 16-17)."""

    description = "LQR semi-active controller (eqs 14-18): K designed from e1, e2, e3, R when initialization ends"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)
    VARIABLES = (
        param("e1"),
        param("e2"),
        param("e3"),
        param("R"),
        *(param(n) for n in ("ms", "mu", "ks", "bs", "kp", "f0")),
        Var("enable", "parameter", "Boolean", start=True, description="false: U_cmd = 0 (passive suspension)"),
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
        *(Var(s, "input", unit=u, start=0.0, description=f"measured {d}") for s, (u, d) in _MEASURED.items()),
        Var(
            "U_cmd",
            "output",
            unit="N",
            depends_on=STATES,
            description="force demand -K x from the inputs of the current communication point, held over the step",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._K = [0.0] * 5

    def initialize(self):
        if self.use_K:
            self._K = [float(getattr(self, f"K_{s}")) for s in STATES]
        else:
            vessel = VesselParams(ms=self.ms, mu=self.mu, ks=self.ks, bs=self.bs, kp=self.kp)
            weights = LqrWeights(e1=self.e1, e2=self.e2, e3=self.e3, R=self.R)
            design = lqr_design(state_space(vessel, WaveParams(f0=self.f0)), weights)
            self._K = [float(k) for k in design.K.ravel()]
        self.log(f"{self.instance_name}: K = {self._K} for x = [zs', zu', zs, zu, w]")
        return None

    def step(self, t, h):
        pass  # the output is a function of the sampled inputs; nothing to integrate

    @property
    def U_cmd(self):
        if not self.enable:
            return 0.0
        return control_force(self._K, [float(getattr(self, s)) for s in STATES])

    def internal_state(self):
        return {"K": list(self._K)}

    def restore_internal_state(self, state):
        self._K = [float(k) for k in state["K"]]
