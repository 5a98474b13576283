"""The FMUs' sources: the pythonfmu slave scripts and the native FMI layer (native/).

Installed as ``wavecat.fmus`` (package data), so that an installed package builds its FMUs
(`wavecat.orchestrator.fmubuild.fmu_home`). The scripts are not imported from here: the build stages
each one with its support module and the bundled library (`wavecat.orchestrator.fmubuild.fmu_build`).
"""
