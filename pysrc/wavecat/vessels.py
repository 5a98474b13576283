"""The half and the whole vessel of section 2.1: the cabin as one rigid body on struts over half pontoons.

Section 2.1 names three models of the vessel, "the whole-vessel seven-degrees-of-freedom model, the
half-vessel four-degrees-of-freedom model and the quarter-vessel two-degrees-of-freedom model", and
uses the last (eq 2, `wavecat.plant`). This module builds all three from one description, so that
the quarter vessel is the others' special case by construction and by test.

Axes and signs. Body axes x forward, y to port, z up, origin at the cabin's centre of mass at rest.
The cabin moves in heave z (up), pitch theta (bow up) and roll phi (port side up); for small angles a
point (x, y) of the cabin moves vertically by ``z + x theta + y phi``.

=========  ====================  =========================  ===========================================
kind       cabin q               struts (pontoon ends)      ends at
=========  ====================  =========================  ===========================================
quarter    z                     1                          (0, 0)                                  (eq 2)
half       z, theta              fore, aft (one hull)       (+a, 0), (-a, 0)
whole      z, theta, phi         fore/aft x port/starboard  (+a, +b), (+a, -b), (-a, +b), (-a, -b)
=========  ====================  =========================  ===========================================

Each strut i (Table 1's ks, bs) joins the cabin at (x_i, y_i) to half pontoon i (mass mu, heave
zu_i) on its own water, F_i = -kp (zu_i - w_i) + U_i, with w_i the elevation at that end and U_i its
control force::

    M q''     = T^T f,      f = -ks (T q - zu) - bs (T q' - zu')        (the struts' forces on the cabin)
    mu zu_i'' = -f_i + F_i

T (ends x cabin coordinates) has the rows (1, x_i, y_i) (half: (1, x_i); quarter: (1)); the cabin's
mass is m = n ms with n the number of struts (every strut carries a quarter vessel's static load:
the struts stand symmetrically about the centre of mass), its inertias m k_pitch² and m k_roll²
(`Layout`). With one strut this is eq (2) to the letter, and the state x = [q', zu', q, zu] with one
eq (3) wave state per end appended is the paper's [zs', zu', zs, zu, w] (`design_model`).

When the quarter vessel comes out exactly (tests/physics/test_vessels.py):

- half vessel with k_pitch = a (dynamic index k² / a² = 1, Olley's flat-ride condition): the fore
  and aft struts move independently, each a quarter vessel on its own end's sea, passive and
  under the MIMO LQR (whose gain then splits into the quarter's);
- whole vessel with the same elevation at every end: every corner moves as the quarter vessel,
  passive and under the MIMO LQR (the symmetric part of the problem is the quarter's, times four);
- whole vessel with k_pitch = a and port and starboard meeting the same sea (head or following
  seas, eq 3): each corner is the quarter vessel of its fore or aft end.

The seas at the ends. A spectral sea (`wavecat.waves.SpectralSea`) is met at each end with the
phase lag k (x cos chi + y sin chi) of every component (`SpectralSea.phase_lag`): one seed, one
sea, exact. Eq (3) is a profile passed at the speed v: the end d metres behind the leading one
meets it d / v later (`eq3_delays`; `wavecat.waves.WaveGenerator` realises it exactly), and has
no lateral structure (port and starboard meet the same eq 3 sea, so eq 3 excites no roll; two
seeds give two independent hulls).

The exact linear analysis of these models and their MIMO LQR are `wavecat.vessel_analysis`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .params import InvalidValue, Validated, VesselParams, WaveParams, param
from .plant import PlantModel, check_force_at
from .waves import wave_diffusion, wave_rate

__all__ = ["KINDS", "GROUPS", "LAYOUT_FIELDS", "Layout", "Point", "HULL_SPACING", "MODEL_LENGTH", "MODEL_RADIUS",
           "craft_points", "VesselModel", "Outputs", "eq3_delays"]  # fmt: skip

KINDS = ("quarter", "half", "whole")
"""The three vessel models of section 2.1, by their number of struts: 1, 2 and 4."""

GROUPS = ("acc", "travel", "pontoon")
"""The paper's three indicators, each a group of outputs (one per strut): what e3, e1, e2 weigh."""

