"""Where the project's own files are, for the modules of the FMU build layer (which all import this one and
none of which it imports): the source checkout, if any, and the shipped systems."""

from __future__ import annotations

from pathlib import Path, PurePosixPath

from .registry import FMUS

__all__ = ["SHIPPED_PREFIX", "SYSTEMS_DIR", "checkout", "shipped_name"]

_HERE = Path(__file__).resolve().parent
SYSTEMS_DIR = _HERE.parent / "systems"
"""The shipped systems (``wavecat.orchestrator`` package data)."""
SHIPPED_PREFIX = PurePosixPath("../../build/fmus")
"""The folder the shipped systems name for their FMUs (relative to orchestrator/systems)."""


def checkout() -> Path | None:
    """The root of the source checkout this module runs from, or None for an installed package."""
    root = _HERE.parents[1]
    return root if (root / "Makefile").is_file() and (root / "fmus" / "native").is_dir() else None


def shipped_name(ssd: Path, source: str) -> str | None:
    """The registry's name of the FMU a shipped system's component names (``../../build/fmus/<Name>.fmu``),
    or None for any other file or source."""
    try:
        if ssd.resolve().parent != SYSTEMS_DIR:
            return None
    except OSError:
        return None
    src = PurePosixPath(source)
    if src.parent != SHIPPED_PREFIX or src.suffix != ".fmu" or src.stem not in FMUS:
        return None
    return src.stem
