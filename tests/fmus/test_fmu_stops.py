"""The vessel FMUs' end stops equal the library's (wavecat.stops), the quarter's and the whole vessel's, 1e-12."""

import numpy as np

from wavecat.params import VesselParams
from wavecat.plant import VesselIntegrator
from wavecat.stops import EndStops
from wavecat.vessel_body import VesselBodyIntegrator
from wavecat.vessels import MODEL_LENGTH, VesselModel, craft_points

from fmu_util import Instance

STOPS = EndStops(stroke=0.015, stiffness=60000.0, damping=300.0)
STEPS = np.array([1e-3, 2e-3, 5e-4, 3e-3] * 100)  # irregular: a split step must not depend on the grid


def test_vessel_plant_on_its_stops_equals_the_integrator(fmus):
    v = VesselParams()
    inst = Instance(fmus["VesselPlant"])
    inst.init(zs_start=0.06, end_stops=True, stroke=STOPS.stroke, stop_stiffness=STOPS.stiffness,
              stop_damping=STOPS.damping)  # fmt: skip
    integ = VesselIntegrator(v, [0.0, 0.0, 0.06, 0.0], stops=STOPS)
    t, on = 0.0, 0
    for h in STEPS:
        F = -v.kp * integ.x[3]
        inst.set(F=F, stiffness=v.kp)
        inst.step(t, h)
        t += h
        integ.step(F, h, v.kp)
        got = inst.get("zs_dot", "zu_dot", "zs", "zu", "zs_ddot", "stop_force")
        want = [*integ.x, integ.acceleration(), integ.stop_force()]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        on += got[-1] != 0.0
    assert 20 < on < len(STEPS) - 20  # on and off its stops
    inst.free()


def test_whole_vessel_plant_on_its_stops_equals_the_body_integrator(fmus):
    model = VesselModel("whole", VesselParams(), points=craft_points(MODEL_LENGTH))
    inst = Instance(fmus["WholeVesselPlant"])
    start = {"heave_start": 0.05, "pitch_start": 0.02, "roll_start": -0.03}
    inst.init(**start, end_stops=True, stroke=STOPS.stroke, stop_stiffness=STOPS.stiffness, stop_damping=STOPS.damping)
    n = len(model.dofs) + len(model.ends)
    x0 = np.zeros(2 * n)
    x0[n : n + 3] = [0.05, 0.02, -0.03]
    integ = VesselBodyIntegrator(model, x0, stops=STOPS)
    ends = [e.name for e in model.ends]
    names = list(integ.names)
    kp, t, on = model.vessel.kp, 0.0, set()
    for h in STEPS[:200]:
        zu = integ.x[2 * len(model.dofs) + len(ends) :]
        F = -kp * zu
        inst.set(**{f"F_{e}": F[i] for i, e in enumerate(ends)}, **{f"stiffness_{e}": kp for e in ends})
        inst.step(t, h)
        t += h
        integ.step(F, h, [kp] * 4)
        np.testing.assert_allclose(inst.get(*names), integ.outputs(), rtol=1e-12, atol=1e-12)
        on |= {e for e in ends if inst.get(f"stop_force_{e}")[0] != 0.0}
    assert on == set(ends)  # every strut met a stop
    inst.free()
