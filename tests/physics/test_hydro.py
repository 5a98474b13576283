"""The water model of wavecat.hydro against closed forms: the hydrostatics of a circular section, the
von Karman and Wagner entry of a cylinder, and the radiation fit against the solver's table."""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from wavecat.hydro import (
    ENTRY_THEORIES,
    RHO_SEA,
    RadiationModel,
    Section,
    entry_added_mass,
    fit_radiation,
    immersed_area,
    pontoon_radiation,
    radiation_tables,
    slamming_force,
    waterline_half_width,
)

R, L = 0.25, 1.2
S = Section(R, L)


@pytest.mark.parametrize("d", [0.01, 0.05, 0.1293, 0.25, 0.4, 0.49])
def test_immersed_area_is_the_integral_of_the_chord(d):
    chord, _ = quad(lambda y: 2.0 * math.sqrt(max(R * R - (y - R) ** 2, 0.0)), 0.0, d, epsabs=1e-14)
    assert immersed_area(R, d) == pytest.approx(chord, rel=1e-10)
    assert waterline_half_width(R, d) == pytest.approx(math.sqrt(R * R - (d - R) ** 2), rel=1e-12)


def test_the_water_only_pushes_and_a_submerged_pontoon_displaces_its_volume():
    d = np.linspace(-1.0, 1.0, 20001)
    f = S.buoyancy(d)
    assert np.all(f >= 0.0) and np.all(f[d <= 0.0] == 0.0)  # out of the water: no force at all
    assert np.all(np.diff(f) >= 0.0)
    assert S.buoyancy(R) == pytest.approx(RHO_SEA * 9.80665 * L * math.pi * R * R / 2, rel=1e-14)  # half
    assert S.buoyancy(5.0) == pytest.approx(RHO_SEA * 9.80665 * L * math.pi * R * R, rel=1e-14)  # all of it
    # the stiffness is the slope of the buoyancy (central differences)
    h = 1e-7
    for x in (0.02, 0.1293, 0.3):
        assert S.stiffness(x) == pytest.approx((S.buoyancy(x + h) - S.buoyancy(x - h)) / (2 * h), rel=1e-6)


def test_far_out_of_the_water_or_far_under_it_the_section_has_no_overflow():
    """An input of 1e300 m (a host's fuzz) gives the limits, without a floating-point warning."""
    with np.errstate(all="raise"):
        assert S.buoyancy(1e300) == S.buoyancy(2 * R) and S.buoyancy(-1e300) == 0.0
        assert S.stiffness(1e300) == 0.0 == S.stiffness(-1e300)


def test_the_model_pontoon_floats_at_the_draft_that_carries_the_quarter_vessel():
    weight = (13.5 + 36.0) * 9.80665  # Table 1: ms + mu, standard gravity
    d0 = S.draft(weight)
    assert S.buoyancy(d0) == pytest.approx(weight, rel=1e-12)
    assert 0.12 < d0 < 0.14  # about half the radius
    with pytest.raises(ValueError, match="not carried"):
        S.draft(1e6)


@pytest.mark.parametrize("theory, cs", [("von-karman", math.pi), ("wagner", 2.0 * math.pi)])
def test_a_cylinder_entering_at_constant_speed_feels_the_classical_slamming_coefficient(theory, cs):
    """F = d/dt(m_a V) with m_a = rho pi c^2 / 2 L: C_s = F / (rho V^2 R L) = pi (von Karman), 2 pi (Wagner)
    (Faltinsen 1990, ch. 9), while the wetted half-width c is below R."""
    V = 3.0
    k = ENTRY_THEORIES[theory]
    t = np.linspace(1e-4, 0.9 * R / (k * V), 50)  # c = sqrt(k R V t) < R
    F = slamming_force(S, V * t, V, theory=theory)
    assert np.allclose(F / (RHO_SEA * V * V * R * L), cs, rtol=1e-12)
    # the momentum the water takes: the integral of F is m_a(zeta(T)) V
    T = t[-1]
    assert F[0] * T == pytest.approx(entry_added_mass(S, V * T, theory) * V, rel=1e-12)


