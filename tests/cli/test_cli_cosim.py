"""`wavecat simulate` and `wavecat compare`: output contracts, files, one-line errors."""

import csv
import json

import numpy as np
import pytest


def test_simulate_writes_fmpy_csv_and_json(cli, systems_dir, tmp_path):
    rc, out, err = cli("simulate", systems_dir / "semi_active.ssd", "--stop-time", "0.5",
                       "--set", "controller.R=0.001", "--set", "wave.seed=7", "--output-interval", "0.01",
                       "--out", tmp_path, "--json")  # fmt: skip
    assert rc == 0 and err == ""
    d = json.loads(out)
    assert d["error"] is None and d["steps"] == 500 and d["schedule"] == "zero-delay"
    rows = list(csv.reader(open(d["csv"])))
    assert rows[0][0] == "time" and "controller.U_cmd" in rows[0] and len(rows) == 52  # header + 51 samples
    assert np.isfinite(d["rms"]["vessel.zs_ddot"])


def test_simulate_reports_fmu_failure_with_exit_1(cli, systems_dir, tmp_path):
    rc, out, err = cli("simulate", systems_dir / "passive.ssd", "--stop-time", "0.1", "--set", "vessel.ms=-2",
                       "--out", tmp_path)  # fmt: skip
    assert rc == 1
    assert (tmp_path / "passive.csv").read_text().startswith('"time"')  # what was recorded is written
    assert err.strip() == ("wavecat simulate: error: vessel at t = 0 s: fmi2ExitInitializationMode: "
                           "vessel: ms = -2.0 kg is invalid: must be a finite number in (0, inf)")  # fmt: skip


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--set", "controller.Q=1"], "controller has no variable 'Q'"),
        (["--set", "ship.ms=1"], "unknown component 'ship'"),
        (["--set", "wave.seed=1.5"], "wave.seed=1.5: not a valid Integer"),
        (["--set", "controller"], "--set controller: must be COMPONENT.VARIABLE=VALUE"),
        (["--schedule", "gauss"], "--schedule gauss: must be one of zero-delay, jacobi"),
        (["--output-interval", "0.0015"], "--output-interval"),
    ],
)
def test_simulate_usage_errors_exit_2_with_one_line(cli, systems_dir, tmp_path, extra, needle):
    rc, out, err = cli("simulate", systems_dir / "semi_active.ssd", "--stop-time", "0.1", "--out", tmp_path,
                       *extra)  # fmt: skip
    assert rc == 2 and out == "" and err.count("\n") == 1 and needle in err, err


def test_simulate_malformed_system_exits_2(cli, tmp_path):
    bad = tmp_path / "bad.ssd"
    bad.write_text("<notssp/>")
    rc, _, err = cli("simulate", bad)
    assert rc == 2 and err.count("\n") == 1 and "is not an SSP 1.0 SystemStructureDescription" in err


