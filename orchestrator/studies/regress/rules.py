"""The three comparison rules: a result against its reference, one variable at a time.

- ``exact``: every sample within ``rel_tol * range(y_ref) + abs_tol`` of the reference, on the same
  time grid. For deterministic runs on one toolchain (the project's own references reproduce to
  about 1e-12; the .opt's RelTol, 1e-6, leaves room for BLAS/LAPACK rounding between machines).
- ``funnel``: the tube of LBNL's funnel (`pyfunnel`, the algorithm of the Modelica Buildings and
  BuildingsPy regression tooling): around each reference point a rectangle of half-width the
  time tolerance and half-height the value tolerance, the envelopes of those rectangles as the
  funnel, and the result interpolated into it. The tolerances are pyfunnel's own: ``atolx``/``atoly``
  absolute, ``ltolx``/``ltoly`` relative to the local value, ``rtolx``/``rtoly`` relative to the range.
  For results of another tool, another step size or a shifted event, on any time grid.
- ``statistic``: RMS, mean and/or standard deviation over a window, each within
  ``rel_tol * RMS(y_ref) + abs_tol`` of the reference's (the reference's RMS over the window sets
  the scale for all three, so that the mean of a zero-mean signal has one). For stochastic outputs:
  a sea-state run regressed across seeds or machines by its RMS, not sample by sample.

Each returns an `Outcome`: the verdict, the worst deviation, where, the limit, and the band to plot.
"""

from __future__ import annotations

import contextlib
import io
import math
import tempfile
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .model import EXACT_ABS_TOL, Rule

__all__ = ["Outcome", "evaluate", "exact", "funnel", "statistic"]


class Outcome(NamedTuple):
    """One variable compared by one rule."""

    ok: bool
    worst: float  #: exact: max |y - y_ref|; funnel: the largest excursion outside the funnel; statistic: |s - s_ref|
    at_time: float  #: where (NaN for a statistic)
    limit: float  #: the allowed deviation there (0 for a funnel: any excursion fails)
    message: str  #: one line: the worst deviation, the time, the limit, the rule
    band: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  #: (t, lower, upper) for a plot


def _not_finite(t: np.ndarray, y: np.ndarray) -> Outcome | None:
    bad = ~np.isfinite(y)
    if bad.any():
        i = int(np.argmax(bad))
        return Outcome(False, math.inf, float(t[i]), 0.0, f"not finite ({y[i]!r}) at t = {t[i]:g} s")
    return None


def exact(t_ref, y_ref, t, y, rel_tol: float, abs_tol: float = EXACT_ABS_TOL) -> Outcome:
    """Every sample within ``rel_tol * range(y_ref) + abs_tol``, on the reference's time grid."""
    t_ref, y_ref, t, y = (np.asarray(a, dtype=float) for a in (t_ref, y_ref, t, y))
    bad = _not_finite(t, y)
    if bad:
        return bad
    if len(t) != len(t_ref) or not np.allclose(t, t_ref, rtol=0.0, atol=1e-9 * max(1.0, float(np.ptp(t_ref)))):
        return Outcome(False, math.inf, math.nan, 0.0, f"time grids differ: {len(t)} samples on [{t[0]:g}, {t[-1]:g}] "
                       f"s against {len(t_ref)} on [{t_ref[0]:g}, {t_ref[-1]:g}] s in the reference (the exact rule "
                       "compares sample by sample; a funnel compares any grids)")  # fmt: skip
    limit = rel_tol * float(np.ptp(y_ref)) + abs_tol
    dev = np.abs(y - y_ref)
    i = int(np.argmax(dev))
    ok = bool(np.all(dev <= limit))
    message = (f"worst |y - y_ref| = {dev[i]:.3g} at t = {t_ref[i]:g} s, limit {limit:.3g} "
               f"(rel_tol {rel_tol:g} of the range {np.ptp(y_ref):.3g} + abs_tol {abs_tol:g})")  # fmt: skip
    return Outcome(ok, float(dev[i]), float(t_ref[i]), limit, message, (t_ref, y_ref - limit, y_ref + limit))


_FUNNEL_KEYS = ("atolx", "atoly", "ltolx", "ltoly", "rtolx", "rtoly")


