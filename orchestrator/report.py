"""Markdown result tables (README, docs). ``python -m wavecat.orchestrator.report`` prints them."""

from __future__ import annotations

from wavecat.analysis import analyze
from wavecat.presets import PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT

__all__ = ["results_markdown", "coupling_markdown", "ga_markdown"]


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


def coupling_markdown(h: float = 0.001, controller_decimation: int = 10) -> str:
    """Exact effect of the co-simulation coupling on the stationary RMS (docs/coupling.md).

    Each row is the exact stationary RMS of the co-simulated loop (`wavecat.sampled.CoupledLoop`)
    relative to the continuous model of eq (4) (Lyapunov), in percent.
    """
    from wavecat.sampled import CoupledLoop

    lines = [
        "| preset | loop | contact | h [ms] | controller step [ms] | schedule | acc | travel | pontoon | U |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, sc in PRESETS.items():
        a = analyze(sc)
        cases = [
            ("passive", False, h, 1, "zero-delay", False),
            ("passive", False, h / 2, 1, "zero-delay", False),
            ("passive", True, h, 1, "zero-delay", False),
            ("passive", True, h, 1, "jacobi", False),
            ("LQR", False, h, 1, "zero-delay", True),
            ("LQR", True, h, 1, "zero-delay", True),
            ("LQR", True, h, 1, "jacobi", True),
            ("LQR", True, h, controller_decimation, "zero-delay", True),
            ("LQR", True, h, controller_decimation, "jacobi", True),
        ]
        for loop, stiff, step, dec, sched, ctrl in cases:
            exact = CoupledLoop(sc, step, dec, sched, ctrl, stiffness=stiff).stationary_rms()
            ref = a.controlled if ctrl else a.passive
            dev = [100 * (getattr(exact, k) / getattr(ref, k) - 1) for k in ("acc", "travel", "pontoon")]
            u = f"{100 * (exact.U / ref.U - 1):+.2f}" if ctrl else "–"
            lines.append(
                f"| `{name}` | {loop} | {'stiffness' if stiff else 'held F'} | {1e3 * step:g} | {1e3 * step * dec:g} | "
                f"{sched} | " + " | ".join(f"{d:+.2f}" for d in dev) + f" | {u} |"
            )
    return "\n".join(lines)


PAPER_E = (951632.4648260964, 6.581172322675923, 15.251)
ANALYTIC_OPTIMUM = (891691.0, 790894.0, 316.214)
"""The analytic GA optimum of `paper-as-printed` (Table 2, linear space, seed 0), rounded; docs/ga.md."""


def ga_markdown(n: int = 100, seed: int = 0) -> str:
    """docs/ga.md: which LQR weights the co-simulated (sampled) loop can realise, and the bias of the
    GA's co-simulation settings, from the exact discrete model of the loop (`CoupledLoop`)."""
    import numpy as np

    from wavecat.sampled import CoupledLoop
    from wavecat.tuning import SearchSpace

    sc = PRESETS["paper-as-printed"]
    rng = np.random.default_rng(seed)
    samples = {space: SearchSpace(space).weights(rng.random((n, 3)) * 8 - 2 if space == "log10" else
                                                 0.01 + rng.random((n, 3)) * (1e6 - 0.01))
               for space in ("linear", "log10")}  # fmt: skip
    loops = [("5 ms", "10 ms (GA default)", 0.005, 2), ("1 ms", "10 ms (semi_active.ssd)", 0.001, 10),
             ("1 ms", "1 ms (single rate)", 0.001, 1)]  # fmt: skip
    lines = [
        f"| plant step | controller step | stable, uniform in linear space | stable, uniform in log10 space |",
        "|---|---|---|---|",
    ]
    for hp, hc, h, d in loops:
        frac = {}
        for space, E in samples.items():
            ok = [CoupledLoop(sc.replace(e1=e[0], e2=e[1], e3=e[2]), h, d).spectral_radius() < 1 for e in E]
            frac[space] = 100.0 * np.mean(ok)
        lines.append(f"| {hp} | {hc} | {frac['linear']:.0f} % | {frac['log10']:.0f} % |")
    lines += [
        "",
        "| preset | weights | loop | acc | travel | pontoon | fitness (19) |",
        "|---|---|---|---|---|---|---|",
    ]
    from wavecat.analysis import fitness, reduction_pct

    for name, base in PRESETS.items():
        for label, e in (("paper's e", PAPER_E), ("analytic GA optimum", ANALYTIC_OPTIMUM)):
            tuned = base.replace(e1=e[0], e2=e[1], e3=e[2])
            a = analyze(tuned)
            rows = [("continuous (Lyapunov)", a.passive, a.controlled)]
            try:
                rows.append(("co-simulated, 5 ms / 10 ms",
                             CoupledLoop(tuned, 0.005, 1, controlled=False).stationary_rms(),
                             CoupledLoop(tuned, 0.005, 2).stationary_rms()))  # fmt: skip
            except ValueError:
                lines.append(f"| `{name}` | {label} | co-simulated, 5 ms / 10 ms | unstable | | | |")
            for loop, p, c in rows:
                r = reduction_pct(p, c)
                lines.append(f"| `{name}` | {label} | {loop} | {r['acc']:.2f} % | {r['travel']:.2f} % | "
                             f"{r['pontoon']:.2f} % | {fitness(p, c, e).value:.4f} |")  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":
    print(results_markdown())
    print()
    print(coupling_markdown())
    print()
    print(ga_markdown())
