"""A real wave-adaptive craft at full scale: the quarter vessel of a 12 m WAM-V-class catamaran.

Table 1 is a model (a 2.4 m pontoon, 49.5 kg per quarter); met by a sea state it needs a Froude
scale, and at any scale its suspension and pontoon modes sit inside the head-sea encounter band
(docs/seas.md). `Craft` is the other way: a craft given at full scale, by the figures a naval
architect would look up, and the quarter-vessel parameters of eq (2) derived from them.

The derivation (`Craft.vessel`, every step a stated rule; docs/seas.md "A real craft"):

1. **Pontoon.** Two inflatable pontoons of `length`, circular, of `radius`; the quarter vessel
   stands on half of one (length / 2), as Table 1's "half pontoon" does.
2. **Load.** The quarter vessel's weight W is what half a pontoon carries at the `draft`
   (Archimedes, `wavecat.hydro.Section`): the craft is defined by its waterline, not by a mass
   guessed apart from it. Its mass is 4 W / g.
3. **Mass split.** ms = sprung_share W / g (cabin, payload, superstructure on the suspension),
   mu the rest (pontoon, engines on their pods, fuel in the pontoons).
4. **Water.** The paper's pontoon stiffness kp is the water's hydrostatic stiffness at the draft,
   rho g (length / 2) times the waterline width: the linear pontoon and the floating one
   (`wavecat.pontoon.WaterPontoon`) agree for small motions.
5. **Suspension.** ks puts the lower (suspension) mode of the undamped two-mass system of eq (2)
   at `suspension_hz` (0.4 Hz: far below Table 1's modes, just above the encounter peak of sea
   states 3-5 met head on at 30 kn, 0.21-0.31 Hz; docs/seas.md); bs gives that mode the damping ratio
   `suspension_zeta` (of the suspension alone, 2 zeta sqrt(ks ms)). The static load of the
   suspension is carried by its preload (a gas strut or a levelling spring), not by ks: a 0.4 Hz
   linear spring would sag g / (2 pi f)^2 = 1.55 m.
6. **Stroke.** Each strut travels `stroke` either way from its static position (the pontoon's
   radius: a stroke of the pontoon's diameter in all) before it meets an end stop of `stop_ratio`
   times ks with the damping ratio `stop_zeta` on ms (`end_stops`, `wavecat.stops`).
7. **Control.** The LQR keeps the paper's weights e (on its design sea, eq 3) and gets the control
   weight R for a force budget: the R at which it asks for RMS U = `force_budget` W (a third of the
   weight, the validity limit of `wavecat.indicators.validity`: a pontoon that cannot pull on the
   water cannot give more for long) in the design sea, sea state `design_state` met head on at
   `design_speed_kn`, wave seed 1, by the linear model (`wavecat.analysis.record_rms`). The paper's
   R = 0.01 1/N², even scaled by the weight, would ask this craft for 4.3 W RMS there.

`WAMV_12M`, the preset ``wamv-12m``, takes its proportions from the two WAM-V craft with published
figures: the pontoon radius from the 16 ft WAM-V's pontoon (4.9 m long, radius 0.213 m: the
model of the Virtual RobotX simulator, osrf/vrx ``wamv_gazebo``) and the draft from Proteus, the
100 ft WAM-V (draft 8 in forward and 16 in aft at half load, 6 t, Professional Mariner 2007),
both as ratios to the length, at 12 m. No 12 m WAM-V publishes its masses or its suspension's
stiffness and damping: the mass split is Table 1's (ms / (ms + mu) = 0.273), and the suspension
is chosen for its mode (0.4 Hz, the middle of the 0.3-0.5 Hz of wave-adaptive craft) and damping
ratio (0.3, the least passive acceleration at 0.4 Hz in the design sea). Those, the stroke and its
stops (no wave-adaptive craft publishes its struts' stroke either), and the force budget of the LQR
are choices, and docs/seas.md says so.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .params import G, Interval, LqrWeights, Scenario, Validated, VesselParams, WaveParams, param

__all__ = ["Craft", "WAMV_12M", "CRAFTS", "get_craft", "suspension_mode"]

_UNIT = Interval(0.0, 1.0, False, False)


@dataclass(frozen=True)
class Craft(Validated):
    """A wave-adaptive catamaran at full scale (see the module docstring for the derivation)."""

    length: float = param(12.0, "m", "length of each pontoon (the craft's length)")
    radius: float = param(0.213 * 12.0 / 4.9, "m", "radius of the pontoons' circular section")
    draft: float = param(0.01 * 12.0, "m", "draft of the pontoons at the load (Proteus: 0.01 of the length)")
    sprung_share: float = param(13.5 / 49.5, "1", "share of the mass on the suspension, ms / (ms + mu)", _UNIT)
    suspension_hz: float = param(0.4, "Hz", "the suspension (lower) mode of the undamped quarter vessel")
    suspension_zeta: float = param(0.3, "1", "damping ratio of the suspension, bs / (2 sqrt(ks ms))", _UNIT)
    rho: float = param(1025.0, "kg/m3", "density of the water")
    force_budget: float = param(1.0 / 3.0, "1", "RMS U / W the LQR asks for in the design sea (sets R)", _UNIT)
    design_state: float = param(4.0, "1", "sea state code of the design sea (sets R)", Interval(2.0, 6.0, True, True))
    design_speed_kn: float = param(30.0, "kn", "speed of the design sea, head on (sets R)")
    stroke: float = param(0.213 * 12.0 / 4.9, "m", "each strut's travel from its static position to either end "
                          "stop (the pontoon's radius: a stroke of the pontoon's diameter in all)")  # fmt: skip
    stop_ratio: float = param(10.0, "1", "an end stop's stiffness over the strut's ks")
    stop_zeta: float = param(0.5, "1", "an end stop's damping ratio on the cabin's share ms, b / (2 sqrt(k ms))",
                             Interval(0.0, 1.0, True, False))  # fmt: skip

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.draft < 2.0 * self.radius:
            raise ValueError(f"draft = {self.draft!r} m is invalid: a pontoon of radius {self.radius!r} m sinks "
                             f"at a draft of 2 R = {2 * self.radius!r} m")  # fmt: skip

    @property
    def half_length(self) -> float:
        """The length of pontoon the quarter vessel stands on [m]."""
        return self.length / 2.0

    def section(self):
        """The half pontoon as a `wavecat.hydro.Section` (radius, half length, water)."""
        from .hydro import Section

        return Section(self.radius, self.half_length, self.rho)

    @property
    def weight(self) -> float:
        """W: what half a pontoon carries at the draft [N] (the quarter vessel's weight)."""
        return float(self.section().buoyancy(self.draft))

    @property
    def mass(self) -> float:
        """The craft's mass, 4 W / g [kg]."""
        return 4.0 * self.weight / G

    @property
    def water_stiffness(self) -> float:
        """kp: the hydrostatic stiffness of half a pontoon at the draft [N/m]."""
        return float(self.section().stiffness(self.draft))

    def vessel(self) -> VesselParams:
        """The quarter vessel of eq (2) (ms, mu, ks, bs, kp) of this craft."""
        m = self.weight / G
        ms, mu, kp = self.sprung_share * m, (1.0 - self.sprung_share) * m, self.water_stiffness
        target = 2.0 * math.pi * self.suspension_hz
        top = ms * target**2 * (1.0 + 1e3)  # the suspension mode tends to sqrt(kp ms mu ...) as ks grows: bracket
        if suspension_mode(ms, mu, top, kp) <= target:
            raise ValueError(f"suspension_hz = {self.suspension_hz!r} Hz is out of reach: the pontoon's water "
                             f"stiffness holds the suspension mode below it")  # fmt: skip
        ks = scipy.optimize.brentq(lambda k: suspension_mode(ms, mu, k, kp) - target, 1e-9 * top, top, xtol=1e-12,
                                   rtol=1e-14)  # fmt: skip
        bs = 2.0 * self.suspension_zeta * math.sqrt(ks * ms)
        return VesselParams(ms=ms, mu=mu, ks=ks, bs=bs, kp=kp)

    def end_stops(self):
        """The struts' stroke and end stops (`wavecat.stops.EndStops.for_strut`: `stroke`, `stop_ratio` ks,
        `stop_zeta` on ms)."""
        from .stops import EndStops

        v = self.vessel()
        return EndStops.for_strut(self.stroke, v.ks, v.ms, self.stop_ratio, self.stop_zeta)

    def design_sea(self):
        """The sea that sets R: sea state `design_state` head on at `design_speed_kn`, full scale, on the half
        pontoon (a `wavecat.waves.SpectralSea`)."""
        from .spectra import KNOT
        from .waves import SpectralSea

        return SpectralSea.from_sea_state(int(self.design_state), speed=self.design_speed_kn * KNOT, heading=180.0,
                                          scale=1.0, length=self.half_length)  # fmt: skip

    def control_weight(self, e: tuple[float, float, float] | None = None) -> float:
        """R [1/N²] at which the LQR of weights e (default: the paper's) asks for RMS U = force_budget W in the
        design sea (the linear model, wave seed 1)."""
        return _control_weight(self, LqrWeights().e if e is None else tuple(float(x) for x in e))

    def scenario(self, name: str = "custom", weights: tuple[float, float, float] | None = None) -> Scenario:
        """The craft's scenario `name`: its vessel, the paper's wave of eq (3) (the LQR's design model) and the
        LQR weights e (default: the paper's) with the R of the force budget."""
        e = LqrWeights().e if weights is None else weights
        w = LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=self.control_weight(e))
        return Scenario(self.vessel(), WaveParams(), w, name=name)


