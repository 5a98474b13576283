"""The exact (Lyapunov) analysis of section 5 and Figure 3 as entry points: ``wavecat analyze``, ``wavecat kp-sweep``.

The physics is `wavecat.analysis`; this module turns options (a preset and any model parameter
of `wavecat.params.field_info`) into a scenario, runs it and shapes the result. A value the model
cannot solve (an LQR design or Lyapunov equation that fails, a figure that is not finite) is an
`InvalidValue` naming the values given.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from wavecat.analysis import Analysis, analyze, kp_sweep
from wavecat.exceptions import InvalidValue
from wavecat.indicators import EQ19, INDICATORS
from wavecat.params import Scenario
from wavecat.presets import DEFAULT_PRESET, REPORTED_FITNESS, REPORTED_REDUCTION_PCT, get_preset

from . import options
from .kp_sweep import write_kp_sweep
from .result import StudyResult

__all__ = ["analysis_dict", "format_table", "run_analyze", "run_kp_sweep", "scenario_of", "solved"]

_INDICATORS = tuple((k, INDICATORS[k].plain_label, INDICATORS[k].unit) for k in EQ19)


def scenario_of(preset: str = DEFAULT_PRESET, **model: float | None) -> Scenario:
    """The preset with the model parameters given (None: the preset's); `InvalidValue` naming a bad one."""
    options.check(preset=preset)
    unknown = set(model) - set(options.MODEL)
    if unknown:
        raise TypeError(f"unknown model parameter(s): {', '.join(sorted(unknown))}")
    return get_preset(preset).replace(**{k: v for k, v in model.items() if v is not None})


def given(model: dict[str, Any], preset: str, extra: dict[str, Any] | None = None) -> str:
    """The values given, in the user's words ('--ms 1e+300 --R 0.001'), or 'the preset P'."""
    rows = {**options.MODEL, **options.OPTIONS}
    shown = [f"{rows[k].option} {v:g}" for k, v in {**model, **(extra or {})}.items() if v is not None]
    return " ".join(shown) or f"the preset {preset}"


def solved(compute, what: str, given: str):
    """Run the model; a solver failure or a non-finite number in the result is an `InvalidValue` naming the
    values `given`."""
    try:
        result = compute()
    except InvalidValue:
        raise
    except Exception as exc:  # noqa: BLE001 - LQR/Lyapunov solvers raise several kinds for extreme values
        raise options.Unsolvable(f"the model cannot be solved for {given}: {type(exc).__name__}: {exc}") from None
    bad = _first_non_finite(result._asdict() if hasattr(result, "_asdict") else result)
    if bad is not None:
        raise options.Unsolvable(f"{what} for {given} is not finite ({bad}): the values are beyond what the model can "
                          "represent")  # fmt: skip
    return result


def _first_non_finite(obj, path: str = "") -> str | None:
    """The first number in a nested result that is NaN or infinite, as 'path = value'; None if all are finite."""
    if isinstance(obj, float | int | np.floating) and not isinstance(obj, bool):
        return None if np.isfinite(obj) else f"{path.strip('.')} = {obj}"
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "fc":
        bad = np.flatnonzero(~np.isfinite(obj))
        return None if bad.size == 0 else f"{path.strip('.')}[{bad[0]}] = {obj.ravel()[bad[0]]}"
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, tuple | list):
        items = (((getattr(obj, "_fields", None) or range(len(obj)))[i], v) for i, v in enumerate(obj))
    else:
        return None
    for key, value in items:
        found = _first_non_finite(value, f"{path}.{key}")
        if found:
            return found
    return None


def analysis_dict(a: Analysis) -> dict:
    """JSON-ready form of an `Analysis`."""

    def rms(r):
        return {"acc": r.acc, "travel": r.travel, "pontoon": r.pontoon, "U": r.U}

    return {
        "preset": a.scenario.name,
        "parameters": a.scenario.as_dict(),
        "passive": rms(a.passive),
        "controlled": rms(a.controlled),
        "reduction_pct": dict(a.reduction_pct),
        "fitness": a.fitness.value,
        "feasible": a.fitness.feasible,
        "K": [float(k) for k in a.lqr.K.ravel()],
    }


def format_table(a: Analysis) -> str:
    """The passive vs LQR table of section 5 as text."""
    sc = a.scenario
    w = sc.weights
    lines = [
        f"Scenario {sc.name}: R = {w.R:g}, f0 = {sc.wave.f0:g} Hz, "
        f"(e1, e2, e3) = ({w.e1:.10g}, {w.e2:.10g}, {w.e3:.10g})",
        f"{'indicator':34s} {'passive RMS':>12s} {'LQR RMS':>12s} {'reduction':>10s} {'paper':>8s}",
    ]
    for key, label, unit in _INDICATORS:
        lines.append(
            f"{label + ' [' + unit + ']':34s} "
            f"{getattr(a.passive, key):12.5g} {getattr(a.controlled, key):12.5g}"
            f" {a.reduction_pct[key]:9.2f}% {REPORTED_REDUCTION_PCT[key]:7.2f}%"
        )
    lines.append(f"{'control force U [N]':34s} {a.passive.U:12.5g} {a.controlled.U:12.5g}")
    feas = "feasible" if a.fitness.feasible else "INFEASIBLE (penalised)"
    lines.append(f"fitness (19): {a.fitness.value:.5f} ({feas}); paper: {REPORTED_FITNESS}")
    lines.append("K = [" + ", ".join(f"{k:.6g}" for k in a.lqr.K.ravel()) + "]  (x = [zs', zu', zs, zu, w])")
    return "\n".join(lines)


def run_analyze(*, preset: str = DEFAULT_PRESET, **model: float | None) -> StudyResult:
    """``wavecat analyze``: the exact stationary RMS of the passive and LQR suspension, the reductions, eq (19).

    Parameters
    ----------
    preset : str
        `wavecat.presets.PRESETS`.
    **model : float
        Any parameter of `wavecat.params.field_info` (None: the preset's).
    """
    sc = scenario_of(preset, **model)
    who = given(model, preset)
    a = solved(lambda: analyze(sc), "the analysis", who)
    d = solved(lambda: analysis_dict(a), "the analysis", who)  # the reductions too
    return StudyResult(d, format_table(a), value=a)


def run_kp_sweep(*, preset: str = DEFAULT_PRESET, kp_min: float = 2000.0, kp_max: float = 64000.0,
                 points: int = 63, out: Path = Path("results"), **model: float | None) -> StudyResult:  # fmt: skip
    """``wavecat kp-sweep``: Figure 3, the passive RMS against the pontoon stiffness, as CSV and PNG in `out`."""
    options.check(kp_min=kp_min, kp_max=kp_max, points=points)
    if not kp_min < kp_max:
        raise InvalidValue("kp_min", kp_min, f"below kp_max = {kp_max!r}", "N/m")
    model.pop("kp", None)
    sc = scenario_of(preset, **model)
    kp = np.linspace(kp_min, kp_max, points)
    sweep = solved(lambda: kp_sweep(kp, sc), "the kp sweep", given(model, preset, {"kp_min": kp_min,
                                                                                   "kp_max": kp_max}))  # fmt: skip
    paths = write_kp_sweep(sweep, out, kp_nominal=sc.vessel.kp)
    data = {k: [float(v) for v in getattr(sweep, k)] for k in sweep._fields}
    return StudyResult(data, f"Figure 3 (passive, {sc.name}): wrote {paths['png']} and {paths['csv']}", paths, None,
                       sweep)  # fmt: skip
