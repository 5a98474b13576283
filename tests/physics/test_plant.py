"""Eq (2)-(4) state space against matrices derived by hand from eq (2)."""

import math

import numpy as np
import pytest

from wavecat.lqr import lqr_weights
from wavecat.params import LqrWeights, VesselParams, WaveParams
from wavecat.plant import OUTPUTS, STATES, state_space


def test_order_of_states_and_outputs():
    assert STATES == ("zs_dot", "zu_dot", "zs", "zu", "w")
    assert OUTPUTS == ("acc", "travel", "pontoon")


def test_table1_matrices_by_hand():
    # Table 1: ms 13.5, mu 36, ks 4500, bs 294, kp 16000; wave f0 0.17 Hz, G0 1e-6 m, v 15.43 m/s.
    # bs/ms = 21.7777..., ks/ms = 333.333..., bs/mu = 8.1666..., ks/mu = 125, (ks+kp)/mu = 569.444...,
    # kp/mu = 444.444..., 2 pi f0 = 1.068141502..., 2 pi sqrt(G0 v) = 2 pi * 3.9281039e-3 = 0.0246810045...
    A_hand = np.array(
        [
            [-21.777777777778, 21.777777777778, -333.33333333333, 333.33333333333, 0.0],
            [8.1666666666667, -8.1666666666667, 125.0, -569.44444444444, 444.44444444444],
            [1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, -1.0681415022205],
        ]
    )
    C_hand = np.array(
        [
            [-21.777777777778, 21.777777777778, -333.33333333333, 333.33333333333, 0.0],
            [0.0, 0.0, 1.0, -1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, -1.0],
        ]
    )
    m = state_space(VesselParams(), WaveParams(f0=0.17, G0=1e-6, v=15.43))
    np.testing.assert_allclose(m.A, A_hand, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.C, C_hand, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.B.ravel(), [0.0, 1 / 36, 0.0, 0.0, 0.0], rtol=1e-15)
    np.testing.assert_allclose(m.G.ravel(), [0, 0, 0, 0, 0.0246810045103], rtol=1e-11)
    assert np.all(m.D == 0.0) and m.D.shape == (3, 1)


def test_round_number_set_by_hand():
    # ms 2, mu 4, ks 8, bs 6, kp 40, 2 pi f0 = 1, 2 pi sqrt(G0 v) = 1
    vessel = VesselParams(ms=2.0, mu=4.0, ks=8.0, bs=6.0, kp=40.0)
    wave = WaveParams(f0=1 / (2 * math.pi), G0=1 / (4 * math.pi**2), v=1.0)
    m = state_space(vessel, wave)
    A_hand = np.array(
        [
            [-3.0, 3.0, -4.0, 4.0, 0.0],
            [1.5, -1.5, 2.0, -12.0, 10.0],
            [1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, -1.0],
        ]
    )
    np.testing.assert_allclose(m.A, A_hand, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(m.C, [[-3, 3, -4, 4, 0], [0, 0, 1, -1, 0], [0, 0, 0, 1, -1]], atol=1e-15)
    np.testing.assert_allclose(m.B.ravel(), [0, 0.25, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(m.G.ravel(), [0, 0, 0, 0, 1], rtol=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_accelerations_are_eq2(seed):
    rng = np.random.default_rng(seed)
    p = VesselParams(ms=10 + rng.random(), mu=30 + rng.random(), ks=4000 + rng.random(), bs=250.0, kp=15000.0)
    m = state_space(p)
    zs_d, zu_d, zs, zu, w = rng.normal(size=5)
    U = rng.normal() * 100
    xdot = m.A @ np.array([zs_d, zu_d, zs, zu, w]) + m.B.ravel() * U
    zs_dd = (-p.ks * (zs - zu) - p.bs * (zs_d - zu_d)) / p.ms
    zu_dd = (p.ks * (zs - zu) + p.bs * (zs_d - zu_d) - p.kp * (zu - w) + U) / p.mu
    np.testing.assert_allclose(xdot[:4], [zs_dd, zu_dd, zs_d, zu_d], rtol=1e-12)
    y = m.C @ np.array([zs_d, zu_d, zs, zu, w])
    np.testing.assert_allclose(y, [zs_dd, zs - zu, zu - w], rtol=1e-12)


def test_cross_term_N_is_exactly_zero():
    m = state_space()
    _, _, N = lqr_weights(m, LqrWeights())
    assert N.shape == (5, 1)
    assert np.all(N == 0.0)  # D = 0 => N = C^T E D = 0 exactly


def test_matrices_are_read_only():
    m = state_space()
    with pytest.raises(ValueError):
        m.A[0, 0] = 1.0


def test_a_varying_contact_stiffness_is_rounded_only_in_the_correction_term():
    """The gas spring changes k every step; the integrator rounds it to 4 digits (docs: plant.py)."""
    import scipy.linalg

    from wavecat.params import VesselParams
    from wavecat.plant import VesselIntegrator, vessel_state_space

    rng = np.random.default_rng(7)
    vp = VesselParams()
    A, B = vessel_state_space(vp)
    integ = VesselIntegrator(vp)
    x = np.zeros(4)
    h = 0.005
    for _ in range(2000):
        F, k = rng.normal(0.0, 100.0), 16000.0 * (1.0 + 0.15 * rng.uniform(-1.0, 1.0))
        Ak = A - np.outer(B, [0.0, 0.0, 0.0, k])
        M = np.zeros((5, 5))
        M[:4, :4], M[:4, 4] = Ak * h, B * h
        E = scipy.linalg.expm(M)
        x = E[:4, :4] @ x + E[:4, 4] * (F + k * x[3])  # the exact step with the unrounded k
        integ.step(F, h, k)
    scale = np.abs(x).max()
    np.testing.assert_allclose(integ.x, x, rtol=0, atol=1e-4 * scale)
    assert len(integ._cache) <= 4097
