"""The shipped systems (orchestrator/systems/*.ssd), generated from the scenario presets.

- ``passive.ssd``: wave -> pontoon -> vessel (the passive suspension, U = 0).
- ``semi_active.ssd``: wave -> pontoon -> vessel -> controller -> pontoon. The vessel, the pontoon
  and the wave run at 1 ms and the LQR controller at 10 ms: the mechanical modes (2.5 and 6.5 Hz)
  need a fine step for an explicit force coupling, and a semi-active valve controller samples far
  slower than that. 10 ms is 15 samples per period of the fastest closed-loop mode.
- ``semi_active_single_rate.ssd``: the same with the controller at 1 ms.

Parameter values come from a preset (default `paper-as-printed`); FMU sources are relative to the
files (``../../build/fmus/<Name>.fmu``, built by ``make fmus``). ``python -m
wavecat.orchestrator.cosim.shipped_systems`` rewrites them; a test checks that the shipped files are current.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from wavecat.params import Scenario
from wavecat.presets import PRESETS

from .registry import by_component
from .ssp import write_ssd

__all__ = ["SYSTEMS_DIR", "BASE_STEP", "CONTROLLER_STEP", "WAVE_SEED", "components", "start_values", "connections",
           "write_systems"]  # fmt: skip

SYSTEMS_DIR = Path(__file__).resolve().parents[1] / "systems"
FMU_PREFIX = "../../build/fmus"
BASE_STEP = 0.001
CONTROLLER_STEP = 0.01
STOP_TIME = 60.0
WAVE_SEED = 1


def _source(fmu_prefix: str, component: str) -> str:
    return f"{fmu_prefix}/{by_component(component).name}.fmu"


def components(
    scenario: Scenario, controller_step: float | None, fmu_prefix: str = FMU_PREFIX
) -> list[tuple[str, str, float, dict]]:
    """(name, source, step, parameters) of the system; no controller when controller_step is None."""
    v, w, e = scenario.vessel, scenario.wave, scenario.weights
    comps = [
        ("wave", _source(fmu_prefix, "wave"), BASE_STEP, {"f0": w.f0, "G0": w.G0, "v": w.v, "seed": WAVE_SEED}),
        ("pontoon", _source(fmu_prefix, "pontoon"), BASE_STEP, {"kp": v.kp}),
        (
            "vessel",
            _source(fmu_prefix, "vessel"),
            BASE_STEP,
            {"ms": v.ms, "mu": v.mu, "ks": v.ks, "bs": v.bs, "zs_start": 0.0},
        ),  # fmt: skip
    ]
    if controller_step is not None:
        design = {"e1": e.e1, "e2": e.e2, "e3": e.e3, "R": e.R, "ms": v.ms, "mu": v.mu, "ks": v.ks, "bs": v.bs,
                  "kp": v.kp, "f0": w.f0}  # fmt: skip
        comps.append(("controller", _source(fmu_prefix, "controller"), controller_step, design))
    return comps


def start_values(scenario: Scenario, *, controlled: bool, seed: int = WAVE_SEED) -> dict[str, dict[str, Any]]:
    """{component: {variable: value}} of `scenario` for the shipped systems, the wave FMU seeded with `seed`.

    The one map from the physics' parameters to the FMUs' start values: the same values that
    `components` writes into the .ssd files, for a scenario given at run time. No controller
    when not `controlled`.
    """
    values = {c: dict(p) for c, _, _, p in components(scenario, CONTROLLER_STEP if controlled else None)}
    values["wave"]["seed"] = int(seed)
    return values


def connections(controlled: bool) -> list[tuple[str, str, str, str]]:
    """(start, output, end, input) of the system."""
    cons = [
        ("wave", "w", "pontoon", "w"),
        ("vessel", "zu", "pontoon", "zu"),
        ("pontoon", "F", "vessel", "F"),
        ("pontoon", "stiffness", "vessel", "stiffness"),  # implicit contact (docs/coupling.md)
    ]
    if controlled:
        cons += [("vessel", s, "controller", s) for s in ("zs_dot", "zu_dot", "zs", "zu")]
        cons += [("wave", "w", "controller", "w"), ("controller", "U_cmd", "pontoon", "U_cmd")]
    return cons


SPECS = {"passive": (None, False), "semi_active": (CONTROLLER_STEP, True), "semi_active_single_rate": (BASE_STEP, True)}
"""System name -> (controller step or None, controlled)."""


def write_systems(
    directory: Path = SYSTEMS_DIR, preset: str = "paper-as-printed", fmu_prefix: str = FMU_PREFIX
) -> list[Path]:
    """Write the three shipped systems for `preset` into `directory` (FMU sources under fmu_prefix)."""
    sc = PRESETS[preset]
    directory.mkdir(parents=True, exist_ok=True)
    return [
        write_ssd(
            directory / f"{name}.ssd", name, components(sc, step, fmu_prefix), connections(ctrl), BASE_STEP, STOP_TIME
        )  # fmt: skip
        for name, (step, ctrl) in SPECS.items()
    ]


if __name__ == "__main__":
    for p in write_systems():
        print(f"wrote {p}")
