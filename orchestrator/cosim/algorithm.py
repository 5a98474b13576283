"""The co-simulation algorithms as plans: pure data computed from a `System`, no FMU loaded.

The multi-rate master runs an explicit coupling schedule over an integer time grid (docs/coupling.md has
the timing diagrams). Time is an integer count k of base steps h (t_k = t0 + k h, no float accumulation). Component i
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

A plan says which values move when, for one schedule: one list of operations per phase k mod L. The
kernels (`wavecat.orchestrator.cosim.kernel`) execute plans on FMU instances and the recorder
(`wavecat.orchestrator.cosim.observer`) takes what it can from the values they fetched, as libcosim's
algorithm, execution and observers are separate.

- `DirectPlan` (``zero-delay``, ``jacobi``): per component its connected outputs split into
  state-only ones (no declared dependency on an input) and feedthrough ones, its connected inputs,
  and where each input comes from; per phase the ``get``/``set`` operations then the stepped
  components. The first `Phase.lead` operations of a phase are *leading gets*: they read outputs
  before any input of the phase is set, so their values are those right after the previous base
  step, the values a recorder wants for that time.
- `CachedPlan` (``libcosim``, ``ecos``): each connection with the period of its transfer.
"""

from __future__ import annotations

from math import lcm
from typing import NamedTuple

from .errors import SystemDescriptionError
from .ssp import System

__all__ = ["CachedPlan", "DirectPlan", "Op", "Phase", "RecordPlan", "feedthrough_order", "feedthrough_outputs", "plan"]

STATE, FEEDTHROUGH = 0, 1
"""The two kinds of a component's connected outputs (`DirectPlan.outputs[i][kind]`)."""


def feedthrough_outputs(system: System, component: str) -> set[str]:
    """The outputs of `component` that declare a dependency on an input (or declare none: assumed to)."""
    md = system.components[component].model_description
    return {u.variable.name for u in md.outputs if u.dependencies is None or len(u.dependencies) > 0}


def feedthrough_order(system: System) -> list[str]:
    """Components in dependency order: sources of feedthrough outputs before their consumers.

    Raises
    ------
    SystemDescriptionError
        If the feedthrough connections form a cycle (an algebraic loop).
    """
    names = list(system.components)
    feeds = {n: feedthrough_outputs(system, n) for n in names}
    after: dict[str, set[str]] = {n: set() for n in names}
    for con in system.connections:
        if con.output in feeds[con.start] and con.start != con.end:
            after[con.end].add(con.start)
    order: list[str] = []
    visiting: set[str] = set()

    def visit(n: str, path: tuple[str, ...]) -> None:
        if n in order:
            return
        if n in visiting:
            cycle = " -> ".join((*path[path.index(n) :], n))
            raise SystemDescriptionError(system.file, "Connections", f"algebraic loop through feedthrough: {cycle}")
        visiting.add(n)
        for m in sorted(after[n], key=names.index):
            visit(m, (*path, n))
        visiting.discard(n)
        order.append(n)

    for n in names:
        visit(n, ())
    return order


class Op(NamedTuple):
    """One operation of a phase: ``get`` component i's outputs of one kind, or ``set`` its inputs."""

    what: str  #: "get" or "set"
    component: int  #: index in the plan's order
    kind: int = STATE  #: for get: STATE or FEEDTHROUGH


class Phase(NamedTuple):
    """The operations of base steps k with k mod L = p, then the components that step."""

    ops: tuple[Op, ...]
    steps: tuple[int, ...]  #: components stepped (their communication step: decimation x base step)
    lead: int  #: the first `lead` ops are gets before any set of the phase


class RecordPlan(NamedTuple):
    """What a recorder does in one phase: copy the columns a leading get just fetched, fetch the others.

    ``shared``: (column, component, kind, position in that output buffer); ``fetched``: per component
    (component, ((column, variable), ...)).
    """

    shared: tuple[tuple[int, int, int, int], ...]
    fetched: tuple[tuple[int, tuple[tuple[int, str], ...]], ...]


