"""The actuator table's tuned weights (`actuator_tuning`, `tuned.py`): stored by `make tune`, checked here."""

import dataclasses

import pytest

from wavecat.orchestrator.studies.actuator_tuning import TUNING, TUNING_SEED, case_key, tuning_config
from wavecat.orchestrator.studies.actuators import CASES, tuned_weights
from wavecat.orchestrator.studies.cosim_fitness import CosimFitness
from wavecat.orchestrator.studies.tuned import TUNED
from wavecat.params import InvalidValue
from wavecat.presets import PRESETS


def test_every_case_has_weights_tuned_with_todays_tuning_rules():
    """A change of `TUNING` (or a new case) without `make tune` fails here: the stored weights would not be the
    ones the rules make."""
    stored = TUNED["wamv-12m"]
    assert stored["tuning"] == TUNING and stored["wave_seed"] == TUNING_SEED
    assert set(stored["cases"]) == {case_key(c) for c in CASES}
    for case in CASES:
        assert tuned_weights("wamv-12m", case) == stored["cases"][case_key(case)]["e"]
    with pytest.raises(InvalidValue, match="preset"):
        tuned_weights("paper-reported", CASES[0])


def test_the_tuning_config_is_the_tables_craft_in_its_design_sea_on_another_record(systems_dir):
    cfg = tuning_config(CASES[3], systems=systems_dir)
    c = cfg.cosim
    assert (c.sea_state, c.speed_kn, c.heading, c.wave_seed) == (4, 30.0, 180.0, 2)
    assert (c.objective, c.constraints, c.force_at, c.strut_actuator) == ("wrms", "craft", "strut", "dissipative")
    assert ("pontoon", "mode", "floating") in c.overrides and ("controller", "saturate", True) in c.overrides
    assert cfg.ga.population_size == TUNING["population"] and cfg.ga.max_generations == TUNING["generations"]
    with pytest.raises(TypeError, match="speed"):
        tuning_config(CASES[0], speed=3)


@pytest.mark.long
@pytest.mark.parametrize("case", CASES, ids=case_key)
def test_each_stored_candidate_has_its_runs_fitness_and_beats_the_presets_weights(case, systems_dir):
    """The stored e, co-simulated again in its run's own fitness (`tuning_config`), has the value the run found;
    the preset's weights, in the same fitness, do worse (a penalised candidate worse still)."""
    entry = TUNED["wamv-12m"]["cases"][case_key(case)]
    cfg = tuning_config(case, systems=systems_dir)
    fit = CosimFitness(PRESETS["wamv-12m"], dataclasses.replace(cfg.cosim))
    try:
        tuned = fit.evaluate(entry["e"])
        preset = fit.evaluate(PRESETS["wamv-12m"].weights.e)
    finally:
        fit.close()
    assert tuned.error is None and tuned.value == pytest.approx(entry["fitness"], rel=1e-9)
    assert tuned.fitness.feasible == entry["feasible"]
    assert tuned.value < preset.value
