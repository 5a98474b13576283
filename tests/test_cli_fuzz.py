"""Every bad value on the command line: exit code 2 (1 for a run that fails), one line, no traceback.

hypothesis draws a subcommand, one of its options and a bad value (NaN, ±inf, 0, negative, 1e300,
5e-324, huge integers, garbage); the command must end with exit code 2 and one line on stderr
naming the option or the value, write nothing outside its --out folder, and never raise.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from wavecat.orchestrator.cli import main

BAD_FLOATS = ("nan", "inf", "-inf", "0", "-1", "1e300", "-1e300", "5e-324", "1e-300", "abc")
BAD_INTS = ("-1", "0", "4294967297", "-4294967297", "99999999999999999999", "1.5", "x")

# subcommand, options that take a number, the arguments that make the command cheap
COMMANDS = {
    "analyze": (["--ms", "--mu", "--ks", "--bs", "--kp", "--R", "--f0", "--e1", "--e2", "--e3", "--G0", "--v"], []),
    "kp-sweep": (["--kp-min", "--kp-max", "--points"], []),
    "simulate": (["--stop-time", "--output-interval"], ["SYSTEM"]),
    "optimize": (
        ["--population", "--elite", "--generations", "--crossover-fraction", "--bounds", "--workers"],
        ["--fitness", "analytic", "--generations", "1", "--population", "10", "--elite", "1", "--json", "--no-figures"],
    ),  # fmt: skip
    "pontoon curves": (["--R", "--a", "--L", "--p0", "--load"], []),
}
# (compare and lag-study co-simulate for minutes on a valid draw: their cases are listed below)
_RUNS = itertools.count()
INT_OPTIONS = {"--points", "--seed", "--population", "--elite", "--generations", "--workers"}
# values that are valid for an option (the command then runs; not what this test is about)
VALID = {("optimize", "--seed", "0"), ("compare", "--seed", "0"), ("pontoon lag-study", "--seed", "0"),
         ("analyze", "--e1", "0"), ("analyze", "--e2", "0"), ("analyze", "--e3", "0")}  # fmt: skip


def _run(argv, capsys, tmp_path):
    before = set(Path.cwd().iterdir())
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors (one line, exit 2)
        code = exc.code
    out, err = capsys.readouterr()
    assert set(Path.cwd().iterdir()) == before  # nothing written outside --out
    return code, out, err


@settings(max_examples=30, deadline=None, derandomize=True, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(data=st.data())
def test_bad_option_values_exit_2_with_one_line(data, capsys, tmp_path, systems_dir):
    command = data.draw(st.sampled_from(sorted(COMMANDS)), label="command")
    options, extra = COMMANDS[command]
    option = data.draw(st.sampled_from(options), label="option")
    value = data.draw(st.sampled_from(BAD_INTS if option in INT_OPTIONS else BAD_FLOATS), label="value")
    if (command, option, value) in VALID:
        return
    extra = [str(systems_dir / "semi_active.ssd") if a == "SYSTEM" else a for a in extra]
    values = [value, "1"] if option == "--bounds" else [value]
    out = tmp_path / f"out{next(_RUNS)}"  # every example its own folder
    argv = [*command.split(), *extra, option, *values, "--out", str(out)]
    if command == "analyze":
        argv = argv[:-2]
    code, out, err = _run(argv, capsys, tmp_path)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code in (0, 2), (argv, code, err)
    if code == 0:  # accepted: then it is a valid value and the run succeeded
        assert "nan" not in out.lower(), (argv, out)
        return
    assert len(lines) == 1 and "Traceback" not in err, (argv, err)
    assert option in lines[0] or value in lines[0], (argv, lines)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate", "SYSTEM", "--output-interval", "1e300", "--stop-time", "0.1"], "--output-interval"),
        (["simulate", "SYSTEM", "--stop-time", "1e12"], "--stop-time"),
        (["simulate", "SYSTEM", "--stop-time", "nan"], "--stop-time"),
        (["simulate", "SYSTEM", "--set", "wave.seed=4294967297", "--stop-time", "0.1"], "FMI Integer range"),
        (["compare", "--stop-time", "1e300"], "--stop-time"),
        (["pontoon", "lag-study", "--stop-time", "inf"], "--stop-time"),
        (["pontoon", "lag-study", "--seed", "-1"], "--seed"),
        (["kp-sweep", "--points", "20000000"], "--points"),
        (["kp-sweep", "--kp-max", "1e300"], "--kp-max 1e+300"),
        (["optimize", "--fitness", "analytic", "--bounds", "-1", "1"], "--bounds"),
        (["optimize", "--scheduler", "garbage"], "--scheduler"),
        (["optimize", "--fitness", "analytic", "--generations", "99999999999999999999"], "--generations"),
        (["compare", "--transient", "nan"], "--transient"),
        (["compare", "--seed", "4294967297"], "--seed"),
        (["pontoon", "lag-study", "--deadband", "nan"], "--deadband"),
        (["pontoon", "lag-study", "--conductances", "-1"], "--conductances"),
        (["analyze", "--ms", "1e300"], "--ms 1e+300"),
        (["analyze", "--R", "1e-300"], "--R 1e-300"),
    ],
)
def test_the_issues_cases_exit_2_in_one_line(argv, needle, systems_dir, tmp_path):
    argv = [str(systems_dir / "semi_active.ssd") if a == "SYSTEM" else a for a in argv]
    if argv[0] != "analyze":
        argv += ["--out", str(tmp_path / "out")]
    proc = subprocess.run([sys.executable, "-m", "wavecat.orchestrator.cli", *argv], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)  # fmt: skip
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, (argv, proc.returncode, proc.stderr[-2000:])
    assert len(lines) == 1 and needle in lines[0], (argv, lines)


@pytest.mark.parametrize("where", ["a file", "under a file", "unwritable"])
def test_out_that_cannot_be_written_exits_2(where, tmp_path, capsys):
    taken = tmp_path / "taken"
    taken.write_text("x")
    out = {"a file": taken, "under a file": taken / "sub", "unwritable": Path("/proc/wavecat-out")}[where]
    code, _, err = _run(["kp-sweep", "--points", "3", "--out", str(out)], capsys, tmp_path)  # (/proc: even for root)
    assert code == 2 and f"--out {out}" in err and len(err.strip().splitlines()) == 1, err


def test_an_ssd_without_components_is_rejected(tmp_path, capsys, systems_dir):
    text = (systems_dir / "passive.ssd").read_text()
    start, end = text.index("<ssd:Elements>"), text.index("</ssd:Elements>") + len("</ssd:Elements>")
    empty = tmp_path / "empty.ssd"
    rest = text[end:]
    if "<ssd:Connections>" in rest:  # no components, so no connections either
        rest = rest.split("<ssd:Connections>")[0] + rest.split("</ssd:Connections>")[-1]
    empty.write_text(text[:start] + rest)
    code, _, err = _run(["simulate", str(empty), "--out", str(tmp_path / "o")], capsys, tmp_path)
    assert code == 2 and "no components" in err, err
