"""The full-scale craft (wavecat.craft): its derivation by hand, its modes, its force budget, and the linear
model's RMS in a wave record (wavecat.analysis.record_rms) against a time-domain simulation of the same record."""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from wavecat.analysis import record_rms
from wavecat.craft import CRAFTS, WAMV_12M, Craft
from wavecat.hydro import RHO_SEA, radiation_tables
from wavecat.lqr import lqr_gain
from wavecat.params import G, LqrWeights, ParameterError, VesselParams
from wavecat.plant import state_space
from wavecat.presets import PRESETS

C = WAMV_12M


def test_the_12_m_craft_is_derived_from_its_sources_by_hand():
    # the pontoon radius of the 16 ft WAM-V (4.9 m, R 0.213 m) and Proteus' draft (12 in mean on 100 ft), at 12 m
    assert C.length == 12.0 and C.radius == pytest.approx(0.213 * 12 / 4.9) and C.draft == pytest.approx(0.12)
    R, d, half = C.radius, C.draft, C.length / 2
    theta = 2.0 * math.acos((R - d) / R)  # the immersed circular segment
    area = R * R * (theta - math.sin(theta)) / 2.0
    W = RHO_SEA * G * half * area
    assert C.weight == pytest.approx(W, rel=1e-12) and C.mass == pytest.approx(4 * W / G, rel=1e-12)
    assert 1300 < C.mass < 1400  # between Proteus (0.73 t) and the 16 ft WAM-V (2.6 t) scaled to 12 m by Froude
    v = C.vessel()
    assert v.ms + v.mu == pytest.approx(W / G, rel=1e-12) and v.ms / (v.ms + v.mu) == pytest.approx(13.5 / 49.5)
    # the water's stiffness: rho g (L / 2) times the waterline width 2 sqrt(2 R d - d^2)
    assert v.kp == pytest.approx(RHO_SEA * G * half * 2 * math.sqrt(2 * R * d - d * d), rel=1e-12)
    # the suspension mode of the undamped two masses (a generalized eigenproblem), and its damping ratio
    K = np.array([[v.ks, -v.ks], [-v.ks, v.ks + v.kp]])
    modes = np.sqrt(scipy.linalg.eigh(K, np.diag([v.ms, v.mu]), eigvals_only=True)) / (2 * math.pi)
    assert modes[0] == pytest.approx(0.4, rel=1e-9) and 0.3 <= modes[0] <= 0.5
    assert v.bs == pytest.approx(2 * 0.3 * math.sqrt(v.ks * v.ms), rel=1e-12)
    # the floating pontoon's heave mode, with the solver's added mass, lies above the suspension's
    A_inf = radiation_tables()["wamv-12m"]["radiation"]["A_inf"]
    assert math.sqrt(v.kp / (v.mu + A_inf)) / (2 * math.pi) > 2 * modes[0]


def test_the_preset_is_the_craft_and_the_papers_presets_are_table_1():
    sc = PRESETS["wamv-12m"]
    assert sc.vessel == C.vessel() and sc.weights.e == PRESETS["paper-as-printed"].weights.e
    assert sc.weights.R == C.control_weight() and CRAFTS["wamv-12m"] is C
    for name in ("paper-as-printed", "paper-reported"):
        assert PRESETS[name].vessel == VesselParams() and PRESETS[name].vessel.kp == 16000.0


def test_the_force_budget_sets_R_and_the_papers_R_scaled_would_ask_for_four_weights():
    plant = state_space(C.vessel())
    _, w_e, amplitude, _ = C.design_sea().components_of(1)
    sc = PRESETS["wamv-12m"]
    K = lqr_gain(plant, sc.weights)
    assert record_rms(plant, w_e, amplitude, K).U == pytest.approx(C.weight / 3, rel=1e-9)
    paper_weight = (13.5 + 36.0) * G
    scaled = sc.weights.__class__(*sc.weights.e, R=0.01 * (paper_weight / C.weight) ** 2)
    assert 4.0 < record_rms(plant, w_e, amplitude, lqr_gain(plant, scaled)).U / C.weight < 4.6
    half = Craft(force_budget=1 / 6)  # a smaller budget asks for a dearer force
    assert half.control_weight() > C.control_weight()


