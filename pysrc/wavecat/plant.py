"""State-space form of the quarter-vessel model: eqs (2)-(4).

Eq (2), the two-degree-of-freedom vertical model (cabin zs on the suspension ks, bs; pontoon zu
on the pontoon stiffness kp against the wave elevation w; control force U on the pontoon)::

    ms zs'' = -ks (zs - zu) - bs (zs' - zu')
    mu zu'' =  ks (zs - zu) + bs (zs' - zu') - kp (zu - w) + U

Where the force acts (`FORCE_AT`): ``pontoon``, the paper's, in the pontoon's air between the water and
the pontoon mass (U above); or ``strut``, an actuator in the suspension strut in parallel with ks and bs
(where the active suspensions of wave-adaptive craft put it), U pushing the cabin up and the pontoon
mass down: ``ms zs'' = ... + U``, ``mu zu'' = ... - U``. Then the cabin's acceleration reads U directly,
D = [1/ms, 0, 0]^T, and eq (15)'s cross weight N = C^T E D is not zero (docs/control.md).

Eq (3), the wave (see `wavecat.waves`)::

    w' = -2 pi f0 w + 2 pi sqrt(G0 v) omega(t)

Eq (4), with the paper's state and output order x = [zs', zu', zs, zu, w], y = [zs'', zs - zu, zu - w]::

    x' = A x + B U + G omega
    y  = C x + D U

With the force on the pontoon, the acceleration zs'' does not depend on U directly, so D = 0 and the
LQR cross term N = C^T E D of eq (15) is exactly zero.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from .params import InvalidValue, VesselParams, WaveParams
from .stops import EndStops

__all__ = [
    "STATES",
    "OUTPUTS",
    "FORCE_AT",
    "VESSEL_STATES",
    "PlantModel",
    "state_space",
    "vessel_state_space",
    "strut_column",
    "zoh_discretize",
    "VesselIntegrator",
]

STATES = ("zs_dot", "zu_dot", "zs", "zu", "w")
"""State names in the paper's order, x = [zs', zu', zs, zu, w]."""

OUTPUTS = ("acc", "travel", "pontoon")
"""Output names: y = [zs'' (cabin acceleration), zs - zu (suspension travel), zu - w (pontoon)]."""


FORCE_AT = ("pontoon", "strut")
"""Where the control force acts: in the pontoon's air (the paper's eq 2) or in the suspension strut."""


def check_force_at(force_at: str) -> str:
    """`force_at` if it is one of `FORCE_AT`; `InvalidValue` naming it otherwise."""
    if force_at not in FORCE_AT:
        raise InvalidValue("force_at", force_at, f"one of {', '.join(FORCE_AT)}")
    return force_at


class PlantModel(NamedTuple):
    """Eq (4) matrices: x' = A x + B U + G omega, y = C x + D U (omega: unit-intensity white noise)."""

    A: np.ndarray  #: (5, 5) state matrix
    B: np.ndarray  #: (5, 1) control input matrix (U on the pontoon mass, or in the strut)
    G: np.ndarray  #: (5, 1) white-noise input matrix (eq 3)
    C: np.ndarray  #: (3, 5) output matrix
    D: np.ndarray  #: (3, 1) feed-through of U to y; zero for the force on the pontoon


def state_space(
    vessel: VesselParams | None = None, wave: WaveParams | None = None, force_at: str = "pontoon"
) -> PlantModel:
    """Build the eq (4) state-space model from eq (2) and eq (3).

    Parameters
    ----------
    vessel : VesselParams, optional
        Table 1 parameters (default: Table 1).
    wave : WaveParams, optional
        Eq (3) parameters (default: `WaveParams()`).
    force_at : {"pontoon", "strut"}
        Where U acts (`FORCE_AT`): on the pontoon mass (eq 2), or in the strut between cabin and pontoon mass.

    Returns
    -------
    PlantModel
        Named tuple (A, B, G, C, D) in the state order `STATES` and output order `OUTPUTS`.

    Notes
    -----
    The white noise omega(t) has unit intensity, E[omega(t) omega(s)] = delta(t - s), so the
    stationary variance of w is (2 pi)^2 G0 v / (2 * 2 pi f0) = pi G0 v / f0.
    """
    p = vessel if vessel is not None else VesselParams()
    wv = wave if wave is not None else WaveParams()
    ms, mu, ks, bs, kp = p.ms, p.mu, p.ks, p.bs, p.kp
    a_w = 2.0 * math.pi * wv.f0
    #                zs'        zu'        zs        zu            w
    A = np.array(
        [
            [-bs / ms, bs / ms, -ks / ms, ks / ms, 0.0],  # zs''  (eq 2, first line)
            [bs / mu, -bs / mu, ks / mu, -(ks + kp) / mu, kp / mu],  # zu''  (eq 2, second line)
            [1.0, 0.0, 0.0, 0.0, 0.0],  # d/dt zs = zs'
            [0.0, 1.0, 0.0, 0.0, 0.0],  # d/dt zu = zu'
            [0.0, 0.0, 0.0, 0.0, -a_w],  # w'  (eq 3)
        ]
    )
    if check_force_at(force_at) == "pontoon":
        B = np.array([[0.0], [1.0 / mu], [0.0], [0.0], [0.0]])
    else:  # in the strut: up on the cabin, down on the pontoon mass
        B = np.array([[1.0 / ms], [-1.0 / mu], [0.0], [0.0], [0.0]])
    G = np.array([[0.0], [0.0], [0.0], [0.0], [2.0 * math.pi * math.sqrt(wv.G0 * wv.v)]])
    C = np.vstack([A[0], [0.0, 0.0, 1.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0, -1.0]])
    D = np.zeros((3, 1))
    D[0, 0] = B[0, 0]  # zs'' = A[0] x + U / ms with the force in the strut
    for m in (A, B, G, C, D):
        m.setflags(write=False)
    return PlantModel(A, B, G, C, D)


