"""The half and whole vessel as the vessel FMUs step them: the cabin and the pontoon masses under the pontoons' forces.

`wavecat.vessels.VesselModel.force_mechanics` is the vessel without its water, x' = A x + B F over
x = [q', zu', q, zu] with one pontoon force F_i per end; the pontoon FMUs (one instance per end)
compute F_i, its tangent stiffness k_i = -dF_i/dzu_i and the water's added mass m_i. This is the
quarter vessel's `wavecat.plant.VesselIntegrator` with one pontoon per end: within a step of h the
force of end i is F_i - k_i (zu_i(t) - zu_i(t_k)) on a pontoon mass mu + m_i, integrated exactly (ZOH),
so a stiff pontoon and an added mass above mu stay stable and the step size is free.

The ZOH matrices are cached per (h, k, m); k and m are rounded to four significant digits first, as
the quarter's are (its Notes give the error bound). With one varying pontoon per end (the gas or the
floating pontoon) a step can miss the cache: one matrix exponential of the whole vessel (18 x 18)
then costs about 30 us (against 7 us for a cached step; `make bench`).
"""

from __future__ import annotations

import math

import numpy as np

from .plant import zoh_discretize
from .stops import EndStops
from .vessels import VesselModel

__all__ = ["VesselBodyIntegrator", "PLANT_OUTPUTS"]

PLANT_OUTPUTS = ("dof", "dof_dot", "dof_acc", "acc_point", "acc_end", "travel", "zu", "zu_dot", "stop_force",
                 "strut_force")  # fmt: skip
"""The kinds of output of the vessel body, in `VesselBodyIntegrator.names`' order (see there)."""


def _round4(values: np.ndarray) -> tuple[float, ...]:
    return tuple(float(f"{v:.4g}") if v != 0.0 else 0.0 for v in values.tolist())


