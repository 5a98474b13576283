"""wavecat.orchestrator.fmubuild: the FMUs: their registry, their build, packing a system into one FMU, the
runtime-inside build, and where an installation keeps them. It uses the engine (`wavecat.orchestrator.cosim`)
through its public API; the engine never imports it.

- `registry`: the FMUs and packed systems in one table (``python -m wavecat.orchestrator.fmubuild.registry``
  lists their names, for the Makefile).
- `fmu_build`: builds the FMUs (checkout or installed package): modelDescription, units, the native layer.
- `fmu_home`: where the FMUs are ($WAVECAT_FMU_DIR, a checkout's build/fmus, the user cache), and
  `read_installed`, which reads a shipped system with them.
- `pack`: a system as one FMU (``wavecat pack``).
- `portable`: FMUs with a Python runtime inside (``make fmus-portable``).
- `c/fmi2_host.c`: the scripted C FMI host the portable report runs (no Python in its process).

The names below are imported on first use (building needs pythonfmu, which running does not).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["FMUS", "IDENTIFIER", "PACKED", "SYSTEMS_DIR", "fmu_dir", "fmu_path", "pack_system", "read_installed"]

_WHERE = {"FMUS": "registry", "PACKED": "registry", "IDENTIFIER": "pack", "pack_system": "pack", "fmu_dir": "fmu_home",
          "fmu_path": "fmu_home", "SYSTEMS_DIR": "fmu_home", "read_installed": "fmu_home"}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
