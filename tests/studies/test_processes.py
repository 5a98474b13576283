"""`processes.map_tasks`: the studies' independent co-simulations on several processes give the one process's
results, in order; a failing task's error reaches the caller, and the other workers stop at once."""

import math
import multiprocessing
import os
import time

import numpy as np
import pytest

from wavecat.params import InvalidValue

pytestmark = pytest.mark.usefixtures("fmu_dir")


def _square_and_pid(x):
    return x * x, os.getpid()


def _sleep_or_fail(x):
    if x == "fail":
        time.sleep(0.5)  # the other worker is asleep by now
        raise ZeroDivisionError("the task's own error")
    time.sleep(float(x))
    return x


def test_map_tasks_keeps_the_order_runs_on_other_processes_and_checks_workers():
    from wavecat.orchestrator.studies.processes import MAX_WORKERS, map_tasks

    out = map_tasks(_square_and_pid, range(7), workers=2)
    assert [v for v, _ in out] == [x * x for x in range(7)]
    assert os.getpid() not in {pid for _, pid in out}  # every task ran in a worker
    assert map_tasks(_square_and_pid, [3], workers=2) == [(9, os.getpid())]  # one task: no pool to start
    for bad in (0, MAX_WORKERS + 1, 1.5, True):
        with pytest.raises(InvalidValue, match="workers"):
            map_tasks(_square_and_pid, [1, 2], workers=bad)


def test_a_failing_task_raises_its_error_and_stops_the_other_workers_at_once():
    from wavecat.orchestrator.studies.processes import map_tasks

    before = {p.pid for p in multiprocessing.active_children()}
    t0 = time.monotonic()
    with pytest.raises(ZeroDivisionError, match="the task's own error"):
        map_tasks(_sleep_or_fail, ["60", "fail"], workers=2)
    assert time.monotonic() - t0 < 30.0  # not the 60 s of the sleeping task
    deadline = time.monotonic() + 10.0
    while {p.pid for p in multiprocessing.active_children()} - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not {p.pid for p in multiprocessing.active_children()} - before  # no worker left running


def test_seastate_rows_and_speeds_held_on_two_workers_are_the_one_workers(systems_dir):
    from wavecat.orchestrator.studies.operability import held_speeds_of
    from wavecat.orchestrator.studies.sea_study import seastate_studies, study_loops

    loops = study_loops(systems_dir, "paper-as-printed")
    kw = {"loops": loops, "stop_time": 4.0, "transient": 1.0, "speed_kn": 15.0}
    one = seastate_studies([3, 5], workers=1, **kw)
    two = seastate_studies([3, 5], workers=2, **kw)
    assert [s.code for s in two] == [3, 5]
    for a, b in zip(one, two, strict=True):
        assert [r.label for r in a.rows] == [r.label for r in b.rows] == ["passive", "LQR, paper's e",
                                                                         "LQR, GA optimum"]  # fmt: skip
        np.testing.assert_equal(a.rows, b.rows)  # NaN equal to NaN (a figure the linear water does not measure)
        for label in a.runs:
            assert np.array_equal(a.runs[label].data, b.runs[label].data)
    assert one[0].rows[0].rms != one[1].rows[0].rms  # two seas, not one twice
    held_one = held_speeds_of(one[:1], criterion=0.5, loops=loops, workers=1)
    held_two = held_speeds_of(one[:1], criterion=0.5, loops=loops, workers=2)
    np.testing.assert_equal([[h._replace(row=None) for h in s] for s in held_one],
                            [[h._replace(row=None) for h in s] for s in held_two])  # fmt: skip
    assert all(len(h.tried) >= 1 for s in held_two for h in s)


def test_compare_and_the_lag_study_on_two_workers_are_the_one_workers(systems_dir):
    from wavecat.orchestrator.studies.compare import compare_systems
    from wavecat.orchestrator.studies.lag import actuator_lag_study
    from wavecat.orchestrator.studies.loops import LoopPair

    loops = LoopPair.read(systems_dir)
    one = compare_systems(loops=loops, stop_time=3.0, transient=0.5, workers=1)
    two = compare_systems(loops=loops, stop_time=3.0, transient=0.5, workers=2)
    assert one.passive == two.passive and one.controlled == two.controlled
    np.testing.assert_equal(one.validity, two.validity)
    assert np.array_equal(one.runs["controlled"].data, two.runs["controlled"].data)
    kw = {"loops": loops, "stop_time": 2.0, "transient": 0.5, "conductances": (1e-6, 1e-7, 1e-8)}
    lag_one, lag_two = actuator_lag_study(workers=1, **kw), actuator_lag_study(workers=2, **kw)
    assert lag_one["passive"] == lag_two["passive"] and lag_one["rows"] == lag_two["rows"]
    assert [r.actuator for r in lag_two["rows"]] == ["ideal", "pneumatic", "pneumatic", "pneumatic"]
    assert math.isnan(lag_two["rows"][0].conductance) and lag_two["rows"][3].conductance == 1e-8
