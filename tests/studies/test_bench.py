"""`make bench` works, its comparisons are of equal results, and its report shows what it measured."""

import json
import math

import pytest

from wavecat.orchestrator.fmubuild.registry import FMUS
from wavecat.orchestrator.studies.bench import main


def test_bench_quick_writes_json_and_markdown(tmp_path, capsys):
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "bench.json").read_text())
    r = report["results"]
    assert r["zoh_recursion"]["max_abs_difference"] < 1e-12  # the two recursions compute the same states
    md = (tmp_path / "bench.md").read_text()
    # the table is the JSON's: each figure appears as measured, not a stale or default text
    assert f"{1e3 * r['analyze']['seconds_per_evaluation']:.3f} ms" in md
    assert f"{r['zoh_recursion']['block_us_per_step']:.3f} µs/step" in md
    assert f"**{r['zoh_recursion']['speedup_block_vs_naive']:.1f}×**" in md


def test_bench_fmu_costs_against_the_null_fmu(fmu_dir, tmp_path):
    from wavecat.orchestrator.studies.bench_engine import fmu_costs

    before = sorted(p.name for p in fmu_dir.iterdir())
    costs = fmu_costs(fmu_dir, n=50, reps=1, work=tmp_path)
    assert set(costs) == {"NullSlave", *FMUS}  # every FMU of the registry
    assert sorted(p.name for p in fmu_dir.iterdir()) == before  # the do-nothing FMU went to its own folder
    assert (tmp_path / "NullSlave.fmu").is_file()
    # the baseline is the do-nothing FMU on pythonfmu's own binary: ours (the native layer) may be faster, so no
    # order is asserted, only that each figure was measured (a broken timer gives 0 and an infinite ratio)
    assert all(math.isfinite(x) and x > 0 for v in costs.values() for x in v.values()), costs


@pytest.mark.long
def test_bench_steps_the_whole_vessel_beside_the_quarter(systems_dir):
    """The whole vessel's cost per base step beside the quarter's, each against its own bare FMU calls, libcosim and
    Ecos: every runner measured, and the report's table made of those figures."""
    from wavecat.orchestrator.studies.bench import whole_vs_quarter_lines
    from wavecat.orchestrator.studies.bench_engine import cosim_speed

    q, wh = (cosim_speed(systems_dir / f"{name}.ssd", 0.2) for name in ("semi_active", "whole_semi_active"))
    assert (q["fmus"], wh["fmus"], wh["base_steps"]) == (4, 10, 200)
    assert set(q["wall_seconds_per_simulated_second"]) == set(wh["wall_seconds_per_simulated_second"]) >= {
        "orchestrator_zero-delay", "raw_fmu_calls", "libcosim", "ecos"}  # fmt: skip
    assert all(math.isfinite(v) and v > 0 for v in wh["wall_seconds_per_simulated_second"].values())
    text = "\n".join(whole_vs_quarter_lines(q, wh))
    ratio = wh["wall_seconds_per_simulated_second"]["libcosim"] / q["wall_seconds_per_simulated_second"]["libcosim"]
    assert "| libcosim | " in text and f"{ratio:.2f}×" in text and "2.50× as many" in text
