"""The GA over co-simulations (wavecat.orchestrator.studies.optimize): exact fitness, executors, resume, CLI."""

import dataclasses
import json
import math
import signal
import time

import numpy as np
import pytest

from wavecat.analysis import FAILED_FITNESS, fitness
from wavecat.analysis import RmsResult as Rms
from wavecat.exceptions import InvalidValue
from wavecat.ga import GaOptions
from wavecat.orchestrator.studies.cosim_fitness import CosimFitness, CosimSettings
from wavecat.orchestrator.studies.executors import Interrupted
from wavecat.orchestrator.studies.optimize import OptimizeConfig, run_optimize
from wavecat.orchestrator.studies.optimize_report import write_report
from wavecat.presets import PRESETS
from wavecat.sampled import CoupledLoop
from wavecat.waves import WaveGenerator

from fmu_util import all_gone

PAPER_E = (951632.4648260964, 6.581172322675923, 15.251)
OTHER_E = (2000.0, 50000.0, 40.0)


@pytest.fixture(scope="module")
def settings(systems_dir):
    return CosimSettings(systems_dir=str(systems_dir), stop_time=4.0, transient=1.0, wave_seed=3)


def _rms(out, keep):
    return Rms(*(float(np.sqrt(np.mean(out[k][keep] ** 2))) for k in ("acc", "travel", "pontoon", "U")))


def test_cosim_fitness_is_the_exact_loop_on_the_common_wave(settings):
    """Independent reference: the wave sampled by wavecat.waves, the loop by wavecat.sampled."""
    sc = PRESETS["paper-reported"]
    h, d, n = settings.base_step, 2, int(round(settings.stop_time / settings.base_step))
    gen = WaveGenerator(sc.wave, seed=settings.wave_seed)
    w = np.concatenate([[gen.w], gen.advance(h, n)])
    keep = np.arange(n + 1) * h >= settings.transient
    passive = _rms(CoupledLoop(sc, h, 1, controlled=False).run(w), keep)
    tuned = sc.replace(e1=OTHER_E[0], e2=OTHER_E[1], e3=OTHER_E[2])
    controlled = _rms(CoupledLoop(tuned, h, d, controlled=True).run(w), keep)
    fit = CosimFitness(PRESETS["paper-reported"], settings)
    try:
        ev = fit.evaluate(OTHER_E)
    finally:
        fit.close()
    assert ev.error is None
    np.testing.assert_allclose(np.array(fit.passive)[:3], np.array(passive)[:3], rtol=1e-10)
    np.testing.assert_allclose(np.array(ev.rms)[:3], np.array(controlled)[:3], rtol=1e-10)
    assert ev.value == pytest.approx(fitness(passive, controlled, OTHER_E).value, rel=1e-10)


def test_reset_between_candidates_equals_fresh_instances(settings):
    fit = CosimFitness(PRESETS["paper-as-printed"], settings)
    try:
        a1, b1, a2 = fit.evaluate(PAPER_E), fit.evaluate(OTHER_E), fit.evaluate(PAPER_E)
        runs = fit.sim.runs
    finally:
        fit.close()
    fresh = CosimFitness(PRESETS["paper-as-printed"], settings, passive=fit.baseline)
    try:
        b2 = fresh.evaluate(OTHER_E)
    finally:
        fresh.close()
    assert runs == 3  # one Simulation, reset between runs
    assert a1.value == a2.value and b1.value == b2.value and a1.value != b1.value  # bit for bit


def test_a_failed_candidate_gets_the_graded_penalty_and_the_run_goes_on(settings):
    fit = CosimFitness(PRESETS["paper-as-printed"], settings)
    slow = CosimFitness(
        PRESETS["paper-as-printed"], CosimSettings(**{**settings.__dict__, "timeout": 1e-9}), fit.baseline
    )
    try:
        timed_out = slow.evaluate(PAPER_E)
        diverged = fit.evaluate((1e6, 1e6, 1e6))  # a sampled LQR with too high gains at 10 ms
        rejected = fit.evaluate((-1.0, 1.0, 1.0))  # the controller FMU refuses e1 < 0 (fmi2Error)
        good, again = fit.evaluate(PAPER_E), fit.evaluate(PAPER_E)
    finally:
        slow.close()
        fit.close()
    assert "timeout" in timed_out.error and timed_out.value >= FAILED_FITNESS
    assert "the loop diverges" in diverged.error and FAILED_FITNESS < diverged.value < 2 * FAILED_FITNESS
    assert "e1 = -1.0" in rejected.error and rejected.value == 2 * FAILED_FITNESS
    assert good.error is None and good.value < 3 and good.value == again.value


