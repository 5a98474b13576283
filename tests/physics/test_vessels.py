"""The half and whole vessel (wavecat.vessels, wavecat.vessel_analysis): the quarter vessel as their special case, the
seas at the ends, the exact RMS against second methods (quadrature, time domain), the MIMO LQR and its tuning."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.signal

from wavecat.analysis import stationary_rms
from wavecat.craft import WAMV_12M
from wavecat.ga import GaOptions, ga
from wavecat.lqr import lqr_design
from wavecat.params import LqrWeights, VesselParams, WaveParams
from wavecat.plant import state_space
from wavecat.tuning import AnalyticFitness, SearchSpace
from wavecat.vessel_analysis import (
    VesselFitness,
    eq3_rms,
    group_rms,
    lyapunov_rms,
    mimo_lqr,
    record_rms,
    response,
    spectral_rms,
)
from wavecat.vessels import HULL_SPACING, Layout, Point, VesselModel, craft_points, eq3_delays
from wavecat.waves import SpectralSea, WaveGenerator

W = WaveParams()
OMEGA = np.linspace(0.05, 120.0, 400)
QUARTER = state_space()


def quarter_response(K=None):
    """The quarter vessel's (acc, travel, pontoon, U) per unit elevation, by hand from eq (4)."""
    A, B = QUARTER.A[:4, :4], QUARTER.B[:4, 0]
    k = np.zeros(5) if K is None else np.ravel(K)
    X = np.linalg.solve(1j * OMEGA[:, None, None] * np.eye(4) - (A - np.outer(B, k[:4])),
                        np.broadcast_to(QUARTER.A[:4, 4] - B * k[4], (OMEGA.size, 4))[..., None])[..., 0]  # fmt: skip
    y = X @ QUARTER.C[:, :4].T + QUARTER.C[:, 4]
    return np.column_stack([y, -(X @ k[:4]) - k[4]])


def corner_rows(names, end):
    return [names.index(f"{g}_{end}") for g in ("acc", "travel", "pontoon", "U")]


def test_the_quarter_kind_is_eq_4_and_its_lqr():
    q = VesselModel("quarter")
    for mine, paper in zip(q.design_model(W), QUARTER, strict=True):
        np.testing.assert_allclose(mine, paper, rtol=1e-13, atol=1e-12)
    K = mimo_lqr(q).K
    np.testing.assert_allclose(K, lqr_design(QUARTER, LqrWeights()).K, rtol=1e-9)
    r, s = eq3_rms(q, W, K), stationary_rms(QUARTER, K)
    for key, ref in zip(("acc_end", "travel_end", "pontoon_end", "U_end"), s, strict=True):
        assert r[key] == pytest.approx(ref, rel=1e-10)


def test_the_half_vessel_at_dynamic_index_one_is_two_quarter_vessels():
    h = VesselModel("half")  # k_pitch = a by default
    assert h.layout.pitch_gyradius == h.layout.strut_x
    K = mimo_lqr(h).K
    Kq = lqr_design(QUARTER, LqrWeights()).K.ravel()
    # in the struts' coordinates (z_fore, z_aft) = T (z, theta) the gain is the quarter vessel's at each end
    T = h.T
    P = scipy.linalg.block_diag(T, np.eye(2), T, np.eye(2))  # [q', zu', q, zu] -> corner coordinates
    Kc = K[:, :8] @ np.linalg.inv(P)
    for i in range(2):
        own = [i, 2 + i, 4 + i, 6 + i]
        np.testing.assert_allclose(Kc[i, own], Kq[:4], rtol=1e-8)
        np.testing.assert_allclose(np.delete(Kc[i], own), 0.0, atol=1e-8 * abs(Kq).max())
        assert K[i, 8 + i] == pytest.approx(Kq[4], rel=1e-8) and abs(K[i, 9 - i]) < 1e-8 * abs(Kq).max()
    for gain, Kquarter in ((None, None), (K, Kq)):
        names, H = response(h, OMEGA, gain)
        Hq = quarter_response(Kquarter)
        for i, end in enumerate(("fore", "aft")):
            rows = corner_rows(names, end)
            np.testing.assert_allclose(H[:, rows, i], Hq, rtol=1e-9, atol=1e-12 * np.abs(Hq).max())
            np.testing.assert_allclose(H[:, rows, 1 - i], 0.0, atol=1e-9 * np.abs(Hq).max())


