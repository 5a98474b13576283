"""Figures 8, 11 and 12 of section 3: gas-spring curves and the compression-test comparison.

`pontoon_curves` writes Figure 8 (force and stiffness vs compression) and Figure 12 (stiffness vs
the internal pressure p0) as PNG + CSV. `read_compression_test` reads a measured force-compression
file (CSV, columns compression [mm] and force [N]) with line-numbered errors, and
`write_measured_comparison` writes Figure 11 (model vs measurement) and its error figures.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from wavecat.exceptions import InvalidValue
from wavecat.gasspring import GasSpring, GasSpringParams, MeasuredComparison, compare_measured
from wavecat.pontoon import default_static_load

from ..cosim import TooLarge, read_bounded
from . import options
from .result import StudyResult, write_json

__all__ = ["REPORT_COMPRESSIONS_MM", "CompressionFileError", "pontoon_curves", "read_compression_test",
           "read_test_header", "CompressionTestHeader", "spring_label",
           "write_measured_comparison", "measured_dict", "spring_of", "run_pontoon_curves",
           "run_pontoon_compare"]  # fmt: skip

REPORT_COMPRESSIONS_MM = (5.0, 10.0, 20.0, 40.0, 60.0)


class CompressionFileError(ValueError):
    """A malformed compression-test file; the message names the file and the line."""

    def __init__(self, path: Path | str, line: int, problem: str):
        self.path, self.line, self.problem = str(path), line, problem
        super().__init__(f"{path}:{line}: {problem}")


PARAMETERS_PREFIX = "# wavecat-parameters:"


class CompressionTestHeader(NamedTuple):
    """What the comment lines of a compression test say about it (`read_test_header`)."""

    synthetic: bool  #: a comment says SYNTHETIC: generated data, not a measurement
    parameters: dict[str, Any]  #: the pontoon the test was made with (GasSpringParams fields, geometry)


def read_test_header(path: Path | str) -> CompressionTestHeader:
    """The comment lines of a compression test.

    ``# wavecat-parameters: p0=20000 R=0.25 a=0.12 L=1.2 geometry=paper`` names the pontoon the test
    was made with: the comparison uses it unless an option overrides a value. A comment with the
    word SYNTHETIC marks generated data (the figure then says so).

    Raises
    ------
    CompressionFileError
        An unknown parameter or a value that is not a finite number.
    """
    from wavecat.gasspring import GasSpringParams

    path = Path(path)
    fields = {f.name for f in dataclasses.fields(GasSpringParams)}
    synthetic, params = False, {}
    for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        text = line.strip()
        if not text.startswith("#"):
            continue
        synthetic = synthetic or "SYNTHETIC" in text
        if not text.startswith(PARAMETERS_PREFIX):
            continue
        for token in text[len(PARAMETERS_PREFIX) :].split():
            key, sep, value = token.partition("=")
            if key == "geometry" and sep:
                params["geometry"] = value
                continue
            if key not in fields or not sep:
                raise CompressionFileError(path, n, f"unknown pontoon parameter {token!r}: use key=value with "
                                           f"{', '.join(sorted(fields))} or geometry")  # fmt: skip
            try:
                number = float(value)
            except ValueError:
                number = math.nan
            if not math.isfinite(number):
                raise CompressionFileError(path, n, f"pontoon parameter {key} = {value!r} is not a finite number")
            params[key] = number
    return CompressionTestHeader(synthetic, params)


def read_compression_test(path: Path | str) -> tuple[np.ndarray, np.ndarray]:
    """(compression [m], force [N]) from a CSV with a header naming compression [mm] and force [N].

    Lines starting with ``#`` are comments. Compressions must be numbers >= 0, strictly increasing.

    Raises
    ------
    CompressionFileError
        Missing file or columns, non-numeric values, negative or unsorted compressions.
    """
    path = Path(path)
    try:
        raw = read_bounded(path, "curve")
    except TooLarge as exc:
        raise CompressionFileError(path, 0, str(exc).removeprefix(f"{path}: ")) from None
    except OSError as exc:
        raise CompressionFileError(path, 0, f"cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise CompressionFileError(path, line, f"is not UTF-8 text (byte 0x{raw[exc.start]:02x}); save it as UTF-8") \
            from None  # fmt: skip
    rows = [
        (i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows:
        raise CompressionFileError(path, 1, "no header: expected columns compression [mm] and force [N]")
    head_line, head = rows[0]
    names = [c.strip().lower() for c in next(csv.reader([head]))]
    try:
        ix = next(i for i, n in enumerate(names) if n.startswith("compression"))
        iF = next(i for i, n in enumerate(names) if n.startswith("force"))
    except StopIteration:
        raise CompressionFileError(
            path, head_line, f"header {head!r} lacks a compression [mm] or a force [N] column"
        ) from None
    xs, fs = [], []
    for line_no, line in rows[1:]:
        cells = next(csv.reader([line]))
        if len(cells) <= max(ix, iF):
            raise CompressionFileError(path, line_no, f"expected {len(names)} columns, found {len(cells)}")
        try:
            x, f = float(cells[ix]), float(cells[iF])
        except ValueError:
            raise CompressionFileError(path, line_no, f"not a number: {line.strip()!r}") from None
        if not (math.isfinite(x) and math.isfinite(f)):
            raise CompressionFileError(path, line_no, f"not a finite number: {line.strip()!r}")
        if x < 0:
            raise CompressionFileError(path, line_no, f"compression {x:g} mm is negative")
        if xs and x <= xs[-1] * 1e3:
            raise CompressionFileError(
                path, line_no, f"compression {x:g} mm is not above the previous {xs[-1] * 1e3:g} mm"
            )
        xs.append(x * 1e-3)
        fs.append(f)
    if not xs:
        raise CompressionFileError(path, head_line, "no data rows after the header")
    return np.array(xs), np.array(fs)


def pontoon_curves(spring: GasSpring, out: Path, load: float | None = None, x_max: float = 0.1) -> dict[str, Any]:
    """Figure 8 and Figure 12 (PNG + CSV) into `out`; returns the figures and the file paths."""
    from .plots import plot_gas_spring

    load = default_static_load() if load is None else float(load)
    out.mkdir(parents=True, exist_ok=True)
    xs = np.linspace(0.0, min(x_max, spring.x_max), 201)
    F = np.array([spring.force(x) for x in xs])
    k = np.array([spring.stiffness(x) for x in xs])
    p0s = np.linspace(0.0, 60000.0, 61)
    fixed_mm = (20.0, 40.0)
    k_p0 = {f"{m:g}mm": [spring.with_params(p0=p).stiffness(m * 1e-3) for p in p0s] for m in fixed_mm}
    k_eq = []
    for p in p0s:
        try:
            k_eq.append(spring.with_params(p0=p).equilibrium(load).stiffness)
        except ValueError:
            k_eq.append(math.nan)
    paths = {
        "figure8_csv": out / "figure8_gas_spring.csv",
        "figure8": out / "figure8_gas_spring.png",
        "figure12_csv": out / "figure12_stiffness_vs_p0.csv",
        "figure12": out / "figure12_stiffness_vs_p0.png",
    }
    with paths["figure8_csv"].open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["compression_mm", "force_N", "stiffness_N_per_m", "pressure_Pa"])
        for x, f, kk in zip(xs, F, k, strict=True):
            w.writerow([f"{1e3 * x:.6g}", f"{f:.9g}", f"{kk:.9g}", f"{spring.pressure(x):.9g}"])
    with paths["figure12_csv"].open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["p0_Pa", "stiffness_at_equilibrium_N_per_m", *(f"stiffness_at_{m}_N_per_m" for m in k_p0)])
        for i, p in enumerate(p0s):
            w.writerow([f"{p:.6g}", f"{k_eq[i]:.9g}", *(f"{v[i]:.9g}" for v in k_p0.values())])
    eq = spring.equilibrium(load)
    plot_gas_spring(xs, F, k, p0s, k_eq, k_p0, eq, load, paths["figure8"], paths["figure12"], spring)
    table = {"compression_mm": list(REPORT_COMPRESSIONS_MM)}
    valid = [m for m in REPORT_COMPRESSIONS_MM if m * 1e-3 <= spring.x_max]
    table["force_N"] = [spring.force(m * 1e-3) for m in valid]
    table["stiffness_N_per_m"] = [spring.stiffness(m * 1e-3) for m in valid]
    return {
        **table,
        "parameters": {k: getattr(spring.params, k) for k in ("R", "a", "L", "p0", "pa")},
        "geometry": spring.geometry,
        "x_max_mm": 1e3 * spring.x_max,
        "equilibrium": {
            "load_N": eq.load,
            "compression_mm": 1e3 * eq.x,
            "stiffness_N_per_m": eq.stiffness,
            "pressure_Pa": eq.p1,
        },  # fmt: skip
        "files": {k: str(v) for k, v in paths.items()},
    }


def write_measured_comparison(spring: GasSpring, cmp: MeasuredComparison, out: Path, name: str,
                              synthetic: bool = False) -> dict[str, Path]:  # fmt: skip
    """Figure 11 (the model's and the test's force vs compression) as PNG, and the errors with the
    model's parameters as JSON; `synthetic` data are labelled as such, not as a measurement."""
    from .plots import plot_measured_comparison

    out.mkdir(parents=True, exist_ok=True)
    paths = {"figure11": out / f"figure11_{name}.png", "json": out / f"figure11_{name}.json"}
    xs = np.linspace(0.0, min(spring.x_max, 1.05 * float(cmp.compression.max())), 200)
    label = f"synthetic test data (not a measurement): {name}" if synthetic else f"measured: {name}"
    plot_measured_comparison(xs, [spring.force(x) for x in xs], cmp, paths["figure11"], label=label,
                             model_label=f"model, eqs (5)-(13), {spring_label(spring)}")  # fmt: skip
    write_json(paths["json"], measured_dict(cmp, spring, synthetic))
    return paths