def test_the_entry_force_is_the_rate_of_the_waters_momentum_on_a_decelerating_entry():
    """F = d/dt(m_a(zeta) zeta') on zeta = V t - a t^2 / 2, against central differences of m_a zeta'."""
    V, a, h = 2.0, 15.0, 1e-6
    for t in (0.002, 0.005, 0.008):
        zeta, v = V * t - a * t * t / 2, V - a * t

        def momentum(tt):
            return entry_added_mass(S, V * tt - a * tt * tt / 2) * (V - a * tt)

        fd = (momentum(t + h) - momentum(t - h)) / (2 * h)
        assert slamming_force(S, zeta, v, -a) == pytest.approx(fd, rel=1e-6)


def test_past_the_early_stage_the_added_mass_stays_and_the_slam_is_over():
    full = RHO_SEA * math.pi * R * R / 2 * L  # the half-immersed cylinder's infinite-frequency added mass
    assert entry_added_mass(S, R) == pytest.approx(full) and entry_added_mass(S, 2 * R) == pytest.approx(full)
    assert slamming_force(S, R / 2, 3.0) == 0.0
    assert slamming_force(S, 0.01, -3.0) == 0.0  # leaving the water: no entry force
    assert slamming_force(S, -0.01, 3.0) == 0.0  # above the water


def test_the_fit_recovers_a_known_rational_kernel():
    """A and B made from a known stable K(s) = (b1 s + b2 s^2) / (s^3 + ...): the fit of the same order finds its
    poles, and its A and B to rounding."""
    poles = np.array([-1.5 + 4.0j, -1.5 - 4.0j, -0.7])
    den = np.real(np.poly(poles))
    num = np.array([30.0, 200.0, 0.0])  # 30 s^2 + 200 s
    w = np.geomspace(0.1, 50.0, 60)
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    A_inf = 40.0
    fit = fit_radiation(w, A_inf + K.imag / w, K.real, A_inf, order=3)
    found = np.sort_complex(np.linalg.eigvals(fit.a))
    assert np.allclose(found, np.sort_complex(poles), atol=1e-8)
    assert fit.fit_error < 1e-10


@pytest.mark.parametrize("name", ["model", "wamv-12m"])
def test_each_shipped_radiation_fit_agrees_with_its_solvers_table(name):
    """Each pontoon's coefficients (wavecat.hydro_coefficients, written by the build from Capytaine): a stable
    memory, K(0) = 0, and the fit within its stated errors (5 % for the model, 7 % for the craft) of the
    solver's A and B; the table is for the pontoon it names, at the draft that carries its weight."""
    from wavecat.craft import CRAFTS

    table = radiation_tables()[name]
    model = RadiationModel.from_dict(table["radiation"])
    section = Section(table["R"], table["L"], table["rho"])
    assert table["draft"] == pytest.approx(section.draft(table["weight"]), rel=1e-12)
    if name in CRAFTS:
        craft = CRAFTS[name]
        assert (table["R"], table["L"], table["weight"]) == (craft.radius, craft.half_length, craft.weight)
    assert pontoon_radiation(section, table["weight"]).A_inf == model.A_inf
    assert model.order == 3 and np.all(np.linalg.eigvals(model.a).real < 0)
    w = model.omega
    e_a = np.max(np.abs(model.fitted_added_mass(w) - model.added_mass)) / np.max(model.added_mass)
    e_b = np.max(np.abs(model.fitted_damping(w) - model.damping)) / np.max(model.damping)
    assert e_a == pytest.approx(model.added_mass_error, rel=1e-9) and e_b == pytest.approx(
        model.damping_error, rel=1e-9
    )
    assert model.fit_error <= (0.05 if name == "model" else 0.07)
    assert abs(model.kernel_frf(1e-6)[0].real) < 1e-6  # no damping at zero frequency
    # the added mass is of the size of the half-immersed 2D section's, rho pi R^2 / 2 per metre (121 kg over L)
    r, length = table["R"], table["L"]
    assert 0.3 < model.A_inf / (RHO_SEA * math.pi * r * r / 2 * length) < 1.0
    # damping peaks in the band of the floating pontoon mode, sqrt(k / (m + A)) at its draft: about 7 rad/s
    # for the model, 6 rad/s for the craft (a broad peak, 2.9-6.5 rad/s within 10 % of its top)
    assert 0.4 < w[np.argmax(model.damping)] / math.sqrt(9.80665 / r) < 1.2  # omega sqrt(R / g) = 0.92, 1.07
    again = RadiationModel.from_dict(model.as_dict())
    assert np.array_equal(again.a, model.a) and again.fit_error == model.fit_error


