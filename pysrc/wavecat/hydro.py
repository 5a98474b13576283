"""The water under a pontoon: a force that only pushes, the waves it radiates, and the slam of re-entry.

The paper's pontoon (eq 2) rides the wave elevation w through a linear spring kp, a bilateral one:
when the pontoon rises off the water the spring pulls it down. This module holds what replaces
that spring on a real pontoon, a horizontal circular cylinder of radius R and length L in water of
density rho (all per pontoon, heave only):

- **Hydrostatics** (`Section`): the buoyancy of the immersed segment of the circle, ``rho g L
  A(d)`` at immersion d (the depth of the keel below the local surface, ``d = d0 + w - zu``),
  zero when the pontoon is out of the water (d <= 0: free flight), ``rho g L pi R^2`` when it is
  under. The linearised stiffness ``rho g L 2 c(d)`` (c the half-width at the waterline).
- **Radiation** (`RadiationModel`): the heave added mass A(omega) and damping B(omega) of the
  pontoon at its static draft, computed at build time by a boundary-element solver
  (`wavecat.hydro_bem`, Capytaine), and in the time domain Cummins' equation
  ``(m + A_inf) zu'' + int K(t - s) zu'(s) ds + ... = F``, the memory integral through a fitted
  state-space model of ``K(j omega) = B(omega) + j omega (A(omega) - A_inf)`` (`fit_radiation`;
  Perez and Fossen, Ocean Eng. 35 (2008) 1084, the frequency-domain identification). The fitted
  coefficients ship with the library (`wavecat.hydro_coefficients`); the solver does not.
- **Water entry** (`entry_added_mass`, `slamming_force`): von Karman (1929) and Wagner (1932): the
  added mass of the wetted width 2c of the entering section, ``m_a = rho pi c^2 / 2 L`` (a flat
  plate's), with ``c^2 = 2 R zeta`` (von Karman: the geometric intersection) or ``c^2 = 4 R zeta``
  (Wagner: the water piled up), and the force ``F = d/dt (m_a(zeta) zeta')``. At constant entry
  speed V this is ``F = pi rho R L V^2`` (von Karman) and ``2 pi rho R L V^2`` (Wagner): slamming
  coefficients ``C_s = F / (rho V^2 R L) = pi`` and ``2 pi`` (Faltinsen, Sea Loads on Ships and
  Offshore Structures, 1990, ch. 9). Valid while c < R (the early stage of the entry); the added
  mass then stays at ``rho pi R^2 / 2 L``, the half-immersed cylinder's at infinite frequency.

Forward speed (planing lift, speed-dependent damping) is left out: the pontoon is treated as a
strip of a slender hull in heave at zero speed, its encounter frequency taken from the sea
(`wavecat.spectra`). docs/seas.md says what that leaves out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .params import G

__all__ = [
    "ENTRY_THEORIES",
    "G",
    "RHO_SEA",
    "RadiationModel",
    "Section",
    "entry_added_mass",
    "entry_half_width",
    "fit_radiation",
    "immersed_area",
    "pontoon_radiation",
    "radiation_tables",
    "slamming_force",
    "waterline_half_width",
]

RHO_SEA = 1025.0
"""Sea water [kg/m^3]."""
ENTRY_THEORIES = {"von-karman": 2.0, "wagner": 4.0}
"""c^2 = k R zeta: the wetted half-width of a circle entering the water, by theory."""


# ----------------------------------------------------------------------------------------------- hydrostatics


def immersed_area(R: float, d):
    """Area of a circle of radius R below a line at height d above its lowest point [m^2]:
    ``R^2 acos((R - d)/R) - (R - d) sqrt(2 R d - d^2)``; 0 for d <= 0, pi R^2 for d >= 2R."""
    d = np.clip(np.asarray(d, dtype=float), 0.0, 2.0 * R)
    return R * R * np.arccos((R - d) / R) - (R - d) * np.sqrt(np.maximum(2.0 * R * d - d * d, 0.0))


def waterline_half_width(R: float, d):
    """Half the width of the circle's section at height d above its lowest point [m] (0 outside (0, 2R))."""
    d = np.asarray(d, dtype=float)
    inside = (d > 0.0) & (d < 2.0 * R)
    d = np.clip(d, 0.0, 2.0 * R)  # no overflow of d² far out of the water or far under it
    return np.where(inside, np.sqrt(np.maximum(2.0 * R * d - d * d, 0.0)), 0.0)


