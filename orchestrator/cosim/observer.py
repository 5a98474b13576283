"""The recorder: a run's rows from the values the kernel fetched, and one fmi2GetReal for the rest.

A row of time t_k is taken after the leading gets of phase k (`algorithm.Phase.lead`): the coupled
outputs those gets have just read are copied from the kernel's buffers (libcosim's observers share
the values its slave value provider fetched once per step, ``slave_value_provider.cpp``); every
other recorded column is fetched, one fmi2GetReal per component. The values are those right after
base step k - 1: nothing is set between that step and the leading gets. A row taken where no
leading get has run (after initialization, the last row of a run of steps, the cached schedules)
fetches every column. ``share=False`` fetches every column always (the benchmark's comparison).
"""

from __future__ import annotations

import ctypes

import numpy as np

from .algorithm import DirectPlan, RecordPlan
from .errors import CosimError
from .fmu_instance import FmuInstance

__all__ = ["Fetch", "Recorder", "check_finite"]


def check_finite(src: FmuInstance, names: tuple[str, ...], buf, t: float) -> None:
    """Raise `CosimError` naming the first output of `names` in `buf` that is NaN or infinite."""
    for j in range(len(names)):
        x = buf[j]
        if x - x != 0.0:  # NaN or +-inf
            raise CosimError(src.name, t, f"output {names[j]} = {x!r} is not finite")


class Fetch:
    """One recording fmi2GetReal: an instance, its value references, a buffer and the row columns."""

    def __init__(self, inst: FmuInstance, items: tuple[tuple[int, str], ...]):
        self.inst, self.names = inst, tuple(v for _, v in items)
        self.cols = [j for j, _ in items]
        self.vr, self.n = inst.vr(self.names), ctypes.c_size_t(len(items))
        self.buf = (ctypes.c_double * len(items))()

    def __call__(self, row: np.ndarray, t: float) -> None:
        inst = self.inst
        st = inst.get_real(inst.c, self.vr, self.n, self.buf)
        if st > 1:
            inst.check(st, t, "fmi2GetReal (recording)")
        check_finite(inst, self.names, self.buf, t)
        row[self.cols] = self.buf


class Recorder:
    """Rows of `columns` ("component.variable") of a run; per phase the copies and the fetches.

    Parameters
    ----------
    columns : list of str
    instances : list of FmuInstance
        In the plan's order.
    plan : DirectPlan or None
        The plan whose leading gets feed the copies (None: every column fetched, as for the cached schedules).
    out_buf : list, optional
        The kernel's output buffers, ``out_buf[component][kind]`` (with `plan`).
    share : bool
        Copy what the leading gets fetched (default); False fetches every column.
    """

    def __init__(self, columns: list[str], instances: list[FmuInstance], plan: DirectPlan | None = None,
                 out_buf: list | None = None, share: bool = True):  # fmt: skip
        self.columns = columns
        names = [inst.name for inst in instances]
        every = RecordPlan((), _by_component(columns, names))
        self.full = [Fetch(instances[i], items) for i, items in every.fetched]
        self.phases: list[tuple[list[tuple[int, object, int]], list[Fetch]]] = []
        if plan is not None:
            for p in range(len(plan.phases)):
                rp = plan.record_plan(columns, p) if share else every
                copies = [(col, out_buf[i][kind], pos) for col, i, kind, pos in rp.shared]
                self.phases.append((copies, [Fetch(instances[i], items) for i, items in rp.fetched]))

    def record_all(self, rows: np.ndarray, i: int, t: float) -> int:
        """Row `i` at time `t`, every column fetched; returns i + 1."""
        row = rows[i]
        row[0] = t
        for fetch in self.full:
            fetch(row, t)
        return i + 1

    def record_phase(self, p: int, rows: np.ndarray, i: int, t: float) -> int:
        """Row `i` at time `t` after the leading gets of phase `p`: copies, then the fetches; returns i + 1."""
        row = rows[i]
        row[0] = t
        copies, fetches = self.phases[p]
        for col, buf, pos in copies:
            row[col] = buf[pos]
        for fetch in fetches:
            fetch(row, t)
        return i + 1


def _by_component(columns: list[str], names: list[str]) -> tuple[tuple[int, tuple[tuple[int, str], ...]], ...]:
    """The columns grouped by component index: ((component, ((column, variable), ...)), ...) in column order."""
    groups: dict[int, list[tuple[int, str]]] = {}
    for j, col in enumerate(columns, start=1):
        comp, _, var = col.partition(".")
        groups.setdefault(names.index(comp), []).append((j, var))
    return tuple((i, tuple(items)) for i, items in groups.items())