@pytest.mark.parametrize("name", ["model", "wamv-12m"])
def test_each_radiation_table_is_mesh_converged_to_one_percent(name):
    """The refinement study written beside each table (`wavecat.hydro_bem.refinement`), read back and judged here:
    the meshes get finer, A_inf is the first-order extrapolate of the two lid-free meshes it names and the study's
    own finest pair extrapolates to it within 0.5 %, and at every frequency of the study the table's mesh is within
    1 % of the extrapolate from it and the finest, and its values are the table's (same mesh, same solver)."""
    table = radiation_tables()[name]
    study, mesh = table["refinement"], table["mesh"]
    rows = {r["n_arc"]: r for r in study["rows"]}
    ns = sorted(rows)
    assert [rows[n]["panels"] for n in ns] == sorted(rows[n]["panels"] for n in ns) and len(ns) >= 3

    def extrapolate(n1, v1, n2, v2):  # error ~ c / n
        return (n2 * v2 - n1 * v1) / (n2 - n1)

    (n1, a1), (n2, a2) = ((int(n), a) for n, a in mesh["A_inf_from"].items())
    A_inf = table["radiation"]["A_inf"]
    assert A_inf == pytest.approx(extrapolate(n1, a1, n2, a2), rel=1e-12)
    assert rows[n1]["A_inf"] == a1 and rows[n2]["A_inf"] == a2
    finest, second = ns[-1], ns[-2]
    assert extrapolate(second, rows[second]["A_inf"], finest, rows[finest]["A_inf"]) == pytest.approx(A_inf, rel=5e-3)
    # the lid-free A_inf converges monotonically, first order: each refinement moves it less
    steps = np.diff([rows[n]["A_inf"] for n in ns])
    assert np.all(steps < 0) or np.all(steps > 0)
    n, top = mesh["n_arc"], rows[mesh["n_arc"]]
    omega = np.asarray(table["radiation"]["omega"])
    for key, solver in (("A", "added_mass"), ("B", "damping")):
        values = np.asarray(table["radiation"][solver])
        for i, w in enumerate(study["omega"]):
            j = int(np.argmin(abs(omega - w)))
            assert omega[j] == pytest.approx(w, rel=1e-12) and top[key][i] == pytest.approx(values[j], rel=1e-9)
            series = [rows[m][key][i] for m in ns]
            if sorted(series) in (series, series[::-1]):  # a trend: its first-order limit
                limits = [extrapolate(n, top[key][i], finest, rows[finest][key][i])]
            else:  # scattered about a limit: every finer mesh's value
                limits = [rows[m][key][i] for m in ns if m > n]
            for limit in limits:
                assert top[key][i] == pytest.approx(limit, rel=0.01), (key, w, series)


def test_a_pontoon_without_a_table_is_refused_naming_the_tables():
    with pytest.raises(ValueError, match=r"R = 0\.3 m.*the tables are for model: R = 0\.25 m.*wamv-12m"):
        pontoon_radiation(Section(0.3, 1.2), 400.0)


@pytest.mark.long
def test_the_solver_table_is_what_the_build_computes(tmp_path):
    """make radiation again for the model's pontoon without the refinement study (Capytaine, about 20-40 s): the
    same table and the same fit, to what the solver reproduces across environments. The stored table came from
    an earlier venv; a fresh one (capytaine 3.0.0, numpy 2.4.6, scipy 1.17.1; one thread or two, with the study or
    without) gives the added mass within 9e-7 and the damping within 8.2e-6 of it (December 2026), A_inf to
    1e-14. The tolerance, 1e-4, is a hundredth of the table's own mesh error (0.16-0.55 %, the refinement study)
    and far below what a change of mesh, frequencies or draft does (1e-3 and more)."""
    out = tmp_path / "coefficients.py"
    cmd = [sys.executable, "-m", "wavecat.hydro_bem", "--only", "model", "--no-study", "--out", str(out)]
    subprocess.run(cmd, check=True, capture_output=True)
    scope: dict = {}
    exec(out.read_text(), scope)
    new = RadiationModel.from_dict(scope["TABLES"]["model"]["radiation"])
    old = pontoon_radiation()
    assert np.allclose(new.added_mass, old.added_mass, rtol=1e-4) and np.allclose(new.damping, old.damping, rtol=1e-4)
    assert new.A_inf == pytest.approx(old.A_inf, rel=1e-9)
    assert np.allclose(new.fitted_damping(old.omega), old.fitted_damping(old.omega), rtol=1e-4, atol=1e-6)
