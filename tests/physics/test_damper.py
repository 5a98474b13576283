"""The controllable damper in the strut (wavecat.damper): it gives the demand only where it takes energy out."""

import math

import numpy as np
import pytest

from wavecat.damper import check_strut_actuator, damper_force
from wavecat.estimator import LqgController, kalman_design
from wavecat.lqr import lqr_design
from wavecat.plant import state_space
from wavecat.presets import PRESETS
from wavecat.sensors import SensorParams, measurement

SC = PRESETS["paper-as-printed"]


@pytest.mark.parametrize(("u", "v", "want"), [(10.0, -0.1, 10.0), (-10.0, 0.1, -10.0), (10.0, 0.1, 0.0),
                                               (-10.0, -0.1, 0.0), (10.0, 0.0, 0.0), (0.0, 1.0, 0.0)])  # fmt: skip
def test_the_damper_gives_the_demand_only_against_the_relative_velocity(u, v, want):
    got = damper_force(u, v)
    assert got == want
    assert got * v <= 0.0  # the power it gives the masses, U (zs' - zu'), is never positive


def test_nan_stays_nan_and_a_bad_kind_is_named():
    assert math.isnan(damper_force(math.nan, 0.3))
    with pytest.raises(ValueError, match="strut_actuator.*'ram'.*active, dissipative"):
        check_strut_actuator("ram")


def test_the_lqg_with_a_damper_commands_the_lqrs_force_where_its_estimate_dissipates_and_none_elsewhere():
    plant = state_space(SC.vessel, SC.wave, "strut")
    meas = measurement(SC.vessel, SensorParams(), 0.01, "strut")
    kal = kalman_design(plant, meas, 0.01)
    K = lqr_design(plant, SC.weights).K
    active, damper = LqgController(K, kal, D=meas.D), LqgController(K, kal, D=meas.D, dissipative=True)
    rng = np.random.default_rng(4)
    given = zero = 0
    for _ in range(200):
        y = rng.normal(size=3) * [2.0, 5e-3, 5e-3]
        damper.set_state(active.get_state())  # the same estimate before the sample
        u_a, u_d = active.update(y), damper.update(y)
        x = active.estimate
        if u_a * (x[0] - x[1]) < 0.0:
            assert u_d == u_a
            given += 1
        else:
            assert u_d == 0.0
            zero += 1
        assert damper.applied == u_d  # the filter propagates under the damper's force
    assert given > 20 and zero > 20
