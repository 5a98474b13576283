"""The Modelica package (modelica/WaveCat), checked with rumoca: loads, balanced, and equal to the Python library."""

import math
import shutil

import numpy as np
import pytest
import rumoca as rm  # pinned in the test extras (pyproject.toml)
from scipy.integrate import solve_ivp

from wavecat.lqr import lqr_design
from wavecat.plant import state_space
from wavecat.pontoon import GasPontoon
from wavecat.presets import PRESETS

MODELS = ["QuarterVessel", "PontoonGasSpring", "LqrController", "WaveFilter", "ClosedLoop",
          "Examples.PassiveSine", "Examples.LqrSine", "Examples.GasSine"]  # fmt: skip
CONFIG = dict(solver="rk-like", rtol=1e-12, atol=1e-14, dt=0.005)
STOP = 5.0


def _load(repo, name, root=None):
    root = root or repo / "modelica"
    session = rm.Session(roots=[str(repo / "modelica" / "MSLUnits")])
    return session.load(str(root / "WaveCat" / "package.mo"), model=f"WaveCat.{name}")


@pytest.mark.parametrize("name", MODELS)
def test_every_model_loads_and_is_balanced(repo, name):
    info = _load(repo, name).structure()
    assert info.is_balanced and info.is_matched, info


def _simulate(repo, name, params=None):
    r = _load(repo, name).simulate(t=(0.0, STOP), config=rm.SimConfig(**CONFIG), params=params or {})
    data = r.to_dict()["data"]
    return np.asarray(r.time), {k: np.asarray(v) for k, v in data.items()}


def _omega(t):
    return math.sin(2 * math.pi * 0.5 * t)


@pytest.mark.parametrize("name, controlled", [("Examples.PassiveSine", False), ("Examples.LqrSine", True)])
def test_linear_closed_loops_equal_the_python_model(repo, name, controlled):
    sc = PRESETS["paper-as-printed"]
    plant = state_space(sc.vessel, sc.wave)
    K = lqr_design(plant, sc.weights).K if controlled else np.zeros((1, 5))
    Acl, G = plant.A - plant.B @ K, plant.G.ravel()
    t, d = _simulate(repo, name)
    ref = solve_ivp(lambda s, x: Acl @ x + G * _omega(s), (0.0, STOP), [0, 0, 0.01, 0, 0], method="DOP853",
                    rtol=1e-13, atol=1e-16, t_eval=t)  # fmt: skip
    for row, var in ((2, "sys.vessel.zs"), (3, "sys.vessel.zu"), (4, "sys.wave.w")):
        scale = np.abs(ref.y[row]).max()
        np.testing.assert_allclose(d[var], ref.y[row], rtol=0, atol=1e-8 * scale, err_msg=var)


def test_gas_spring_closed_loop_equals_the_python_gas_pontoon(repo):
    sc = PRESETS["paper-as-printed"]
    plant = state_space(sc.vessel, sc.wave)
    pontoon = GasPontoon()
    v = sc.vessel
    A, G = plant.A, plant.G.ravel()

    def rhs(s, x):
        zs_d, zu_d, zs, zu, w = x
        F = pontoon.force(zu, w, 0.0)
        acc_s = (-v.ks * (zs - zu) - v.bs * (zs_d - zu_d)) / v.ms
        acc_u = (v.ks * (zs - zu) + v.bs * (zs_d - zu_d) + F) / v.mu
        return [acc_s, acc_u, zs_d, zu_d, A[4, 4] * w + G[4] * _omega(s)]

    t, d = _simulate(repo, "Examples.GasSine", {"sys.pontoon.x_static": pontoon.static_compression,
                                                 "sys.pontoon.static_load": pontoon.static_load})  # fmt: skip
    ref = solve_ivp(rhs, (0.0, STOP), [0, 0, 0.01, 0, 0], method="DOP853", rtol=1e-12, atol=1e-15, t_eval=t)
    for row, var in ((2, "sys.vessel.zs"), (3, "sys.vessel.zu")):
        scale = np.abs(ref.y[row]).max()
        np.testing.assert_allclose(d[var], ref.y[row], rtol=0, atol=1e-8 * scale, err_msg=var)
    F = np.array([pontoon.force(zu, w) for zu, w in zip(d["sys.vessel.zu"], d["sys.wave.w"], strict=True)])
    np.testing.assert_allclose(d["sys.pontoon.F"], F, rtol=0, atol=1e-8 * np.abs(F).max())


@pytest.mark.parametrize(
    "old, new",
    [("  travel = zs - zu;\n", ""), ("der(zs) = zs_dot;", "der(zs) = zs_dot")],  # one short; a syntax error
)
def test_a_broken_model_fails(repo, tmp_path, old, new):
    shutil.copytree(repo / "modelica" / "WaveCat", tmp_path / "WaveCat")
    f = tmp_path / "WaveCat" / "QuarterVessel.mo"
    text = f.read_text()
    assert old in text
    f.write_text(text.replace(old, new))
    try:
        detected = not _load(repo, "QuarterVessel", root=tmp_path).structure().is_balanced
    except rm.RumocaError:
        detected = True
    assert detected
