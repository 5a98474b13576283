"""Each controller of `wavecat actuators` tuned for the craft it rides on (issue 32 §3, `make tune`).

The table's controllers are the paper's LQR (and its LQG) with the preset's weights. A designer tunes each for
the craft in its design sea, for what the crew feels, within what the craft can give. `tune_case` runs the GA of
`wavecat optimize` over co-simulations of the 12 m craft (`TUNING`):

- **the water and the actuator of the table**: the floating pontoon, the force clipped at the table's budget,
  the force where the case puts it (pontoon or strut), active or a damper, state or output feedback;
- **the objective**: ISO 2631-1's Wk-weighted RMS at the seat (``wrms``), against the passive suspension;
- **the constraints**: the craft's (`wavecat.design`, ``--constraints craft``): RMS U within the force budget,
  the struts on their end stops at most 1 % of the time;
- **another wave record** than the table's (`TUNING_SEED` against the table's seed 1): the table judges each
  controller on a sea it was not tuned on.

`make tune` writes the weights into `tuned.py` (`write_tuned`), which the table reads; CI checks that each stored
candidate has, in its own fitness, the value its run found and beats the preset's weights
(`tests/studies/test_actuator_tuning.py`). Every GA run keeps its folder (logs, checkpoint, Figure 15).
"""

from __future__ import annotations

import pprint
from pathlib import Path
from typing import Any

from wavecat.ga import GaOptions
from wavecat.presets import PRESETS

from ..fmubuild import SYSTEMS_DIR
from .actuators import TUNING, TUNING_SEED, case_key
from .cosim_fitness import CosimSettings
from .sea_study import CRAFT_BASE_STEP, clip_values

__all__ = ["TUNING", "TUNING_SEED", "case_key", "tuning_config", "tune_case", "write_tuned"]

TUNED_PY = Path(__file__).with_name("tuned.py")


def tuning_config(case, preset: str = "wamv-12m", systems: Path | None = None, **tuning: Any):
    """The `OptimizeConfig` of one case (`TUNING`, with `tuning` in its place where given)."""
    from .optimize import OptimizeConfig

    t = {**TUNING, **tuning}
    unknown = set(tuning) - set(TUNING)
    if unknown:
        raise TypeError(f"tuning_config() got unexpected keyword arguments: {', '.join(sorted(unknown))}")
    clip = clip_values(PRESETS[preset], t["force_limit"])
    overrides = (("pontoon", "mode", t["water"]), *(("controller", k, v) for k, v in clip.items()))
    cosim = CosimSettings(systems_dir=str(systems or SYSTEMS_DIR), base_step=CRAFT_BASE_STEP, controller_step=0.01,
                          stop_time=t["stop_time"], transient=t["transient"], wave_seed=TUNING_SEED,
                          overrides=overrides, objective=t["objective"], constraints=t["constraints"],
                          sea_state=t["state"], speed_kn=t["speed_kn"], heading=t["heading"], feedback=case.feedback,
                          force_at=case.force_at, strut_actuator=case.strut_actuator, timeout=600.0)  # fmt: skip
    ga = GaOptions(population_size=t["population"], elite_count=max(1, t["population"] // 10),
                   max_generations=t["generations"], max_stall_generations=t["generations"])  # fmt: skip
    return OptimizeConfig(method="ga", fitness="cosim", preset=preset, space=t["space"], seed=t["ga_seed"], ga=ga,
                          cosim=cosim)  # fmt: skip


def tune_case(case, out: Path, *, preset: str = "wamv-12m", systems: Path | None = None, workers: int = 1,
              progress: bool = False, **tuning: Any) -> dict[str, Any]:  # fmt: skip
    """Tune one case (`tuning_config`) in `out` (resumed if a run is there); its entry of `tuned.py`."""
    from .optimize import run_optimize

    config = tuning_config(case, preset, systems, **tuning)
    resume = (Path(out) / "checkpoint.json").is_file()
    r = run_optimize(config, out, resume=resume, workers=workers, progress=progress)
    f = r.evaluation.fitness
    return {"e": tuple(float(x) for x in r.e), "fitness": float(f.value), "feasible": bool(f.feasible),
            "evaluations": int(r.evaluations)}  # fmt: skip


def write_tuned(tuned: dict[str, dict[str, Any]], preset: str = "wamv-12m", path: Path = TUNED_PY,
                tuning: dict[str, Any] | None = None) -> Path:  # fmt: skip
    """Write `tuned.py`: for `preset`, the rules the cases were tuned by (`TUNING`, `TUNING_SEED`) and each case's
    weights (the module the table reads)."""
    entry = {"tuning": dict(TUNING if tuning is None else tuning), "wave_seed": TUNING_SEED, "cases": tuned}
    text = ('"""The weights of `wavecat actuators`\' controllers tuned for the craft: written by `make tune`\n'
            '(`actuator_tuning.write_tuned`); do not edit by hand."""\n\n__all__ = ["TUNED"]\n\n'
            f"TUNED = {pprint.pformat({preset: entry}, width=110, sort_dicts=True)}\n")  # fmt: skip
    path.write_text(text)
    return path


def main(argv=None) -> int:
    """``make tune``: tune every case of `wavecat actuators` and write `tuned.py`."""
    import argparse
    import os

    from .actuators import CASES

    ap = argparse.ArgumentParser(
        prog="python -m wavecat.orchestrator.studies.actuator_tuning", description=main.__doc__
    )
    ap.add_argument("--out", type=Path, default=Path("results/wamv-12m-tuning"), help="the GA runs' folders")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes (default: every core)")
    args = ap.parse_args(argv)
    tuned = {}
    for case in CASES:
        print(f"tuning {case.label} ...", flush=True)
        tuned[case_key(case)] = t = tune_case(case, args.out / case_key(case), workers=args.workers)
        print(
            f"  e = {t['e']}, fitness {t['fitness']:.4f} ({'feasible' if t['feasible'] else 'infeasible'})", flush=True
        )
    print(f"wrote {write_tuned(tuned)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