VESSEL_STATES = ("zs_dot", "zu_dot", "zs", "zu")
"""States of the vessel alone (the mechanical part of eq 2), driven by the pontoon force F."""


def vessel_state_space(vessel: VesselParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eq (2) with the pontoon force as an input: xm' = Am xm + Bm F, xm = [zs', zu', zs, zu].

    F = -kp (zu - w) + U is the vertical force of the pontoon on the pontoon mass (the vessel
    FMU's input; the pontoon FMU computes it). Coordinates are deviations from the static
    equilibrium, as in eq (2), so gravity does not appear.
    """
    p = vessel if vessel is not None else VesselParams()
    ms, mu, ks, bs = p.ms, p.mu, p.ks, p.bs
    A = np.array(
        [
            [-bs / ms, bs / ms, -ks / ms, ks / ms],
            [bs / mu, -bs / mu, ks / mu, -ks / mu],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
        ]
    )
    B = np.array([0.0, 1.0 / mu, 0.0, 0.0])
    return A, B


def strut_column(vessel: VesselParams) -> np.ndarray:
    """The input column of a force in the strut on xm = [zs', zu', zs, zu]: up on the cabin, down on the
    pontoon mass (an actuator's U with the force in the strut, an end stop's force)."""
    return np.array([1.0 / vessel.ms, -1.0 / vessel.mu, 0.0, 0.0])


def zoh_discretize(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: x[k+1] = Phi x[k] + Gamma u[k] for u held over h.

    ``[[Phi, Gamma], [0, I]] = expm([[A, B], [0, 0]] h)``. B may be 1-D (one input) or 2-D.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    one_input = B.ndim == 1
    B2 = B.reshape(-1, 1) if one_input else B
    n, m = B2.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B2
    E = scipy.linalg.expm(M * h)
    Phi, Gam = E[:n, :n], E[:n, n:]
    return Phi, (Gam[:, 0] if one_input else Gam)


class VesselIntegrator:
    """Exact stepping of the vessel (eq 2) under the pontoon force, held or stiffness-corrected.

    Parameters
    ----------
    vessel : VesselParams
    x0 : (4,) array_like, optional
        Initial state [zs', zu', zs, zu] (default rest at equilibrium).

    Notes
    -----
    With a tangent stiffness k = -dF/dzu from the pontoon, the force within a step is
    F(t) = F_k - k (zu(t) - zu_k): the contact is integrated implicitly, and a stiff pontoon no
    longer makes the explicit coupling error of a held force (docs/coupling.md). k = 0 holds F.
    The ZOH matrices are cached per (step size, stiffness), so steps of any size are exact.

    A stiffness that changes every step (the gas-spring pontoon) would need a matrix exponential
    every step (about 50 us). The stiffness of the correction term is therefore rounded to four
    significant digits (relative 5e-5) before use; the force F_k itself is exact. The rounding
    changes the force within a step by (k - k~)(zu - zu_k) only; over 2000 steps of 5 ms with k
    varying by 15 % the state stays within 2e-5 of the unrounded one (tests/physics/test_plant.py). Round
    values (16000) are unchanged.

    An added mass m_a of the water on the pontoon (the floating pontoon, `wavecat.pontoon.WaterPontoon`)
    makes the pontoon mass mu + m_a over the step: the water's inertia acts implicitly, as it must
    (an added mass fed back as a lagged force is unstable when it exceeds the body's mass, and the
    model pontoon's is twice mu). It is rounded as the stiffness is; 0 is eq (2).

    `stops` (`wavecat.stops.EndStops`) gives the strut a stroke: on a stop the stop's spring and
    damper act in parallel with the strut, and a step in which the strut meets or leaves its stop is
    split there (`EndStops.step`). None: eq (2), no stops.
    """

    def __init__(self, vessel: VesselParams, x0=None, stops: EndStops | None = None):
        self.vessel = vessel
        self.stops = stops
        self.A, self.B = vessel_state_space(vessel)
        self.x = np.zeros(4) if x0 is None else np.array(x0, dtype=float).reshape(4)
        self.strut = 0.0  #: the strut actuator's force over the last step [N] (0 before the first)
        self._cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def step(
        self, F: float, h: float, stiffness: float = 0.0, added_mass: float = 0.0, strut: float = 0.0
    ) -> np.ndarray:
        """Advance by h [s] under F(t) = F - stiffness (zu(t) - zu(t_k)); return the new state.

        Parameters
        ----------
        F : float
            Pontoon force at the start of the step [N].
        h : float
            Step [s].
        stiffness : float
            Tangent stiffness -dF/dzu of the pontoon [N/m]; 0 holds F over the step.
        added_mass : float
            Added mass of the water on the pontoon mass over the step [kg] (>= 0).
        strut : float
            Force of an actuator in the strut over the step [N], up on the cabin and down on the pontoon
            mass (`FORCE_AT`); 0 without one.
        """
        if not math.isfinite(strut):
            raise ValueError(f"strut = {strut!r} N is invalid: must be a finite number")
        self.strut = float(strut)
        if stiffness != 0.0:
            stiffness = float(f"{stiffness:.4g}")  # see Notes
        if added_mass != 0.0:
            added_mass = float(f"{added_mass:.4g}")
        u = F + stiffness * self.x[3]  # the input held over the step: F(t) = u - stiffness zu(t)
        if self.stops is None:
            if strut:  # the strut's column beside the pontoon's (the stop's matrices, off the stop)
                Phi, Gam = self._matrices(h, stiffness, added_mass, 0, True, 2)
                self.x = Phi @ self.x + Gam @ [u, strut]
            else:
                Phi, Gam = self._matrices(h, stiffness, added_mass, 0)
                self.x = Phi @ self.x + Gam * u
            return self.x
        self.x = self.stops.step(self.x, h, lambda x, t, r, c: self._advance(x, t, stiffness, added_mass, r[0], u, c),
                                 lambda x: [x[2] - x[3]])  # fmt: skip
        return self.x

    def _advance(self, x, h, stiffness, added_mass, stop, u, cache=True) -> np.ndarray:
        if stop or self.strut:
            Phi, Gam = self._matrices(h, stiffness, added_mass, stop, cache, 2)
            return Phi @ x + Gam @ [u, self.stops.stiffness * stop * self.stops.stroke + self.strut]
        Phi, Gam = self._matrices(h, stiffness, added_mass, stop, cache)
        return Phi @ x + Gam * u

    def _matrices(self, h, stiffness, added_mass, stop, cache=True, columns=1) -> tuple[np.ndarray, np.ndarray]:
        """Phi and Gam over h: Gam's columns the pontoon force's and, with `columns` = 2 (always on a stop), a
        force in the strut's (the stop's constant force, an actuator's)."""
        columns = 2 if stop else columns
        key = (h, stiffness, added_mass, stop, columns)
        mats = self._cache.get(key) if cache else None
        if mats is None:
            if not (np.isfinite(h) and h > 0.0):
                raise ValueError(f"step h = {h!r} s is invalid: must be a finite number in (0, inf)")
            if len(self._cache) > 4096:  # a varying stiffness (gas spring) must not grow the cache forever
                self._cache.clear()
            if not (np.isfinite(added_mass) and added_mass >= 0.0):
                raise ValueError(f"added_mass = {added_mass!r} kg is invalid: must be a finite number in [0, inf)")
            v = self.vessel
            if stop:  # on a stop: one more spring and damper in parallel with the strut (wavecat.stops)
                v = dataclasses.replace(v, ks=v.ks + self.stops.stiffness, bs=v.bs + self.stops.damping)
            if added_mass:
                v = dataclasses.replace(v, mu=v.mu + added_mass)
            A0, B0 = (self.A, self.B) if v is self.vessel else vessel_state_space(v)
            A = A0 - np.outer(B0, [0.0, 0.0, 0.0, stiffness]) if stiffness else A0
            if columns == 2:  # a stop's constant force k sigma stroke, an actuator's: on the cabin and reacted
                mats = zoh_discretize(A, np.column_stack([B0, strut_column(v)]), h)
            else:
                mats = zoh_discretize(A, B0, h)
            if cache:
                self._cache[key] = mats
        return mats

    def stop_force(self) -> float:
        """The end stop's force on the cabin now [N] (0 off the stops, and without stops)."""
        if self.stops is None:
            return 0.0
        return float(self.stops.forces(self.x[2] - self.x[3], self.x[0] - self.x[1])[0])

    def acceleration(self) -> float:
        """zs'' [m/s^2]: the state's (the pontoon force acts on the pontoon mass), the end stop's force and the
        strut actuator's over the last step (the force that acted up to now: no feed-through of a new input)."""
        return float(self.A[0] @ self.x) + (self.stop_force() + self.strut) / self.vessel.ms