class VesselBodyIntegrator:
    """Exact stepping of a `VesselModel` (quarter, half or whole) under its pontoons' forces.

    Parameters
    ----------
    model : VesselModel
    x0 : array_like, optional
        Initial state [q', zu', q, zu] (default: rest at equilibrium).
    stops : EndStops, optional
        The struts' stroke and end stops (`wavecat.stops`; default None: no stops, eq 2).

    Attributes
    ----------
    names : tuple of str
        The outputs, from `outputs`: ``heave``, ``pitch``, ``roll`` [m, rad] (as the kind has them),
        their ``_dot`` and ``_acc``; ``acc_<point>`` for every named point; per end ``acc_<end>``
        (the cabin above the strut), ``travel_<end>`` (strut travel, cabin minus pontoon mass),
        ``zu_<end>`` and ``zu_dot_<end>`` (the pontoon mass), ``stop_force_<end>`` (the end stop's force on
        the cabin, 0 off the stops), ``strut_force_<end>`` (an actuator's force in the strut over the last step,
        `step`'s ``strut``; the accelerations include it, as the quarter vessel's do).
    units : tuple of str
    """

    def __init__(self, model: VesselModel, x0=None, stops: EndStops | None = None):
        self.model = model
        self.stops = stops
        self.A, self.B = model.force_mechanics()
        n, self.ne = self.A.shape[0], len(model.ends)
        self.nq = len(model.dofs)
        self.x = np.zeros(n) if x0 is None else np.array(x0, dtype=float).reshape(n)
        self._zu = slice(2 * self.nq + self.ne, n)
        self._cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._last: tuple = (None, None)  # (the last step's h, k and m as given, its cache key)
        self.names, self.units, self.C, self.S = self._outputs()
        self._T = np.hstack([model.T, -np.eye(self.ne)])  # the struts' travel from [q, zu] (and rate from [q', zu'])
        self.strut = np.zeros(self.ne)  #: the actuators' forces in the struts over the last step [N]
        self._no_strut = np.zeros(self.ne)  # never written: `strut` is replaced, not filled
        # the accelerations' share of a force in each strut (the stops' columns of S), and the strut_force rows
        self.Ss = np.vstack([self.S[: len(self.names) - 2 * self.ne], np.zeros((self.ne, self.ne)), np.eye(self.ne)])

    def _outputs(self) -> tuple[tuple[str, ...], tuple[str, ...], np.ndarray, np.ndarray]:
        out = self.model.outputs()  # its accelerations are the cabin's rows of A: the state's alone
        eye = np.eye(self.A.shape[0])
        dofs, ends = self.model.dofs, [e.name for e in self.model.ends]
        rate = {"heave": "m/s", "pitch": "rad/s", "roll": "rad/s"}
        names, units, rows = [], [], []
        for i, d in enumerate(dofs):
            names.append(d), units.append(out.units[out.names.index(d)]), rows.append(eye[self.nq + self.ne + i])
        for i, d in enumerate(dofs):
            names.append(f"{d}_dot"), units.append(rate[d]), rows.append(eye[i])
        picked = [f"{d}_acc" for d in dofs] + [f"acc_{p.name}" for p in self.model.points]
        picked += [f"acc_{e}" for e in ends] + [f"travel_{e}" for e in ends]
        for name in picked:
            k = out.names.index(name)
            names.append(name), units.append(out.units[k]), rows.append(out.C[k])
        for i, e in enumerate(ends):
            names.append(f"zu_{e}"), units.append("m"), rows.append(eye[self._zu][i])
        for i, e in enumerate(ends):
            names.append(f"zu_dot_{e}"), units.append("m/s"), rows.append(eye[self.nq + i])
        # the stops' forces act on the cabin: the accelerations' share of them (the strut input's q'' rows, seen
        # through each acceleration's kinematics), zero for the other outputs
        q_acc = self.model.strut_input()[: self.nq]
        kin = {f"{d}_acc": np.eye(self.nq)[i] for i, d in enumerate(dofs)}
        kin.update({f"acc_{p.name}": self.model.kinematics([p])[0] for p in self.model.points})
        kin.update({f"acc_{e.name}": self.model.T[i] for i, e in enumerate(self.model.ends)})
        S = np.array([kin[n] @ q_acc if n in kin else np.zeros(self.ne) for n in names])
        for kind in ("stop_force", "strut_force"):
            for e in ends:
                names.append(f"{kind}_{e}"), units.append("N"), rows.append(np.zeros_like(eye[0]))
        S = np.vstack([S, np.eye(self.ne), np.zeros((self.ne, self.ne))])
        return tuple(names), tuple(units), np.array(rows), S

    def step(self, F, h: float, stiffness=None, added_mass=None, strut=None) -> np.ndarray:
        """Advance by h [s] under F_i(t) = F_i - stiffness_i (zu_i(t) - zu_i(t_k)); return the new state.

        Parameters
        ----------
        F : (n_ends,) array_like
            The pontoons' forces at the start of the step [N].
        h : float
            Step [s], finite and > 0.
        stiffness : (n_ends,) array_like, optional
            Tangent stiffness -dF_i/dzu_i [N/m] (default 0: F held over the step).
        added_mass : (n_ends,) array_like, optional
            The water's added mass on each pontoon mass [kg], finite and >= 0 (default 0).
        strut : (n_ends,) array_like, optional
            An actuator's force in each strut [N], up on the cabin and down on the pontoon mass, held over the
            step (default 0: the paper's, the force on the pontoon).
        """
        ne = self.ne
        F = np.asarray(F, dtype=float).reshape(ne)
        k = np.zeros(ne) if stiffness is None else np.asarray(stiffness, dtype=float).reshape(ne)
        m = np.zeros(ne) if added_mass is None else np.asarray(added_mass, dtype=float).reshape(ne)
        raw = (h, k.tobytes(), m.tobytes())
        if raw != self._last[0]:  # the rounding of the cache key, once per change of the pontoons' values
            self._last = (raw, (h, _round4(k), _round4(m)))
        base = self._last[1]
        u = F + np.array(base[1]) * self.x[self._zu]  # the inputs held over the step: F_i(t) = u_i - k_i zu_i(t)
        if strut is None:  # the paper's: no force in the struts (the hot path pays no check)
            s = self._no_strut
        else:
            s = np.asarray(strut, dtype=float).reshape(ne)
            if not np.all(np.isfinite(s)):
                raise ValueError(f"strut = {s.tolist()!r} N is invalid: must be finite forces")
        self.strut = s
        if self.stops is None:
            self.x = self._advance(self.x, h, base, (), u, s)
            return self.x
        n = self.nq + self.ne
        self.x = self.stops.step(self.x, h, lambda x, t, r, c: self._advance(x, t, base, r, u, s, c),
                                 lambda x: self._T @ x[n:])  # fmt: skip
        return self.x

    def _advance(self, x, h, base, stops, u, strut, cache=True) -> np.ndarray:
        """x after h under the held inputs u and strut forces, the struts on `stops` (one regime per strut, or ()
        for none)."""
        pushed = bool(strut.any())
        Phi, Gam = self._matrices(h, base, stops, cache, pushed)
        if any(stops) or pushed:  # the struts' constant forces: the stops' k sigma_i stroke and the actuators'
            on = np.array(stops, dtype=float) if any(stops) else np.zeros(self.ne)
            u = np.concatenate([u, self.stops.stiffness * self.stops.stroke * on + strut if any(stops) else strut])
        return Phi @ x + Gam @ u

    def _matrices(self, h, base, stops, cache=True, pushed=False) -> tuple[np.ndarray, np.ndarray]:
        """The ZOH matrices of a step of h with the rounded (k, m) of `base`, the struts on `stops`, and (`pushed`)
        the struts' forces as inputs."""
        key = (h, *base[1:], stops, pushed) if any(stops) or pushed else (h, *base[1:])
        mats = self._cache.get(key) if cache else None
        if mats is None:
            if not (math.isfinite(h) and h > 0.0):
                raise ValueError(f"step h = {h!r} s is invalid: must be a finite number in (0, inf)")
            k, m = base[1], base[2]
            bad = [f"added_mass[{i}] = {v!r} kg" for i, v in enumerate(m) if not (math.isfinite(v) and v >= 0)]
            bad += [f"stiffness[{i}] = {v!r} N/m" for i, v in enumerate(k) if not math.isfinite(v)]
            if bad:
                raise ValueError(f"{bad[0]} is invalid: must be a finite number (added mass in [0, inf))")
            if len(self._cache) > 4096:  # varying pontoons must not grow the cache forever
                self._cache.clear()
            on = np.abs(np.array(stops, dtype=float)) if any(stops) else None
            if any(m) or on is not None:  # an added mass, or a strut on its stop (wavecat.stops)
                sk, sb = (None, None) if on is None else (self.stops.stiffness * on, self.stops.damping * on)
                A, B = self.model.force_mechanics(np.array(m) if any(m) else None, sk, sb)
            else:
                A, B = self.A, self.B
            kr = np.array(k)
            if kr.any():
                A = A.copy()
                A[:, self._zu] -= B * kr  # F_i - k_i zu_i: the contact's part within the step
            if on is not None or pushed:  # the struts' constant forces (stops, actuators), one input per strut
                B = np.hstack([B, self.model.strut_input(np.array(m))])
            mats = zoh_discretize(A, B, h)
            if cache:
                self._cache[key] = mats
        return mats

    def stop_forces(self) -> np.ndarray:
        """The end stops' forces on the cabin now [N], one per strut (0 off the stops, and without stops)."""
        if self.stops is None:
            return np.zeros(self.ne)
        n = self.nq + self.ne
        return self.stops.forces(self._T @ self.x[n:], self._T @ self.x[:n])

    def outputs(self) -> np.ndarray:
        """The values of `names` now: the state's (the pontoons' forces act on the pontoon masses), the stops' and the
        actuators' in the struts over the last step."""
        y = self.C @ self.x
        if self.strut.any():
            y = y + self.Ss @ self.strut
        return y if self.stops is None else y + self.S @ self.stop_forces()