@functools.lru_cache(maxsize=32)
def _control_weight(craft: Craft, e: tuple[float, float, float]) -> float:
    from .analysis import record_rms
    from .lqr import lqr_gain
    from .plant import state_space

    plant = state_space(craft.vessel(), WaveParams())
    _, w_e, amplitude, _ = craft.design_sea().components_of(1)
    target = craft.force_budget * craft.weight

    def excess(log_r: float) -> float:
        K = lqr_gain(plant, LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=10.0**log_r))
        return math.log(record_rms(plant, w_e, amplitude, K).U / target)

    lo, hi = -12.0, 6.0  # RMS U falls as R grows
    if not excess(lo) > 0.0 > excess(hi):
        raise ValueError(f"no R in [1e{lo:g}, 1e{hi:g}] 1/N² gives RMS U = {craft.force_budget:g} W in the design sea")
    return float(10.0 ** scipy.optimize.brentq(excess, lo, hi, xtol=1e-12))


def suspension_mode(ms: float, mu: float, ks: float, kp: float) -> float:
    """The lower natural angular frequency [rad/s] of the undamped two-mass system of eq (2)."""
    M = np.diag([ms, mu])
    K = np.array([[ks, -ks], [-ks, ks + kp]])
    return float(math.sqrt(min(np.linalg.eigvals(np.linalg.solve(M, K)).real)))


WAMV_12M = Craft()
"""A 12 m WAM-V-class craft (see the module docstring for its sources and choices)."""

CRAFTS: dict[str, Craft] = {"wamv-12m": WAMV_12M}
"""The full-scale craft by preset name (`wavecat.presets.PRESETS` holds their scenarios)."""


def get_craft(name: str) -> Craft | None:
    """The full-scale craft of preset `name`, or None for a model-scale preset (the paper's)."""
    return CRAFTS.get(name)
