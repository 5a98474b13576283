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
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np

from .analysis import RmsResult
from .plant import OUTPUTS

__all__ = ["Indicator", "INDICATORS", "EQ19", "indicator", "series", "rms"]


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


def indicator(key: str) -> Indicator:
    """The indicator `key`; ValueError naming the known keys otherwise."""
    try:
        return INDICATORS[key]
    except KeyError:
        raise ValueError(f"unknown indicator {key!r}: must be one of {', '.join(INDICATORS)}") from None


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
    keep = s["time"] >= transient if "time" in s else slice(None)
    with np.errstate(over="ignore", invalid="ignore"):
        return RmsResult(*(float(np.sqrt(np.mean(s[k][keep] ** 2))) for k in RmsResult._fields))
