"""wavecat.orchestrator.cosim: the co-simulation engine. It knows FMI and SSP files, but no physics and no study.

Its public API is `__all__` below; the studies, the builds, the benchmark and the packed FMU's slave
use nothing else. The modules:

- `ssp`: SSP 1.0 systems: read, validate, retime, write, export as .ssp; typed start values.
- `algorithm`: the schedules of the multi-rate master described, and the plan of each: pure data from a
  system (no FMU loaded).
- `kernel`: the plan executed on FMU instances, in Python or in C (`make_kernel`).
- `observer`: the recorder, which takes what the kernel fetched and fetches only the rest.
- `execution`: `Simulation` (recorded runs and caller-driven ones) and `simulate_system`.
- `fmu_instance`: one instantiated FMU (fmpy's FMU2Slave, raw fmi2 calls).
- `stepper`: the C stepping kernel (`c/wavecat_stepper.c`), compiled on first use.
- `third_party`: libcosim and Ecos running the same systems.
- `errors`: every error of the engine (`CosimError`, `RunFailed`, `SystemDescriptionError`, ...).
"""

from .algorithm import feedthrough_order, plan
from .binary import BinaryError, check_binary
from .bounded import LIMITS, TooLarge, read_bounded
from .errors import (
    BuildUnavailable,
    CosimError,
    RunFailed,
    StartValueError,
    SystemDescriptionError,
)
from .execution import (
    MAX_BASE_STEPS,
    RUN_PROGRESS,
    SCHEDULES,
    WATCH_STEPS,
    CosimResult,
    Simulation,
    simulate_system,
)
from .fmu_instance import FmuInstance, remove_extractions
from .kernel import make_kernel
from .ssp import (
    MAX_DECIMATION,
    MIN_BASE_STEP,
    STEP_RTOL,
    Component,
    Connection,
    Resolver,
    System,
    base_steps,
    read_system,
    retime,
    typed_start_values,
)
from .ssp_write import export_ssp, schema_problems, string_bindings, write_package, write_ssd
from .stepper import cache_dir, compile_beside
from .third_party import run_in_subprocess

__all__ = [
    "BinaryError",
    "check_binary",
    "LIMITS",
    "TooLarge",
    "read_bounded",
    "BuildUnavailable",
    "WATCH_STEPS",
    "make_kernel",
    "plan",
    "Component",
    "Connection",
    "CosimError",
    "CosimResult",
    "FmuInstance",
    "MAX_BASE_STEPS",
    "MAX_DECIMATION",
    "MIN_BASE_STEP",
    "STEP_RTOL",
    "base_steps",
    "RUN_PROGRESS",
    "Resolver",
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
    "read_system",
    "remove_extractions",
    "retime",
    "run_in_subprocess",
    "schema_problems",
    "string_bindings",
    "simulate_system",
    "typed_start_values",
    "write_package",
    "write_ssd",
]
