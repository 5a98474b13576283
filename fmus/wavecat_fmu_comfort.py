"""ComfortMeter FMU: ISO 2631-1 comfort and motion sickness of the cabin acceleration (wavecat.indicators)."""

import math

from pythonfmu import DefaultExperiment

from wavecat.indicators import EXPOSURE, VALIDITY_LIMITS, RunningComfort
from wavecat.params import Interval
from wavecat.spectra import DEFAULT_SCALE, time_scale

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import TableSlave, Var
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import TableSlave, Var

_OUTPUTS = (
    ("a_wk", "m/s2", "Wk-weighted acceleration (ISO 2631-1, vertical, health and comfort) at full scale"),
    ("a_wf", "m/s2", "Wf-weighted acceleration (ISO 2631-1, motion sickness) at full scale"),
    ("wrms", "m/s2", "running Wk-weighted RMS since the start"),
    ("wrms_f", "m/s2", "running Wf-weighted RMS since the start"),
    ("msdv", "m/s1.5", "motion sickness dose value MSDV_z since the start (Wf)"),
    ("vdv", "m/s1.75", "vibration dose value since the start (Wk)"),
    ("msi", "1", "motion sickness incidence [%] over the exposure at the running Wf-weighted RMS (Annex D)"),
    (
        "msi_in_range",
        "1",
        "1 while msi is inside the Annex D formula's range (below 100 %), 0 beyond it (wavecat.indicators.validity)",
    ),
)


class ComfortMeter(TableSlave):
    """Weights the held input acceleration exactly over each step; doses by the left rule (wavecat.indicators)."""

    description = (
        "ISO 2631-1 comfort meter: Wk and Wf weighting of the vertical cabin acceleration of a Froude-scaled "
        "model at full scale, running weighted RMS, MSDV, VDV and motion sickness incidence"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.01)
    VARIABLES = (
        Var(
            "scale",
            "parameter",
            unit="1",
            start=DEFAULT_SCALE,
            valid=Interval(1e-3, 1e3, True, True),
            description="Froude scale factor lambda of the model (1: the input is at full scale); time is "
            "stretched by sqrt(lambda), the acceleration is unchanged",
        ),  # fmt: skip
        Var(
            "exposure",
            "parameter",
            unit="s",
            start=EXPOSURE,
            valid=Interval(0.0, math.inf),
            description="full-scale exposure of the motion sickness incidence msi",
        ),  # fmt: skip
        Var("acc", "input", unit="m/s2", start=0.0, description="vertical cabin acceleration zs'' (model scale)"),
        *(Var(n, "output", unit=u, description=d) for n, u, d in _OUTPUTS),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._meter = None
        self._show()

    def initialize(self):
        self._meter = RunningComfort(time_scale(self.scale), self.exposure)
        self._show()
        return None

    def step(self, t, h):
        self._meter.step(self.acc, h)
        self._show()

    def _show(self) -> None:
        """Set the outputs from the meter, once per step (before the first step the doses are 0)."""
        if self._meter is None:
            for name, _, _ in _OUTPUTS:
                setattr(self, name, 0.0)
            self.msi_in_range = 1.0
            return
        self.a_wk, self.a_wf = self._meter.a_wk, self._meter.a_wf
        m = self._meter.measures()
        for name in ("wrms", "wrms_f", "msdv", "vdv", "msi"):
            value = getattr(m, name)
            setattr(self, name, 0.0 if math.isnan(value) else value)
        self.msi_in_range = 1.0 if self.msi < VALIDITY_LIMITS["msi"] else 0.0

    def internal_state(self):
        return {"meter": None if self._meter is None else self._meter.get_state()}

    def restore_internal_state(self, state):
        if state["meter"] is None:
            self._meter = None
        else:
            self._meter = RunningComfort(time_scale(self.scale), self.exposure)
            self._meter.set_state(state["meter"])
        self._show()
