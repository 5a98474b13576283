"""`wavecat seastate` on the command line: JSON and files, bad options, the README's table between its markers."""

import json

import pytest


def test_cli_seastate_json_files_and_bad_options(cli, systems_dir, tmp_path):
    r = cli("seastate", "--state", "3", "--heading", "following", "--speed-kn", "20", "--stop-time", "6",
            "--transient", "1", "--systems", systems_dir, "--out", tmp_path, "--json")  # fmt: skip
    assert r.code == 0, r.err
    out = json.loads(r.out)
    assert out["sea_state"] == 3 and out["full_scale"]["heading_deg"] == 0.0 and len(out["rows"]) == 3
    assert out["model_scale"]["Hs_m"] == pytest.approx(0.88 / 5) and out["full_scale"]["speed_kn"] == pytest.approx(20)
    for key in ("json", "csv", "md", "spectrum", "weighted", "msdv"):
        assert (tmp_path / out["files"][key].split("/")[-1]).stat().st_size > 0, key


BAD = [
    (["--state", "7"], "--state: 7: must be one of 2 (smooth), 3 (slight), 4 (moderate), 5 (rough), 6 (very rough)"),
    (["--heading", "sideways"], "--heading"),
    (["--heading", "200"], "--heading 200: must be a number in [0, 180] [deg]"),
    (["--speed-kn", "-3"], "--speed-kn -3: must be a number in [0, 100] [kn]"),
    (["--scale", "0"], "--scale 0: must be a number in [0.001, 1000]"),
    (["--seed", "-1"], "--seed -1: must be an integer in [0, 2147483647]"),
    (["--transient", "5", "--stop-time", "4"], "--transient 5: must be in [0, stop_time = 4.0 s)"),
    (["--preset", "wamv-12m", "--scale", "5"], "--scale 5: must be 1 (or unset): the preset wamv-12m is a craft at"),
    (["--preset", "wamv-13m"], "--preset wamv-13m: must be one of paper-as-printed, paper-reported, wamv-12m"),
    (["--criterion", "0"], "--criterion 0: must be a number in (0, 100) [m/s2]"),
    (
        ["--criterion", "bridgee"],
        "'bridgee' is neither a number nor one of bridge, light-work, heavy-work, intellectual,",
    ),
    (["--vessel", "third"], "--vessel third: must be one of quarter, half, whole"),
    (["--feedback", "estimate", "--vessel", "half"], "--feedback estimate: must be one of state, output"),
    (["--force-limit", "0"], "--force-limit 0: must be a number in (0, 10] [W]"),
    (
        ["--strut-actuator", "dissipative", "--heading", "head", "beam"],
        "--strut-actuator dissipative: must be active with the force on the pontoon",
    ),
]


def test_a_named_criterion_is_its_nordforsk_value_and_the_table_says_which(cli, systems_dir, tmp_path):
    """--criterion bridge is 0.275 g (NORDFORSK 1987, the bridge of a fast small craft): the same speeds held as the
    number, and the table names the criterion it applied."""
    args = ("seastate", "--systems", systems_dir, "--state", "4", "--stop-time", "3", "--transient", "1",
            "--operability", "--json")  # fmt: skip
    named = cli(*args, "--criterion", "bridge", "--out", tmp_path / "named")
    number = cli(*args, "--criterion", str(0.275 * 9.80665), "--out", tmp_path / "number")
    assert named.code == 0 and number.code == 0, named.err + number.err
    held = [[h["speed_kn"] for h in json.loads(r.out)["operability"]] for r in (named, number)]
    assert held[0] == held[1]
    table = (tmp_path / "named" / "seastates.md").read_text()
    assert "at most 2.7 m/s² (0.275 g; NORDFORSK 1987: the bridge of a fast small craft)" in table


@pytest.mark.parametrize("bad, text", BAD)
def test_cli_seastate_bad_options_exit_2_with_one_line(cli, bad, text, tmp_path):
    r = cli("seastate", *bad, "--out", tmp_path)
    assert r.code == 2 and r.err.count("\n") == 1 and text in r.err, r.err
    assert not any(tmp_path.iterdir())  # nothing written


def test_make_runs_table_goes_between_the_readme_markers(cli, systems_dir, tmp_path):
    from wavecat.orchestrator.studies.readme import replace_block
    from wavecat.orchestrator.studies.seastate import README_BEGIN, README_END

    text = f"# x\n\n{README_BEGIN}\nold table\n{README_END}\n\nafter\n"
    assert (
        replace_block(text, "new\n", README_BEGIN, README_END) == f"# x\n\n{README_BEGIN}\nnew\n{README_END}\n\nafter\n"
    )
    with pytest.raises(ValueError, match="missing or out of order"):
        replace_block(f"{README_END}\n{README_BEGIN}", "t", README_BEGIN, README_END)
    readme = tmp_path / "README.md"
    readme.write_text(text)
    r = cli("seastate", "--state", "2", "3", "--stop-time", "3", "--transient", "1", "--systems", systems_dir,
            "--out", tmp_path, "--readme", readme)  # fmt: skip
    assert r.code == 0, r.err
    body = readme.read_text()
    assert "old table" not in body and body.endswith(f"{README_END}\n\nafter\n")
    rows = [line for line in body.splitlines() if line.startswith("| 2 (") or line.startswith("| 3 (")]
    assert len(rows) == 6 and (tmp_path / "seastates.md").read_text().strip() in body
    r = cli("seastate", "--readme", tmp_path / "no.md", "--out", tmp_path)
    assert r.code == 2 and r.err.count("\n") == 1 and "--readme" in r.err


def test_a_force_limit_clips_the_controllers_force_and_the_table_says_so(cli, systems_dir, tmp_path):
    """--force-limit 0.05: the LQR's force never past 5 % of the weight on the pontoon (the recorded U_cmd)."""
    rc, out, err = cli("seastate", "--systems", systems_dir, "--state", "4", "--stop-time", "4", "--transient", "1",
                       "--force-limit", "0.05", "--json", "--out", tmp_path)  # fmt: skip
    assert rc == 0, err
    data = json.loads(out)
    assert data["force_limit"] == 0.05
    weight = (13.5 + 36.0) * 9.80665
    for row in data["rows"][1:]:
        assert row["rms"]["U"] <= 0.05 * weight * (1 + 1e-12)
    assert "The actuator clips the controller's force at 0.05 W." in (tmp_path / "seastates.md").read_text()