@dataclass(frozen=True)
class Section:
    """A pontoon as a horizontal circular cylinder: radius R [m], length L [m], in water rho [kg/m^3]."""

    R: float
    L: float
    rho: float = RHO_SEA
    g: float = G

    def __post_init__(self):
        for name in ("R", "L", "rho", "g"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"Section.{name} = {v!r} must be a finite number > 0")

    def buoyancy(self, d):
        """The upward force of the water at immersion d [N]: only pushes; 0 out of the water."""
        return self.rho * self.g * self.L * immersed_area(self.R, d)

    def stiffness(self, d):
        """d(buoyancy)/dd at immersion d [N/m]: rho g L times the waterline width."""
        return self.rho * self.g * self.L * 2.0 * waterline_half_width(self.R, d)

    def draft(self, weight: float) -> float:
        """The immersion d0 at which the buoyancy carries `weight` [N] (ValueError if it sinks)."""
        from scipy.optimize import brentq

        full = float(self.buoyancy(2.0 * self.R))
        if not 0.0 < weight < full:
            raise ValueError(f"a weight of {weight:g} N is not carried by a pontoon whose full buoyancy is "
                             f"{full:g} N")  # fmt: skip
        return float(brentq(lambda d: float(self.buoyancy(d)) - weight, 0.0, 2.0 * self.R, xtol=1e-14))


# ----------------------------------------------------------------------------------------------- water entry


def entry_half_width(R: float, zeta, theory: str = "wagner"):
    """The wetted half-width c of a circle of radius R entering to depth zeta [m]: sqrt(k R zeta), at most R."""
    k = ENTRY_THEORIES[theory]
    return np.minimum(np.sqrt(k * R * np.maximum(np.asarray(zeta, dtype=float), 0.0)), R)


def entry_added_mass(section: Section, zeta, theory: str = "wagner"):
    """The added mass of the entering section [kg]: rho pi c^2 / 2 L (a flat plate of width 2c)."""
    c = entry_half_width(section.R, zeta, theory)
    return section.rho * math.pi * c * c / 2.0 * section.L


def slamming_force(section: Section, zeta, zeta_dot, zeta_ddot=0.0, theory: str = "wagner"):
    """``d/dt (m_a(zeta) zeta')`` while entering (zeta' > 0, c < R) [N, upward]; 0 otherwise.

    ``dm_a/dzeta zeta'^2 + m_a zeta''``, with ``dm_a/dzeta = rho pi k R L / 2`` while c < R.
    """
    zeta, v, acc = (np.asarray(a, dtype=float) for a in (zeta, zeta_dot, zeta_ddot))
    k = ENTRY_THEORIES[theory]
    growing = (zeta > 0.0) & (v > 0.0) & (k * section.R * zeta < section.R**2)
    dm = section.rho * math.pi * k * section.R * section.L / 2.0
    return np.where(growing, dm * v * v + entry_added_mass(section, zeta, theory) * acc, 0.0)


# ----------------------------------------------------------------------------------------------- radiation


@dataclass(frozen=True)
class RadiationModel:
    """Heave radiation of one pontoon: infinite-frequency added mass and the memory as a state space.

    The radiation force is ``-A_inf zu'' - mu_r``, with ``x' = a x + b zu'``, ``mu_r = c x``: the
    fitted convolution ``int K(t - s) zu'(s) ds``. `omega`, `added_mass`, `damping` are the
    solver's values the fit was made to; `added_mass_error` and `damping_error` the fit's largest
    errors over them, each as a share of the solver's largest value (`fit_error`: the larger).
    """

    A_inf: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    added_mass: np.ndarray = field(default_factory=lambda: np.zeros(0))
    damping: np.ndarray = field(default_factory=lambda: np.zeros(0))
    added_mass_error: float = math.nan
    damping_error: float = math.nan

    @property
    def fit_error(self) -> float:
        return max(self.added_mass_error, self.damping_error)

    @property
    def order(self) -> int:
        return len(self.b)

    def kernel_frf(self, omega):
        """K(j omega) of the fitted state space."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.order
        return np.array([self.c @ np.linalg.solve(1j * w * np.eye(n) - self.a, self.b) for w in omega])

    def fitted_added_mass(self, omega):
        """A(omega) of the fit: A_inf + Im K / omega."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self.A_inf + self.kernel_frf(omega).imag / omega

    def fitted_damping(self, omega):
        """B(omega) of the fit: Re K."""
        return self.kernel_frf(omega).real

    def derivative(self, x, zu_dot: float):
        """x' of the memory states."""
        return self.a @ x + self.b * zu_dot

    def memory_force(self, x) -> float:
        """mu_r = c x: the convolution term (the radiation force is -A_inf zu'' - mu_r)."""
        return float(self.c @ x)

    def as_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_dict(cls, d: dict) -> RadiationModel:
        arrays = {k: np.asarray(v, dtype=float) for k, v in d.items() if isinstance(v, list)}
        return cls(**{**d, **arrays})


def _frf(omega, A, B, A_inf):
    return np.asarray(B, dtype=float) + 1j * np.asarray(omega) * (np.asarray(A, dtype=float) - A_inf)


