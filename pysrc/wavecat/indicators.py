"""The indicators that judge a suspension: one table, and their series and RMS from recorded signals.

The paper judges the vessel by the RMS of three outputs (section 5, eq 19):

=========  ===================================  ======  ========================================
key        indicator                            unit    from the signals
=========  ===================================  ======  ========================================
acc        cabin acceleration zs''              m/s²    ``zs_ddot``
travel     suspension travel zs − zu            m       ``travel`` (or ``zs - zu``)
pontoon    pontoon dynamic displacement zu − w  m       ``zu - w``
U          control force U                      N       ``U`` (0 for a passive suspension)
=========  ===================================  ======  ========================================

`INDICATORS` holds that table (name, symbol, units, the scale of a plot), `EQ19` the three keys of
eq (19) in the order of `wavecat.plant.OUTPUTS` (the plant's output order, which is defined by the
same keys). Every report, CSV header, plot label and command-line table reads its names and units
here. `series` makes the indicators' time series from a record of signals named as the vessel's
and wave's variables (``zs_ddot``, ``travel``, ``zs``, ``zu``, ``w``, ``U``), so the same function
serves a co-simulation record (the orchestrator maps its columns to these names) and the
time-domain model of `wavecat.timedomain`; `rms` gives their RMS after a transient.

A new indicator is one row of `INDICATORS` with its `from_signals` function.

What the paper does not judge, a naval architect does (section "Comfort" below): what the cabin
acceleration does to the people on board by ISO 2631-1 (`comfort`: the Wk-weighted RMS, its crest
factor and the vibration dose value, the Wf-weighted RMS, the motion sickness dose value and the
motion sickness incidence), and how often the pontoon leaves the water (`air_time`).

Comfort at full scale
---------------------
The ISO weightings are defined for people, so they weight the **full-scale** acceleration. A
Froude-scaled model has the full-scale acceleration at times sqrt(lambda) shorter: `comfort`
takes the model's record and its time step and stretches time by ``time_scale = sqrt(lambda)``
(the acceleration is the same), then weights it (`wavecat.iso2631`):

- ``wrms``: a_w = sqrt(mean(a_Wk²)) [m/s²] (ISO 2631-1 eq 1, z-axis, k = 1);
- ``crest``: max |a_Wk| / a_w (ISO 2631-1 6.2.1: above 9 the RMS underestimates);
- ``vdv``: (integral of a_Wk⁴ dt)^(1/4) [m/s^1.75] over the record (ISO 2631-1 eq 6.3.2);
- ``wrms_f``: sqrt(mean(a_Wf²)) [m/s²];
- ``msdv``: (integral of a_Wf² dt)^(1/2) [m/s^1.5] over the record (ISO 2631-1 9.2.2);
- ``msi``: the percentage of unadapted adults who may vomit, K_m MSDV_z with K_m = 1/3 (ISO
  2631-1 Annex D), for an exposure of ``exposure`` seconds (default 2 h) at the record's
  weighted RMS: MSDV_z = a_Wf sqrt(T), the standard's estimate for a steady exposure.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np

from . import iso2631
from .analysis import RmsResult, after_transient
from .params import G, InvalidValue, VesselParams
from .plant import OUTPUTS

__all__ = ["Indicator", "INDICATORS", "EQ19", "series", "rms", "Comfort", "comfort", "AirTime", "air_time",
           "emergences_per_cycle", "VALIDITY_WORDS", "static_deflection", "MSI_KM", "EXPOSURE", "RunningComfort",
           "weighted_comfort", "Validity", "validity", "VALIDITY_LIMITS", "contact_threshold"]  # fmt: skip


class Indicator(NamedTuple):
    """One indicator: what it is called, its unit, and how it is made from recorded signals."""

    key: str  #: short name: acc, travel, pontoon, U
    name: str  #: e.g. "cabin acceleration"
    symbol: str  #: e.g. "zs''"
    unit: str  #: SI unit, plain ASCII ("m/s2")
    pretty_unit: str  #: the unit for reports and plots ("m/s²")
    plot_unit: str  #: unit of a plot axis ("mm" for a displacement)
    plot_scale: float  #: value in plot_unit per SI unit
    from_signals: Callable[[Mapping[str, np.ndarray]], np.ndarray]

    @property
    def label(self) -> str:
        """Name and symbol, with a typographic minus: suspension travel zs−zu."""
        return f"{self.name} {self.symbol}"

    @property
    def plain_label(self) -> str:
        """The label in ASCII, for terminals of any encoding ("suspension travel zs-zu")."""
        return self.label.replace("\u2212", "-")


def _travel(s: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.asarray(s["travel"]) if "travel" in s else np.asarray(s["zs"]) - np.asarray(s["zu"])


def _control(s: Mapping[str, np.ndarray]) -> np.ndarray:
    if "U" in s:
        return np.asarray(s["U"])
    return np.zeros_like(np.asarray(s["zu"]), dtype=float)  # a passive suspension: U = 0


INDICATORS: dict[str, Indicator] = {
    i.key: i
    for i in (
        Indicator("acc", "cabin acceleration", "zs''", "m/s2", "m/s²", "m/s²", 1.0, lambda s: np.asarray(s["zs_ddot"])),
        Indicator("travel", "suspension travel", "zs−zu", "m", "m", "mm", 1e3, _travel),
        Indicator(
            "pontoon",
            "pontoon displacement",
            "zu−w",
            "m",
            "m",
            "mm",
            1e3,
            lambda s: np.asarray(s["zu"]) - np.asarray(s["w"]),
        ),  # fmt: skip
        Indicator("U", "control force", "U", "N", "N", "N", 1.0, _control),
    )
}
"""The indicators by key, in report order."""

EQ19: tuple[str, ...] = OUTPUTS
"""The indicators of the fitness of eq (19), in the order of its ratios: the plant's outputs y of eq (14)."""


