"""The craft's controllers at every end of the half and whole vessel (wavecat.vessels, wavecat.sensors,
wavecat.estimator, wavecat.vessel_loop): the quarter vessel's as their special case, the MIMO LQR with the force in
the struts split into quarter-vessel strut LQRs, the Kalman filter by a second method, LQG -> LQR, and the exact
sampled loop against the quarter's and against the continuous model."""

import numpy as np
import pytest
import scipy.linalg

from wavecat.estimator import kalman_design
from wavecat.lqg_loop import EstimatedLoop
from wavecat.lqr import lqr_design
from wavecat.params import LqrWeights, Scenario, VesselParams, WaveParams
from wavecat.plant import FORCE_AT, state_space
from wavecat.sampled import CoupledLoop
from wavecat.sensors import SensorNoise, SensorParams, full_state_measurement, measurement, vessel_measurement
from wavecat.vessel_analysis import closed_loop, lyapunov_rms, mimo_lqr
from wavecat.vessel_loop import VesselLoop
from wavecat.vessels import VesselModel

W = WaveParams()
E = LqrWeights()
SC = Scenario(name="test")
T = 0.01


@pytest.mark.parametrize("force_at", FORCE_AT)
def test_the_quarter_kind_is_eq_4_and_its_lqr_wherever_the_force_acts(force_at):
    q = VesselModel("quarter")
    for mine, quarter in zip(q.design_model(W, force_at), state_space(None, W, force_at), strict=True):
        np.testing.assert_allclose(mine, quarter, rtol=1e-13, atol=1e-12)
    K = mimo_lqr(q, E, W, force_at).K
    np.testing.assert_allclose(K, lqr_design(state_space(None, W, force_at), E).K, rtol=1e-9)
    mine, quarter = vessel_measurement(q, SensorParams(), T, force_at), measurement(VesselParams(), SensorParams(), T,
                                                                                     force_at)  # fmt: skip
    np.testing.assert_allclose(mine.C, quarter.C, rtol=1e-14)
    np.testing.assert_allclose(mine.D[:, 0], quarter.D, rtol=1e-14)
    for field in ("std", "bias", "walk"):
        np.testing.assert_array_equal(getattr(mine, field), getattr(quarter, field))


def test_the_half_vessel_at_dynamic_index_one_with_forces_in_the_struts_is_two_quarter_strut_lqrs():
    """k_pitch = a: a strut's force moves only its own end of the cabin (1 / ms per newton), so the MIMO LQR with
    the forces in the struts, its R + D^T E D and its N, splits into the quarter vessel's strut LQR at each end."""
    h = VesselModel("half")
    K = mimo_lqr(h, E, W, "strut").K
    Kq = lqr_design(state_space(None, W, "strut"), E).K.ravel()
    assert not np.allclose(Kq, lqr_design(state_space(None, W), E).K.ravel(), rtol=0.1)
    T_ = h.T
    P = scipy.linalg.block_diag(T_, np.eye(2), T_, np.eye(2))  # [q', zu', q, zu] -> the ends' coordinates
    Kc = K[:, :8] @ np.linalg.inv(P)
    for i in range(2):
        own = [i, 2 + i, 4 + i, 6 + i]
        np.testing.assert_allclose(Kc[i, own], Kq[:4], rtol=1e-8)
        np.testing.assert_allclose(np.delete(Kc[i], own), 0.0, atol=1e-8 * abs(Kq).max())
        assert K[i, 8 + i] == pytest.approx(Kq[4], rel=1e-8) and abs(K[i, 9 - i]) < 1e-8 * abs(Kq).max()
    # the accelerometer above a strut reads its own force alone, 1 / ms per newton
    np.testing.assert_allclose(vessel_measurement(h, SensorParams(), T, "strut").D[:2], np.eye(2) / VesselParams().ms,
                               rtol=1e-13, atol=1e-15 / VesselParams().ms)  # fmt: skip


def test_the_closed_loop_with_forces_in_the_struts_reads_them_in_the_accelerations():
    wh = VesselModel("whole")
    K = mimo_lqr(wh, E, W, "strut").K
    loop = closed_loop(wh, K, "strut")
    out = wh.outputs("strut")
    A, Bu, _ = wh.mechanics("strut")
    n = A.shape[0]
    i = loop.names.index("acc_fore_port")
    # by hand: the cabin's vertical acceleration above the fore port strut, T_0 q'' with q'' = rows of A x + B U
    want = wh.T[0] @ (A[:3] - Bu[:3] @ K[:, :n])
    np.testing.assert_allclose(loop.C[i], want, rtol=1e-12, atol=1e-12 * abs(want).max())
    assert np.abs(out.Du[out.names.index("acc_fore_port")]).max() > 0
    assert not np.any(wh.outputs().Du)  # with the forces on the pontoons no acceleration reads them


