"""wavecat: physics and control of a wave-adaptive catamaran with inflatable gas-spring pontoons.

Pure library (numpy, scipy, python-control), importable without any FMI tool. One module per part
of the paper (Zhang et al., "Research on High-Speed Catamaran Motion Reduction with Semi-Active
Control of Flexible Pontoon", 2023); each module's docstring lists the equations it implements:

- `wavecat.params`   Table 1, eq (3) and eq (14)-(15) parameters, validation
- `wavecat.plant`    eqs (2)-(4): state-space model
- `wavecat.vessels`  section 2.1: the half (4 DOF) and whole (7 DOF) vessel, the quarter vessel as their special case;
  the sea at every pontoon end; `wavecat.vessel_analysis` their exact RMS, the MIMO LQR and its fitness
- `wavecat.eq3`      eq (3) as an Ornstein-Uhlenbeck process: its exact step and bridge
- `wavecat.waves`    the wave models: eq (3) filtered white noise (exact discretisation) and
  irregular seas from a spectrum (`SpectralSea`), behind one interface (`WaveModel`)
- `wavecat.spectra`  Pierson-Moskowitz and JONSWAP spectra, encounter frequency, Froude scale,
  sea states 2-6 (beyond the paper)
- `wavecat.lqr`      eqs (14)-(18): LQR design
- `wavecat.analysis` Lyapunov RMS, reductions, eqs (19)-(21) fitness and its objectives, Figure 3 sweep; the
  linear model's RMS in a wave record (`record_rms`)
- `wavecat.indicators` the indicators (acc, travel, pontoon, U) in one table; ISO 2631-1 comfort
  and motion sickness measures at full scale; the time the pontoon spends in the air
- `wavecat.iso2631`  ISO 2631-1 frequency weightings Wk and Wf as the standard's filters
- `wavecat.timedomain` time-domain cross-check of the model (exact ZOH): `timedomain.simulate`; a
  co-simulation of FMUs is `wavecat.orchestrator.cosim.master.simulate_system` (``wavecat simulate``)
- `wavecat.gasspring` section 3, eqs (5)-(13): the inflatable pontoon as a gas spring
- `wavecat.actuator` Figure 13: the pneumatic semi-active actuator (valve, ISO 6358 flow)
- `wavecat.pontoon`  the pontoon on the pontoon mass: linear or gas, with its ideal or pneumatic actuator
- `wavecat.hydro`    the water under a real pontoon (beyond the paper): push-only buoyancy of a circular
  section, radiation (added mass, damping; Cummins through a fitted state space), von Karman /
  Wagner water entry; `wavecat.hydro_coefficients` the boundary-element solver's tables (one per
  pontoon) and their fits, which `wavecat.hydro_bem` computes at build time (Capytaine, imported there only)
- `wavecat.craft`    a real craft at full scale (beyond the paper): the 12 m WAM-V-class `WAMV_12M`, its
  quarter vessel derived from published proportions, its LQR's force budget
- `wavecat.sampled`  the co-simulated loop as an exact discrete-time system
- `wavecat.presets`  `paper-as-printed` and `paper-reported` scenarios, the craft's `wamv-12m`, the GA optima
  (`TUNED_WEIGHTS`)
- `wavecat.ga`       section 4.3, Table 2: genetic algorithm with MATLAB `ga` semantics
- `wavecat.tuning`   the tuning problem: search spaces, analytic fitness, differential evolution

The co-simulation master and the command line live in `wavecat.orchestrator`.
"""

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    **dict.fromkeys(
        (
            "Analysis",
            "Fitness",
            "KpSweep",
            "RmsResult",
            "analyze",
            "fitness",
            "kp_sweep",
            "reduction_pct",
            "stationary_covariance",
            "stationary_rms",
        ),
        "analysis",
    ),
    **dict.fromkeys(("INDICATORS", "Comfort", "comfort"), "indicators"),
    **dict.fromkeys(("LqrResult", "lqr_design", "lqr_weights"), "lqr"),
    **dict.fromkeys(
        ("Interval", "InvalidValue", "LqrWeights", "ParameterError", "Scenario", "VesselParams", "WaveParams"), "params"
    ),
    **dict.fromkeys(("OUTPUTS", "STATES", "PlantModel", "state_space"), "plant"),
    **dict.fromkeys(
        ("PRESETS", "REPORTED_FITNESS", "REPORTED_REDUCTION_PCT", "TUNED_WEIGHTS", "fit_reported", "get_preset"),
        "presets",
    ),
    **dict.fromkeys(("SEA_STATES",), "spectra"),
    **dict.fromkeys(("WAVE_MODELS", "FilteredWhiteNoise", "SpectralSea", "WaveGenerator", "WaveModel"), "waves"),
}
"""The names the package gives, by the module that defines them: imported on first use (PEP 562), so that
``import wavecat`` (and ``wavecat --version``) costs nothing of scipy and python-control until a name is used."""


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'wavecat' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # the next lookup is a plain one
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


__all__ = [
    "Analysis",
    "Comfort",
    "FilteredWhiteNoise",
    "Fitness",
    "INDICATORS",
    "Interval",
    "InvalidValue",
    "KpSweep",
    "LqrResult",
    "LqrWeights",
    "OUTPUTS",
    "PRESETS",
    "ParameterError",
    "PlantModel",
    "REPORTED_FITNESS",
    "REPORTED_REDUCTION_PCT",
    "RmsResult",
    "SEA_STATES",
    "STATES",
    "Scenario",
    "SpectralSea",
    "TUNED_WEIGHTS",
    "VesselParams",
    "WAVE_MODELS",
    "WaveGenerator",
    "WaveModel",
    "WaveParams",
    "analyze",
    "comfort",
    "fit_reported",
    "fitness",
    "get_preset",
    "kp_sweep",
    "lqr_design",
    "lqr_weights",
    "reduction_pct",
    "stationary_covariance",
    "stationary_rms",
    "state_space",
]
