"""The run options of every study and command: one table, one rule per option.

Each row (`Option`) names an option as the studies' entry points take it (``stop_time``), its
command-line flag (``--stop-time``), its kind, its valid set, its unit and its help. The command
line builds its parsers from these rows (`add`), the entry points validate their arguments
against the same rows (`check`), and an `InvalidValue` of a row's name is told in the user's
words by `describe` (``--stop-time 0: must be in (0, 1000000] s``), as pythonfmu's one table of
FMI options drives both its XML and its flags. The model's own parameters keep their table
(`wavecat.params.field_info`, checked by `Scenario`); the GA's options are checked by
`wavecat.ga.GaOptions`: their rows here carry help and flag, and no second rule.

Rules between options: `check_window` (``0 <= transient < stop_time``) and `check_bounds`.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wavecat.analysis import OBJECTIVES
from wavecat.damper import STRUT_ACTUATORS
from wavecat.design import CONSTRAINTS
from wavecat.estimator import FEEDBACK
from wavecat.exceptions import InvalidValue
from wavecat.indicators import CRITERIA
from wavecat.params import G, Interval, field_info
from wavecat.plant import FORCE_AT
from wavecat.presets import PRESETS
from wavecat.spectra import SEA_STATES, sea_state
from wavecat.tuning import SPACES
from wavecat.vessels import KINDS
from wavecat.waves import SEEDS

from ..cosim import SCHEDULES, StartValueError
from . import option_helps as helps
from .option_types import PARSE as _PARSE
from .option_types import finite
from .processes import MAX_WORKERS

__all__ = ["MAX_SWEEP_POINTS", "MAX_TIME", "MODEL", "OPTIONS", "SPRING", "Option", "Unsolvable", "add", "check",
           "check_bounds", "check_folder", "check_window", "describe", "finite"]  # fmt: skip

MAX_TIME = 1e6
"""The longest co-simulated time of a study [s] (about 11.6 days; the master's limit is in base steps)."""
MAX_SWEEP_POINTS = 100_000
"""kp-sweep --points: the most kp values (each is one LQR design and one Lyapunov solution)."""


def _closed(lo: float, hi: float) -> Interval:
    return Interval(lo, hi, lo_closed=True, hi_closed=True)


class Unsolvable(InvalidValue):
    """Values each valid alone that the model cannot take together; the message names them and says why."""

    def __init__(self, message: str):
        super().__init__("model", None, message)
        self.args = (message,)


@dataclass(frozen=True)
class Option:
    """One run option: what a study's entry point takes and the command line offers.

    Attributes
    ----------
    name : str
        The entry points' keyword and the parser's ``dest``.
    help : str
        One line; the command line adds the unit and the default.
    kind : {"real", "int", "text", "path", "flag", "heading", "sea_state", "criterion"}
    valid : Interval or tuple of str, optional
        The valid numbers (`wavecat.params.Interval`) or the valid words; None: any value of the
        kind (a library table checks it: the model's parameters, `GaOptions`).
    unit : str
    flag : str, optional
        The command-line flag (default ``--`` + the name with dashes).
    nargs, metavar, short
        As argparse's; `short` is a one-letter alias (``-o``).
    positional : bool
        An argument without a flag (``system``, ``cases``).
    """

    name: str
    help: str
    kind: str = "real"
    valid: Interval | tuple[str, ...] | None = None
    unit: str = ""
    flag: str | None = None
    nargs: int | str | None = None
    metavar: str | None = None
    short: str | None = None
    positional: bool = False

    @property
    def option(self) -> str:
        """The flag: ``--stop-time``."""
        return self.flag or "--" + self.name.replace("_", "-")

    def rule(self) -> str:
        """What a valid value is, in words."""
        if isinstance(self.valid, tuple):
            return f"one of {', '.join(self.valid)}"
        what = "an integer" if self.kind == "int" else "a number"
        return f"{what} in {self.valid}" if self.valid is not None else what

    def check(self, value: Any) -> None:
        """Raise `InvalidValue` (naming this row) unless `value` is valid; None passes (not given)."""
        if value is None or self.kind == "flag":
            return
        if self.nargs is not None and isinstance(value, list | tuple):
            for v in value:
                self.check(v)
            return
        if self.kind == "sea_state":
            sea_state(value)  # InvalidValue naming the codes
            return
        if isinstance(self.valid, tuple):
            if value not in self.valid:
                raise InvalidValue(self.name, value, self.rule())
            return
        if self.kind in ("real", "int", "heading", "criterion") and self.valid is not None:
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if self.kind == "int" and not (number and float(value).is_integer()):
                raise InvalidValue(self.name, value, self.rule(), self.unit)
            if not number or float(value) not in self.valid:
                raise InvalidValue(self.name, value, self.rule(), self.unit)


_SEA_CODES = ", ".join(f"{c} {s.name} (Hs {s.Hs:g} m, Tp {s.Tp:g} s)" for c, s in SEA_STATES.items())
_TIME = Interval(0.0, MAX_TIME, hi_closed=True)
_STEP = Interval(0.0, 1.0, hi_closed=True)

OPTIONS: dict[str, Option] = {
    o.name: o
    for o in (
        # what is run
        Option("preset", "scenario", "text", tuple(PRESETS)),
        Option(
            "vessel", "the vessel of section 2.1: quarter (2 DOF, eq 2), half (4 DOF) or whole (7 DOF)", "text", KINDS
        ),
        Option(
            "force_limit",
            "the actuator clips the controller's force at this share of the weight on the pontoon (default: no "
            "limit, the paper's force as the LQR asks for it)",
            valid=Interval(0.0, 10.0, hi_closed=True),
            unit="W",
        ),
        Option("feedback", helps.FEEDBACK, "text", FEEDBACK),
        Option("force_at", helps.FORCE_AT, "text", FORCE_AT),
        Option("strut_actuator", helps.STRUT_ACTUATOR, "text", STRUT_ACTUATORS),
        Option("systems", "folder with the systems (default: the shipped ones)", "path", metavar="DIR"),
        Option(
            "system",
            "SSP system file (.ssd, or a zipped .ssp), or the name of a shipped system",
            "text",
            positional=True,
        ),
        Option("cases", "a folder of regression cases (docs/regression.md)", "path", metavar="CASES", positional=True),
        Option("only", "these cases only", "text", nargs="+", metavar="NAME"),
        Option(
            "fmus",
            "a folder of FMUs: a target named X is X.fmu here, and the shipped systems take their "
            "components from it where it holds them",
            "path",
            metavar="DIR",
        ),
        Option("set", "start value COMPONENT.VARIABLE=VALUE (repeatable)", "text", metavar="COMP.VAR=VALUE"),
        Option("schedule", "coupling schedule", "text", tuple(SCHEDULES)),
        # time
        Option("stop_time", "co-simulated time", valid=_TIME, unit="s"),
        Option("transient", "start left out of the RMS", valid=Interval(0.0, MAX_TIME, lo_closed=True), unit="s"),
        Option("output_interval", "recording interval (a multiple of the base step)", valid=_TIME, unit="s"),
        Option("base_step", "wave, pontoon and vessel step", valid=_STEP, unit="s"),
        Option("controller_step", "controller step", valid=_STEP, unit="s"),
        Option("timeout", "wall-clock limit of one candidate's co-simulation", valid=Interval(0.0, math.inf), unit="s"),
        Option("report_stop_time", "co-simulated time of Figures 16-17", valid=_TIME, unit="s"),
        # waves and seas
        Option("seed", "wave seed (the same for every run of the study)", "int", SEEDS),
        Option("wave_seed", "the candidates' common wave seed", "int", SEEDS),
        Option("state", f"sea state code(s) or name(s): {_SEA_CODES}", "sea_state", nargs="+"),
        Option(
            "sea_state",
            "a sea state code or name (2-6, smooth ... very rough; spectral, full scale) instead of eq (3)",
            "sea_state",
            metavar="CODE",
        ),  # fmt: skip
        Option("speed_kn", "full-scale speed", valid=_closed(0.0, 100.0), unit="kn"),
        Option(
            "heading",
            "degrees (180 head, 135 bow, 90 beam, 45 quartering, 0 following seas) or the name",
            "heading",
            _closed(0.0, 180.0),
            "deg",
        ),  # fmt: skip
        Option(
            "headings",
            "heading(s): degrees (180 head, 135 bow, 90 beam, 45 quartering, 0 following seas) or names; several: "
            "every state in every heading (the half and whole vessel with the quarter beside)",
            "heading",
            _closed(0.0, 180.0),
            "deg",
            flag="--heading",
            nargs="+",
        ),  # fmt: skip
        # fmt: off
        Option(
            "scale",
            "Froude scale (default: 5 for the paper's model, 1 for a full-scale craft)",
            valid=_closed(1e-3, 1e3),
        ),
        Option(
            "operability",
            "also the speed each suspension holds in each sea state under --criterion (5 kn "
            "steps down from --speed-kn)",
            "flag",
        ),
        Option(
            "criterion",
            "operability: the largest RMS cabin acceleration a crew bears, or a name: "
            + ", ".join(f"{k} ({v / G:.3g} g)" for k, (v, _) in CRITERIA.items())
            + " (NORDFORSK 1987)",
            "criterion",
            valid=Interval(0.0, 100.0),
            unit="m/s2",
        ),
        # fmt: on
        # the analytic model
        Option("kp_min", "smallest kp", valid=Interval(0.0, math.inf), unit="N/m"),
        Option("kp_max", "largest kp", valid=Interval(0.0, math.inf), unit="N/m"),
        Option("points", "number of kp values", "int", _closed(2, MAX_SWEEP_POINTS)),
        # the pontoon
        Option(
            "geometry", "pontoon geometry (default closed, or a compression test's own)", "text", ("closed", "paper")
        ),  # fmt: skip
        Option("load", "supported weight (default (ms + mu) g)", valid=Interval(0.0, math.inf), unit="N"),
        Option(
            "measured", "the compression test: a CSV of compression [mm] and force [N]", "path", metavar="FILE.csv"
        ),  # fmt: skip
        Option("mode", "pontoon model", "text", ("gas", "linear")),
        Option(
            "water",
            "the pontoon on the water: linear (the paper's spring, which pulls when the pontoon rises past its "
            "deflection) or floating (buoyancy that only pushes, radiation, diffraction, water entry: docs/seas.md)",
            "text",
            ("linear", "floating"),
        ),
        Option(
            "stops",
            "the struts' end stops: craft (a full-scale craft's stroke and stops, wavecat.craft; the paper's model "
            "has none) or none (eq 2's suspension without end, as the linear model has it)",
            "text",
            ("craft", "none"),
        ),
        Option(
            "conductances",
            "valve sonic conductances (default 3e-6 1e-6 3e-7 1e-7 3e-8 1e-8)",
            valid=Interval(0.0, math.inf),
            unit="m3/(s.Pa)",
            nargs="+",
            metavar="C",
        ),  # fmt: skip
        Option(
            "weights",
            "LQR weights (default: the preset's, the paper's optimum)",
            valid=Interval(0.0, math.inf, lo_closed=True),
            nargs=3,
            metavar=("E1", "E2", "E3"),
        ),  # fmt: skip
        Option("deadband", "valve relay hysteresis", valid=Interval(0.0, math.inf, lo_closed=True), unit="Pa"),
        # the optimisation
        Option(
            "method",
            "search method: the GA of Table 2, or differential evolution (the cross-check)",
            "text",
            ("ga", "de"),
        ),
        Option(
            "fitness", "fitness backend: FMU co-simulations, or the exact analytic model", "text", ("cosim", "analytic")
        ),
        Option("space", "search space of the weights: linear (the paper) or log10", "text", tuple(SPACES)),
        Option("bounds", "bounds of each e_i, eq (20)", nargs=2, metavar=("LO", "HI")),
        Option("ga_seed", "seed of the GA", "int", SEEDS, flag="--seed"),
        Option("objective", helps.OBJECTIVE, "text", tuple(OBJECTIVES)),
        Option("constraints", helps.CONSTRAINTS, "text", tuple(CONSTRAINTS)),
        Option("population_size", "individuals per generation", "int", flag="--population"),
        Option("elite_count", "elite count", "int", flag="--elite"),
        Option("crossover_fraction", "share of the children made by crossover"),
        Option("crossover_ratio", "heuristic crossover ratio"),
        Option("max_generations", "generations after the initial one", "int", flag="--generations"),
        Option("max_stall_generations", "generations of the stall test", "int", flag="--stall-generations"),
        Option("function_tolerance", "tolerance of the stall test"),
        Option("workers", "local worker processes", "int", _closed(1, MAX_WORKERS)),
        Option("scheduler", "run the evaluations on a Dask cluster", "text", metavar="tcp://HOST:PORT"),
        Option(
            "resume",
            "continue the run in DIR (its config.json defines the run and its figures; options given here are ignored)",
            "path",
            metavar="DIR",
        ),  # fmt: skip
        Option("stop_after", "stop (resumably) after generation G", "int", _closed(0, 10**9), metavar="G"),
        Option(
            "figures",
            "Figures 16-17 of the optimum: cosim co-simulates them (--report-stop-time), none leaves "
            "them out; auto: cosim with the cosim fitness, none with the analytic one (which then needs no FMUs "
            "and takes about 1.5 s). Figure 15 and the RMS table are always written",
            "text",
            ("auto", "cosim", "none"),
        ),  # fmt: skip
        Option("no_figures", "the same as --figures none", "flag"),
        Option(
            "untuned",
            "every controller with the preset's weights e1, e2, e3, not those `make tune` tuned for it "
            "(orchestrator/studies/tuned.py)",
            "flag",
        ),  # fmt: skip
        Option("no_progress", "no progress bar and generation lines", "flag"),
        # files
        Option("out", "output folder", "path"),
        Option("output", "the file to write", "path", short="-o"),
        Option(
            "readme",
            "write the table of all the states between the seastate markers of this file",
            "path",
            metavar="FILE.md",
        ),  # fmt: skip
        Option(
            "flavour",
            "standard (SSP 1.0 with each component's OSP step hint, for libcosim, Ecos and wavecat) or "
            "omsimulator (OMSimulator's system annotation, no component hints: single-rate)",
            "text",
            ("standard", "omsimulator"),
            flag="--for",
        ),  # fmt: skip
        Option("name", "modelIdentifier (default: the stem of --output)", "text"),
        Option("packed", "also the packed systems (SemiActiveCatamaran, ...)", "flag"),
        Option("junit", "write JUnit XML (one testcase per case and variable) here", "path", metavar="FILE.xml"),
        Option(
            "report",
            "write report.md, report.json and a plot per failing variable into this folder",
            "path",
            metavar="DIR",
        ),
        Option("dry_run", "say what would change and write nothing", "flag"),
        Option("json", "print one JSON object", "flag"),
        Option(
            "force",
            "write into --out even if it holds this command's results under the same names made with "
            "other settings (its manifest.json says which)",
            "flag",
        ),  # fmt: skip
    )
}
"""Every run option of the studies and the command line, by name."""

MODEL: dict[str, Option] = {
    r["name"]: Option(r["name"], r["doc"], valid=r["valid"], unit=r["unit"], metavar="X") for r in field_info()
}
"""The model's parameters (Table 1, eq 3, eqs 14-15) as options; `wavecat.params.Scenario` checks them."""


@dataclass(frozen=True)
class _SpringOption(Option):
    field: str = ""  #: the GasSpringParams field


def _spring_rows() -> dict[str, _SpringOption]:
    import dataclasses

    from wavecat.gasspring import GasSpringParams

    rows = {}
    for f in dataclasses.fields(GasSpringParams):
        name = {"R": "radius"}.get(f.name, f.name)  # --R is the LQR control weight (analyze)
        rows[name] = _SpringOption(name, f"{f.metadata['doc']} (default {f.default:g})", valid=f.metadata["valid"],
                                   unit=f.metadata["unit"], metavar="X", field=f.name)  # fmt: skip
    return rows


SPRING: dict[str, _SpringOption] = _spring_rows()
"""The gas-spring pontoon's parameters (`wavecat.gasspring.GasSpringParams`) as options: ``--radius`` is its R."""


def add(parser, *names: str, helps: Mapping[str, str] | None = None, required: Sequence[str] = (), **defaults: Any):
    """Add the options `names` and `defaults` (name=default) to `parser` (or an argument group), from their rows.

    A name in `helps` gets that help instead of its row's (the unit and the default are added); a name
    in `required` must be given. A positional row (``system``, ``cases``) has no flag. The model's and the
    pontoon's parameters (`MODEL`, `SPRING`) are accepted by name too.
    """
    helps = helps or {}
    for name in (*names, *defaults):
        row = OPTIONS.get(name) or SPRING.get(name) or MODEL[name]
        default = defaults.get(name)
        text = helps.get(name, row.help)
        if row.kind != "flag":
            unit = f" [{row.unit}]" if row.unit else ""
            shown = (" ".join(f"{v:g}" for v in default) if isinstance(default, tuple | list) and default
                     else f"{default:g}" if isinstance(default, float) else default)  # fmt: skip
            text += unit + (f" (default {shown})" if default not in (None, [], ()) else "")
            if row.valid is not None and row.kind != "sea_state":
                text += f"; {row.rule()}"
        if row.positional:
            parser.add_argument(name, help=text, type=_PARSE[row.kind], metavar=row.metavar)
            continue
        flags = [f for f in (row.short, row.option) if f]
        if name in required:
            parser.add_argument(*flags, dest=name, type=_PARSE[row.kind], required=True, metavar=row.metavar,
                                help=text)  # fmt: skip
        elif row.kind == "flag":
            parser.add_argument(*flags, dest=name, action="store_true", default=bool(default), help=text)
        elif name == "set":
            parser.add_argument(*flags, dest=name, action="append", default=[], metavar=row.metavar, help=text)
        else:
            parser.add_argument(*flags, dest=name, type=_PARSE[row.kind], default=default, nargs=row.nargs,
                                metavar=row.metavar or (None if row.kind in ("text", "path") else "X"),
                                help=text)  # fmt: skip


def check(**values: Any) -> None:
    """Check each value against its row (`Option.check`); the first invalid one raises `InvalidValue`."""
    for name, value in values.items():
        OPTIONS[name].check(value)
    if "transient" in values and "stop_time" in values:
        check_window(values["transient"], values["stop_time"])


def check_window(transient: float, stop_time: float) -> None:
    """The recorded window: ``0 <= transient < stop_time`` (`InvalidValue` of ``transient`` otherwise)."""
    OPTIONS["stop_time"].check(stop_time)
    if not 0.0 <= transient < stop_time:
        raise InvalidValue("transient", transient, f"in [0, stop_time = {stop_time!r} s)")


def check_bounds(bounds: Sequence[float]) -> None:
    """The bounds of each weight, eq (20): ``0 <= LO < HI`` finite (the weights are not negative)."""
    lo, hi = bounds
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise InvalidValue("bounds", tuple(bounds), "0 <= LO < HI, finite (the weights of eq 20 are not negative)")


def check_folder(path: Path, name: str = "out") -> None:
    """An output folder: it exists and is writable, or it can be made. Only probed: a folder tried is
    removed again, so that a command refused later leaves nothing behind. `InvalidValue` of `name`."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InvalidValue(name, path, "a folder (it exists and is not one)")
    existing = path
    while not existing.exists() and existing.parent != existing:  # the folder that would hold it
        existing = existing.parent
    if not existing.is_dir():
        raise InvalidValue(name, path, f"a folder that can be made ({existing} is not a folder)")
    if existing == path:
        if not os.access(path, os.W_OK | os.X_OK):
            raise InvalidValue(name, path, "a writable folder")
        return
    try:  # can a folder be made there? (tried and removed)
        os.rmdir(tempfile.mkdtemp(prefix=".wavecat-probe-", dir=existing))
    except OSError as exc:
        raise InvalidValue(name, path, f"a folder that can be made ({exc.strerror or exc})") from None


def describe(exc: InvalidValue) -> str:
    """An `InvalidValue` in the user's words: the row's flag, the value, the rule (``--seed -1: must be an integer
    in [0, 2147483647]``); a field no row names keeps its own message."""
    if isinstance(exc, StartValueError):
        return f"--set {exc}"
    owner = getattr(exc, "owner", None)
    if owner == "GasSpringParams":
        row = next((r for r in SPRING.values() if r.field == exc.field), None)
    else:
        row = OPTIONS.get(exc.field) or (MODEL.get(exc.field) if owner in (None, "VesselParams", "WaveParams",
                                                                          "LqrWeights") else None)  # fmt: skip
    if row is None:
        return str(exc)
    value = exc.value
    shown = " ".join(_fmt(v) for v in value) if isinstance(value, list | tuple) else _fmt(value)
    unit = f" [{exc.unit}]" if exc.unit else ""
    return f"{row.option} {shown}: must be {exc.rule}{unit}"


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)
