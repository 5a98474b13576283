"""The files of a case read and checked, and the one error a malformed case gives.

`read_opt` (``<Name>_ref.opt``) and `read_csv_checked` (``<Name>_ref.csv``, ``<Name>_in.csv``)
check every line; `CaseFile` checks the values of ``<Name>_case.toml``. Every problem raises
`MalformedCase`, one line naming the file and the line.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...cosim import TooLarge, read_bounded

__all__ = ["DEFAULT_REL_TOL", "OPT_KEYS", "CaseFile", "MalformedCase", "line_of", "read_csv_checked", "read_opt"]

OPT_KEYS = ("StartTime", "StopTime", "StepSize", "RelTol")
DEFAULT_REL_TOL = 1e-6  #: RelTol when the .opt has none


class MalformedCase(Exception):
    """A case that cannot run as written: ``FILE:LINE: what is wrong`` (the command exits 2)."""

    def __init__(self, path: Path, line: int | None, message: str):
        self.path, self.line, self.message = Path(path), line, message
        where = f"{path}:{line}" if line else f"{path}"
        super().__init__(f"{where}: {message}")


def line_of(text: str, *needles: str) -> int | None:
    """The line (1-based) of the last of `needles`, each searched from the line of the one before."""
    lines = text.splitlines()
    at = 0
    for needle in needles:
        pattern = re.compile(rf"(^|[\s\[.\"']){re.escape(needle)}($|[\s\]=.\"',])")
        for i in range(at, len(lines)):
            if pattern.search(lines[i].split("#", 1)[0]):
                at = i
                break
        else:
            return at + 1 if at else None
    return at + 1


def read_opt(path: Path) -> dict[str, float]:
    """``<Name>_ref.opt``: ``Key, value`` lines of `OPT_KEYS` (`MalformedCase` naming the line)."""
    if not path.is_file():
        raise MalformedCase(path, None, "missing: the experiment of the case (StartTime, StopTime, StepSize, RelTol "
                                        "as 'Key, value' lines)")  # fmt: skip
    out: dict[str, float] = {}
    for i, line in enumerate(read_text(path, "case").splitlines(), 1):
        if not line.strip():
            continue
        key, sep, value = (s.strip() for s in line.partition(","))
        if not sep:
            raise MalformedCase(path, i, f"{line.strip()!r} is not 'Key, value'")
        if key not in OPT_KEYS:
            raise MalformedCase(path, i, f"unknown key {key!r}; the keys are {', '.join(OPT_KEYS)}")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not math.isfinite(number):
            raise MalformedCase(path, i, f"{key} {value!r} is not a finite number")
        out[key] = number
    for key in OPT_KEYS[:3]:
        if key not in out:
            raise MalformedCase(path, None, f"no {key}")
    if out["StopTime"] <= out["StartTime"]:
        raise MalformedCase(path, None, f"StopTime {out['StopTime']:g} is not after StartTime {out['StartTime']:g}")
    if out["StepSize"] <= 0:
        raise MalformedCase(path, None, f"StepSize {out['StepSize']:g} must be > 0")
    if out.get("RelTol", 0.0) < 0:
        raise MalformedCase(path, None, f"RelTol {out['RelTol']:g} must be >= 0")
    return out


def read_text(path: Path, kind: str) -> str:
    """The UTF-8 text of a case's file of `kind` (`wavecat.orchestrator.cosim.bounded.LIMITS`): `MalformedCase`
    naming it when it is past its bound, unreadable or not UTF-8."""
    try:
        data = read_bounded(path, kind)
    except TooLarge as exc:
        raise MalformedCase(path, None, str(exc).removeprefix(f"{path}: ")) from None
    except OSError as exc:
        raise MalformedCase(path, None, f"cannot read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MalformedCase(path, data[: exc.start].count(b"\n") + 1, "is not UTF-8 text") from None


def read_csv_checked(path: Path, names: Sequence[str] | None = None) -> np.ndarray:
    """A CSV of fmpy's format (quoted header, ``time`` first) as a structured array, every cell checked:
    a number, finite, and time that never goes back. `names`: the columns after time it must have."""
    if not path.is_file():
        raise MalformedCase(path, None, "missing")
    with io.StringIO(read_text(path, "table"), newline="") as f:
        rows = csv.reader(f)
        try:
            header = [h.strip() for h in next(rows)]
        except StopIteration:
            raise MalformedCase(path, 1, "empty file") from None
        if not header or header[0] != "time":
            raise MalformedCase(path, 1, f"the first column must be 'time', not {header[0] if header else ''!r}")
        if names is not None and tuple(header[1:]) != tuple(names):
            raise MalformedCase(path, 1, f"columns {', '.join(header[1:])} are not the case's variables "
                                         f"{', '.join(names)} (wavecat regress update rewrites it)")  # fmt: skip
        if len(set(header)) != len(header):
            raise MalformedCase(path, 1, "a column name repeats")
        values: list[list[float]] = []
        for row in rows:
            line = rows.line_num
            if not row or not "".join(row).strip():
                continue
            if len(row) != len(header):
                raise MalformedCase(path, line, f"{len(row)} values where the header has {len(header)} columns")
            try:
                numbers = [float(v) for v in row]
            except ValueError:
                bad = next(v for v in row if not _is_number(v))
                raise MalformedCase(path, line, f"{bad!r} is not a number") from None
            for name, v in zip(header, numbers, strict=True):
                if not math.isfinite(v):
                    raise MalformedCase(path, line, f"{name} = {v!r} is not finite")
            if values and numbers[0] < values[-1][0]:
                raise MalformedCase(path, line, f"time {numbers[0]!r} goes back (the row before is at "
                                                f"{values[-1][0]!r})")  # fmt: skip
            values.append(numbers)
    if not values:
        raise MalformedCase(path, 2, "no rows")
    data = np.array([tuple(v) for v in values], dtype=[(n, np.float64) for n in header])
    return data


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ----------------------------------------------------------------------------------------------- the case file


class CaseFile:
    """Checks of one case file's values; every error names the file and the line of the key."""

    def __init__(self, path: Path, text: str):
        self.path, self.text = path, text

    def fail(self, message: str, *where: str):
        raise MalformedCase(self.path, line_of(self.text, *where) if where else None, message)

    def number(self, value: Any, what: str, *where: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.fail(f"{what} = {value!r} must be a finite number", *where)
        if value < 0 or (positive and value == 0):
            self.fail(f"{what} = {value!r} must be {'> 0' if positive else '>= 0'}", *where)
        return float(value)