@pytest.mark.parametrize("pitch_gyradius", [0.3, 0.6, 0.9])
def test_the_whole_vessel_with_one_sea_at_every_end_is_the_quarter_vessel(pitch_gyradius):
    wh = VesselModel("whole", layout=dataclasses.replace(Layout(), pitch_gyradius=pitch_gyradius))
    for gain, Kq in ((None, None), (mimo_lqr(wh).K, lqr_design(QUARTER, LqrWeights()).K)):
        names, H = response(wh, OMEGA, gain)
        common = H.sum(axis=2)  # the same elevation at the four ends
        Hq = quarter_response(Kq)
        for end in ("fore_port", "fore_starboard", "aft_port", "aft_starboard"):
            np.testing.assert_allclose(common[:, corner_rows(names, end)], Hq, rtol=1e-8, atol=1e-11 * np.abs(Hq).max())
        np.testing.assert_allclose(common[:, [names.index("pitch_acc"), names.index("roll_acc")]], 0.0,
                                   atol=1e-9 * np.abs(Hq).max())  # fmt: skip


def test_the_whole_vessel_at_dynamic_index_one_in_head_seas_is_a_quarter_vessel_per_end():
    wh = VesselModel("whole")
    for gain, Kq in ((None, None), (mimo_lqr(wh).K, lqr_design(QUARTER, LqrWeights()).K)):
        names, H = response(wh, OMEGA, gain)
        Hq = quarter_response(Kq)
        for end, cols in (("fore_port", [0, 1]), ("aft_starboard", [2, 3])):  # port and starboard meet one sea
            np.testing.assert_allclose(H[:, corner_rows(names, end)][..., cols].sum(axis=2), Hq, rtol=1e-8,
                                       atol=1e-11 * np.abs(Hq).max())  # fmt: skip


def eq3_by_quadrature(model, K, delays):
    """Var y = (1 / pi) int_0^inf |H(j w) e(w)|² g² / (a² + w²) dw: the second method, with H from the closed
    loop's modes, H(j w) = C V diag(1 / (j w - lambda)) V^-1 B + D."""
    a, g = 2 * math.pi * W.f0, 2 * math.pi * math.sqrt(W.G0 * W.v)
    A, Bu, Bw = model.mechanics()
    ne, n = len(model.ends), A.shape[0]
    Kx, Kw = (np.zeros((ne, n)), np.zeros((ne, ne))) if K is None else (K[:, :n], K[:, n:])
    out = model.outputs()
    C, D = np.vstack([out.C, -Kx]), np.vstack([out.Dw, -Kw])
    lam, V = np.linalg.eig(A - Bu @ Kx)
    CV, VB = C @ V, np.linalg.solve(V, Bw - Bu @ Kw)
    tau = np.asarray(delays)

    def f(x):
        e = np.exp(-1j * x * tau)
        return np.abs(CV @ ((VB @ e) / (1j * x - lam)) + D @ e) ** 2 * g * g / (a * a + x * x) / math.pi

    return np.sqrt(sum(scipy.integrate.quad_vec(f, lo, hi, epsrel=1e-11, limit=4000)[0]
                       for lo, hi in ((0, 50), (50, 1e3), (1e3, np.inf))))  # fmt: skip


@pytest.mark.parametrize("kind", ["half", pytest.param("whole", marks=pytest.mark.long)])
def test_eq3_rms_with_the_ends_delays_agrees_with_the_frequency_domain(kind):
    m = VesselModel(kind, layout=dataclasses.replace(Layout(), pitch_gyradius=0.45), points=[Point("bow", 1.2)])
    tau = eq3_delays(m, W)
    assert tau.max() == pytest.approx(2 * m.layout.strut_x / W.v) and tau.min() == 0.0
    for K in (None, mimo_lqr(m).K):
        exact = eq3_rms(m, W, K)
        quad = eq3_by_quadrature(m, K, tau)
        np.testing.assert_allclose(list(exact.values()), quad, rtol=1e-7, atol=1e-7 * quad[:3].max())  # roll: 0
        nodelay = eq3_rms(m, W, K, delays=np.zeros(len(m.ends)))
        lyap = lyapunov_rms(m, W, K)
        scale = max(lyap.values())
        np.testing.assert_allclose([nodelay[k] for k in lyap], list(lyap.values()), rtol=1e-8, atol=1e-7 * scale)
        assert exact["pitch_acc"] > 0.3 * exact["heave_acc"] and nodelay["pitch_acc"] < 1e-6 * nodelay["heave_acc"]


