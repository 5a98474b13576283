"""Interoperability: libcosim and Ecos run the same SSP files; the matching schedule reproduces them.

Third-party hosts, with the other Pythons' and out-of-process hosts: ``make test-hosts`` (CI runs it)."""

import numpy as np
import pytest

from wavecat.orchestrator.cosim import simulate_system
from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.orchestrator.cosim.third_party import run_in_subprocess

pytestmark = pytest.mark.hosts

VARS = ["vessel.zs_ddot", "vessel.zu", "vessel.travel", "wave.w", "pontoon.F"]
WHOLE = ["vessel.acc_bow", "vessel.pitch", "vessel.travel_aft_port", "wave_aft_starboard.w", "pontoon_fore_port.F",
         "controller.U_cmd_aft_port", "controller.U_cmd_fore_starboard"]  # fmt: skip
SYSTEMS = ("passive", "semi_active", "semi_active_single_rate", "whole_semi_active")
STOP = 2.0


@pytest.fixture(scope="module")
def engine_runs(systems_dir):
    runs = {}
    for system in SYSTEMS:
        cols = WHOLE if system.startswith("whole") else VARS + (["controller.U_cmd"] if system != "passive" else [])
        for engine in ("libcosim", "ecos"):
            runs[system, engine] = run_in_subprocess(engine, systems_dir / f"{system}.ssd", STOP, cols)
    return runs


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_matching_schedule_reproduces_the_engine(systems_dir, engine_runs, system, engine):
    theirs = engine_runs[system, engine]
    ours = simulate_system(read_system(systems_dir / f"{system}.ssd"), stop_time=STOP, schedule=engine).data
    for col in [c for c in theirs if "." in c]:
        seen = ~np.isnan(theirs[col])  # libcosim samples each component at its own steps
        assert seen.sum() >= (190 if col.startswith("controller") else 1990), col
        scale = np.abs(theirs[col][seen]).max()
        np.testing.assert_allclose(ours[col][seen], theirs[col][seen], rtol=0, atol=1e-12 * scale, err_msg=col)


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_engines_differ_from_the_zero_delay_schedule(systems_dir, engine_runs, engine):
    theirs = engine_runs["semi_active", engine]
    ours = simulate_system(read_system(systems_dir / "semi_active.ssd"), stop_time=STOP).data
    col = "vessel.zs_ddot"
    seen = ~np.isnan(theirs[col])
    assert np.abs(ours[col][seen] - theirs[col][seen]).max() > 1e-3 * np.abs(theirs[col][seen]).max()
