"""The command line's value types, by an option's kind (`wavecat.orchestrator.studies.options.Option.kind`):
text to a value, or argparse's error in the user's words."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from wavecat.indicators import CRITERIA
from wavecat.spectra import HEADINGS, sea_state

__all__ = ["PARSE", "finite"]


def finite(text: str) -> float:
    """argparse type: a finite number (argparse adds the option's name)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _heading(text: str) -> float:
    """--heading: degrees or a name (head, bow, beam, quartering, following)."""
    return HEADINGS[text] if text in HEADINGS else finite(text)


def _criterion(text: str) -> float:
    """--criterion: m/s² or a name of `wavecat.indicators.CRITERIA` (bridge, light-work, ...)."""
    if text in CRITERIA:
        return CRITERIA[text][0]
    try:
        return finite(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"{text!r} is neither a number nor one of {', '.join(CRITERIA)}") from None


def _sea_state(text: str) -> int:
    try:
        return sea_state(text).code
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text}: must be {getattr(exc, 'rule', exc)}") from None


PARSE: dict[str, Callable[[str], Any]] = {
    "real": finite,
    "int": int,
    "text": str,
    "path": Path,
    "heading": _heading,
    "sea_state": _sea_state,
    "criterion": _criterion,
}