def spring_label(spring: GasSpring) -> str:
    """'paper geometry, p0 = 20 kPa, R = 0.25 m, a = 0.12 m, L = 1.2 m' (figure labels, messages)."""
    p = spring.params
    return f"{spring.geometry} geometry, p0 = {p.p0 / 1e3:g} kPa, R = {p.R:g} m, a = {p.a:g} m, L = {p.L:g} m"


def measured_dict(cmp: MeasuredComparison, spring: GasSpring | None = None, synthetic: bool = False) -> dict[str, Any]:
    """The comparison's figures; with `spring`, the model's parameters and geometry too."""
    model = {} if spring is None else {"model": {**dataclasses.asdict(spring.params), "geometry": spring.geometry}}
    return {
        "synthetic": synthetic,
        **model,
        "points": int(cmp.compression.size),
        "max_abs_error_N": cmp.max_abs_error,
        "at_compression_mm": 1e3 * cmp.at_abs,
        "max_rel_error_pct": 100.0 * cmp.max_rel_error,
        "rel_at_compression_mm": 1e3 * cmp.at_rel,
        "rel_floor_N": cmp.rel_floor,
        "paper": {"max_abs_error_N": 84.278, "max_rel_error_pct": 10.5},
    }


def spring_of(geometry: str | None = None, base: dict[str, Any] | None = None, **given: float | None) -> GasSpring:
    """The pontoon of the options (`radius`, `a`, `L`, `p0`, `pa`; None: not given); `base` (a compression
    test's own parameters) fills those not given. `InvalidValue` naming the option of a bad one."""

    options.check(geometry=geometry)
    base = dict(base or {})
    geometry = geometry or base.pop("geometry", None) or "closed"
    base.pop("geometry", None)
    values = {**base, **{options.SPRING[name].field: v for name, v in given.items() if v is not None}}
    try:
        return GasSpring(GasSpringParams(**values), geometry)
    except (ValueError, ArithmeticError) as exc:
        if isinstance(exc, InvalidValue):
            raise
        raise options.Unsolvable(f"{_given(given)}: {exc}") from None


