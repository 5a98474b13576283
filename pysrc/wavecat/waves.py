"""The wave models: the sea at the pontoon as a seeded, exact, restartable elevation record.

A wave model (`WaveModel`) is a recipe for records: ``model.record(seed)`` gives a
`WaveRecord`, which advances over any step h (``advance(h, n)``, exact, no step-size limit),
holds its time ``t`` and elevation ``w``, and saves and restores its whole state
(``get_state``/``set_state``, JSON-safe: what an FMU's get/set FMU state needs). Two models:

- `FilteredWhiteNoise`: the paper's eq (3), below (`WaveGenerator` is its record);
- `SpectralSea`: an irregular sea from a JONSWAP or Pierson-Moskowitz spectrum at full scale,
  Froude-scaled to the model and met at the vessel's speed and heading (`wavecat.spectra`); its
  record is a random-phase sum, exact at any t (`SpectralRecord`).

`WAVE_MODELS` names them for the WaveSource FMU (parameter ``model``), which declares every
model's parameters from their field tables: a new sea is one class here and one row there.

Eq (3)'s process (its rate, gain, variance, exact step and exact bridge) is `wavecat.eq3`; `WaveGenerator`
draws its record from a seeded NumPy PCG64 generator, one number per step, so a series is reproducible
bit for bit (for a given NumPy version) whether it is drawn step by step or in blocks, and its full
state (w and the generator) can be saved and restored.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.signal

from . import spectra
from .eq3 import bridge_step, stationary_variance, step_coefficients, wave_diffusion, wave_rate
from .params import NONNEGATIVE, G, Interval, InvalidValue, ParameterError, Validated, WaveParams, param
from .records import SpectralRecord, WaveRecord

__all__ = [
    "wave_rate",
    "wave_diffusion",
    "stationary_variance",
    "step_coefficients",
    "WaveModel",
    "WaveRecord",
    "WaveGenerator",
    "FilteredWhiteNoise",
    "SpectralSea",
    "SpectralRecord",
    "WAVE_MODELS",
    "WAVE_MODEL_NUMBERS",
    "END_FIELDS",
    "wave_model",
    "SEEDS",
]

SEEDS = Interval(0, 2**31 - 1, lo_closed=True, hi_closed=True)
"""The seeds the project's tools pass on: a 32-bit signed integer >= 0 (the library's records take any seed >= 0)."""


class WaveModel(ABC):
    """A sea at the pontoon: a recipe for seeded `WaveRecord` s."""

    kind: ClassVar[str]  #: the name in `WAVE_MODELS` (the WaveSource FMU's ``model``)

    @abstractmethod
    def record(self, seed: int, w0: float | None = None) -> WaveRecord:
        """A record from t = 0 drawn with `seed`; `w0` is the start elevation where the model has one."""

    @abstractmethod
    def variance(self) -> float:
        """The stationary variance of the elevation [m²] (of the record's own spectrum)."""

    @classmethod
    @abstractmethod
    def parameter_fields(cls) -> tuple[dataclasses.Field, ...]:
        """The model's parameters as fields with unit, description and valid interval in their metadata."""

    @abstractmethod
    def parameters(self) -> dict[str, float]:
        """{field name: value} of `parameter_fields`: ``from_parameters(**parameters())`` rebuilds the model."""

    @classmethod
    def from_parameters(cls, **parameters: float) -> WaveModel:
        """The model from its parameters by field name (the fields are the model's own by default)."""
        return cls(**parameters)


class WaveGenerator(WaveRecord):
    """Exact sampler of eq (3) with a seeded generator and a saveable state.

    Parameters
    ----------
    wave : WaveParams
        Eq (3) parameters.
    seed : int
        Seed of the PCG64 generator (non-negative).
    w0 : float, optional
        Initial elevation [m] of the undelayed record. Default: drawn from the stationary
        distribution N(0, pi G0 v / f0) with the first number of the stream, so the process is
        stationary from t = 0.
    delay : float, optional
        [s] The record a pontoon end meets `delay` seconds after the end with delay 0 met it (eq 3
        read as a profile passed at the speed v: an end d metres aft of the leading end meets it
        d / v later). 0 (default) is the plain record, bit for bit.

    Notes
    -----
    **The delayed record.** An end with delay tau outputs w_d(t) = w(t - tau), w the record of delay
    0 of the same seed. For t >= tau that is w itself: the same generator's numbers, in order, once
    its clock reaches tau. For t < tau it is the record before t = 0: the stationary eq (3) is a
    time-reversible Gauss-Markov process, so w(-tau) given w(0) is drawn exactly in one step at
    construction, from a second stream of the seed (`PCG64(seed).jumped()`), and the values between
    step by step from the exact Ornstein-Uhlenbeck bridge to w(0), for any steps
    (`wavecat.eq3.bridge_step`). A step ending within `LANDING` of tau lands on w(0), so with a
    delay of whole steps w_d(t) == w(t - tau) bit for bit for t >= tau (a test); a step across tau
    is exact in law only. Ends at more than two positions along the vessel would need a common
    past, which this does not give (the half and whole vessel have two).

    Examples
    --------
    >>> gen = WaveGenerator(WaveParams(), seed=1)
    >>> w = gen.advance(0.001, 1000)   # the next 1000 samples at 1 ms
    """

    LANDING = 1e-9
    """[s] A step ending this close to the delay lands on the undelayed record's w(0)."""

    def __init__(self, wave: WaveParams, seed: int, w0: float | None = None, delay: float = 0.0):
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed = {seed!r} is invalid: must be an integer in [0, inf)")
        if not (isinstance(delay, int | float | np.floating) and math.isfinite(delay) and delay >= 0.0):
            raise InvalidValue("delay", delay, "a finite number in [0, inf)", "s")
        self.wave = wave
        self.seed = int(seed)
        self.delay = float(delay)
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        if w0 is None:
            w0 = math.sqrt(stationary_variance(wave)) * float(self._rng.standard_normal())
        elif not math.isfinite(w0):
            raise ValueError(f"w0 = {w0!r} m is invalid: must be finite")
        self.t = 0.0
        self._coef: dict[float, tuple[float, float]] = {}
        self._target = float(w0)  # w(0) of the undelayed record: where the bridge ends
        self._bridge = None
        self.w = float(w0)
        if self.delay > 0.0:
            self._bridge = np.random.Generator(np.random.PCG64(self.seed).jumped())
            phi, sigma = step_coefficients(wave, self.delay)
            self.w = phi * self._target + sigma * float(self._bridge.standard_normal())  # w(-tau), reversed in time

    def _bridge_step(self, h: float) -> float:
        """One step of the bridge from w(t - tau) towards w(0) at t = tau; lands on it, or steps over it."""
        left = self.delay - self.t - h
        if left > self.LANDING:
            mean, sd = bridge_step(self.wave, self.w, self._target, h, left)
            return mean + sd * float(self._bridge.standard_normal())
        self._bridge = None  # from here on the undelayed record's numbers
        if left >= -self.LANDING:
            return self._target
        phi, sigma = step_coefficients(self.wave, -left)  # across tau: to w(0), then on by the rest
        return phi * self._target + sigma * float(self._rng.standard_normal())

    def advance(self, h: float, n: int = 1) -> np.ndarray:
        """Advance n steps of size h; return the n new samples w[k+1..k+n] (the last is `self.w`)."""
        coef = self._coef.get(h)
        if coef is None:
            coef = self._coef[h] = step_coefficients(self.wave, h)
        head = []
        while self._bridge is not None and len(head) < n:  # before the delay: the bridge, step by step
            self.w = self._bridge_step(h)
            self.t += h
            head.append(self.w)
        m = n - len(head)
        if m == 0:
            return np.array(head)
        phi, sigma = coef
        xi = self._rng.standard_normal(m)
        if m == 1:
            out = np.array([phi * self.w + sigma * xi[0]])
        else:  # the same products and sum per sample: w[k+1] = phi w[k] + sigma xi[k]
            out, _ = scipy.signal.lfilter([sigma], [1.0, -phi], xi, zi=[phi * self.w])
        self.w = float(out[-1])
        self.t += m * h
        return np.concatenate([head, out]) if head else out

    def rate(self, t: float | None = None) -> float:
        """The drift -2 pi f0 w of eq (3) now (the process has no derivative; `t` must be None or now)."""
        if t is not None and t != self.t:
            raise InvalidValue("t", t, f"None or the record's time {self.t!r} (eq 3 is not a function of time)", "s")
        return -wave_rate(self.wave) * self.w

    def get_state(self) -> dict[str, Any]:
        """The whole state (elevation, generators, the bridge's end) as a JSON-safe dict."""
        state = {"w": self.w, "t": self.t, "rng": self._rng.bit_generator.state}
        if self.delay > 0.0:
            state.update(target=self._target, bridge=None if self._bridge is None else self._bridge.bit_generator.state)
        return state

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from `get_state`."""
        self.w, self.t = float(state["w"]), float(state.get("t", 0.0))
        self._rng.bit_generator.state = state["rng"]
        if self.delay > 0.0:
            self._target = float(state["target"])
            if state["bridge"] is None:
                self._bridge = None
            else:
                self._bridge = np.random.Generator(np.random.PCG64())
                self._bridge.bit_generator.state = state["bridge"]


@dataclass(frozen=True)
class _EndDelay(Validated):
    delay: float = param(0.0, "s", "eq3: this pontoon end meets the leading end's elevation this long after it "
                         "(its distance aft of that end over the speed v; 0: the leading end)",
                         Interval(0.0, 3600.0, True, True))  # fmt: skip


@dataclass(frozen=True)
class FilteredWhiteNoise(WaveModel):
    """Eq (3) as a wave model: `WaveParams` (f0, G0, v), recorded by `WaveGenerator`, at a pontoon end
    `delay` seconds behind the leading one (0: the leading end, the quarter vessel's one end)."""

    kind: ClassVar[str] = "eq3"
    wave: WaveParams = dataclasses.field(default_factory=WaveParams)
    delay: float = 0.0

    def __post_init__(self) -> None:
        valid = dataclasses.fields(_EndDelay)[0].metadata["valid"]
        if isinstance(self.delay, bool) or not isinstance(self.delay, int | float) or float(self.delay) not in valid:
            raise ParameterError("FilteredWhiteNoise", "delay", self.delay, valid, "s")

    def record(self, seed: int, w0: float | None = None) -> WaveGenerator:
        return WaveGenerator(self.wave, seed, w0, delay=float(self.delay))

    def variance(self) -> float:
        return stationary_variance(self.wave)

    @classmethod
    def parameter_fields(cls) -> tuple[dataclasses.Field, ...]:
        return dataclasses.fields(WaveParams) + dataclasses.fields(_EndDelay)

    def parameters(self) -> dict[str, float]:
        return {**dataclasses.asdict(self.wave), "delay": float(self.delay)}

    @classmethod
    def from_parameters(cls, **parameters: float) -> FilteredWhiteNoise:
        delay = parameters.pop("delay", 0.0)
        return cls(WaveParams(**parameters), float(delay))


BAND = (0.5, 6.0)
"""The synthesised band of absolute wave frequencies, in multiples of wp: it holds all but 0.1 % of
a Pierson-Moskowitz sea's variance (the fraction above 6 wp is 1 - exp(-5/4 / 6**4) = 0.096 %,
below 0.5 wp exp(-20) ≈ 2e-9)."""


@dataclass(frozen=True)
class SpectralSea(Validated, WaveModel):
    """An irregular sea from a spectrum at full scale, at the pontoon of the Froude-scaled model.

    The spectrum is JONSWAP with peak enhancement `gamma` (gamma = 1: the two-parameter
    Pierson-Moskowitz), normalised to m0 = Hs² / 16 (`wavecat.spectra`). Hs, Tp and the speed
    are full-scale values; the model meets Hs / scale, Tp / sqrt(scale) at speed / sqrt(scale).

    The record (`SpectralRecord`) sums `components` cosines of random phase. The band `BAND` of
    absolute frequency is cut into equal bins and each component's frequency is drawn uniformly
    within its bin, so the frequencies are incommensurate: the record never repeats (equal steps
    dw would repeat it after 2 pi / dw, 81 s at model scale for sea state 4 with 256 components).
    Each component is met at its own encounter frequency (`wavecat.spectra.encounter_frequency`).
    """

    kind: ClassVar[str] = "spectral"
    Hs: float = param(1.88, "m", "significant wave height at full scale (sea state 4)")
    Tp: float = param(8.8, "s", "peak period at full scale (sea state 4)")
    speed: float = param(30 * spectra.KNOT, "m/s", "vessel speed at full scale (30 kn = 15.43 m/s)", NONNEGATIVE)
    heading: float = param(180.0, "deg", "heading: 180 head, 135 bow, 90 beam, 45 quartering, 0 following seas",
                            Interval(0.0, 180.0, True, True))  # fmt: skip
    gamma: float = param(1.0, "1", "JONSWAP peak enhancement (1: Pierson-Moskowitz, 3.3: mean JONSWAP)",
                          Interval(1.0, 20.0, True, True))  # fmt: skip
    sigma_a: float = param(0.07, "1", "JONSWAP spectral width below the peak", Interval(0.0, 1.0, False, True))
    sigma_b: float = param(0.09, "1", "JONSWAP spectral width above the peak", Interval(0.0, 1.0, False, True))
    scale: float = param(spectra.DEFAULT_SCALE, "1", "Froude scale factor lambda (full-scale / model length)",
                          Interval(1e-3, 1e3, True, True))  # fmt: skip
    components: float = param(256.0, "1", "number of wave components of the record",
                               Interval(8.0, 4096.0, True, True))  # fmt: skip
    length: float = param(6.0, "m", "full-scale length the pontoon averages the elevation over (0: a point)",
                           Interval(0.0, 1e3, True, True))  # fmt: skip
    x: float = param(0.0, "m", "full-scale position of the pontoon end forward of the craft's centre (aft < 0)",
                      Interval(-1e3, 1e3, True, True))  # fmt: skip
    y: float = param(0.0, "m", "full-scale position of the pontoon end to port of the craft's centre (starboard < 0)",
                      Interval(-1e3, 1e3, True, True))  # fmt: skip

    def __post_init__(self) -> None:
        super().__post_init__()
        if not float(self.components).is_integer():
            raise InvalidValue("components", self.components, "an integer in [8, 4096]")

    @classmethod
    def from_sea_state(cls, code: int, **kw: float) -> SpectralSea:
        """Sea state `code` (`wavecat.spectra.SEA_STATES`) with other fields from `kw`."""
        s = spectra.sea_state(code)
        return cls(Hs=s.Hs, Tp=s.Tp, **kw)

    @property
    def time_scale(self) -> float:
        """Full-scale time per model-scale time: sqrt(scale)."""
        return spectra.time_scale(self.scale)

    @property
    def model_scale(self) -> tuple[float, float, float]:
        """(Hs [m], Tp [s], U [m/s]) met by the model."""
        return spectra.froude_scale(self.Hs, self.Tp, self.speed, self.scale)

    def spectrum(self, w) -> np.ndarray:
        """The model-scale spectrum S(w) [m² s/rad] at absolute angular frequencies w."""
        hs, tp, _ = self.model_scale
        return spectra.jonswap(w, hs, tp, self.gamma, self.sigma_a, self.sigma_b)

    def components_of(self, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(w, we, amplitude, phase) of the record drawn with `seed` (model scale)."""
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise InvalidValue("seed", seed, "an integer in [0, inf)")
        _, tp, u = self.model_scale
        wp = 2.0 * math.pi / tp
        n = int(self.components)
        edges = np.linspace(BAND[0] * wp, BAND[1] * wp, n + 1)
        dw = edges[1] - edges[0]
        rng = np.random.Generator(np.random.PCG64(int(seed)))
        w = edges[:-1] + dw * rng.random(n)
        phase = 2.0 * math.pi * rng.random(n)
        amp = np.sqrt(2.0 * self.spectrum(w) * dw) * self.length_factor(w)
        return w, spectra.encounter_frequency(w, u, self.heading), amp, phase - self.phase_lag(w)

    def phase_lag(self, w, x: float | None = None, y: float | None = None) -> np.ndarray:
        """k (x cos chi + y sin chi) [rad]: how far the components of absolute frequencies w lag at the pontoon end
        (x, y) (full scale; default: this sea's `x`, `y`) behind the craft's centre.

        The waves travel along (cos chi, sin chi) in the craft's axes (x forward, y to port): head seas
        (180°) reach the bow first, beam seas (90°) come from starboard. A component
        a cos(w t - k X + phase) of the earth-fixed sea, met by a craft at speed U, is
        a cos(we t + phase - k (x cos chi + y sin chi)) at the point (x, y) of the craft, we its encounter
        frequency (`wavecat.spectra.encounter_frequency`): the same seed gives one sea for every end.
        """
        x = self.x if x is None else float(x)
        y = self.y if y is None else float(y)
        chi = math.radians(self.heading)
        k = np.asarray(w, dtype=float) ** 2 / G
        return k * (x * math.cos(chi) + y * math.sin(chi)) / self.scale

    def length_factor(self, w) -> np.ndarray:
        """|sinc(k L cos(chi) / 2)|: the mean of a component over the pontoon's length L (model scale).

        A pontoon of length L along the vessel meets a component of wavenumber k = w² / g
        (deep water) with the wavenumber k cos(chi) along its axis; the mean elevation over its
        length is the point elevation times sin(q) / q, q = k L cos(chi) / 2. Waves shorter than
        the pontoon are averaged out, as a hull does (a point, L = 0, feels them whole).
        """
        w = np.asarray(w, dtype=float)
        q = (w**2 / G) * (self.length / self.scale) * math.cos(math.radians(self.heading)) / 2.0
        return np.abs(np.sinc(q / math.pi))

    @classmethod
    def parameter_fields(cls) -> tuple[dataclasses.Field, ...]:
        return dataclasses.fields(cls)

    def parameters(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    def encounter_spectrum(self, edges, n: int = 1_000_000) -> np.ndarray:
        """The elevation's spectrum at encounter frequency: variance per bin [m²/Hz] of the bins `edges`
        of |we| / 2 pi [Hz] (model scale), by quadrature on n points of absolute frequency.

        Following and quartering seas fold two wave frequencies onto one encounter frequency and
        overtaking components onto |we|: both branches are summed, with no Jacobian dw/dwe.
        """
        _, tp, u = self.model_scale
        wp = 2.0 * math.pi / tp
        w = np.linspace(BAND[0] * wp, BAND[1] * wp, int(n))
        f = np.abs(spectra.encounter_frequency(w, u, self.heading)) / (2.0 * math.pi)
        edges = np.asarray(edges, dtype=float)
        energy, _ = np.histogram(f, bins=edges, weights=self.spectrum(w) * self.length_factor(w) ** 2 * (w[1] - w[0]))
        return energy / np.diff(edges)

    def full_scale_spectra(self, edges_hz) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centres, absolute, encounter) of the bins `edges_hz` of full-scale frequency [Hz]: the elevation's
        spectrum at the pontoon [m²/Hz] at full scale, in absolute and in encounter frequency.

        Froude scale: a model frequency is sqrt(lambda) times the full-scale one and a density per Hz
        at full scale is lambda² sqrt(lambda) times the model's (a length squared per frequency).
        """
        edges = np.asarray(edges_hz, dtype=float)
        ts = self.time_scale
        to_full = self.scale**2 * ts
        centres = 0.5 * (edges[1:] + edges[:-1])
        w = 2.0 * math.pi * centres * ts  # model-scale angular frequency
        absolute = self.spectrum(w) * self.length_factor(w) ** 2 * 2.0 * math.pi * to_full
        return centres, absolute, self.encounter_spectrum(edges * ts) * to_full

    def encounter_peak_hz(self) -> float:
        """The full-scale encounter frequency [Hz] of the spectrum's peak component (head seas raise it)."""
        _, tp, u = self.model_scale
        we = spectra.encounter_frequency([2.0 * math.pi / tp], u, self.heading)[0]
        return abs(we) / (2.0 * math.pi) / self.time_scale

    def record(self, seed: int, w0: float | None = None) -> SpectralRecord:
        """The record of `seed`; `w0` must be None (a spectral record starts where it is at t = 0)."""
        if w0 is not None:
            raise InvalidValue("w0", w0, "None for a spectral sea (its record is w(0) of the components)")
        _, we, amp, phase = self.components_of(seed)
        return SpectralRecord(we, amp, phase)

    def variance(self) -> float:
        """The variance of the elevation at the pontoon [m²]: m0 = Hs² / 16 at model scale, less the 0.1 %
        outside `BAND`, and less what the pontoon's length averages out (`length_factor`)."""
        hs, tp, _ = self.model_scale
        wp = 2.0 * math.pi / tp

        def density(x: float) -> float:
            w = np.array([x])
            return float(self.spectrum(w)[0] * self.length_factor(w)[0] ** 2)

        m0, _ = scipy.integrate.quad(density, BAND[0] * wp, BAND[1] * wp, limit=400, points=[wp])
        return m0


WAVE_MODELS: dict[str, type[WaveModel]] = {m.kind: m for m in (FilteredWhiteNoise, SpectralSea)}
"""The wave models by name (the WaveSource FMU's ``wave_model`` parameter)."""

WAVE_MODEL_NUMBERS: dict[str, int] = {kind: i for i, kind in enumerate(WAVE_MODELS, start=1)}
"""The WaveSource FMU's ``wave_model_number`` of each model (1 eq3, 2 spectral): the choice in a host that passes no
String parameter (OMSimulator 3.0 drops them); 0 there leaves it to ``wave_model``."""


END_FIELDS = ("delay", "x", "y")
"""The parameters that place a record at one pontoon end of the half or whole vessel (`wavecat.vessels`): eq (3)'s
delay behind the leading end, a spectral sea's position. At 0 they are the quarter vessel's one end."""


def wave_model(kind: str, **parameters: float) -> WaveModel:
    """The wave model `kind` with its parameters by field name (eq3: f0, G0, v; spectral: Hs, Tp, ...)."""
    if kind not in WAVE_MODELS:
        raise InvalidValue("model", kind, f"one of {', '.join(WAVE_MODELS)}")
    return WAVE_MODELS[kind].from_parameters(**parameters)
