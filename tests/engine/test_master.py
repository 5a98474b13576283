"""The multi-rate master: exact against the discrete model of the co-simulated loop, and its failure modes."""

import logging
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from wavecat.analysis import analyze
from wavecat.orchestrator.cosim import (
    SystemDescriptionError,
    feedthrough_order,
    read_system,
    simulate_system,
    write_ssd,
)
from wavecat.orchestrator.cosim import fmu_instance as execution
from wavecat.presets import PRESETS
from wavecat.sampled import CoupledLoop

CASES = [("semi_active", 10, True), ("semi_active_single_rate", 1, True), ("passive", 1, False)]


@pytest.mark.parametrize("schedule", ["zero-delay", "jacobi"])
@pytest.mark.parametrize("system, decimation, controlled", CASES)
def test_cosimulation_equals_the_discrete_loop(systems_dir, system, decimation, controlled, schedule):
    r = simulate_system(read_system(systems_dir / f"{system}.ssd"), stop_time=4.0, schedule=schedule)
    assert r.error is None and r.steps == 4000
    d = r.data
    np.testing.assert_array_equal(d["time"], np.arange(4001) * 0.001)  # integer time grid
    ref = CoupledLoop(PRESETS["paper-as-printed"], 0.001, decimation, schedule, controlled).run(d["wave.w"])
    pairs = [("vessel.zs_ddot", "acc"), ("vessel.travel", "travel"), ("vessel.zu", "zu"), ("pontoon.F", "F")]
    if controlled:
        pairs.append(("controller.U_cmd", "U"))
    for col, key in pairs:
        scale = np.abs(ref[key]).max()
        np.testing.assert_allclose(d[col], ref[key], rtol=0, atol=1e-12 * scale, err_msg=col)


def test_schedules_differ_and_the_controller_holds(systems_dir):
    s = read_system(systems_dir / "semi_active.ssd")
    zd = simulate_system(s, stop_time=1.0).data
    jc = simulate_system(s, stop_time=1.0, schedule="jacobi").data
    diff = np.abs(zd["vessel.zs_ddot"] - jc["vessel.zs_ddot"]).max() / np.abs(zd["vessel.zs_ddot"]).max()
    assert 1e-4 < diff < 0.5
    # the controller samples at t_0, t_10, ...; its output, recorded after each base step, holds
    # over t_(10j+1) .. t_(10j+10) and changes between blocks
    blocks = zd["controller.U_cmd"][1:1001].reshape(100, 10)
    assert np.all(blocks == blocks[:, :1]) and np.all(np.diff(blocks[:, 0]) != 0)


def test_exact_coupling_bias_of_the_cosimulated_loop():
    sc = PRESETS["paper-as-printed"]
    a = analyze(sc)
    lqr = np.array(CoupledLoop(sc, 0.001, 1).stationary_rms()) / np.array(a.controlled) - 1
    assert np.all(np.abs(lqr) < 0.005), lqr  # single-rate LQR (stiffness-coupled): within 0.5 % of Lyapunov

    def passive(h, stiffness):
        r = CoupledLoop(sc, h, 1, controlled=False, stiffness=stiffness).stationary_rms()
        return np.array(r)[:3] / np.array(a.passive)[:3] - 1

    held = passive(0.001, False)
    assert np.all((0.015 < held) & (held < 0.03)), held  # a held spring force: +2 to +3 % (docs/coupling.md)
    assert np.all(np.abs(passive(0.0005, False)) < 0.6 * np.abs(held))  # the bias is O(h)
    coupled = passive(0.001, True)
    assert np.all(np.abs(coupled) < 0.005), coupled  # the stiffness-corrected contact: below 0.5 %
    held_lqr = np.array(CoupledLoop(sc, 0.001, 1, stiffness=False).stationary_rms()) / np.array(a.controlled) - 1
    assert np.all(np.abs(lqr) <= np.abs(held_lqr) + 1e-4)