def test_compare_json_files_and_plots(cli, systems_dir, tmp_path):
    rc, out, err = cli("compare", "--systems", systems_dir, "--stop-time", "20", "--transient", "2",
                       "--out", tmp_path, "--json")  # fmt: skip
    assert rc == 0, err
    d = json.loads(out)
    for group in ("passive", "controlled"):
        assert set(d[group]) >= {"acc", "travel", "pontoon"}
    assert set(d["reduction_pct"]) == {"acc", "travel", "pontoon"}
    for k in ("acc", "travel", "pontoon"):
        assert d["reduction_pct"][k] == pytest.approx(100 * (1 - d["controlled"][k] / d["passive"][k]))
    # 20 s is short, but the reductions on a common wave are already close to the exact loop's
    assert abs(d["reduction_pct"]["acc"] - d["discrete"]["reduction_pct"]["acc"]) < 5
    for key in ("json", "csv", "figure16", "figure17"):
        assert (tmp_path / d["files"][key].split("/")[-1]).is_file()
    assert open(d["files"]["figure16"], "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def test_a_plant_value_set_alone_is_told_and_set_with_the_design_it_is_not(cli, systems_dir, tmp_path):
    """--set pontoon.kp moves the pontoon only (docs/control.md): compare says the LQR keeps its design kp, in its text
    and its JSON, and names the --set that moves both; with the controller's kp set too it says nothing, and the
    controlled run then differs (the LQR is designed for the stiffer pontoon)."""
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.orchestrator.studies.system_commands import design_notes, start_values

    loops = LoopPair.read(systems_dir, names=("passive", "semi_active"))
    alone = start_values(loops.controlled, ["pontoon.kp=30000", "vessel.bs=900", "wave.seed=3"], loops.roles())
    notes = design_notes(loops.controlled, alone, loops.roles())
    assert [n.split(" = ")[0] for n in notes] == ["pontoon.kp", "vessel.bs"]  # the seed is no design value
    assert "--set controller.kp=30000" in notes[0]
    both = start_values(loops.controlled, ["pontoon.kp=30000", "controller.kp=30000"], loops.roles())
    assert design_notes(loops.controlled, both, loops.roles()) == []
    runs = {}
    for label, extra in (("alone", []), ("both", ["--set", "controller.kp=30000"])):
        rc, out, err = cli("compare", "--systems", systems_dir, "--stop-time", "4", "--transient", "1",
                           "--set", "pontoon.kp=30000", *extra, "--out", tmp_path / label, "--json")  # fmt: skip
        assert rc == 0, err
        runs[label] = json.loads(out)
    assert len(runs["alone"]["notes"]) == 1 and "pontoon.kp = 30000" in runs["alone"]["notes"][0]
    assert runs["both"]["notes"] == []
    assert runs["alone"]["passive"] == runs["both"]["passive"]  # the plant is the same: only the design moved
    assert runs["alone"]["controlled"]["acc"] != runs["both"]["controlled"]["acc"]
    rc, out, _ = cli("compare", "--systems", systems_dir, "--stop-time", "4", "--transient", "1",
                     "--set", "pontoon.kp=30000", "--out", tmp_path / "alone")  # fmt: skip
    assert rc == 0 and "note: pontoon.kp = 30000 changes the plant only" in out


@pytest.mark.long
def test_compare_runs_on_the_whole_vessel_with_the_indicators_over_its_ends(cli, systems_dir, tmp_path):
    """whole_passive and whole_semi_active: each indicator is the root mean square over the four ends of that end's
    RMS (recomputed here from the runs' own columns), and the reductions are near the continuous loop's."""
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair

    rc, out, err = cli("compare", "--vessel", "whole", "--systems", systems_dir, "--stop-time", "60", "--transient",
                       "5", "--out", tmp_path, "--json")  # fmt: skip
    assert rc == 0, err
    d = json.loads(out)
    assert d["vessel"] == "whole" and d["discrete"] is None
    for k in ("acc", "travel", "pontoon"):
        assert abs(d["reduction_pct"][k] - d["lyapunov"]["reduction_pct"][k]) < 5, k
    cmp = compare_systems(loops=LoopPair.read(systems_dir, names=("whole_passive", "whole_semi_active")),
                          stop_time=20.0, transient=5.0)  # fmt: skip
    ends = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")
    for key, r in (("passive", cmp.passive), ("controlled", cmp.controlled)):
        data = cmp.runs[key].data
        keep = data["time"] >= 5.0
        acc = np.sqrt(np.mean([np.mean(data[f"vessel.acc_{e}"][keep] ** 2) for e in ends]))
        pontoon = np.sqrt(np.mean([np.mean((data[f"vessel.zu_{e}"] - data[f"wave_{e}.w"])[keep] ** 2) for e in ends]))
        assert r.acc == pytest.approx(acc, rel=1e-12) and r.pontoon == pytest.approx(pontoon, rel=1e-12)
    assert np.mean(cmp.runs["controlled"].data["controller.U_cmd_aft_port"] ** 2) > 0


def test_compare_knows_a_users_whole_vessel_by_its_wiring_not_its_names(systems_dir, tmp_path):
    """The shipped whole vessel pair written again with other component names (docs/architecture.md's example):
    compare gives the same figures to the bit; a pontoon left unconnected is refused by name."""
    from wavecat.orchestrator.cosim import read_system, write_ssd
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair

    ends = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")
    rename = {"vessel": "hull", "controller": "lqr", **{f"wave_{e}": f"sea{i}" for i, e in enumerate(ends, 1)},
              **{f"pontoon_{e}": f"tube{i}" for i, e in enumerate(ends, 1)}}  # fmt: skip
    for name in ("whole_passive", "whole_semi_active"):
        s = read_system(systems_dir / f"{name}.ssd")
        comps = [(rename[c.name], str(c.source), c.step, c.parameters) for c in s.components.values()]
        cons = [(rename[c.start], c.output, rename[c.end], c.input) for c in s.connections]
        write_ssd(tmp_path / f"{name}.ssd", name, comps, cons, s.base_step, s.stop_time)
    names = ("whole_passive", "whole_semi_active")
    ours = compare_systems(loops=LoopPair.read(tmp_path, names=names), stop_time=3.0, transient=1.0)
    shipped = compare_systems(loops=LoopPair.read(systems_dir, names=names), stop_time=3.0, transient=1.0)
    assert ours.passive == shipped.passive and ours.controlled == shipped.controlled
    assert ours.roles["controlled"].vessel == "hull" and ours.roles["controlled"].waves["aft_port"] == "sea3"
    s = read_system(tmp_path / "whole_passive.ssd")
    cons = [(c.start, c.output, c.end, c.input) for c in s.connections if c.input != "F_fore_port"]
    comps = [(c.name, str(c.source), c.step, c.parameters) for c in s.components.values()]
    write_ssd(tmp_path / "whole_passive.ssd", "whole_passive", comps, cons, s.base_step, s.stop_time)
    from wavecat.orchestrator.cosim import SystemDescriptionError

    with pytest.raises(SystemDescriptionError, match="nothing drives hull.F_fore_port"):
        LoopPair.read(tmp_path, names=names)


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--vessel", "third"], "--vessel third"),
        (["--preset", "nope"], "--preset nope"),
        (["--transient", "50", "--stop-time", "10"], "--transient 50: must be in [0, stop_time = 10.0 s)"),
        (["--seed", "-1"], "--seed -1"),
    ],
)
def test_compare_usage_errors(cli, systems_dir, extra, needle):
    rc, out, err = cli("compare", "--systems", systems_dir, *extra)
    assert rc == 2 and err.count("\n") == 1 and needle in err, err