def test_a_diverging_candidate_stops_when_its_states_leave_the_bound(settings):
    """The same candidate without the watch runs on until its outputs overflow, much later."""
    from wavecat.tuning import DIVERGENCE_BOUND

    longer = CosimSettings(**{**settings.__dict__, "stop_time": 30.0})
    fit = CosimFitness(PRESETS["paper-as-printed"], longer)
    try:
        values = {c: dict(v) for c, v in fit.values.items()}
        values["controller"].update(e1=1e6, e2=1e6, e3=1e6)
        unwatched = fit.sim.run(stop_time=longer.stop_time, start_values=values)
        ev = fit.evaluate((1e6, 1e6, 1e6))
        again = fit.evaluate(PAPER_E)  # the FMUs stayed loaded and sound
    finally:
        fit.close()
    assert "left +-1 m: the loop diverges" in ev.error
    survived = 2.0 - ev.value / FAILED_FITNESS  # failed_evaluation: FAILED_FITNESS (2 - completed)
    t_unwatched = float(unwatched.data["time"][-1])
    assert "is not finite" in unwatched.error and 0.0 < survived * longer.stop_time < t_unwatched
    d = unwatched.data
    crossed = np.argmax(~((np.abs(d["vessel.travel"]) <= DIVERGENCE_BOUND)
                          & (np.abs(d["vessel.zu"] - d["wave.w"]) <= DIVERGENCE_BOUND)))  # fmt: skip
    # the penalty is graded by the first sample beyond the bound (the run stops at the next watch)
    assert survived * longer.stop_time == pytest.approx(d["time"][crossed], abs=1e-9)
    assert again.error is None and again.value < 3


def test_the_penalty_ranks_loops_that_diverge_within_one_watch_period(settings):
    """With the paper-reported R every initial candidate of Table 2 leaves the bound within the first
    second (one watch period of 200 base steps): their penalties still differ, the faster divergence
    ranking last, so the GA has a direction (make run's GA found no stable loop when they were equal)."""
    from wavecat.orchestrator.cosim import WATCH_STEPS

    fit = CosimFitness(PRESETS["paper-reported"], settings)
    try:
        fast, slow = fit.evaluate((1e6, 1e6, 1e6)), fit.evaluate((636961.69, 269786.72, 40973.53))
    finally:
        fit.close()
    period = WATCH_STEPS * settings.base_step
    t_fast, t_slow = ((2.0 - ev.value / FAILED_FITNESS) * settings.stop_time for ev in (fast, slow))
    assert "the loop diverges" in fast.error and "the loop diverges" in slow.error
    assert 0 < t_fast < t_slow < period  # both within the first watch period, distinct and ordered
    assert fast.value > slow.value


def test_a_worker_builds_its_backend_once_and_reuses_it(settings):
    from wavecat.orchestrator.studies import cosim_fitness as optimize

    spec = optimize.FitnessSpec("cosim", PRESETS["paper-as-printed"], settings, None)
    try:
        first = optimize.evaluate_chunk(spec, np.array([PAPER_E, OTHER_E]))
        backend = optimize._BACKEND[spec]
        dirs = dict(backend.sim._dirs)
        second = optimize.evaluate_chunk(spec, np.array([OTHER_E]))
        assert optimize._BACKEND[spec] is backend and backend.sim.runs == 3  # no new instances
        assert backend.sim._dirs == dirs  # no re-extraction
        assert second[0].value == first[1].value
    finally:
        optimize.close_backends()


