"""The struts' end stops (wavecat.stops) in both integrators, against an event-located solution and by symmetry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from wavecat.params import ParameterError, VesselParams
from wavecat.plant import VesselIntegrator
from wavecat.stops import EndStops
from wavecat.vessel_body import VesselBodyIntegrator
from wavecat.vessels import VesselModel

V = VesselParams(bs=30.0)  # Table 1 but lightly damped, with light stops: released from 80 mm, the strut rings
STOPS = EndStops(stroke=0.02, damping=60.0)  # between its stops several times
X0 = [0.0, 0.0, 0.08, 0.0]


def _reference(x0, t_end):
    """Eq (2) on the linear pontoon with the stop force written out by hand, integrated to 1e-11 with the contacts
    located as events (each segment one smooth system). Returns t -> state."""

    def rhs(t, x, sigma):
        zsd, zud, zs, zu = x
        s, sd = zs - zu, zsd - zud
        f = -V.ks * s - V.bs * sd
        if sigma:
            f += -STOPS.stiffness * (s - sigma * STOPS.stroke) - STOPS.damping * sd
        return [f / V.ms, (-f - V.kp * zu) / V.mu, zsd, zud]

    def crossing(level):
        def event(t, x, sigma):
            return x[2] - x[3] - level

        event.terminal = True
        return event

    segments, t, x = [], 0.0, np.array(x0, dtype=float)
    while t < t_end:
        s = x[2] - x[3]
        sigma = 1 if s > STOPS.stroke else (-1 if s < -STOPS.stroke else 0)
        events = [crossing(STOPS.stroke), crossing(-STOPS.stroke)]
        r = scipy.integrate.solve_ivp(rhs, (t, t_end), x, args=(sigma,), events=events, rtol=1e-11, atol=1e-14,
                                      method="DOP853", dense_output=True)  # fmt: skip
        segments.append(r)
        t, x = r.t[-1], r.y[:, -1].copy()
        if r.status == 1:  # at the contact or release: start the next segment there, on its side
            x[2] += 1e-12 * np.sign(x[0] - x[1])

    def at(tq):
        for r in segments:
            if r.t[0] <= tq <= r.t[-1]:
                return r.sol(tq)
        return segments[-1].sol(tq)

    return at, len(segments) - 1


def _run(h, t_end=1.0):
    q = VesselIntegrator(V, X0, stops=STOPS)
    out = []
    for _ in range(int(round(t_end / h))):
        q.step(-V.kp * q.x[3], h, V.kp)
        out.append(q.x.copy())
    return np.array(out)


def test_the_quarter_vessel_on_its_stops_converges_to_the_event_located_solution():
    ref, contacts = _reference(X0, 1.0)
    assert contacts >= 6  # the record is about the stops: three hits or more, each a contact and a release
    rms, peak = {}, {}
    for h in (2e-3, 5e-4):
        x = _run(h)
        e = np.array([x[k, 2] - ref(h * (k + 1))[2] for k in range(len(x))])
        rms[h], peak[h] = float(np.sqrt(np.mean(e * e))), float(np.abs(e).max())
    # each contact and release is located within its step (linear interpolation of the travel): second order,
    # an eighth of the error or less at a quarter of the step (first order, a stop acting a step late, gives 1/4)
    assert rms[5e-4] < rms[2e-3] / 8
    assert peak[2e-3] < 1e-3 * STOPS.stroke  # within 20 um of the located solution at 2 ms
    errors = peak
    # without the stops the cabin would be elsewhere: the test sees the stops
    free = VesselIntegrator(V, X0)
    far = 0.0
    for k in range(400):
        free.step(-V.kp * free.x[3], 5e-4, V.kp)
        far = max(far, abs(free.x[2] - ref(5e-4 * (k + 1))[2]))
    assert far > 100 * errors[5e-4]


def test_the_stop_force_has_the_sign_of_a_stop_and_the_acceleration_carries_it():
    assert STOPS.forces([0.03, -0.03, 0.01], [0.0, 0.0, 5.0]).tolist() == pytest.approx(
        [-STOPS.stiffness * 0.01, STOPS.stiffness * 0.01, 0.0])  # fmt: skip
    q = VesselIntegrator(V, [0.1, 0.0, 0.05, 0.0], stops=STOPS)
    f = -STOPS.stiffness * (0.05 - STOPS.stroke) - STOPS.damping * 0.1
    assert q.stop_force() == pytest.approx(f, rel=1e-14)
    assert q.acceleration() == pytest.approx((-V.ks * 0.05 - V.bs * 0.1 + f) / V.ms, rel=1e-12)


def test_inside_the_stroke_the_stops_change_nothing_bit_for_bit():
    wide = EndStops(stroke=1.0)
    a, b = VesselIntegrator(V, X0), VesselIntegrator(V, X0, stops=wide)
    for _ in range(500):
        a.step(-V.kp * a.x[3], 1e-3, V.kp, 3.0)
        b.step(-V.kp * b.x[3], 1e-3, V.kp, 3.0)
    assert a.x.tolist() == b.x.tolist() and a.acceleration() == b.acceleration() and b.stop_force() == 0.0


def test_the_body_integrator_of_one_strut_is_the_quarter_vessel_on_its_stops():
    q = VesselIntegrator(V, X0, stops=STOPS)
    b = VesselBodyIntegrator(VesselModel("quarter", V), X0, stops=STOPS)
    acc, stop = b.names.index("heave_acc"), b.names.index("stop_force_end")
    for _ in range(1500):
        F = -V.kp * q.x[3]
        q.step(F, 1e-3, V.kp, 2.0)
        b.step([F], 1e-3, [V.kp], [2.0])
        y = b.outputs()
        assert np.allclose(b.x, q.x, rtol=0, atol=1e-12)
        assert y[acc] == pytest.approx(q.acceleration(), abs=1e-9)
        assert y[stop] == pytest.approx(q.stop_force(), abs=1e-9)


def test_the_whole_vessel_on_one_sea_hits_its_stops_as_four_quarter_vessels():
    """Heave alone (every corner released alike, the same force at every end): each strut is the quarter's."""
    model = VesselModel("whole", V)
    n = len(model.dofs) + len(model.ends)
    x0 = np.zeros(2 * n)
    x0[n] = 0.08  # heave
    b = VesselBodyIntegrator(model, x0, stops=STOPS)
    q = VesselIntegrator(V, X0, stops=STOPS)
    names = b.names
    for _ in range(1500):
        F = -V.kp * q.x[3]
        q.step(F, 1e-3, V.kp)
        b.step([F] * 4, 1e-3, [V.kp] * 4)
        y = b.outputs()
        for e in model.ends:
            assert y[names.index(f"travel_{e.name}")] == pytest.approx(q.x[2] - q.x[3], abs=1e-10)
            assert y[names.index(f"acc_{e.name}")] == pytest.approx(q.acceleration(), abs=1e-7)
            assert y[names.index(f"stop_force_{e.name}")] == pytest.approx(q.stop_force(), abs=1e-6)


