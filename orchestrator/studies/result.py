"""What a study's entry point returns: `StudyResult` (data for JSON, a table for people, the files).

Every command of the command line is one entry point (``run_compare``, ``run_seastate``, ...) that
takes its options as keywords, checks them against `wavecat.orchestrator.studies.options`, does
its work and returns a `StudyResult`; the command line only prints it. A Python user calls the
same functions and gets the same numbers.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, NamedTuple

__all__ = ["StudyResult", "to_json", "write_atomic", "write_json"]


class StudyResult(NamedTuple):
    """The result of one study's entry point.

    Attributes
    ----------
    data : dict
        JSON-ready figures (`as_dict` adds the files).
    text : str
        The table a person reads (Markdown, or the fixed-width table of the paper's section 5).
    files : dict
        What the study wrote: kind -> path.
    error : str or None
        A run that stopped with this error (the command exits 1); the figures are of what ran.
    value : object
        The study's own result (`Comparison`, `SeaStateStudy`, `OptimizeResult`, ...), for Python callers.
    """

    data: dict[str, Any]
    text: str
    files: dict[str, Path] = {}
    error: str | None = None
    value: Any = None

    def as_dict(self) -> dict[str, Any]:
        """The figures and, when the study wrote any, ``files`` (kind -> path as text)."""
        if not self.files:
            return dict(self.data)
        return {**self.data, "files": {k: str(v) for k, v in self.files.items()}}

    def markdown(self) -> str:
        """The table a person reads."""
        return self.text


def to_json(data: Any) -> str:
    """One line of strict JSON: NaN (a quantity that does not apply, e.g. an ideal valve's conductance) and
    infinities as null, paths as text, named tuples as objects."""
    return json.dumps(_plain(data), allow_nan=False)


def write_json(path: Path, data: Any, indent: int = 2, atomic: bool = False) -> Path:
    """Write a result file as strict JSON (the one writer of every study's JSON file): what `to_json` prints, indented,
    with a final newline. A figure that does not apply or was not measured (NaN) is null, never the ``NaN`` that
    strict readers (browsers, jq, most languages' parsers) refuse. With `atomic`, through a temporary file beside it
    (a file a long run rewrites as it goes: a reader never sees half of it)."""
    text = json.dumps(_plain(data), indent=indent, allow_nan=False) + "\n"
    if atomic:
        write_atomic(path, text)
    else:
        path.write_text(text)
    return path


def write_atomic(path: Path, text: str) -> None:
    """Write `text` through a temporary file beside `path`, then rename it: a reader sees the old file or the new one
    whole (a run's checkpoint and the files it rewrites as it goes)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _plain(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if hasattr(obj, "_asdict"):
        return _plain(obj._asdict())
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return _plain(obj.tolist())
    return obj
