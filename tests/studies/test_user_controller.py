"""A user's own controller FMU in a shipped loop (`shipped_systems.with_controller`, fmus/examples/travel_damper.py)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wavecat.presets import PRESETS

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "fmus" / "examples" / "travel_damper.py"


@pytest.fixture(scope="module")
def user_fmu(tmp_path_factory) -> Path:
    """The example built as a user builds it: plain pythonfmu, nothing of wavecat inside."""
    out = tmp_path_factory.mktemp("user_fmu")
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(EXAMPLE), "-d", str(out)], check=True,
                   cwd=out, capture_output=True)  # fmt: skip
    return out / "TravelDamper.fmu"


def test_the_users_controller_runs_in_compare_and_seastate_on_the_sensors(user_fmu, tmp_path, fmu_dir, monkeypatch):
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.orchestrator.studies.sea_study import seastate_study
    from wavecat.orchestrator.studies.shipped_systems import with_controller

    monkeypatch.setenv("WAVECAT_FMU_DIR", str(fmu_dir))
    for name in ("semi_active_strut_output", "semi_active_strut_output_comfort"):
        with_controller(name, user_fmu, tmp_path)
    sc = PRESETS["paper-as-printed"]
    loops = LoopPair.read(tmp_path, names=("passive", "semi_active_strut_output"))
    assert not loops.own_controller and loops.controller_name == "TravelDamper" and loops.force_at == "strut"
    quiet = {"sensors": {"acc_noise": 0.0, "travel_noise": 0.0, "pressure_noise": 0.0}}  # readings = the truth
    cmp = compare_systems(sc, loops=loops, stop_time=6.0, transient=1.0, overrides=quiet)
    assert cmp.controller == "TravelDamper" and cmp.discrete is None
    assert all(np.isnan(v) for v in cmp.lyapunov["reduction_pct"].values())  # no LQR to predict
    d = cmp.runs["controlled"].data
    # the FMU's own law off the record: after its step at t_k, U = -c (travel(t_k) - travel(t_(k-1))) / T
    travel = d["vessel.travel"][::10]
    want = np.clip(-300.0 * np.diff(travel) / 0.01, -1000.0, 1000.0)
    got = d["controller.U_cmd"][11::10][: len(want)]
    np.testing.assert_allclose(got, want[: len(got)], rtol=1e-9, atol=1e-9)
    assert np.abs(want).max() > 1.0  # it pushes
    study = seastate_study(4, scenario=sc, loops=LoopPair.read(tmp_path, names=("passive_comfort",
                           "semi_active_strut_output_comfort")), stop_time=6.0, transient=1.0)  # fmt: skip
    assert [r.label for r in study.rows] == ["passive", "TravelDamper (a user's controller)"]
    assert study.rows[1].rms.U > 0.0


def test_with_controller_names_what_is_wrong(user_fmu, tmp_path, fmu_dir, monkeypatch):
    from wavecat.orchestrator.cosim import SystemDescriptionError, read_system
    from wavecat.orchestrator.studies.shipped_systems import with_controller

    monkeypatch.setenv("WAVECAT_FMU_DIR", str(fmu_dir))
    with pytest.raises(ValueError, match="system.*passive.*a controlled system"):
        with_controller("passive", user_fmu, tmp_path)
    with pytest.raises(ValueError, match="controller.*an .fmu file"):
        with_controller("semi_active", tmp_path / "nothing.fmu", tmp_path)
    with_controller("semi_active", fmu_dir / "ComfortMeter.fmu", tmp_path)  # an FMU without the controller's variables
    with pytest.raises(SystemDescriptionError, match="controller"):
        read_system(tmp_path / "semi_active.ssd")


def test_a_users_whole_vessel_controller_runs_on_every_ends_sensors(tmp_path, fmu_dir, monkeypatch):
    """fmus/examples/travel_dampers.py, built with pythonfmu, in the whole vessel's sensor loop with the forces in the
    struts: every strut's force is its own law off that end's recorded travel."""
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.orchestrator.studies.shipped_systems import with_controller

    monkeypatch.setenv("WAVECAT_FMU_DIR", str(fmu_dir))
    src = REPO / "fmus" / "examples" / "travel_dampers.py"
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(src), "-d", str(tmp_path)], check=True,
                   cwd=tmp_path, capture_output=True)  # fmt: skip
    with_controller("whole_semi_active_strut_output", tmp_path / "TravelDampers.fmu", tmp_path)
    loops = LoopPair.read(tmp_path, names=("whole_passive", "whole_semi_active_strut_output"))
    assert not loops.own_controller and loops.controller_name == "TravelDampers" and loops.force_at == "strut"
    quiet = {"sensors": {"acc_noise": 0.0, "travel_noise": 0.0, "pressure_noise": 0.0}}  # every end's sensors
    cmp = compare_systems(PRESETS["paper-as-printed"], loops=loops, stop_time=4.0, transient=1.0, overrides=quiet)
    d = cmp.runs["controlled"].data
    for end in ("fore_port", "aft_starboard"):
        travel = d[f"vessel.travel_{end}"][::10]
        want = np.clip(-300.0 * np.diff(travel) / 0.01, -1000.0, 1000.0)
        got = d[f"controller.U_cmd_{end}"][11::10][: len(want)]
        np.testing.assert_allclose(got, want[: len(got)], rtol=1e-9, atol=1e-9)
        assert np.abs(want).max() > 1.0
        # the vessel takes a force at the controller's next communication point: the record shows a do_step
        # controller's output from its step's start (the master's recorder), the vessel one controller period later
        np.testing.assert_array_equal(d[f"vessel.strut_force_{end}"][21:], d[f"controller.U_cmd_{end}"][11:-10])