def _config(settings, **kw):
    ga = GaOptions(population_size=6, elite_count=1, max_generations=2)
    return OptimizeConfig(fitness="cosim", space="log10", seed=11, ga=ga, cosim=settings, **kw)


def _same(a, b):
    assert a.e == b.e and a.evaluation.value == b.evaluation.value and a.evaluations == b.evaluations
    np.testing.assert_array_equal(a.best, b.best)
    np.testing.assert_array_equal(a.mean, b.mean)


@pytest.fixture(scope="module")
def reference_run(settings, tmp_path_factory):
    return run_optimize(_config(settings), tmp_path_factory.mktemp("ref"), progress=False)


def test_two_worker_processes_give_the_in_process_result(settings, reference_run, tmp_path):
    par = run_optimize(_config(settings), tmp_path, workers=2, progress=False)
    _same(par, reference_run)
    assert par.evaluations == 6 + 2 * 5
    logged = (tmp_path / "evaluations.csv").read_text().splitlines()
    assert len(logged) == 1 + par.evaluations


def test_a_dask_local_cluster_gives_the_in_process_result(settings, reference_run, tmp_path):
    import dask  # the test extras install dask.distributed
    import distributed

    scratch = dask.config.set({"temporary-directory": str(tmp_path / "dask")})  # its scratch space and locks
    with scratch, distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                           dashboard_address=None, silence_logs=50) as cluster:  # fmt: skip
        res = run_optimize(_config(settings), tmp_path / "run", scheduler=cluster.scheduler_address, progress=False)
    _same(res, reference_run)


def test_stopped_and_resumed_equals_uninterrupted(settings, reference_run, tmp_path):
    with pytest.raises(Interrupted):
        run_optimize(_config(settings), tmp_path, stop_after=1, progress=False)
    ck = json.loads((tmp_path / "checkpoint.json").read_text())
    assert ck["state"]["generation"] == 1
    with pytest.raises(ValueError, match="already holds a run"):
        run_optimize(_config(settings), tmp_path, progress=False)
    analytic = dataclasses.replace(_config(settings), fitness="analytic")
    with pytest.raises(ValueError, match="already holds a run"):  # nor does an analytic run replace it
        run_optimize(analytic, tmp_path, progress=False)
    res = run_optimize(None, tmp_path, resume=True, progress=False)
    _same(res, reference_run)
    gens = json.loads((tmp_path / "generations.json").read_text())
    assert [g["generation"] for g in gens] == [0, 1, 2]


def test_report_files(settings, reference_run):
    paths = write_report(reference_run, report_stop_time=5.0)
    for key in ("json", "markdown", "figure15", "figure16", "figure17", "compare_csv", "compare_json"):
        assert paths[key].is_file() and paths[key].stat().st_size > 0, key
    rep = json.loads(paths["json"].read_text())
    assert rep["table"]["acc"]["paper_reported_pct"] == 85.82
    assert rep["fitness_agreement"]["run"] == reference_run.evaluation.value
    assert len(rep["K"]) == 5 and rep["evaluations"] == reference_run.evaluations
    assert "| cabin acceleration" in paths["markdown"].read_text()


def test_overrides_reach_the_controlled_system_and_spare_the_passive_actuator(settings):
    import dataclasses

    s = dataclasses.replace(settings, overrides=(("pontoon", "mode", "gas"), ("pontoon", "actuator", "pneumatic")))
    sc = PRESETS["paper-as-printed"]
    assert s.start_values(sc, True)["pontoon"]["actuator"] == "pneumatic"
    assert (
        s.start_values(sc, False)["pontoon"]["mode"] == "gas" and "actuator" not in s.start_values(sc, False)["pontoon"]
    )
    back = OptimizeConfig.from_dict(json.loads(json.dumps(OptimizeConfig(cosim=s).to_dict())))
    assert back.cosim == s
    with pytest.raises(ValueError, match="override"):
        CosimSettings(overrides=(("pontoon", "mode"),))
    with pytest.raises(InvalidValue, match="overrides = 'ship' is invalid: must be a component .*wave, pontoon"):
        dataclasses.replace(settings, overrides=(("ship", "x", 1),)).start_values(sc, True)


