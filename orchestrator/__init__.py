"""wavecat.orchestrator: the co-simulation engine, the builds, the studies and the command line.

It knows FMI and files and holds no physics: every equation lives in `wavecat`. Its packages, each
importing only those below it (docs/architecture.md; a test checks it):

- `cli` (and `manifest`, `progress`): the ``wavecat`` command line;
- `studies`: what the project does with the engine, one entry point per command;
- `fmubuild`: the FMUs (registry, build, packing, the runtime-inside build) and where they are;
- `cosim`: the co-simulation engine (SSP systems, the multi-rate master, FMU instances).
"""

__all__: list[str] = []  # a namespace of packages (cosim, fmubuild, studies) and the command line
