"""Co-simulation regression against the stored references (tests/regression, FMI Cross-Check layout)."""

import numpy as np
import pytest
from fmpy.util import read_csv

from wavecat.orchestrator.studies import regression
from wavecat.orchestrator.studies.regression import SCENARIOS, check, compare, compute, read_opt

REF = regression.REPO / "tests" / "regression"


def test_references_follow_the_cross_check_layout():
    for name, sc in SCENARIOS.items():
        csv_path, opt_path = REF / name / f"{name}_ref.csv", REF / name / f"{name}_ref.opt"
        assert csv_path.stat().st_size <= 1_000_000, name
        opt = read_opt(opt_path)
        assert set(opt) == {"StartTime", "StopTime", "StepSize", "RelTol"} and opt["StopTime"] == sc.stop_time
        ref = read_csv(str(csv_path))
        assert ref.dtype.names[0] == "time" and 1 <= len(ref.dtype.names) - 1 <= 10
        assert ref.dtype.names[1:] == sc.variables
        assert ref["time"][-1] == pytest.approx(sc.stop_time)


def test_every_scenario_reproduces_its_reference(fmu_dir, systems_dir, tmp_path):
    results = check(REF, fmu_dir, systems_dir, plots=tmp_path)
    bad = [f"{n}.{d.variable}: {d.worst:.3g} > {d.limit:.3g} at t = {d.at_time:g} s"
           for n, devs in results.items() for d in devs if not d.ok]  # fmt: skip
    assert not bad, "\n".join(bad)
    assert not list(tmp_path.iterdir())  # no failure plots


@pytest.mark.parametrize("name, overrides", [("VesselPlant", {"ms": 13.5 * 1.01}),
                                             ("passive", {"vessel": {"ms": 13.5 * 1.01}}),
                                             ("PontoonGasSpring_gas", {"p0": 24860.0 * 1.01})])  # fmt: skip
def test_a_one_percent_parameter_change_fails_the_comparison(fmu_dir, systems_dir, tmp_path, name, overrides):
    ref = read_csv(str(REF / name / f"{name}_ref.csv"))
    devs = compare(compute(name, fmu_dir, systems_dir, overrides), ref)
    assert not all(d.ok for d in devs)
    worst = max(devs, key=lambda d: d.worst / d.limit)
    assert worst.worst > 100 * worst.limit  # far outside the band, not at its edge


def test_a_failure_writes_a_plot(fmu_dir, systems_dir, tmp_path, monkeypatch):
    real = regression.compute

    def perturbed(name, fmu_dir, systems_dir, overrides=None):
        data = real(name, fmu_dir, systems_dir, overrides)
        data["zs"] = data["zs"] * 1.01
        return data

    monkeypatch.setattr(regression, "compute", perturbed)
    results = check(REF, fmu_dir, systems_dir, plots=tmp_path, names=["VesselPlant"])
    assert [d.variable for d in results["VesselPlant"] if not d.ok] == ["zs"]
    assert (tmp_path / "VesselPlant_zs.png").stat().st_size > 0
    assert np.isfinite(results["VesselPlant"][0].worst)


def test_every_fmu_of_the_registry_has_a_regression_scenario_and_every_fmu_scenario_names_one():
    from wavecat.orchestrator.build.registry import FMUS
    from wavecat.orchestrator.studies.regression import SCENARIOS

    fmu_targets = {s.target for s in SCENARIOS.values() if s.kind == "fmu"}
    assert fmu_targets == set(FMUS)
