"""State-space form of the quarter-vessel model: eqs (2)-(4).

Eq (2), the two-degree-of-freedom vertical model (cabin zs on the suspension ks, bs; pontoon zu
on the pontoon stiffness kp against the wave elevation w; control force U on the pontoon)::

    ms zs'' = -ks (zs - zu) - bs (zs' - zu')
    mu zu'' =  ks (zs - zu) + bs (zs' - zu') - kp (zu - w) + U

Eq (3), the wave (see `wavecat.waves`)::

    w' = -2 pi f0 w + 2 pi sqrt(G0 v) omega(t)

Eq (4), with the paper's state and output order x = [zs', zu', zs, zu, w], y = [zs'', zs - zu, zu - w]::

    x' = A x + B U + G omega
    y  = C x + D U

The acceleration zs'' does not depend on U directly (U acts on the pontoon), so D = 0 and the
LQR cross term N = C^T E D of eq (15) is exactly zero.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .params import VesselParams, WaveParams

__all__ = ["STATES", "OUTPUTS", "PlantModel", "state_space"]

STATES = ("zs_dot", "zu_dot", "zs", "zu", "w")
"""State names in the paper's order, x = [zs', zu', zs, zu, w]."""

OUTPUTS = ("acc", "travel", "pontoon")
"""Output names: y = [zs'' (cabin acceleration), zs - zu (suspension travel), zu - w (pontoon)]."""


class PlantModel(NamedTuple):
    """Eq (4) matrices: x' = A x + B U + G omega, y = C x + D U (omega: unit-intensity white noise)."""

    A: np.ndarray  #: (5, 5) state matrix
    B: np.ndarray  #: (5, 1) control input matrix (U on the pontoon mass)
    G: np.ndarray  #: (5, 1) white-noise input matrix (eq 3)
    C: np.ndarray  #: (3, 5) output matrix
    D: np.ndarray  #: (3, 1) feed-through of U to y; zero


def state_space(vessel: VesselParams | None = None, wave: WaveParams | None = None) -> PlantModel:
    """Build the eq (4) state-space model from eq (2) and eq (3).

    Parameters
    ----------
    vessel : VesselParams, optional
        Table 1 parameters (default: Table 1).
    wave : WaveParams, optional
        Eq (3) parameters (default: `WaveParams()`).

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
    B = np.array([[0.0], [1.0 / mu], [0.0], [0.0], [0.0]])
    G = np.array([[0.0], [0.0], [0.0], [0.0], [2.0 * math.pi * math.sqrt(wv.G0 * wv.v)]])
    C = np.vstack([A[0], [0.0, 0.0, 1.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0, -1.0]])
    D = np.zeros((3, 1))
    for m in (A, B, G, C, D):
        m.setflags(write=False)
    return PlantModel(A, B, G, C, D)
