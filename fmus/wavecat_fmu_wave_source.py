"""WaveSource FMU: the wave elevation of eq (3) as filtered white noise (wavecat.waves)."""

from pythonfmu import DefaultExperiment

from wavecat.params import Interval, WaveParams
from wavecat.waves import WaveGenerator, wave_rate

from wavecat_fmu_support import TableSlave, Var, param


class WaveSource(TableSlave):
    """Eq (3): w' = -2 pi f0 w + 2 pi sqrt(G0 v) omega, sampled exactly at every communication point."""

    description = "Wave elevation at the pontoon: eq (3) filtered white noise, exact (variance-preserving) steps"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.01)
    VARIABLES = (
        param("f0"),
        param("G0"),
        param("v"),
        Var(
            "seed",
            "parameter",
            "Integer",
            description="seed of the PCG64 random generator (same seed, same wave)",
            start=1,
            valid=Interval(0, 2**31 - 1, lo_closed=True, hi_closed=True),
        ),
        Var(
            "random_start",
            "parameter",
            "Boolean",
            start=True,
            description="true: w(0) drawn from the stationary distribution; false: w(0) = w_start",
        ),
        Var(
            "w_start",
            "parameter",
            unit="m",
            start=0.0,
            valid=Interval(),
            description="initial elevation when random_start is false",
        ),
        Var("w", "output", unit="m", description="wave elevation"),
        Var(
            "w_dot",
            "output",
            unit="m/s",
            description="mean rate of change of w over the last communication step (at the start: drift -2 pi f0 w)",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.w = 0.0
        self.w_dot = 0.0
        self._gen = None

    def initialize(self):
        wave = WaveParams(f0=self.f0, G0=self.G0, v=self.v)
        self._gen = WaveGenerator(wave, seed=int(self.seed), w0=None if self.random_start else float(self.w_start))
        self.w = self._gen.w
        self.w_dot = -wave_rate(wave) * self.w
        return None

    def step(self, t, h):
        w_new = float(self._gen.advance(h)[0])
        self.w_dot = (w_new - self.w) / h
        self.w = w_new

    def internal_state(self):
        return {"w": self.w, "w_dot": self.w_dot, "gen": None if self._gen is None else self._gen.get_state()}

    def restore_internal_state(self, state):
        self.w, self.w_dot = state["w"], state["w_dot"]
        if state["gen"] is None:
            self._gen = None
            return
        wave = WaveParams(f0=self.f0, G0=self.G0, v=self.v)
        self._gen = WaveGenerator(wave, seed=int(self.seed), w0=0.0)
        self._gen.set_state(state["gen"])  # elevation and random generator
