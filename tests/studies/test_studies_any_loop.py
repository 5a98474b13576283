"""The GA's fitness, the optimizer and the lag study on the half and whole vessel, checked by hand.

The references here name the shipped components and the FMUs' variables themselves (not through
`wavecat.orchestrator.studies.roles`), so a role that points at the wrong column fails them.
"""

import math

import numpy as np
import pytest

from wavecat.analysis import RmsResult, fitness
from wavecat.ga import GaOptions
from wavecat.presets import PRESETS

pytestmark = pytest.mark.usefixtures("fmu_dir")

WHOLE = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")


def _by_hand(data: np.ndarray, ends, transient: float, controlled: bool) -> RmsResult:
    """The indicators of the shipped half or whole loop, from its variables: the root mean square over the ends."""
    keep = data["time"] >= transient

    def ms(col):
        return float(np.mean(data[col][keep] ** 2))

    acc = [ms(f"vessel.acc_{e}") for e in ends]
    travel = [ms(f"vessel.travel_{e}") for e in ends]
    gap = [float(np.mean((data[f"vessel.zu_{e}"] - data[f"wave_{e}.w"])[keep] ** 2)) for e in ends]
    u = [ms(f"controller.U_cmd_{e}") for e in ends] if controlled else [0.0]
    return RmsResult(*(math.sqrt(float(np.mean(v))) for v in (acc, travel, gap, u)))


def test_cosim_fitness_of_the_whole_vessel_is_its_record_by_hand(systems_dir):
    from wavecat.orchestrator.cosim import Simulation
    from wavecat.orchestrator.studies.cosim_fitness import CosimFitness, CosimSettings

    s = CosimSettings(systems_dir=str(systems_dir), vessel="whole", stop_time=3.0, transient=0.5, wave_seed=5)
    sc = PRESETS["paper-reported"]
    f = CosimFitness(sc, s)
    ev = f.evaluate(sc.weights.e)
    assert ev.error is None
    cols = [f"vessel.{v}_{e}" for e in WHOLE for v in ("acc", "travel", "zu")] + [f"wave_{e}.w" for e in WHOLE]
    loops = s.loops()
    runs = {}
    for controlled in (False, True):
        record = cols + ([f"controller.U_cmd_{e}" for e in WHOLE] if controlled else [])
        with Simulation(loops.system(controlled), record=record) as sim:
            runs[controlled] = sim.run(stop_time=3.0, start_values=s.start_values(sc, controlled)).data
    passive, controlled = (_by_hand(runs[k], WHOLE, 0.5, k) for k in (False, True))
    for k in RmsResult._fields:
        assert getattr(f.passive, k) == pytest.approx(getattr(passive, k), rel=1e-12, abs=1e-300)
        assert getattr(ev.rms, k) == pytest.approx(getattr(controlled, k), rel=1e-12)
    assert ev.value == pytest.approx(fitness(passive, controlled, sc.weights.e).value, rel=1e-12)
    f.close()


def test_a_diverging_whole_vessel_candidate_fails_graded_and_names_its_end(systems_dir):
    from wavecat.analysis import FAILED_FITNESS
    from wavecat.orchestrator.studies.cosim_fitness import CosimFitness, CosimSettings

    s = CosimSettings(systems_dir=str(systems_dir), vessel="whole", stop_time=2.0, transient=0.5)
    f = CosimFitness(PRESETS["paper-reported"], s)
    ev = f.evaluate((636961.69, 269786.72, 40973.53))  # the first of the GA's initial population: a 5 ms loop diverges
    f.close()
    assert ev.error is not None and ev.rms is None
    assert "pontoon" in ev.error or "diverges" in ev.error
    assert FAILED_FITNESS <= ev.value <= 2 * FAILED_FITNESS


@pytest.mark.long
def test_the_analytic_ga_on_the_whole_vessel_is_the_vessel_fitness(tmp_path):
    """run_optimize's analytic backend on the whole vessel: its best candidate is VesselFitness's, by hand."""
    from wavecat.orchestrator.studies.cosim_fitness import CosimSettings
    from wavecat.orchestrator.studies.optimize import OptimizeConfig, run_optimize
    from wavecat.orchestrator.studies.optimize_report import write_report
    from wavecat.vessel_analysis import VesselFitness, group_rms
    from wavecat.vessels import Layout, VesselModel

    cfg = OptimizeConfig(fitness="analytic", cosim=CosimSettings(vessel="whole"), ga=GaOptions())  # Table 2
    r = run_optimize(cfg, tmp_path / "run", progress=False)
    sc = PRESETS["paper-as-printed"]
    # the paper's 2.4 m pontoons: the layout's own defaults, built here without the shipped systems' rules
    model = VesselModel("whole", sc.vessel, Layout())
    ref = VesselFitness(model, sc.weights.R, sc.wave)
    assert r.evaluation.value == pytest.approx(ref.evaluate(r.e).value, rel=1e-12)
    assert r.evaluation.rms == pytest.approx(tuple(group_rms(model, ref.evaluate(r.e).rms)), rel=1e-12)
    assert r.evaluation.value < ref.evaluate(sc.weights.e).value  # the GA beats the paper's e
    paths = write_report(r, figures=False)
    md = paths["markdown"].read_text()
    assert "whole vessel" in md and "K: 4 × " in md and "not modelled" in md


