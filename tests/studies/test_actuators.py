"""`wavecat actuators`: the passive suspension and six controllers on one wave record per sea state."""

import json

import pytest

from wavecat.presets import PRESETS
from wavecat.spectra import KNOT
from wavecat.waves import SpectralSea

SHORT = {"stop_time": 12.0, "transient": 2.0}


@pytest.fixture(scope="module")
def study(systems_dir):
    from wavecat.orchestrator.studies.actuators import actuator_study

    return actuator_study([4], systems=systems_dir, workers=1, **SHORT)


@pytest.mark.long
def test_every_row_is_the_seastate_row_of_its_controller_on_the_same_record(study, systems_dir):
    from wavecat.orchestrator.studies.actuators import CASES, tuned_weights
    from wavecat.orchestrator.studies.sea_study import run_row, study_loops

    assert [label for _, label in study.rows] == ["passive", *(c.label for c in CASES)]
    sc = PRESETS["wamv-12m"]
    sea = SpectralSea.from_sea_state(4, speed=30 * KNOT, heading=180.0, scale=1.0)
    for case in (CASES[0], CASES[3]):  # the pontoon's LQR and the strut's damper, rerun through seastate's path
        loops = study_loops(systems_dir, "wamv-12m", "quarter", case.feedback, case.force_at)
        assert study.settings["weights"][case.label] == list(tuned_weights("wamv-12m", case))
        row, _ = run_row(sea, sc, case.label, tuned_weights("wamv-12m", case), loops=loops, seed=1, water="floating",
                         force_limit=1 / 3, strut_actuator=case.strut_actuator, **SHORT)  # fmt: skip
        assert row.rms == study.rows[(4, case.label)].rms, case.label
    for (_, label), r in study.rows.items():  # within the budget
        assert r.validity.peak_force_ratio <= 1 / 3 + 1e-12, label
    damper, active = study.rows[(4, "LQR, a damper in the strut")], study.rows[(4, "LQR, force in the strut")]
    assert damper.rms != active.rms  # the damper's law acts


@pytest.mark.long
def test_more_workers_give_the_same_rows(study, systems_dir):
    from wavecat.orchestrator.studies.actuators import actuator_study

    again = actuator_study([4], systems=systems_dir, workers=2, **SHORT)
    assert {k: r.rms for k, r in again.rows.items()} == {k: r.rms for k, r in study.rows.items()}


@pytest.mark.long
def test_the_table_files_and_readme_block(cli, systems_dir, tmp_path):
    from wavecat.orchestrator.studies.actuators import ACTUATORS_BEGIN, ACTUATORS_END

    readme = tmp_path / "R.md"
    readme.write_text(f"# x\n{ACTUATORS_BEGIN}\nold\n{ACTUATORS_END}\ntail\n")
    r = cli("actuators", "--state", "4", "--stop-time", "6", "--transient", "1", "--systems", systems_dir,
            "--out", tmp_path / "o", "--readme", readme, "--json")  # fmt: skip
    assert r.code == 0, r.err
    data = json.loads(r.out)
    assert len(data["rows"]) == 7 and data["settings"]["force_limit"] == pytest.approx(1 / 3)
    text = readme.read_text()
    assert "old" not in text and "| 4 | LQR, a damper in the strut |" in text
    assert text.endswith(f"{ACTUATORS_END}\ntail\n")
    for key in ("table", "csv", "json", "png"):
        assert (tmp_path / "o" / f"actuators.{ {'table': 'md'}.get(key, key) }").stat().st_size > 0


@pytest.mark.parametrize(
    ("bad", "text"),
    [
        (["--force-limit", "-1"], "--force-limit -1"),
        (["--state", "9"], "--state: 9"),
        (["--preset", "x"], "--preset x"),
    ],
)
def test_bad_options_exit_2_with_one_line(cli, tmp_path, bad, text):
    r = cli("actuators", *bad, "--out", tmp_path)
    assert r.code == 2 and text in r.err and len(r.err.strip().splitlines()) == 1, r.err


@pytest.mark.long
def test_untuned_rows_use_the_presets_weights_and_operability_finds_each_rows_speed(systems_dir):
    """``tuned=False``: every controller with the preset's e. With operability each row's speed held is the
    fastest of the grid whose co-simulated RMS zs'' meets 0.2 g, the next faster one (if tried) failing it."""
    from wavecat.orchestrator.studies.actuators import CASES, actuator_study, actuators_markdown
    from wavecat.orchestrator.studies.operability import CRITERION

    cases = (CASES[2],)
    st = actuator_study([3], systems=systems_dir, cases=cases, tuned=False, operability=True, stop_time=8.0,
                        transient=2.0)  # fmt: skip
    assert st.settings["weights"] == {CASES[2].label: list(PRESETS["wamv-12m"].weights.e)}
    assert set(st.held) == set(st.rows)
    for key, h in st.held.items():
        assert h.tried[30.0] == st.rows[key].rms.acc  # the study's own row is the top speed's run
        if h.speed_kn is not None:
            assert h.tried[h.speed_kn] <= CRITERION
            faster = h.speed_kn + 5.0
            assert faster > 30.0 or faster not in h.tried or h.tried[faster] > CRITERION
        else:
            assert all(v > CRITERION for v in h.tried.values())
    table = actuators_markdown(st)
    assert "speed held at 0.2 g [kn] |" in table and "the preset's weights e1, e2, e3" in table
