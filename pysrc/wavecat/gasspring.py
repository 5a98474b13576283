"""Section 3: the inflatable pontoon as a gas spring, eqs (5)-(13) and assumptions (1)-(4).

Cross-section (Figures 6-7). An undeformed circle of radius R; on top the rigid sky, a circular
saddle of chord a (central angle alpha, a = 2 R sin(alpha / 2)) that the fabric fits closely;
below, the wave-action surface, a plane that has moved up by the compression x and flattened
the bottom over a length b. Between them two free side arcs. Assumptions: the perimeter and the
length L are constant (1), only the cylindrical section counts (2), the free side arcs keep the
radius R (3), and the gas is isothermal (4).

Geometry. With beta = b / R, the perimeter R alpha + 2 R theta + b = 2 pi R gives eq (5)::

    theta = (2 pi - alpha - beta) / 2                                                  (5)

and the height from the saddle chord to the flat is eq (6) (the printed root covers "+ R - x";
it belongs to the first two terms only)::

    h = sqrt(R^2 - (a/2)^2) + R - x                                                    (6)

The printed eqs (7)-(8) take beta as the angle of the arc that a plane at depth x cuts off the
*undeformed* circle, beta = 2 arccos((R - x) / R), and b = R beta (its arc length, laid flat).
With those, the side arcs of radius R and angle theta do not reach the ends of the flat: the
section does not close. ``geometry="closed"`` (default) keeps eq (5), eq (6) and the radius R of
the side arcs and instead solves for the b that closes the section: the chord of each side arc,
from the saddle end P = (a/2, R cos(alpha/2)) to the flat end Q = (b/2, x - R), must equal
2 R sin(theta / 2)::

    (a/2 - b/2)^2 + h^2 = 4 R^2 sin^2(theta / 2),   theta = pi - alpha/2 - b / (2R)     (7')

``geometry="paper"`` uses the printed eqs (7)-(8). Both give b ~ 2 sqrt(2 R x) for small x.

Eq (9): the area is the saddle's circular segment, two side segments and the trapezoid between
the saddle chord and the flat::

    S = S_upper + 2 S_side + S_middle                                                  (9)
    S_upper = R^2 (alpha - sin alpha) / 2,  S_side = R^2 (theta - sin theta) / 2,
    S_middle = (a + b) h / 2

At x = 0 it is pi R^2 (a test checks it). The volume is V = S L.

Gas, eqs (10)-(11), isothermal (m = 1), gauge pressures p and ambient pa::

    (p0 + pa) V0 = (p1 + pa) V1                                                        (11)

Force, eq (12) with the correction the text prescribes (no force at x = 0): the pressure on the
saddle acts on the plane S0 = a L of its chord, less the initial p0 S0::

    F = (p1 - p0) S0 = (p0 + pa) (V0 / V1 - 1) a L                                     (12)

Stiffness, eq (13). The printed eq (13) has (p1 + pa) V0 / V1^2; differentiating eq (11) gives
(p0 + pa) V0 / V1^2 = (p1 + pa) / V1::

    k = dF/dx = -S0 (p0 + pa) V0 / V1^2 dV/dx                                          (13)

dV/dx is analytic (implicit differentiation of eq 7'); k(0) = 0 and k rises like sqrt(x) at
first, then about linearly (Figure 8). `stiffness_eq13_as_printed` keeps the printed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.optimize

from .params import NONNEGATIVE, Validated, param

__all__ = [
    "GEOMETRIES",
    "MeasuredComparison",
    "compare_measured",
    "PA",
    "GasSpringParams",
    "Section",
    "GasSpring",
    "Equilibrium",
]

PA = 101325.0
"""Standard atmospheric pressure [Pa]."""

GEOMETRIES = ("closed", "paper")


@dataclass(frozen=True)
class GasSpringParams(Validated):
    """Dimensions and inflation of one pontoon section (the quarter vessel's half pontoon).

    The paper gives none of them. The defaults are a plausible small inflatable pontoon (0.5 m
    diameter, a 0.12 m wide rigid saddle, 1.2 m of cylindrical section); p0 is then calibrated so
    that the linearised stiffness at the static equilibrium under the quarter vessel's weight is
    Table 1's kp = 16000 N/m (`GasSpring.calibrate`, docs/gas-spring.md).
    """

    R: float = param(0.25, "m", "radius of the undeformed pontoon cross-section")
    a: float = param(0.12, "m", "chord of the rigid sky (saddle) the pontoon is fitted to")
    L: float = param(1.2, "m", "length of the cylindrical section")
    p0: float = param(24860.0, "Pa", "initial internal gauge pressure (at x = 0)", NONNEGATIVE)
    pa: float = param(PA, "Pa", "ambient (atmospheric) pressure")

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.a < 2.0 * self.R:
            raise ValueError(f"a = {self.a!r} m is invalid: the saddle chord must be < 2 R = {2 * self.R!r} m")


class Section(NamedTuple):
    """The deformed cross-section at compression x (eqs 5-9)."""

    x: float  #: compression [m]
    b: float  #: length of the flat contact with the wave-action surface [m]
    theta: float  #: angle of each side arc [rad]
    h: float  #: saddle chord to flat, eq (6) [m]
    S: float  #: area, eq (9) [m^2]
    dS_dx: float  #: derivative of the area [m]
    perimeter: float  #: R alpha + 2 R theta + b [m]


class Equilibrium(NamedTuple):
    """Static equilibrium of the gas spring under a load."""

    load: float  #: supported force [N]
    x: float  #: compression [m]
    stiffness: float  #: k = dF/dx there [N/m]
    p1: float  #: internal gauge pressure there [Pa]


class GasSpring:
    """Force and stiffness of the inflatable pontoon vs compression (eqs 5-13).

    Parameters
    ----------
    params : GasSpringParams
    geometry : {"closed", "paper"}
        How b(x) is found: closing the section (default) or the printed eqs (7)-(8).

    Examples
    --------
    >>> g = GasSpring()
    >>> round(g.section(0.0).S / (math.pi * 0.25**2), 12)
    1.0
    >>> g.force(0.0), g.stiffness(0.0)
    (0.0, 0.0)
    """

    def __init__(self, params: GasSpringParams | None = None, geometry: str = "closed"):
        if geometry not in GEOMETRIES:
            raise ValueError(f"geometry = {geometry!r} is invalid: must be one of {', '.join(GEOMETRIES)}")
        self.params = params if params is not None else GasSpringParams()
        self.geometry = geometry
        p = self.params
        self.alpha = 2.0 * math.asin(p.a / (2.0 * p.R))
        self.S0 = p.a * p.L  #: the saddle chord plane of eq (12) [m^2]
        self._b_prev = 0.0  # Newton's start: the last root (successive calls are close)
        self.x_max = self._limit()
        self.V0 = self.section(0.0).S * p.L  # pi R^2 L to rounding; this way F(0) = 0 exactly

    # -- geometry -------------------------------------------------------------------------------
    def closure(self, b: float, x: float) -> float:
        """G(b, x) of eq (7'): zero when the side arcs of radius R join the saddle to the flat."""
        p = self.params
        h = p.R * (1.0 + math.cos(self.alpha / 2)) - x
        return (p.a / 2 - b / 2) ** 2 + h**2 - 2.0 * p.R**2 * (1.0 + math.cos(self.alpha / 2 + b / (2 * p.R)))

    def _limit(self) -> float:
        """Largest compression with a valid section: the flat reaches the saddle chord (h = 0), or,
        for the printed eqs (7)-(8), the side arcs vanish (theta = 0)."""
        p = self.params
        h_zero = p.R * (1.0 + math.cos(self.alpha / 2))
        if self.geometry == "paper":
            x_theta = p.R * (1.0 - math.cos(math.pi - self.alpha / 2))  # beta = 2 pi - alpha
            return min(h_zero, x_theta)
        # G(b, x) of eq (7') is convex in b with G(0) < 0 and G_b(0) = 0, so it has one positive
        # root, and G(b) >= 0 where theta = 0: the section closes for every x up to h = 0
        return h_zero

    def _solve_b(self, x: float) -> float:
        """The root b of eq (7') by Newton's method from the previous root (convex G: monotone)."""
        p = self.params
        R, half_a, al2 = p.R, p.a / 2.0, self.alpha / 2.0
        h = R * (1.0 + math.cos(al2)) - x
        b_cap = R * (2.0 * math.pi - self.alpha)
        b = self._b_prev if self._b_prev > 0.0 else math.sqrt(8.0 * R * x)
        b = min(b, b_cap)
        for _ in range(100):
            phase = al2 + b / (2.0 * R)
            G = (half_a - b / 2.0) ** 2 + h * h - 2.0 * R * R * (1.0 + math.cos(phase))
            G_b = -(half_a - b / 2.0) + R * math.sin(phase)
            if G < 0.0 and G_b <= 1e-300:  # left of the root on the flat part: jump right
                b = min(b_cap, max(2.0 * b, math.sqrt(8.0 * R * x)))
                continue
            step = G / G_b
            b_new = min(b_cap, b - step)
            if b_new <= 0.0:
                b_new = 0.5 * b
            if abs(b_new - b) <= 4e-16 * b:
                b = b_new
                break
            b = b_new
        self._b_prev = b
        return b

    def section(self, x: float) -> Section:
        """The cross-section at compression x [m], 0 <= x <= x_max.

        Raises
        ------
        ValueError
            If x is outside [0, x_max], naming x and the limit.
        """
        x = float(x)
        p = self.params
        if not (math.isfinite(x) and 0.0 <= x <= self.x_max):
            raise ValueError(
                f"compression x = {x!r} m is invalid: must be in [0, {self.x_max:.6g}] m (the geometric limit "
                f"of R = {p.R:g} m, a = {p.a:g} m)"
            )
        R, a, al = p.R, p.a, self.alpha
        h = R * (1.0 + math.cos(al / 2)) - x  # eq (6)
        if self.geometry == "paper":
            beta = 2.0 * math.acos((R - x) / R)  # eq (8)
            b = R * beta  # eq (7)
            theta = (2.0 * math.pi - al - beta) / 2.0  # eq (5)
            if x > 0.0:
                dbeta = 2.0 / math.sqrt(2.0 * R * x - x * x)
                dS = R**2 * (1.0 - math.cos(theta)) * (-dbeta / 2.0) + (R * dbeta) * h / 2.0 - (a + b) / 2.0
            else:
                dS = 0.0
        else:
            b = self._solve_b(x) if x > 0.0 else 0.0
            theta = math.pi - al / 2.0 - b / (2.0 * R)  # eq (5) with beta = b / R
            if x > 0.0 and b > 0.0:
                # implicit differentiation of eq (7'): G(b, x) = 0
                G_b = -(a / 2 - b / 2) + R * math.sin(theta)
                G_x = -2.0 * h
                db_dx = -G_x / G_b
                dS_db = -R * (1.0 - math.cos(theta)) / 2.0 + h / 2.0
                dS = -(a + b) / 2.0 + dS_db * db_dx
            else:
                dS = 0.0
        S = R**2 * (al - math.sin(al)) / 2 + R**2 * (theta - math.sin(theta)) + (a + b) * h / 2  # eq (9)
        return Section(x, b, theta, h, S, dS, R * al + 2.0 * R * theta + b)

    # -- gas and force ------------------------------------------------------------------------------
    def volume(self, x: float) -> float:
        """V = S(x) L [m^3]."""
        return self.section(x).S * self.params.L

    def pressure(self, x: float) -> float:
        """Internal gauge pressure p1 at compression x, eq (11) [Pa]."""
        p = self.params
        V1 = self.section(x).S * p.L
        return (p.p0 + p.pa) * self.V0 / V1 - p.pa

    def force(self, x: float) -> float:
        """Vertical force on the rigid sky, eq (12) with the p0 S0 correction [N]."""
        p = self.params
        V1 = self.section(x).S * p.L
        return (p.p0 + p.pa) * (self.V0 / V1 - 1.0) * self.S0

    def stiffness(self, x: float) -> float:
        """Static stiffness k = dF/dx, eq (13) with (p0 + pa) [N/m]."""
        p = self.params
        sec = self.section(x)
        V1 = sec.S * p.L
        return -self.S0 * (p.p0 + p.pa) * self.V0 / V1**2 * (sec.dS_dx * p.L)

    def stiffness_eq13_as_printed(self, x: float) -> float:
        """Eq (13) as printed, with (p1 + pa) V0 / V1^2: not dF/dx (kept to show the difference)."""
        p = self.params
        sec = self.section(x)
        V1 = sec.S * p.L
        return -self.S0 * (self.pressure(x) + p.pa) * self.V0 / V1**2 * (sec.dS_dx * p.L)

    def force_and_stiffness(self, x: float) -> tuple[float, float]:
        """(F, k) at x with one geometry solve (the FMU's per-step call)."""
        p = self.params
        sec = self.section(x)
        ratio = self.V0 / (sec.S * p.L)
        F = (p.p0 + p.pa) * (ratio - 1.0) * self.S0
        k = -self.S0 * (p.p0 + p.pa) * ratio * (sec.dS_dx / sec.S)
        return F, k

    # -- calibration ------------------------------------------------------------------------------
    def equilibrium(self, load: float) -> Equilibrium:
        """The compression where F(x) = load, and the linearised stiffness there.

        Raises
        ------
        ValueError
            If the load is negative or more than the spring carries at its geometric limit.
        """
        if not (math.isfinite(load) and load >= 0.0):
            raise ValueError(f"load = {load!r} N is invalid: must be a finite number >= 0")
        f_max = self.force(self.x_max)
        if load > f_max:
            raise ValueError(
                f"load = {load:g} N is invalid: the gas spring carries at most {f_max:.6g} N (at its geometric limit "
                f"x = {self.x_max:.6g} m)"
            )
        x = 0.0 if load == 0.0 else scipy.optimize.brentq(lambda z: self.force(z) - load, 0.0, self.x_max,
                                                           xtol=1e-14, rtol=1e-14)  # fmt: skip
        return Equilibrium(float(load), float(x), self.stiffness(x), self.pressure(x))

    def with_params(self, **changes: float) -> GasSpring:
        """The same spring with some parameters changed."""
        d = {k: getattr(self.params, k) for k in ("R", "a", "L", "p0", "pa")}
        d.update(changes)
        return GasSpring(GasSpringParams(**d), self.geometry)

    def calibrate(self, load: float, kp: float, vary: str = "p0") -> tuple[GasSpring, Equilibrium]:
        """The spring with p0 (or L) chosen so that the stiffness at the equilibrium under `load` is kp.

        Parameters
        ----------
        load : float
            Supported weight [N], e.g. (ms + mu) g of Table 1.
        kp : float
            Target linearised stiffness [N/m], e.g. Table 1's 16000.
        vary : {"p0", "L"}

        Raises
        ------
        ValueError
            If no value in the search range gives kp.
        """
        if vary not in ("p0", "L"):
            raise ValueError(f"vary = {vary!r} is invalid: must be p0 or L")
        if vary == "p0":
            lo, hi = 0.0, 20.0 * self.params.pa
        else:  # the shortest section that still carries the load (F is proportional to L)
            lo, hi = 1.0001 * self.params.L * load / self.force(self.x_max), 1e3

        def excess(v: float) -> float:
            try:
                return self.with_params(**{vary: v}).equilibrium(load).stiffness - kp
            except ValueError:  # the load is beyond the spring: it bottoms out (stiff)
                return math.inf

        # near bottoming the stiffness is high and falls as the spring softens, then rises with
        # p0 (or L): take the root on the rising branch, past the minimum
        m = scipy.optimize.minimize_scalar(excess, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9 * hi})
        v_min = float(m.x) if excess(float(m.x)) < excess(lo) else lo
        f_min, f_hi = excess(v_min), excess(hi)
        if not f_min < 0.0 < f_hi:
            raise ValueError(
                f"kp = {kp:g} N/m cannot be reached by varying {vary} in [{lo:g}, {hi:g}] under load = {load:g} N "
                f"(stiffness {f_min + kp:.6g} to {f_hi + kp:.6g} N/m)"
            )
        lo = v_min
        v = scipy.optimize.brentq(excess, lo, hi, xtol=1e-10, rtol=1e-12)
        spring = self.with_params(**{vary: v})
        return spring, spring.equilibrium(load)


class MeasuredComparison(NamedTuple):
    """Model vs a compression test (Figure 11)."""

    compression: np.ndarray  #: measured compressions [m]
    measured: np.ndarray  #: measured forces [N]
    model: np.ndarray  #: model forces at the same compressions [N]
    max_abs_error: float  #: max |model - measured| [N]
    at_abs: float  #: where [m]
    max_rel_error: float  #: max |model - measured| / |measured| over the points counted [-]
    at_rel: float  #: where [m]
    rel_floor: float  #: points with |measured| below this [N] are left out of the relative error


def compare_measured(spring: GasSpring, compression, force, rel_floor_fraction: float = 0.05) -> MeasuredComparison:
    """Maximum absolute and relative error of the model force against measured (x, F) pairs.

    The relative error is taken over the points whose measured force is at least
    `rel_floor_fraction` of the largest one (near x = 0 both forces vanish and the ratio says
    nothing). The paper reports 84.278 N and 10.5 % for its rig (section 3.3).
    """
    x = np.asarray(compression, dtype=float)
    f = np.asarray(force, dtype=float)
    if x.shape != f.shape or x.ndim != 1 or x.size == 0:
        raise ValueError("compression and force must be two vectors of one length")
    model = np.array([spring.force(float(v)) for v in x])
    err = np.abs(model - f)
    i = int(np.argmax(err))
    floor = rel_floor_fraction * float(np.max(np.abs(f)))
    use = np.abs(f) >= max(floor, 1e-300)
    rel = np.where(use, err / np.where(use, np.abs(f), 1.0), -1.0)
    j = int(np.argmax(rel))
    return MeasuredComparison(x, f, model, float(err[i]), float(x[i]), float(max(rel[j], 0.0)), float(x[j]), floor)
