"""Every bad value on the command line: exit code 2 (1 for a run that fails), one line, no traceback.

hypothesis draws a subcommand, one of its options and a bad value (NaN, ±inf, 0, negative, 1e300,
5e-324, huge integers, garbage); the command must end with exit code 2 and one line on stderr
naming the option or the value, write nothing outside its --out folder, and never raise.
"""

from __future__ import annotations

import argparse
import itertools
import os
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from wavecat.orchestrator.cli import build_parser
from wavecat.orchestrator.studies.options import finite as _finite

BAD_FLOATS = ("nan", "inf", "-inf", "0", "-1", "1e300", "-1e300", "5e-324", "1e-300", "abc")
BAD_INTS = ("-1", "0", "4294967297", "-4294967297", "99999999999999999999", "1.5", "x")

REPO = Path(__file__).resolve().parents[2]
# cheap arguments per subcommand, so that a draw that turns out valid runs in seconds
BASE = {
    ("analyze",): [],
    ("kp-sweep",): ["--points", "3"],
    ("simulate",): ["SYSTEM", "--stop-time", "0.05"],
    ("compare",): ["--stop-time", "0.3", "--transient", "0.1"],
    ("optimize",): [
        "--fitness",
        "analytic",
        "--population",
        "4",
        "--elite",
        "1",
        "--generations",
        "1",
        "--no-figures",
        "--json",
    ],  # fmt: skip
    ("pontoon", "curves"): [],
    ("pontoon", "compare"): ["--measured", str(REPO / "docs" / "data" / "compression_test_synthetic.csv")],
    ("pontoon", "lag-study"): ["--stop-time", "0.3", "--conductances", "1e-6"],
    ("seastate",): ["--stop-time", "0.3", "--transient", "0.1"],
    ("actuators",): ["--stop-time", "0.3", "--transient", "0.1"],
    ("regress", "check"): [str(REPO / "tests" / "regression"), "--only", "WaveSource"],
    ("regress", "update"): [str(REPO / "tests" / "regression"), "--only", "WaveSource", "--dry-run"],
}
NO_OUT = {("analyze",), ("regress", "check"), ("regress", "update")}  # commands without --out
_RUNS = itertools.count()
_NON_FINITE = re.compile(r"\b(nan|inf)\b", re.IGNORECASE)


def _numeric_options():
    """(subcommand words, option, type, nargs) of every option of the parser that takes a number."""
    found = []

    def walk(parser, words):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, (*words, name))
            elif action.option_strings and action.type in (int, _finite):
                found.append((words, action.option_strings[-1], action.type, action.nargs))

    walk(build_parser(), ())
    return found


OPTIONS = _numeric_options()


def _run(argv, cli, tmp_path):
    before = set(Path.cwd().iterdir())
    code, out, err = cli(*argv)
    assert set(Path.cwd().iterdir()) == before  # nothing written outside --out
    return code, out, err


def test_every_subcommand_is_covered():
    assert {words for words, *_ in OPTIONS} == set(BASE)


CLI_FUZZ = settings(
    max_examples=int(os.environ.get("WAVECAT_CLI_FUZZ_EXAMPLES", "60")),
    deadline=None,
    derandomize=True,
    phases=[Phase.explicit, Phase.generate],  # no shrinking: each example runs a command
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


@CLI_FUZZ
@given(data=st.data())
def test_bad_option_values_exit_2_with_one_line(data, cli, tmp_path, systems_dir):
    words, option, kind, nargs = data.draw(st.sampled_from(OPTIONS), label="option")
    value = data.draw(st.sampled_from(BAD_INTS if kind is int else BAD_FLOATS), label="value")
    values = [value] + ["1"] * ((nargs if isinstance(nargs, int) else 1) - 1)
    base = [str(systems_dir / "semi_active.ssd") if a == "SYSTEM" else a for a in BASE[words]]
    argv = [*words, *base, option, *values]
    if words not in NO_OUT:
        argv += ["--out", str(tmp_path / f"out{next(_RUNS)}")]  # every example its own folder
    code, out, err = _run(argv, cli, tmp_path)
    lines = [line for line in err.splitlines() if "error:" in line]  # (a GA's progress lines are not errors)
    if option == "--stop-after" and code == 130:  # a valid G: the run stops resumably, as documented
        return
    assert code in (0, 1, 2), (argv, code, err)
    if code == 0:  # the value was valid after all: then the answer is finite
        assert not _NON_FINITE.search(out), (argv, out)
        return
    assert len(lines) == 1 and "Traceback" not in err, (argv, err)
    if code == 2:  # the line names the option (or its field in the library) or shows the value
        names = (option, option.lstrip("-").replace("-", "_"), value, _shown(value))
        assert any(n and n in lines[0] for n in names), (argv, lines)


def _shown(value: str) -> str | None:
    try:
        return f"{float(value):g}"
    except ValueError:
        return None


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
def test_the_issues_cases_exit_2_in_one_line(cli, argv, needle, systems_dir, tmp_path):
    argv = [str(systems_dir / "semi_active.ssd") if a == "SYSTEM" else a for a in argv]
    if argv[0] != "analyze":
        argv += ["--out", str(tmp_path / "out")]
    code, _, err = cli(*argv, cwd=tmp_path, timeout=300)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, (argv, code, err[-2000:])
    assert len(lines) == 1 and needle in lines[0], (argv, lines)


@pytest.mark.parametrize("where", ["a file", "under a file", "unwritable"])
def test_out_that_cannot_be_written_exits_2(where, tmp_path, cli):
    taken = tmp_path / "taken"
    taken.write_text("x")
    out = {"a file": taken, "under a file": taken / "sub", "unwritable": Path("/proc/wavecat-out")}[where]
    code, _, err = _run(["kp-sweep", "--points", "3", "--out", str(out)], cli, tmp_path)  # (/proc: even for root)
    assert code == 2 and f"--out {out}" in err and len(err.strip().splitlines()) == 1, err


def test_an_ssd_without_components_is_rejected(tmp_path, cli, systems_dir):
    text = (systems_dir / "passive.ssd").read_text()
    start, end = text.index("<ssd:Elements>"), text.index("</ssd:Elements>") + len("</ssd:Elements>")
    empty = tmp_path / "empty.ssd"
    rest = text[end:]
    if "<ssd:Connections>" in rest:  # no components, so no connections either
        rest = rest.split("<ssd:Connections>")[0] + rest.split("</ssd:Connections>")[-1]
    empty.write_text(text[:start] + rest)
    code, _, err = _run(["simulate", str(empty), "--out", str(tmp_path / "o")], cli, tmp_path)
    assert code == 2 and "no components" in err, err