_ENDS = {
    "quarter": (("end", 0, 0),),
    "half": (("fore", 1, 0), ("aft", -1, 0)),
    "whole": (("fore_port", 1, 1), ("fore_starboard", 1, -1), ("aft_port", -1, 1), ("aft_starboard", -1, -1)),
}
_DOFS = {"quarter": ("heave",), "half": ("heave", "pitch"), "whole": ("heave", "pitch", "roll")}

LAYOUT_FIELDS = {"quarter": (), "half": ("strut_x", "pitch_gyradius"),
                 "whole": ("strut_x", "strut_y", "pitch_gyradius", "roll_gyradius")}  # fmt: skip
"""The fields of `Layout` each kind depends on (the half vessel has no port and starboard, and no roll)."""


HULL_SPACING = 2.06 / 4.9
"""The hulls' centreline spacing over the length of the WAM-V 16 (VRX's ``wamv`` model: pontoons at y = +-1.03 m,
4.9 m long)."""

MODEL_LENGTH = 2.4
"""[m] The paper's model's pontoon: 2 L, L = 1.2 m the cylindrical section of `wavecat.gasspring.GasSpringParams`."""


MODEL_RADIUS = 0.25
"""[m] The paper's model's pontoon radius (`wavecat.gasspring.GasSpringParams`)."""


@dataclass(frozen=True)
class Layout(Validated):
    """Where the struts stand and how the cabin's mass is spread (the vessel's own units).

    Defaults: the paper's model (Table 1) with its 2.4 m pontoons (`wavecat.gasspring`), each strut
    over the middle of its half pontoon (a = L / 4), the hulls 2 b apart in the proportions of the
    WAM-V 16 (pontoon centrelines 2.06 m apart on 4.9 m), k_pitch = a and k_roll = 0.35 times the
    beam over the pontoons (docs/vessels.md: which of these are sourced and which are choices).
    """

    strut_x: float = param(MODEL_LENGTH / 4.0, "m", "a: the fore and aft struts stand at x = +a and -a")
    strut_y: float = param(
        HULL_SPACING * MODEL_LENGTH / 2.0,
        "m",
        "b: the port and starboard struts (the hulls' centrelines) at y = +b and -b",
    )
    pitch_gyradius: float = param(MODEL_LENGTH / 4.0, "m", "k_pitch: the cabin's radius of gyration in pitch (about y)")
    roll_gyradius: float = param(
        0.35 * (HULL_SPACING * MODEL_LENGTH + 2.0 * MODEL_RADIUS),
        "m",
        "k_roll: the cabin's radius of gyration in roll (about x)",
    )

    @classmethod
    def of_pontoons(cls, length: float, radius: float) -> Layout:
        """The layout of a craft on two pontoons of `length` and `radius`, by the stated rules (docs/vessels.md).

        - a = length / 4: each strut over the middle of its half pontoon (the quarter vessel's reading:
          a strut carries a half pontoon);
        - b = HULL_SPACING length / 2: the hulls' centrelines 2 b apart, in the proportion of the WAM-V 16
          (2.06 m on 4.9 m; sourced);
        - k_pitch = length / 4 (= a): the 0.25 L of ITTC's seakeeping practice for the pitch radius of gyration
          (a choice: no wave-adaptive craft publishes its cabin's inertia); it makes the dynamic index
          k_pitch² / a² = 1, Olley's flat-ride condition;
        - k_roll = 0.35 times the beam over the pontoons, 2 (b + radius) (a choice, from the 0.35-0.40 B of
          ITTC's practice).
        """
        a, b = length / 4.0, HULL_SPACING * length / 2.0
        return cls(strut_x=a, strut_y=b, pitch_gyradius=length / 4.0, roll_gyradius=0.35 * 2.0 * (b + radius))


