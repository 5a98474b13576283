"""The ``wavecat`` command line: a thin front over the library functions a Python user calls.

Examples
--------
::

    wavecat analyze                              # paper-as-printed preset, table on stdout
    wavecat analyze --preset paper-reported --json
    wavecat analyze --R 0.001 --kp 20000         # any Table 1 / eq (3) / eq (14) value
    wavecat kp-sweep --out results               # Figure 3 as PNG + CSV

Exit codes: 0 success, 2 invalid command line or parameter value (one line on stderr).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wavecat.analysis import Analysis, analyze, kp_sweep
from wavecat.params import ParameterError, Scenario, field_info
from wavecat.presets import PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT, get_preset

__all__ = ["main", "build_parser"]

_INDICATORS = (
    ("acc", "cabin acceleration zs''", "m/s2"),
    ("travel", "suspension travel zs-zu", "m"),
    ("pontoon", "pontoon displacement zu-w", "m"),
)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):  # noqa: D401
        self.exit(2, f"{self.prog}: error: {message}\n")


class _UsageError(Exception):
    """A bad value found after parsing; reported in one line with exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="wavecat",
        description="Wave-adaptive catamaran with inflatable gas-spring pontoons: analysis, "
        "FMU co-simulation and GA-tuned LQR.",
        epilog=__doc__.split("Examples\n--------\n::\n", 1)[1].split("Exit codes")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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
    p.add_argument("--kp-min", type=float, default=2000.0, help="smallest kp [N/m] (default 2000)")
    p.add_argument("--kp-max", type=float, default=64000.0, help="largest kp [N/m] (default 64000)")
    p.add_argument("--points", type=int, default=63, help="number of kp values (default 63)")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    p.add_argument("--json", action="store_true", help="print the sweep as one JSON object")
    p.set_defaults(func=_cmd_kp_sweep)
    return parser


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
            type=float,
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


def _cmd_analyze(args: argparse.Namespace) -> int:
    a = analyze(_scenario(args))
    print(json.dumps(analysis_dict(a)) if args.json else format_table(a))
    return 0


def _cmd_kp_sweep(args: argparse.Namespace) -> int:
    if not (0 < args.kp_min < args.kp_max and np.isfinite(args.kp_max)):
        raise _UsageError(f"--kp-min {args.kp_min:g} / --kp-max {args.kp_max:g}: need 0 < kp-min < kp-max < inf")
    if args.points < 2:
        raise _UsageError(f"--points {args.points}: must be an integer in [2, inf)")
    sc = _scenario(args, skip=("kp",))
    sweep = kp_sweep(np.linspace(args.kp_min, args.kp_max, args.points), sc)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "figure3_kp_sweep.csv"
    with csv_path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["kp", "acc_rms", "travel_rms", "pontoon_rms", "force_rms"])
        for row in zip(sweep.kp, sweep.acc, sweep.travel, sweep.pontoon, sweep.force, strict=True):
            writer.writerow([f"{v:.12g}" for v in row])
    from .plots import plot_kp_sweep  # matplotlib only when a plot is asked for

    png_path = plot_kp_sweep(sweep, out / "figure3_kp_sweep.png", kp_nominal=sc.vessel.kp)
    if args.json:
        print(json.dumps({k: [float(v) for v in getattr(sweep, k)] for k in sweep._fields}))
    else:
        print(f"Figure 3 (passive, {sc.name}): wrote {png_path} and {csv_path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except _UsageError as exc:
        print(f"wavecat {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