def test_a_role_override_reaches_every_end_of_the_whole_vessel(settings):
    """`pontoon` stands for each of the four pontoons; the passive system's keep the ideal actuator."""
    import dataclasses

    s = dataclasses.replace(settings, vessel="whole", overrides=(("pontoon", "mode", "floating"),
                                                                 ("pontoon", "actuator", "pneumatic")))  # fmt: skip
    sc = PRESETS["wamv-12m"]
    ends = [f"pontoon_{e}" for e in ("fore_port", "fore_starboard", "aft_port", "aft_starboard")]
    controlled, passive = s.start_values(sc, True), s.start_values(sc, False)
    assert [controlled[p]["mode"] for p in ends] == ["floating"] * 4
    assert [controlled[p]["actuator"] for p in ends] == ["pneumatic"] * 4
    assert [passive[p]["mode"] for p in ends] == ["floating"] * 4
    assert not any("actuator" in passive[p] for p in ends)


@dataclasses.dataclass(frozen=True)
class _HangingSpec:
    """A backend whose evaluations never come back (a stuck worker)."""

    cosim: None = None
    deaf: bool = False  #: the worker ignores SIGTERM too (stuck inside native code, say)

    def build(self):
        def hang(E):
            if self.deaf:
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
            time.sleep(600)

        return hang


@pytest.mark.parametrize("deaf", [False, True], ids=["terminated", "killed"])
def test_a_stuck_worker_is_a_named_error_within_the_deadline_and_the_workers_stop(deaf):
    from wavecat.orchestrator.cosim import RunFailed
    from wavecat.orchestrator.studies.executors import Executor, Sigint, Stuck, batch_deadline

    assert batch_deadline(_HangingSpec(), chunks=8, chunk_size=3, workers=2) == 4 * 3 * 10.0 + 120.0
    ex = Executor(workers=2)
    started = time.perf_counter()
    try:
        with pytest.raises(Stuck) as err, Sigint() as sigint:
            ex.evaluate(_HangingSpec(deaf=deaf), np.ones((4, 3)), sigint, lambda n: None, deadline=1.0)
        assert isinstance(err.value, RunFailed) and "did not come back within 1 s" in str(err.value)
        procs = list(ex.pool._processes.values())
    finally:
        ex.close()
    assert time.perf_counter() - started < 15.0  # neither the batch nor the close waited for the workers
    pids = [str(p.pid) for p in procs]  # not is_alive(): the pool's manager thread reaps a broken pool's workers
    assert len(pids) == 2 and all_gone(pids, within=5), "the stuck workers outlived the run"


def test_the_stored_ga_optima_beat_the_papers_weights_in_the_gas_own_fitness(systems_dir):
    """presets.TUNED_WEIGHTS are the cosim GA's optima (make run reproduces them): in that fitness they are
    feasible and better than the paper's e, for both presets."""
    from wavecat.presets import TUNED_WEIGHTS

    settings = CosimSettings(systems_dir=str(systems_dir))  # the GA's defaults: 5 ms / 10 ms, 50 s
    for preset, e in TUNED_WEIGHTS.items():
        fit = CosimFitness(PRESETS[preset], settings)
        try:
            tuned, paper = fit.evaluate(e), fit.evaluate(PRESETS[preset].weights.e)
        finally:
            fit.close()
        assert tuned.fitness.feasible and tuned.value < paper.value, (preset, tuned.value, paper.value)


def test_the_generation_line_gives_the_feasible_count_and_their_mean_not_the_penalties():
    from wavecat.orchestrator.studies.optimize import generation_line

    row = {"generation": 3, "best": 0.99, "mean": 7.0e5, "mean_feasible": 1.25, "e1": 1.0, "e2": 2.0, "e3": 3.0,
           "evaluations": 370, "seconds": 12.5}  # fmt: skip
    line = generation_line(row, 30, 100)
    assert "30/100 feasible, mean 1.25" in line and "7e+05" not in line and "best 0.99" in line
    none = generation_line({**row, "best": 1.98e6, "mean_feasible": math.nan}, 0, 100)
    assert "none of 100 feasible (best is a penalty)" in none and "nan" not in none


