"""The wavecat command line: output contract, one-line errors with exit code 2."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from wavecat.analysis import analyze
from wavecat.presets import PRESETS


def test_analyze_json_contract(cli):
    rc, out, err = cli("analyze", "--preset", "paper-reported", "--json")
    assert rc == 0 and err == ""
    d = json.loads(out)
    for group in ("passive", "controlled"):
        assert set(d[group]) >= {"acc", "travel", "pontoon", "U"}
    assert set(d["reduction_pct"]) == {"acc", "travel", "pontoon"}
    assert len(d["K"]) == 5
    a = analyze(PRESETS["paper-reported"])
    assert d["fitness"] == pytest.approx(a.fitness.value, rel=1e-12)
    assert d["reduction_pct"]["acc"] == pytest.approx(a.reduction_pct["acc"], rel=1e-12)


def test_analyze_overrides_reach_the_model(cli):
    rc, out, _ = cli("analyze", "--kp", "20000", "--R", "0.001", "--f0", "0.5", "--json")
    assert rc == 0
    d = json.loads(out)
    a = analyze(PRESETS["paper-as-printed"].replace(kp=20000.0, R=0.001, f0=0.5))
    assert d["parameters"]["kp"] == 20000.0
    assert d["controlled"]["acc"] == pytest.approx(a.controlled.acc, rel=1e-12)


def test_analyze_table(cli):
    rc, out, _ = cli("analyze")
    assert rc == 0
    assert "paper-as-printed" in out and "fitness (19)" in out and "85.82%" in out


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["analyze", "--ms", "-1"], "--ms -1: must be a finite number in (0, inf) [kg]"),
        (["analyze", "--f0", "0"], "--f0 0: must be a finite number in (0, inf) [Hz]"),
        (["analyze", "--R", "nan"], "argument --R: 'nan' is not a finite number"),
        (["analyze", "--e1", "-3"], "in [0, inf)"),
        (["analyze", "--ms", "abc"], "argument --ms: 'abc' is not a number"),
        (["analyze", "--preset", "nope"], "--preset nope: must be one of paper-as-printed, paper-reported"),
        (["analyze", "--bogus", "1"], "unrecognized arguments: --bogus"),
        (["kp-sweep", "--kp-min", "5", "--kp-max", "1"], "--kp-min 5: must be below kp_max = 1.0 [N/m]"),
        (["kp-sweep", "--points", "1"], "--points 1: must be an integer in [2, 100000]"),
    ],
)
def test_invalid_values_exit_2_with_one_line(cli, argv, needle, tmp_path):
    if argv[0] == "kp-sweep":  # its own --out: the checkout's results/ may hold a make run's sweep
        argv = [*argv, "--out", str(tmp_path / "out")]
    rc, out, err = cli(*argv)
    assert rc == 2
    assert out == ""
    assert err.count("\n") == 1, err
    assert needle in err


def test_kp_sweep_writes_png_and_csv(cli, tmp_path: Path):
    rc, out, _ = cli("kp-sweep", "--out", str(tmp_path), "--points", "5")
    assert rc == 0
    png = tmp_path / "figure3_kp_sweep.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader((tmp_path / "figure3_kp_sweep.csv").open()))
    assert len(rows) == 5 and float(rows[0]["kp [N/m]"]) == 2000.0  # every header names its unit
    assert float(rows[-1]["force_rms [N]"]) == pytest.approx(64000.0 * float(rows[-1]["pontoon_rms [m]"]), rel=1e-9)


def test_console_script_is_installed():
    exe = Path(sys.executable).with_name("wavecat")
    proc = subprocess.run([str(exe), "analyze", "--json"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "reduction_pct" in json.loads(proc.stdout)
    proc = subprocess.run([str(exe), "analyze", "--kp", "-5"], capture_output=True, text=True, check=False)
    assert proc.returncode == 2 and proc.stderr.strip().startswith("wavecat analyze: error: --kp -5")


def _entry_defaults(cmd) -> dict:
    """A command's defaults found independently of `Command.defaults`: the entry point's signature, and the
    dataclasses its **settings take, read here with inspect and dataclasses."""
    import dataclasses
    import importlib
    import inspect

    module, _, name = cmd.entry.partition(":")
    f = getattr(importlib.import_module(f"wavecat.orchestrator.studies.{module}"), name)
    found = {p.name: p.default for p in inspect.signature(f).parameters.values() if p.default is not p.empty}
    for where in cmd.also:
        mod, _, cls = where.partition(":")
        found |= {k.name: k.default for k in dataclasses.fields(getattr(importlib.import_module(f"wavecat.{mod}"),
                                                                            cls)) if k.name not in found}  # fmt: skip
    return found


def test_every_option_defaults_to_its_entry_points_own_value_and_the_table_restates_none():
    """The command line holds no default of its own (issue 33): the parser's default of every option is the entry
    point's (its signature, or the dataclass its **settings take), None for a model parameter (the preset's value),
    off for an option of the command line alone; and no command's row writes a value for an option."""
    import argparse
    import ast

    from wavecat.orchestrator.cli import build_parser
    from wavecat.orchestrator.commands import CLI_ONLY, commands
    from wavecat.orchestrator.studies.options import MODEL, SPRING

    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    for cmd in commands():
        group, _, leaf = cmd.name.rpartition(" ")
        p = (
            subs[cmd.name]
            if not group
            else next(a for a in subs[group]._actions if isinstance(a, argparse._SubParsersAction)).choices[leaf]
        )
        entry = _entry_defaults(cmd)
        for action in p._actions:
            name = action.dest
            if name not in cmd.names():
                continue
            if name in entry:
                want = [] if name == "set" else entry[name]
            elif name in CLI_ONLY:
                want = False
            else:
                assert name in MODEL or name in SPRING or action.required or not action.option_strings, (cmd.name, name)
                want = None
            assert action.default == want, (cmd.name, name, action.default, want)
    import wavecat.orchestrator.commands as table_module

    table = ast.parse(Path(table_module.__file__).read_text())
    rows = [n for n in ast.walk(table) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "Command"]
    assert len(rows) == len(commands())
    for row in rows:  # each option is named (a string), never given a value
        for arg in [*row.args[4:5], *(k.value for k in row.keywords if k.arg in ("options", "groups"))]:
            values = arg.values if isinstance(arg, ast.Dict) else [arg]
            for v in values:
                assert isinstance(v, ast.Tuple | ast.Call | ast.Name), ast.unparse(v)
                for elt in getattr(v, "elts", []):  # a name, or a parameter table (Table, or a name bound to one)
                    assert isinstance(elt, ast.Name | ast.Call | ast.Starred) or (
                        isinstance(elt, ast.Constant) and isinstance(elt.value, str)
                    ), ast.unparse(elt)


