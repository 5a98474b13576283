"""Irregular seas for naval architects: wave spectra, encounter frequency, Froude scale, sea states.

Spectra (one-sided, in angular frequency w [rad/s], S in m²·s/rad), from the significant wave
height Hs and the peak period Tp, wp = 2 pi / Tp:

- **Pierson-Moskowitz** in its two-parameter form (Bretschneider, ITTC 1978, ISSC; DNV-RP-C205
  eq 3.5.3)::

      S_PM(w) = 5/16 Hs² wp⁴ w⁻⁵ exp(-5/4 (w / wp)⁻⁴)

  whose zeroth moment is exactly m0 = Hs² / 16 (substitute u = (wp / w)⁴).
- **JONSWAP** (Hasselmann et al. 1973; DNV-RP-C205 eq 3.5.5)::

      S_J(w) = A_gamma S_PM(w) gamma ** exp(-(w - wp)² / (2 sigma² wp²)),
      sigma = sigma_a (w <= wp), sigma_b (w > wp)

  normalised so that m0 = Hs² / 16 **exactly**: A_gamma is the quadrature of the shape, not
  the approximation 1 - 0.287 ln(gamma) of DNV-RP-C205, which is within 1 % of it for
  1 <= gamma <= 7 (a test checks both). gamma = 1 is Pierson-Moskowitz.

A vessel at speed U and heading chi (180° head seas, 135° bow, 90° beam, 45° quartering, 0°
following) meets a wave component of frequency w at the **encounter frequency**::

    we = w - w² U cos(chi) / g            (deep water, k = w² / g)

Head and bow seas move the energy up in frequency; in following and quartering seas we(w) rises
to a maximum g / (4 U cos chi) at w = g / (2 U cos chi) and falls again, so one encounter
frequency comes from two wave frequencies, and the components slower than the vessel along its
course (phase speed g / w below U cos chi, that is w > g / (U cos chi)) are overtaken by it
(we < 0; the elevation at the pontoon then moves at |we|). The synthesis in `wavecat.waves`
therefore stays in absolute frequency and gives each component its own encounter frequency:
no Jacobian dw/dwe, which is singular at that maximum, is ever needed.

**Froude scale.** The vessel of Table 1 is a model. A sea state and a speed given at full scale
are turned into the model's with the scale factor lambda (lengths / lambda, times and speeds /
sqrt(lambda)): Hs / lambda, Tp / sqrt(lambda), U / sqrt(lambda) (`froude_scale`).
`DEFAULT_SCALE` = 5: the model's pontoon, 2 L = 2.4 m long, stands for a 12 m craft, the middle of
the 6-15 m the paper names for these vessels (section 1). docs/seas.md says more.

**Sea states.** `SEA_STATES`: sea state codes 2-6 of the open North Atlantic with the mean
significant wave height of each code's range and its most probable modal (peak) period, from
NATO STANAG 4154 (Ed. 3, 2000, Table 1), after Lee and Bales (1984).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import scipy.integrate

from .params import G, InvalidValue

__all__ = [
    "G",
    "DEFAULT_SCALE",
    "time_scale",
    "HEADINGS",
    "SeaState",
    "SEA_STATES",
    "sea_state",
    "pierson_moskowitz",
    "jonswap",
    "jonswap_normalisation",
    "encounter_frequency",
    "froude_scale",
    "KNOT",
]

KNOT = 1852.0 / 3600.0
"""One knot [m/s]."""
DEFAULT_SCALE = 5.0
"""Froude scale factor lambda of the Table 1 vessel (full-scale length / model length)."""
HEADINGS = {"head": 180.0, "bow": 135.0, "beam": 90.0, "quartering": 45.0, "following": 0.0}
"""Named headings chi [deg]: the direction the waves come from relative to the bow is 180° - chi."""


class SeaState(NamedTuple):
    """One sea state code at full scale."""

    code: int
    name: str  #: the WMO sea state name
    description: str
    Hs: float  #: significant wave height [m] (mean of the code's range)
    Tp: float  #: most probable modal (peak) period [s]


SEA_STATES: dict[int, SeaState] = {
    s.code: s
    for s in (
        SeaState(2, "smooth", "smooth (wavelets), Hs 0.1-0.5 m", 0.3, 7.5),
        SeaState(3, "slight", "slight, Hs 0.5-1.25 m", 0.88, 7.5),
        SeaState(4, "moderate", "moderate, Hs 1.25-2.5 m", 1.88, 8.8),
        SeaState(5, "rough", "rough, Hs 2.5-4 m", 3.25, 9.7),
        SeaState(6, "very rough", "very rough, Hs 4-6 m", 5.0, 12.4),
    )
}
"""Sea state codes 2-6, open ocean North Atlantic (NATO STANAG 4154, after Lee and Bales 1984)."""


def sea_state(code: int | str) -> SeaState:
    """The sea state by code (4, "4", "ss4") or name ("moderate"); `InvalidValue` naming the known ones otherwise."""
    if isinstance(code, str):
        text = code.strip().lower()
        by_name = {s.name: s for s in SEA_STATES.values()}
        if text in by_name:
            return by_name[text]
        text = text.removeprefix("ss")
    else:
        text = code
    try:
        if isinstance(text, bool) or float(text) != int(float(text)):
            raise ValueError
        return SEA_STATES[int(float(text))]
    except (KeyError, TypeError, ValueError):
        known = ", ".join(f"{c} ({s.name})" for c, s in SEA_STATES.items())
        raise InvalidValue("sea state", code, f"one of {known}") from None


def _check(name: str, value: float, unit: str, lo: float = 0.0) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > lo):
        raise InvalidValue(name, value, f"a finite number > {lo:g}", unit)
    return v


def pierson_moskowitz(w, Hs: float, Tp: float) -> np.ndarray:
    """Two-parameter Pierson-Moskowitz spectrum S(w) [m² s/rad] at angular frequencies w [rad/s]."""
    Hs, Tp = _check("Hs", Hs, "m"), _check("Tp", Tp, "s")
    w = np.asarray(w, dtype=float)
    wp = 2.0 * math.pi / Tp
    out = np.zeros_like(w)
    pos = w > 0
    r = wp / w[pos]
    out[pos] = 5.0 / 16.0 * Hs**2 / wp * r**5 * np.exp(-1.25 * r**4)
    return out


def _shape(w, Tp: float, gamma: float, sigma_a: float, sigma_b: float) -> np.ndarray:
    """JONSWAP of Hs = 1 without normalisation: S_PM(w; Hs=1) gamma ** exp(...)."""
    wp = 2.0 * math.pi / Tp
    w = np.asarray(w, dtype=float)
    sigma = np.where(w <= wp, sigma_a, sigma_b)
    return pierson_moskowitz(w, 1.0, Tp) * gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))


@functools.lru_cache(maxsize=64)
def jonswap_normalisation(gamma: float, sigma_a: float = 0.07, sigma_b: float = 0.09) -> float:
    """A_gamma such that the JONSWAP spectrum has m0 = Hs² / 16 exactly (independent of Tp)."""
    _check("gamma", gamma, "", 0.0)
    if gamma < 1.0:
        raise InvalidValue("gamma", gamma, "a finite number >= 1 (1: Pierson-Moskowitz)")
    _check("sigma_a", sigma_a, ""), _check("sigma_b", sigma_b, "")
    if gamma == 1.0:
        return 1.0
    Tp = 2.0 * math.pi  # wp = 1: the shape in w / wp
    m0, _ = scipy.integrate.quad(lambda w: float(_shape(np.array([w]), Tp, gamma, sigma_a, sigma_b)[0]), 0.0,
                                 np.inf, points=None, limit=200, epsabs=0.0, epsrel=1e-12)  # fmt: skip
    return (1.0 / 16.0) / m0


def jonswap(w, Hs: float, Tp: float, gamma: float = 3.3, sigma_a: float = 0.07, sigma_b: float = 0.09) -> np.ndarray:
    """JONSWAP spectrum S(w) [m² s/rad], normalised to m0 = Hs² / 16 (gamma = 1: Pierson-Moskowitz)."""
    Hs, Tp = _check("Hs", Hs, "m"), _check("Tp", Tp, "s")
    return (
        Hs**2
        * jonswap_normalisation(float(gamma), float(sigma_a), float(sigma_b))
        * _shape(w, Tp, gamma, sigma_a, sigma_b)
    )


def encounter_frequency(w, speed: float, heading_deg: float) -> np.ndarray:
    """we = w - w² U cos(chi) / g [rad/s], signed: negative where the vessel overtakes the component (its
    phase speed g / w below U cos chi)."""
    w = np.asarray(w, dtype=float)
    return w - w**2 * float(speed) * math.cos(math.radians(float(heading_deg))) / G


def froude_scale(Hs: float, Tp: float, speed: float, scale: float) -> tuple[float, float, float]:
    """(Hs, Tp, U) at model scale from full scale: Hs / lambda, Tp / sqrt(lambda), U / sqrt(lambda)."""
    lam = _check("scale", scale, "")
    return Hs / lam, Tp / math.sqrt(lam), speed / math.sqrt(lam)


def time_scale(scale: float) -> float:
    """Full-scale time per model-scale time under Froude scale lambda: sqrt(lambda)."""
    return math.sqrt(_check("scale", scale, ""))
