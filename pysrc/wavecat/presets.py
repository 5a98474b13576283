"""Named scenario presets, and the fit that produced `paper-reported`.

- ``paper-as-printed``: Table 1, the default wave (`WaveParams`), the GA optimum of section 5
  (e1, e2, e3) = (951632.4648260964, 6.581172322675923, 15.251) and the printed R = 0.01.
  It gives reductions near 67 / 67 / 41 %, not the reported 85.82 / 85.03 / 24.42 %.
- ``paper-reported``: the same, with the control weight R and the wave cut-off f0 that reproduce
  the reported reductions, found by `fit_reported` (least squares of the three reductions in
  log R and log f0; the result, rounded to four significant digits, is stored here).
- ``wamv-12m``: not the paper's: a 12 m WAM-V-class craft at full scale (`wavecat.craft.WAMV_12M`:
  its quarter vessel derived from published proportions, its suspension mode at 0.4 Hz), the
  paper's wave model of eq (3) as the LQR's design sea, the paper's e and R scaled to its weight.

See docs/paper-notes.md for the derivation and the other readings.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import scipy.optimize

from .analysis import analyze
from .craft import WAMV_12M
from .params import LqrWeights, Scenario, VesselParams, WaveParams

__all__ = ["DEFAULT_PRESET", "REPORTED_REDUCTION_PCT", "REPORTED_FITNESS", "PRESETS", "PAPER_PRESETS", "TUNED_WEIGHTS",
           "get_preset", "fit_reported", "FitResult"]  # fmt: skip

DEFAULT_PRESET = "paper-as-printed"
"""The scenario every command and study takes unless told otherwise: Table 1 and eq (3) as printed."""

REPORTED_REDUCTION_PCT = {"acc": 85.82, "travel": 85.03, "pontoon": 24.42}
"""Section 5 / Conclusions: RMS reductions of the GA-tuned LQR vs the passive suspension [%]."""

REPORTED_FITNESS = 1.04732
"""Section 5: fitness (19) of the optimum at generation 20."""

PRESETS: dict[str, Scenario] = {
    "paper-as-printed": Scenario(VesselParams(), WaveParams(), LqrWeights(), name="paper-as-printed"),
    "paper-reported": Scenario(VesselParams(), WaveParams(f0=0.03364), LqrWeights(R=9.258e-4), name="paper-reported"),
    "wamv-12m": WAMV_12M.scenario("wamv-12m"),
}

PAPER_PRESETS = (DEFAULT_PRESET, "paper-reported")
"""The presets of the paper's model (Table 1): what the tables that set the project beside the paper iterate."""


TUNED_WEIGHTS: dict[str, tuple[float, float, float]] = {
    "paper-as-printed": (891922.6987179018, 826743.2615688109, 328.0827936173391),
    "paper-reported": (191917.62067603093, 369960.02558826975, 41.3187345143551),
}
"""The project's optimum (e1, e2, e3) of each preset: the GA of Table 2 over co-simulations of the FMUs
(``wavecat optimize --preset P``: linear space, seed 0, 5 ms / 10 ms steps, 50 s per candidate), which
`make run` reproduces exactly; docs/ga.md gives their exact fitness and reductions."""


def get_preset(name: str) -> Scenario:
    """The preset scenario `name`; ValueError naming the known presets otherwise."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}: must be one of {', '.join(PRESETS)}") from None


class FitResult(NamedTuple):
    """Result of `fit_reported`."""

    R: float  #: control weight
    f0: float  #: wave cut-off frequency [Hz]
    reduction_pct: dict[str, float]  #: reductions at (R, f0)
    max_abs_error_pp: float  #: largest |reduction - reported| [percentage points]


def fit_reported(
    base: Scenario | None = None,
    target: dict[str, float] | None = None,
    start: tuple[float, float] = (1e-3, 0.03),
) -> FitResult:
    """Find (R, f0) whose LQR reductions match the reported ones (least squares).

    Parameters
    ----------
    base : Scenario, optional
        Everything but R and f0 (default: `paper-as-printed`).
    target : dict, optional
        Reductions to match [%] (default `REPORTED_REDUCTION_PCT`).
    start : (R, f0)
        Starting point of the search.
    """
    sc = base if base is not None else PRESETS[DEFAULT_PRESET]
    tgt = target if target is not None else REPORTED_REDUCTION_PCT
    keys = tuple(REPORTED_REDUCTION_PCT)
    t = np.array([tgt[k] for k in keys])

    def residual(p: np.ndarray) -> np.ndarray:
        red = analyze(sc.replace(R=10.0 ** p[0], f0=10.0 ** p[1])).reduction_pct
        return np.array([red[k] for k in keys]) - t

    sol = scipy.optimize.least_squares(residual, np.log10(start), xtol=1e-12, ftol=1e-12)
    R, f0 = 10.0**sol.x
    red = analyze(sc.replace(R=R, f0=f0)).reduction_pct
    err = max(abs(red[k] - tgt[k]) for k in keys)
    return FitResult(float(R), float(f0), red, float(err if math.isfinite(err) else math.inf))
