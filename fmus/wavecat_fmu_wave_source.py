"""WaveSource FMU: the wave elevation at the pontoon from a wave model of wavecat.waves.

``wave_model`` chooses the sea: ``eq3`` (the paper's filtered white noise, parameters f0, G0, v) or
``spectral`` (a JONSWAP / Pierson-Moskowitz sea state at full scale, Froude-scaled, met at the
vessel's speed and heading); ``wave_model_number`` (an Integer: 1 eq3, 2 spectral) chooses it in a host
that passes no String parameter (OMSimulator 3.0). Every model's parameters are declared from its field
table.
"""

from pythonfmu import DefaultExperiment

from wavecat.params import Interval
from wavecat.waves import SEEDS, WAVE_MODEL_NUMBERS, WAVE_MODELS, wave_model

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_support import TableSlave, Var, field_param
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_support import TableSlave, Var, field_param

MODEL_NUMBERS = {n: kind for kind, n in WAVE_MODEL_NUMBERS.items()}
"""wave_model_number -> the wave model (`wavecat.waves.WAVE_MODEL_NUMBERS`)."""

_FIELDS = {kind: model.parameter_fields() for kind, model in WAVE_MODELS.items()}
"""Every wave model's parameters: each becomes a Real parameter of this FMU (names are unique across models)."""


class WaveSource(TableSlave):
    """The elevation of the chosen wave model, exact at every communication point (any step)."""

    description = (
        "Wave elevation at the pontoon: eq (3) filtered white noise (wave_model = eq3, exact steps) or a "
        "JONSWAP/Pierson-Moskowitz sea state met at the vessel's speed and heading (wave_model = spectral)"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.01)
    VARIABLES = (
        Var(
            "wave_model",  # (not "model": a reserved-looking name that tools' path handling trips over)
            "parameter",
            "String",
            start="",
            description=f"wave model: {' or '.join(WAVE_MODELS)} (eq3: f0, G0, v; spectral: Hs, Tp, speed, ...); empty "
            "(the default): wave_model_number chooses, eq3 when that is 0 too",
        ),
        Var(
            "wave_model_number",
            "parameter",
            "Integer",
            start=0,
            valid=Interval(0, len(WAVE_MODELS), True, True),
            description="the wave model for hosts that pass no String parameter (OMSimulator 3.0): "
            + ", ".join(f"{i}, {k}" for k, i in WAVE_MODEL_NUMBERS.items())
            + "; 0 (the default): wave_model chooses. Set both only to the same model",
        ),
        *(field_param(f) for fields in _FIELDS.values() for f in fields),
        Var(
            "seed",
            "parameter",
            "Integer",
            description="seed of the PCG64 random generator (same seed, same wave)",
            start=1,
            valid=SEEDS,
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
        Var(
            "w_ddot",
            "output",
            unit="m/s2",
            description="vertical acceleration of the surface now (spectral: exact; eq3: 0, for the process has no "
            "second derivative): drives the floating pontoon's diffraction force",
        ),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.w = 0.0
        self.w_dot = 0.0
        self._gen = None

    def _kind(self) -> str:
        """The wave model: `wave_model`, or the one `wave_model_number` names (`MODEL_NUMBERS`); eq3 if neither."""
        named, number = self.wave_model, int(self.wave_model_number)
        if named and named not in WAVE_MODELS:
            raise ValueError(f"wave_model = {named!r} is invalid: must be one of {', '.join(WAVE_MODELS)} (or empty)")
        if number == 0:
            return named or "eq3"
        kind = MODEL_NUMBERS[number]
        if named and named != kind:
            raise ValueError(f"wave_model = {named!r} and wave_model_number = {number} ({kind}) disagree: set one, "
                             "or both to the same model")  # fmt: skip
        return kind

    def _model(self):
        kind = self._kind()
        return wave_model(kind, **{f.name: getattr(self, f.name) for f in _FIELDS[kind]})

    def initialize(self):
        model = self._model()
        if not self.random_start and model.kind != "eq3":
            return f"random_start = false (w(0) = w_start) is for wave_model eq3 only; the wave model is {model.kind!r}"
        self._gen = model.record(int(self.seed), w0=None if self.random_start else float(self.w_start))
        self.w = self._gen.w
        self.w_dot = self._gen.rate()  # eq 3: its drift; a spectral sea: the exact derivative
        return None

    def step(self, t, h):
        self._gen.t = float(t)  # the master's time: a spectral record is exact at t + h, with no drift of a sum
        w_new = float(self._gen.advance(h)[0])
        self.w_dot = (w_new - self.w) / h
        self.w = w_new

    @property
    def w_ddot(self):
        """The record's acceleration now: derived from its time, computed only when read."""
        return 0.0 if self._gen is None else self._gen.acceleration()

    def internal_state(self):
        gen = None if self._gen is None else self._gen.get_state()
        return {"w": self.w, "w_dot": self.w_dot, "gen": gen}

    def restore_internal_state(self, state):
        self.w, self.w_dot = state["w"], state["w_dot"]
        if state["gen"] is None:
            self._gen = None
            return
        self._gen = self._model().record(int(self.seed))  # the same model: parameters are fixed after initialization
        self._gen.set_state(state["gen"])  # elevation, time and (eq3) random generator
