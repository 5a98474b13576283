"""The ``wavecat`` command line: a thin front over the library functions a Python user calls.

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
    fmpy simulate "$(wavecat fmus)/VesselPlant.fmu"                 # this installation's FMUs, in another tool

Exit codes: 0 success, 1 failed run or an installation that lacks what the command needs (one line
that names the fix), 2 invalid command line or parameter value (one line on stderr), 130
interrupted (Ctrl-C; an optimisation keeps its checkpoint).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wavecat.analysis import Analysis, analyze, kp_sweep
from wavecat.indicators import EQ19, INDICATORS
from wavecat.params import InvalidValue, ParameterError, Scenario, field_info
from wavecat.presets import PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT, get_preset

__all__ = ["main", "build_parser"]

_INDICATORS = tuple((k, INDICATORS[k].plain_label, INDICATORS[k].unit) for k in EQ19)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")


class _UsageError(Exception):
    """A bad value found after parsing; reported in one line with exit code 2."""


def _finite(text: str) -> float:
    """argparse type: a finite number (the option's name is added by argparse)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


MAX_SWEEP_POINTS = 100_000
"""kp-sweep --points: the most kp values (each is one LQR design and one Lyapunov solution)."""


def _check_out(path: Path, option: str = "--out", create: bool = False) -> None:
    """The output folder exists or can be made, and is writable; else a usage error naming it. It is
    made only with `create` (a command that is refused later leaves no folder behind)."""
    if path.exists() and not path.is_dir():
        raise _UsageError(f"{option} {path}: exists and is not a folder")
    if create:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise _UsageError(f"{option} {path}: cannot create it: {exc.strerror or exc}") from None
    existing = path
    while not existing.exists():  # the folder that would hold it
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise _UsageError(f"{option} {path}: cannot create it: {existing} is not a folder")
    if existing == path:
        if not os.access(path, os.W_OK | os.X_OK):
            raise _UsageError(f"{option} {path}: not writable")
        return
    try:  # can a folder be made there? (tried and removed: nothing is left behind)
        import tempfile

        os.rmdir(tempfile.mkdtemp(prefix=".wavecat-probe-", dir=existing))
    except OSError as exc:
        raise _UsageError(f"{option} {path}: cannot create it: {exc.strerror or exc}") from None


def _version() -> str:
    import fmpy

    import wavecat

    return f"{wavecat.__version__} (Python {sys.version.split()[0]}, fmpy {fmpy.__version__}, numpy {np.__version__})"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="wavecat",
        description="Wave-adaptive catamaran with inflatable gas-spring pontoons: analysis, "
        "FMU co-simulation and GA-tuned LQR.",
        epilog=__doc__.split("Examples\n--------\n::\n", 1)[1].split("Exit codes")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="log FMU and master messages (-v: info, -vv: FMU debug logging); also after the "
                        "subcommand")  # fmt: skip
    parser.add_argument("--version", action="version", version=f"wavecat {_version()}")
    parser.add_argument("-q", "--quiet", action="store_true", default=False,
                        help="no progress bars (they are off anyway when stderr is not a terminal)")  # fmt: skip
    parser.add_argument("--progress", action="store_true", default=False,
                        help="progress bars even when stderr is not a terminal (a log file)")  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser(
        "analyze",
        help="exact stationary RMS, passive vs LQR (section 5)",
        description="Exact (Lyapunov) stationary RMS of the passive and the LQR-controlled suspension, "
        "the reductions and the GA fitness (19).",
    )
    _add_scenario_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.set_defaults(func=_cmd_analyze)

    p = sub.add_parser(
        "kp-sweep",
        help="Figure 3: passive RMS vs pontoon stiffness (PNG + CSV)",
        description="Passive (U = 0) RMS of zs'', zs-zu, zu-w and of the dynamic pontoon force "
        "kp (zu-w) against the pontoon stiffness kp.",
    )
    _add_scenario_options(p, skip=("kp",))
    p.add_argument("--kp-min", type=_finite, default=2000.0, help="smallest kp [N/m] (default 2000)")
    p.add_argument("--kp-max", type=_finite, default=64000.0, help="largest kp [N/m] (default 64000)")
    p.add_argument("--points", type=int, default=63, help="number of kp values (default 63)")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    p.add_argument("--json", action="store_true", help="print the sweep as one JSON object")
    p.set_defaults(func=_cmd_kp_sweep)

    p = sub.add_parser(
        "simulate",
        help="co-simulate an SSP system of FMUs (multi-rate)",
        description="Co-simulate an SSP 1.0 system (.ssd or .ssp) with the multi-rate master; writes the "
        "recorded outputs as CSV (fmpy's format).",
    )
    p.add_argument("system", help="SSP system file (.ssd, or a zipped .ssp), or the name of a shipped system")
    p.add_argument("--stop-time", type=_finite, default=None, help="stop time [s] (default: the system's)")
    p.add_argument("--output-interval", type=_finite, default=None, help="recording interval [s] (default: base step)")
    _add_cosim_options(p)
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser(
        "export",
        help="write a system as one self-contained .ssp (SSP 1.0 archive with its FMUs)",
        description="Write an SSP system as a self-contained .ssp: SystemStructure.ssd with every component's "
        "source in resources/ and its type, the parameter bindings inline, the OSP step-size annotations and the "
        "default experiment, and the FMUs. SYSTEM is a file (.ssd, .ssp, a folder) or a shipped system's name "
        "(passive, semi_active, semi_active_single_rate; needs make fmus).",
    )
    p.add_argument("system", help="SSP system file, or the name of a shipped system")
    p.add_argument("-o", "--output", type=Path, default=None, help="the .ssp to write (default results/<name>.ssp)")
    p.add_argument("--for", dest="flavour", choices=("standard", "omsimulator"), default="standard",
                   help="standard (default: SSP 1.0 with each component's OSP step hint, for libcosim, Ecos "
                   "and wavecat) or omsimulator (OMSimulator's system annotation, no component hints: "
                   "single-rate)")  # fmt: skip
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser(
        "pack",
        help="build one FMI 2.0 Co-Simulation FMU from a whole system (the closed loop as one FMU)",
        description="Build one FMU from an SSP system: inside, the multi-rate master runs the member FMUs with "
        "their own step sizes (the String parameter schedule, zero-delay by default); outside, every member "
        "parameter and output as component.variable, the undriven member inputs as inputs, and the system's "
        "default experiment. SYSTEM is a file (.ssd, .ssp, a folder) or a shipped system's name. From an installed "
        "wheel it needs nothing more (the native layer comes precompiled); from a checkout or an sdist without "
        "its build, gcc and the Python headers (as make fmus).",
    )
    p.add_argument("system", help="SSP system file, or the name of a shipped system")
    p.add_argument("-o", "--output", type=Path, required=True, help="the .fmu to write")
    p.add_argument("--name", default=None, help="modelIdentifier (default: the stem of --output)")
    p.add_argument("--schedule", default="zero-delay", help="start value of the schedule parameter")
    p.set_defaults(func=_cmd_pack)

    p = sub.add_parser(
        "compare",
        help="passive vs semi-active co-simulation on the same wave (Figures 16-17)",
        description="Co-simulate passive.ssd and semi_active.ssd with a preset's parameters and the same "
        "wave seed; print the RMS table and reductions beside the exact predictions; write JSON, CSV "
        "and Figures 16-17 (PNG).",
    )
    p.add_argument("--preset", default="paper-as-printed", help=f"scenario: {', '.join(PRESETS)}")
    p.add_argument("--systems", type=Path, default=None, help="folder with passive.ssd, semi_active.ssd")
    p.add_argument("--stop-time", type=_finite, default=300.0, help="co-simulated time [s] (default 300)")
    p.add_argument("--transient", type=_finite, default=5.0, help="initial time left out of the RMS [s] (default 5)")
    p.add_argument("--seed", type=int, default=None, help="wave seed (default: the systems')")
    _add_cosim_options(p)
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser(
        "fmus",
        help="print the folder of this installation's FMUs (built on first use)",
        description="Print the folder that holds the FMUs the commands use, for other tools (fmpy simulate "
        '"$(wavecat fmus)/VesselPlant.fmu"): $WAVECAT_FMU_DIR if set; in a source checkout its build/fmus '
        "(make fmus); from an installed package a per-user cache, built on first use (WAVECAT_CACHE moves it).",
    )
    p.add_argument("--packed", action="store_true", help="also the packed systems (SemiActiveCatamaran, ...)")
    p.set_defaults(func=_cmd_fmus)

    _add_optimize_parser(sub)
    _add_pontoon_parser(sub)
    _add_seastate_parser(sub)
    _verbose_after_subcommand(sub)
    _force_where_results_are_kept(sub)
    return parser


