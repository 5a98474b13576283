"""The gas-spring pontoon of section 3 (wavecat.gasspring): geometry, gas law, force, stiffness, calibration."""

import math

import numpy as np
import pytest

from wavecat.gasspring import GasSpring, GasSpringParams
from wavecat.params import VesselParams
from wavecat.pontoon import STANDARD_GRAVITY

W = (VesselParams().ms + VesselParams().mu) * STANDARD_GRAVITY
GEOMS = ("closed", "paper")
SHAPES = [GasSpringParams(), GasSpringParams(R=0.3, a=0.4, L=2.0, p0=1e4), GasSpringParams(R=0.1, a=0.05)]


def _boundary(g: GasSpring, x: float, n: int = 20000) -> np.ndarray:
    """Points along the deformed section: saddle arc, right side arc from P, flat, left side arc."""
    p, sec = g.params, g.section(x)
    R, al = p.R, g.alpha
    t = np.linspace(math.pi / 2 + al / 2, math.pi / 2 - al / 2, n)
    top = np.column_stack([R * np.cos(t), R * np.sin(t)])
    P, Q = top[-1], np.array([sec.b / 2, x - R])
    # the circle of radius R through P and Q on the outer side, walked from P by theta
    mid, d = (P + Q) / 2, Q - P
    inward = np.array([d[1], -d[0]]) / np.linalg.norm(d)  # the arc bulges outwards: its centre is inwards
    C = mid + inward * math.sqrt(max(R * R - (np.linalg.norm(d) / 2) ** 2, 0.0))
    a0 = math.atan2(P[1] - C[1], P[0] - C[0])
    s = np.linspace(a0, a0 - sec.theta, n)
    right = np.column_stack([C[0] + R * np.cos(s), C[1] + R * np.sin(s)])
    left = right[::-1] * [-1, 1]
    return np.vstack([top, right, left])


@pytest.mark.parametrize("params", SHAPES)
@pytest.mark.parametrize("geometry", GEOMS)
def test_undeformed_area_is_a_circle_and_the_perimeter_is_kept(params, geometry):
    g = GasSpring(params, geometry)
    assert g.section(0.0).S == pytest.approx(math.pi * params.R**2, rel=1e-13)
    for x in np.linspace(0.0, 0.95 * g.x_max, 17):
        assert g.section(x).perimeter == pytest.approx(2 * math.pi * params.R, rel=1e-12)


@pytest.mark.parametrize("params", SHAPES)
def test_the_closed_section_closes_and_eq_9_is_its_area(params):
    """Independent: walk the boundary (saddle, side arcs of radius R) and integrate its area."""
    g = GasSpring(params)
    for x in (0.2 * g.x_max, 0.05 * g.x_max, 0.6 * g.x_max):
        sec = g.section(x)
        pts = _boundary(g, x)
        right_end = pts[2 * 20000 - 1]
        np.testing.assert_allclose(right_end, [sec.b / 2, x - params.R], atol=1e-9 * params.R)  # ends on the flat
        xs, ys = pts[:, 0], pts[:, 1]
        shoelace = 0.5 * abs(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1)))
        assert shoelace == pytest.approx(sec.S, rel=1e-7)


@pytest.mark.parametrize("geometry", GEOMS)
def test_stiffness_is_the_derivative_of_the_force(geometry):
    g = GasSpring(geometry=geometry)
    for x in (1e-4, 0.003, 0.02, 0.05, 0.15, 0.4):
        fd = (g.force(x + 1e-7) - g.force(x - 1e-7)) / 2e-7
        assert g.stiffness(x) == pytest.approx(fd, rel=1e-6)
        F, k = g.force_and_stiffness(x)
        assert F == pytest.approx(g.force(x), rel=1e-14) and k == pytest.approx(g.stiffness(x), rel=1e-12)


def test_isothermal_law_and_the_force_correction():
    g = GasSpring()
    p = g.params
    assert g.force(0.0) == 0.0 and g.stiffness(0.0) == 0.0 and g.pressure(0.0) == pytest.approx(p.p0)
    x = 0.04
    V1 = g.section(x).S * p.L
    assert (g.pressure(x) + p.pa) * V1 == pytest.approx((p.p0 + p.pa) * math.pi * p.R**2 * p.L, rel=1e-13)  # eq 11
    assert g.force(x) == pytest.approx((g.pressure(x) - p.p0) * p.a * p.L, rel=1e-12)  # eq 12 less p0 S0
    # eq (13) as printed uses (p1 + pa) where dF/dx needs (p0 + pa)
    ratio = g.stiffness_eq13_as_printed(x) / g.stiffness(x)
    assert ratio == pytest.approx((g.pressure(x) + p.pa) / (p.p0 + p.pa), rel=1e-12) and ratio > 1.0


def test_figure_8_shape_sharp_rise_below_20_mm_then_about_linear():
    g = GasSpring()
    ks = [g.stiffness(x) for x in np.linspace(0.0, 0.1, 101)]
    assert np.all(np.diff(ks) > 0)  # rises with compression
    slope = [(g.stiffness(x + 1e-5) - g.stiffness(x - 1e-5)) / 2e-5 for x in (0.002, 0.04)]
    assert slope[0] > 3 * slope[1]  # steep at first (k ~ sqrt(x))
    xs = np.linspace(0.02, 0.06, 41)
    k = np.array([g.stiffness(x) for x in xs])
    fit = np.polyval(np.polyfit(xs, k, 1), xs)
    assert 1 - np.sum((k - fit) ** 2) / np.sum((k - k.mean()) ** 2) > 0.998  # then about linear


def test_printed_and_closed_geometry_differ_by_a_few_percent():
    c, p = GasSpring(), GasSpring(geometry="paper")
    dev = max(abs(c.force(x) - p.force(x)) / c.force(x) for x in np.linspace(0.001, 0.06, 60))
    assert 0.005 < dev < 0.04


def test_compression_outside_the_geometric_limit_is_an_error():
    g = GasSpring()
    assert g.x_max == pytest.approx(g.params.R * (1 + math.cos(g.alpha / 2)))
    for bad in (-0.001, g.x_max * 1.01, math.nan):
        with pytest.raises(ValueError, match=r"compression x = .* m is invalid: must be in \[0, 0.49"):
            g.section(bad)
    with pytest.raises(ValueError, match="a = 0.6 m is invalid"):
        GasSpringParams(R=0.25, a=0.6)
    with pytest.raises(ValueError, match="R"):
        GasSpringParams(R=-1.0)


def test_equilibrium_and_calibration_to_table_1():
    g = GasSpring()
    eq = g.equilibrium(W)
    assert g.force(eq.x) == pytest.approx(W, rel=1e-10)
    for vary in ("p0", "L"):
        spring, e = g.calibrate(W, 16000.0, vary)
        assert e.stiffness == pytest.approx(16000.0, rel=1e-8) and spring.force(e.x) == pytest.approx(W, rel=1e-10)
    spring, _ = g.calibrate(W, 16000.0, "p0")
    assert spring.params.p0 == pytest.approx(GasSpringParams().p0, rel=1e-3)  # the shipped default is calibrated
    assert eq.stiffness == pytest.approx(16000.0, rel=2e-3)
    with pytest.raises(ValueError, match="cannot be reached"):
        g.calibrate(W, 1000.0, "p0")
    with pytest.raises(ValueError, match="carries at most"):
        g.equilibrium(1e9)
