"""The wavecat FMUs in one table: everything that lists them reads it.

Adding an FMU is one slave script in fmus/ plus one `FmuEntry` here. The build
(`wavecat.orchestrator.fmubuild.fmu_build`), the Makefile (which asks this file for the names:
``python orchestrator/fmubuild/registry.py plain``; it imports nothing of wavecat), the test fixtures,
the shipped systems (`wavecat.orchestrator.studies.shipped_systems`) and the benchmark
(`wavecat.orchestrator.studies.bench`) take their lists from `FMUS`; the regression
cases (tests/regression, `wavecat regress`) must hold a case for each (a test checks it). The packed FMUs of
``make fmus`` (`wavecat.orchestrator.fmubuild.pack`) are in `PACKED`.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["FmuEntry", "FMUS", "PackedEntry", "PACKED", "by_component", "main"]


class FmuEntry(NamedTuple):
    """One FMU built by ``make fmus``."""

    name: str  #: modelIdentifier and file name (<name>.fmu)
    script: str  #: its pythonfmu slave script in fmus/
    component: str  #: its component name in the shipped systems
    shared: tuple[str, ...] = ()  #: modules of fmus/ its script imports beside wavecat_fmu_support (bundled too)


class PackedEntry(NamedTuple):
    """One shipped system packed into one FMU by ``make fmus`` (wavecat pack)."""

    name: str  #: modelIdentifier and file name
    system: str  #: the shipped system (orchestrator/systems/<system>.ssd)


_BODY = ("wavecat_fmu_bodies.py", "wavecat_fmu_stops.py")  #: the half and whole vessel's shared modules
_CONTROL = (*_BODY, "wavecat_fmu_vessel_lqr.py")  #: and their controllers'

FMUS: dict[str, FmuEntry] = {e.name: e for e in (
    FmuEntry("WaveSource", "wavecat_fmu_wave_source.py", "wave"),
    FmuEntry("PontoonGasSpring", "wavecat_fmu_pontoon.py", "pontoon"),
    FmuEntry("VesselPlant", "wavecat_fmu_vessel.py", "vessel", ("wavecat_fmu_stops.py",)),
    FmuEntry("LqrController", "wavecat_fmu_lqr.py", "controller"),
    FmuEntry("ComfortMeter", "wavecat_fmu_comfort.py", "comfort"),
    FmuEntry("CraftSensors", "wavecat_fmu_sensors.py", "sensors"),
    FmuEntry("HalfVesselPlant", "wavecat_fmu_half_vessel.py", "half_vessel", _BODY),
    FmuEntry("WholeVesselPlant", "wavecat_fmu_whole_vessel.py", "whole_vessel", _BODY),
    FmuEntry("HalfVesselLqr", "wavecat_fmu_half_lqr.py", "half_controller", _CONTROL),
    FmuEntry("WholeVesselLqr", "wavecat_fmu_whole_lqr.py", "whole_controller", _CONTROL),
)}  # fmt: skip

PACKED: dict[str, PackedEntry] = {e.name: e for e in (
    PackedEntry("SemiActiveCatamaran", "semi_active"),
    PackedEntry("PassiveCatamaran", "passive"),
    PackedEntry("WholeVesselCatamaran", "whole_semi_active"),
    PackedEntry("LqgCatamaran", "semi_active_output"),
    PackedEntry("WholeLqgCatamaran", "whole_semi_active_strut_output"),
)}  # fmt: skip


def by_component(component: str) -> FmuEntry:
    """The FMU that plays `component` in the shipped systems."""
    for entry in FMUS.values():
        if entry.component == component:
            return entry
    raise KeyError(f"no FMU plays the component {component!r}: components {[e.component for e in FMUS.values()]}")


def main(argv: list[str] | None = None) -> int:
    """``python orchestrator/fmubuild/registry.py [plain|packed]``: the names, one line (the Makefile reads them).

    It imports nothing of wavecat, so that the Makefile can ask before the venv exists.
    """
    import sys

    which = (sys.argv[1:] if argv is None else argv) or ["plain", "packed"]
    if not set(which) <= {"plain", "packed"}:
        print(f"usage: registry.py [plain] [packed]; got {' '.join(which)}", file=sys.stderr)
        return 2
    names = [*(FMUS if "plain" in which else ()), *(PACKED if "packed" in which else ())]
    print(" ".join(names))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