def test_a_pitching_whole_vessel_puts_the_fore_and_aft_struts_on_opposite_stops():
    model = VesselModel("whole", V)
    n = len(model.dofs) + len(model.ends)
    x0 = np.zeros(2 * n)
    x0[n + 1] = 0.1 / model.layout.strut_x  # bow up: fore struts extended 0.1 m, aft compressed
    b = VesselBodyIntegrator(model, x0, stops=STOPS)
    y = b.outputs()
    fore = y[b.names.index("stop_force_fore_port")]
    aft = y[b.names.index("stop_force_aft_starboard")]
    assert fore == pytest.approx(-STOPS.stiffness * 0.08) and aft == pytest.approx(STOPS.stiffness * 0.08)
    # the pitch acceleration is the stops' moment over the inertia (the struts' springs add theirs)
    free = VesselBodyIntegrator(model, x0)
    i = b.names.index("pitch_acc")
    moment = 4 * STOPS.stiffness * 0.08 * model.layout.strut_x  # the fore pair pulls down, the aft pushes up
    assert b.outputs()[i] - free.outputs()[i] == pytest.approx(-moment / model.mass_matrix[1, 1], rel=1e-12)


@pytest.mark.parametrize("field, value", [("stroke", 0.0), ("stroke", math.inf), ("stiffness", -1.0),
                                          ("damping", -1.0), ("damping", math.nan)])  # fmt: skip
def test_bad_stops_are_refused_naming_the_value_and_its_range(field, value):
    with pytest.raises(ParameterError, match=field):
        EndStops(**{field: value})


def test_the_stated_rule_of_the_stops():
    s = EndStops.for_strut(0.5, ks=600.0, ms=90.0)
    assert s.stiffness == 6000.0 and s.damping == pytest.approx(2 * 0.5 * math.sqrt(6000.0 * 90.0))
    assert EndStops() == EndStops.for_strut(0.25, V.ks, V.ms)