def test_a_failed_run_of_compare_is_a_named_error_and_exit_1_with_one_line(cli, systems_dir, tmp_path):
    from wavecat.orchestrator.cosim import RunFailed
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.loops import LoopPair

    with pytest.raises(RunFailed) as err:
        compare_systems(loops=LoopPair.read(systems_dir), stop_time=0.3, transient=0.1,
                        overrides={"vessel": {"ms": -2.0}})  # fmt: skip
    assert err.value.what == "passive" and "ms = -2.0 kg is invalid" in err.value.error
    rc, out, err_text = cli("compare", "--systems", systems_dir, "--stop-time", "0.3", "--transient", "0.1",
                            "--set", "vessel.ms=-2", "--out", tmp_path)  # fmt: skip
    lines = err_text.strip().splitlines()
    assert rc == 1 and len(lines) == 1 and lines[0].startswith("wavecat compare: error: passive: vessel at t = 0 s")


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--feedback", "sensors"], "--feedback sensors: must be one of state, output"),
        (["--force-at", "hull", "--vessel", "whole"], "--force-at hull: must be one of pontoon, strut"),
    ],
)
def test_compare_feedback_errors_exit_2_with_one_line(cli, tmp_path, extra, needle):
    rc, out, err = cli("compare", "--stop-time", "10", "--out", tmp_path, *extra)
    assert rc == 2 and out == "" and err.count("\n") == 1 and needle in err, err


def test_simulate_runs_the_shipped_output_feedback_system_by_name(cli, tmp_path):
    rc, out, err = cli("simulate", "semi_active_output", "--stop-time", "0.5", "--out", tmp_path, "--json")
    assert rc == 0, err
    assert "semi_active_output" in out and (tmp_path / "semi_active_output.csv").is_file()


def test_optimize_with_output_feedback_needs_the_cosim_fitness(cli, tmp_path):
    rc, out, err = cli("optimize", "--feedback", "output", "--fitness", "analytic", "--out", tmp_path / "opt")
    assert rc == 2 and out == "" and err.count("\n") == 1, err
    assert "--fitness analytic: must be cosim with --feedback output" in err
