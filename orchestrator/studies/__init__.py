"""wavecat.orchestrator.studies: what the project does with the engine (`wavecat.orchestrator.cosim`).

- `compare`: passive vs semi-active co-simulated on one wave (Figures 16-17).
- `optimize`, `cosim_fitness`, `optimize_report`: the GA of section 4.3 over co-simulations (Table 2, Figure 15).
- `lag`: the pneumatic actuator's lag study (Figure 13).
- `curves`: the gas-spring pontoon's curves and the compression-test comparison (Figures 8, 11, 12).
- `regress`: ``wavecat regress``, regression of any FMU or system against stored references (the project's
  own: tests/regression).
- `report`, `plots`: the tables and figures; `bench`: the speed figures of ``make bench``.
"""

__all__: list[str] = []  # a namespace of modules; each declares its own
