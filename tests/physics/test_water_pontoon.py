"""The floating pontoon (wavecat.pontoon.WaterPontoon): at rest it carries the load, out of the water it
pushes nothing, its radiation memory stepped in time gives back the solver's added mass and damping,
and it re-enters with Wagner's force."""

import math

import numpy as np
import pytest

from wavecat.hydro import Section
from wavecat.params import G, VesselParams
from wavecat.plant import VesselIntegrator
from wavecat.pontoon import ActuatedPontoon, WaterPontoon

LOAD = (13.5 + 36.0) * G
SECTION = Section(0.25, 1.2)


def test_at_rest_it_carries_the_load_on_its_draft():
    p = ActuatedPontoon("floating")
    assert p.force(0.0, 0.0, 0.0) == pytest.approx(0.0, abs=1e-9)
    assert p.model.d0 == pytest.approx(SECTION.draft(LOAD), rel=1e-12)
    assert p.stiffness(0.0, 0.0) == pytest.approx(float(SECTION.stiffness(p.model.d0)), rel=1e-12)
    assert p.added_mass(0.0, 0.0) == pytest.approx(p.model.radiation.A_inf)


def test_out_of_the_water_it_pushes_nothing_and_gravity_alone_acts():
    p = ActuatedPontoon("floating")
    d0 = p.model.d0
    for zu in (d0 + 1e-9, d0 + 0.05, 1.0):  # the keel above the surface
        assert p.force(zu, 0.0, 0.0) == -LOAD and p.added_mass(zu, 0.0) == 0.0 and p.stiffness(zu, 0.0) == 0.0
        assert not p.in_contact(zu, 0.0, 0.0)
        assert p.force(zu, 0.0, 5000.0) == -LOAD  # an actuator cannot push on air
    # in the water, a pull larger than the buoyancy is cut at zero: the water only pushes
    assert p.force(0.0, 0.0, -3 * LOAD) == -LOAD
    assert p.force(0.0, 0.0, -0.5 * LOAD) == pytest.approx(-0.5 * LOAD)


def test_without_radiation_it_is_the_buoyancy_alone():
    p = ActuatedPontoon("floating", radiation="none")
    for d in (0.02, 0.1, 0.3):
        zu = p.model.d0 - d
        assert p.force(zu, 0.0, 0.0, -3.0, 0.0) == pytest.approx(float(SECTION.buoyancy(d)) - LOAD, rel=1e-12)
        assert p.added_mass(zu, 0.0) == 0.0


@pytest.mark.parametrize("index", [8, 14, 18, 22])
def test_forced_heave_gives_back_the_solvers_added_mass_and_damping(index):
    """zu = a sin(omega t) imposed, the memory stepped at 1 ms: the force's parts in phase with the
    acceleration and the velocity, over whole periods after the transient, are (A(omega) - A_inf) and B(omega)
    of the solver's table within the fit's stated errors (plus the ZOH's O(h omega))."""
    pontoon = WaterPontoon(SECTION, LOAD)
    r = pontoon.radiation
    omega = float(r.omega[index])
    a, h = 1e-3, 1e-3
    period = 2 * math.pi / omega
    n_skip, n_periods = int(round(8 * period / h)), 6
    n = int(round(n_periods * period / h))
    t = np.arange(n_skip + n) * h
    z, v = a * np.sin(omega * t), a * omega * np.cos(omega * t)
    mu = np.empty_like(t)
    for k in range(len(t)):  # the force at t_k, then the memory over [t_k, t_k+1] with the mid-step velocity
        mu[k] = -(pontoon.force(z[k], 0.0, 0.0, v[k], 0.0) - (float(SECTION.buoyancy(pontoon.d0 - z[k])) - LOAD))
        pontoon.step(z[k], 0.0, a * omega * math.cos(omega * (t[k] + h / 2)), 0.0, h)
    tt, m = t[n_skip:], mu[n_skip:]
    # -mu = (A - A_inf) omega^2 a sin - B a omega cos
    s_part = 2 / len(tt) * np.sum(-m * np.sin(omega * tt))
    c_part = 2 / len(tt) * np.sum(-m * np.cos(omega * tt))
    added = s_part / (omega**2 * a) + r.A_inf
    damping = -c_part / (a * omega)
    tol_a = (r.added_mass_error + 0.01) * np.max(r.added_mass)
    tol_b = (r.damping_error + 0.01) * np.max(r.damping)
    assert added == pytest.approx(r.added_mass[index], abs=tol_a)
    assert damping == pytest.approx(r.damping[index], abs=tol_b)