def test_cosim_fitness_with_output_feedback_is_the_exact_lqg_loop_on_the_common_wave(settings):
    """The GA's candidates with the controller on the craft's sensors: the LQG loop of wavecat.lqg_loop on the same
    wave (wavecat.waves) and the sensors' noise (wavecat.sensors, CraftSensors' default seed 2), reset between
    candidates."""
    from wavecat.lqg_loop import EstimatedLoop
    from wavecat.sensors import SensorNoise

    lqg = dataclasses.replace(settings, feedback="output")
    sc = PRESETS["paper-reported"]
    h, d, n = lqg.base_step, 2, int(round(lqg.stop_time / lqg.base_step))
    gen = WaveGenerator(sc.wave, seed=lqg.wave_seed)
    w = np.concatenate([[gen.w], gen.advance(h, n)])
    keep = np.arange(n + 1) * h >= lqg.transient
    fit = CosimFitness(sc, lqg)
    try:
        evs = [fit.evaluate(e) for e in (PAPER_E, OTHER_E)]
    finally:
        fit.close()
    for e, ev in zip((PAPER_E, OTHER_E), evs, strict=True):
        loop = EstimatedLoop(sc.replace(e1=e[0], e2=e[1], e3=e[2]), h, d)
        noise = SensorNoise(loop.meas.std, loop.meas.bias, 2)
        ref = _rms(loop.run(w, np.array([noise.draw() for _ in range(n // d + 2)])), keep)
        assert ev.error is None
        np.testing.assert_allclose(np.array(ev.rms)[:3], np.array(ref)[:3], rtol=1e-9)


def test_the_craft_constraints_hold_a_candidate_to_its_budget_and_its_measured_time_on_the_stops(settings):
    """`--constraints craft` on the co-simulated 12 m craft in sea state 4 (its sea at full scale, as `wavecat
    seastate` meets it): a candidate's fitness is eq (19)'s penalty rule over its RMS U against the budget and its
    share of the time on the end stops as `indicators.validity` measures it on the same run (`roles.loop_contact`)."""
    from wavecat.craft import WAMV_12M
    from wavecat.design import craft_limits
    from wavecat.orchestrator.cosim import Simulation
    from wavecat.orchestrator.studies.roles import loop_contact, loop_rms
    from wavecat.spectra import KNOT
    from wavecat.waves import SpectralSea

    sc = PRESETS["wamv-12m"]
    craft = dataclasses.replace(settings, stop_time=12.0, transient=2.0, sea_state=4, constraints="craft",
                                force_at="strut", overrides=(("pontoon", "mode", "floating"),))  # fmt: skip
    full = SpectralSea.from_sea_state(4, speed=30.0 * KNOT, heading=180.0, scale=1.0, length=WAMV_12M.half_length)
    assert craft.sea(sc) == full
    fit = CosimFitness(sc, craft)
    limits = craft_limits(WAMV_12M)
    verdicts = []
    try:
        for e in ((1.8e5, 2e2, 1.2), (1.0, 1.0, 1.0)):
            ev = fit.evaluate(e)
            values = {c: dict(v) for c, v in fit.values.items()}
            values[fit.roles.controller].update(e1=e[0], e2=e[1], e3=e[2])
            with Simulation(craft.loops().controlled, record=craft.record(True)) as sim:
                r = sim.run(stop_time=craft.stop_time, start_values=values)
            rms = loop_rms(r.data, fit.roles, craft.transient)
            _, validity = loop_contact(r.data, fit.roles, craft.transient, 0.1, 1.0)
            expected = fitness(fit.passive, rms, e, constraints=limits.constraints(rms, validity.on_stops))
            assert ev.rms == rms and ev.value == pytest.approx(expected.value, rel=1e-12)
            verdicts.append(expected.feasible)
    finally:
        fit.close()
    assert verdicts == [True, False]  # the stiff strut keeps off the stops within the budget; the soft one does not
    with pytest.raises(InvalidValue, match="constraints"):  # the paper's model has no stroke or budget
        CosimFitness(PRESETS["paper-reported"], craft)
