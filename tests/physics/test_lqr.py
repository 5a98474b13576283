"""Eqs (14)-(18): K from wavecat.lqr vs an ARE solved in the test with scipy."""

import numpy as np
import pytest
import scipy.linalg

from wavecat.lqr import lqr_design, lqr_weights
from wavecat.params import LqrWeights, WaveParams
from wavecat.plant import state_space
from wavecat.presets import PRESETS

CASES = [
    (WaveParams(), LqrWeights()),  # paper optimum, printed R
    (WaveParams(f0=0.03364), LqrWeights(R=9.258e-4)),  # paper-reported
    (WaveParams(f0=1.0), LqrWeights(e1=10.0, e2=1e4, e3=0.5, R=1e-4)),
]


@pytest.mark.parametrize("wave, weights", CASES)
def test_gain_matches_scipy_are(wave, weights):
    m = state_space(wave=wave)
    A, B, C = np.asarray(m.A), np.asarray(m.B), np.asarray(m.C)
    E = np.diag([weights.e3, weights.e1, weights.e2])  # y = [zs'', zs-zu, zu-w]
    Q = C.T @ E @ C
    R = np.array([[weights.R]])
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_ref = np.linalg.solve(R, B.T @ P)  # eq (17)
    res = lqr_design(m, weights)
    np.testing.assert_allclose(res.K, K_ref, rtol=1e-6, atol=1e-9 * np.abs(K_ref).max())
    # eq (18) residual, relative to the size of Q
    ric = res.P @ A + A.T @ res.P - res.P @ B @ np.linalg.solve(R, B.T) @ res.P + Q
    assert np.abs(ric).max() < 1e-8 * max(1.0, np.abs(Q).max())
    np.testing.assert_allclose(np.sort_complex(res.poles), np.sort_complex(np.linalg.eigvals(A - B @ res.K)))
    assert np.all(res.poles.real < 0)
    # the wave mode is uncontrollable: its eigenvalue -2 pi f0 stays in the closed loop
    assert np.min(np.abs(res.poles + 2 * np.pi * wave.f0)) < 1e-8


def test_quadratic_form_is_eq14():
    m = state_space()
    w = LqrWeights(e1=3.0, e2=5.0, e3=7.0)
    Q, R, N = lqr_weights(m, w)
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = rng.normal(size=5)
        acc, travel, pontoon = np.asarray(m.C) @ x
        assert x @ Q @ x == pytest.approx(3.0 * travel**2 + 5.0 * pontoon**2 + 7.0 * acc**2, rel=1e-12)
    assert R.tolist() == [[0.01]]
    assert np.all(N == 0)


def test_unknown_keyword_raises():
    with pytest.raises(TypeError):
        lqr_design(state_space(), LqrWeights(), method="foo")


def test_presets_gains_stabilise():
    for sc in PRESETS.values():
        res = lqr_design(state_space(sc.vessel, sc.wave), sc.weights)
        assert res.K.shape == (1, 5) and np.all(np.isfinite(res.K))
        assert np.all(res.poles.real < 0)


def test_control_force_is_eq16():
    from wavecat.lqr import control_force

    K = [1.0, -2.0, 3.0, -4.0, 5.0]
    x = [0.1, 0.2, 0.3, 0.4, 0.5]
    assert control_force(K, x) == pytest.approx(-(0.1 - 0.4 + 0.9 - 1.6 + 2.5), rel=1e-15)