def test_the_whole_vessels_kalman_filter_by_a_second_method():
    wh = VesselModel("whole")
    for force_at in FORCE_AT:
        plant = wh.design_model(W, force_at)
        meas = vessel_measurement(wh, SensorParams(), T, force_at)
        a, b = kalman_design(plant, meas, T), kalman_design(plant, meas, T, method="iterate")
        np.testing.assert_allclose(a.L, b.L, rtol=1e-6, atol=1e-9 * np.abs(a.L).max())
        assert max(abs(a.poles)) < 1.0
        assert a.Gam.shape == (plant.A.shape[0] + 4, 4)  # one bias state per accelerometer


def _quarter_noise(loop, samples):
    noise = SensorNoise(loop.meas.std, loop.meas.bias, 7)
    return np.array([noise.draw() for _ in range(samples)])


@pytest.mark.parametrize("force_at", FORCE_AT)
def test_the_vessel_loop_of_the_quarter_kind_is_the_quarter_loop(force_at):
    q = VesselModel("quarter")
    mine = VesselLoop(q, W, E, 0.001, 10, controller="lqr", force_at=force_at).stationary_rms().rms
    quarter = CoupledLoop(SC, 0.001, 10, force_at=force_at).stationary_rms()
    lqg = VesselLoop(q, W, E, 0.001, 10, controller="lqg", force_at=force_at)
    est = EstimatedLoop(SC, 0.001, 10, force_at=force_at)
    for a, b in ((mine, quarter), (lqg.stationary_rms().rms, est.stationary_rms())):
        for key, ref in zip(("acc_end", "travel_end", "pontoon_end", "U_end"), b, strict=True):
            assert a[key] == pytest.approx(ref, rel=1e-9), key
    passive = VesselLoop(q, W, E, 0.001, 1, controller="passive").stationary_rms().rms
    assert passive["acc_end"] == pytest.approx(CoupledLoop(SC, 0.001, 1, controlled=False).stationary_rms().acc,
                                               rel=1e-10)  # fmt: skip
    # the trajectories: the same waves and sensor noise, the same samples (to the rounding of two discretisations)
    w = 0.01 * np.sin(np.arange(801) * 0.013) + 0.002 * np.random.default_rng(3).standard_normal(801)
    v = _quarter_noise(est, 81)
    a, b = lqg.run(w[:, None], v), est.run(w, v)
    for key, ref in (("acc_end", "acc"), ("travel_end", "travel"), ("pontoon_end", "pontoon"), ("U_end", "U")):
        np.testing.assert_allclose(a[key], b[ref], rtol=0, atol=1e-10 * np.abs(b[ref]).max(), err_msg=key)


@pytest.mark.parametrize("force_at", FORCE_AT)
def test_the_whole_vessels_lqg_tends_to_its_lqr_as_it_measures_everything_without_noise(force_at):
    wh = VesselModel("whole")
    lqr = VesselLoop(wh, W, E, 0.001, 10, controller="lqr", force_at=force_at).stationary_rms().rms
    n = wh.design_model(W).A.shape[0]
    exact = full_state_measurement(1e-9, 0, n)._replace(D=np.zeros((n, 4)))
    limit = VesselLoop(wh, W, E, 0.001, 10, controller="lqg", force_at=force_at, sensors=exact).stationary_rms().rms
    craft = VesselLoop(wh, W, E, 0.001, 10, controller="lqg", force_at=force_at).stationary_rms()
    for key in ("acc_fore_port", "acc_seat" if "acc_seat" in lqr else "acc_centre", "travel_aft_starboard",
                "pontoon_fore_starboard", "roll_acc", "U_aft_port"):  # fmt: skip
        assert limit[key] == pytest.approx(lqr[key], rel=1e-6), key
    assert craft.rms["acc_fore_port"] > lqr["acc_fore_port"]  # measuring costs something over knowing the state
    assert all(abs(m) < 1e-12 for m in craft.mean.values())  # no bias, no mean


def test_the_passive_vessel_loop_in_one_sea_tends_to_the_continuous_loop():
    """One eq (3) sea at every end at once (the ends' innovations fully correlated): at a fine step the sampled
    loop's RMS tends to the continuous Lyapunov RMS (the coupling's bias is O(h))."""
    wh = VesselModel("whole")
    cont = lyapunov_rms(wh, W)
    coarse, fine = (VesselLoop(wh, W, E, h, 1, controller="passive", wave_correlation=np.ones((4, 4)))
                    .stationary_rms().rms for h in (2e-3, 2e-4))  # fmt: skip
    for key in ("acc_fore_port", "travel_aft_port", "pontoon_fore_starboard"):
        err_c, err_f = abs(coarse[key] / cont[key] - 1), abs(fine[key] / cont[key] - 1)
        assert err_f < 0.003 and err_f < 0.3 * err_c, (key, err_c, err_f)
    assert fine["roll_acc"] < 1e-6 * fine["heave_acc"]  # one sea at every end: no roll (the root of rounding)


def test_bad_loop_arguments_name_the_value():
    wh = VesselModel("whole")
    with pytest.raises(ValueError, match="controller"):
        VesselLoop(wh, W, E, 0.001, controller="pid")
    with pytest.raises(ValueError, match="wave_correlation"):
        VesselLoop(wh, W, E, 0.001, wave_correlation=np.eye(3))
    with pytest.raises(ValueError, match="controller_decimation"):
        VesselLoop(wh, W, E, 0.001, 0)