@pytest.mark.long
def test_the_lag_study_on_the_half_vessel_is_the_comparison_with_its_ideal_actuator(systems_dir):
    from wavecat.orchestrator.studies.compare import compare_systems, pair_names
    from wavecat.orchestrator.studies.lag import actuator_lag_study
    from wavecat.orchestrator.studies.loops import LoopPair

    loops = LoopPair.read(systems_dir, names=pair_names("half"))
    sc = PRESETS["paper-as-printed"]
    study = actuator_lag_study(sc, (1e-8,), loops=loops, stop_time=4.0, transient=1.0)
    ideal, slow = study["rows"]
    ref = compare_systems(sc, loops=loops, stop_time=4.0, transient=1.0, seed=1, overrides={"pontoon": {"mode": "gas"}})
    for k in ("acc", "travel", "pontoon"):
        assert ideal.reduction_pct[k] == pytest.approx(ref.reduction_pct[k], rel=1e-12)
    assert ideal.tracking == 0.0 and ideal.rms_u_act == pytest.approx(ideal.rms_u_cmd)
    assert study["vessel"] == "half"
    # both ends' valves are slow: neither end's force follows its demand
    assert slow.tracking > 0.5 and slow.reduction_pct["acc"] < 0.5 * ideal.reduction_pct["acc"]


@pytest.mark.long
def test_compare_on_the_half_vessel_gives_the_points_reductions_of_the_exact_loop(systems_dir):
    """Section 4's second point, co-simulated: the paper's vessel as a half vessel on eq (3) and the paper's water,
    the MIMO LQR's reduction of the vertical acceleration at the centre, the bow and the seat. Each point's RMS is
    its FMU variable's by hand, and lands on the continuous loop's (eq 3 met by both ends with the aft end's delay,
    `wavecat.vessel_analysis.eq3_rms`, built here from Table 1 and the default layout) within the 200 s record's
    scatter."""
    from wavecat.orchestrator.studies.compare import compare_systems, pair_names
    from wavecat.orchestrator.studies.loops import LoopPair
    from wavecat.vessel_analysis import eq3_rms, mimo_lqr
    from wavecat.vessels import MODEL_LENGTH, Layout, VesselModel, craft_points

    sc = PRESETS["paper-as-printed"]
    cmp = compare_systems(sc, loops=LoopPair.read(systems_dir, names=pair_names("half")), stop_time=200.0,
                          transient=5.0, seed=1)  # fmt: skip
    model = VesselModel("half", sc.vessel, Layout(), craft_points(MODEL_LENGTH))
    exact = [eq3_rms(model, sc.wave, K) for K in (None, mimo_lqr(model, sc.weights, sc.wave).K)]
    assert set(cmp.points) == {"centre", "bow", "seat"}
    for name, p in cmp.points.items():
        for key, run in (("passive", "passive"), ("controlled", "controlled")):
            d = cmp.runs[run].data
            keep = d["time"] >= 5.0
            assert p[key] == pytest.approx(math.sqrt(float(np.mean(d[f"vessel.acc_{name}"][keep] ** 2))), rel=1e-12)
        assert p["passive"] == pytest.approx(exact[0][f"acc_{name}"], rel=0.06), name
        assert p["controlled"] == pytest.approx(exact[1][f"acc_{name}"], rel=0.06), name
        cut = 100 * (1 - exact[1][f"acc_{name}"] / exact[0][f"acc_{name}"])
        assert p["lyapunov_reduction_pct"] == pytest.approx(cut, rel=1e-9)
        assert p["reduction_pct"] == pytest.approx(cut, abs=2.5), name
    # the bow pitches: it sees half as much again as the centre, and the points are not one signal
    assert cmp.points["bow"]["passive"] > 1.5 * cmp.points["centre"]["passive"]
    assert cmp.as_dict()["seed"] == 1 and cmp.as_dict()["points"] == cmp.points