def test_the_delayed_eq3_record_is_the_leading_ends_record_later():
    h, tau = 1e-3, 0.25
    lead = WaveGenerator(W, seed=5).advance(h, 3000)
    aft = WaveGenerator(W, seed=5, delay=tau).advance(h, 3000)
    assert np.array_equal(aft[250:], lead[:-250])  # bit for bit from t = tau on
    stepwise = WaveGenerator(W, seed=5, delay=tau)
    assert np.array_equal(np.concatenate([stepwise.advance(h) for _ in range(3000)]), aft)
    assert np.array_equal(WaveGenerator(W, seed=5, delay=0.0).advance(h, 100), lead[:100])  # delay 0: the plain record
    # a state saved inside the bridge restores the rest of it
    g = WaveGenerator(W, seed=5, delay=tau)
    g.advance(h, 100)
    saved = g.get_state()
    rest = g.advance(h, 400)
    g2 = WaveGenerator(W, seed=5, delay=tau)
    g2.set_state(saved)
    assert np.array_equal(g2.advance(h, 400), rest)


def test_the_bridge_before_the_delay_has_the_law_of_the_record_before_t_0():
    """Over 4000 seeds: w_d(t) = w(t - tau) for t < tau is stationary with cov(w_d(t), w(0)) = v exp(-a (tau - t)),
    also when the steps do not meet tau (a step across it)."""
    tau, v, a = 0.9, math.pi * W.G0 * W.v / W.f0, 2 * math.pi * W.f0
    seeds = range(4000)
    w0 = np.array([WaveGenerator(W, seed=s).w for s in seeds])
    for h in (0.1, 0.07):  # 0.07: the ninth step... crosses tau
        rec = np.array([np.r_[(g := WaveGenerator(W, seed=s, delay=tau)).w, g.advance(h, 14)] for s in seeds])
        t = h * np.arange(15)
        for k in range(15):
            lag = abs(tau - t[k])
            cov = float(np.mean(rec[:, k] * w0))
            assert np.var(rec[:, k]) == pytest.approx(v, rel=0.1)
            assert cov == pytest.approx(v * math.exp(-a * lag), abs=4 * v / math.sqrt(len(seeds)))


def zoh_rms(model, K, inputs, h, transient):
    """The linear model driven by the ends' elevations, held over each step (exact ZOH), and every output's RMS."""
    A, Bu, Bw = model.mechanics()
    ne, n = len(model.ends), A.shape[0]
    Kx, Kw = (np.zeros((ne, n)), np.zeros((ne, ne))) if K is None else (K[:, :n], K[:, n:])
    out = model.outputs()
    C = np.vstack([out.C, -Kx])
    D = np.vstack([out.Dw, -Kw])
    sysd = scipy.signal.cont2discrete((A - Bu @ Kx, Bw - Bu @ Kw, C, D), h, method="zoh")
    _, y, _ = scipy.signal.dlsim(sysd[:4] + (h,), inputs)
    keep = y[int(transient / h) :]
    names = (*out.names, *(f"U_{e.name}" for e in model.ends))
    return dict(zip(names, np.sqrt((keep**2).mean(axis=0)), strict=True))


def test_a_long_run_of_the_half_vessel_on_the_delayed_eq3_sea_meets_the_exact_rms():
    m = VesselModel("half", layout=dataclasses.replace(Layout(), pitch_gyradius=0.45))
    h, n = 2e-3, 400_000  # 800 s
    tau = eq3_delays(m, W)
    w = np.column_stack([WaveGenerator(W, seed=11, delay=float(t)).advance(h, n) for t in tau])
    K = mimo_lqr(m).K
    sim, exact = zoh_rms(m, K, w, h, 20.0), eq3_rms(m, W, K)
    for key in ("pitch_acc", "heave_acc", "acc_fore", "acc_aft", "travel_fore", "pontoon_aft", "U_aft"):
        assert sim[key] == pytest.approx(exact[key], rel=0.06), key  # 800 s of a 0.17 Hz sea: a few % of scatter


def test_the_spectral_sea_at_every_end_is_one_sea_with_the_ends_phases():
    sea = SpectralSea(heading=135.0, scale=5.0, length=6.0)
    m = VesselModel("whole", points=craft_points(2.4))
    ends = m.ends
    recs = [dataclasses.replace(sea, x=e.x * 5.0, y=e.y * 5.0).record(3) for e in ends]
    t = np.arange(0.0, 20.0, 0.01)
    w, we, amp, phase = sea.components_of(3)
    for e, rec in zip(ends, recs, strict=True):  # by hand: every component delayed by k (x cos chi + y sin chi)
        lag = (w**2 / 9.80665) * (e.x * math.cos(math.radians(135)) + e.y * math.sin(math.radians(135)))
        np.testing.assert_allclose(rec.at(t), np.cos(np.outer(t, we) + phase - lag) @ amp, atol=1e-12)
    assert np.array_equal(dataclasses.replace(sea, x=0.0, y=0.0).record(3).at(t), sea.record(3).at(t))


