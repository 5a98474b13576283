"""The ``wavecat`` command line: a thin front over the studies' entry points a Python user calls.

Examples
--------
::

    wavecat analyze                              # paper-as-printed preset, table on stdout
    wavecat analyze --preset paper-reported --json
    wavecat analyze --R 0.001 --kp 20000         # any Table 1 / eq (3) / eq (14) value
    wavecat kp-sweep --out results               # Figure 3 as PNG + CSV
    wavecat simulate orchestrator/systems/semi_active.ssd --stop-time 60 --set controller.R=0.001
    wavecat compare --preset paper-reported --out results     # Figures 16-17: passive vs LQR co-simulated
    wavecat optimize --workers 2                 # the paper's GA (Table 2) over FMU co-simulations
    wavecat optimize --fitness analytic --space log10 --json
    wavecat optimize --resume results/optimize   # continue a killed or interrupted run
    wavecat export semi_active -o results/semi_active.ssp          # one self-contained .ssp
    wavecat pack semi_active -o build/fmus/SemiActiveCatamaran.fmu  # the closed loop as one FMU
    wavecat regress check CASES --workers 2 --junit junit.xml --report report   # your FMUs against references
    wavecat regress update CASES --dry-run        # what would change in the references
    fmpy simulate "$(wavecat fmus)/VesselPlant.fmu"                 # this installation's FMUs, in another tool

Exit codes: 0 success, 1 failed run (``regress check``: a failing case) or an installation that lacks
what the command needs (one line that names the fix), 2 invalid command line, parameter value or
regression case (one line on stderr), 130 interrupted (Ctrl-C; an optimisation keeps its checkpoint).

Every command is one `Command`: its entry point in `wavecat.orchestrator.studies` and the options it
takes, whose flags, types, units, help and valid values are the rows of
`wavecat.orchestrator.studies.options`. The entry points check their values against the same rows;
this module parses, calls, prints, and turns the errors into exit codes in `main` alone.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["COMMANDS", "Command", "build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")


@dataclass(frozen=True)
class Command:
    """One command: where it runs (`entry`, a study's entry point) and the options it takes.

    `options` are row names of `studies.options` (with the command's default where it has one);
    `groups` are titled argument groups of further options; `helps` replaces a row's help for this
    command; `required` options must be given; `extra(args)` adds keywords that are not options
    one by one (``optimize``'s progress, from ``--no-progress`` and ``-q``); `drop` names the parsed
    options the entry point does not take (``--json`` and ``--force`` are the command line's own).
    """

    name: str
    entry: str  #: "module:function" in wavecat.orchestrator.studies
    help: str
    description: str
    options: dict[str, Any]
    groups: dict[str, dict[str, Any]] = field(default_factory=dict)
    helps: dict[str, str] = field(default_factory=dict)
    required: tuple[str, ...] = ()
    extra: Callable[[argparse.Namespace], dict[str, Any]] | None = None
    drop: tuple[str, ...] = ("json", "force")  #: options of the command line only (printing, the manifest)

    def names(self) -> list[str]:
        return [n for n in (*self.options, *(n for g in self.groups.values() for n in g)) if n not in self.drop]

    def run(self, kwargs: dict[str, Any]):
        import importlib

        module, _, function = self.entry.partition(":")
        return getattr(importlib.import_module(f"wavecat.orchestrator.studies.{module}"), function)(**kwargs)


def _unset(rows: dict, skip: Sequence[str] = ()) -> dict[str, None]:
    """Options of a parameter table (`options.MODEL`, `options.SPRING`), each unset (the preset's value)."""
    return {n: None for n in rows if n not in skip}


def _optimize_extra(args: argparse.Namespace) -> dict[str, Any]:
    figures = "none" if args.no_figures else args.figures
    return {"figures": figures, "progress": not (args.no_progress or args.quiet)}


def _echo(args: argparse.Namespace) -> dict[str, Any]:
    """``regress``: a line per case as it ends, on stdout (on stderr with --json: stdout holds the JSON)."""
    from .studies.regress import to_stderr

    return {"echo": to_stderr} if args.json else {}


def _commands() -> list[Command]:
    from wavecat.analysis import E_BOUNDS
    from wavecat.ga import GaOptions
    from wavecat.params import G

    from .studies.cosim_fitness import CosimSettings
    from .studies.options import MODEL, SPRING

    ga, cs, out = GaOptions(), CosimSettings(), Path("results")
    cosim_run = {"set": [], "schedule": "zero-delay", "out": out, "json": False}
    return [
        Command("analyze", "analyze:run_analyze", "exact stationary RMS, passive vs LQR (section 5)",
                "Exact (Lyapunov) stationary RMS of the passive and the LQR-controlled suspension, the reductions "
                "and the GA fitness (19).", {"preset": "paper-as-printed", **_unset(MODEL), "json": False}),
        Command("kp-sweep", "analyze:run_kp_sweep", "Figure 3: passive RMS vs pontoon stiffness (PNG + CSV)",
                "Passive (U = 0) RMS of zs'', zs-zu, zu-w and of the dynamic pontoon force kp (zu-w) against the "
                "pontoon stiffness kp.", {"preset": "paper-as-printed", **_unset(MODEL, ("kp",)), "kp_min": 2000.0,
                                          "kp_max": 64000.0, "points": 63, "out": out, "json": False, "force": False}),
        Command("simulate", "systems:run_simulate", "co-simulate an SSP system of FMUs (multi-rate)",
                "Co-simulate an SSP 1.0 system (.ssd or .ssp) with the multi-rate master; writes the recorded outputs "
                "as CSV (fmpy's format).", {"system": None, "stop_time": None, "output_interval": None, **cosim_run,
                                            "force": False},
                helps={"stop_time": "stop time (default: the system's)", "output_interval": "recording interval "
                       "(default: the base step)"}),
        Command("export", "systems:run_export", "write a system as one self-contained .ssp (SSP 1.0 archive with its "
                "FMUs)", "Write an SSP system as a self-contained .ssp: SystemStructure.ssd with every component's "
                "source in resources/ and its type, the parameter bindings inline, the OSP step-size annotations and "
                "the default experiment, and the FMUs. SYSTEM is a file (.ssd, .ssp, a folder) or a shipped system's "
                "name (any of orchestrator/systems/, e.g. semi_active or whole_semi_active_comfort; an unknown "
                "name lists them; needs make fmus). --for omsimulator writes no String parameter (OMSimulator 3.0 "
                "passes none) and says which it leaves out.",
                {"system": None, "output": None, "flavour": "standard"},
                helps={"output": "the .ssp to write (default results/<name>.ssp)"}),
        Command("pack", "systems:run_pack", "build one FMI 2.0 Co-Simulation FMU from a whole system (the closed loop "
                "as one FMU)", "Build one FMU from an SSP system: inside, the multi-rate master runs the member FMUs "
                "with their own step sizes (the String parameter schedule, zero-delay by default); outside, every "
                "member parameter and output as component.variable, the undriven member inputs as inputs, and the "
                "system's default experiment. SYSTEM is a file (.ssd, .ssp, a folder) or a shipped system's name. "
                "From an installed wheel it needs nothing more (the native layer comes precompiled); from a checkout "
                "or an sdist without its build, gcc and the Python headers (as make fmus).",
                {"system": None, "output": None, "name": None, "schedule": "zero-delay"}, required=("output",),
                helps={"output": "the .fmu to write", "schedule": "start value of the schedule parameter"}),
        Command("compare", "compare:run_compare", "passive vs semi-active co-simulation on the same wave (Figures "
                "16-17)", "Co-simulate passive.ssd and semi_active.ssd with a preset's parameters and the same wave "
                "seed; print the RMS table and reductions beside the exact predictions; write JSON, CSV and Figures "
                "16-17 (PNG).", {"preset": "paper-as-printed", "vessel": "quarter", "feedback": "state",
                                 "force_at": "pontoon", "strut_actuator": "active", "systems": None, "stop_time": 300.0,
                                 "transient": 5.0, "seed": None, **cosim_run, "force": False},
                helps={"seed": "wave seed (default: the systems')", "systems": "folder with passive.ssd, "
                       "semi_active.ssd (half and whole: <vessel>_passive.ssd, <vessel>_semi_active.ssd; default: "
                       "the shipped ones)"}),
        Command("fmus", "systems:run_fmus", "print the folder of this installation's FMUs (built on first use)",
                'Print the folder that holds the FMUs the commands use, for other tools (fmpy simulate '
                '"$(wavecat fmus)/VesselPlant.fmu"): $WAVECAT_FMU_DIR if set; in a source checkout its build/fmus '
                "(make fmus); from an installed package a per-user cache, built on first use (WAVECAT_CACHE moves "
                "it).", {"packed": False}),
        Command("optimize", "optimize_report:run_optimize_study", "tune the LQR weights e1, e2, e3 with the GA of "
                "section 4.3 (Figures 15-17)", "Genetic algorithm (MATLAB ga semantics, Table 2 defaults) or "
                "differential evolution over the LQR weights; each fitness evaluation is a co-simulation of the FMUs "
                "(or the exact analytic model). Writes convergence (Figure 15), the RMS table, Figures 16-17, logs and "
                "a checkpoint per generation to --out.", {},
                groups={
                    "method": {"method": "ga", "fitness": "cosim", "preset": "paper-as-printed", "space": "linear",
                               "bounds": E_BOUNDS, "ga_seed": 0, "objective": "eq19", "constraints": "eq21",
                               "sea_state": None,
                               "speed_kn": 30.0, "heading": 180.0, "vessel": "quarter",
                               "feedback": "state", "force_at": "pontoon", "strut_actuator": "active"},
                    "GA options (Table 2)": {k: getattr(ga, k) for k in ("population_size", "elite_count",
                                             "crossover_fraction", "crossover_ratio", "max_generations",
                                             "max_stall_generations", "function_tolerance")},
                    "co-simulation fitness": {"systems": None, "stop_time": cs.stop_time, "transient": cs.transient,
                                              "base_step": cs.base_step, "controller_step": cs.controller_step,
                                              "wave_seed": cs.wave_seed, "schedule": cs.schedule,
                                              "timeout": cs.timeout, "set": []},
                    "execution and output": {"workers": 1, "scheduler": None, "out": Path("results/optimize"),
                                             "force": False, "resume": None, "stop_after": None,
                                             "report_stop_time": 300.0, "figures": "auto", "no_figures": False,
                                             "no_progress": False, "json": False},
                },
                helps={"stop_time": "per candidate", "timeout": "per candidate", "force": "discard a run already in "
                       "--out", "speed_kn": "with --sea-state: full-scale speed", "heading": "with --sea-state: "
                       "heading, degrees or name", "schedule": "zero-delay or jacobi", "set": "start value for the "
                       "co-simulated systems (repeatable), e.g. pontoon.mode=gas pontoon.actuator=pneumatic "
                       "pontoon.valve_conductance=3e-7"},
                extra=_optimize_extra, drop=("no_figures", "no_progress", "json")),
        Command("pontoon curves", "curves:run_pontoon_curves", "Figure 8 (F, k vs x) and Figure 12 (k vs p0) as PNG + "
                "CSV", "Force and stiffness vs compression (Figure 8) and stiffness vs initial pressure (Figure 12). "
                "--json prints F and k at 5, 10, 20, 40 and 60 mm.",
                {**_unset(SPRING), "geometry": None, "load": None, "out": out, "json": False, "force": False}),
        Command("pontoon compare", "curves:run_pontoon_compare", "model vs a measured compression test (Figure 11)",
                "Maximum absolute and relative error of the model force against a compression test: a CSV with "
                "columns compression [mm] and force [N].", {"measured": None, **_unset(SPRING), "geometry": None,
                                                             "out": out, "json": False, "force": False},
                required=("measured",)),
        Command("pontoon lag-study", "lag:run_lag_study", "RMS reductions vs the pneumatic valve's flow capacity "
                "(Figure 13)", "Co-simulate passive and LQR with the ideal actuator and the pneumatic actuator at "
                "several valve conductances, on one wave; table, CSV, JSON and a plot.",
                {"preset": "paper-as-printed", "mode": "gas", "conductances": None, "weights": None, "deadband": 0.0,
                 "stop_time": 120.0, "seed": 1, "vessel": "quarter", "systems": None, "out": out, "json": False,
                 "force": False}),
        Command("seastate", "seastate:run_seastate", "passive vs LQR in an irregular sea: plain RMS, ISO 2631-1 "
                "comfort, motion sickness, time in the air", "Co-simulate the comfort systems (wave, pontoon, vessel, "
                "controller, ComfortMeter FMUs) in a sea state met at a speed and heading (full scale, Froude-scaled "
                "to the model): passive, the paper's LQR and the GA optimum, on one wave record; table, CSV, JSON and "
                "plots. --preset wamv-12m: a 12 m WAM-V-class craft at full scale (docs/seas.md).",
                {"preset": "paper-as-printed", "state": [4], "speed_kn": 30.0, "headings": [180.0], "scale": None,
                 "stop_time": 200.0, "transient": 10.0, "seed": 1, "systems": None, "out": out, "water": "linear",
                 "operability": False, "criterion": 0.2 * G, "vessel": "quarter", "workers": 1, "stops": "craft",
                 "feedback": "state", "force_at": "pontoon", "strut_actuator": "active", "force_limit": None,
                 "json": False, "readme": None, "force": False},
                helps={"stop_time": "time co-simulated (model scale; full scale for a craft)",
                       "transient": "start left out (model scale; full scale for a craft)",
                       "systems": "folder with passive_comfort.ssd, semi_active_comfort.ssd (half and whole: "
                       "<vessel>_passive_comfort.ssd, <vessel>_semi_active_comfort.ssd)"}),
        Command("actuators", "actuators:run_actuators", "where the controller's force acts and what its actuator can "
                "do: passive, pontoon and strut, LQR and LQG, active and a damper, in sea states",
                "Co-simulate the passive suspension and six controllers (the force in the pontoon's air or in the "
                "strut; fed back from the state or from the craft's sensors; an active actuator or a controllable "
                "damper in the strut) within one force budget, in each sea state on one wave record; table, CSV, "
                "JSON and a plot (docs/control.md).",
                {"preset": "wamv-12m", "state": [4], "speed_kn": 30.0, "heading": 180.0, "water": "floating",
                 "force_limit": 1.0 / 3.0, "stop_time": 200.0, "transient": 10.0, "seed": 1, "systems": None,
                 "untuned": False, "operability": False, "workers": 1, "vessel": "quarter", "out": out,
                 "readme": None, "json": False, "force": False},
                helps={"readme": "write the table between the actuator markers of this file",
                       "force_limit": "the actuator clips the controller's force at this share of the weight on the "
                       "pontoon"}),
        Command("regress check", "regress:run_check", "compare every case of a folder with its reference: exact, "
                "funnel or statistic rules; JUnit XML and a report with plots", "Run each case of CASES (a folder "
                "of <Name>/ in the FMI Cross-Check layout with a <Name>_case.toml: docs/regression.md) in its own "
                "process, compare each variable with <Name>_ref.csv by its rule, and print a line per case. Exit 0 "
                "when all pass, 1 when any fails (or does not run, or outlives its timeout), 2 for a malformed case "
                "(one line naming the file and the line).", {"cases": None, "only": None, "fmus": None, "workers": 1,
                                                             "junit": None, "report": None, "json": False},
                helps={"workers": "cases run at once, each in its own process"}, extra=_echo),
        Command("regress update", "regress:run_update", "recompute the cases and rewrite their references (after "
                "saying what changes)", "Run each case of CASES and rewrite its <Name>_ref.csv; first print, per "
                "case, whether its reference is new, unchanged (byte for byte) or changed (how many variables, the "
                "worst change and where). --dry-run writes nothing; a case that does not run keeps its reference.",
                {"cases": None, "only": None, "fmus": None, "workers": 1, "dry_run": False, "json": False},
                helps={"workers": "cases run at once, each in its own process"}, extra=_echo),
    ]  # fmt: skip


_GROUPS = {
    "pontoon": ("the gas-spring pontoon of section 3: curves (Figures 8, 12), compression-test comparison (Figure 11)",
                "Force and stiffness of the inflatable pontoon as a gas spring, eqs (5)-(13)."),
    "regress": ("co-simulation regression of any FMU or system against references, for CI (docs/regression.md)",
                "Regression cases in the FMI Cross-Check layout with a small TOML file each: check them against "
                "their references (exact, funnel or statistic rules; JUnit XML; a report with plots), or update "
                "the references."),
}  # fmt: skip
COMMANDS: dict[str, Command] = {}
"""The commands by name ("pontoon lag-study" for a subcommand of a group); filled by `build_parser`."""


def _version() -> str:
    import fmpy
    import numpy as np

    import wavecat

    return f"{wavecat.__version__} (Python {sys.version.split()[0]}, fmpy {fmpy.__version__}, numpy {np.__version__})"


def _globals(p: argparse.ArgumentParser, hidden: bool) -> None:
    """-v, -q, --progress: on the main parser, and hidden after each subcommand (wavecat analyze -v)."""

    for flags, action, default, text in (
        (("-v", "--verbose"), "count", 0, "log FMU and master messages (-v: info, -vv: FMU debug logging); also "
         "after the subcommand"),
        (("-q", "--quiet"), "store_true", False, "no progress bars (off anyway when stderr is not a terminal)"),
        (("--progress",), "store_true", False, "progress bars even when stderr is not a terminal (a log file)"),
    ):  # fmt: skip
        p.add_argument(*flags, action=action, default=argparse.SUPPRESS if hidden else default,
                       help=argparse.SUPPRESS if hidden else text)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command, built from `COMMANDS` and the option rows."""
    from .studies import options

    parser = _Parser(prog="wavecat", description="Wave-adaptive catamaran with inflatable gas-spring pontoons: "
                     "analysis, FMU co-simulation and GA-tuned LQR.",
                     epilog=__doc__.split("Examples\n--------\n::\n", 1)[1].split("Exit codes")[0],
                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    _globals(parser, hidden=False)
    parser.add_argument("--version", action="version", version=f"wavecat {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    groups: dict[str, argparse._SubParsersAction] = {}
    for cmd in _commands():
        COMMANDS[cmd.name] = cmd
        group, _, leaf = cmd.name.rpartition(" ")
        if group:
            if group not in groups:
                gp = sub.add_parser(group, help=_GROUPS[group][0], description=_GROUPS[group][1])
                groups[group] = gp.add_subparsers(dest=f"{group}_command", required=True, parser_class=_Parser)
                _globals(gp, hidden=True)
            p = groups[group].add_parser(leaf, help=cmd.help, description=cmd.description)
        else:
            p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.description)
        options.add(p, helps=cmd.helps, required=cmd.required, **cmd.options)
        for title, opts in cmd.groups.items():
            options.add(p.add_argument_group(title), helps=cmd.helps, required=cmd.required, **opts)
        _globals(p, hidden=True)
        p.set_defaults(spec=cmd)
    return parser


def _plain(markdown: str) -> str:
    """A table for a terminal of any encoding (ASCII minus, units)."""
    return markdown.replace("−", "-").replace("²", "2").replace("°", " deg")


def main(argv: Sequence[str] | None = None) -> int:
    from wavecat.exceptions import InvalidValue

    from .cosim import BuildUnavailable, FmusUnavailable, RunFailed, SystemDescriptionError
    from .manifest import NAMING, OutputConflict, claim, record, settings_of
    from .progress import run_progress
    from .studies import options
    from .studies.executors import Interrupted
    from .studies.regress.files import MalformedCase
    from .studies.result import to_json

    parser = build_parser()
    args = parser.parse_args(argv)
    cmd: Command = args.spec
    level = {0: logging.CRITICAL, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    if not args.verbose:  # numerical warnings of extreme values: the error line says what went wrong
        warnings.simplefilter("ignore")
    logging.basicConfig(level=level, format="%(name)s %(levelname)s: %(message)s", force=True)
    kwargs = {n: getattr(args, n) for n in cmd.names()} | (cmd.extra(args) if cmd.extra else {})
    said = f"wavecat {cmd.name}: error:"
    try:
        out = kwargs.get("out")
        if isinstance(out, Path) and kwargs.get("resume") is None:
            options.check_folder(out)
        options.check(**{k: v for k, v in kwargs.items() if k in options.OPTIONS})  # the table's rules first
        kept = cmd.name in NAMING
        if kept:
            claim(out, cmd.name, settings_of(args), force=args.force)
        started = time.perf_counter()
        with run_progress(False if args.quiet else (True if args.progress else None)):
            result = cmd.run(kwargs)
        shown = to_json(result.as_dict()) if getattr(args, "json", False) else _plain(result.markdown())
        if shown:
            print(shown)
        if not getattr(args, "json", False) and result.files and "wrote " not in result.markdown():
            print("wrote " + ", ".join(str(p) for p in result.files.values()))
        if result.error:
            print(f"{said} {result.error}", file=sys.stderr)
            return 1
        if kept and out.is_dir():
            record(out, cmd.name, settings_of(args), sys.argv[1:] if argv is None else list(argv),
                   time.perf_counter() - started)  # fmt: skip
        return 0
    except InvalidValue as exc:
        print(f"{said} {options.describe(exc)}", file=sys.stderr)
        return 2
    except (SystemDescriptionError, OutputConflict, MalformedCase) as exc:
        print(f"{said} {exc}", file=sys.stderr)
        return 2
    except (RunFailed, FmusUnavailable, BuildUnavailable) as exc:  # a run the command needs failed, or the
        print(f"{said} {exc}", file=sys.stderr)  # installation lacks what it needs: exit 1, one line
        return 1
    except Interrupted as exc:
        print(f"wavecat {cmd.name}: {exc or 'interrupted'}", file=sys.stderr)
        return 130
    except (ValueError, ArithmeticError) as exc:
        # values that pass each option's own check but not the model together: the numbers are the cause
        print(f"{said} the model cannot be solved for these values: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{said} {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"wavecat {cmd.name}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback: one line, and -v shows the rest
        logging.getLogger("wavecat").debug("unexpected error", exc_info=True)
        print(f"{said} {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