def _command_name(args: argparse.Namespace) -> str:
    """The command as the manifest names it: "compare", "pontoon lag-study"."""
    return args.command + (f" {args.pontoon_command}" if args.command == "pontoon" else "")


def _claim(args: argparse.Namespace) -> None:
    """Refuse (usage error) to write into an --out folder that holds this command's results under the same
    names made with other settings (`wavecat.orchestrator.manifest.claim`). Called by each command after
    its own checks, so that a bad value is reported as such, and before its work."""
    from .manifest import OutputConflict, claim, settings_of

    command = _command_name(args)
    try:
        claim(args.out, command, settings_of(args), force=args.force)
    except OutputConflict as exc:
        raise _UsageError(str(exc)) from None


def _force_where_results_are_kept(sub) -> None:
    """--force for the commands whose --out folder keeps a manifest (`wavecat.orchestrator.manifest`)."""
    from .manifest import NAMING

    for command in NAMING:
        name, _, inner = command.partition(" ")
        p = sub.choices[name]
        if inner:
            (action,) = p._subparsers._group_actions
            p = action.choices[inner]
        p.add_argument("--force", action="store_true",
                       help="write into --out even if it holds this command's results under the same names made "
                       "with other settings (its manifest.json says which)")  # fmt: skip


def _verbose_after_subcommand(sub) -> None:
    """-v/--verbose, -q/--quiet and --progress after the subcommand too (wavecat analyze -v)."""
    for p in set(sub.choices.values()):
        p.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        p.add_argument("--progress", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        for action in p._subparsers._group_actions if p._subparsers else ():
            _verbose_after_subcommand(action)


def _cmd_fmus(args: argparse.Namespace) -> int:
    from .cosim.fmu_home import fmu_dir

    print(fmu_dir(packed=args.packed))
    return 0


def _heading(text: str) -> float:
    """--heading: degrees in [0, 180] or a name (head, bow, beam, quartering, following)."""
    from wavecat.spectra import HEADINGS

    if text in HEADINGS:
        return HEADINGS[text]
    value = _finite(text)
    if not 0.0 <= value <= 180.0:
        raise argparse.ArgumentTypeError(f"{text}: must be in [0, 180] deg or one of {', '.join(HEADINGS)}")
    return value


def _sea_state(text: str) -> int:
    """--state / --sea-state: a code (4, ss4) or a name (moderate), as its code."""
    from wavecat.spectra import sea_state

    try:
        return sea_state(text).code
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text}: must be {getattr(exc, 'rule', exc)}") from None


def _add_seastate_parser(sub) -> None:
    from wavecat.spectra import DEFAULT_SCALE, SEA_STATES

    p = sub.add_parser(
        "seastate",
        help="passive vs LQR in an irregular sea: plain RMS, ISO 2631-1 comfort, motion sickness, time in the air",
        description="Co-simulate the comfort systems (wave, pontoon, vessel, controller, ComfortMeter FMUs) in a "
        "sea state met at a speed and heading (full scale, Froude-scaled to the model): passive, the paper's LQR "
        "and the GA optimum, on one wave record; table, CSV, JSON and plots.",
    )
    codes = ", ".join(f"{c} {s.name} (Hs {s.Hs:g} m, Tp {s.Tp:g} s)" for c, s in SEA_STATES.items())
    p.add_argument("--state", type=_sea_state, nargs="+", default=[4],
                   help=f"sea state code(s) or name(s): {codes} (default 4)")  # fmt: skip
    p.add_argument("--speed-kn", type=_finite, default=30.0, help="full-scale speed [kn] (default 30)")
    p.add_argument("--heading", type=_heading, default=180.0,
                   help="degrees (180 head, 135 bow, 90 beam, 45 quartering, 0 following seas) or the name "
                        "(default head)")  # fmt: skip
    p.add_argument("--scale", type=_finite, default=DEFAULT_SCALE, help=f"Froude scale (default {DEFAULT_SCALE:g})")
    p.add_argument("--stop-time", type=_finite, default=200.0, help="model-scale time co-simulated [s] (default 200)")
    p.add_argument("--transient", type=_finite, default=10.0, help="model-scale start left out [s] (default 10)")
    p.add_argument("--seed", type=int, default=1, help="wave seed (default 1)")
    p.add_argument(
        "--systems", type=Path, default=None, help="folder with passive_comfort.ssd, semi_active_comfort.ssd"
    )
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--readme", type=Path, default=None, metavar="FILE.md",
                   help="write the table of all the states between the seastate markers of this file")  # fmt: skip
    p.set_defaults(func=_cmd_seastate)