@pytest.mark.parametrize("heading", [180.0, pytest.param(135.0, marks=pytest.mark.long),
                                     pytest.param(90.0, marks=pytest.mark.long)])  # fmt: skip
def test_record_rms_of_the_whole_vessel_agrees_with_a_time_domain_run(heading):
    sea = SpectralSea.from_sea_state(4, heading=heading, scale=5.0, length=6.0)
    m = VesselModel("whole", layout=dataclasses.replace(Layout(), pitch_gyradius=0.45), points=craft_points(2.4))
    h, T = 2e-3, 400.0
    t = np.arange(1, int(T / h) + 1) * h
    w = np.column_stack([dataclasses.replace(sea, x=e.x * 5, y=e.y * 5).record(2).at(t) for e in m.ends])
    K = mimo_lqr(m).K
    sim, exact = zoh_rms(m, K, w, h, 30.0), record_rms(m, sea, 2, K)
    keys = ["heave_acc", "pitch_acc", "acc_bow", "acc_seat", "travel_fore_port", "pontoon_aft_starboard"]
    keys += ["roll_acc", "acc_fore_starboard"] if heading != 180.0 else []
    for key in keys:
        assert sim[key] == pytest.approx(exact[key], rel=0.025), key  # measured: within 1.7 % (the held input)
    if heading == 180.0:
        assert exact["roll_acc"] < 1e-9 * exact["pitch_acc"]  # head seas: no roll
    if heading == 90.0:
        assert exact["roll_acc"] > exact["pitch_acc"]


def test_spectral_rms_is_the_mean_over_seeds_of_the_record_rms():
    sea = SpectralSea.from_sea_state(4, heading=135.0, scale=5.0, length=6.0, components=64)
    m = VesselModel("whole", layout=dataclasses.replace(Layout(), pitch_gyradius=0.45))
    exact = spectral_rms(m, sea)
    keys = ["heave_acc", "pitch_acc", "roll_acc", "travel_aft_port"]
    ms = np.array([[record_rms(m, sea, s)[k] ** 2 for k in keys] for s in range(300)])
    mean, se = ms.mean(axis=0), ms.std(axis=0) / math.sqrt(len(ms))
    for i, k in enumerate(keys):
        assert abs(mean[i] - exact[k] ** 2) < 4 * se[i], k


def test_the_mimo_riccati_solution_by_a_second_method():
    m = VesselModel("whole", layout=dataclasses.replace(Layout(), pitch_gyradius=0.45))
    res = mimo_lqr(m)
    plant = m.design_model(W)
    P = scipy.linalg.solve_continuous_are(plant.A, plant.B, res.Q, res.R)
    np.testing.assert_allclose(res.P, P, rtol=1e-7, atol=1e-9 * abs(P).max())
    np.testing.assert_allclose(res.K, np.linalg.solve(res.R, plant.B.T @ P), rtol=1e-7, atol=1e-9 * abs(res.K).max())
    assert np.all(np.linalg.eigvals(plant.A - plant.B @ res.K).real < 0)


def test_the_fitness_of_the_quarter_kind_is_eq_19_and_the_ga_tunes_the_whole_vessel():
    q = VesselFitness(VesselModel("quarter"), R=0.01)
    e = LqrWeights().e
    assert q.evaluate(e).value == pytest.approx(AnalyticFitness(_paper_scenario()).evaluate(e).value, rel=1e-9)
    wh = VesselFitness(VesselModel("whole", layout=dataclasses.replace(Layout(), pitch_gyradius=0.45)), R=0.01)
    paper = wh.evaluate(e)
    assert paper.fitness.feasible
    space = SearchSpace("log10")
    res = ga(lambda X: [ev.value for ev in wh(space.weights(X))], space.lb, space.ub,
             GaOptions(population_size=20, elite_count=2, max_generations=8), seed=1)  # fmt: skip
    best = wh.evaluate(space.weights(res.x)[0])
    assert best.fitness.feasible and best.value < paper.value
    # eq (21) holds on every output, not only the groups' means
    assert all(best.rms[k] < wh.passive[k] for g in ("acc", "travel", "pontoon") for k in wh.model.group_outputs(g))
    gr = group_rms(wh.model, best.rms)
    assert gr.acc == pytest.approx(math.sqrt(np.mean([best.rms[k] ** 2 for k in wh.model.group_outputs("acc")])))


def _paper_scenario():
    from wavecat.params import Scenario

    return Scenario(VesselParams(), W, LqrWeights())


