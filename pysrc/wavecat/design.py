"""What a controller for a real craft is designed against: its force budget and its struts' stroke.

Eq (21) asks a candidate to reduce every indicator below the passive suspension's. That is the paper's
reading, and it suits the paper's model: a linear suspension with no stroke, whose passive travel is
small. A craft has an actuator of a given size and struts of a given stroke, and its passive suspension
may already ride its end stops (the 12 m craft of `wavecat.craft` does, in its design sea): a
controller that must beat that travel is asked the wrong thing, and one that is asked nothing about
its force has none to spend. `CONSTRAINTS`:

- ``eq21``: eq (21), the paper's (every RMS ratio below 1).
- ``craft``: the craft's design limits (`DesignLimits`), in place of eq (21):

  - **the force budget**: RMS U <= ``force_budget`` W (`wavecat.craft.Craft.force_budget`, a third of the
    weight on the pontoon by default), wherever the force acts;
  - **the stroke**: the struts on their end stops at most ``on_stops`` of the time (1 %, the rule of
    `wavecat.indicators.validity`). A co-simulation measures that share on the stops' force record; the
    linear model (no stops) estimates it from the RMS travel of its Gaussian response,
    ``2 Q(stroke / RMS travel)`` (`gaussian_on_stops`; 1 % at RMS travel = stroke / 2.576).

  The pontoon's motion relative to the water is not limited: on the floating water its flights are
  modelled (`wavecat.pontoon.WaterPontoon`), and the time in the air is reported beside the result.

`record_comfort` gives the ISO 2631-1 weighted RMS of the cabin acceleration of the linear model in a
sea record, exactly (the comfort objectives of the analytic fitness, `wavecat.tuning.AnalyticFitness`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import iso2631
from .analysis import Constraint, RmsResult, record_response
from .indicators import VALIDITY_LIMITS
from .params import InvalidValue
from .plant import PlantModel

__all__ = ["CONSTRAINTS", "DesignLimits", "craft_limits", "gaussian_on_stops", "record_comfort"]

CONSTRAINTS = ("eq21", "craft")
"""The constraints a tuning run holds its candidates to (see the module)."""


def gaussian_on_stops(travel_rms: float, stroke: float) -> float:
    """The share of the time a zero-mean Gaussian travel of RMS `travel_rms` [m] is beyond +-`stroke` [m]:
    2 Q(stroke / travel_rms), Q the standard normal's tail."""
    if not (math.isfinite(stroke) and stroke > 0):
        raise InvalidValue("stroke", stroke, "a finite number > 0", "m")
    if not travel_rms >= 0:  # a NaN too
        raise InvalidValue("travel_rms", travel_rms, "a number >= 0", "m")
    return 0.0 if travel_rms == 0 else math.erfc(stroke / travel_rms / math.sqrt(2.0))  # 2 Q(x) = erfc(x / sqrt 2)


class DesignLimits(NamedTuple):
    """A craft's design limits (``constraints = "craft"``, see the module)."""

    force_rms: float  #: the largest RMS control force [N]: the budget
    stroke: float  #: each strut's travel to its end stops [m]
    on_stops: float = VALIDITY_LIMITS["on_stops"]  #: the largest share of the time on the end stops [1]

    def constraints(self, rms: RmsResult, on_stops: float | None = None) -> tuple[Constraint, Constraint]:
        """The candidate's two constraints: its RMS U, and its share of the time on the stops (measured, or
        from its RMS travel when `on_stops` is None: `gaussian_on_stops`)."""
        on = gaussian_on_stops(rms.travel, self.stroke) if on_stops is None else float(on_stops)
        return (Constraint("RMS U [N]", float(rms.U), self.force_rms),
                Constraint("time on the end stops [1]", on, self.on_stops))  # fmt: skip


def craft_limits(craft, force_budget: float | None = None) -> DesignLimits:
    """The design limits of a `wavecat.craft.Craft`: RMS U <= force_budget W (default the craft's own budget),
    the stroke of its struts."""
    budget = craft.force_budget if force_budget is None else float(force_budget)
    if not (math.isfinite(budget) and budget > 0):
        raise InvalidValue("force_budget", force_budget, "a finite number > 0", "W")
    return DesignLimits(budget * craft.weight, float(craft.stroke))


def record_comfort(plant: PlantModel, omega, amplitude, K: np.ndarray | None = None, time_scale: float = 1.0,
                   response: np.ndarray | None = None) -> tuple[float, float]:  # fmt: skip
    """(Wk-, Wf-weighted RMS) of the cabin acceleration [m/s²] of the linear model in the record of
    `wavecat.analysis.record_rms` (encounter frequencies `omega` at model scale, `amplitude`).

    Each component's acceleration is weighted by the filter's gain at its full-scale frequency
    omega / (2 pi time_scale) (Froude: accelerations are the same at both scales); the weighted mean
    squares add as the unweighted ones do. Exact for the linear model, as `record_rms`; the ratios of
    two suspensions on one record are those of ISO 2631-1's a_w and (over one duration) MSDV. `response`:
    the loop's `record_response` at `omega`, when the caller has it already.
    """
    if not (math.isfinite(time_scale) and time_scale > 0):
        raise InvalidValue("time_scale", time_scale, "a finite number > 0")
    w = np.abs(np.asarray(omega, dtype=float)).reshape(-1)
    a = np.asarray(amplitude, dtype=float).reshape(-1)
    acc = np.abs((record_response(plant, w, K) if response is None else response)[:, 0])
    f_full = w / (2.0 * math.pi * time_scale)
    return tuple(float(np.sqrt((a**2 / 2.0 * (iso2631.weighting(name).response(f_full) * acc) ** 2).sum()))
                 for name in ("Wk", "Wf"))  # fmt: skip