@pytest.mark.long
def test_long_cosimulation_matches_the_exact_discrete_statistics(systems_dir):
    sc = PRESETS["paper-as-printed"]
    r = simulate_system(read_system(systems_dir / "semi_active_single_rate.ssd"), stop_time=305.0)
    d = r.data[r.data["time"] >= 5.0]
    y = np.column_stack([d["vessel.zs_ddot"], d["vessel.travel"], d["vessel.zu"] - d["wave.w"], d["controller.U_cmd"]])
    got = np.sqrt(np.mean(y**2, axis=0))
    batches = (y[: len(y) // 30 * 30] ** 2).reshape(30, -1, 4).mean(axis=1)
    se = 0.5 * batches.std(axis=0, ddof=1) / math.sqrt(30) / batches.mean(axis=0)
    exact = np.array(CoupledLoop(sc, 0.001, 1).stationary_rms())
    assert np.all(np.abs(got / exact - 1) < 4 * se), (got / exact - 1, se)


def test_fmu_error_at_initialization_stops_the_run(systems_dir, caplog, monkeypatch):
    closed = []
    original = execution.FmuInstance.close
    monkeypatch.setattr(execution.FmuInstance, "close", lambda self: (closed.append(self.name), original(self)))
    with caplog.at_level(logging.ERROR):
        r = simulate_system(read_system(systems_dir / "semi_active.ssd"), stop_time=1.0,
                            start_values={"vessel": {"ms": -1.0}})  # fmt: skip
    assert r.error.startswith("vessel at t = 0 s: fmi2ExitInitializationMode")
    assert "ms = -1.0 kg is invalid" in r.error and len(r.data) == 0
    assert sorted(closed) == ["controller", "pontoon", "vessel", "wave"]
    assert any(rec.name == "wavecat.fmu.vessel" and "ms = -1.0" in rec.getMessage() for rec in caplog.records)


def test_shutdown_calls_terminate_only_where_fmi_allows_it(systems_dir, monkeypatch, caplog):
    """After an fmi2Error (or before initialization ended) an instance is only freed, never terminated."""
    terminated = []
    original = execution.FmuInstance.__init__

    def spy(self, *args, **kwargs):
        original(self, *args, **kwargs)
        real = self.slave.terminate
        self.slave.terminate = lambda: (terminated.append(self.name), real())[1]

    monkeypatch.setattr(execution.FmuInstance, "__init__", spy)
    with caplog.at_level(logging.WARNING):
        r = simulate_system(read_system(systems_dir / "semi_active.ssd"), stop_time=1.0,
                            start_values={"vessel": {"ms": -1.0}})  # fmt: skip
    assert r.error and "vessel" not in terminated  # it failed: freed only
    assert not any("not allowed" in rec.getMessage() or "during shutdown" in rec.getMessage() for rec in caplog.records)
    terminated.clear()
    r = simulate_system(read_system(systems_dir / "semi_active.ssd"), stop_time=0.1)
    assert r.error is None and sorted(terminated) == ["controller", "pontoon", "vessel", "wave"]


def test_non_finite_output_stops_the_run_and_keeps_the_record(fmu_dir, counter_fmu, tmp_path, monkeypatch):
    closed = []
    original = execution.FmuInstance.close
    monkeypatch.setattr(execution.FmuInstance, "close", lambda self: (closed.append(self.name), original(self)))
    comps = [("count", str(counter_fmu), 0.001, {}), ("pontoon", f"{fmu_dir}/PontoonGasSpring.fmu", 0.001, {})]
    path = write_ssd(tmp_path / "nan.ssd", "nan", comps, [("count", "y", "pontoon", "w")], 0.001, 1.0)
    r = simulate_system(read_system(path), record=["count.y", "pontoon.F"])
    assert r.error == "count at t = 0.5 s: output y = nan is not finite"
    assert len(r.data) == 500 and r.data["time"][-1] == pytest.approx(0.499)
    assert np.all(np.isfinite(r.data["pontoon.F"]))
    assert sorted(closed) == ["count", "pontoon"]


def test_bad_options(systems_dir):
    s = read_system(systems_dir / "semi_active.ssd")
    with pytest.raises(ValueError, match="schedule = 'gauss'"):
        simulate_system(s, schedule="gauss")
    with pytest.raises(ValueError, match="unknown component 'ship'"):
        simulate_system(s, start_values={"ship": {"ms": 1.0}})
    with pytest.raises(ValueError, match="vessel has no variable 'mass'"):
        simulate_system(s, start_values={"vessel": {"mass": 1.0}})
    with pytest.raises(ValueError, match="output_interval"):
        simulate_system(s, output_interval=0.0015)
    with pytest.raises(ValueError, match="stop_time"):
        simulate_system(s, stop_time=0.0)


def test_dependency_order_and_algebraic_loops(systems_dir, fmu_dir, tmp_path):
    order = feedthrough_order(read_system(systems_dir / "semi_active.ssd"))
    assert order.index("controller") < order.index("pontoon") < order.index("vessel")
    comps = [("pontoon", f"{fmu_dir}/PontoonGasSpring.fmu", 0.001, {}),
             ("controller", f"{fmu_dir}/LqrController.fmu", 0.001, {})]  # fmt: skip
    cons = [("pontoon", "F", "controller", "zs"), ("controller", "U_cmd", "pontoon", "U_cmd")]
    with pytest.raises(SystemDescriptionError, match="algebraic loop through feedthrough: pontoon -> controller"):
        feedthrough_order(read_system(write_ssd(tmp_path / "loop.ssd", "loop", comps, cons, 0.001, 1.0)))


LONG_RUNS = {"passive": False, "semi_active_single_rate": True}  #: system -> controlled


def _long_run(ssd):
    """2000 s at 1 ms after a 5 s transient: the RMS of the three indicators and their 40 batch means of y^2."""
    r = simulate_system(read_system(ssd), stop_time=2005.0, output_interval=0.005,
                        record=["vessel.zs_ddot", "vessel.travel", "vessel.zu", "wave.w"])  # fmt: skip
    if r.error is not None:
        return r.error, None, None
    d = r.data[r.data["time"] >= 5.0]
    y = np.column_stack([d["vessel.zs_ddot"], d["vessel.travel"], d["vessel.zu"] - d["wave.w"]])
    batches = (y[: len(y) // 40 * 40] ** 2).reshape(40, -1, 3).mean(axis=1)
    return None, np.sqrt(np.mean(y**2, axis=0)), batches


@pytest.fixture(scope="module")
def long_runs(systems_dir):
    """Both long runs at once, one per core (each is a single-threaded co-simulation of 2M steps)."""
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=len(LONG_RUNS), mp_context=ctx) as pool:
        yield {name: pool.submit(_long_run, systems_dir / f"{name}.ssd") for name in LONG_RUNS}


@pytest.mark.long
@pytest.mark.parametrize("system", LONG_RUNS)
def test_long_single_rate_cosimulation_within_2_percent_of_lyapunov(long_runs, system):
    """2000 s at 1 ms: relative standard error 0.4-1 % (batch means), coupling bias <= 0.2 % (docs/coupling.md)."""
    sc, controlled = PRESETS["paper-as-printed"], LONG_RUNS[system]
    error, got, batches = long_runs[system].result(timeout=900)
    assert error is None
    a = analyze(sc)
    lyapunov = np.array(a.controlled if controlled else a.passive)[:3]
    assert np.all(np.abs(got / lyapunov - 1) < 0.02), got / lyapunov - 1
    se = 0.5 * batches.std(axis=0, ddof=1) / math.sqrt(40) / batches.mean(axis=0)
    exact = np.array(CoupledLoop(sc, 0.001, 1, controlled=controlled).stationary_rms())[:3]
    assert np.all(np.abs(got / exact - 1) < 4 * se), (got / exact - 1, se)


@pytest.mark.parametrize("schedule", ["zero-delay", "jacobi"])
@pytest.mark.parametrize("system", ["passive", "semi_active", "semi_active_single_rate"])
def test_native_kernel_is_bit_identical_to_the_python_loop(systems_dir, system, schedule):
    """The C kernel and the Python loop, and the recorder sharing the kernel's values or fetching its own."""
    from wavecat.orchestrator.cosim import Simulation

    s = read_system(systems_dir / f"{system}.ssd")
    fast = simulate_system(s, stop_time=1.0, schedule=schedule, kernel="c").data  # gcc builds the FMUs: it is there
    slow = simulate_system(s, stop_time=1.0, schedule=schedule, kernel="python").data
    with Simulation(s, schedule=schedule, share=False, kernel="c") as sim:
        fetched = sim.run(stop_time=1.0, output_interval=0.002).data
    assert all(np.array_equal(fast[n], slow[n]) for n in fast.dtype.names)
    assert all(np.array_equal(fast[n][::2], fetched[n]) for n in fast.dtype.names)


@pytest.mark.parametrize("schedule", ["zero-delay", "jacobi"])
def test_a_base_step_finer_than_every_component_step_changes_nothing(systems_dir, schedule):
    """Every component at 1 ms (the controller at 10 ms) on a 0.5 ms base step: phases where no step starts
    (gets only) run in both kernels, and the run is the one on the 1 ms base step, bit for bit."""
    from wavecat.orchestrator.cosim import retime

    s = read_system(systems_dir / "semi_active.ssd")
    assert s.base_step == 0.001 and {c.step for c in s.components.values()} == {0.001, 0.01}
    ref = simulate_system(s, stop_time=0.5, schedule=schedule, output_interval=0.01).data
    for kernel in ("c", "python"):
        fine = simulate_system(retime(s, 0.0005), stop_time=0.5, schedule=schedule, output_interval=0.01,
                               kernel=kernel).data  # fmt: skip
        assert all(np.array_equal(fine[n], ref[n]) for n in ref.dtype.names), kernel


def test_non_finite_output_in_the_python_loop(fmu_dir, counter_fmu, tmp_path):
    comps = [("count", str(counter_fmu), 0.001, {}), ("pontoon", f"{fmu_dir}/PontoonGasSpring.fmu", 0.001, {})]
    path = write_ssd(tmp_path / "nan.ssd", "nan", comps, [("count", "y", "pontoon", "w")], 0.001, 1.0)
    r = simulate_system(read_system(path), record=["count.y", "pontoon.F"], kernel="python")
    assert r.error == "count at t = 0.5 s: output y = nan is not finite" and len(r.data) == 500


@pytest.mark.parametrize("kernel", ["native", "python loop"])
def test_a_watch_stops_the_run_and_the_fmus_stay_for_the_next(systems_dir, kernel):
    from wavecat.orchestrator.cosim import WATCH_STEPS, Simulation

    seen: list[float] = []

    def watch(rows):
        seen.extend(rows[:, 0])
        return "enough" if rows[-1, 0] >= 0.5 else None

    system = read_system(systems_dir / "semi_active.ssd")
    with Simulation(system, kernel="c" if kernel == "native" else "python") as sim:
        stopped = sim.run(stop_time=2.0, watch=watch)
        after = sim.run(stop_time=1.0)
        reference = simulate_system(system, stop_time=1.0).data
    base = system.base_step
    assert stopped.error == "semi_active at t = 0.6 s: enough"  # the first watch call at or after 0.5 s
    assert len(stopped.data) == round(0.6 / base) + 1 and stopped.steps < round(2.0 / base)
    assert np.allclose(seen, np.arange(len(seen)) * base) and len(seen) == len(stopped.data)  # each row once
    assert round(0.6 / base) % WATCH_STEPS == 0
    assert all(np.array_equal(after.data[n], reference[n]) for n in reference.dtype.names)
