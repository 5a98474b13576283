"""Co-simulation regression against stored references, in the FMI Cross-Check layout.

Each scenario has a folder ``tests/regression/<Name>/`` with ``<Name>_ref.csv`` (time first, at most
10 variables, named as in modelDescription.xml, or ``component.variable`` for a system) and
``<Name>_ref.opt`` (StartTime, StopTime, StepSize, RelTol), as the FMI Cross-Check and the
Reference-FMUs store them. The scenarios: every FMU alone with its default experiment (inputs from
``fmus/examples`` where it has inputs), the pontoon in gas mode, the wave in a spectral sea, and
the passive, the LQR (multi-rate), the single-rate and the comfort (sea state 4) closed loops.

Tolerance. fmpy's cross-check rule puts a band of 10 % of a signal's range around the reference,
too wide to notice a 1 % change of a parameter. These computations are deterministic double
arithmetic that reproduces to about 1e-12; the rule here is stricter: every sample within
``RelTol * range(y_ref) + 1e-12`` of the reference, RelTol = 1e-6 (room for BLAS/LAPACK rounding
differences between machines). A failing variable gets a plot of reference vs new.

``python -m wavecat.orchestrator.studies.regression check`` (``make regression``) recomputes and compares;
``... update`` (``make regression-update``) rewrites the references: the only way to change them.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

__all__ = ["REL_TOL", "SCENARIOS", "Deviation", "compute", "compare", "check", "update", "main"]

REL_TOL = 1e-6
ABS_TOL = 1e-12
REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "fmus" / "examples"


@dataclass(frozen=True)
class Scenario:
    """One regression case: an FMU alone (fmpy) or a system (the orchestrator)."""

    kind: str  #: "fmu" or "system"
    target: str  #: FMU name or system file stem
    stop_time: float
    step: float  #: communication (FMU) or recording (system) step
    variables: tuple[str, ...]
    start_values: dict[str, Any] = field(default_factory=dict)
    input_file: str | None = None  #: CSV in fmus/examples


SCENARIOS: dict[str, Scenario] = {
    "WaveSource": Scenario("fmu", "WaveSource", 60.0, 0.01, ("w", "w_dot")),
    "VesselPlant": Scenario("fmu", "VesselPlant", 3.0, 0.001, ("zs", "zu", "zs_dot", "zu_dot", "zs_ddot", "travel")),
    "PontoonGasSpring": Scenario(
        "fmu",
        "PontoonGasSpring",
        10.0,
        0.01,
        ("F", "U_act", "stiffness", "compression"),
        input_file="pontoon_input.csv",
    ),  # fmt: skip
    "PontoonGasSpring_gas": Scenario(
        "fmu",
        "PontoonGasSpring",
        10.0,
        0.01,
        ("F", "U_act", "stiffness", "compression", "pressure"),
        start_values={"mode": "gas"},
        input_file="pontoon_input.csv",
    ),  # fmt: skip
    "WaveSource_spectral": Scenario(
        "fmu",
        "WaveSource",
        20.0,
        0.01,
        ("w", "w_dot"),
        start_values={"wave_model": "spectral", "heading": 135.0, "seed": 2},
    ),  # fmt: skip
    "LqrController": Scenario("fmu", "LqrController", 10.0, 0.01, ("U_cmd",), input_file="controller_input.csv"),
    "ComfortMeter": Scenario(
        "fmu",
        "ComfortMeter",
        10.0,
        0.01,
        ("a_wk", "a_wf", "wrms", "wrms_f", "msdv", "vdv", "msi"),
        input_file="comfort_input.csv",
    ),  # fmt: skip
    "passive": Scenario(
        "system",
        "passive",
        10.0,
        0.01,
        ("vessel.zs", "vessel.zu", "vessel.zs_ddot", "vessel.travel", "pontoon.F", "wave.w"),
    ),  # fmt: skip
    "semi_active": Scenario(
        "system",
        "semi_active",
        10.0,
        0.01,
        ("vessel.zs", "vessel.zu", "vessel.zs_ddot", "vessel.travel", "pontoon.F", "wave.w", "controller.U_cmd"),
    ),  # fmt: skip
    "semi_active_comfort": Scenario(
        "system",
        "semi_active_comfort",
        10.0,
        0.01,
        ("vessel.zs_ddot", "vessel.travel", "wave.w", "controller.U_cmd", "comfort.a_wk", "comfort.msdv"),
    ),  # fmt: skip
    "semi_active_single_rate": Scenario(
        "system",
        "semi_active_single_rate",
        10.0,
        0.01,
        ("vessel.zs", "vessel.zu", "vessel.zs_ddot", "vessel.travel", "pontoon.F", "wave.w", "controller.U_cmd"),
    ),  # fmt: skip
}


class Deviation(NamedTuple):
    """The worst deviation of one variable from its reference."""

    variable: str
    worst: float  #: max |y - y_ref|
    at_time: float  #: where
    limit: float  #: RelTol * range + ABS_TOL
    ok: bool


def compute(name: str, fmu_dir: Path, systems_dir: Path, overrides: dict[str, Any] | None = None) -> np.ndarray:
    """Run scenario `name`; a structured array with "time" and its variables.

    `overrides` changes start values (of the FMU, or ``{"component": {...}}`` for a system).
    """
    sc = SCENARIOS[name]
    if sc.kind == "fmu":
        from fmpy import simulate_fmu
        from fmpy.util import read_csv

        inputs = read_csv(str(EXAMPLES / sc.input_file)) if sc.input_file else None
        res = simulate_fmu(str(Path(fmu_dir) / f"{sc.target}.fmu"), start_time=0.0, stop_time=sc.stop_time,
                           output_interval=sc.step, input=inputs, output=list(sc.variables),
                           start_values={**sc.start_values, **(overrides or {})})  # fmt: skip
        return res
    from ..cosim import RunFailed, read_system, simulate_system

    system = read_system(Path(systems_dir) / f"{sc.target}.ssd")
    r = simulate_system(system, stop_time=sc.stop_time, output_interval=sc.step, record=list(sc.variables),
                        start_values=overrides)  # fmt: skip
    if r.error:
        raise RunFailed(name, r.error)
    return r.data


def _paths(directory: Path, name: str) -> tuple[Path, Path]:
    return directory / name / f"{name}_ref.csv", directory / name / f"{name}_ref.opt"


def write_reference(directory: Path, name: str, data: np.ndarray) -> tuple[Path, Path]:
    """``<Name>_ref.csv`` and ``<Name>_ref.opt`` in ``directory/<Name>/``."""
    from fmpy.util import write_csv

    sc = SCENARIOS[name]
    csv_path, opt_path = _paths(directory, name)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    write_csv(str(csv_path), data)
    opt_path.write_text(f"StartTime,    0.0\nStopTime,     {sc.stop_time!r}\nStepSize,     {sc.step!r}\n"
                        f"RelTol,       {REL_TOL!r}\n")  # fmt: skip
    if csv_path.stat().st_size > 1_000_000:
        raise RuntimeError(f"{csv_path} is over 1 MB")
    return csv_path, opt_path


def read_opt(path: Path) -> dict[str, float]:
    out = {}
    for line in path.read_text().splitlines():
        if line.strip():
            k, _, v = line.partition(",")
            out[k.strip()] = float(v)
    return out


def compare(data: np.ndarray, ref: np.ndarray, rel_tol: float = REL_TOL) -> list[Deviation]:
    """Per variable of the reference: the worst deviation of `data` and whether it is within the rule."""
    if len(data) != len(ref) or not np.array_equal(data["time"], ref["time"]):
        raise ValueError(f"time grids differ: {len(data)} samples against {len(ref)} in the reference")
    out = []
    for name in ref.dtype.names[1:]:
        if name not in data.dtype.names:
            out.append(Deviation(name, float("inf"), float("nan"), 0.0, False))
            continue
        y, y_ref = np.asarray(data[name], dtype=float), np.asarray(ref[name], dtype=float)
        dev = np.abs(y - y_ref)
        i = int(np.argmax(dev))
        limit = rel_tol * float(np.ptp(y_ref)) + ABS_TOL
        out.append(Deviation(name, float(dev[i]), float(ref["time"][i]), limit, bool(np.all(dev <= limit))))
    return out


def _plot(name: str, var: str, data: np.ndarray, ref: np.ndarray, path: Path) -> Path:
    from .plots import plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    a1.plot(ref["time"], ref[var], label="reference", lw=2, alpha=0.6)
    a1.plot(data["time"], data[var], label="new", lw=1)
    a1.set_ylabel(var)
    a1.legend(fontsize=8)
    a2.plot(ref["time"], data[var] - ref[var], color="C3")
    a2.set_ylabel("new − reference")
    a2.set_xlabel("time [s]")
    fig.suptitle(f"regression {name}: {var}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def check(directory: Path, fmu_dir: Path, systems_dir: Path, plots: Path | None = None,
          names=None) -> dict[str, list[Deviation]]:  # fmt: skip
    """Recompute every scenario and compare it with its reference; plots of failures into `plots`."""
    from fmpy.util import read_csv

    results = {}
    for name in names or SCENARIOS:
        csv_path, opt_path = _paths(directory, name)
        if not csv_path.is_file() or not opt_path.is_file():
            raise FileNotFoundError(f"{csv_path}: no reference (make regression-update writes it)")
        ref = read_csv(str(csv_path))
        opt = read_opt(opt_path)
        data = compute(name, fmu_dir, systems_dir)
        results[name] = devs = compare(data, ref, opt.get("RelTol", REL_TOL))
        if plots is not None:
            for d in devs:
                if not d.ok and d.variable in data.dtype.names:
                    plots.mkdir(parents=True, exist_ok=True)
                    _plot(name, d.variable, data, ref, plots / f"{name}_{d.variable}.png")
    return results


def update(directory: Path, fmu_dir: Path, systems_dir: Path) -> list[Path]:
    """Recompute every scenario and rewrite its reference."""
    written = []
    for name in SCENARIOS:
        written += write_reference(directory, name, compute(name, fmu_dir, systems_dir))
    return written


def report(results: dict[str, list[Deviation]]) -> str:
    lines = [f"{'scenario':26s} {'variable':20s} {'worst |new - ref|':>18s} {'at t [s]':>9s} {'limit':>10s}  result"]
    for name, devs in results.items():
        for d in devs:
            lines.append(f"{name:26s} {d.variable:20s} {d.worst:18.3e} {d.at_time:9.3f} {d.limit:10.3e}  "
                         f"{'ok' if d.ok else 'FAIL'}")  # fmt: skip
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.studies.regression", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("action", choices=("check", "update"))
    parser.add_argument("--dir", type=Path, default=REPO / "tests" / "regression", help="reference folder")
    parser.add_argument("--fmus", type=Path, default=REPO / "build" / "fmus", help="built FMUs (make fmus)")
    parser.add_argument("--plots", type=Path, default=Path("results") / "regression", help="plots of failures")
    parser.add_argument("--only", nargs="+", metavar="NAME", choices=list(SCENARIOS), help="check these scenarios only")
    args = parser.parse_args(argv)
    import tempfile

    from .shipped_systems import write_systems

    with tempfile.TemporaryDirectory() as tmp:
        write_systems(Path(tmp), fmu_prefix=str(args.fmus.resolve()))
        if args.action == "update":
            for p in update(args.dir, args.fmus, Path(tmp)):
                print(f"wrote {p}")
            return 0
        results = check(args.dir, args.fmus, Path(tmp), args.plots, names=args.only)
    print(report(results))
    failed = [f"{n}.{d.variable}" for n, devs in results.items() for d in devs if not d.ok]
    if failed:
        print(f"regression FAILED for {', '.join(failed)}; plots in {args.plots}", file=sys.stderr)
        return 1
    print(f"regression ok: {len(results)} scenarios, {sum(len(v) for v in results.values())} variables")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