@pytest.mark.parametrize("index", [8, 14, 18, 22])
def test_a_held_pontoon_in_a_regular_wave_feels_the_strip_theory_exciting_force(index):
    """The pontoon held (zu = 0) in w = a cos(omega t): relative-motion strip theory's exciting force
    F = (C - omega^2 A(omega)) w + B(omega) w', C = rho g L 2 c(d0), with A and B of the solver's table (within the
    fit's stated errors). The added mass A_inf of it comes from the diffraction force m_a w''; left out
    (diffraction = False), the force in phase with w is short by omega^2 A_inf a."""
    a, h = 1e-4, 1e-3
    for diffraction in (True, False):
        pontoon = WaterPontoon(SECTION, LOAD, diffraction=diffraction)
        r = pontoon.radiation
        omega = float(r.omega[index])
        period = 2 * math.pi / omega
        n_skip, n = int(round(8 * period / h)), int(round(6 * period / h))
        t = np.arange(n_skip + n) * h
        w, w_dot, w_ddot = a * np.cos(omega * t), -a * omega * np.sin(omega * t), -a * omega**2 * np.cos(omega * t)
        F = np.empty_like(t)
        for k in range(len(t)):
            F[k] = pontoon.force(0.0, w[k], 0.0, 0.0, w_dot[k], w_ddot[k])
            pontoon.step(0.0, w[k], 0.0, -a * omega * math.sin(omega * (t[k] + h / 2)), h)  # mid-step rate
        tt, f = t[n_skip:], F[n_skip:]
        in_phase = 2 / len(tt) * np.sum(f * np.cos(omega * tt)) / a  # C - omega^2 A
        quadrature = -2 / len(tt) * np.sum(f * np.sin(omega * tt)) / (a * omega)  # B
        C = float(SECTION.stiffness(pontoon.d0))
        tol_a = (r.added_mass_error + 0.01) * np.max(r.added_mass) * omega**2
        tol_b = (r.damping_error + 0.01) * np.max(r.damping)
        assert quadrature == pytest.approx(r.damping[index], abs=tol_b)
        expected = C - omega**2 * (r.added_mass[index] if diffraction else r.added_mass[index] - r.A_inf)
        assert in_phase == pytest.approx(expected, abs=tol_a)
        assert omega**2 * r.A_inf > 3 * tol_a  # the two readings differ by more than the tolerance


def test_the_diffraction_force_is_the_added_mass_times_the_surface_acceleration_and_only_in_the_water():
    p, q = WaterPontoon(SECTION, LOAD), WaterPontoon(SECTION, LOAD, diffraction=False)
    for zu, w_ddot in ((0.0, 2.0), (0.01, -3.0), (-0.02, 0.7)):
        extra = p.force(zu, 0.0, 0.0, 0.0, 0.0, w_ddot) - q.force(zu, 0.0, 0.0, 0.0, 0.0, w_ddot)
        assert extra == pytest.approx(p.added_mass(zu, 0.0) * w_ddot, rel=1e-12)
    assert p.force(p.d0 + 0.01, 0.0, 0.0, 0.0, 0.0, 50.0) == -LOAD  # in the air the water exerts nothing
    assert WaterPontoon(SECTION, LOAD, radiation="none").force(0.0, 0.0, 0.0, 0.0, 0.0, 5.0) == pytest.approx(
        0.0, abs=1e-9
    )


def test_re_entry_at_constant_speed_feels_wagners_force_until_the_added_mass_is_grown():
    """The keel reaching the surface with a relative speed V: F_entry = dm_a/dd V^2, dm_a/dd = 2 pi rho R L
    (Wagner), while m_a(d) = dm d < A_inf; then the added mass is the solver's A_inf and the entry force stops."""
    p = WaterPontoon(SECTION, LOAD)
    V = 2.0
    d_full = p.A_inf / p.dm
    for d in (0.2 * d_full, 0.6 * d_full, 0.95 * d_full):
        zu = p.d0 - d
        entry = p.water_force(zu, 0.0, -V, 0.0) - float(SECTION.buoyancy(d))
        assert entry == pytest.approx(2 * math.pi * SECTION.rho * SECTION.R * SECTION.L * V * V, rel=1e-12)
        assert p.added_mass(zu, 0.0) == pytest.approx(p.dm * d)
    assert p.water_force(p.d0 - 1.05 * d_full, 0.0, -V, 0.0) == pytest.approx(float(SECTION.buoyancy(1.05 * d_full)))
    assert p.water_force(p.d0 - 0.5 * d_full, 0.0, +V, 0.0) == pytest.approx(float(SECTION.buoyancy(0.5 * d_full)))


def test_the_vessel_with_the_floating_pontoon_rests_and_the_added_mass_is_implicit():
    """The quarter vessel on the floating pontoon, no wave: at rest it stays at rest; dropped from 5 cm above
    its draft it flies, re-enters, and settles back to its draft with the added mass integrated implicitly."""
    p = ActuatedPontoon("floating")
    vessel = VesselIntegrator(VesselParams())
    h = 1e-3
    for _ in range(200):
        zu, zu_dot = vessel.x[3], vessel.x[1]
        F = p.force(zu, 0.0, 0.0, zu_dot, 0.0)
        m_a, k = p.added_mass(zu, 0.0), p.stiffness(zu, 0.0)
        p.step(zu, 0.0, 0.0, h, zu_dot, 0.0)
        vessel.step(F, h, k, m_a)
    assert np.allclose(vessel.x, 0.0, atol=1e-12)
    p = ActuatedPontoon("floating")
    vessel = VesselIntegrator(VesselParams(), [0.0, 0.0, p.model.d0 + 0.05, p.model.d0 + 0.05])
    ms, mu = VesselParams().ms, VesselParams().mu
    flying, peak = 0, 0.0
    for _ in range(6000):
        zu, zu_dot = vessel.x[3], vessel.x[1]
        F = p.force(zu, 0.0, 0.0, zu_dot, 0.0)
        momentum = ms * vessel.x[0] + mu * vessel.x[1]
        m_a, k = p.added_mass(zu, 0.0), p.stiffness(zu, 0.0)
        p.step(zu, 0.0, 0.0, h, zu_dot, 0.0)
        vessel.step(F, h, k, m_a)
        if not p.in_contact(zu, 0.0, 0.0, zu_dot, 0.0):  # in the air only gravity acts on the two masses
            flying += 1
            assert ms * vessel.x[0] + mu * vessel.x[1] - momentum == pytest.approx(-LOAD * h, rel=1e-9)
        peak = max(peak, F + LOAD)
    assert 0.08 < flying * h < 0.11  # about the fall from 5 cm, the suspension pulling the pontoon down first
    assert peak > LOAD  # the entry and the buoyancy stop it
    assert np.all(np.abs(vessel.x) < 2e-3)  # back at rest on the draft after 6 s