def craft_points(length: float) -> tuple[Point, ...]:
    """The named points of a craft of `length`: the bow (x = length / 2) and the crew's seat, forward of the centre at
    x = length / 6 on the centreline (a choice), beside the centre every model has."""
    return (Point("bow", length / 2.0), Point("seat", length / 6.0))


class Point(NamedTuple):
    """A named point of the cabin (its vertical acceleration is an output)."""

    name: str
    x: float  #: [m] forward of the centre of mass
    y: float = 0.0  #: [m] to port


class Outputs(NamedTuple):
    """y = C x + Dw w + Du U over the mechanical state x, the ends' elevations w and the control forces U."""

    names: tuple[str, ...]
    units: tuple[str, ...]
    C: np.ndarray  #: (n_out, n_x)
    Dw: np.ndarray  #: (n_out, n_ends)
    Du: np.ndarray | None = None  #: (n_out, n_ends): 0 with the forces on the pontoons; the cabin's in the struts


@dataclass(frozen=True)
class VesselModel:
    """The quarter, half or whole vessel (see the module docstring).

    Parameters
    ----------
    kind : {"quarter", "half", "whole"}
    vessel : VesselParams
        Table 1 per strut: ms (a quarter of the cabin), mu (a half pontoon), ks, bs, kp.
    layout : Layout
    points : sequence of Point
        Named points of the cabin whose vertical acceleration is an output (``acc_<name>``); the
        centre (``centre``) is always one.
    """

    kind: str = "whole"
    vessel: VesselParams = dataclasses.field(default_factory=VesselParams)
    layout: Layout = dataclasses.field(default_factory=Layout)
    points: tuple[Point, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InvalidValue("kind", self.kind, f"one of {', '.join(KINDS)}")
        pts = tuple(Point(*p) for p in self.points)
        names = [p.name for p in pts]
        if len(set(names)) != len(names) or any(not n or not n.isidentifier() for n in names):
            raise InvalidValue("points", names, "distinct identifiers")
        for p in pts:
            if not (math.isfinite(p.x) and math.isfinite(p.y)):
                raise InvalidValue(f"points[{p.name}]", (p.x, p.y), "finite coordinates", "m")
        if "centre" not in names:
            pts = (Point("centre", 0.0, 0.0), *pts)
        object.__setattr__(self, "points", pts)

    # ---- geometry
    @property
    def ends(self) -> tuple[Point, ...]:
        """The struts and the pontoon ends under them, in the state's order."""
        a, b = self.layout.strut_x, self.layout.strut_y
        return tuple(Point(n, sx * a, sy * b) for n, sx, sy in _ENDS[self.kind])

    @property
    def dofs(self) -> tuple[str, ...]:
        """The cabin's coordinates q: heave [m], pitch [rad], roll [rad] (as the kind has them)."""
        return _DOFS[self.kind]

    @property
    def states(self) -> tuple[str, ...]:
        """Names of the mechanical state [q', zu', q, zu]."""
        e = [p.name for p in self.ends]
        return (*(f"{d}_dot" for d in self.dofs), *(f"zu_dot_{n}" for n in e), *self.dofs, *(f"zu_{n}" for n in e))

    def kinematics(self, points: Sequence[Point]) -> np.ndarray:
        """The rows (1, x, y) (as many as the cabin's coordinates): vertical motion of `points` from q."""
        return np.array([[1.0, p.x, p.y][: len(self.dofs)] for p in points])

    @property
    def T(self) -> np.ndarray:
        """(n_ends, n_q): the cabin's vertical motion at the struts."""
        return self.kinematics(self.ends)

    @property
    def mass_matrix(self) -> np.ndarray:
        """diag(m, m k_pitch², m k_roll²) of the cabin, m = n_ends ms."""
        m = len(self.ends) * self.vessel.ms
        lay = self.layout
        return np.diag([m, m * lay.pitch_gyradius**2, m * lay.roll_gyradius**2][: len(self.dofs)])

    # ---- the equations of motion
    def force_mechanics(self, added_mass=None, stop_stiffness=None, stop_damping=None) -> tuple[np.ndarray, np.ndarray]:
        """x' = A x + B F over x = [q', zu', q, zu] under the pontoons' forces F (one per end, on the pontoon masses).

        The vessel without its water: what the vessel FMU integrates, the pontoon FMUs giving F (the
        quarter vessel's `wavecat.plant.vessel_state_space`). `added_mass` [kg] (one per end, or None
        for none) adds the water's inertia to each pontoon mass; `stop_stiffness` [N/m] and
        `stop_damping` [N s/m] (one per strut, or None) a spring and damper in parallel with each strut
        (an end stop it is on, `wavecat.stops`).
        """
        p, T = self.vessel, self.T
        nq, ne = T.shape[1], T.shape[0]
        mu = np.full(ne, p.mu) if added_mass is None else p.mu + np.asarray(added_mass, dtype=float).reshape(ne)
        ks = p.ks + (0.0 if stop_stiffness is None else np.asarray(stop_stiffness, dtype=float).reshape(ne))
        bs = p.bs + (0.0 if stop_damping is None else np.asarray(stop_damping, dtype=float).reshape(ne))
        Minv = np.linalg.inv(self.mass_matrix)
        # f = -ks (T q - zu) - bs (T q' - zu'): the struts' forces on the cabin, per state
        Ks, Bs = np.diag(np.broadcast_to(ks, (ne,))), np.diag(np.broadcast_to(bs, (ne,)))
        f = np.hstack([-Bs @ T, Bs, -Ks @ T, Ks])
        n = 2 * (nq + ne)
        A = np.zeros((n, n))
        A[:nq, :] = Minv @ T.T @ f
        A[nq : nq + ne, :] = -f / mu[:, None]
        A[nq + ne :, : nq + ne] = np.eye(nq + ne)
        B = np.zeros((n, ne))
        B[nq : nq + ne, :] = np.diag(1.0 / mu)
        return A, B

    def strut_input(self, added_mass=None) -> np.ndarray:
        """(n_x, n_ends): x' from a force f_i at each strut, on the cabin at the strut and -f_i on its pontoon mass."""
        T, mu = self.T, self.vessel.mu
        nq, ne = T.shape[1], T.shape[0]
        m = np.full(ne, mu) if added_mass is None else mu + np.asarray(added_mass, dtype=float).reshape(ne)
        S = np.zeros((2 * (nq + ne), ne))
        S[:nq] = np.linalg.solve(self.mass_matrix, T.T)
        S[nq : nq + ne] = -np.diag(1.0 / m)
        return S

    def mechanics(self, force_at: str = "pontoon") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x' = A x + Bu U + Bw w over x = [q', zu', q, zu] (U, w: one per end): the linear pontoon
        F_i = -kp (zu_i - w_i) (+ U_i with the force on the pontoon) in `force_mechanics`; with `force_at` ``strut``
        (`wavecat.plant.FORCE_AT`) U_i acts in strut i instead (`strut_input`)."""
        A, Bp = self.force_mechanics()
        nq, ne = len(self.dofs), len(self.ends)
        kp = self.vessel.kp
        A[nq : nq + ne, nq + ne + nq :] -= kp / self.vessel.mu * np.eye(ne)
        Bu = self.strut_input() if check_force_at(force_at) == "strut" else Bp
        return A, Bu, Bp * kp

    def strut_rates(self) -> np.ndarray:
        """(n_ends, n_x): each strut's relative velocity T q' - zu' (what a damper in it opposes)."""
        nq, ne = len(self.dofs), len(self.ends)
        R = np.zeros((ne, 2 * (nq + ne)))
        R[:, :nq], R[:, nq : nq + ne] = self.T, -np.eye(ne)
        return R

    def outputs(self, force_at: str = "pontoon") -> Outputs:
        """Every output of the vessel, y = C x + Dw w + Du U (Du: the cabin's accelerations with the forces in the
        struts, `force_at`; zero with them on the pontoons).

        ``<dof>_acc`` (heave [m/s²], pitch and roll [rad/s²]), ``<dof>`` (heave [m], pitch and roll
        [rad]), ``acc_<point>`` (the vertical acceleration of the cabin at each named point [m/s²]),
        then per end ``acc_<end>`` (the cabin above the strut), ``travel_<end>`` (T q - zu) and
        ``pontoon_<end>`` (zu - w) [m].
        """
        A, Bu, _ = self.mechanics(force_at)
        nq, ne = len(self.dofs), len(self.ends)
        n = A.shape[0]
        acc, acc_u = A[:nq], Bu[:nq]  # q'' from the state, and from U in the struts (w acts on the pontoons)
        names, units, rows, dw, du = [], [], [], [], []

        def add(name, unit, row, drow=None, urow=None):
            names.append(name), units.append(unit), rows.append(row)
            dw.append(np.zeros(ne) if drow is None else drow)
            du.append(np.zeros(ne) if urow is None else urow)

        for i, d in enumerate(self.dofs):
            add(f"{d}_acc", "m/s2" if d == "heave" else "rad/s2", acc[i], None, acc_u[i])
        for i, d in enumerate(self.dofs):
            add(d, "m" if d == "heave" else "rad", np.eye(n)[nq + ne + i])
        for p in self.points:
            kin = self.kinematics([p])[0]
            add(f"acc_{p.name}", "m/s2", kin @ acc, None, kin @ acc_u)
        Tacc, Tacc_u = self.T @ acc, self.T @ acc_u
        for i, e in enumerate(self.ends):
            add(f"acc_{e.name}", "m/s2", Tacc[i], None, Tacc_u[i])
        for i, e in enumerate(self.ends):
            row = np.zeros(n)
            row[nq + ne : nq + ne + nq] = self.T[i]
            row[2 * nq + ne + i] = -1.0
            add(f"travel_{e.name}", "m", row)
        for i, e in enumerate(self.ends):
            row = np.zeros(n)
            row[2 * nq + ne + i] = 1.0
            add(f"pontoon_{e.name}", "m", row, -np.eye(ne)[i])
        return Outputs(tuple(names), tuple(units), np.array(rows), np.array(dw), np.array(du))

    def group_outputs(self, group: str) -> tuple[str, ...]:
        """The outputs of one of `GROUPS`: one per end."""
        if group not in GROUPS:
            raise InvalidValue("group", group, f"one of {', '.join(GROUPS)}")
        return tuple(f"{group}_{e.name}" for e in self.ends)

    def design_model(self, wave: WaveParams | None = None, force_at: str = "pontoon") -> PlantModel:
        """The LQR's design model: the mechanics with one eq (3) state per end (independent), as `PlantModel`.

        x = [q', zu', q, zu, w] (for the quarter vessel: eq 4, [zs', zu', zs, zu, w]); U: one force per end, on
        its pontoon or in its strut (`force_at`); G: each end's white noise; C, D: the `GROUPS` outputs (acc,
        travel, pontoon per end; D the accelerations' share of U in the struts).
        """
        wv = wave if wave is not None else WaveParams()
        A, Bu, Bw = self.mechanics(force_at)
        n, ne = A.shape[0], len(self.ends)
        Af = np.zeros((n + ne, n + ne))
        Af[:n, :n], Af[:n, n:] = A, Bw
        Af[n:, n:] = -wave_rate(wv) * np.eye(ne)
        B = np.vstack([Bu, np.zeros((ne, ne))])
        G = np.vstack([np.zeros((n, ne)), wave_diffusion(wv) * np.eye(ne)])
        out = self.outputs(force_at)
        idx = [out.names.index(name) for g in GROUPS for name in self.group_outputs(g)]
        C = np.hstack([out.C[idx], out.Dw[idx]])
        return PlantModel(Af, B, G, C, out.Du[idx])


def eq3_delays(model: VesselModel, wave: WaveParams | None = None) -> np.ndarray:
    """[s] The delay of each end behind the foremost under eq (3): its distance aft over v."""
    v = (wave if wave is not None else WaveParams()).v
    x = np.array([e.x for e in model.ends])
    return (x.max() - x) / v
