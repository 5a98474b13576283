"""The pair every study compares: the passive and the semi-active system, read once.

`LoopPair` holds the two `System` objects (``passive.ssd`` and ``semi_active.ssd`` of a folder,
optionally retimed), turns a `Scenario` into each one's start values (the one place that does,
over `wavecat.orchestrator.studies.shipped_systems.start_values`), and gives the exact stationary
RMS that their co-simulations converge to (`wavecat.sampled.stationary_pair` at the pair's steps).
`compare`, the GA's co-simulated fitness, the lag study and the bench all use it.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, NamedTuple

from wavecat.analysis import RmsResult
from wavecat.params import Scenario
from wavecat.sampled import stationary_pair
from wavecat.waves import WaveModel

from ..build import SYSTEMS_DIR
from ..cosim import System, SystemDescriptionError, read_system, retime
from .shipped_systems import WAVE_SEED, start_values

__all__ = ["LoopPair"]


class LoopPair(NamedTuple):
    """The passive and the semi-active (controlled) system of a study."""

    passive: System
    controlled: System

    @classmethod
    def read(
        cls,
        folder: Path | str = SYSTEMS_DIR,
        *,
        base_step: float | None = None,
        controller_step: float | None = None,
        names: tuple[str, str] = ("passive", "semi_active"),
    ) -> LoopPair:
        """``passive.ssd`` and ``semi_active.ssd`` (or the two `names`) of `folder`, each read once per process.

        With `base_step` (and `controller_step`, default: the file's), every component but the
        controller steps at `base_step` and the controller at `controller_step`.

        Raises
        ------
        SystemDescriptionError
            A file that cannot be simulated, or a semi-active system without a ``controller``.
        """
        d = Path(folder).resolve()
        stamps = tuple(_stamp(d / f"{n}.ssd") for n in names)  # a rewritten file is read again
        return _read(str(d), names, stamps, base_step, controller_step)

    def system(self, controlled: bool) -> System:
        return self.controlled if controlled else self.passive

    @property
    def base_step(self) -> float:
        return self.passive.base_step

    @property
    def decimation(self) -> int:
        """The controller's step in base steps."""
        return self.controlled.components["controller"].decimation

    def start_values(
        self,
        scenario: Scenario,
        controlled: bool,
        *,
        seed: int = WAVE_SEED,
        overrides: dict[str, dict[str, Any]] | None = None,
        sea: WaveModel | None = None,
    ) -> dict[str, dict[str, Any]]:
        """The scenario's start values for one system (its wave: `sea`, default eq 3), then `overrides`.

        Values and overrides of a component the system does not have (the controller, for the
        passive one) are left out.
        """
        components = self.system(controlled).components
        values = {c: v for c, v in start_values(scenario, controlled=controlled, seed=seed, sea=sea).items()
                  if c in components}  # fmt: skip
        for comp, vals in (overrides or {}).items():
            if comp in components:
                values.setdefault(comp, {}).update(vals)
        return values

    def exact(self, scenario: Scenario, schedule: str = "zero-delay") -> tuple[RmsResult, RmsResult]:
        """Exact stationary RMS (passive, controlled) of the two co-simulated loops at the pair's steps."""
        return stationary_pair(scenario, self.base_step, self.decimation, schedule)


def _stamp(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except OSError:
        return None  # read_system says what is wrong
    return st.st_mtime_ns, st.st_size


@functools.lru_cache(maxsize=16)
def _read(folder: str, names: tuple[str, str], stamps: tuple, base_step: float | None,
          controller_step: float | None) -> LoopPair:  # fmt: skip
    d = Path(folder)
    passive, controlled = (read_system(d / f"{n}.ssd") for n in names)
    if "controller" not in controlled.components:
        raise SystemDescriptionError(d / f"{names[1]}.ssd", "System", "has no component named 'controller'")
    if base_step is not None:
        if controller_step is None:
            controller_step = controlled.components["controller"].step
        steps = {c: (controller_step if c == "controller" else base_step) for c in controlled.components}
        passive = retime(passive, base_step, {c: base_step for c in passive.components})
        controlled = retime(controlled, base_step, steps)
    if passive.base_step != controlled.base_step:
        raise SystemDescriptionError(d / f"{names[0]}.ssd", "osp:FixedStepAlgorithm",
                                     f"base step {passive.base_step:g} s differs from {names[1]}.ssd's "
                                     f"{controlled.base_step:g} s")  # fmt: skip
    return LoopPair(passive, controlled)