def _cmd_seastate(args: argparse.Namespace) -> int:

    from .cosim.master import RunFailed
    from .studies.seastate import (
        SYSTEMS,
        replace_block,
        sea_states_markdown,
        seastate_markdown,
        seastate_study,
        write_seastate,  # fmt: skip
    )

    if not 0 <= args.speed_kn <= 100:
        raise _UsageError(f"--speed-kn {args.speed_kn:g}: must be in [0, 100] kn")
    if not 1e-3 <= args.scale <= 1e3:
        raise _UsageError(f"--scale {args.scale:g}: must be in [0.001, 1000]")
    if not (0 <= args.transient < args.stop_time <= 1e5):
        raise _UsageError(f"--transient {args.transient:g} / --stop-time {args.stop_time:g}: need 0 <= transient < "
                          "stop <= 1e5 s")  # fmt: skip
    if not 0 <= args.seed < 2**31:
        raise _UsageError(f"--seed {args.seed}: must be an integer in [0, 2147483647]")
    readme = None
    if args.readme is not None:
        try:
            readme = args.readme.read_text()
            replace_block(readme, "")
        except (OSError, ValueError) as exc:
            raise _UsageError(f"--readme {args.readme}: {exc}") from None
    loops = _loop_pair(args.systems, names=SYSTEMS)
    _claim(args)
    studies, files = [], {}
    for code in args.state:
        try:
            study = seastate_study(code, speed_kn=args.speed_kn, heading=args.heading, scale=args.scale, loops=loops,
                                   stop_time=args.stop_time, transient=args.transient, seed=args.seed)  # fmt: skip
        except RunFailed as exc:  # a co-simulation the command needs whole failed: exit 1, one line
            print(f"wavecat seastate: error: {exc}", file=sys.stderr)
            return 1
        studies.append(study)
        files[code] = write_seastate(study, args.out)
        if not args.json:
            print(_plain(seastate_markdown(study)))
            print("wrote " + ", ".join(str(p) for p in files[code].values()))
            print()
    table = sea_states_markdown(studies)
    (args.out / "seastates.md").write_text(table + "\n")
    if readme is not None:
        args.readme.write_text(replace_block(readme, table))
    if args.json:
        out = [{**st.as_dict(), "files": {k: str(v) for k, v in files[st.code].items()}} for st in studies]
        print(json.dumps(out[0] if len(out) == 1 else out, default=lambda v: None if v != v else v))
    elif len(studies) > 1 or readme is not None:
        print(_plain(table))
        print(f"wrote {args.out / 'seastates.md'}" + (f" and the table in {args.readme}" if readme is not None else ""))
    return 0


def _plain(markdown: str) -> str:
    """A table for a terminal of any encoding (ASCII minus, units)."""
    return markdown.replace("−", "-").replace("²", "2").replace("°", " deg")


def _add_pontoon_parser(sub) -> None:
    import dataclasses

    from wavecat.gasspring import GEOMETRIES, GasSpringParams

    p = sub.add_parser(
        "pontoon",
        help="the gas-spring pontoon of section 3: curves (Figures 8, 12), compression-test comparison (Figure 11)",
        description="Force and stiffness of the inflatable pontoon as a gas spring, eqs (5)-(13).",
    )
    psub = p.add_subparsers(dest="pontoon_command", required=True, parser_class=_Parser)

    def spring_options(q):
        for f in dataclasses.fields(GasSpringParams):
            doc = f"{f.metadata['doc']} [{f.metadata['unit']}] (default {f.default:g})"
            q.add_argument(f"--{_SPRING_OPTIONS.get(f.name, f.name)}", dest=f.name, type=_finite, default=None,
                           metavar="X", help=doc)  # fmt: skip
        q.add_argument("--geometry", default=None,
                       help=f"{' or '.join(GEOMETRIES)} (default closed, or a compression test's own)")  # fmt: skip
        q.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
        q.add_argument("--json", action="store_true", help="print one JSON object")

    q = psub.add_parser("curves", help="Figure 8 (F, k vs x) and Figure 12 (k vs p0) as PNG + CSV",
                        description="Force and stiffness vs compression (Figure 8) and stiffness vs initial "
                        "pressure (Figure 12). --json prints F and k at 5, 10, 20, 40 and 60 mm.")  # fmt: skip
    spring_options(q)
    q.add_argument("--load", type=_finite, default=None, help="supported weight [N] (default (ms + mu) g)")
    q.set_defaults(func=_cmd_pontoon_curves)
    q = psub.add_parser("compare", help="model vs a measured compression test (Figure 11)",
                        description="Maximum absolute and relative error of the model force against a "
                        "compression test: a CSV with columns compression [mm] and force [N].")  # fmt: skip
    q.add_argument("--measured", type=Path, required=True, metavar="FILE.csv", help="the compression test")
    spring_options(q)
    q.set_defaults(func=_cmd_pontoon_compare)
    q = psub.add_parser(
        "lag-study",
        help="RMS reductions vs the pneumatic valve's flow capacity (Figure 13)",
        description="Co-simulate passive and LQR with the ideal actuator and the pneumatic actuator at several "
        "valve conductances, on one wave; table, CSV, JSON and a plot.",
    )
    q.add_argument("--preset", default="paper-as-printed", help=f"scenario: {', '.join(PRESETS)}")
    q.add_argument("--mode", default="gas", help="pontoon model: gas (default) or linear")
    q.add_argument("--conductances", type=_finite, nargs="+", default=None, metavar="C",
                   help="valve sonic conductances [m3/(s.Pa)] (default 3e-6 1e-6 3e-7 1e-7 3e-8 1e-8)")  # fmt: skip
    q.add_argument("--weights", type=_finite, nargs=3, default=None, metavar=("E1", "E2", "E3"),
                   help="LQR weights (default: the preset's, the paper's optimum)")  # fmt: skip
    q.add_argument("--deadband", type=_finite, default=0.0, help="valve relay hysteresis [Pa] (default 0)")
    q.add_argument("--stop-time", type=_finite, default=120.0, help="co-simulated time [s] (default 120)")
    q.add_argument("--seed", type=int, default=1, help="wave seed (default 1)")
    q.add_argument("--systems", type=Path, default=None, help="folder with passive.ssd, semi_active.ssd")
    q.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.set_defaults(func=_cmd_pontoon_lag)


_SPRING_OPTIONS = {"R": "radius"}
"""Gas-spring fields whose option is not the field's name: --R is the LQR control weight (analyze)."""


def _spring(args: argparse.Namespace, base: dict | None = None):
    """The pontoon of the options; `base` (a compression test's own parameters) fills those not given."""
    import dataclasses

    from wavecat.gasspring import GasSpring, GasSpringParams

    base = dict(base or {})
    geometry = args.geometry or base.pop("geometry", None) or "closed"
    base.pop("geometry", None)
    values = {**base, **{f.name: getattr(args, f.name) for f in dataclasses.fields(GasSpringParams)
                         if getattr(args, f.name) is not None}}  # fmt: skip
    try:
        return GasSpring(GasSpringParams(**values), geometry)
    except ParameterError as exc:
        option = _SPRING_OPTIONS.get(exc.field, exc.field)
        raise _UsageError(f"--{option} {exc.value:g}: invalid value, must be a finite number in {exc.valid}"
                          + (f" [{exc.unit}]" if exc.unit else "")) from None  # fmt: skip
    except (ValueError, ArithmeticError) as exc:
        raise _UsageError(f"{_spring_given(args)}: {exc}") from None