def _given(given: dict[str, float | None]) -> str:

    rows = {**options.SPRING, "load": options.OPTIONS["load"]}
    return " ".join(f"{rows[k].option} {v:g}" for k, v in given.items() if v is not None) or "the default pontoon"


def run_pontoon_curves(*, geometry: str | None = None, load: float | None = None, out: Path = Path("results"),
                       **spring: float | None) -> StudyResult:  # fmt: skip
    """``wavecat pontoon curves``: Figure 8 (F, k vs x) and Figure 12 (k vs p0) of the pontoon, PNG + CSV in `out`.

    `spring` takes ``radius``, ``a``, ``L``, ``p0``, ``pa`` (None: the default pontoon's).
    """

    options.check(load=load)
    g = spring_of(geometry, **spring)
    try:
        res = pontoon_curves(g, out, load=load)
    except (ValueError, ArithmeticError) as exc:
        raise options.Unsolvable(f"{_given({**spring, 'load': load})}: {exc}") from None
    eq = res["equilibrium"]
    lines = [f"Gas-spring pontoon ({res['geometry']} geometry): "
             + ", ".join(f"{k} = {v:g}" for k, v in res["parameters"].items()),
             f"{'x [mm]':>8s} {'F [N]':>10s} {'k [N/m]':>10s}"]  # fmt: skip
    for x, f, k in zip(res["compression_mm"], res["force_N"], res["stiffness_N_per_m"], strict=False):
        lines.append(f"{x:8g} {f:10.2f} {k:10.1f}")
    lines.append(f"equilibrium under {eq['load_N']:.1f} N: x = {eq['compression_mm']:.2f} mm, "
                 f"k = {eq['stiffness_N_per_m']:.1f} N/m, p1 = {eq['pressure_Pa']:.0f} Pa")  # fmt: skip
    files = {k: Path(v) for k, v in res.pop("files").items()}
    return StudyResult(res, "\n".join(lines), files, None, g)


