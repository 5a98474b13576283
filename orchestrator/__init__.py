"""wavecat.orchestrator: the co-simulation engine, the builds, the studies and the command line.

It knows FMI and files and holds no physics: every equation lives in `wavecat`. Its packages, each
importing only those below it (docs/architecture.md; a test checks it):

- `cli` (and `manifest`, `progress`): the ``wavecat`` command line;
- `studies`: what the project does with the engine, one entry point per command;
- `build`: the FMUs (registry, build, packing, the runtime-inside build) and where they are;
- `cosim`: the co-simulation engine (SSP systems, the multi-rate master, FMU instances).

Importing it installs the one link from the engine up to the installation: the shipped systems
resolve their FMUs through `build.fmu_home` (`cosim.ssp.SOURCE_RESOLVERS`).
"""

from .build.fmu_home import shipped_source as _shipped_source
from .cosim import SOURCE_RESOLVERS as _SOURCE_RESOLVERS

__all__: list[str] = []  # a namespace of packages (cosim, build, studies) and the command line

if _shipped_source not in _SOURCE_RESOLVERS:
    _SOURCE_RESOLVERS.append(_shipped_source)