def _spring_given(args: argparse.Namespace) -> str:
    """The pontoon options given, for messages ('--a 1e-300 --load 500'), or 'the default pontoon'."""
    import dataclasses

    from wavecat.gasspring import GasSpringParams

    return _given(
        args,
        [f.name for f in dataclasses.fields(GasSpringParams)] + ["load"],
        "the default pontoon",
        options=_SPRING_OPTIONS,
    )


def _cmd_pontoon_curves(args: argparse.Namespace) -> int:
    from .studies.curves import pontoon_curves

    spring = _spring(args)
    _claim(args)
    try:
        res = pontoon_curves(spring, args.out, load=args.load)
    except (ValueError, ArithmeticError) as exc:
        raise _UsageError(f"{_spring_given(args)}: {exc}") from None
    if args.json:
        print(json.dumps(res))
        return 0
    eq = res["equilibrium"]
    print(
        f"Gas-spring pontoon ({res['geometry']} geometry): "
        + ", ".join(f"{k} = {v:g}" for k, v in res["parameters"].items())
    )
    print(f"{'x [mm]':>8s} {'F [N]':>10s} {'k [N/m]':>10s}")
    for x, f, k in zip(res["compression_mm"], res["force_N"], res["stiffness_N_per_m"], strict=False):
        print(f"{x:8g} {f:10.2f} {k:10.1f}")
    print(f"equilibrium under {eq['load_N']:.1f} N: x = {eq['compression_mm']:.2f} mm, "
          f"k = {eq['stiffness_N_per_m']:.1f} N/m, p1 = {eq['pressure_Pa']:.0f} Pa")  # fmt: skip
    print("wrote " + ", ".join(res["files"].values()))
    return 0


def _cmd_pontoon_lag(args: argparse.Namespace) -> int:
    from .cosim.master import RunFailed
    from .studies.lag import DEFAULT_CONDUCTANCES, actuator_lag_study, lag_markdown, write_lag_study

    if args.mode not in ("gas", "linear"):
        raise _UsageError(f"--mode {args.mode}: must be gas or linear")
    if args.deadband < 0:
        raise _UsageError(f"--deadband {args.deadband:g}: must be >= 0 [Pa]")
    if not 0 <= args.seed < 2**31:
        raise _UsageError(f"--seed {args.seed}: must be an integer in [0, 2147483647]")
    bad = [c for c in args.conductances or () if not c > 0]
    if bad:
        raise _UsageError(f"--conductances {bad[0]:g}: every conductance must be > 0 [m3/(s.Pa)]")
    if not 0 < args.stop_time <= 1e6:
        raise _UsageError(f"--stop-time {args.stop_time:g}: must be in (0, 1e6] s")
    loops = _loop_pair(args.systems)
    try:
        sc = get_preset(args.preset)
        if args.weights:
            sc = sc.replace(e1=args.weights[0], e2=args.weights[1], e3=args.weights[2])
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    _claim(args)
    try:
        study = actuator_lag_study(sc, tuple(args.conductances or DEFAULT_CONDUCTANCES), mode=args.mode,
                                   loops=loops, stop_time=args.stop_time, transient=min(5.0, 0.1 * args.stop_time),
                                   seed=args.seed, deadband=args.deadband)  # fmt: skip
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    except RunFailed as exc:  # a co-simulation the command needs whole failed: exit 1, one line
        print(f"wavecat pontoon: error: {exc}", file=sys.stderr)
        return 1
    paths = write_lag_study(study, args.out)
    if args.json:
        rows = [r._asdict() for r in study["rows"]]
        print(json.dumps({"rows": rows, "files": {k: str(v) for k, v in paths.items()}},
                         default=lambda v: None if v != v else v))  # fmt: skip
        return 0
    print(f"Actuator lag ({study['preset']}, {study['mode']} pontoon, {study['stop_time']:g} s, wave seed "
          f"{study['seed']}): reductions vs passive")  # fmt: skip
    print(lag_markdown(study))
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def _cmd_pontoon_compare(args: argparse.Namespace) -> int:
    from wavecat.gasspring import compare_measured

    from .studies.curves import (
        measured_dict,
        read_compression_test,
        read_test_header,
        spring_label,
        write_measured_comparison,
    )

    try:
        x, f = read_compression_test(args.measured)
        header = read_test_header(args.measured)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    spring = _spring(args, header.parameters)  # the test's own pontoon, unless an option says otherwise
    if x[-1] > spring.x_max:
        raise _UsageError(f"{args.measured}: compression {1e3 * x[-1]:g} mm is beyond the model's geometric "
                          f"limit {1e3 * spring.x_max:.6g} mm")  # fmt: skip
    cmp = _solved(lambda: compare_measured(spring, x, f), "the comparison", _spring_given(args))
    _claim(args)
    paths = write_measured_comparison(spring, cmp, args.out, args.measured.stem, synthetic=header.synthetic)
    d = measured_dict(cmp, spring, header.synthetic)
    if args.json:
        print(json.dumps({**d, "files": {k: str(v) for k, v in paths.items()}}))
        return 0
    kind = "synthetic test data" if header.synthetic else "measured"
    print(f"{args.measured} ({kind}; model: {spring_label(spring)}): {d['points']} points; max absolute error "
          f"{d['max_abs_error_N']:.3f} N at {d['at_compression_mm']:g} mm, max relative error "
          f"{d['max_rel_error_pct']:.2f} % at {d['rel_at_compression_mm']:g} mm "
          "(paper's rig: 84.278 N, 10.5 %)")  # fmt: skip
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def _add_optimize_parser(sub) -> None:
    from wavecat.analysis import E_BOUNDS
    from wavecat.ga import GaOptions

    from .studies.cosim_fitness import BACKENDS, CosimSettings
    from .studies.optimize import METHODS

    ga, cs = GaOptions(), CosimSettings()
    p = sub.add_parser(
        "optimize",
        help="tune the LQR weights e1, e2, e3 with the GA of section 4.3 (Figures 15-17)",
        description="Genetic algorithm (MATLAB ga semantics, Table 2 defaults) or differential evolution "
        "over the LQR weights; each fitness evaluation is a co-simulation of the FMUs (or the exact "
        "analytic model). Writes convergence (Figure 15), the RMS table, Figures 16-17, logs and a "
        "checkpoint per generation to --out.",
    )
    g = p.add_argument_group("method")
    g.add_argument("--method", default="ga", help=f"{' or '.join(METHODS)} (default ga)")
    g.add_argument("--fitness", default="cosim", help=f"{' or '.join(BACKENDS)} (default cosim)")
    g.add_argument("--preset", default="paper-as-printed", help=f"scenario: {', '.join(PRESETS)}")
    g.add_argument("--space", default="linear", help="linear (the paper) or log10 (default linear)")
    g.add_argument("--bounds", type=_finite, nargs=2, default=E_BOUNDS, metavar=("LO", "HI"),
                   help=f"bounds of each e_i, eq (20) (default {E_BOUNDS[0]:g} {E_BOUNDS[1]:g})")  # fmt: skip
    g.add_argument("--seed", type=int, default=0, help="seed of the GA (default 0)")
    g.add_argument("--objective", default="eq19",
                   help="what the GA minimises: eq19 (the sum of the three RMS ratios, the paper), wrms (ISO "
                        "2631-1 Wk-weighted RMS cabin acceleration ratio) or msdv (motion sickness dose value "
                        "ratio); the constraints of eq (21) hold in every case (default eq19)")  # fmt: skip
    g.add_argument(
        "--sea-state",
        type=_sea_state,
        default=None,
        metavar="CODE",
        help="the candidates' wave: a sea state code or name (2-6, smooth ... very rough; spectral, full scale) "
        "instead of eq (3)",
    )
    g.add_argument("--speed-kn", type=_finite, default=30.0, help="with --sea-state: full-scale speed [kn] (30)")
    g.add_argument("--heading", type=_heading, default=180.0,
                   help="with --sea-state: heading [deg] or name (default head)")  # fmt: skip
    g = p.add_argument_group("GA options (Table 2)")
    g.add_argument("--population", type=int, default=ga.population_size, help=f"(default {ga.population_size})")
    g.add_argument("--elite", type=int, default=ga.elite_count, help=f"elite count (default {ga.elite_count})")
    g.add_argument("--crossover-fraction", type=_finite, default=ga.crossover_fraction,
                   help=f"(default {ga.crossover_fraction})")  # fmt: skip
    g.add_argument("--crossover-ratio", type=_finite, default=ga.crossover_ratio,
                   help=f"heuristic crossover ratio (default {ga.crossover_ratio})")  # fmt: skip
    g.add_argument("--generations", type=int, default=ga.max_generations, help=f"(default {ga.max_generations})")
    g.add_argument("--stall-generations", type=int, default=ga.max_stall_generations,
                   help=f"(default {ga.max_stall_generations})")  # fmt: skip
    g.add_argument("--function-tolerance", type=_finite, default=ga.function_tolerance,
                   help=f"(default {ga.function_tolerance:g})")  # fmt: skip
    g = p.add_argument_group("co-simulation fitness")
    g.add_argument("--systems", type=Path, default=None, help="folder with passive.ssd, semi_active.ssd")
    g.add_argument(
        "--stop-time", type=_finite, default=cs.stop_time, help=f"per candidate [s] (default {cs.stop_time:g})"
    )
    g.add_argument(
        "--transient",
        type=_finite,
        default=cs.transient,
        help=f"left out of the RMS [s] (default {cs.transient:g})",
    )
    g.add_argument("--base-step", type=_finite, default=cs.base_step,
                   help=f"wave, pontoon, vessel step [s] (default {cs.base_step:g})")  # fmt: skip
    g.add_argument("--controller-step", type=_finite, default=cs.controller_step,
                   help=f"controller step [s] (default {cs.controller_step:g})")  # fmt: skip
    g.add_argument(
        "--wave-seed", type=int, default=cs.wave_seed, help=f"the candidates' common wave (default {cs.wave_seed})"
    )
    g.add_argument("--schedule", default=cs.schedule, help=f"zero-delay or jacobi (default {cs.schedule})")
    g.add_argument("--timeout", type=_finite, default=cs.timeout, help=f"per candidate [s] (default {cs.timeout:g})")
    g.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                   help="start value for the co-simulated systems (repeatable), e.g. pontoon.mode=gas "
                   "pontoon.actuator=pneumatic pontoon.valve_conductance=3e-7")  # fmt: skip
    g = p.add_argument_group("execution and output")
    g.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run the evaluations on a Dask cluster")
    g.add_argument("--out", type=Path, default=Path("results/optimize"), help="run folder (default results/optimize)")
    g.add_argument("--force", action="store_true", help="discard a run already in --out")
    g.add_argument(
        "--resume",
        type=Path,
        default=None,
        metavar="DIR",
        help="continue the run in DIR (its config.json defines the run; run options given here are ignored)",
    )
    g.add_argument("--stop-after", type=int, default=None, metavar="G", help="stop (resumably) after generation G")
    g.add_argument("--report-stop-time", type=_finite, default=300.0,
                   help="co-simulated time of Figures 16-17 [s] (default 300)")  # fmt: skip
    g.add_argument("--figures", choices=("auto", "cosim", "none"), default="auto",
                   help="Figures 16-17 of the optimum: cosim co-simulates them (--report-stop-time), none leaves "
                   "them out; auto (default): cosim with the cosim fitness, none with the analytic one (which then "
                   "needs no FMUs and takes about 1.5 s). Figure 15 and the RMS table are always written")  # fmt: skip
    g.add_argument("--no-figures", action="store_true", help="the same as --figures none")
    g.add_argument("--no-progress", action="store_true", help="no progress bar and generation lines")
    g.add_argument("--json", action="store_true", help="print one JSON object (best, fitness, reductions, ...)")
    p.set_defaults(func=_cmd_optimize)


