"""The control force in the suspension strut (wavecat.plant.FORCE_AT = strut): eq (2) with the strut's force, the
LQR with the cross weight N of eq (15), the accelerometer's reading of the held force, and the vessel integrator."""

import numpy as np
import pytest
import scipy.linalg

from wavecat.analysis import stationary_covariance, stationary_rms
from wavecat.estimator import LqgController, kalman_design
from wavecat.lqr import lqr_design, lqr_gain, lqr_weights
from wavecat.params import LqrWeights, VesselParams
from wavecat.plant import VesselIntegrator, state_space, strut_column, vessel_state_space, zoh_discretize
from wavecat.presets import PRESETS
from wavecat.sensors import SensorParams, measurement

SC = PRESETS["paper-as-printed"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_strut_force_enters_eq2_up_on_the_cabin_and_down_on_the_pontoon(seed):
    rng = np.random.default_rng(seed)
    p = VesselParams(ms=10 + rng.random(), mu=30 + rng.random(), ks=4000 + rng.random(), bs=250.0, kp=15000.0)
    m = state_space(p, force_at="strut")
    x = rng.normal(size=5)
    zs_d, zu_d, zs, zu, w = x
    U = rng.normal() * 100
    xdot = m.A @ x + m.B.ravel() * U
    zs_dd = (-p.ks * (zs - zu) - p.bs * (zs_d - zu_d) + U) / p.ms
    zu_dd = (p.ks * (zs - zu) + p.bs * (zs_d - zu_d) - p.kp * (zu - w) - U) / p.mu
    np.testing.assert_allclose(xdot[:4], [zs_dd, zu_dd, zs_d, zu_d], rtol=1e-12)
    np.testing.assert_allclose(m.C @ x + m.D.ravel() * U, [zs_dd, zs - zu, zu - w], rtol=1e-12)
    with pytest.raises(ValueError, match="force_at"):
        state_space(p, force_at="hull")


@pytest.mark.parametrize("weights", [LqrWeights(), SC.weights, LqrWeights(e1=3e4, e2=1e3, e3=0.5, R=1e-3)])
def test_the_strut_lqr_with_its_cross_weight_is_the_transformed_problem(weights):
    """With N = C^T E D != 0, the LQR is the plain one of A - B R^-1 N^T, Q - N R^-1 N^T (a second route), and the
    stationary cost e3 acc² + e1 travel² + e2 pontoon² + R U² (Lyapunov, y = (C - D K) x) is its minimum,
    trace(G^T P G)."""
    plant = state_space(SC.vessel, SC.wave, "strut")
    Q, R, N = lqr_weights(plant, weights)
    assert N.any() and R[0, 0] == pytest.approx(weights.R + weights.e3 / SC.vessel.ms**2, rel=1e-14)
    Ri = np.linalg.inv(R)
    P = scipy.linalg.solve_continuous_are(plant.A - plant.B @ Ri @ N.T, plant.B, Q - N @ Ri @ N.T, R)
    K = Ri @ (plant.B.T @ P + N.T)
    res = lqr_design(plant, weights)
    np.testing.assert_allclose(res.K, K, rtol=1e-8, atol=1e-10 * np.abs(K).max())
    np.testing.assert_allclose(lqr_gain(plant, weights), K, rtol=1e-8, atol=1e-10 * np.abs(K).max())

    def cost(k):
        r = stationary_rms(plant, k)
        return weights.e3 * r.acc**2 + weights.e1 * r.travel**2 + weights.e2 * r.pontoon**2 + weights.R * r.U**2

    best = cost(res.K)
    assert best == pytest.approx((plant.G.T @ P @ plant.G).item(), rel=1e-7)
    rng = np.random.default_rng(1)
    for _ in range(5):  # every nearby gain costs more
        assert cost(res.K * (1 + 1e-2 * rng.normal(size=5))) > best


def test_the_strut_rms_of_the_acceleration_includes_the_force():
    plant = state_space(SC.vessel, SC.wave, "strut")
    K = lqr_design(plant, SC.weights).K
    S = stationary_covariance(plant, K)
    row = plant.A[0] - plant.B[0, 0] * K.ravel()  # zs'' = A[0] x + U / ms, U = -K x
    assert stationary_rms(plant, K).acc == pytest.approx(float(np.sqrt(row @ S @ row)), rel=1e-13)


def test_the_integrator_steps_the_strut_force_exactly_and_reads_it_in_the_acceleration():
    v = SC.vessel
    integ = VesselIntegrator(v, [0.1, -0.2, 0.01, 0.003])
    x0 = integ.x.copy()
    assert integ.acceleration() == pytest.approx(vessel_state_space(v)[0][0] @ x0, rel=1e-15)  # none before a step
    A, B = vessel_state_space(v)
    Phi, G = zoh_discretize(A, np.column_stack([B, strut_column(v)]), 0.004)
    integ.step(12.0, 0.004, strut=-30.0)
    np.testing.assert_allclose(integ.x, Phi @ x0 + G @ [12.0, -30.0], rtol=1e-13)
    assert integ.acceleration() == pytest.approx(A[0] @ integ.x - 30.0 / v.ms, rel=1e-13)
    with pytest.raises(ValueError, match="strut"):
        integ.step(0.0, 0.001, strut=float("nan"))


def test_a_constant_strut_force_compresses_the_strut_by_u_over_ks_and_keeps_the_centre_of_mass():
    """Free masses (F = 0): the force inside the strut cannot move the centre of mass; the travel settles at U/ks."""
    v = SC.vessel
    integ = VesselIntegrator(v)
    for _ in range(4000):
        integ.step(0.0, 0.005, strut=50.0)
    zs_d, zu_d, zs, zu = integ.x
    assert zs - zu == pytest.approx(50.0 / v.ks, rel=1e-9)
    assert v.ms * zs + v.mu * zu == pytest.approx(0.0, abs=1e-9 * v.ms * abs(zs))
    assert v.ms * zs_d + v.mu * zu_d == pytest.approx(0.0, abs=1e-9 * v.ms * abs(zs))


def test_the_filter_takes_the_held_force_out_of_the_accelerometer():
    """The plant steps as the filter's model does, without noise, from the state the filter starts at: every
    innovation is zero, and the estimate stays on the state to rounding, only if the filter takes D u_(k-1) out
    of the accelerometer's reading (which includes it). A filter blind to D is misled by the force."""
    plant = state_space(SC.vessel, SC.wave, "strut")
    period = 0.01
    meas = measurement(SC.vessel, SensorParams(acc_bias_walk=0.0), period, "strut")
    assert meas.D[0] == pytest.approx(1.0 / SC.vessel.ms) and not meas.D[1:].any()
    kal = kalman_design(plant, meas, period)
    A, B = plant.A, plant.B.ravel()
    np.testing.assert_allclose(kal.Gam, zoh_discretize(A, B, period)[1], rtol=1e-10, atol=1e-16)
    K = lqr_design(plant, SC.weights).K
    x0 = np.array([0.05, -0.1, 0.004, -0.002, 0.01])
    errors = {}
    for name, D in (("with D", meas.D), ("blind", None)):
        ctrl = LqgController(K, kal, D=D)
        ctrl.xp = x0.copy()
        x, u_prev, err = x0.copy(), 0.0, 0.0
        for _ in range(200):
            u = ctrl.update(meas.C @ x + meas.D * u_prev)
            err = max(err, np.abs(ctrl.estimate - x).max())
            x, u_prev = kal.Phi @ x + kal.Gam * u, u
        errors[name] = err
    assert errors["with D"] < 1e-12 * np.abs(x0).max()
    assert errors["blind"] > 1e-4


def test_no_force_in_the_strut_moves_the_cabins_acceleration_at_the_pontoons_wave_hop_frequency():
    """The invariant point of a force between two masses (Hedrick and Butsuen 1990), derived by hand: the strut's
    forces cancel in ms zs'' + mu zu'' = -kp (zu - w), so at w1 = sqrt(kp / mu) the cabin's acceleration per unit
    elevation is kp / ms for every gain. The pontoon's force enters that sum, and moves it."""
    from wavecat.analysis import record_rms

    v = SC.vessel
    w1 = np.sqrt(v.kp / v.mu)
    rng = np.random.default_rng(7)
    for force_at, invariant in (("strut", True), ("pontoon", False)):
        plant = state_space(v, SC.wave, force_at)
        K0 = lqr_design(plant, SC.weights).K
        gains = [None, K0, *(K0 * (1 + 0.3 * rng.normal(size=5)) for _ in range(4))]
        h = [record_rms(plant, [w1], [np.sqrt(2.0)], K).acc for K in gains]  # |H(j w1)|, the RMS of a unit cosine
        if invariant:
            np.testing.assert_allclose(h, v.kp / v.ms, rtol=1e-9)
        else:
            assert h[0] == pytest.approx(v.kp / v.ms, rel=1e-9) and abs(h[1] / h[0] - 1.0) > 0.1


def test_eq21s_feasible_set_is_narrow_for_a_strut_force():
    """docs/control.md: minimising the largest ratio of eq (21) gives 0.958 on the paper's model with the force in the
    strut (at the weights below, found by differential evolution) and 0.551 with it in the pontoon; 800 random
    weights over eq (20)'s box find no strut gain below it."""
    from wavecat.tuning import AnalyticFitness

    strut = AnalyticFitness(SC, "strut")
    best = strut.evaluate((0.999e6, 6.25217265e5, 1.01e-2))  # inside eq (20)'s open box
    assert best.fitness.feasible and max(best.fitness.ratios) == pytest.approx(0.9579, abs=5e-4)
    rng = np.random.default_rng(0)
    worst = [max(strut.evaluate(10 ** rng.uniform(-2, 6, 3)).fitness.ratios) for _ in range(800)]
    assert min(worst) > 0.9579 - 1e-3
    pontoon = AnalyticFitness(SC).evaluate((0.999e6, 0.999e6, 5.783))
    assert max(pontoon.fitness.ratios) == pytest.approx(0.5515, abs=5e-4)
