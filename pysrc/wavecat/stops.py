"""The suspension's stroke: an end stop at either end of every strut's travel (not in the paper).

Eq (2)'s suspension is a linear spring and damper with no end: at sea a 12 m craft's strut would
travel 0.3-0.9 m RMS in head seas (README), with peaks three times that. A real strut has a stroke;
past it the strut meets its stop. `EndStops` is that stop, the same at every strut::

    s = travel (cabin minus pontoon mass, from the static position), s' its rate
    f = 0                              |s| <= stroke
    f = -k (s - stroke) - b s'         s > stroke   (extended past the upper stop)
    f = -k (s + stroke) - b s'         s < -stroke  (compressed past the lower stop)

f acts on the cabin at the strut, -f on the pontoon mass. The static position is mid-stroke (the
strut's preload carries the static load, `wavecat.craft`), so the stroke is the same either way.

How it is integrated (`wavecat.plant.VesselIntegrator`, `wavecat.vessel_body.VesselBodyIntegrator`,
both through `EndStops.step`): on a stop, the stop is one more linear spring and damper in
parallel with the strut, with the constant force k sigma stroke (sigma = +1, -1), and a step on
fixed regimes is exact (ZOH). A step whose end finds a strut in another regime than its start is
split where that strut's travel crossed its boundary (linear interpolation of the travel over the
step), and the rest taken on the new regime. The contacts are so located to second order in the
step: over 21 contacts and releases of Table 1's strut ringing between stops 20 mm apart, the cabin
stays within 2 um of an event-located solution at 2 ms steps (tests/physics/test_stops.py); without
the split (a stop acting up to a step late) it was 1.7 mm. A split step's parts are not cached
(one matrix exponential each, at each contact and release).

The paper's vessel has no stops (None: eq 2 as printed). A full-scale craft states its stroke and
its stops by rules (`wavecat.craft.Craft.end_stops`, docs/seas.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import NONNEGATIVE, Validated, param

__all__ = ["EndStops"]


@dataclass(frozen=True)
class EndStops(Validated):
    """An end stop at +-`stroke` of every strut's travel (see the module docstring).

    Defaults: the rule of `for_strut` on Table 1's strut (a stroke of the model pontoon's radius,
    0.25 m; 10 ks; damping ratio 0.5 on ms). The paper's vessel itself has no stops.
    """

    stroke: float = param(0.25, "m", "travel from the static position to either end stop")
    stiffness: float = param(10.0 * 4500.0, "N/m", "stiffness of an end stop, in parallel with the strut on it")
    damping: float = param(math.sqrt(10.0 * 4500.0 * 13.5), "N.s/m", "damping of an end stop, in parallel with "
                           "the strut on it", NONNEGATIVE)  # fmt: skip

    @classmethod
    def for_strut(cls, stroke: float, ks: float, ms: float, ratio: float = 10.0, zeta: float = 0.5) -> EndStops:
        """The stops of the stated rule: stiffness `ratio` ks, damping ratio `zeta` on the cabin's share ms,
        b = 2 zeta sqrt(k ms) (docs/seas.md, "The strut's stroke")."""
        k = ratio * ks
        return cls(stroke=stroke, stiffness=k, damping=2.0 * zeta * math.sqrt(k * ms))

    def regime(self, travel: float) -> int:
        """The stop a strut is on: +1 (past the upper), -1 (past the lower), 0 (free), from its travel [m]."""
        return 1 if travel > self.stroke else (-1 if travel < -self.stroke else 0)

    def crossing(self, before: float, after: float, was: int, now: int, h: float) -> float:
        """When within a step of h the travel crossed the boundary between regimes `was` and `now` [s from the
        step's start]: the boundary (a contact: now's stop; a release: was's) by linear interpolation of the
        travel from `before` to `after`."""
        level = (now if was == 0 else was) * self.stroke
        return h * (before - level) / (before - after) if before != after else h

    def step(self, x, h: float, advance, travel):
        """Advance the state x by h with the struts on their stops, a contact or release located within the step.

        `advance(x, h, regimes, cache)` is the integrator's exact step with the struts held on `regimes`
        (`cache`: whether its matrices may be kept, false for the parts of a split step); `travel(x)` the struts'
        travel. The step is taken on the regimes of its start; where a strut's regime at its end differs, the step
        is split where the first such strut's travel crosses its boundary (`crossing`; the struts that cross
        within 1e-9 h of it, as a symmetric vessel's do, switch with it), and the rest taken on the new regimes,
        as often as the struts keep crossing (at most twice per strut).
        """
        s0 = travel(x)
        regimes = self.regimes(s0)
        end = advance(x, h, regimes, True)
        left = h
        for _ in range(2 * len(regimes)):
            s1 = travel(end)
            after = self.regimes(s1)
            if after == regimes:
                break
            times = [self.crossing(float(s0[i]), float(s1[i]), b, a, left)
                     for i, (b, a) in enumerate(zip(regimes, after, strict=True)) if a != b]  # fmt: skip
            tau = min(times)
            if not 0.0 < tau < left:
                break
            changed = [i for i, (b, a) in enumerate(zip(regimes, after, strict=True)) if a != b]
            switch = {i for i, t in zip(changed, times, strict=True) if t <= tau + 1e-9 * h}
            x = advance(x, tau, regimes, False)
            regimes = tuple(after[i] if i in switch else r for i, r in enumerate(regimes))
            left -= tau
            s0 = travel(x)
            end = advance(x, left, regimes, False)
        return end

    def regimes(self, travel) -> tuple[int, ...]:
        """`regime` of every strut."""
        return tuple(self.regime(v) for v in np.asarray(travel, dtype=float).reshape(-1).tolist())

    def forces(self, travel, rate) -> np.ndarray:
        """The stops' forces on the cabin [N], one per strut, from the travel [m] and its rate [m/s] now."""
        s = np.asarray(travel, dtype=float).reshape(-1)
        v = np.asarray(rate, dtype=float).reshape(-1)
        sigma = np.array(self.regimes(s), dtype=float)
        return np.where(sigma != 0.0, -self.stiffness * (s - sigma * self.stroke) - self.damping * v, 0.0)