def _cmd_optimize(args: argparse.Namespace) -> int:
    import shutil

    from wavecat.ga import GaOptions

    from .cosim.master import RunFailed
    from .cosim.shipped_systems import SYSTEMS_DIR
    from .cosim.ssp import SystemDescriptionError, read_system
    from .studies.cosim_fitness import CosimSettings
    from .studies.executors import Interrupted, Stuck
    from .studies.optimize import OptimizeConfig, run_optimize
    from .studies.optimize_report import write_report

    overrides = ()
    if args.set:
        try:
            system = read_system((args.systems or SYSTEMS_DIR) / "semi_active.ssd")
        except SystemDescriptionError as exc:
            raise _UsageError(str(exc)) from None
        typed = _typed_sets(system, _parse_sets(args.set))
        overrides = tuple(sorted((c, v, x) for c, vals in typed.items() for v, x in vals.items()))
    try:
        config = OptimizeConfig(
            method=args.method, fitness=args.fitness, preset=args.preset, space=args.space,
            bounds=tuple(args.bounds), seed=args.seed,
            ga=GaOptions(population_size=args.population, elite_count=args.elite,
                         crossover_fraction=args.crossover_fraction, crossover_ratio=args.crossover_ratio,
                         max_generations=args.generations, max_stall_generations=args.stall_generations,
                         function_tolerance=args.function_tolerance),
            cosim=CosimSettings(systems_dir=str(args.systems or SYSTEMS_DIR), base_step=args.base_step,
                                controller_step=args.controller_step, stop_time=args.stop_time,
                                transient=args.transient, wave_seed=args.wave_seed, schedule=args.schedule,
                                timeout=args.timeout, overrides=overrides, objective=args.objective,
                                sea_state=args.sea_state, speed_kn=args.speed_kn, heading=args.heading),
        )  # fmt: skip
    except ValueError as exc:
        raise _UsageError(_option_names(exc)) from None
    if args.stop_after is not None and args.stop_after < 0:
        raise _UsageError(f"--stop-after {args.stop_after}: must be an integer >= 0")
    if not 0 <= args.bounds[0] < args.bounds[1]:
        raise _UsageError(f"--bounds {args.bounds[0]:g} {args.bounds[1]:g}: need 0 <= LO < HI (the weights of eq 20 "
                          "are not negative)")  # fmt: skip
    if args.scheduler is not None:
        host, sep, port = args.scheduler.removeprefix("tcp://").rpartition(":")
        if not (args.scheduler.startswith("tcp://") and sep and host and port.isdigit() and 0 < int(port) < 65536):
            raise _UsageError(f"--scheduler {args.scheduler}: must be tcp://HOST:PORT")
    out = args.resume if args.resume is not None else args.out
    if args.force and args.resume is None and out.exists():
        shutil.rmtree(out)
    from .cosim.master import RUN_PROGRESS

    token = RUN_PROGRESS.set(None)  # the GA has its own bar per generation, not one per candidate
    try:
        result = run_optimize(config, out, resume=args.resume is not None, workers=args.workers,
                              scheduler=args.scheduler, progress=not (args.no_progress or args.quiet),
                              stop_after=args.stop_after)  # fmt: skip
    except Interrupted:
        print(
            f"wavecat optimize: interrupted; the checkpoint is kept: wavecat optimize --resume {out}", file=sys.stderr
        )
        return 130
    except (ValueError, SystemDescriptionError) as exc:
        raise _UsageError(_option_names(exc)) from None
    except RunFailed as exc:  # a co-simulation the command needs whole failed, or a worker is stuck: exit 1, one line
        hint = f"; resume it: wavecat optimize --resume {out}" if isinstance(exc, Stuck) else ""
        print(f"wavecat optimize: error: {exc}{hint}", file=sys.stderr)
        return 1
    finally:
        RUN_PROGRESS.reset(token)  # the report's Figures 16-17 show theirs
    if not result.evaluation.fitness.feasible:
        print(f"wavecat optimize: error: no feasible candidate in {result.evaluations} evaluations (every loop "
              f"diverged or failed; the best fitness is the penalty {result.evaluation.value:.4g}); the run is kept in "
              f"{result.out}", file=sys.stderr)  # fmt: skip
        return 1
    cosim_figures = args.figures == "cosim" or (args.figures == "auto" and config.fitness == "cosim")
    paths = write_report(result, report_stop_time=args.report_stop_time, figures=cosim_figures and not args.no_figures)
    if args.json:
        print(json.dumps(result.summary()))
    else:
        print(paths["markdown"].read_text())
        print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


