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

Every command is one `Command` of `wavecat.orchestrator.commands`: its entry point in
`wavecat.orchestrator.studies` and the options it takes, whose flags, types, units, help and valid
values are the rows of `wavecat.orchestrator.studies.options` and whose defaults are the entry point's.
The entry points check their values against the same rows; this module parses, calls, prints, and
turns the errors into exit codes in `main` alone.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

from .commands import GROUPS, Command, commands, expand

__all__ = ["COMMANDS", "Command", "build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")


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


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, built from `COMMANDS` and the option rows; with `only` (a command's name), that
    command's options alone (the others' entry points are not imported: their defaults are not needed)."""

    parser = _Parser(prog="wavecat", description="Wave-adaptive catamaran with inflatable gas-spring pontoons: "
                     "analysis, FMU co-simulation and GA-tuned LQR.",
                     epilog=__doc__.split("Examples\n--------\n::\n", 1)[1].split("Exit codes")[0],
                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    _globals(parser, hidden=False)
    parser.add_argument("--version", action="version", version=f"wavecat {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    groups: dict[str, argparse._SubParsersAction] = {}
    for cmd in commands():
        COMMANDS[cmd.name] = cmd
        group, _, leaf = cmd.name.rpartition(" ")
        if group:
            if group not in groups:
                gp = sub.add_parser(group, help=GROUPS[group][0], description=GROUPS[group][1])
                groups[group] = gp.add_subparsers(dest=f"{group}_command", required=True, parser_class=_Parser)
                _globals(gp, hidden=True)
            p = groups[group].add_parser(leaf, help=cmd.help, description=cmd.description)
        else:
            p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.description)
        if only in (None, cmd.name):
            from .studies import options

            defaults = cmd.defaults()
            parts = [(p, cmd.options), *((p.add_argument_group(t), names) for t, names in cmd.groups.items())]
            for where, names in parts:
                options.add(where, helps=cmd.helps, required=cmd.required, **{n: defaults[n] for n in expand(names)})
        _globals(p, hidden=True)
        p.set_defaults(spec=cmd)
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """The command `argv` names (its first words that are not options: the global ones take no value), if any."""
    words = [a for a in argv if not a.startswith("-")]
    if not words:
        return None
    return " ".join(words[:2]) if words[0] in GROUPS and len(words) > 1 else words[0]


def _plain(markdown: str) -> str:
    """A table for a terminal of any encoding (ASCII minus, units)."""
    return markdown.replace("−", "-").replace("²", "2").replace("°", " deg")


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(only=_command_of(argv) or "")  # no command: none of their options (--help, --version)
    args = parser.parse_args(argv)  # (--help, --version and a bad command line exit here: nothing more imported)

    from wavecat.exceptions import InvalidValue

    from .cosim import BuildUnavailable, RunFailed, SystemDescriptionError
    from .fmubuild.errors import FmusUnavailable
    from .manifest import NAMING, OutputConflict, claim, record, settings_of
    from .progress import run_progress
    from .studies import options
    from .studies.executors import Interrupted
    from .studies.processes import Terminated, sigterm_unwinds
    from .studies.regress.files import MalformedCase
    from .studies.result import to_json

    cmd: Command = args.spec
    level = {0: logging.CRITICAL, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    if not args.verbose:  # numerical warnings of extreme values: the error line says what went wrong
        warnings.simplefilter("ignore")
    logging.basicConfig(level=level, format="%(name)s %(levelname)s: %(message)s", force=True)
    kwargs = {n: getattr(args, n) for n in cmd.takes()} | (cmd.extra(args) if cmd.extra else {})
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
        with sigterm_unwinds(), run_progress(False if args.quiet else (True if args.progress else None)):
            result = cmd.run(kwargs)
        shown = to_json(result.as_dict()) if getattr(args, "json", False) else _plain(result.markdown())
        if shown:
            print(shown)
        if not getattr(args, "json", False) and result.files and "wrote " not in result.markdown():
            print("wrote " + ", ".join(str(p) for p in result.files.values()))
        if result.error:
            print(f"{said} {result.error}", file=sys.stderr)
            return 1
        folder = kwargs.get("resume") or out  # optimize --resume: the run's own folder
        if (kept or cmd.name == "optimize") and isinstance(folder, Path) and folder.is_dir():
            record(folder, cmd.name, settings_of(args), argv, time.perf_counter() - started)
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
    except BrokenPipeError:  # the reader stopped reading (wavecat systems | head): no error line, as a pipe's tools
        import os  # do; stdout to /dev/null, so that the flush at exit says nothing either

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{said} {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except Terminated as exc:  # SIGTERM: everything unwound (instances closed, extractions removed), 128 + 15
        print(f"wavecat {cmd.name}: {exc or 'terminated'}", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"wavecat {cmd.name}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback: one line, and -v shows the rest
        logging.getLogger("wavecat").debug("unexpected error", exc_info=True)
        print(f"{said} {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