def funnel(t_ref, y_ref, t, y, **tol: float) -> Outcome:
    """The result inside the funnel around the reference (`pyfunnel.compareAndReport`, tolerances by its names)."""
    import pyfunnel

    t_ref, y_ref, t, y = (np.asarray(a, dtype=float) for a in (t_ref, y_ref, t, y))
    bad = _not_finite(t, y)
    if bad:
        return bad
    unknown = set(tol) - set(_FUNNEL_KEYS)
    if unknown:
        raise TypeError(f"funnel() got unexpected tolerances {', '.join(sorted(unknown))}")
    shown = ", ".join(f"{k} {v:g}" for k, v in tol.items())
    span = max(1.0, abs(t_ref[-1]))
    if abs(t[0] - t_ref[0]) > 1e-9 * span or abs(t[-1] - t_ref[-1]) > 1e-9 * span:
        return Outcome(False, math.inf, math.nan, 0.0, f"the result spans [{t[0]:g}, {t[-1]:g}] s and the reference "
                       f"[{t_ref[0]:g}, {t_ref[-1]:g}] s: a funnel compares the same span")  # fmt: skip
    t = t.copy()
    t[0], t[-1] = t_ref[0], t_ref[-1]  # the same end points to the bit (pyfunnel insists)
    with tempfile.TemporaryDirectory(prefix="wavecat-funnel-") as out:
        said = io.StringIO()
        with contextlib.redirect_stdout(said):
            status = pyfunnel.compareAndReport(t_ref, y_ref, t, y, outputDirectory=out, **tol)
        if status != 0:
            raise RuntimeError(f"pyfunnel failed (status {status}): {' '.join(said.getvalue().split())}")
        errors = _read_xy(Path(out) / "errors.csv")
        lower, upper = _read_xy(Path(out) / "lowerBound.csv"), _read_xy(Path(out) / "upperBound.csv")
    i = int(np.argmax(errors[1]))
    worst, at = float(errors[1][i]), float(errors[0][i])
    ok = worst == 0.0
    message = (f"worst excursion outside the funnel {worst:.3g} at t = {at:g} s ({shown})" if not ok
               else f"inside the funnel ({shown})")  # fmt: skip
    # one time axis for the plot: the bounds where the reference is sampled
    band = (t_ref, np.interp(t_ref, *lower), np.interp(t_ref, *upper))
    return Outcome(ok, worst, at, 0.0, message, band)


def _read_xy(path: Path) -> tuple[np.ndarray, np.ndarray]:
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return data[:, 0], data[:, 1]


_STATS = {
    "rms": lambda v: float(np.sqrt(np.mean(v * v))),
    "mean": lambda v: float(np.mean(v)),
    "std": lambda v: float(np.std(v)),
}


def statistic(t_ref, y_ref, t, y, statistics=("rms",), rel_tol: float = 0.0, abs_tol: float = 0.0,
              window: tuple[float, float] | None = None) -> Outcome:  # fmt: skip
    """Each of `statistics` over `window` within ``rel_tol * RMS(y_ref) + abs_tol`` of the reference's."""
    t_ref, y_ref, t, y = (np.asarray(a, dtype=float) for a in (t_ref, y_ref, t, y))
    lo, hi = window if window else (t_ref[0], t_ref[-1])
    ref = y_ref[(t_ref >= lo) & (t_ref <= hi)]
    new = y[(t >= lo) & (t <= hi)]
    where = f"over [{lo:g}, {hi:g}] s"
    if not len(new) or not len(ref):
        return Outcome(False, math.inf, math.nan, 0.0, f"no samples {where}")
    bad = _not_finite(t[(t >= lo) & (t <= hi)], new)
    if bad:
        return bad
    limit = rel_tol * _STATS["rms"](ref) + abs_tol
    worst: tuple[float, str] | None = None
    for name in statistics:
        s, s_ref = _STATS[name](new), _STATS[name](ref)
        dev = abs(s - s_ref)
        text = f"{name} {s:.6g} against {s_ref:.6g} in the reference: |diff| {dev:.3g}"
        if worst is None or dev > worst[0]:
            worst = (dev, text)
    assert worst is not None
    ok = worst[0] <= limit
    message = (f"{worst[1]}, limit {limit:.3g} (rel_tol {rel_tol:g} of the reference's RMS + abs_tol {abs_tol:g}) "
               f"{where}")  # fmt: skip
    return Outcome(ok, worst[0], math.nan, limit, message)


def evaluate(rule: Rule, t_ref, y_ref, t, y, rel_tol: float) -> Outcome:
    """`rule` applied to one variable; `rel_tol` is the case's RelTol (the exact rule's default)."""
    if rule.kind == "exact":
        return exact(t_ref, y_ref, t, y, rule.tol.get("rel_tol", rel_tol), rule.tol.get("abs_tol", EXACT_ABS_TOL))
    if rule.kind == "funnel":
        return funnel(t_ref, y_ref, t, y, **rule.tol)
    if rule.kind == "statistic":
        return statistic(t_ref, y_ref, t, y, rule.statistics, rule.tol.get("rel_tol", 0.0),
                         rule.tol.get("abs_tol", 0.0), rule.window)  # fmt: skip
    raise ValueError(f"unknown rule {rule.kind!r}")
