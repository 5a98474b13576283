"""wavecat.orchestrator.cosim: the co-simulation engine. It knows FMI and SSP files, but no physics and no study.

- `ssp`: SSP 1.0 systems: read, validate, write, export as .ssp.
- `master`: the multi-rate master (schedules, `Simulation`, `simulate_system`).
- `fmu_instance`: one instantiated FMU (fmpy's FMU2Slave, raw fmi2 calls), `CosimError`.
- `stepper`: the C stepping kernel (`c/wavecat_stepper.c`), compiled on first use.
- `third_party`: libcosim and Ecos running the same systems.
- `shipped_systems`: the systems in orchestrator/systems/, generated from the presets.
- `registry`: the FMUs and packed systems that ``make fmus`` builds.
- `fmu_build`, `pack`, `portable`: building the FMUs, packing a system into one FMU, the
  runtime-inside build (these three need a source checkout: they read fmus/ and pysrc/).
"""
