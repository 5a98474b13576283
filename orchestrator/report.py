"""Markdown result tables (README, docs). ``python -m wavecat.orchestrator.report`` prints them."""

from __future__ import annotations

from wavecat.analysis import analyze
from wavecat.presets import PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT

__all__ = ["results_markdown"]


def results_markdown() -> str:
    """Passive vs LQR table of section 5 for every preset, beside the paper's reported values."""
    lines = [
        "| scenario | R | f0 [Hz] | RMS zs'' passive → LQR [m/s²] | RMS zs−zu [mm] | RMS zu−w [mm] "
        "| reduction acc / travel / pontoon [%] | fitness (19) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, sc in PRESETS.items():
        a = analyze(sc)
        p, c, r = a.passive, a.controlled, a.reduction_pct
        lines.append(
            f"| `{name}` | {sc.weights.R:g} | {sc.wave.f0:g} | {p.acc:.3f} → {c.acc:.3f} "
            f"| {1e3 * p.travel:.3f} → {1e3 * c.travel:.3f} | {1e3 * p.pontoon:.3f} → {1e3 * c.pontoon:.3f} "
            f"| {r['acc']:.2f} / {r['travel']:.2f} / {r['pontoon']:.2f} | {a.fitness.value:.4f} |"
        )
    rep = REPORTED_REDUCTION_PCT
    lines.append(
        f"| paper, section 5 | 0.01 (printed) | – | – | – | – "
        f"| {rep['acc']:.2f} / {rep['travel']:.2f} / {rep['pontoon']:.2f} | {REPORTED_FITNESS} |"
    )
    return "\n".join(lines)


if __name__ == "__main__":
    print(results_markdown())
