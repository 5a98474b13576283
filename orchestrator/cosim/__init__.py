"""wavecat.orchestrator.cosim: the co-simulation engine. It knows FMI and SSP files, but no physics and no study.

Its public API is `__all__` below; the studies, the builds, the benchmark and the packed FMU's slave
use nothing else. The modules:

- `ssp`: SSP 1.0 systems: read, validate, retime, write, export as .ssp; typed start values.
- `master`: the multi-rate master (schedules, `Simulation`, `simulate_system`).
- `fmu_instance`: one instantiated FMU (fmpy's FMU2Slave, raw fmi2 calls).
- `stepper`: the C stepping kernel (`c/wavecat_stepper.c`), compiled on first use.
- `third_party`: libcosim and Ecos running the same systems.
- `errors`: every error of the engine (`CosimError`, `RunFailed`, `SystemDescriptionError`, ...).
"""

from .errors import (
    BuildUnavailable,
    CosimError,
    FmusUnavailable,
    InvalidValue,
    RunFailed,
    StartValueError,
    SystemDescriptionError,
)
from .fmu_instance import FmuInstance, remove_extractions
from .master import (
    MAX_BASE_STEPS,
    RUN_PROGRESS,
    SCHEDULES,
    CosimResult,
    Simulation,
    feedthrough_order,
    simulate_system,
)
from .ssp import (
    FLAVOURS,
    MAX_DECIMATION,
    MIN_BASE_STEP,
    SOURCE_RESOLVERS,
    Component,
    Connection,
    System,
    export_ssp,
    fmi_value,
    read_system,
    retime,
    schema_problems,
    typed_start_values,
    write_package,
    write_ssd,
)
from .stepper import cache_dir, compile_beside
from .third_party import ENGINES, run_in_subprocess

__all__ = [
    "BuildUnavailable",
    "Component",
    "Connection",
    "CosimError",
    "CosimResult",
    "ENGINES",
    "FLAVOURS",
    "FmuInstance",
    "FmusUnavailable",
    "InvalidValue",
    "MAX_BASE_STEPS",
    "MAX_DECIMATION",
    "MIN_BASE_STEP",
    "RUN_PROGRESS",
    "SOURCE_RESOLVERS",
    "RunFailed",
    "SCHEDULES",
    "Simulation",
    "StartValueError",
    "System",
    "SystemDescriptionError",
    "cache_dir",
    "compile_beside",
    "export_ssp",
    "feedthrough_order",
    "fmi_value",
    "read_system",
    "remove_extractions",
    "retime",
    "run_in_subprocess",
    "schema_problems",
    "simulate_system",
    "typed_start_values",
    "write_package",
    "write_ssd",
]