@pytest.mark.parametrize("controlled", [False, True])
def test_record_rms_is_the_time_domain_rms_of_the_same_record(controlled):
    """The linear craft in its design sea, simulated in the time domain (scipy lsim of the closed loop with the
    record's elevation as input over 3000 s): the same RMS as the frequency-domain sum within 2 %."""
    sea = C.design_sea()
    plant = state_space(C.vessel())
    K = lqr_gain(plant, PRESETS["wamv-12m"].weights) if controlled else np.zeros((1, 5))
    _, w_e, amplitude, _ = sea.components_of(1)
    expected = record_rms(plant, w_e, amplitude, K if controlled else None)
    t = np.arange(0.0, 3000.0, 0.01)
    w = sea.record(1).at(t)
    k = K.reshape(-1)
    A, b = plant.A[:4, :4], plant.B[:4, 0]
    acl, bcl = A - np.outer(b, k[:4]), plant.A[:4, 4] - b * k[4]
    C4 = np.vstack([plant.C[:, :4], -k[:4]])
    D4 = np.append(plant.C[:, 4], -k[4])
    _, y, _ = scipy.signal.lsim((acl, bcl[:, None], C4, D4[:, None]), w, t)
    keep = t > 100.0
    got = np.sqrt(np.mean(y[keep] ** 2, axis=0))
    for i, name in enumerate(("acc", "travel", "pontoon") + (("U",) if controlled else ())):
        assert got[i] == pytest.approx(getattr(expected, name), rel=0.02), name


def test_a_craft_that_cannot_float_or_reach_its_mode_is_refused():
    with pytest.raises(ValueError, match="draft = 1.2 m is invalid"):
        Craft(draft=1.2)
    with pytest.raises(ParameterError, match="sprung_share"):
        Craft(sprung_share=1.0)
    with pytest.raises(ValueError, match="out of reach"):
        Craft(suspension_hz=5.0).vessel()


def test_the_chosen_damping_is_near_the_one_that_minimises_the_passive_cabin_acceleration():
    """docs/seas.md: at 0.4 Hz in the design sea the passive RMS zs'' (the linear model) is lowest near
    zeta = 0.3 (5.37 m/s²; 5.50 at 0.2, 5.97 at 0.5), and a softer mode trades acceleration for travel."""
    _, w_e, amplitude, _ = C.design_sea().components_of(1)

    def rms(**kw):
        return record_rms(state_space(Craft(**kw).vessel()), w_e, amplitude)

    at = {z: rms(suspension_zeta=z) for z in (0.2, 0.25, 0.3, 0.35, 0.5)}
    best = min(at, key=lambda z: at[z].acc)
    assert best in (0.25, 0.3, 0.35) and at[0.3].acc < min(at[0.2].acc, at[0.5].acc)
    assert at[0.3].acc == pytest.approx(5.37, abs=0.01) and at[0.3].travel == pytest.approx(0.55, abs=0.01)
    soft = rms(suspension_hz=0.2)
    assert soft.acc < 0.6 * at[0.3].acc and soft.travel > 1.25 * at[0.3].travel


@pytest.mark.long
def test_within_the_force_budget_the_lqr_weights_hardly_matter_in_the_design_sea():
    """docs/seas.md: by the linear model the paper's e cuts the RMS cabin acceleration by 19.0 % in the design sea,
    and the best of 215 other sets (each weight 1e-2 ... 1e8 by factors of 100, each at the R of the same budget)
    by 19.8 %; the 216th, e = (1e8, 1e-2, 1e4), is a Riccati equation too ill-conditioned to solve."""
    import itertools

    plant = state_space(C.vessel(), PRESETS["wamv-12m"].wave)
    _, w_e, a, _ = C.design_sea().components_of(1)
    passive = record_rms(plant, w_e, a).acc

    def cut(e):
        K = lqr_gain(plant, LqrWeights(e1=e[0], e2=e[1], e3=e[2], R=C.control_weight(e)))
        r = record_rms(plant, w_e, a, K)
        assert r.U == pytest.approx(C.force_budget * C.weight, rel=1e-6)  # every set asks for the same force
        return 1.0 - r.acc / passive

    paper = cut(PRESETS["wamv-12m"].weights.e)
    cuts, unsolved = [], []
    for ks in itertools.product(range(-2, 9, 2), repeat=3):
        try:
            cuts.append(cut(tuple(10.0**k for k in ks)))
        except ValueError:
            unsolved.append(ks)
    assert unsolved == [(8, -2, 4)] and len(cuts) == 215
    assert round(100 * paper, 1) == 19.0 and round(100 * max(cuts), 1) == 19.8
