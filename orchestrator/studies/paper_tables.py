"""The tables that set the project beside the paper (README, docs/ga.md, docs/coupling.md).

``python -m wavecat.orchestrator.studies.paper_tables`` prints them.
"""

from __future__ import annotations

import math

from wavecat.analysis import analyze
from wavecat.indicators import EQ19, INDICATORS
from wavecat.params import LqrWeights
from wavecat.presets import PAPER_PRESETS, PRESETS, REPORTED_FITNESS, REPORTED_REDUCTION_PCT

__all__ = ["results_markdown", "coupling_markdown", "ga_markdown"]


def results_markdown() -> str:
    """Passive vs LQR table of section 5 for every preset, beside the paper's reported values."""
    acc, travel, pontoon = (INDICATORS[k] for k in EQ19)
    lines = [
        f"| scenario | R | f0 [Hz] | RMS {acc.symbol} passive → LQR [{acc.pretty_unit}] | RMS {travel.symbol} "
        f"[{travel.plot_unit}] | RMS {pontoon.symbol} [{pontoon.plot_unit}] | reduction {' / '.join(EQ19)} [%] "
        "| fitness (19) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, sc in ((n, PRESETS[n]) for n in PAPER_PRESETS):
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
    for name, sc in ((n, PRESETS[n]) for n in PAPER_PRESETS):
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


def analytic_optimum(preset: str, seed: int = 0):
    """The analytic GA's optimum of `preset` (Table 2, log10 space): (e, fitness)."""
    from wavecat.ga import ga
    from wavecat.tuning import AnalyticFitness, SearchSpace

    f, space = AnalyticFitness(PRESETS[preset]), SearchSpace("log10")
    res = ga(lambda Y: [ev.value for ev in f(space.weights(Y))], space.lb, space.ub, seed=seed)
    return tuple(float(v) for v in space.weights(res.x)[0]), res.fitness


def _stable(scenario, h: float, d: int) -> bool:
    from wavecat.sampled import CoupledLoop

    try:
        return CoupledLoop(scenario, h, d).spectral_radius() < 1.0
    except ValueError:  # the Riccati equation has no accurate solution for these weights
        return False


def ga_markdown(n: int = 100, seed: int = 0) -> str:
    """docs/ga.md: which LQR weights the co-simulated (sampled) loop can realise, and the bias of the
    GA's co-simulation settings, from the exact discrete model of the loop (`CoupledLoop`)."""
    import numpy as np

    from wavecat.analysis import fitness, reduction_pct
    from wavecat.sampled import stationary_pair

    rng = np.random.default_rng(seed)
    samples = {"linear": 0.01 + rng.random((n, 3)) * (1e6 - 0.01), "log10": 10.0 ** (rng.random((n, 3)) * 8 - 2)}
    loops = [("5 ms", "10 ms (GA default)", 0.005, 2), ("1 ms", "10 ms (semi_active.ssd)", 0.001, 10),
             ("1 ms", "1 ms (single rate)", 0.001, 1)]  # fmt: skip
    lines = [
        f"Stable co-simulated loops among {n} weights drawn uniformly within eq (20) (weights for which the "
        "Riccati equation has no accurate solution count as not stable):",
        "",
        "| preset | plant step | controller step | linear space | log10 space |",
        "|---|---|---|---|---|",
    ]
    for name, sc in ((n, PRESETS[n]) for n in PAPER_PRESETS):
        for hp, hc, h, d in loops:
            frac = {}
            for space, E in samples.items():
                frac[space] = 100.0 * np.mean([_stable(sc.replace(e1=e[0], e2=e[1], e3=e[2]), h, d) for e in E])
            lines.append(f"| `{name}` | {hp} | {hc} | {frac['linear']:.0f} % | {frac['log10']:.0f} % |")
    lines += [
        "",
        "Reductions and fitness, continuous model vs the exact co-simulated loop at the GA's steps "
        "(analytic GA optimum: Table 2, log10 space, seed 0):",
        "",
        "| preset | weights (e1, e2, e3) | loop | acc | travel | pontoon | fitness (19) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, base in ((n, PRESETS[n]) for n in PAPER_PRESETS):
        opt, _ = analytic_optimum(name)
        for label, e in (("paper's", LqrWeights().e), ("analytic GA optimum", opt)):
            tuned = base.replace(e1=e[0], e2=e[1], e3=e[2])
            a = analyze(tuned)
            rows = [("continuous (Lyapunov)", a.passive, a.controlled)]
            what = f"{label} ({e[0]:.6g}, {e[1]:.6g}, {e[2]:.4g})"
            rows.append(("co-simulated, 5 ms / 10 ms", *stationary_pair(tuned, 0.005, 2)))
            for loop, p, c in rows:
                if not math.isfinite(c.acc):
                    lines.append(f"| `{name}` | {what} | {loop} | unstable | | | |")
                    continue
                r = reduction_pct(p, c)
                lines.append(f"| `{name}` | {what} | {loop} | {r['acc']:.2f} % | {r['travel']:.2f} % | "
                             f"{r['pontoon']:.2f} % | {fitness(p, c, e).value:.4f} |")  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":
    print(results_markdown())
    print()
    print(coupling_markdown())
    print()
    print(ga_markdown())
