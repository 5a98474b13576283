"""Irregular seas (wavecat.spectra, wavecat.waves): spectra against closed forms, encounter frequency,
Froude scale, and the synthesised records against their spectrum."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from wavecat import spectra
from wavecat.params import InvalidValue, WaveParams
from wavecat.waves import BAND, FilteredWhiteNoise, SpectralSea, WaveGenerator, wave_model


def _m0(S, lo=0.0, hi=np.inf, wp=1.0):
    val, _ = scipy.integrate.quad(lambda w: float(S(np.array([w]))[0]), lo, hi, limit=400, points=None,
                                  epsrel=1e-11, epsabs=0.0)  # fmt: skip
    return val


@pytest.mark.parametrize("Hs, Tp", [(1.0, 8.0), (3.25, 9.7), (0.376, 3.94)])
def test_pierson_moskowitz_has_m0_hs2_over_16_and_peaks_at_wp(Hs, Tp):
    S = lambda w: spectra.pierson_moskowitz(w, Hs, Tp)  # noqa: E731
    assert _m0(S) == pytest.approx(Hs**2 / 16, rel=1e-9)
    wp = 2 * math.pi / Tp
    w = np.linspace(0.5 * wp, 2 * wp, 200001)
    assert w[np.argmax(S(w))] == pytest.approx(wp, rel=1e-4)
    # the closed form at the peak: S(wp) = 5/16 Hs^2 / wp e^(-5/4)
    assert S(np.array([wp]))[0] == pytest.approx(5 / 16 * Hs**2 / wp * math.exp(-1.25), rel=1e-14)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0, 7.0])
def test_jonswap_is_normalised_exactly_and_near_dnvs_approximation(gamma):
    Hs, Tp = 2.0, 9.0
    S = lambda w: spectra.jonswap(w, Hs, Tp, gamma)  # noqa: E731
    assert _m0(S) == pytest.approx(Hs**2 / 16, rel=1e-7)
    # DNV-RP-C205 eq 3.5.6: A_gamma = 1 - 0.287 ln(gamma), an approximation: within 0.3 % up to gamma = 5,
    # 1.8 % off at 7
    a = spectra.jonswap_normalisation(gamma)
    assert a == pytest.approx(1 - 0.287 * math.log(gamma), rel=0.003 if gamma <= 5 else 0.02)
    wp = 2 * math.pi / Tp
    # at the peak the enhancement is gamma exactly: S_J(wp) = A gamma S_PM(wp)
    assert S(np.array([wp]))[0] == pytest.approx(a * gamma * spectra.pierson_moskowitz(np.array([wp]), Hs, Tp)[0],
                                                 rel=1e-13)  # fmt: skip


def test_jonswap_of_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.05, 5, 500)
    assert np.allclose(spectra.jonswap(w, 1.5, 7.0, 1.0), spectra.pierson_moskowitz(w, 1.5, 7.0), rtol=1e-14, atol=0)


def test_bad_spectrum_parameters_name_the_field():
    with pytest.raises(InvalidValue, match="Hs = -1.0 m is invalid"):
        spectra.pierson_moskowitz([1.0], -1.0, 8.0)
    with pytest.raises(InvalidValue, match="gamma = 0.5 is invalid"):
        spectra.jonswap([1.0], 1.0, 8.0, gamma=0.5)
    with pytest.raises(InvalidValue, match=r"sea state = 9 is invalid: must be one of 2 \(smooth\), 3 \(slight\)"):
        spectra.sea_state(9)
    assert spectra.sea_state("moderate") == spectra.sea_state("ss4") == spectra.sea_state("4") == spectra.sea_state(4)
    for bad in ("4.5", "heavy", True, None):
        with pytest.raises(InvalidValue):
            spectra.sea_state(bad)
    with pytest.raises(InvalidValue, match="SpectralSea.heading"):
        SpectralSea(heading=270.0)
    with pytest.raises(InvalidValue, match="components = 100.5"):
        SpectralSea(components=100.5)


def test_encounter_frequency_by_heading_and_froude_scale():
    w, U = np.array([0.5, 1.0]), 10.0
    head, beam, follow = (spectra.encounter_frequency(w, U, c) for c in (180.0, 90.0, 0.0))
    assert np.allclose(head, w + w**2 * U / spectra.G, rtol=1e-15)
    assert np.allclose(beam, w, rtol=1e-15)
    assert np.allclose(follow, w - w**2 * U / spectra.G, rtol=1e-15)
    # following seas: we peaks at g / (4 U) for w = g / (2 U)
    wmax = spectra.G / (2 * U)
    assert spectra.encounter_frequency([wmax], U, 0.0)[0] == pytest.approx(spectra.G / (4 * U), rel=1e-15)
    hs, tp, u = spectra.froude_scale(1.88, 8.8, 15.0, 4.0)
    assert (hs, tp, u) == (0.47, 4.4, 7.5)
    # the scaled sea has the same wave steepness Hs / (g Tp^2) and Froude number U / sqrt(g Hs)
    assert hs / tp**2 == pytest.approx(1.88 / 8.8**2) and u / math.sqrt(hs) == pytest.approx(15.0 / math.sqrt(1.88))


def test_sea_state_table_is_monotone_and_from_the_cited_source():
    codes = sorted(spectra.SEA_STATES)
    assert codes == [2, 3, 4, 5, 6]
    hs = [spectra.SEA_STATES[c].Hs for c in codes]
    assert hs == sorted(hs) and spectra.SEA_STATES[4].Hs == 1.88 and spectra.SEA_STATES[4].Tp == 8.8
    sea = SpectralSea.from_sea_state(5, heading=135.0)
    assert (sea.Hs, sea.Tp, sea.heading) == (3.25, 9.7, 135.0)


@pytest.mark.parametrize("heading", [180.0, 90.0, 0.0])
def test_synthesised_variance_equals_m0_within_3_percent(heading):
    sea = SpectralSea(heading=heading, components=512, length=0.0)  # a point feels the whole spectrum
    hs, _, _ = sea.model_scale
    w = sea.record(7).advance(0.02, 100_000)  # 2000 s at model scale: about 500 peak periods
    assert w.var() == pytest.approx(hs**2 / 16, rel=0.03)
    # the record's own discrete spectrum holds m0 less the 0.1 % outside the band
    assert sea.variance() == pytest.approx(hs**2 / 16 * (1 - (1 - math.exp(-1.25 / BAND[1] ** 4))), rel=2e-3)


@pytest.mark.parametrize("heading", [180.0, 135.0, 45.0, 0.0])
def test_welch_estimate_peaks_at_the_encounter_peak_within_one_bin(heading):
    sea = SpectralSea(heading=heading, components=256, length=0.0)
    dt = 0.02
    x = sea.record(11).advance(dt, 200_000)  # 4000 s at model scale
    f, P = scipy.signal.welch(x, fs=1 / dt, nperseg=1024, detrend=False)  # keep the slow following-sea content
    df = f[1] - f[0]
    edges = np.concatenate([f - df / 2, [f[-1] + df / 2]])
    density = sea.encounter_spectrum(edges, n=2_000_000)
    i_welch, i_exact = int(np.argmax(P)), int(np.argmax(density))
    assert abs(i_welch - i_exact) <= 1, (f[i_welch], f[i_exact])
    assert np.sum(P) * df == pytest.approx(np.sum(density) * df, rel=0.05)  # the same variance


def test_head_seas_raise_and_following_seas_lower_the_encounter_peak():
    _, tp, u = SpectralSea().model_scale
    fp = 1 / tp
    edges = np.linspace(0.0, 5 * fp, 2001)
    mid = (edges[1:] + edges[:-1]) / 2
    peak = {c: mid[np.argmax(SpectralSea(heading=c, length=0.0).encounter_spectrum(edges))]
            for c in (180.0, 90.0, 0.0)}  # fmt: skip
    assert peak[180.0] > 1.3 * fp and peak[0.0] < 0.8 * fp
    assert peak[90.0] == pytest.approx(fp, rel=0.05)  # beam seas: we = w
    # the head-sea peak sits near the encounter frequency of the peak component
    wp = 2 * math.pi * fp
    assert peak[180.0] == pytest.approx(spectra.encounter_frequency([wp], u, 180.0)[0] / (2 * math.pi), rel=0.1)


def test_a_spectral_record_is_exact_at_any_step_restartable_and_does_not_repeat():
    sea = SpectralSea(components=256)
    rec = sea.record(5)
    whole = rec.advance(0.001, 3000)
    other = sea.record(5)
    parts = np.concatenate([other.advance(0.001, 1000), other.advance(0.002, 500), other.advance(0.0005, 2000)])
    assert np.allclose(parts[:1000], whole[:1000], rtol=0, atol=1e-13)
    assert parts[-1] == pytest.approx(whole[-1], abs=1e-13)  # both at t = 3 s
    saved = rec.get_state()
    ahead = rec.advance(0.01, 10)
    rec.set_state(saved)
    assert np.array_equal(rec.advance(0.01, 10), ahead)
    # equal frequency steps dw would repeat after 2 pi / dw; the jittered frequencies do not
    _, tp, _ = sea.model_scale
    wp = 2 * math.pi / tp
    period = 2 * math.pi / ((BAND[1] - BAND[0]) * wp / 256)
    t = np.arange(0, 200.0, 0.05)
    fresh = sea.record(5)
    a, b = fresh.at(t), fresh.at(t + period)
    assert np.corrcoef(a, b)[0, 1] < 0.5
    # exact derivative: a central difference of the record
    h = 1e-5
    assert fresh.rate(1.234) == pytest.approx((fresh.at([1.234 + h])[0] - fresh.at([1.234 - h])[0]) / (2 * h),
                                              rel=1e-6)  # fmt: skip
    # and its exact second derivative (the floating pontoon's diffraction force): a central difference of the rate
    assert fresh.acceleration(1.234) == pytest.approx((fresh.rate(1.234 + h) - fresh.rate(1.234 - h)) / (2 * h),
                                                      rel=1e-6)  # fmt: skip
    assert FilteredWhiteNoise(WaveParams()).record(1).acceleration() == 0.0  # eq (3) has none: its rate is noise


def test_wave_models_rebuild_from_their_parameters_and_eq3_is_the_paper_filter():
    for model in (FilteredWhiteNoise(WaveParams(f0=0.2)), SpectralSea(gamma=3.3, heading=45.0)):
        again = wave_model(model.kind, **model.parameters())
        assert again == model
        assert {f.name for f in model.parameter_fields()} == set(model.parameters())
    eq3 = FilteredWhiteNoise(WaveParams())
    assert np.array_equal(eq3.record(4).advance(0.001, 100), WaveGenerator(WaveParams(), 4).advance(0.001, 100))
    with pytest.raises(InvalidValue, match="model = 'swell' is invalid"):
        wave_model("swell")


def test_the_pontoon_averages_waves_shorter_than_itself():
    sea = SpectralSea(length=6.0, heading=180.0)
    L = sea.length / sea.scale  # model scale
    k = np.array([2 * math.pi / L, math.pi / L, 1e-6])  # a whole wave, half a wave, a very long one
    w = np.sqrt(spectra.G * k)
    f = sea.length_factor(w)
    assert f[0] == pytest.approx(0.0, abs=1e-12) and f[1] == pytest.approx(2 / math.pi, rel=1e-12)
    assert f[2] == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(SpectralSea(length=6.0, heading=90.0).length_factor(w), 1.0)  # beam seas: along the crest
    assert SpectralSea(length=6.0).variance() < SpectralSea(length=0.0).variance()
    # the record's variance is the averaged one
    rec = SpectralSea(length=6.0, components=512).record(2).advance(0.02, 100_000)
    assert rec.var() == pytest.approx(SpectralSea(length=6.0, components=512).variance(), rel=0.03)


def test_a_negative_encounter_frequency_is_a_component_the_vessel_overtakes():
    """Following seas at U = 10 m/s: a component of phase speed U / 2 (w = 2 g / U) is overtaken and met at
    we = w (1 - w U / g) = -w; one of phase speed 2 U (w = g / 2U) overtakes the vessel, met at +w / 2."""
    from wavecat.params import G
    from wavecat.spectra import encounter_frequency

    u = 10.0
    slow, fast = 2 * G / u, G / (2 * u)
    assert G / slow < u < G / fast  # their phase speeds, c = g / w
    assert encounter_frequency(slow, u, 0.0) == pytest.approx(-slow, rel=1e-14)
    assert encounter_frequency(fast, u, 0.0) == pytest.approx(fast / 2, rel=1e-14)
    assert encounter_frequency(slow, u, 180.0) == pytest.approx(3 * slow, rel=1e-14)  # head seas: w + k U