_OPTION_NAMES = {"population_size": "--population", "elite_count": "--elite", "crossover_fraction":
                 "--crossover-fraction", "crossover_ratio": "--crossover-ratio", "max_generations": "--generations",
                 "max_stall_generations": "--stall-generations", "function_tolerance": "--function-tolerance",
                 "base_step": "--base-step", "controller_step": "--controller-step", "stop_time": "--stop-time",
                 "wave_seed": "--wave-seed", "workers": "--workers", "bounds": "--bounds", "space": "--space",
                 "method": "--method", "fitness": "--fitness", "transient": "--transient", "timeout": "--timeout",
                 "schedule": "--schedule", "seed": "--seed", "scheduler": "--scheduler",
                 "output_interval": "--output-interval", "objective": "--objective", "sea_state": "--sea-state",
                 "sea state": "--sea-state", "speed_kn": "--speed-kn", "heading": "--heading"}  # fmt: skip


def _option_names(exc: ValueError) -> str:
    """A library error in the user's words: an `InvalidValue` of ``population_size`` names ``--population``."""
    if isinstance(exc, InvalidValue) and exc.field in _OPTION_NAMES:
        return f"{_OPTION_NAMES[exc.field]} = {exc.value!r} is invalid: must be {exc.rule}"
    return str(exc)


def _add_cosim_options(p: argparse.ArgumentParser) -> None:
    from .cosim.master import SCHEDULES

    p.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                   help="start value of a variable (repeatable), e.g. controller.e1=1000")  # fmt: skip
    p.add_argument("--schedule", default="zero-delay", help=f"coupling schedule: {', '.join(SCHEDULES)}")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _add_scenario_options(p: argparse.ArgumentParser, skip: Sequence[str] = ()) -> None:
    p.add_argument(
        "--preset",
        default="paper-as-printed",
        help=f"base scenario: {', '.join(PRESETS)} (default paper-as-printed)",
    )
    for row in field_info():
        if row["name"] in skip:
            continue
        p.add_argument(
            f"--{row['name']}",
            type=_finite,
            default=None,
            metavar="X",
            help=f"{row['doc']} [{row['unit']}], in {row['valid']}",
        )


def _scenario(args: argparse.Namespace, skip: Sequence[str] = ()) -> Scenario:
    try:
        base = get_preset(args.preset)
    except ValueError as exc:
        raise _UsageError(f"--preset: {exc}") from None
    overrides = {
        row["name"]: getattr(args, row["name"])
        for row in field_info()
        if row["name"] not in skip and getattr(args, row["name"]) is not None
    }
    try:
        return base.replace(**overrides)
    except ParameterError as exc:
        raise _UsageError(
            f"--{exc.field} {exc.value:g}: invalid value, must be a finite number in {exc.valid}"
            + (f" [{exc.unit}]" if exc.unit else "")
        ) from None


def analysis_dict(a: Analysis) -> dict:
    """JSON-ready form of an `Analysis`."""

    def rms(r):
        return {"acc": r.acc, "travel": r.travel, "pontoon": r.pontoon, "U": r.U}

    return {
        "preset": a.scenario.name,
        "parameters": a.scenario.as_dict(),
        "passive": rms(a.passive),
        "controlled": rms(a.controlled),
        "reduction_pct": dict(a.reduction_pct),
        "fitness": a.fitness.value,
        "feasible": a.fitness.feasible,
        "K": [float(k) for k in a.lqr.K.ravel()],
    }


def format_table(a: Analysis) -> str:
    """The passive vs LQR table of section 5 as text."""
    sc = a.scenario
    w = sc.weights
    lines = [
        f"Scenario {sc.name}: R = {w.R:g}, f0 = {sc.wave.f0:g} Hz, "
        f"(e1, e2, e3) = ({w.e1:.10g}, {w.e2:.10g}, {w.e3:.10g})",
        f"{'indicator':34s} {'passive RMS':>12s} {'LQR RMS':>12s} {'reduction':>10s} {'paper':>8s}",
    ]
    for key, label, unit in _INDICATORS:
        lines.append(
            f"{label + ' [' + unit + ']':34s} "
            f"{getattr(a.passive, key):12.5g} {getattr(a.controlled, key):12.5g}"
            f" {a.reduction_pct[key]:9.2f}% {REPORTED_REDUCTION_PCT[key]:7.2f}%"
        )
    lines.append(f"{'control force U [N]':34s} {a.passive.U:12.5g} {a.controlled.U:12.5g}")
    feas = "feasible" if a.fitness.feasible else "INFEASIBLE (penalised)"
    lines.append(f"fitness (19): {a.fitness.value:.5f} ({feas}); paper: {REPORTED_FITNESS}")
    lines.append("K = [" + ", ".join(f"{k:.6g}" for k in a.lqr.K.ravel()) + "]  (x = [zs', zu', zs, zu, w])")
    return "\n".join(lines)