def fit_radiation(omega, added_mass, damping, A_inf: float, order: int = 4, iterations: int = 30) -> RadiationModel:
    """A stable state space of `order` whose K(j omega) fits ``B + j omega (A - A_inf)`` (least squares).

    Sanathanan-Koerner iterations on ``K(s) = N(s) / D(s)``, D monic of degree `order`, N of degree
    `order` - 1 with N(0) = 0 (K(0) = 0: no damping and a finite added mass at zero frequency), each
    weighted by the last 1 / |D(j omega)|; unstable poles reflected into the left half-plane and the
    numerator fitted again to the stable poles. The errors of A and B over the frequencies, each as
    a share of its largest value, are the model's `added_mass_error` and `damping_error`.
    """
    omega = np.asarray(omega, dtype=float)
    K = _frf(omega, added_mass, damping, A_inf)
    s = 1j * omega
    n = int(order)
    if n < 2:
        raise ValueError(f"order = {order!r} must be >= 2")
    weight = np.ones_like(omega)
    den = np.ones(n + 1, dtype=float)  # highest power first
    for _ in range(iterations):
        # unknowns: numerator coefficients of s^1..s^(n-1) and denominator d_0..d_(n-1) (d_n = 1)
        cols = [s**k for k in range(1, n)] + [-K * s**k for k in range(n)]
        M = np.array(cols).T * weight[:, None]
        rhs = K * s**n * weight
        sol, *_ = np.linalg.lstsq(np.vstack([M.real, M.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None)
        den = np.concatenate([[1.0], sol[n - 1 :][::-1]])  # (the numerator is fitted again below)
        weight = 1.0 / np.maximum(np.abs(np.polyval(den, s)), 1e-300)
    poles = np.roots(den)
    poles = np.where(poles.real > 0, -poles.real + 1j * poles.imag, poles)  # reflect unstable poles
    den = np.real(np.poly(poles))
    D = np.polyval(den, s)
    cols = np.array([s**k / D for k in range(1, n)]).T
    sol, *_ = np.linalg.lstsq(np.vstack([cols.real, cols.imag]), np.concatenate([K.real, K.imag]), rcond=None)
    num = np.concatenate([sol[::-1], [0.0]])  # s^(n-1) ... s^1, s^0 = 0
    from scipy.signal import tf2ss

    a, b, c, d = tf2ss(num, den)
    model = RadiationModel(float(A_inf), np.asarray(a), np.asarray(b).ravel(), np.asarray(c).ravel(), omega,
                           np.asarray(added_mass, dtype=float), np.asarray(damping, dtype=float))  # fmt: skip
    assert abs(float(np.ravel(d)[0])) < 1e-12 * max(1.0, float(np.max(np.abs(K))))  # strictly proper
    e_a = float(np.max(np.abs(model.fitted_added_mass(omega) - model.added_mass)) / np.max(np.abs(model.added_mass)))
    e_b = float(np.max(np.abs(model.fitted_damping(omega) - model.damping)) / np.max(np.abs(model.damping)))
    return RadiationModel(**{**model.__dict__, "added_mass_error": e_a, "damping_error": e_b})


def radiation_tables() -> dict[str, dict]:
    """The boundary-element solver's tables that ship (`wavecat.hydro_coefficients`), by pontoon name: each
    with the pontoon it was made for (R, L, rho, the weight it carries, its draft) and its fit."""
    from .hydro_coefficients import TABLES

    return TABLES


def pontoon_radiation(section: Section | None = None, weight: float | None = None) -> RadiationModel:
    """The heave radiation of a pontoon floating at the draft that carries `weight` [N]: the fit that
    `wavecat.hydro_bem` computed with the boundary-element solver, of the table made for this radius,
    length, water and weight (default: the model's pontoon, Table 1's quarter vessel).

    Raises
    ------
    ValueError
        When no shipped table was made for that pontoon (naming the ones that were).
    """
    tables = radiation_tables()
    if section is None and weight is None:
        return RadiationModel.from_dict(tables["model"]["radiation"])
    if section is None or weight is None:
        raise TypeError("pontoon_radiation needs both the section and the weight, or neither")
    made = {"R": section.R, "L": section.L, "weight": float(weight), "rho": section.rho}
    for table in tables.values():
        if all(abs(v - table[k]) <= 1e-9 * abs(v) for k, v in made.items()):
            return RadiationModel.from_dict(table["radiation"])
    known = "; ".join(f"{name}: R = {t['R']:g} m, L = {t['L']:g} m, weight = {t['weight']:g} N, rho = {t['rho']:g} "
                      "kg/m3" for name, t in tables.items())  # fmt: skip
    raise ValueError(f"no radiation table (wavecat.hydro_coefficients) is made for R = {section.R:g} m, L = "
                     f"{section.L:g} m, weight = {float(weight):g} N, rho = {section.rho:g} kg/m3; the tables are "
                     f"for {known}: add the craft to wavecat.craft.CRAFTS (wavecat.hydro_bem.pontoons meshes each) and "
                     "run make radiation, or use "
                     "radiation = none")  # fmt: skip
