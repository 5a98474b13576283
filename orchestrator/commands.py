"""The commands of ``wavecat``: each one's entry point in `wavecat.orchestrator.studies`, its help and the options it
takes (`Command`), in one table (`commands`). `wavecat.orchestrator.cli` builds the parser from it."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

__all__ = ["CLI_ONLY", "GROUPS", "Command", "Table", "commands", "expand"]


@dataclass(frozen=True)
class Command:
    """One command: where it runs (`entry`, a study's entry point) and the options it takes.

    `options` are row names of `studies.options`, whose defaults are the entry point's own (its signature,
    and for what its ``**settings`` take, the fields of the dataclasses `also` names): the command line
    restates none. `groups` are titled argument groups of further options; `helps` replaces a row's help
    for this command; `required` options must be given; `extra(args)` adds keywords that are not options
    one by one (``optimize``'s progress, from ``--no-progress`` and ``-q``). An option the entry point
    does not take is the command line's own (``--json``, ``--force``: printing, the manifest): off unless
    given, and not passed.
    """

    name: str
    entry: str  #: "module:function" in wavecat.orchestrator.studies
    help: str
    description: str
    options: tuple[str, ...] = ()
    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
    helps: dict[str, str] = field(default_factory=dict)
    required: tuple[str, ...] = ()
    extra: Callable[[argparse.Namespace], dict[str, Any]] | None = None
    also: tuple[str, ...] = ()  #: "module:Class" dataclasses whose field defaults the entry's **settings take

    def function(self) -> Callable[..., Any]:
        import importlib

        module, _, function = self.entry.partition(":")
        return getattr(importlib.import_module(f"wavecat.orchestrator.studies.{module}"), function)

    def _parameters(self) -> tuple[dict[str, Any], bool]:
        """The entry point's keyword defaults (`inspect.signature`, None for a required one) and whether it takes
        ``**settings``."""
        import inspect

        params = inspect.signature(self.function()).parameters.values()
        named = {p.name: None if p.default is p.empty else p.default for p in params if p.kind != p.VAR_KEYWORD}
        return named, any(p.kind == p.VAR_KEYWORD for p in params)

    def defaults(self) -> dict[str, Any]:
        """Every option's default: the entry point's (`also` for its ``**settings``); None where it has none (a
        parameter of the model: the preset's value); False for an option of the command line's own."""
        import dataclasses
        import importlib

        named, _ = self._parameters()
        for where in self.also:
            module, _, cls = where.partition(":")
            kind = getattr(importlib.import_module(f"wavecat.{module}"), cls)
            named |= {f.name: f.default for f in dataclasses.fields(kind) if f.name not in named}
        return {n: named.get(n, False if n in CLI_ONLY else None) for n in self.names()}

    def names(self) -> list[str]:
        """The options, a parameter table's (`Table`) expanded into its rows."""
        return expand((*self.options, *(n for g in self.groups.values() for n in g)))

    def takes(self) -> list[str]:
        """The options passed to the entry point: its parameters, and for its ``**settings`` every other option
        that is not the command line's own."""
        named, more = self._parameters()
        return [n for n in self.names() if n in named or (more and n not in CLI_ONLY)]

    def run(self, kwargs: dict[str, Any]):
        return self.function()(**kwargs)


CLI_ONLY = ("json", "force", "no_figures", "no_progress")
"""The options of the command line alone, where an entry point does not take them (all flags)."""


class Table(NamedTuple):
    """The options of a parameter table of `studies.options` (``MODEL``, ``SPRING``), each unset the preset's
    value: its rows are read when the command's parser is built (``wavecat --help`` reads no table)."""

    table: str
    skip: tuple[str, ...] = ()

    def names(self) -> tuple[str, ...]:
        from .studies import options

        return tuple(n for n in getattr(options, self.table) if n not in self.skip)


def expand(options) -> list[str]:
    """Option names, each `Table` among them expanded into its rows."""
    return [n for o in options for n in (o.names() if isinstance(o, Table) else (o,))]


def _optimize_extra(args: argparse.Namespace) -> dict[str, Any]:
    figures = "none" if args.no_figures else args.figures
    return {"figures": figures, "progress": not (args.no_progress or args.quiet)}


def _echo(args: argparse.Namespace) -> dict[str, Any]:
    """``regress``: a line per case as it ends, on stdout (on stderr with --json: stdout holds the JSON)."""
    from .studies.regress import to_stderr

    return {"echo": to_stderr} if args.json else {}


def commands() -> list[Command]:
    """Every command, in the order of ``wavecat --help``."""
    model, spring = Table("MODEL"), Table("SPRING")
    run = ("set", "schedule", "out", "json")
    return [
        Command("analyze", "analyze:run_analyze", "exact stationary RMS, passive vs LQR (section 5)",
                "Exact (Lyapunov) stationary RMS of the passive and the LQR-controlled suspension, the reductions "
                "and the GA fitness (19).", ("preset", model, "json")),
        Command("kp-sweep", "analyze:run_kp_sweep", "Figure 3: passive RMS vs pontoon stiffness (PNG + CSV)",
                "Passive (U = 0) RMS of zs'', zs-zu, zu-w and of the dynamic pontoon force kp (zu-w) against the "
                "pontoon stiffness kp.", ("preset", Table("MODEL", ("kp",)), "kp_min", "kp_max", "points", "out",
                                          "json", "force")),
        Command("simulate", "system_commands:run_simulate", "co-simulate an SSP system of FMUs (multi-rate)",
                "Co-simulate an SSP 1.0 system (.ssd or .ssp) with the multi-rate master; writes the recorded outputs "
                "as CSV (fmpy's format).", ("system", "stop_time", "output_interval", *run, "force"),
                helps={"stop_time": "stop time (default: the system's)", "output_interval": "recording interval "
                       "(default: the base step)"}),
        Command("export", "system_commands:run_export",
                "write a system as one self-contained .ssp (SSP 1.0 archive with its FMUs)",
                "Write an SSP system as a self-contained .ssp: SystemStructure.ssd with every component's source in "
                "resources/ and its type, the parameter bindings inline, the OSP step-size annotations and the "
                "default experiment, and the FMUs. SYSTEM is a file (.ssd, .ssp, a folder) or a shipped system's name "
                "(any of orchestrator/systems/, e.g. semi_active or whole_semi_active_comfort; an unknown name lists "
                "them; needs make fmus). --for omsimulator writes no String parameter (OMSimulator 3.0 passes none) "
                "and says which it leaves out.", ("system", "output", "flavour"),
                helps={"output": "the .ssp to write (default results/<name>.ssp)"}),
        Command("pack", "system_commands:run_pack",
                "build one FMI 2.0 Co-Simulation FMU from a whole system (the closed loop as one FMU)",
                "Build one FMU from an SSP system: inside, the multi-rate master runs the member FMUs with their own "
                "step sizes (the String parameter schedule, zero-delay by default); outside, every member parameter "
                "and output as component.variable, the undriven member inputs as inputs, and the system's default "
                "experiment. SYSTEM is a file (.ssd, .ssp, a folder) or a shipped system's name. From an installed "
                "wheel it needs nothing more (the native layer comes precompiled); from a checkout or an sdist "
                "without its build, gcc and the Python headers (as make fmus).",
                ("system", "output", "name", "schedule"), required=("output",),
                helps={"output": "the .fmu to write", "schedule": "start value of the schedule parameter"}),
        Command("compare", "compare:run_compare", "passive vs semi-active co-simulation on the same wave (Figures "
                "16-17)", "Co-simulate passive.ssd and semi_active.ssd with a preset's parameters and the same wave "
                "seed; print the RMS table and reductions beside the exact predictions; write JSON, CSV and Figures "
                "16-17 (PNG).", ("preset", "vessel", "feedback", "force_at", "strut_actuator", "systems", "stop_time",
                                 "transient", "seed", "workers", *run, "force"),
                helps={"seed": "wave seed (default: the systems')", "systems": "folder with passive.ssd, "
                       "semi_active.ssd (half and whole: <vessel>_passive.ssd, <vessel>_semi_active.ssd; default: "
                       "the shipped ones)"}),
        Command("systems", "system_commands:run_systems", "list the shipped systems (the names a SYSTEM may be)",
                "The shipped systems of orchestrator/systems/, one row each: the vessel (quarter, half, whole), the "
                "controller (passive, or the LQR's step, what it feeds back and where its force acts), the sea and "
                "whether a ComfortMeter measures the crew's comfort. Any of them is a SYSTEM of simulate, export and "
                "pack.", ("json",)),
        Command("fmus", "system_commands:run_fmus", "print the folder of this installation's FMUs (built on first use)",
                'Print the folder that holds the FMUs the commands use, for other tools (fmpy simulate '
                '"$(wavecat fmus)/VesselPlant.fmu"): $WAVECAT_FMU_DIR if set; in a source checkout its build/fmus '
                "(make fmus); from an installed package a per-user cache, built on first use (WAVECAT_CACHE moves "
                "it).", ("packed",)),
        Command("optimize", "optimize_report:run_optimize_study", "tune the LQR weights e1, e2, e3 with the GA of "
                "section 4.3 (Figures 15-17)", "Genetic algorithm (MATLAB ga semantics, Table 2 defaults) or "
                "differential evolution over the LQR weights; each fitness evaluation is a co-simulation of the FMUs "
                "(or the exact analytic model). Writes convergence (Figure 15), the RMS table, Figures 16-17, logs and "
                "a checkpoint per generation to --out.",
                groups={
                    "method": ("method", "fitness", "preset", "space", "bounds", "ga_seed", "objective", "constraints",
                               "sea_state", "speed_kn", "heading", "vessel", "feedback", "force_at", "strut_actuator"),
                    "GA options (Table 2)": ("population_size", "elite_count", "crossover_fraction", "crossover_ratio",
                                             "max_generations", "max_stall_generations", "function_tolerance"),
                    "co-simulation fitness": ("systems", "stop_time", "transient", "base_step", "controller_step",
                                              "wave_seed", "schedule", "timeout", "set"),
                    "execution and output": ("workers", "scheduler", "out", "force", "resume", "stop_after",
                                             "report_stop_time", "figures", "no_figures", "no_progress", "json"),
                },
                helps={"stop_time": "per candidate", "timeout": "per candidate", "force": "discard a run already in "
                       "--out", "speed_kn": "with --sea-state: full-scale speed", "heading": "with --sea-state: "
                       "heading, degrees or name", "schedule": "zero-delay or jacobi", "set": "start value for the "
                       "co-simulated systems (repeatable), e.g. pontoon.mode=gas pontoon.actuator=pneumatic "
                       "pontoon.valve_conductance=3e-7"},
                extra=_optimize_extra, also=("ga:GaOptions", "orchestrator.studies.cosim_fitness:CosimSettings")),
        Command("pontoon curves", "curves:run_pontoon_curves", "Figure 8 (F, k vs x) and Figure 12 (k vs p0) as PNG + "
                "CSV", "Force and stiffness vs compression (Figure 8) and stiffness vs initial pressure (Figure 12). "
                "--json prints F and k at 5, 10, 20, 40 and 60 mm.",
                (spring, "geometry", "load", "out", "json", "force")),
        Command("pontoon compare", "curves:run_pontoon_compare", "model vs a measured compression test (Figure 11)",
                "Maximum absolute and relative error of the model force against a compression test: a CSV with "
                "columns compression [mm] and force [N].", ("measured", spring, "geometry", "out", "json",
                                                             "force"), required=("measured",)),
        Command("pontoon lag-study", "lag:run_lag_study", "RMS reductions vs the pneumatic valve's flow capacity "
                "(Figure 13)", "Co-simulate passive and LQR with the ideal actuator and the pneumatic actuator at "
                "several valve conductances, on one wave; table, CSV, JSON and a plot.",
                ("preset", "mode", "conductances", "weights", "deadband", "stop_time", "seed", "vessel", "systems",
                 "workers", "out", "json", "force")),
        Command("seastate", "seastate:run_seastate", "passive vs LQR in an irregular sea: plain RMS, ISO 2631-1 "
                "comfort, motion sickness, time in the air", "Co-simulate the comfort systems (wave, pontoon, vessel, "
                "controller, ComfortMeter FMUs) in a sea state met at a speed and heading (full scale, Froude-scaled "
                "to the model): passive, the paper's LQR and the GA optimum, on one wave record; table, CSV, JSON and "
                "plots. --preset wamv-12m: a 12 m WAM-V-class craft at full scale (docs/seas.md).",
                ("preset", "state", "speed_kn", "headings", "scale", "stop_time", "transient", "seed", "systems", "out",
                 "water", "operability", "criterion", "vessel", "workers", "stops", "feedback", "force_at",
                 "strut_actuator", "force_limit", "json", "readme", "force"),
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
                ("preset", "state", "speed_kn", "heading", "water", "force_limit", "stop_time", "transient", "seed",
                 "systems", "untuned", "operability", "workers", "vessel", "out", "readme", "json", "force"),
                helps={"readme": "write the table between the actuator markers of this file",
                       "force_limit": "the actuator clips the controller's force at this share of the weight on the "
                       "pontoon"}),
        Command("regress check", "regress:run_check", "compare every case of a folder with its reference: exact, "
                "funnel or statistic rules; JUnit XML and a report with plots", "Run each case of CASES (a folder "
                "of <Name>/ in the FMI Cross-Check layout with a <Name>_case.toml: docs/regression.md) in its own "
                "process, compare each variable with <Name>_ref.csv by its rule, and print a line per case. Exit 0 "
                "when all pass, 1 when any fails (or does not run, or outlives its timeout), 2 for a malformed case "
                "(one line naming the file and the line).", ("cases", "only", "fmus", "workers", "junit", "report",
                                                             "json"),
                helps={"workers": "cases run at once, each in its own process"}, extra=_echo),
        Command("regress update", "regress:run_update", "recompute the cases and rewrite their references (after "
                "saying what changes)", "Run each case of CASES and rewrite its <Name>_ref.csv; first print, per "
                "case, whether its reference is new, unchanged (byte for byte) or changed (how many variables, the "
                "worst change and where). --dry-run writes nothing; a case that does not run keeps its reference.",
                ("cases", "only", "fmus", "workers", "dry_run", "json"),
                helps={"workers": "cases run at once, each in its own process"}, extra=_echo),
    ]  # fmt: skip


GROUPS = {
    "pontoon": ("the gas-spring pontoon of section 3: curves (Figures 8, 12), compression-test comparison (Figure 11)",
                "Force and stiffness of the inflatable pontoon as a gas spring, eqs (5)-(13)."),
    "regress": ("co-simulation regression of any FMU or system against references, for CI (docs/regression.md)",
                "Regression cases in the FMI Cross-Check layout with a small TOML file each: check them against "
                "their references (exact, funnel or statistic rules; JUnit XML; a report with plots), or update "
                "the references."),
}  # fmt: skip