def _given(
    args: argparse.Namespace,
    names: Sequence[str] | None = None,
    default: str | None = None,
    options: dict[str, str] | None = None,
) -> str:
    """The options the user gave among `names` (default: the model's), for messages: '--ms 1e+300 --R 0.001';
    `options` maps a name to its option where they differ."""
    if names is None:
        names = [r["name"] for r in field_info()] + ["kp_min", "kp_max"]
    options = options or {}
    given = [f"--{options.get(n, n).replace('_', '-')} {getattr(args, n):g}" for n in names
             if getattr(args, n, None) is not None]  # fmt: skip
    return " ".join(given) or default or f"the preset {args.preset}"


def _solved(compute, what: str, given: str):
    """Run the model; a solver failure or a non-finite number in the result is a usage error naming the values
    `given` (the options behind them)."""
    try:
        result = compute()
    except Exception as exc:  # noqa: BLE001 - LQR/Lyapunov solvers raise several kinds for extreme values
        raise _UsageError(f"the model cannot be solved for {given}: {type(exc).__name__}: {exc}") from None
    bad = _first_non_finite(result._asdict() if hasattr(result, "_asdict") else result)
    if bad is not None:
        raise _UsageError(f"{what} for {given} is not finite ({bad}): the values are beyond what the model "
                          "can represent")  # fmt: skip
    return result


def _first_non_finite(obj, path: str = "") -> str | None:
    """The first number in a nested result that is NaN or infinite, as 'path = value'; None if all are finite."""
    if isinstance(obj, float | int | np.floating) and not isinstance(obj, bool):
        return None if np.isfinite(obj) else f"{path.strip('.')} = {obj}"
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "fc":
        bad = np.flatnonzero(~np.isfinite(obj))
        return None if bad.size == 0 else f"{path.strip('.')}[{bad[0]}] = {obj.ravel()[bad[0]]}"
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, tuple | list):
        items = (((getattr(obj, "_fields", None) or range(len(obj)))[i], v) for i, v in enumerate(obj))
    else:
        return None
    for key, value in items:
        found = _first_non_finite(value, f"{path}.{key}")
        if found:
            return found
    return None


def _cmd_analyze(args: argparse.Namespace) -> int:
    sc = _scenario(args)
    a = _solved(lambda: analyze(sc), "the analysis", _given(args))
    d = _solved(lambda: analysis_dict(a), "the analysis", _given(args))  # the reductions too
    print(json.dumps(d) if args.json else format_table(a))
    return 0


def _cmd_kp_sweep(args: argparse.Namespace) -> int:
    if not 2 <= args.points <= MAX_SWEEP_POINTS:
        raise _UsageError(f"--points {args.points}: must be in [2, {MAX_SWEEP_POINTS}]")
    if not (0 < args.kp_min < args.kp_max and np.isfinite(args.kp_max)):
        raise _UsageError(f"--kp-min {args.kp_min:g} / --kp-max {args.kp_max:g}: need 0 < kp-min < kp-max < inf")
    sc = _scenario(args, skip=("kp",))
    kp = np.linspace(args.kp_min, args.kp_max, args.points)
    sweep = _solved(lambda: kp_sweep(kp, sc), "the kp sweep", _given(args))
    _claim(args)
    from .studies.kp_sweep import write_kp_sweep

    paths = write_kp_sweep(sweep, args.out, kp_nominal=sc.vessel.kp)
    if args.json:
        print(json.dumps({k: [float(v) for v in getattr(sweep, k)] for k in sweep._fields}))
    else:
        print(f"Figure 3 (passive, {sc.name}): wrote {paths['png']} and {paths['csv']}")
    return 0


def _parse_sets(items: Sequence[str]) -> dict[str, dict[str, str]]:
    values: dict[str, dict[str, str]] = {}
    for item in items:
        target, sep, value = item.partition("=")
        comp, dot, var = target.partition(".")
        if not sep or not dot or not comp or not var:
            raise _UsageError(f"--set {item!r}: expected COMPONENT.VARIABLE=VALUE")
        values.setdefault(comp, {})[var] = value
    return values


def _typed_sets(system, raw: dict[str, dict[str, str]]) -> dict[str, dict]:
    from .cosim.ssp import StartValueError, typed_start_values

    try:
        return typed_start_values(system, raw)
    except StartValueError as exc:
        raise _UsageError(f"--set {exc}") from None


def _named_system(arg: str):
    """A shipped system's name (passive, semi_active, ...) or a system file, read; a bad one is a usage error."""
    from .cosim.shipped_systems import SPECS, SYSTEMS_DIR
    from .cosim.ssp import SystemDescriptionError, read_system

    try:
        return read_system(SYSTEMS_DIR / f"{arg}.ssd" if arg in SPECS else Path(arg))
    except SystemDescriptionError as exc:
        raise _UsageError(str(exc)) from None


def _loop_pair(folder: Path | None, names: tuple[str, str] = ("passive", "semi_active")):
    """--systems: the passive and semi-active system of a folder (default: the shipped ones), read."""
    from .cosim.shipped_systems import SYSTEMS_DIR
    from .cosim.ssp import SystemDescriptionError
    from .studies.loops import LoopPair

    try:
        return LoopPair.read(folder or SYSTEMS_DIR, names=names)
    except SystemDescriptionError as exc:
        raise _UsageError(str(exc)) from None


def _output_file(target: Path, suffix: str) -> None:
    """--output: a file name ending in `suffix`, not an existing folder, in a folder we can write."""
    if target.suffix != suffix:
        raise _UsageError(f"--output {target}: must end in {suffix}")
    if target.exists() and not target.is_file():
        raise _UsageError(f"--output {target}: exists and is not a file")
    _check_out(target.parent, "--output", create=True)


def _cmd_export(args: argparse.Namespace) -> int:
    from .cosim.ssp import export_ssp, schema_problems

    system = _named_system(args.system)
    target = args.output or Path("results") / f"{system.name}.ssp"
    _output_file(target, ".ssp")
    export_ssp(system, target, args.flavour)
    problems = schema_problems(target)
    if problems:  # a defect of this writer, not of the user's input
        print(f"wavecat export: error: {target} does not validate against SSP 1.0: {problems[0]}", file=sys.stderr)
        return 1
    print(f"wrote {target} ({len(system.components)} components, SSP 1.0 schema: valid)")
    if args.flavour == "omsimulator":
        rates = sorted({c.step for c in system.components.values()})
        print(f"for OMSimulator: it runs single-rate, every component at the base step {system.base_step:g} s"
              + (f" (this system's components step at {', '.join(f'{r:g}' for r in rates)} s in wavecat, "
                 "libcosim and Ecos)" if len(rates) > 1 or rates[0] != system.base_step else ""))  # fmt: skip
    return 0


