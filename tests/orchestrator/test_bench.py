"""`make bench` works and its comparisons are of equal results."""

import json

from wavecat.orchestrator.build.registry import FMUS
from wavecat.orchestrator.studies.bench import main


def test_bench_quick_writes_json_and_markdown(tmp_path, capsys):
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "bench.json").read_text())
    r = report["results"]
    assert r["zoh_recursion"]["max_abs_difference"] < 1e-12  # the two recursions compute the same states
    assert r["analyze"]["seconds_per_evaluation"] > 0
    assert "block-vectorised" in (tmp_path / "bench.md").read_text()


def test_bench_fmu_costs_against_the_null_fmu(fmu_dir, tmp_path):
    from wavecat.orchestrator.studies.bench import fmu_costs

    costs = fmu_costs(fmu_dir, n=50, reps=1)
    assert set(costs) == {"NullSlave", *FMUS}  # every FMU of the registry
    assert costs["NullSlave"]["ratio_to_null"] == 1.0
    assert all(v["doStep_us"] > 0 and v["set_doStep_get_us"] > 0 for v in costs.values())