class DirectPlan(NamedTuple):
    """zero-delay and jacobi: at most one fmi2SetReal and one fmi2GetReal per output kind, component and base step."""

    schedule: str
    order: tuple[str, ...]
    decimation: tuple[int, ...]
    outputs: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]  #: per component: (state-only, feedthrough)
    inputs: tuple[tuple[str, ...], ...]  #: per component: its connected inputs
    routes: tuple[tuple[tuple[int, int, int, int], ...], ...]  #: per component: (input pos, source, kind, pos)
    phases: tuple[Phase, ...]
    initial: tuple[Op, ...]  #: the initial exchange: every connection once, in dependency order

    def record_plan(self, columns: list[str], phase: int | None) -> RecordPlan:
        """How to record `columns` ("component.variable") in `phase` after its leading gets: the outputs those
        gets fetched are copied, every other column fetched. ``phase=None``: everything fetched (a row taken
        where no leading get has run: after initialization, at the end of a run of steps)."""
        lead = self.phases[phase].ops[: self.phases[phase].lead] if phase is not None else ()
        fresh = {(op.component, op.kind) for op in lead}
        index = {name: i for i, name in enumerate(self.order)}
        shared, fetched = [], {}
        for j, col in enumerate(columns, start=1):
            comp, _, var = col.partition(".")
            i = index[comp]
            hit = next(((kind, self.outputs[i][kind].index(var)) for kind in (STATE, FEEDTHROUGH)
                        if (i, kind) in fresh and var in self.outputs[i][kind]), None)  # fmt: skip
            if hit is not None:
                shared.append((j, i, *hit))
            else:
                fetched.setdefault(i, []).append((j, var))
        return RecordPlan(tuple(shared), tuple((i, tuple(v)) for i, v in fetched.items()))


class CachedPlan(NamedTuple):
    """libcosim and ecos: cached values; every connection transfers with the period lcm(d_source, d_target)."""

    schedule: str
    order: tuple[str, ...]
    decimation: tuple[int, ...]
    outputs: tuple[tuple[str, ...], ...]  #: per component: its connected outputs
    inputs: tuple[tuple[str, ...], ...]
    links: tuple[tuple[int, int, int, int, int], ...]  #: (period, source, position, target, position)

    @property
    def ecos(self) -> bool:
        return self.schedule == "ecos"


def plan(system: System, schedule: str, order: list[str] | None = None) -> DirectPlan | CachedPlan:
    """The plan of `schedule` for `system` (`order`: the dependency order, computed if not given)."""
    order = list(order or feedthrough_order(system))
    index = {name: i for i, name in enumerate(order)}
    dec = tuple(system.components[name].decimation for name in order)
    if schedule in ("libcosim", "ecos"):
        outs: list[list[str]] = [[] for _ in order]
        ins: list[list[str]] = [[] for _ in order]
        for con in system.connections:
            if con.output not in outs[index[con.start]]:
                outs[index[con.start]].append(con.output)
            ins[index[con.end]].append(con.input)
        links = []
        for c in system.connections:
            s, d = index[c.start], index[c.end]
            links.append((lcm(dec[s], dec[d]), s, outs[s].index(c.output), d, ins[d].index(c.input)))
        return CachedPlan(schedule, tuple(order), dec, tuple(map(tuple, outs)), tuple(map(tuple, ins)), tuple(links))
    zero_delay = schedule == "zero-delay"
    feeds = [feedthrough_outputs(system, name) for name in order]
    split: list[list[list[str]]] = [[[], []] for _ in order]
    ins = [[] for _ in order]
    for con in system.connections:
        s, d = index[con.start], index[con.end]
        group = split[s][FEEDTHROUGH if con.output in feeds[s] else STATE]
        if con.output not in group:
            group.append(con.output)
        ins[d].append(con.input)
    routes: list[list[tuple[int, int, int, int]]] = [[] for _ in order]
    for con in system.connections:
        s, d = index[con.start], index[con.end]
        kind = FEEDTHROUGH if con.output in feeds[s] else STATE
        routes[d].append((ins[d].index(con.input), s, kind, split[s][kind].index(con.output)))
    n, period = len(order), lcm(*dec)
    phases = []
    for p in range(period):
        active = [i for i in range(n) if p % dec[i] == 0]
        stepped = [i for i in range(n) if (p - 1) % period % dec[i] == 0]  # active one base step ago
        if zero_delay:
            ops = [Op("get", i, STATE) for i in stepped if split[i][STATE]]
            lead = len(ops)
            for i in active:  # dependency order
                if ins[i]:
                    ops.append(Op("set", i))
                if split[i][FEEDTHROUGH]:
                    ops.append(Op("get", i, FEEDTHROUGH))
        else:
            ops = [Op("get", i, kind) for i in stepped for kind in (STATE, FEEDTHROUGH) if split[i][kind]]
            lead = len(ops)
            ops += [Op("set", i) for i in active if ins[i]]
        phases.append(Phase(tuple(ops), tuple(active), lead))
    initial = [Op("get", i, STATE) for i in range(n) if split[i][STATE]]
    for i in range(n):
        if ins[i]:
            initial.append(Op("set", i))
        if split[i][FEEDTHROUGH]:
            initial.append(Op("get", i, FEEDTHROUGH))
    return DirectPlan(schedule, tuple(order), dec, tuple((tuple(a), tuple(b)) for a, b in split),
                      tuple(map(tuple, ins)), tuple(map(tuple, routes)), tuple(phases), tuple(initial))  # fmt: skip