def test_the_layout_of_a_craft_by_its_rules():
    lay = Layout.of_pontoons(WAMV_12M.length, WAMV_12M.radius)
    assert lay.strut_x == 3.0 and lay.pitch_gyradius == 3.0
    assert lay.strut_y == pytest.approx(1.03 * 12 / 4.9) and HULL_SPACING == pytest.approx(2.06 / 4.9)
    assert lay.roll_gyradius == pytest.approx(0.35 * (2 * 1.03 * 12 / 4.9 + 2 * WAMV_12M.radius))
    assert Layout() == Layout.of_pontoons(2.4, 0.25)
    m = VesselModel("whole", WAMV_12M.vessel(), lay, craft_points(12.0))
    assert [p.name for p in m.points] == ["centre", "bow", "seat"] and m.points[1].x == 6.0
    np.testing.assert_allclose(m.mass_matrix.diagonal() / (4 * WAMV_12M.vessel().ms), [1, 9.0, lay.roll_gyradius**2])


def test_bad_input_names_the_value():
    with pytest.raises(ValueError, match="kind = 'third'"):
        VesselModel("third")
    with pytest.raises(ValueError, match="points"):
        VesselModel("whole", points=[Point("a b", 0.0)])
    with pytest.raises(ValueError, match="strut_x"):
        Layout(strut_x=-1.0)
    with pytest.raises(ValueError, match="K = "):
        response(VesselModel("half"), [1.0], np.zeros((1, 5)))
    with pytest.raises(ValueError, match="delays"):
        eq3_rms(VesselModel("half"), W, None, delays=[0.0])
    with pytest.raises(ValueError, match="delay = -1"):
        WaveGenerator(W, 1, delay=-1.0)


def test_the_figures_of_docs_vessels_md_are_the_codes(repo):
    """Every figure of the two tables of docs/vessels.md, recomputed."""
    from wavecat.presets import PRESETS
    from wavecat.spectra import KNOT

    text = (repo / "docs" / "vessels.md").read_text()
    for preset in ("paper-as-printed", "paper-reported"):
        sc = PRESETS[preset]
        m = VesselModel("half", sc.vessel, points=craft_points(2.4))
        p, c = eq3_rms(m, sc.wave), eq3_rms(m, sc.wave, mimo_lqr(m, sc.weights, sc.wave).K)
        keys = ("acc_centre", "acc_bow", "acc_seat", "pitch_acc")
        cut = {k: f"−{100 * (1 - c[k] / p[k]):.1f} %" for k in keys}
        units = dict(zip(keys, ("m/s²", "m/s²", "m/s²", "rad/s²"), strict=True))
        row = f"| {preset} | half / whole | " + " | ".join(f"{p[k]:.2f} {units[k]}, {cut[k]}" for k in keys) + " |"
        assert row in text, row
        q = VesselModel("quarter", sc.vessel)
        pq, cq = eq3_rms(q, sc.wave), eq3_rms(q, sc.wave, mimo_lqr(q, sc.weights, sc.wave).K)
        cut_q = 100 * (1 - cq["acc_end"] / pq["acc_end"])
        assert f"| {preset} | quarter | {pq['acc_end']:.2f} m/s², −{cut_q:.1f} %" in text
    sc, lay = PRESETS["wamv-12m"], Layout.of_pontoons(WAMV_12M.length, WAMV_12M.radius)
    m = VesselModel("whole", WAMV_12M.vessel(), lay, craft_points(WAMV_12M.length))
    K = mimo_lqr(m, sc.weights, sc.wave).K
    for heading in (180.0, 135.0, 90.0):
        sea = SpectralSea.from_sea_state(4, speed=30 * KNOT, heading=heading, scale=1.0, length=6.0)
        p, c = record_rms(m, sea, 1), record_rms(m, sea, 1, K)
        cells = [f"{p[k]:.2f} → {c[k]:.2f}" for k in ("heave_acc", "acc_bow", "acc_seat")]
        assert all(cell in text for cell in cells), (heading, cells)
        angle = math.degrees(p["pitch"] if heading != 90.0 else p["roll"])
        assert f"{angle:.1f}°" in text
    q = VesselModel("quarter", WAMV_12M.vessel())
    sea = SpectralSea.from_sea_state(4, speed=30 * KNOT, heading=180.0, scale=1.0, length=6.0)
    head = record_rms(q, sea, 1), record_rms(q, sea, 1, mimo_lqr(q, sc.weights, sc.wave).K)
    assert f"(quarter vessel: {head[0]['acc_end']:.2f} → {head[1]['acc_end']:.2f})" in text
