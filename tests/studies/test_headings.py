"""`wavecat seastate --heading H1 H2 ...`: every sea state in every heading, the half or whole vessel with the
quarter vessel beside it; the same figures on 1 and on 2 workers, the table made of the studies' rows."""

import json
import math

import numpy as np
import pytest

pytestmark = pytest.mark.usefixtures("fmu_dir")

KW = {"vessel": "half", "preset": "paper-as-printed", "water": "linear", "stop_time": 6.0, "transient": 1.0,
      "operability": False}  # fmt: skip


@pytest.mark.long
def test_two_workers_give_the_one_workers_studies_and_the_table_is_their_rows(systems_dir, tmp_path):
    from wavecat.orchestrator.studies.headings import heading_studies, headings_markdown, write_headings
    from wavecat.orchestrator.studies.sea_study import seastate_study, study_loops

    one = heading_studies([3], [180.0, 90.0], systems=systems_dir, out=tmp_path / "one", workers=1, **KW)
    two = heading_studies([3], [180.0, 90.0], systems=systems_dir, out=tmp_path / "two", workers=2, **KW)
    assert set(one.studies) == set(one.quarter) == {(3, 180.0), (3, 90.0)}
    for k in one.studies:
        for a, b in zip(one.studies[k].rows, two.studies[k].rows, strict=True):
            assert a.rms == b.rms and a.motions == b.motions and a.comfort == b.comfort
    # the quarter beside: the quarter vessel's own study in that sea, run here by hand
    loops = study_loops(systems_dir, "paper-as-printed", "quarter")
    by_hand = seastate_study(3, heading=90.0, loops=loops, stop_time=6.0, transient=1.0, water="linear")
    assert [r.rms for r in by_hand.rows] == [r.rms for r in one.quarter[(3, 90.0)].rows]
    # the table: one line per (state, heading, suspension), its cells the rows' figures
    lines = headings_markdown(one).splitlines()
    body = [ln for ln in lines if ln.startswith("| 3 ")]
    assert len(body) == 2 * len(one.studies[(3, 180.0)].rows)
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    beam = next(ln for ln in body if "90° (beam)" in ln and "| passive |" in ln)
    cells = dict(zip(head, (c.strip() for c in beam.strip("|").split("|")), strict=True))
    row, quarter = one.studies[(3, 90.0)].rows[0], one.quarter[(3, 90.0)].rows[0]
    assert cells["pitch [deg]"] == f"{math.degrees(row.motions['pitch']):.2f}"
    assert cells["seat [m/s²]"] == f"**{row.motions['acc_seat']:.2f}**"
    assert cells["strut travel [mm]"] == f"{1e3 * row.rms.travel:.3g}"
    assert cells["quarter: cabin [m/s²]"] == f"{quarter.rms.acc:.2f}"
    paths = write_headings(one, tmp_path / "table")
    data = json.loads(paths["json"].read_text())
    assert len(data["rows"]) == len(body) and paths["png"].stat().st_size > 0
    assert (tmp_path / "one" / "half_90deg").is_dir() and (tmp_path / "one" / "quarter_90deg").is_dir()


@pytest.mark.long
def test_the_cli_takes_several_headings_and_writes_between_the_readmes_heading_markers(cli, systems_dir, tmp_path):
    from wavecat.orchestrator.studies.headings import HEADING_BEGIN, HEADING_END

    readme = tmp_path / "README.md"
    readme.write_text(f"before\n{HEADING_BEGIN}\nold\n{HEADING_END}\nafter\n")
    r = cli("seastate", "--vessel", "half", "--heading", "head", "beam", "--state", "3", "--stop-time", "4",
            "--transient", "1", "--systems", str(systems_dir), "--out", str(tmp_path / "out"), "--readme",
            str(readme))  # fmt: skip
    assert r.code == 0, r.err
    text = readme.read_text()
    assert text.startswith("before\n") and text.endswith("after\n") and "old" not in text
    assert (tmp_path / "out" / "headings.md").read_text().strip() in text
    bad = cli("seastate", "--heading", "head", "sideways", "--out", str(tmp_path / "x"))
    assert bad.code == 2 and "sideways" in bad.err and len(bad.err.strip().splitlines()) == 1


@pytest.mark.long
def test_the_headings_run_the_craft_controllers_at_every_end_and_the_quarters_beside(systems_dir, tmp_path):
    """`wavecat seastate --heading H1 H2 --vessel half --feedback output --force-at strut`: every study's controller
    is the LQG with its forces in the struts, the half vessel's at every end and the quarter's beside it (the same
    rows as that vessel's own one-heading study)."""
    from wavecat.orchestrator.studies.headings import heading_studies
    from wavecat.orchestrator.studies.sea_study import seastate_study, study_loops

    kw = {**KW, "stop_time": 3.0}  # the half vessel
    hs = heading_studies([3], [180.0, 135.0], systems=systems_dir, out=tmp_path, feedback="output", force_at="strut",
                         **kw)  # fmt: skip
    for studies in (hs.studies, hs.quarter):
        for study in studies.values():
            assert [r.label for r in study.rows][1].startswith("LQG") and study.force_at == "strut"
    loops = study_loops(systems_dir, "paper-as-printed", "half", "output", "strut")
    by_hand = seastate_study(3, heading=135.0, loops=loops, stop_time=3.0, transient=1.0, water="linear")
    for a, b in zip(hs.studies[(3, 135.0)].rows, by_hand.rows, strict=True):  # the Kalman filter's products on one
        assert np.allclose(a.rms, b.rms, rtol=1e-12, atol=0)  # BLAS thread (a worker's) round apart from several
        assert a.motions == pytest.approx(b.motions, rel=1e-12)
