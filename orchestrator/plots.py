"""Figures of the results (matplotlib, Agg backend, PNG). No physics here: plots what `wavecat` computed."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from wavecat.analysis import KpSweep  # noqa: E402

__all__ = ["plot_kp_sweep"]


def plot_kp_sweep(sweep: KpSweep, path: Path, kp_nominal: float | None = None, title: str = "") -> Path:
    """Figure 3: passive RMS of the three indicators and of the dynamic pontoon force vs kp."""
    panels = [
        (sweep.acc, "RMS cabin acceleration zs'' [m/s²]"),
        (sweep.travel * 1e3, "RMS suspension travel zs−zu [mm]"),
        (sweep.pontoon * 1e3, "RMS pontoon displacement zu−w [mm]"),
        (sweep.force, "RMS dynamic pontoon force kp(zu−w) [N]"),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, (values, label) in zip(axes.flat, panels, strict=True):
        ax.plot(sweep.kp / 1e3, values, lw=2)
        if kp_nominal is not None:
            ax.axvline(kp_nominal / 1e3, color="grey", ls="--", lw=1, label=f"Table 1: kp = {kp_nominal:g} N/m")
            ax.legend(loc="best", fontsize=8)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("pontoon stiffness kp [kN/m]")
    fig.suptitle(title or "Figure 3: influence of the pontoon stiffness (passive suspension, U = 0)")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
