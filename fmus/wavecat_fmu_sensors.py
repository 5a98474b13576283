"""CraftSensors FMU: the craft's accelerometer, strut travel sensor and pontoon pressure sensor (wavecat.sensors).

Its inputs are the physical quantities at the sensors, its outputs what the sensors give: each plus its noise
(and the accelerometer's bias), sampled and held over the communication step (the controller's period). The
pressure sensor reads the pontoon's compression, so its output is the pontoon's deflection zu - w with the noise
pressure_noise / dp_dx (the gas spring's slope at the equilibrium).
"""

from pythonfmu import DefaultExperiment

from wavecat.params import Interval
from wavecat.sensors import SENSORS, SensorNoise, SensorParams

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import TableSlave, Var, field_param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import TableSlave, Var, field_param

_FIELDS = ("acc_noise", "acc_bias", "travel_noise", "pressure_noise", "dp_dx")
_TRUE = {
    "acc_true": ("m/s2", "cabin vertical acceleration at the accelerometer (VesselPlant.zs_ddot)"),
    "travel_true": ("m", "strut travel zs - zu (VesselPlant.travel)"),
    "zu": ("m", "pontoon mass displacement (VesselPlant.zu)"),
    "w": ("m", "wave elevation under the pontoon (WaveSource.w): with zu, the pontoon's compression"),
}
_MEASURED = {
    "acc": ("m/s2", "the accelerometer's reading: acc_true + acc_bias + its noise"),
    "travel": ("m", "the travel sensor's reading: travel_true + its noise"),
    "deflection": ("m", "the pressure sensor's reading as pontoon deflection: zu - w + pressure_noise / dp_dx noise"),
}


class CraftSensors(TableSlave):
    """y = C x + bias + v (wavecat.sensors), one noise sample per communication step, held over it."""

    description = (
        "The craft's sensors: cabin accelerometer, strut travel sensor and pontoon pressure sensor (as deflection), "
        "with noise and bias, one sample per communication step"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)
    VARIABLES = (
        *(field_param(SensorParams.__dataclass_fields__[f]) for f in _FIELDS),
        Var(
            "sample_period",
            "parameter",
            unit="s",
            start=0.01,
            valid=Interval(0.0),
            description="the sampling period the accelerometer's anti-aliasing filter is set for: its noise band is "
            "the Nyquist frequency 1 / (2 sample_period); one sample at each communication point",
        ),
        Var(
            "noise_seed",
            "parameter",
            "Integer",
            start=2,
            valid=Interval(0, 2**31 - 1, True, True),
            description="seed of the noise (PCG64): same seed, same noise",
        ),
        *(Var(n, "input", unit=u, start=0.0, description=d) for n, (u, d) in _TRUE.items()),
        Var("acc", "output", unit="m/s2", depends_on=("acc_true",), description=_MEASURED["acc"][1]),
        Var("travel", "output", unit="m", depends_on=("travel_true",), description=_MEASURED["travel"][1]),
        Var("deflection", "output", unit="m", depends_on=("zu", "w"), description=_MEASURED["deflection"][1]),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._noise = None
        self._v = [0.0, 0.0, 0.0]

    def initialize(self):
        sensors = SensorParams(**{f: float(getattr(self, f)) for f in _FIELDS})
        self._noise = SensorNoise(sensors.noise_std(float(self.sample_period)), [sensors.acc_bias, 0.0, 0.0],
                                  int(self.noise_seed))  # fmt: skip
        self._v = [float(x) for x in self._noise.draw()]
        self.log(f"{self.instance_name}: noise RMS per sample {[float(s) for s in self._noise.std]} for "
                 f"{', '.join(SENSORS)}")  # fmt: skip
        return None

    def step(self, t, h):  # the next sample's noise (a step of any length: one sample at each communication point)
        self._v = [float(x) for x in self._noise.draw()]

    @property
    def acc(self):
        return float(self.acc_true) + self._v[0]

    @property
    def travel(self):
        return float(self.travel_true) + self._v[1]

    @property
    def deflection(self):
        return float(self.zu) - float(self.w) + self._v[2]

    def internal_state(self):
        return {"v": list(self._v), "rng": None if self._noise is None else self._noise.get_state()}

    def restore_internal_state(self, state):
        if self._noise is None:
            self.initialize()
        self._v = [float(x) for x in state["v"]]
        if state["rng"] is not None:
            self._noise.set_state(state["rng"])
