"""Figure 3 into files: the passive RMS vs the pontoon stiffness kp (`wavecat.analysis.kp_sweep`)."""

from __future__ import annotations

import csv
from pathlib import Path

from wavecat.analysis import KpSweep

__all__ = ["write_kp_sweep"]


def write_kp_sweep(sweep: KpSweep, out: Path, kp_nominal: float | None = None) -> dict[str, Path]:
    """CSV (kp and the RMS of acc, travel, pontoon and force) and the PNG of Figure 3 into `out`."""
    from .plots import plot_kp_sweep  # matplotlib only when a plot is asked for

    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "figure3_kp_sweep.csv", "png": out / "figure3_kp_sweep.png"}
    with paths["csv"].open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["kp [N/m]", "acc_rms [m/s2]", "travel_rms [m]", "pontoon_rms [m]", "force_rms [N]"])
        for row in zip(sweep.kp, sweep.acc, sweep.travel, sweep.pontoon, sweep.force, strict=True):
            writer.writerow([f"{v:.12g}" for v in row])
    plot_kp_sweep(sweep, paths["png"], kp_nominal=kp_nominal)
    return paths