def series(signals: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every indicator's time series (and ``time`` if the signals have it) from recorded signals."""
    out = {"time": np.asarray(signals["time"])} if "time" in signals else {}
    for key, ind in INDICATORS.items():
        out[key] = ind.from_signals(signals)
    return out


def rms(signals: Mapping[str, np.ndarray], transient: float = 0.0) -> RmsResult:
    """RMS of acc, travel, pontoon and U over the samples at ``time >= transient``.

    A diverging record gives inf (no warning): the caller judges it.
    """
    s = series(signals)
    keep = after_transient(s["time"], transient) if "time" in s else slice(None)
    with np.errstate(over="ignore", invalid="ignore"):
        return RmsResult(*(float(np.sqrt(np.mean(s[k][keep] ** 2))) for k in RmsResult._fields))


MSI_KM = 1.0 / 3.0
"""K_m of ISO 2631-1 Annex D: MSI [%] = K_m MSDV_z, for a mixed population of adult men and women."""
CRITERIA = {
    "bridge": (0.275 * G, "NORDFORSK 1987: the bridge of a fast small craft"),
    "light-work": (0.20 * G, "NORDFORSK 1987: light manual work"),
    "heavy-work": (0.15 * G, "NORDFORSK 1987: heavy manual work"),
    "intellectual": (0.10 * G, "NORDFORSK 1987: intellectual work"),
    "transit": (0.05 * G, "NORDFORSK 1987: transit passengers"),
}
"""Seakeeping criteria on the RMS vertical acceleration by name: (limit [m/s²], its source and what it is for)."""


def criterion_words(value: float) -> str:
    """'0.2 g; NORDFORSK 1987: light manual work' for a named criterion's value, else '0.3 g, a criterion given'."""
    for limit, words in CRITERIA.values():
        if math.isclose(value, limit, rel_tol=1e-12):
            return f"{value / G:.3g} g; {words}"
    return f"{value / G:.3g} g, a criterion given"


EXPOSURE = 2 * 3600.0
"""[s] The exposure of the motion sickness incidence `Comfort.msi`: a two-hour crossing."""


class Comfort(NamedTuple):
    """ISO 2631-1 measures of the cabin acceleration at full scale (see the module docstring)."""

    wrms: float  #: Wk-weighted RMS [m/s²]
    crest: float  #: crest factor of the Wk-weighted acceleration [1]
    vdv: float  #: vibration dose value, Wk, over the record [m/s^1.75]
    wrms_f: float  #: Wf-weighted RMS [m/s²]
    msdv: float  #: motion sickness dose value, Wf, over the record [m/s^1.5]
    msi: float  #: motion sickness incidence over `exposure` [%]
    duration: float  #: the record's full-scale duration [s]
    exposure: float  #: the exposure of `msi` [s]


def comfort(acc, dt: float, *, transient: float = 0.0, time_scale: float = 1.0,
            exposure: float = EXPOSURE) -> Comfort:  # fmt: skip
    """ISO 2631-1 comfort and motion sickness measures of a cabin acceleration record.

    Parameters
    ----------
    acc : array_like
        Vertical cabin acceleration zs'' [m/s²], sampled every `dt` from t = 0 (model scale).
    dt : float
        Sample interval of the record [s] (model scale).
    transient : float
        Model-scale time at the start left out of every measure [s] (the weighting filters start
        at rest on the record, so the start of the record is the filters' transient too).
    time_scale : float
        Full-scale time per model-scale time: sqrt(lambda) for a Froude-scaled model, 1 for a
        record already at full scale.
    exposure : float
        Full-scale exposure of the motion sickness incidence [s].
    """
    for name, v, lo in (("dt", dt, 0.0), ("time_scale", time_scale, 0.0), ("exposure", exposure, 0.0)):
        if not (math.isfinite(v) and v > lo):
            raise InvalidValue(name, v, "a finite number > 0")
    a = np.asarray(acc, dtype=float)
    if not 0.0 <= transient < len(a) * dt:
        raise InvalidValue("transient", transient, f"in [0, {len(a) * dt:g} s), the record's length", "s")
    h = dt * time_scale
    keep = slice(int(math.ceil(transient / dt - 1e-9)), None)
    with np.errstate(over="ignore", invalid="ignore"):
        ak = iso2631.weighting("Wk").apply(a, h)[keep]
        af = iso2631.weighting("Wf").apply(a, h)[keep]
    return weighted_comfort(ak, af, h, exposure)


def weighted_comfort(a_wk, a_wf, h: float, exposure: float = EXPOSURE) -> Comfort:
    """The measures of `comfort` from records already weighted (Wk and Wf), sampled every full-scale h.

    For the ComfortMeter FMU's recorded ``a_wk`` and ``a_wf`` after a transient, for example.
    """
    ak, af = np.asarray(a_wk, dtype=float), np.asarray(a_wf, dtype=float)
    if ak.size == 0 or ak.size != af.size:
        raise InvalidValue("a_wk", f"{ak.size} samples", f"as many samples as a_wf ({af.size}), at least one")
    with np.errstate(over="ignore", invalid="ignore"):
        wrms = float(np.sqrt(np.mean(ak**2)))
        wrms_f = float(np.sqrt(np.mean(af**2)))
        return Comfort(wrms, float(np.max(np.abs(ak))) / wrms if wrms > 0 else math.nan,
                       float(np.sum(ak**4) * h) ** 0.25, wrms_f, float(np.sqrt(np.sum(af**2) * h)),
                       MSI_KM * wrms_f * math.sqrt(exposure), ak.size * h, exposure)  # fmt: skip


class AirTime(NamedTuple):
    """How long and how often the pontoon is out of the water: zu - w above its static deflection."""

    fraction: float  #: fraction of the time in the air [1]
    events: int  #: number of times it leaves the water
    static_deflection: float  #: the threshold [m]


def static_deflection(vessel: VesselParams) -> float:
    """(ms + mu) g / kp [m]: the pontoon's compression under the vessel's weight (linear pontoon)."""
    return (vessel.ms + vessel.mu) * G / vessel.kp


def contact_threshold(vessel: VesselParams, water: str = "linear", section=None) -> float:
    """Where zu - w leaves the contact [m]: the static deflection (ms + mu) g / kp of the paper's linear
    pontoon, or the draft of the floating one (`wavecat.pontoon.WaterPontoon`) under (ms + mu) g; `section`
    (a `wavecat.hydro.Section`) is the floating pontoon's, by default the gas spring's radius and length."""
    if water == "floating":
        from .gasspring import GasSpringParams
        from .hydro import Section

        if section is None:
            p = GasSpringParams()
            section = Section(p.R, p.L)
        return section.draft((vessel.ms + vessel.mu) * G)
    return static_deflection(vessel)


def air_time(pontoon, threshold: float) -> AirTime:
    """Time in the air and take-offs of a pontoon displacement record zu - w (equally spaced samples).

    The pontoon leaves the water when zu - w exceeds `threshold` (its static deflection: the
    spring force would pull). An event is a sample above the threshold after one at or below it
    (a record that starts in the air counts one).
    """
    if not (math.isfinite(threshold) and threshold > 0):
        raise InvalidValue("threshold", threshold, "a finite number > 0", "m")
    up = np.asarray(pontoon, dtype=float) > threshold
    if up.size == 0:
        return AirTime(math.nan, 0, threshold)
    events = int(up[0]) + int(np.count_nonzero(up[1:] & ~up[:-1]))
    return AirTime(float(np.mean(up)), events, threshold)


VALIDITY_LIMITS = {"contact_ratio": 1.0 / 3.0, "beyond_contact": 0.01, "force_ratio": 1.0 / 3.0, "msi": 100.0,
                   "on_stops": 0.01, "past_stroke": 0.01, "emergence": 0.03, "crest": 9.0}  # fmt: skip
"""Where a sea-state result leaves the model it comes from (see `validity`): each key a field of `Validity`."""

VALIDITY_WORDS = {"contact_ratio": "contact", "beyond_contact": "pulls", "force_ratio": "U > W/3", "msi": "MSI",
               "on_stops": "stops", "past_stroke": "stroke", "emergence": "flights", "crest": "crest"}  # fmt: skip
"""A word for each limit of `VALIDITY_LIMITS`, for a table's cell."""


class Validity(NamedTuple):
    """How far a sea-state result is inside the model that made it (`validity`)."""

    contact_ratio: float  #: RMS(zu - w) / static deflection [1]: a linear contact needs it below 1/3
    beyond_contact: float  #: share of the time past the contact: the spring pulls (linear) or the pontoon flies
    force_ratio: float  #: RMS of the semi-active force / the weight the pontoon carries [1]
    peak_force_ratio: float  #: max |U| / the weight [1]
    msi: float  #: the MSI of the row [%] (Annex D: K_m MSDV, a linear extrapolation: below 100 % by definition)
    unilateral: bool  #: the water model only pushes (flights are modelled, not a fault)
    problems: tuple[str, ...]  #: what is outside `VALIDITY_LIMITS`, in words; () when the row is valid
    on_stops: float = 0.0  #: share of the time the strut is on an end stop (`wavecat.stops`; 0 without stops)
    past_stroke: float = 0.0  #: share of the time the travel is past a stroke the model has no stops at [1]
    emergence: float = math.nan  #: take-offs per cycle of zu - w (the water only pushes; NaN: not measured) [1]
    crest: float = math.nan  #: the crest factor of the Wk-weighted acceleration (NaN: no comfort measured) [1]
    failed: tuple[str, ...] = ()  #: the keys of `VALIDITY_LIMITS` of `problems`, in their order

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def words(self) -> str:
        """The limits that fail, a word each (`VALIDITY_WORDS`): "" when the row is valid."""
        return ", ".join(VALIDITY_WORDS[k] for k in self.failed)

    def as_dict(self) -> dict:
        """The fields for JSON: a figure not measured (NaN) as None, ``problems`` and ``failed`` as lists, and
        ``ok``."""
        plain = {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in self._asdict().items()}
        return {**plain, "problems": list(self.problems), "failed": list(self.failed), "ok": self.ok}


def on_stops_share(stop) -> float:
    """The share of the time a strut is on an end stop: its record `stop` of the stop's force is nonzero there
    (`wavecat.stops`); NaN for an empty record."""
    x = np.asarray(stop, dtype=float)
    return float(np.mean(x != 0.0)) if x.size else math.nan


def emergences_per_cycle(pontoon, threshold: float) -> float:
    """Take-offs per cycle of a pontoon record zu - w: the times it passes `threshold` upwards over the times it
    crosses its own mean upwards (the probability of emergence per encounter of seakeeping; for a narrow-band
    Gaussian record of standard deviation sigma it is exp(-(threshold - mean)^2 / (2 sigma^2)), Rayleigh's crests).
    NaN for a record without a cycle."""
    x = np.asarray(pontoon, dtype=float)
    if x.size < 2:
        return math.nan
    y = x - np.mean(x)
    cycles = int(np.count_nonzero((y[1:] > 0) & (y[:-1] <= 0)))
    up = x > threshold
    takeoffs = int(up[0]) + int(np.count_nonzero(up[1:] & ~up[:-1]))
    return takeoffs / cycles if cycles else math.nan


def validity(pontoon, static_deflection: float, u=None, weight: float = 1.0, msi: float = math.nan,
             unilateral: bool = False, stop=None, force_at: str = "pontoon", *, travel=None,
             stroke: float | None = None, crest: float = math.nan) -> Validity:  # fmt: skip
    """The validity figures of one sea-state run: its pontoon record zu - w [m], the semi-active force U [N].

    - ``contact_ratio`` RMS(zu - w) / static deflection. The paper's pontoon is a linear spring on the
      water: it holds while the pontoon stays in contact, for a Gaussian record while 3 sigma is
      below the static deflection (ratio < 1/3, the rule `wavecat.params.WaveParams` uses; 0.13 % of
      the time past it).
    - ``beyond_contact``: the share of the time zu - w exceeds the static deflection: the linear spring
      is in tension there (the water would pull: outside the model above 1 %), or, with a water
      that only pushes (`unilateral`), the pontoon is in the air (modelled: reported, not a fault).
    - ``emergence`` (a water that only pushes): the take-offs per cycle of zu - w (`emergences_per_cycle`).
      The floating pontoon's flights and re-entries are modelled, but as the whole pontoon at once (one
      wave elevation along its length), its radiation and diffraction linear about its wetted section, its
      slam Wagner's early stage (`wavecat.hydro`). Where more than 3 % of the cycles end in a flight the ride
      is the slams' and the result is outside what that model can say; NORDFORSK 1987 puts a craft's
      slamming limit at the same 3 % of the encounters (below 100 m).
    - ``force_ratio``: RMS(U) / the weight. A pontoon that cannot pull on the water cannot give a
      downward force larger than its load for long; above 1/3 (3 sigma past the weight) the ideal
      actuator of the paper is outside what a pontoon can do. A force in the strut (``force_at="strut"``)
      pushes and pulls between cabin and pontoon: its ratio is reported, and not a limit (the pontoon's
      contact, which it loads, is the two rules above).
    - ``msi``: ISO 2631-1 Annex D's K_m MSDV extrapolates linearly; 100 % or more is outside its range.
    - ``on_stops``: the share of the time the strut is on an end stop (its record `stop` of the stop's
      force, nonzero on a stop; `wavecat.stops`). The suspension of eq (2) is a linear spring and
      damper: where the stops shape the ride it is another suspension, and each contact is a shock in
      the structure. Above 1 % of the time (a choice: a Gaussian travel passes 3 sigma 0.27 % of the
      time, 2.6 sigma 1 %) the row is outside the suspension's model; the stops' forces are modelled.
    - ``past_stroke``: with a `stroke` the model has no stops at (eq 2's suspension: the paper's model, or a
      craft run without its stops), the share of the time the strut's `travel` [m] is past it: the strut
      would be on a stop the run does not have. Above 1 % (the rule of ``on_stops``) the row is outside.
    - ``crest``: the crest factor of the Wk-weighted acceleration (`comfort`). ISO 2631-1 6.2.1: above 9 the
      basic (RMS) method underestimates the shocks: the row's comfort is then the VDV's to read.
    """
    x = np.asarray(pontoon, dtype=float)
    if not (math.isfinite(static_deflection) and static_deflection > 0):
        raise InvalidValue("static_deflection", static_deflection, "a finite number > 0", "m")
    if stroke is not None and not (math.isfinite(stroke) and stroke > 0):
        raise InvalidValue("stroke", stroke, "a finite number > 0, or None (the model has stops)", "m")
    ratio = float(np.sqrt(np.mean(x * x)) / static_deflection) if x.size else math.nan
    beyond = float(np.mean(x > static_deflection)) if x.size else math.nan
    if u is None:
        f_rms = f_peak = 0.0
    else:
        uu = np.asarray(u, dtype=float)
        f_rms = float(np.sqrt(np.mean(uu * uu)) / weight) if uu.size else math.nan
        f_peak = float(np.max(np.abs(uu)) / weight) if uu.size else math.nan
    on = 0.0 if stop is None else on_stops_share(stop)
    past = 0.0
    if stroke is not None and travel is not None:
        t = np.asarray(travel, dtype=float)
        past = float(np.mean(np.abs(t) > stroke)) if t.size else math.nan
    emergence = emergences_per_cycle(x, static_deflection) if unilateral else math.nan
    lim = VALIDITY_LIMITS
    found = []
    if not unilateral and ratio >= lim["contact_ratio"]:
        found.append(("contact_ratio", f"RMS(zu - w) is {ratio:.3g} of the static deflection (a linear contact "
                      "needs < 1/3)"))  # fmt: skip
    if not unilateral and beyond > lim["beyond_contact"]:
        found.append(("beyond_contact", f"the spring pulls the pontoon down {100 * beyond:.1f} % of the time"))
    if unilateral and emergence > lim["emergence"]:
        found.append(("emergence", f"the pontoon takes off in {100 * emergence:.0f} % of its cycles (the model's "
                      "flights and slams are the whole pontoon's at once: < 3 %)"))  # fmt: skip
    if f_rms > lim["force_ratio"] and force_at == "pontoon":
        found.append(("force_ratio", f"RMS U is {f_rms:.3g} of the weight (a pontoon that cannot pull gives < 1/3)"))
    if math.isfinite(msi) and msi >= lim["msi"]:
        found.append(("msi", f"MSI {msi:.0f} % is beyond the Annex D formula's range"))
    if on > lim["on_stops"]:
        found.append(("on_stops", f"the strut is on its end stops {100 * on:.1f} % of the time (a linear "
                      "suspension: < 1 %)"))  # fmt: skip
    if past > lim["past_stroke"]:
        found.append(("past_stroke", f"the strut travels past its stroke of {stroke:.3g} m {100 * past:.1f} % of "
                      "the time, with no stops there (< 1 %)"))  # fmt: skip
    if math.isfinite(crest) and crest > lim["crest"]:
        found.append(("crest", f"the crest factor is {crest:.3g} (ISO 2631-1: above 9 the RMS underestimates the "
                      "shocks: read the VDV)"))  # fmt: skip
    return Validity(ratio, beyond, f_rms, f_peak, float(msi), bool(unilateral), tuple(t for _, t in found), on,
                    past, emergence, float(crest), tuple(k for k, _ in found))  # fmt: skip


class RunningComfort:
    """The measures of `comfort` while a record arrives, sample by sample (the ComfortMeter FMU's physics).

    Each `step` holds the acceleration at its value for a (model-scale) time h: the weighting
    filters advance exactly (`wavecat.iso2631.Weighting.step`) and the doses add the weighted
    acceleration at the step's start times the full-scale step (the left rule of `comfort`, so
    that after n steps the measures equal `comfort` of the n samples, with no transient).

    Parameters
    ----------
    time_scale : float
        Full-scale time per model-scale time (sqrt(lambda); 1 at full scale).
    exposure : float
        Full-scale exposure of the motion sickness incidence [s].
    """

    def __init__(self, time_scale: float = 1.0, exposure: float = EXPOSURE):
        for name, v in (("time_scale", time_scale), ("exposure", exposure)):
            if not (math.isfinite(v) and v > 0):
                raise InvalidValue(name, v, "a finite number > 0")
        self.time_scale, self.exposure = float(time_scale), float(exposure)
        self._wk, self._wf = iso2631.weighting("Wk"), iso2631.weighting("Wf")
        self.reset()

    def reset(self) -> None:
        self.xk, self.xf = self._wk.initial_state(), self._wf.initial_state()
        self.duration = 0.0  #: full-scale time so far [s]
        self.sum_k2 = self.sum_k4 = self.sum_f2 = 0.0  #: integrals of a_Wk², a_Wk⁴, a_Wf² dt
        self.peak_k = 0.0

    @property
    def a_wk(self) -> float:
        """The Wk-weighted acceleration now [m/s²]."""
        return self._wk.output(self.xk)

    @property
    def a_wf(self) -> float:
        """The Wf-weighted acceleration now [m/s²]."""
        return self._wf.output(self.xf)

    def step(self, acc: float, h: float) -> None:
        """Advance by the model-scale time h with the acceleration held at `acc`."""
        hf = h * self.time_scale
        ak, af = self.a_wk, self.a_wf
        self.sum_k2 += ak * ak * hf
        self.sum_k4 += ak**4 * hf
        self.sum_f2 += af * af * hf
        self.peak_k = max(self.peak_k, abs(ak))
        self.duration += hf
        self.xk = self._wk.step(self.xk, acc, hf)
        self.xf = self._wf.step(self.xf, acc, hf)

    def measures(self) -> Comfort:
        """The measures over the time so far (nan before the first step)."""
        if self.duration <= 0:
            return Comfort(*(math.nan,) * 6, 0.0, self.exposure)
        wrms = math.sqrt(self.sum_k2 / self.duration)
        wrms_f = math.sqrt(self.sum_f2 / self.duration)
        crest = self.peak_k / wrms if wrms > 0 else math.nan
        return Comfort(wrms, crest, self.sum_k4**0.25, wrms_f, math.sqrt(self.sum_f2),
                       MSI_KM * wrms_f * math.sqrt(self.exposure), self.duration, self.exposure)  # fmt: skip

    def get_state(self) -> dict:
        return {"xk": self.xk.tolist(), "xf": self.xf.tolist(), "duration": self.duration, "sum_k2": self.sum_k2,
                "sum_k4": self.sum_k4, "sum_f2": self.sum_f2, "peak_k": self.peak_k}  # fmt: skip

    def set_state(self, state: dict) -> None:
        self.xk, self.xf = np.array(state["xk"], dtype=float), np.array(state["xf"], dtype=float)
        for k in ("duration", "sum_k2", "sum_k4", "sum_f2", "peak_k"):
            setattr(self, k, float(state[k]))
