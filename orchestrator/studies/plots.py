"""Figures of the results (matplotlib, Agg backend, PNG). No physics here: plots what `wavecat` computed."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from wavecat.analysis import KpSweep, after_transient  # noqa: E402
from wavecat.indicators import EQ19, INDICATORS  # noqa: E402
from wavecat.spectra import KNOT  # noqa: E402

__all__ = ["INVALID", "comparison_bars_figure", "convergence_figure", "invalid_words", "mark_invalid", "plot_kp_sweep",
           "plot_seastate"]  # fmt: skip


def plot_kp_sweep(sweep: KpSweep, path: Path, kp_nominal: float | None = None, title: str = "") -> Path:
    """Figure 3: passive RMS of the three indicators and of the dynamic pontoon force vs kp."""
    panels = [(getattr(sweep, k) * sc, f"RMS {label} [{unit}]") for k, (label, unit, sc) in _LABELS.items()]
    panels.append((sweep.force, "RMS dynamic pontoon force kp(zu\u2212w) [N]"))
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


_LABELS = {k: (INDICATORS[k].label, INDICATORS[k].plot_unit, INDICATORS[k].plot_scale) for k in EQ19}


def plot_time_histories(passive: dict, controlled: dict, path: Path, window=(5.0, 15.0), title: str = "") -> Path:
    """Figure 16: the three indicators, passive vs semi-active, over a time window."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    t = passive["time"]
    keep = (t >= window[0]) & (t <= window[1])
    for ax, key in zip(axes, _LABELS, strict=True):
        label, unit, scale = _LABELS[key]
        ax.plot(t[keep], scale * passive[key][keep], lw=1, label="passive")
        ax.plot(t[keep], scale * controlled[key][keep], lw=1, label="semi-active LQR")
        ax.set_ylabel(f"{label} [{unit}]", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or "Figure 16: time histories")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_comparison_bars(cmp, path: Path) -> Path:
    """Figure 17 (`comparison_bars_figure`) into `path`."""
    fig = comparison_bars_figure(cmp)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def comparison_bars_figure(cmp):
    """Figure 17: RMS of the indicators, semi-active relative to passive, beside the exact predictions and, for the
    paper's model (`wavecat.presets.PAPER_PRESETS`, the quarter vessel), the paper's own reductions (section 5)."""
    import numpy as np

    from wavecat.presets import PAPER_PRESETS, REPORTED_REDUCTION_PCT

    keys = list(_LABELS)
    cosim = [1 - cmp.reduction_pct[k] / 100 for k in keys]
    series = [("passive", [1.0] * len(keys), "0.7"), ("semi-active, co-simulation", cosim, "C0")]
    if cmp.discrete is not None:  # the quarter vessel's sampled loop (the half and whole vessel's is not modelled)
        series.append(("semi-active, exact co-simulated loop", [1 - cmp.discrete["reduction_pct"][k] / 100
                                                                 for k in keys], "C1"))  # fmt: skip
    series.append(("semi-active, continuous model (Lyapunov)", [1 - cmp.lyapunov["reduction_pct"][k] / 100
                                                                for k in keys], "C2"))  # fmt: skip
    quarter = getattr(cmp, "kind", "quarter") == "quarter"
    if cmp.preset in PAPER_PRESETS and quarter:
        series.append(("the paper (section 5: its GA optimum, as reported)", [1 - REPORTED_REDUCTION_PCT[k] / 100
                                                                               for k in keys], "k"))  # fmt: skip
    x = np.arange(len(keys))
    width = 0.84 / len(series)
    offsets = [(i - (len(series) - 1) / 2) * width for i in range(len(series))]
    fig, ax = plt.subplots(figsize=(8.5, 4.8))
    for (label, heights, color), dx in zip(series, offsets, strict=True):
        ax.bar(x + dx, heights, width, label=label, color=color, alpha=0.85 if color == "k" else 1.0)
    for xi, v in zip(x, cosim, strict=True):
        if np.isfinite(v) and v <= 1.35:
            ax.text(xi + offsets[1], v + 0.02, f"−{100 * (1 - v):.1f}%", ha="center", fontsize=8)
        else:  # a loop that diverged in the co-simulation: the bar leaves the axes, the label stays on them
            shown = f"{v:.3g}×" if np.isfinite(v) else "not finite"
            ax.text(xi + offsets[1], 1.37, shown, ha="center", fontsize=8, color="C3")
    ax.set_xticks(x, [_LABELS[k][0] for k in keys], fontsize=9)
    ax.set_ylabel("RMS relative to passive")
    ax.set_ylim(0, 1.6)
    ax.legend(fontsize=8, loc="upper center", ncol=2)
    vessel = "" if quarter else f"{cmp.kind} vessel, RMS over its ends, "
    ax.set_title(f"Figure 17 ({cmp.preset}, {vessel}{cmp.weights_label}): semi-active vs passive", fontsize=10)
    fig.tight_layout()
    return fig


