"""The floating pontoon in the shipped loops (pontoon.mode = floating): the co-simulation of the FMUs is the
library's loop (wavecat.pontoon + wavecat.plant) stepped by hand on the recorded wave, and in a sea the
water only pushes: the pontoon flies, and re-enters."""

import numpy as np
import pytest

from wavecat.orchestrator.cosim import read_system, simulate_system, typed_start_values
from wavecat.params import VesselParams
from wavecat.plant import VesselIntegrator
from wavecat.pontoon import ActuatedPontoon

REC = ["wave.w", "wave.w_dot", "wave.w_ddot", "vessel.zs", "vessel.zu", "vessel.zu_dot", "pontoon.F",
       "pontoon.added_mass", "pontoon.contact", "pontoon.compression"]  # fmt: skip


@pytest.fixture(scope="module")
def sea_run(systems_dir):
    system = read_system(systems_dir / "passive_comfort.ssd")  # sea state 4, head seas, 30 kn (model scale)
    values = typed_start_values(system, {"pontoon": {"mode": "floating"}})
    r = simulate_system(system, stop_time=8.0, record=REC, start_values=values)
    assert r.error is None
    return system, r.data


def test_the_cosimulated_floating_pontoon_is_the_librarys_loop(sea_run):
    """zero-delay at 1 ms: at t_k the pontoon reads the vessel's state and the wave, its force, stiffness and
    added mass drive the vessel's step; by hand on the recorded wave, the same trajectory to rounding (through
    flights and re-entries: test_in_a_sea_...)."""
    system, d = sea_run
    h = system.base_step
    pontoon, vessel = ActuatedPontoon("floating"), VesselIntegrator(VesselParams())
    states = []
    for w, w_dot, w_ddot in zip(d["wave.w"][:-1], d["wave.w_dot"][:-1], d["wave.w_ddot"][:-1], strict=True):
        z, z_dot = vessel.x[3], vessel.x[1]
        states.append(vessel.x.copy())
        f = pontoon.force(z, w, 0.0, z_dot, w_dot, w_ddot)  # with the diffraction force m_a w_ddot
        m_a, k = pontoon.added_mass(z, w), pontoon.stiffness(z, w)
        pontoon.step(z, w, 0.0, h, z_dot, w_dot)
        vessel.step(f, h, k, m_a)
    states = np.array(states)  # (the recorded feedthrough outputs, F, are read before the inputs of t_k are set)
    assert np.allclose(states[:, 3], d["vessel.zu"][:-1], rtol=0, atol=1e-12)
    assert np.allclose(states[:, 2], d["vessel.zs"][:-1], rtol=0, atol=1e-12)
    assert np.allclose(states[:, 1], d["vessel.zu_dot"][:-1], rtol=0, atol=1e-10)


def test_in_a_sea_the_water_only_pushes_and_the_pontoon_flies(sea_run):
    system, d = sea_run
    load = (13.5 + 36.0) * 9.80665
    water = d["pontoon.F"] + load  # what the water (and the actuator) push with
    assert np.all(water >= -1e-9)
    flying = d["pontoon.compression"] <= 0.0  # the keel above the surface
    assert 0.02 < flying.mean() < 0.6  # sea state 4 at 30 kn on the model's pontoon: it leaves the water
    assert np.all(water[flying] == 0.0) and np.all(d["pontoon.added_mass"][flying] == 0.0)
    assert np.all(d["pontoon.contact"][flying] == 0.0)
    assert np.all(water[d["pontoon.contact"] == 0.0] == 0.0)  # no contact: no force (also in the water: no pull)
    # every landing is a water entry: the force exceeds the buoyancy of the immersion it lands at
    landings = np.flatnonzero(flying[:-1] & ~flying[1:]) + 1
    assert len(landings) >= 2
    A_inf = ActuatedPontoon("floating").model.A_inf
    assert np.all(d["pontoon.added_mass"][landings] < A_inf)  # the added mass grows back on entry