def run_pontoon_compare(*, measured: Path, geometry: str | None = None, out: Path = Path("results"),
                        **spring: float | None) -> StudyResult:  # fmt: skip
    """``wavecat pontoon compare``: the model's force against a compression test (Figure 11) and its errors.

    The test's own pontoon (its header) is the model unless an option says otherwise.
    """
    try:
        x, f = read_compression_test(measured)
        header = read_test_header(measured)
    except ValueError as exc:
        raise InvalidValue("measured", measured, f"a compression test ({exc})") from None
    g = spring_of(geometry, header.parameters, **spring)
    if x[-1] > g.x_max:
        raise InvalidValue("measured", measured, f"a test within the model's geometric limit {1e3 * g.x_max:.6g} mm "
                           f"(it reaches {1e3 * x[-1]:g} mm)")  # fmt: skip
    try:
        cmp = compare_measured(g, x, f)
    except (ValueError, ArithmeticError) as exc:
        raise options.Unsolvable(f"the comparison for {_given(spring)}: {exc}") from None
    paths = write_measured_comparison(g, cmp, out, Path(measured).stem, synthetic=header.synthetic)
    d = measured_dict(cmp, g, header.synthetic)
    kind = "synthetic test data" if header.synthetic else "measured"
    text = (
        f"{measured} ({kind}; model: {spring_label(g)}): {d['points']} points; max absolute error "
        f"{d['max_abs_error_N']:.3f} N at {d['at_compression_mm']:g} mm, max relative error "
        f"{d['max_rel_error_pct']:.2f} % at {d['rel_at_compression_mm']:g} mm (paper's rig: 84.278 N, 10.5 %)"
    )
    return StudyResult(d, text, paths, None, cmp)
