"""What a regression case is, once read and checked (`cases.read_cases`): its target, the rule of each variable,
and the case itself."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_TIMEOUT", "EXACT_ABS_TOL", "Case", "Rule", "Target"]

DEFAULT_TIMEOUT = 600.0
"""A case's wall-clock limit unless its file sets ``timeout`` [s]."""
EXACT_ABS_TOL = 1e-12  #: the exact rule's absolute tolerance unless the case sets abs_tol


@dataclass(frozen=True)
class Rule:
    """How one variable is compared with its reference.

    ``kind`` is ``exact`` (every sample within ``rel_tol * range(y_ref) + abs_tol`` on the same
    time grid), ``funnel`` (pyfunnel's tube, tolerances in time and value: ``atolx``... ``rtoly``)
    or ``statistic`` (each of `statistics` over `window` within ``rel_tol * RMS(y_ref) + abs_tol``).
    """

    kind: str = "exact"
    tol: dict[str, float] = field(default_factory=dict)  #: rel_tol, abs_tol, atolx, ... as given
    statistics: tuple[str, ...] = ()
    window: tuple[float, float] | None = None

    def describe(self) -> str:
        parts = [f"{k} {v:g}" for k, v in self.tol.items()]
        if self.statistics:
            parts.insert(0, "/".join(self.statistics))
        if self.window:
            parts.append(f"over [{self.window[0]:g}, {self.window[1]:g}] s")
        return f"{self.kind} ({', '.join(parts)})" if parts else self.kind


@dataclass(frozen=True)
class Case:
    """One case, read and checked (`read_cases`)."""

    name: str
    folder: Path
    target: Target
    variables: tuple[str, ...]
    start_time: float
    stop_time: float
    output_interval: float  #: the .opt StepSize: the recording grid
    rel_tol: float  #: the .opt RelTol
    rules: dict[str, Rule]  #: by variable
    start_values: dict[str, Any] = field(default_factory=dict)  #: FMU: {var: value}; system: {comp: {var: text}}
    schedule: str = "zero-delay"
    base_step: float | None = None
    steps: dict[str, float] = field(default_factory=dict)
    step_size: float | None = None  #: FMU: the communication step (default: StepSize)
    timeout: float = DEFAULT_TIMEOUT
    inputs: Path | None = None
    description: str = ""
    fmus: Path | None = None  #: --fmus: a shipped system's components taken from here where present

    @property
    def file(self) -> Path:
        return self.folder / f"{self.name}_case.toml"

    @property
    def reference(self) -> Path:
        return self.folder / f"{self.name}_ref.csv"

    @property
    def opt(self) -> Path:
        return self.folder / f"{self.name}_ref.opt"

    def spec(self) -> dict[str, Any]:
        """What a worker process needs to run the case (JSON-ready)."""
        return {
            "name": self.name,
            "kind": self.target.kind,
            "path": str(self.target.path),
            "variables": list(self.variables),
            "start_time": self.start_time,
            "stop_time": self.stop_time,
            "output_interval": self.output_interval,
            "start_values": self.start_values,
            "schedule": self.schedule,
            "base_step": self.base_step,
            "steps": self.steps,
            "step_size": self.step_size,
            "inputs": str(self.inputs) if self.inputs else None,
            "fmus": str(self.fmus) if self.fmus else None,
        }


@dataclass(frozen=True)
class Target:
    """What a case runs: an FMU (fmpy) or a system (the orchestrator's master)."""

    kind: str  #: "fmu" or "system"
    path: Path  #: the .fmu, or the .ssd / .ssp / folder
    text: str  #: as the case file names it