def _cmd_pack(args: argparse.Namespace) -> int:
    from .cosim.master import SCHEDULES
    from .cosim.pack import IDENTIFIER, pack_system

    if args.schedule not in SCHEDULES:
        raise _UsageError(f"--schedule {args.schedule}: must be one of {', '.join(SCHEDULES)}")
    target = args.output
    if target.suffix != ".fmu":  # checked before the system is read: the cheap mistakes first
        raise _UsageError(f"--output {target}: must end in .fmu")
    name = target.stem if args.name is None else args.name
    if not IDENTIFIER.match(name):
        raise _UsageError(f"--name {name!r}: the modelIdentifier must be a C identifier ([A-Za-z_][A-Za-z0-9_]*)")
    system = _named_system(args.system)
    _output_file(target, ".fmu")
    try:
        fmu = pack_system(system, target, name=name, schedule=args.schedule)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    print(f"wrote {fmu} ({name}: {len(system.components)} members of {system.name} on a base step of "
          f"{system.base_step:g} s)")  # fmt: skip
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from fmpy.util import write_csv

    from .cosim.master import SCHEDULES, simulate_system

    if args.schedule not in SCHEDULES:
        raise _UsageError(f"--schedule {args.schedule}: must be one of {', '.join(SCHEDULES)}")
    system = _named_system(args.system)
    values = _typed_sets(system, _parse_sets(args.set))
    _claim(args)
    try:
        result = simulate_system(system, stop_time=args.stop_time, schedule=args.schedule,
                                 output_interval=args.output_interval, start_values=values)  # fmt: skip
    except ValueError as exc:
        raise _UsageError(_option_names(exc)) from None
    args.out.mkdir(parents=True, exist_ok=True)
    csv_path = args.out / f"{system.name}.csv"
    write_csv(str(csv_path), result.data)
    d = result.data
    rms = {n: float(np.sqrt(np.mean(d[n] ** 2))) for n in d.dtype.names[1:]} if len(d) else {}
    summary = {
        "system": system.name,
        "schedule": result.schedule,
        "stop_time": float(d["time"][-1]) if len(d) else None,
        "steps": result.steps,
        "wall_seconds": result.wall_seconds,
        "csv": str(csv_path),
        "rms": rms,
        "error": result.error,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        per = f" ({1e6 * result.wall_seconds / result.steps:.1f} us/step)" if result.steps else ""
        print(f"{system.name}: {result.steps} base steps of {system.base_step:g} s ({result.schedule}) in "
              f"{result.wall_seconds:.2f} s{per}; wrote {csv_path}")  # fmt: skip
        for name, value in rms.items():
            print(f"  RMS {name:24s} {value:.6g}")
        if result.error:
            print(f"stopped: {result.error}")
    if result.error:
        print(f"wavecat simulate: error: {result.error}", file=sys.stderr)
        return 1
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from .cosim.master import SCHEDULES, RunFailed
    from .studies.compare import compare_systems, write_comparison

    if args.preset not in PRESETS:
        raise _UsageError(f"--preset {args.preset}: must be one of {', '.join(PRESETS)}")
    if args.schedule not in SCHEDULES:
        raise _UsageError(f"--schedule {args.schedule}: must be one of {', '.join(SCHEDULES)}")
    if not (0 <= args.transient < args.stop_time <= 1e6):
        raise _UsageError(
            f"--transient {args.transient:g} / --stop-time {args.stop_time:g}: need 0 <= transient < stop <= 1e6 s"
        )
    if args.seed is not None and not 0 <= args.seed < 2**31:
        raise _UsageError(f"--seed {args.seed}: must be an integer in [0, 2147483647]")
    loops = _loop_pair(args.systems)
    overrides = _typed_sets(loops.controlled, _parse_sets(args.set))
    seed = {} if args.seed is None else {"seed": args.seed}
    _claim(args)
    try:
        cmp = compare_systems(get_preset(args.preset), loops=loops, stop_time=args.stop_time, transient=args.transient,
                              schedule=args.schedule, overrides=overrides, **seed)  # fmt: skip
    except ValueError as exc:
        raise _UsageError(_option_names(exc)) from None
    except RunFailed as exc:  # a co-simulation the command needs whole failed: exit 1, one line
        print(f"wavecat compare: error: {exc}", file=sys.stderr)
        return 1
    paths = write_comparison(cmp, args.out)
    if args.json:
        print(json.dumps({**cmp.as_dict(), "files": {k: str(v) for k, v in paths.items()}}))
        return 0
    print(f"Co-simulation {cmp.preset} ({cmp.schedule}, {cmp.stop_time:g} s, RMS after {cmp.transient:g} s):")
    print(f"{'indicator':34s} {'passive':>10s} {'LQR':>10s} {'reduction':>10s} {'exact loop':>11s} "
          f"{'Lyapunov':>9s} {'paper':>7s}")  # fmt: skip
    for key, label, unit in _INDICATORS:
        print(f"{label + ' [' + unit + ']':34s} {getattr(cmp.passive, key):10.4g} {getattr(cmp.controlled, key):10.4g}"
              f" {cmp.reduction_pct[key]:9.2f}% {cmp.discrete['reduction_pct'][key]:10.2f}%"
              f" {cmp.lyapunov['reduction_pct'][key]:8.2f}% {REPORTED_REDUCTION_PCT[key]:6.2f}%")  # fmt: skip
    print(f"{'control force U [N]':34s} {cmp.passive.U:10.4g} {cmp.controlled.U:10.4g}")
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from .cosim.fmu_home import BuildUnavailable, FmusUnavailable
    from .manifest import NAMING, record, settings_of
    from .progress import run_progress

    parser = build_parser()
    args = parser.parse_args(argv)
    level = {0: logging.CRITICAL, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    if not args.verbose:  # numerical warnings of extreme values: the error line says what went wrong
        warnings.simplefilter("ignore")
    logging.basicConfig(level=level, format="%(name)s %(levelname)s: %(message)s", force=True)
    command = _command_name(args)
    try:
        out = getattr(args, "out", None)
        if isinstance(out, Path) and getattr(args, "resume", None) is None:
            _check_out(out)
        kept = command in NAMING and isinstance(out, Path)  # the command calls _claim once its values are checked
        started = time.perf_counter()
        with run_progress(False if args.quiet else (True if args.progress else None)):
            rc = args.func(args)
        if rc == 0 and kept and out.is_dir():
            record(out, command, settings_of(args), sys.argv[1:] if argv is None else list(argv),
                   time.perf_counter() - started)  # fmt: skip
        return rc
    except _UsageError as exc:
        print(f"wavecat {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (FmusUnavailable, BuildUnavailable) as exc:  # an installation problem, not a usage error: exit 1
        print(f"wavecat {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        # values that pass each option's own check but not the model together: the numbers are the cause
        print(f"wavecat {args.command}: error: the model cannot be solved for these values: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"wavecat {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"wavecat {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback: one line, and -v shows the rest
        logging.getLogger("wavecat").debug("unexpected error", exc_info=True)
        print(f"wavecat {args.command}: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
