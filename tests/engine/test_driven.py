"""The caller-driven run (cosim/driven.py) against a fake host, fake instances and a fake kernel: no FMU loaded.
`DrivenRun` takes its host by `RunHost` and its kernel by the coupling-state interface, so both are stubs here,
and each call it makes is checked against what the packed FMU's slave expects of it."""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from wavecat.orchestrator.cosim import CosimError
from wavecat.orchestrator.cosim.driven import MAX_ADVANCE, DrivenRun


class FakeSlave:
    """getFMUstate / serializeFMUstate / deSerializeFMUstate / setFMUstate over one number."""

    def __init__(self):
        self.x, self.freed = 0.0, 0

    def getFMUstate(self):
        return self.x

    def serializeFMUstate(self, state):
        return repr(state).encode()

    def deSerializeFMUstate(self, data):
        return float(data.decode())

    def setFMUstate(self, state):
        self.x = state

    def freeFMUstate(self, state):
        self.freed += 1


class FakeKernel:
    """Each base step adds 1 to every slave's x; the probe row is (time, sum of x); its coupling state a list."""

    def __init__(self, instances):
        self.instances, self.calls, self.state = instances, [], {"buffers": [[1.0, 2.0]], "pending": [True]}
        self.fail_at = None

    def initialize(self, t0):
        self.calls.append(("initialize", t0))

    def advance(self, recorder, probe, i, k0, n, t0, every, last):
        self.calls.append(("advance", k0, n, t0, every, last))
        if self.fail_at is not None and k0 + n > self.fail_at:
            raise CosimError("vessel", t0, "fmi2DoStep", "the fake kernel's failure")
        for inst in self.instances:
            inst.slave.x += n
        recorder.record_all(probe, 0, t0 + (k0 + n) * 0.5)

    def coupling_state(self):
        return {k: [list(v) if isinstance(v, list) else v for v in vs] for k, vs in self.state.items()}

    def set_coupling_state(self, state):
        if len(state["buffers"]) != 1:
            raise ValueError("the state's coupling buffers do not fit this system and schedule")
        self.state = {"buffers": state["buffers"], "pending": state["pending"]}


class FakeRecorder:
    def __init__(self, instances):
        self.instances = instances

    def record_all(self, probe, row, t):
        probe[row, 0], probe[row, 1] = t, sum(inst.slave.x for inst in self.instances)
        return 1


class FakeHost:
    """A `RunHost`: two components, a base step of 0.5 s, one recorded column."""

    def __init__(self):
        self.system = NS(name="fake", start_time=1.0, base_step=0.5)
        self.order, self.columns = ["wave", "vessel"], ["vessel.sum"]
        self.instances = [NS(name=n, slave=FakeSlave(), failed=False, initialized=False) for n in self.order]
        self.entered, self.kernels = [], []

    def check_start_values(self, start_values):
        if start_values and set(start_values) - set(self.order):
            raise ValueError(f"unknown component in start values: {sorted(start_values)}")
        return start_values or {}

    def enter_initialization(self, t0, stop, overrides):
        self.entered.append((t0, stop, overrides))
        return self.instances

    def new_kernel(self, instances):
        self.kernels.append(FakeKernel(instances))
        return self.kernels[-1]

    def new_recorder(self, kernel, instances):
        return FakeRecorder(instances)


def test_a_driven_run_starts_initializes_and_advances_through_its_host_and_kernel():
    host = FakeHost()
    run = DrivenRun(host)
    with pytest.raises(RuntimeError, match="no run was started"):
        run.advance(1)
    run.start(stop_time=9.0, start_values={"vessel": {"e3": 2.0}})
    assert host.entered == [(1.0, 9.0, {"vessel": {"e3": 2.0}})]  # the system's start time, the values as given
    assert run.instance("vessel") is host.instances[1] and run.columns == ["vessel.sum"]
    with pytest.raises(RuntimeError, match="still in initialization"):
        run.advance(1)
    run.initialize()
    kernel = host.kernels[-1]
    assert kernel.calls == [("initialize", 1.0)] and run.steps == 0 and run.time == 1.0
    run.advance(3)
    assert kernel.calls[-1] == ("advance", 0, 3, 1.0, 1 << 62, 3)  # the probe: one row after the last step
    assert run.steps == 3 and run.time == 2.5 and list(run.probe) == [2.5, 6.0]
    for bad in (0, MAX_ADVANCE + 1):
        with pytest.raises(ValueError, match="n_steps"):
            run.advance(bad)
    with pytest.raises(ValueError, match="unknown component"):
        run.start(start_values={"hull": {}})


def test_its_state_is_every_slaves_state_the_step_count_and_the_kernels_coupling_state():
    host = FakeHost()
    run = DrivenRun(host)
    run.start()
    run.initialize()
    run.advance(2)
    saved = run.save_state()
    assert saved == {"t0": 1.0, "k": 2, "initialized": True, "fmus": {"wave": b"2.0", "vessel": b"2.0"},
                     "buffers": [[1.0, 2.0]], "pending": [True]}  # fmt: skip
    assert all(inst.slave.freed == 1 for inst in host.instances)  # every FMU state freed after serializing
    run.advance(5)
    host.kernels[-1].state = {"buffers": [[9.0, 9.0]], "pending": [False]}
    run.restore_state(saved)
    assert run.steps == 2 and [inst.slave.x for inst in host.instances] == [2.0, 2.0]
    assert host.kernels[-1].state == {"buffers": [[1.0, 2.0]], "pending": [True]} and list(run.probe) == [2.0, 4.0]
    with pytest.raises(ValueError, match="components"):
        run.restore_state({**saved, "fmus": {"wave": b"0.0"}})
    with pytest.raises(ValueError, match="coupling buffers"):
        run.restore_state({**saved, "buffers": [[1.0], [2.0]]})


def test_a_failed_advance_leaves_the_run_failed_until_a_state_is_restored():
    host = FakeHost()
    run = DrivenRun(host)
    run.start()
    run.initialize()
    saved = run.save_state()
    host.kernels[-1].fail_at = 1
    with pytest.raises(CosimError, match="fake kernel"):
        run.advance(2)
    with pytest.raises(RuntimeError, match="failed earlier"):
        run.advance(1)
    host.kernels[-1].fail_at = None
    run.restore_state(saved)
    run.advance(1)
    assert run.steps == 1 and np.isfinite(run.probe).all()
    run.stop()
    with pytest.raises(RuntimeError, match="no run was started"):
        run.probe  # noqa: B018
