"""The kernels: a plan (`algorithm`) executed on FMU instances, in Python or in C, with the same calls.

`DirectKernel` holds the value buffers of a `DirectPlan` (zero-delay, jacobi) and runs base steps
either in its Python loop or through the C kernel (``c/wavecat_stepper.c``, `stepper`), which makes
the same fmi2GetReal / fmi2SetReal / fmi2DoStep calls in the same order with the same arguments: the
results are bit-identical. `CachedKernel` runs a `CachedPlan` (libcosim, ecos) in Python. Both
`advance` the same way: base steps k0 .. k0 + n - 1, recording rows through a `Recorder` (the row
of t_k after the leading gets of phase k; the row after the last step, every column fetched).

`make_kernel(plan, instances, kernel)` chooses: ``"auto"`` the C kernel where it is available (a
C compiler, or the one compiled into the wheel), else Python; ``"c"`` or ``"python"`` by name.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .algorithm import CachedPlan, DirectPlan
from .errors import CosimError, InvalidValue
from .fmu_instance import FmuInstance
from .observer import Fetch, Recorder, check_finite
from .stepper import WsOp, stepper

__all__ = ["KERNELS", "CachedKernel", "DirectKernel", "make_kernel"]

KERNELS = ("auto", "c", "python")


class DirectKernel:
    """zero-delay and jacobi on instances: at most one fmi2SetReal and one fmi2GetReal per output kind,
    component and base step, from preallocated buffers."""

    def __init__(self, plan: DirectPlan, instances: list[FmuInstance], base: float, native: bool = False):
        self.plan, self.instances, self.base = plan, instances, base
        self.out_vr = [[inst.vr(g) for g in og] for inst, og in zip(instances, plan.outputs, strict=True)]
        self.out_buf = [[(ctypes.c_double * len(g))() for g in og] for og in plan.outputs]
        self.out_n = [[ctypes.c_size_t(len(g)) for g in og] for og in plan.outputs]
        self.in_vr = [inst.vr(i) for inst, i in zip(instances, plan.inputs, strict=True)]
        self.in_buf = [(ctypes.c_double * len(i))() for i in plan.inputs]
        self.in_n = [ctypes.c_size_t(len(i)) for i in plan.inputs]
        self.route = [[(pos, self.out_buf[s][kind], sp) for pos, s, kind, sp in r] for r in plan.routes]
        self.h = [ctypes.c_double(d * base) for d in plan.decimation]
        self._split = [(self._compiled(ph.ops[: ph.lead]), self._compiled(ph.ops[ph.lead :]),
                        tuple((instances[i].do_step, instances[i].c, self.h[i], instances[i]) for i in ph.steps))
                       for ph in plan.phases]  # fmt: skip
        self.native = stepper() if native else None

    def buffers(self) -> list:
        """The value buffers (the master's own state between steps)."""
        return [*(b for bufs in self.out_buf for b in bufs), *self.in_buf]

    def coupling_state(self) -> dict[str, list]:
        """The master's state between steps (a caller-driven run's `save_state`): its value buffers."""
        return {"buffers": [list(b) for b in self.buffers()], "pending": []}

    def set_coupling_state(self, state: dict[str, list]) -> None:
        """Back to a `coupling_state`; ValueError if it is another system's or schedule's."""
        _load_buffers(self.buffers(), state["buffers"])

    def initialize(self, t0: float) -> None:
        for inst in self.instances:
            inst.exit_initialization(t0)
        # initial exchange: every connection once, in dependency order, so that no component
        # starts from the start values of its inputs (matters for jacobi)
        self._ops(self._compiled(self.plan.initial), t0)

    def _compiled(self, ops) -> tuple:
        """The operations as flat tuples of what the loop calls (no attribute look-ups per base step)."""
        out = []
        for op in ops:
            i = op.component
            inst = self.instances[i]
            if op.what == "get":
                out.append((True, inst.get_real, inst.c, self.out_vr[i][op.kind], self.out_n[i][op.kind],
                            self.out_buf[i][op.kind], inst, self.plan.outputs[i][op.kind], self.route[i]))  # fmt: skip
            else:
                out.append((False, inst.set_real, inst.c, self.in_vr[i], self.in_n[i], self.in_buf[i], inst, (),
                            self.route[i]))  # fmt: skip
        return tuple(out)

    def _ops(self, ops, t: float) -> None:
        for get, fn, c, vr, n, buf, inst, names, route in ops:
            if get:
                st = fn(c, vr, n, buf)
                if st > 1:
                    inst.check(st, t, f"fmi2GetReal({', '.join(names)})")
                total = sum(buf)
                if total - total != 0.0:  # NaN or +-inf among the values
                    check_finite(inst, names, buf, t)
            else:
                for pos, src, src_pos in route:
                    buf[pos] = src[src_pos]
                st = fn(c, vr, n, buf)
                if st > 1:
                    inst.check(st, t, "fmi2SetReal")

    def _steps(self, steps, t: float) -> None:
        ct = ctypes.c_double(t)
        for do_step, c, h, inst in steps:
            status = do_step(c, ct, h, 1)
            if status > 1:
                inst.check(status, t, f"fmi2DoStep(t = {t:.6g} s, h = {h.value:g} s)")

    def advance(self, rec: Recorder | None, rows: np.ndarray | None, n_rows: int, k0: int, n: int, t0: float,
                every: int, k_total: int) -> int:  # fmt: skip
        """Base steps k0 .. k0 + n - 1 (see the module docstring); returns the rows recorded so far.

        Raises
        ------
        CosimError
            If an FMU fails or an output is not finite; `rows_done` holds the rows recorded before.
        """
        if self.native is not None:
            return self._native(rec, rows)(k0, n, t0, n_rows, every, k_total)
        split, base, period = self._split, self.base, len(self._split)
        self.rows_done = n_rows
        for k in range(k0, k0 + n):
            lead, rest, steps = split[k % period]
            t = t0 + k * base
            self._ops(lead, t)
            if rec is not None and k > k0 and k % every == 0:
                n_rows = self.rows_done = rec.record_phase(k % period, rows, n_rows, t)
            self._ops(rest, t)
            self._steps(steps, t)
        k_end = k0 + n
        if rec is not None and (k_end % every == 0 or k_end == k_total):
            n_rows = self.rows_done = rec.record_all(rows, n_rows, t0 + k_end * base)
        return n_rows

    # -- the C kernel ------------------------------------------------------------------------------
    def _native(self, rec: Recorder | None, rows: np.ndarray | None):
        """The flattened plan for this recorder and these rows (built once: the same objects every call)."""
        runner = getattr(self, "_runner", None)
        if runner is None or runner.rec is not rec or runner.rows is not rows:
            self._runner = runner = _NativeRunner(self, rec, rows)
        return runner


class _NativeRunner:
    """The plan flattened for ``ws_run`` (one WsOp per operation), with its record plans; called as
    ``runner(k0, n, t0, n_rows, every, k_total)``, it returns the rows recorded so far."""

    def __init__(self, kernel: DirectKernel, rec: Recorder | None, rows: np.ndarray | None):
        self.kernel, self.keep, flat, starts, leads = kernel, [], [], [0], []
        for phase in kernel.plan.phases:
            leads.append(phase.lead)
            for op in phase.ops:
                flat.append(self._op(op))
            for i in phase.steps:
                inst = kernel.instances[i]
                w = WsOp()
                w.kind, w.tag, w.fn = 2, len(flat), ctypes.cast(inst.do_step, ctypes.c_void_p).value
                w.component, w.h = inst.c.value, kernel.h[i].value
                flat.append((w, ("step", i)))
            # the leading gets come first; a phase may have nothing after them (no component starts a step
            # there: a base step finer than every component's) or be empty
            assert starts[-1] + phase.lead <= len(flat), "more leading gets than operations"
            starts.append(len(flat))
        self.meta = [m for _, m in flat]
        self.ops = (WsOp * len(flat))(*[w for w, _ in flat])
        self.starts = (ctypes.c_int * len(starts))(*starts)
        self.leads = (ctypes.c_int * len(leads))(*leads)
        self.rec, self.rows = rec, rows
        self.plans = (_WsRec * (len(leads) + 1))()
        self.fetches: list[list[Fetch]] = []
        if rec is not None:
            assert rows is not None and rows.flags.c_contiguous and rows.dtype == np.float64
            for p, (copies, fetches) in enumerate(rec.phases):
                self._plan(self.plans[p], copies, fetches)
            self._plan(self.plans[len(leads)], [], rec.full)
        self.n_rows, self.fail_k, self.fail_j = ctypes.c_long(), ctypes.c_long(), ctypes.c_int()

    def _op(self, op):
        k, i = self.kernel, op.component
        inst = k.instances[i]
        w = WsOp()
        w.component, w.tag = inst.c.value, 0
        if op.what == "get":
            w.kind, w.fn = 0, ctypes.cast(inst.get_real, ctypes.c_void_p).value
            vr, buf = k.out_vr[i][op.kind], k.out_buf[i][op.kind]
        else:
            w.kind, w.fn = 1, ctypes.cast(inst.set_real, ctypes.c_void_p).value
            vr, buf = k.in_vr[i], k.in_buf[i]
            pos = (ctypes.c_int * len(k.route[i]))(*[r[0] for r in k.route[i]])
            src = (ctypes.c_void_p * len(k.route[i]))(*[ctypes.addressof(r[1]) + 8 * r[2] for r in k.route[i]])
            w.n_route, w.route_pos, w.route_src = len(k.route[i]), ctypes.addressof(pos), ctypes.addressof(src)
            self.keep += [pos, src]
        w.vr, w.n, w.buf = ctypes.addressof(vr), len(buf), ctypes.addressof(buf)
        return w, op

    def _plan(self, target: _WsRec, copies, fetches: list[Fetch]) -> None:
        cols = (ctypes.c_int * max(1, len(copies)))(*[c for c, _, _ in copies])
        srcs = (ctypes.c_void_p * max(1, len(copies)))(*[ctypes.addressof(b) + 8 * p for _, b, p in copies])
        ops = (WsOp * max(1, len(fetches)))()
        for r, f in enumerate(fetches):
            pos = (ctypes.c_int * len(f.cols))(*f.cols)
            w = ops[r]
            w.kind, w.tag, w.fn = 0, -1 - r, ctypes.cast(f.inst.get_real, ctypes.c_void_p).value
            w.component, w.vr, w.n, w.buf = f.inst.c.value, ctypes.addressof(f.vr), f.n.value, ctypes.addressof(f.buf)
            w.route_pos = ctypes.addressof(pos)
            self.keep.append(pos)
        target.n_copy, target.copy_col, target.copy_src = len(copies), ctypes.addressof(cols), ctypes.addressof(srcs)
        target.n_fetch, target.fetch = len(fetches), ctypes.addressof(ops)
        self.keep += [cols, srcs, ops]
        self.fetches.append(fetches)

    def __call__(self, k0: int, n: int, t0: float, n_rows: int, every: int, k_total: int) -> int:
        k = self.kernel
        self.n_rows.value = n_rows
        rows_ptr = self.rows.ctypes.data if self.rec is not None else None
        stride = self.rows.shape[1] if self.rec is not None else 0
        st = k.native(self.ops, self.starts, self.leads, len(self.leads), k0, n, t0, k.base, self.plans, every,
                      k_total, rows_ptr, stride, ctypes.byref(self.n_rows), ctypes.byref(self.fail_k),
                      ctypes.byref(self.fail_j))  # fmt: skip
        k.rows_done = self.n_rows.value
        if st == 0:
            return self.n_rows.value
        fail_k = self.fail_k.value
        plan = len(self.leads) if fail_k == k0 + n else fail_k % len(self.leads)  # of a failed recording
        raise self._failure(st, t0 + fail_k * k.base, self.fail_j.value, plan)

    def _failure(self, st: int, t: float, j: int, plan: int) -> CosimError:
        """The error of a failed ``ws_run``: status `st` (-1: a non-finite value) of operation `j` at time `t`
        (a recording fetch -1 - r of the record plan `plan`)."""
        k = self.kernel
        if j < 0:  # a recording fetch of the row at t
            f = self.fetches[plan][-1 - j]
            return _error(f.inst, f.names, f.buf, st, t, "fmi2GetReal (recording)")
        op = self.meta[j]
        if op[0] == "step":
            i = op[1]
            return _error(k.instances[i], (), None, st, t, f"fmi2DoStep(t = {t:.6g} s, h = {k.h[i].value:g} s)")
        i = op.component
        if op.what == "get":
            names = k.plan.outputs[i][op.kind]
            return _error(k.instances[i], names, k.out_buf[i][op.kind], st, t, f"fmi2GetReal({', '.join(names)})")
        return _error(k.instances[i], (), None, st, t, "fmi2SetReal")


def _error(inst: FmuInstance, names: tuple[str, ...], buf, st: int, t: float, what: str) -> CosimError:
    """The CosimError of a call that returned `st` (-1: one of `names` in `buf` is not finite)."""
    try:
        if st < 0:
            check_finite(inst, names, buf, t)
        inst.check(st, t, what)
    except CosimError as exc:
        return exc
    return CosimError(inst.name, t, f"{what}: the stepping kernel returned status {st}")


class _WsRec(ctypes.Structure):
    """A record plan (mirrors ws_rec in wavecat_stepper.c)."""

    _fields_ = [("n_copy", ctypes.c_int), ("copy_col", ctypes.c_void_p), ("copy_src", ctypes.c_void_p),
                ("n_fetch", ctypes.c_int), ("fetch", ctypes.c_void_p)]  # fmt: skip


class CachedKernel:
    """Cached value transfer as libcosim and Ecos do it (`wavecat.orchestrator.cosim.algorithm` describes both)."""

    def __init__(self, plan: CachedPlan, instances: list[FmuInstance], base: float):
        self.plan, self.instances, self.base, self.ecos = plan, instances, base, plan.ecos
        self.out_vr = [inst.vr(o) for inst, o in zip(instances, plan.outputs, strict=True)]
        self.in_vr = [inst.vr(i) for inst, i in zip(instances, plan.inputs, strict=True)]
        self.out_cache = [(ctypes.c_double * len(o))() for o in plan.outputs]
        self.in_cache = [(ctypes.c_double * len(i))() for i in plan.inputs]
        self.out_n = [ctypes.c_size_t(len(o)) for o in plan.outputs]
        self.in_n = [ctypes.c_size_t(len(i)) for i in plan.inputs]
        self.pending = [False] * len(instances)
        self.rows_done = 0

    def buffers(self) -> list:
        """The value caches (the master's own state between steps)."""
        return [*self.out_cache, *self.in_cache]

    def coupling_state(self) -> dict[str, list]:
        """The master's state between steps: its value caches and which inputs are still to be set."""
        return {"buffers": [list(b) for b in self.buffers()], "pending": list(self.pending)}

    def set_coupling_state(self, state: dict[str, list]) -> None:
        """Back to a `coupling_state`; ValueError if it is another system's or schedule's."""
        _load_buffers(self.buffers(), state["buffers"])
        if len(state["pending"]) != len(self.pending):
            raise ValueError("the state's coupling buffers do not fit this system and schedule")
        self.pending[:] = [bool(p) for p in state["pending"]]

    def _read(self, i: int, t: float) -> None:
        inst, names = self.instances[i], self.plan.outputs[i]
        if names:
            st = inst.get_real(inst.c, self.out_vr[i], self.out_n[i], self.out_cache[i])
            if st > 1:
                inst.check(st, t, "fmi2GetReal")
            check_finite(inst, names, self.out_cache[i], t)

    def _write(self, i: int, t: float) -> None:
        inst = self.instances[i]
        if len(self.in_cache[i]) and self.pending[i]:
            st = inst.set_real(inst.c, self.in_vr[i], self.in_n[i], self.in_cache[i])
            if st > 1:
                inst.check(st, t, "fmi2SetReal")

    def _transfer(self, n_next: int | None) -> None:
        for period, s, sp, d, dp in self.plan.links:
            if n_next is None or n_next % period == 0:
                self.in_cache[d][dp] = self.out_cache[s][sp]
                self.pending[d] = True

    def _refresh_all(self, t: float) -> None:
        for i in range(len(self.instances)):
            self._write(i, t)
            self._read(i, t)

    def initialize(self, t0: float) -> None:
        for _ in range(len(self.instances)):
            for i in range(len(self.instances)):
                self._write(i, t0)
                self._read(i, t0)
            self._transfer(None)
        for i, inst in enumerate(self.instances):
            inst.exit_initialization(t0)
            self._read(i, t0)
        self._transfer(None)
        if self.ecos:
            self._refresh_all(t0)

    def _step(self, n: int, t: float) -> None:
        for i, inst in enumerate(self.instances):
            if n % self.plan.decimation[i] == 0:
                self._write(i, t)
                h = self.base if self.ecos else self.plan.decimation[i] * self.base
                status = inst.do_step(inst.c, ctypes.c_double(t), ctypes.c_double(h), 1)
                if status > 1:
                    inst.check(status, t, f"fmi2DoStep(t = {t:.6g} s, h = {h:g} s)")
                self._read(i, t)
        if self.ecos:
            self._transfer(None)
            self._refresh_all(t + self.base)
        else:
            self._transfer(n + 1)

    def advance(self, rec: Recorder | None, rows: np.ndarray | None, n_rows: int, k0: int, n: int, t0: float,
                every: int, k_total: int) -> int:  # fmt: skip
        """As `DirectKernel.advance`; every row fetches every column (the caches are not the record)."""
        self.rows_done = n_rows
        for k in range(k0, k0 + n):
            t = t0 + k * self.base
            if rec is not None and k > k0 and k % every == 0:
                n_rows = self.rows_done = rec.record_all(rows, n_rows, t)
            self._step(k, t)
        k_end = k0 + n
        if rec is not None and (k_end % every == 0 or k_end == k_total):
            n_rows = self.rows_done = rec.record_all(rows, n_rows, t0 + k_end * self.base)
        return n_rows


def make_kernel(plan: DirectPlan | CachedPlan, instances: list[FmuInstance], base: float, kernel: str = "auto"):
    """The kernel that runs `plan` on `instances`: `DirectKernel` (C or Python, by `kernel`) or `CachedKernel`."""
    if kernel not in KERNELS:
        raise InvalidValue("kernel", kernel, f"one of {', '.join(KERNELS)}")
    if isinstance(plan, CachedPlan):
        return CachedKernel(plan, instances, base)
    native = kernel in ("auto", "c")
    k = DirectKernel(plan, instances, base, native=native)
    if kernel == "c" and k.native is None:
        raise InvalidValue("kernel", kernel, "auto or python here: the C kernel is unavailable (no C compiler, and "
                           "none compiled into this installation)")  # fmt: skip
    return k


def _load_buffers(buffers: list, values: list) -> None:
    if [len(b) for b in buffers] != [len(v) for v in values]:
        raise ValueError("the state's coupling buffers do not fit this system and schedule")
    for buf, vals in zip(buffers, values, strict=True):
        buf[:] = [float(v) for v in vals]