def plot_convergence(best, mean_feasible, path: Path, title: str = "", penalty: float = 10.0) -> Path:
    """Figure 15 (`convergence_figure`) into `path`."""
    fig = convergence_figure(best, mean_feasible, title, penalty)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def convergence_figure(best, mean_feasible, title: str = "", penalty: float = 10.0):
    """Figure 15: best fitness (eq 19) per generation, and the mean over the feasible members.

    Generations whose best candidate is penalised (fitness >= `penalty`: no feasible member, for
    example when every candidate's loop diverged) are shaded and marked at the top edge (worse than
    every value drawn) instead of plotted, so that the feasible values keep a readable scale.
    """
    import numpy as np

    best, mean = np.asarray(best, dtype=float), np.asarray(mean_feasible, dtype=float)
    g = np.arange(best.size)
    ok = best < penalty
    fig, ax = plt.subplots(figsize=(7, 4.2))
    m = np.isfinite(mean)
    ax.plot(g[m], mean[m], "s--", label="mean of the feasible members", color="C1", alpha=0.8)
    ax.plot(g[ok], best[ok], "o-", label="best", color="C0")
    if not ok.all():  # above the scale (the fitness is worse than every value drawn), not at one it never had
        for gi in g[~ok]:
            ax.axvspan(gi - 0.5, gi + 0.5, color="C3", alpha=0.08, lw=0)
        ax.plot(g[~ok], np.full((~ok).sum(), 0.97), "^", color="C3", ms=8, transform=ax.get_xaxis_transform(),
                clip_on=False, label=f"no feasible candidate: all penalised (fitness ≥ {penalty:g}, above the "
                "scale)")  # fmt: skip
    ax.set_xlabel("generation")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("fitness O, eq (19)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if ok.any():  # the last feasible best: the run's answer
        last = g[ok][-1]
        ax.annotate(f"best {best[last]:.5f}", (last, best[last]), textcoords="offset points", xytext=(-6, 8),
                    ha="right", va="bottom", fontsize=8)  # fmt: skip
    ax.set_title(title or "Figure 15: fitness value")
    fig.tight_layout()
    return fig


def plot_gas_spring(xs, F, k, p0s, k_eq, k_fixed, eq, load, path8: Path, path12: Path, spring) -> tuple[Path, Path]:
    """Figure 8 (force and stiffness vs compression) and Figure 12 (stiffness vs p0)."""
    import numpy as np

    p = spring.params
    dims = f"R = {p.R:g} m, a = {p.a:g} m, L = {p.L:g} m, {spring.geometry} geometry"
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    xm = 1e3 * np.asarray(xs)
    a1.plot(xm, F, color="C0")
    a1.plot([1e3 * eq.x], [load], "o", color="C3", label=f"equilibrium under {load:.0f} N")
    a1.set_xlabel("compression x [mm]")
    a1.set_ylabel("vertical force F [N]")
    a1.set_title(f"(a) force, p0 = {p.p0 / 1e3:g} kPa")
    a1.legend(fontsize=8)
    a2.plot(xm, np.asarray(k) / 1e3, color="C1")
    a2.plot([1e3 * eq.x], [eq.stiffness / 1e3], "o", color="C3", label=f"k = {eq.stiffness:.0f} N/m")
    a2.set_xlabel("compression x [mm]")
    a2.set_ylabel("static stiffness k [kN/m]")
    a2.set_title("(b) stiffness")
    a2.legend(fontsize=8)
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Figure 8: gas-spring pontoon, eqs (5)-(13) ({dims})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path8, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    kp = np.asarray(p0s) / 1e3
    ax.plot(kp, np.asarray(k_eq) / 1e3, label=f"at the equilibrium under {load:.0f} N", color="C3")
    for (name, values), c in zip(k_fixed.items(), ("C0", "C2"), strict=False):
        ax.plot(kp, np.asarray(values) / 1e3, "--", label=f"at x = {name.replace('mm', ' mm')}", color=c)
    ax.set_xlabel("initial internal gauge pressure p0 [kPa]")
    ax.set_ylabel("static stiffness k [kN/m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Figure 12: stiffness vs internal pressure\n({dims})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path12, dpi=110)
    plt.close(fig)
    return Path(path8), Path(path12)


def plot_measured_comparison(xs, F_model, cmp, path: Path, label: str = "measured",
                             model_label: str = "model, eqs (5)-(13)") -> Path:  # fmt: skip
    """Figure 11: model force and the compression test's force vs compression."""
    import numpy as np

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(1e3 * np.asarray(xs), F_model, label=model_label, color="C0")
    ax.plot(1e3 * cmp.compression, cmp.measured, "o", ms=4, label=label, color="C1")
    ax.set_xlabel("compression x [mm]")
    ax.set_ylabel("vertical force F [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Figure 11: max |error| {cmp.max_abs_error:.1f} N at {1e3 * cmp.at_abs:.0f} mm, "
                 f"max relative {100 * cmp.max_rel_error:.1f} %", fontsize=10)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_lag_study(study: dict, path: Path) -> Path:
    """RMS reductions vs the valve's sonic conductance, with the ideal actuator as dashed lines."""
    import numpy as np

    rows = study["rows"]
    ideal = next(r for r in rows if r.actuator == "ideal")
    pneu = [r for r in rows if r.actuator == "pneumatic"]
    C = np.array([r.conductance for r in pneu]) * 1e8  # dm3/(s bar)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for k, c in zip(("acc", "travel", "pontoon"), ("C0", "C1", "C2"), strict=True):
        a1.semilogx(C, [r.reduction_pct[k] for r in pneu], "o-", color=c, label=f"{_LABELS[k][0]}")
        a1.axhline(ideal.reduction_pct[k], color=c, ls="--", lw=1)
    a1.set_xlabel("valve sonic conductance C [dm³/(s·bar)]")
    a1.set_ylabel("RMS reduction vs passive [%]")
    a1.set_title("(a) reductions (dashed: ideal actuator)", fontsize=10)
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=8)
    a2.semilogx(C, [100 * r.tracking for r in pneu], "s-", color="C3")
    a2.set_xlabel("valve sonic conductance C [dm³/(s·bar)]")
    a2.set_ylabel("RMS(U_act − U_cmd) / RMS(U_cmd) [%]")
    a2.set_title("(b) force tracking error", fontsize=10)
    a2.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"Pneumatic actuator lag ({study['preset']}, {study['mode']} pontoon, {study['stop_time']:g} s "
                 "co-simulated)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


INVALID = "#b2182b"
"""The colour of a run outside its model's validity (`mark_invalid`)."""


def invalid_words(validity) -> str:
    """A legend's note of a run outside `wavecat.indicators.validity`: "" inside, else the limits that fail."""
    return "" if validity is None or validity.ok else f" (outside validity: {validity.words})"


def mark_invalid(ax, validity) -> None:
    """Say on an axes whose run is outside `wavecat.indicators.validity` that it is, and why: a red frame and
    the limits that fail in its corner; nothing for a valid run."""
    if validity is None or validity.ok:
        return
    for side in ax.spines.values():
        side.set_edgecolor(INVALID)
        side.set_linewidth(1.5)
    box = {"facecolor": "white", "edgecolor": INVALID, "alpha": 0.85}
    ax.text(0.01, 0.97, f"outside validity: {validity.words}", transform=ax.transAxes, va="top", ha="left",
            fontsize=8, color=INVALID, bbox=box)  # fmt: skip


def plot_seastate(study, out: Path, stem: str, window: float = 10.0) -> dict[str, Path]:
    """The sea-state plots: the spectrum at encounter frequency, weighted vs raw acceleration, MSDV over time; a run
    outside its model's validity is marked (`mark_invalid`: a red frame and why; a dashed dose curve)."""
    import numpy as np

    sea = study.sea
    ts = sea.time_scale
    paths = {k: out / f"{stem}_{k}.png" for k in ("spectrum", "weighted", "msdv")}
    where = (f"sea state {study.code} (Hs {sea.Hs:g} m, Tp {sea.Tp:g} s), {sea.speed / KNOT:.0f} kn, "
             f"heading {sea.heading:g}°")  # fmt: skip
    # (1) the spectrum at encounter frequency (full scale) beside the spectrum in absolute frequency
    f_hi = 4.0 * max(sea.encounter_peak_hz(), 1.0 / sea.Tp)
    mid, absolute, dens = sea.full_scale_spectra(np.linspace(0.0, f_hi, 301))
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(mid, absolute, color="0.5", ls="--", label="wave spectrum, absolute frequency")
    ax.plot(mid, dens, color="C0", label=f"met at {sea.speed / KNOT:.0f} kn, heading {sea.heading:g}°")
    ax.set_xlabel("frequency at full scale [Hz]")
    ax.set_ylabel("elevation spectrum at the pontoon\n[m²/Hz, full scale]")
    ax.set_title(f"Sea state {study.code}: Hs {sea.Hs:g} m, Tp {sea.Tp:g} s, "
                 f"{'Pierson-Moskowitz' if sea.gamma == 1 else f'JONSWAP γ = {sea.gamma:g}'}; met at "
                 f"{sea.speed / KNOT:.0f} kn, heading {sea.heading:g}°", fontsize=10)  # fmt: skip
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(paths["spectrum"], dpi=110)
    plt.close(fig)
    # (2) raw vs Wk- and Wf-weighted cabin acceleration over a window, every suspension of the table
    labels = [r.label for r in study.rows]
    fig, axes = plt.subplots(len(labels), 1, figsize=(10, 2.2 * len(labels) + 1), sharex=True)
    raw = "raw zs''" if study.roles.kind == "quarter" else "raw, at the seat"
    for ax, label in zip(np.atleast_1d(axes), labels, strict=True):
        d = study.runs[label].data
        t = d["time"]
        keep = after_transient(t, study.transient) & (t <= study.transient + window)
        ax.plot(t[keep] * ts, d[study.column("acc")][keep], lw=0.8, color="0.6", label=raw)
        ax.plot(t[keep] * ts, d[study.column("a_wk")][keep], lw=1.2, color="C0", label="Wk-weighted")
        ax.plot(t[keep] * ts, d[study.column("a_wf")][keep], lw=1.2, color="C3", label="Wf-weighted")
        ax.set_ylabel(f"{label}\n[m/s²]", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
        mark_invalid(ax, next(r.validity for r in study.rows if r.label == label))
    np.atleast_1d(axes)[-1].set_xlabel("time at full scale [s]")
    fig.suptitle(f"Cabin acceleration, raw and ISO 2631-1 weighted (full scale): {where}", fontsize=10)
    fig.tight_layout()
    fig.savefig(paths["weighted"], dpi=110)
    plt.close(fig)
    # (3) the motion sickness dose over the table's window (after the transient): each curve ends at
    # the table's MSDV (the same sum as `wavecat.indicators.weighted_comfort`)
    fig, ax = plt.subplots(figsize=(8, 4))
    from .sea_study import dose_curve

    for r in study.rows:
        t, dose = dose_curve(study, r.label)
        label = f"{r.label}: MSDV {r.comfort.msdv:.3g}, MSI 2 h {r.comfort.msi:.1f} %{invalid_words(r.validity)}"
        ax.plot(t / 60.0, dose, ls="-" if r.validity.ok else "--", label=label)
    ax.set_xlabel(f"time at full scale after the {study.transient * ts:.3g} s transient [min]")
    ax.set_ylabel("MSDV_z [m/s^1.5]")
    ax.set_title(f"Motion sickness dose (ISO 2631-1, Wf): {where}", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(paths["msdv"], dpi=110)
    plt.close(fig)
    return paths
