"""The multi-rate co-simulation master: an explicit coupling schedule over an integer time grid.

Time is an integer count k of base steps h (t_k = t0 + k h, no float accumulation). Component i
steps every d_i base steps (its decimation factor). At base step k the *active* components are
those with k mod d_i = 0; they are at a communication point. Connections transfer values only
into active components, on communication points (libcosim's convention).

Schedules (docs/coupling.md has the timing diagrams):

``zero-delay`` (default, Gauss-Seidel)
    Active components take their inputs in *dependency order*: a component whose output feeds
    through from its inputs is served after its own sources. A sampled-data controller whose
    samples are taken at t_k therefore acts over its whole step from t_k, and the pontoon force
    at t_k uses zu(t_k), w(t_k) and U(t_k). Then every active component steps from t_k. The
    coupling delay is zero; what remains is the hold of each value over its consumer's step.

``jacobi``
    All values transferred at step k are read *before* any input is set at step k: every
    component steps on the values of the previous exchange, so feedthrough outputs arrive one
    step late (the order-independent scheme of parallel masters).

``libcosim``
    libcosim's fixed-step algorithm (libcosim 0.11, as libcosimpy 0.0.6 runs it), reproduced so
    that its results can be checked to rounding error. Values are cached: outputs are read right
    after a component's step, and inputs are written right before its next step. After base step n,
    a connection transfers the cached output to the cached input when (n + 1) is a multiple of
    lcm(d_source, d_target). Initialization: every component enters initialization mode, N
    rounds (N = number of components) of "write pending inputs, read outputs, transfer all"
    follow, every component leaves initialization mode, its outputs are read, and every
    connection transfers once. A 10 ms controller feeding a 1 ms pontoon thus acts 10 ms late.

``ecos``
    Ecos's algorithm (ecospy 0.7.2), reproduced the same way. Also cached, but after every base
    step *every* connection transfers, and then every component, stepped or not, gets its pending
    inputs written and its outputs read. Feedthrough outputs therefore follow their inputs every
    base step (a 10 ms controller's U follows the 1 ms plant), and every connection carries a
    one-step delay. Ecos hands each component the *base* step in fmi2DoStep, whatever its
    decimation. Its initialization is libcosim's, followed by one more "write inputs, read
    outputs" of every component.

The schedule repeats with period L = lcm(d_i). It is precomputed as one list of transfers and one
list of steps per phase k mod L, so the loop only calls preallocated raw fmi2 functions.

The engine is cut as libcosim's is: the plan of each schedule as pure data (`algorithm`), the
kernels that execute it on FMU instances in Python or C (`kernel`), the recorder that takes its
rows from what the kernel fetched (`observer`) and the execution (`execution`: `Simulation`,
`simulate_system`). This module gathers their names (the engine's public API is
`wavecat.orchestrator.cosim`).
"""

from __future__ import annotations

from .algorithm import feedthrough_order
from .errors import RunFailed
from .execution import (
    MAX_BASE_STEPS,
    MAX_RECORDED_ROWS,
    RUN_PROGRESS,
    SCHEDULES,
    WATCH_STEPS,
    CosimResult,
    Simulation,
    simulate_system,
)
from .kernel import KERNELS

__all__ = [
    "KERNELS",
    "MAX_BASE_STEPS",
    "MAX_RECORDED_ROWS",
    "RUN_PROGRESS",
    "SCHEDULES",
    "WATCH_STEPS",
    "CosimResult",
    "RunFailed",
    "Simulation",
    "feedthrough_order",
    "simulate_system",
]
