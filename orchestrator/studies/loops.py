"""The pair every study compares: the passive and the semi-active system, read once.

`LoopPair` holds the two `System` objects (``passive.ssd`` and ``semi_active.ssd`` of a folder,
optionally retimed), turns a `Scenario` into each one's start values (the one place that does,
over `wavecat.orchestrator.studies.shipped_systems.start_values`), and gives the exact stationary
RMS that their co-simulations converge to (`wavecat.sampled.stationary_pair` at the pair's steps).
`compare`, the GA's co-simulated fitness, the lag study and the bench all use it.

The pair knows its components by their roles (`wavecat.orchestrator.studies.roles`), not by their
names: the quarter, half and whole vessel's shipped pairs and a user's own systems alike.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any, NamedTuple

from wavecat.analysis import RmsResult
from wavecat.lqg_loop import EstimatedLoop
from wavecat.params import Scenario
from wavecat.sampled import CoupledLoop, stationary_pair
from wavecat.vessel_analysis import eq3_rms, group_rms, mimo_lqr
from wavecat.vessels import Layout, Point, VesselModel
from wavecat.waves import WaveModel

from ..cosim import System, SystemDescriptionError, retime
from ..fmubuild import SYSTEMS_DIR, read_installed
from ..fmubuild.registry import FMUS
from .roles import Roles, roles_of, vessel_parameters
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

    def roles(self, controlled: bool = True) -> Roles:
        """The roles of one system's components (`roles_of`)."""
        return roles_of(self.system(controlled))

    @property
    def kind(self) -> str:
        """The vessel of section 2.1 the pair holds: quarter, half or whole."""
        return self.roles().kind

    @property
    def base_step(self) -> float:
        return self.passive.base_step

    @property
    def feedback(self) -> str:
        """What the controller feeds back: ``state`` or ``output`` (its bound `feedback`; the FMU's default: state)."""
        return str(self.controlled.components[self.roles().controller].parameters.get("feedback", "state"))

    @property
    def own_controller(self) -> bool:
        """Whether the controller is one of wavecat's (LqrController, the half and whole vessel's LQR): its LQR is the
        one the exact loops model. A user's controller FMU (`shipped_systems.with_controller`) is not."""
        return self.controller_name in FMUS

    @property
    def controller_name(self) -> str:
        """The controller FMU's modelIdentifier (LqrController for wavecat's quarter vessel)."""
        md = self.controlled.components[self.roles().controller].model_description
        return md.coSimulation.modelIdentifier if md is not None and md.coSimulation is not None else "?"

    @property
    def force_at(self) -> str:
        """Where the controller's force acts: ``pontoon`` or ``strut`` (`Roles.force_at`: what its U_cmd drives)."""
        return self.roles().force_at

    @property
    def decimation(self) -> int:
        """The controller's step in base steps."""
        return self.controlled.components[self.roles().controller].decimation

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

        `overrides` are keyed by components or by role names (`Roles.players`: ``pontoon`` is every end's
        pontoon). Values of a role the system does not play (the controller, for the passive one) and of a
        component only the other system has are left out; a name neither system knows raises `InvalidValue`.
        """
        roles = self.roles(controlled)
        shipped = start_values(scenario, controlled=controlled, seed=seed, sea=sea, kind=roles.kind,
                               feedback=self.feedback if controlled else "state",
                               force_at=self.force_at if controlled else "pontoon")  # fmt: skip
        values = {}
        for role, vals in shipped.items():  # the shipped systems' names are roles: this pair's components play them
            comp = roles.component(role)
            if comp is not None:
                values[comp] = vals
        if controlled and not self.own_controller:  # a user's controller: the scenario's values it declares, only
            md = self.controlled.components[roles.controller].model_description
            declared = {v.name for v in md.modelVariables}
            values[roles.controller] = {k: v for k, v in values.get(roles.controller, {}).items() if k in declared}
        if controlled and self.feedback == "output":  # the filter and the sensors at this pair's controller step
            for comp in (roles.controller, *(roles.sensors or {}).values()):
                if comp is not None:
                    values.setdefault(comp, {})["sample_period"] = self.base_step * self.decimation
        known = {**self.controlled.components, **self.passive.components}
        here = self.system(controlled).components
        for comp, vals in roles.expand(overrides or {}, known).items():
            if comp in here:
                values.setdefault(comp, {}).update(vals)
        return values

    def exact(self, scenario: Scenario, schedule: str = "zero-delay") -> tuple[RmsResult, RmsResult] | None:
        """Exact stationary RMS (passive, controlled) of the two co-simulated loops at the pair's steps: the quarter
        vessel's (`wavecat.sampled`); None for the half and whole vessel (their sampled loops are not modelled:
        `continuous` is their prediction)."""
        if self.kind != "quarter" or not self.own_controller:  # a user's controller's loop is not modelled
            return None
        if self.feedback == "output":  # the LQG loop (wavecat.lqg_loop) models no sensor stage under jacobi
            if schedule != "zero-delay":
                return None
            passive = CoupledLoop(scenario, self.base_step, 1, schedule, controlled=False).stationary_rms()
            return passive, EstimatedLoop(scenario, self.base_step, self.decimation, schedule,
                                          force_at=self.force_at).stationary_rms()  # fmt: skip
        if self.force_at == "strut" and schedule != "zero-delay":
            return None  # the strut's loop is modelled under zero-delay (wavecat.sampled)
        return stationary_pair(scenario, self.base_step, self.decimation, schedule, self.force_at)

    def vessel_model(self, scenario: Scenario) -> VesselModel:
        """The pair's vessel: Table 1 of `scenario`, the layout and the named points its vessel component has (bound,
        or the FMU's)."""
        roles = self.roles()
        bound = vessel_parameters(self.controlled, roles)
        layout = {f.name: float(bound[f.name]) for f in dataclasses.fields(Layout) if f.name in bound}
        points = [Point(n, float(bound[f"{n}_x"]), float(bound.get(f"{n}_y", 0.0))) for n in ("bow", "seat")
                  if f"{n}_x" in bound]  # fmt: skip
        return VesselModel(roles.kind, scenario.vessel, Layout(**layout), tuple(points))

    def continuous(self, scenario: Scenario) -> tuple[RmsResult, RmsResult]:
        """The stationary RMS (passive, controlled) of the continuous loop under eq (3) met by every end with its
        delay (`wavecat.vessel_analysis.eq3_rms`; the quarter vessel: eq 4's Lyapunov RMS), the groups' as
        `roles.loop_rms` forms them: the MIMO LQR on the state with its forces where the pair's act (with output
        feedback, what the LQG would give if it knew the state)."""
        model = self.vessel_model(scenario)
        return tuple(group_rms(model, rms) for rms in self.continuous_outputs(scenario))

    def continuous_outputs(self, scenario: Scenario) -> tuple[dict[str, float], dict[str, float]]:
        """`continuous`'s RMS of every output of the vessel (`wavecat.vessels.VesselModel.outputs`: the named
        points' ``acc_<point>`` among them), passive and controlled."""
        model = self.vessel_model(scenario)
        K = mimo_lqr(model, scenario.weights, scenario.wave, self.force_at).K
        return tuple(eq3_rms(model, scenario.wave, k, force_at=self.force_at) for k in (None, K))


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
    passive, controlled = (read_installed(d / f"{n}.ssd") for n in names)
    roles = roles_of(controlled)
    controller = roles.controller
    if controller is None:
        raise SystemDescriptionError(d / f"{names[1]}.ssd", "System", "has no controller (no component drives the "
                                     "pontoons' U_cmd)")  # fmt: skip
    roles_of(passive)  # a passive system must have a vessel and its ends too
    if base_step is not None:
        if controller_step is None:
            controller_step = controlled.components[controller].step
        sampled = (controller, *(roles.sensors or {}).values())  # the sensors sample at the controller's rate
        steps = {c: (controller_step if c in sampled else base_step) for c in controlled.components}
        passive = retime(passive, base_step, {c: base_step for c in passive.components})
        controlled = retime(controlled, base_step, steps)
    if passive.base_step != controlled.base_step:
        raise SystemDescriptionError(d / f"{names[0]}.ssd", "osp:FixedStepAlgorithm",
                                     f"base step {passive.base_step:g} s differs from {names[1]}.ssd's "
                                     f"{controlled.base_step:g} s")  # fmt: skip
    return LoopPair(passive, controlled)