def test_the_command_line_module_stays_small():
    """cli.py parses, calls, prints and maps errors (the table of commands is commands.py): under 350 lines."""
    import wavecat.orchestrator.cli as cli

    assert len(Path(cli.__file__).read_text().splitlines()) < 350


@pytest.mark.parametrize("argv", [["--version"], ["--help"]])
def test_version_and_help_import_no_study_and_no_scipy(argv):
    """`wavecat --version` and `wavecat --help` build no command's options: no study, no scipy, no option table is
    imported (they answer at once; `wavecat seastate --help` imports that command's entry point alone)."""
    code = (
        "import sys\nfrom wavecat.orchestrator.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n"
        "    pass\nprint(sorted(m for m in sys.modules if m.startswith(('scipy', 'wavecat.orchestrator.studies.'))))"
    )
    r = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip().splitlines()[-1] == "[]", r.stdout + r.stderr


def test_a_reader_that_stops_reading_gets_no_error_line():
    """`wavecat systems | head -1`: when the reader closes the pipe, the command says nothing on stderr (no 'Broken
    pipe' line, no traceback) and exits 1, as a pipe's tools do."""
    exe = Path(sys.executable).with_name("wavecat")
    proc = subprocess.Popen([str(exe), "systems"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # before the command writes: its first write meets a closed pipe
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 1 and err == "", err
