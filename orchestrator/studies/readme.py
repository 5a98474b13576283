"""A block of a Markdown file between two marker lines, replaced by a table (``--readme``: the README's tables
that `make readme` writes and CI checks)."""

from __future__ import annotations

from pathlib import Path

from wavecat.params import InvalidValue

from ..cosim import read_bounded

__all__ = ["read_readme", "replace_block"]


def replace_block(text: str, block: str, begin: str, end: str) -> str:
    """`text` with what lies between the lines `begin` and `end` replaced by `block`.

    Raises
    ------
    ValueError
        If the markers are missing or out of order.
    """
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"the markers {begin!r} and {end!r} are missing or out of order")
    return text[: i + len(begin)] + "\n" + block.strip("\n") + "\n" + text[j:]


def read_readme(readme: Path | None, begin: str, end: str, what: str) -> str | None:
    """The text of `readme` (None: no readme), checked to hold the markers `begin` and `end` before a study runs;
    `InvalidValue` naming it otherwise."""
    if readme is None:
        return None
    try:
        text = read_bounded(readme, "text").decode()
        replace_block(text, "", begin, end)
    except (OSError, ValueError) as exc:
        raise InvalidValue("readme", readme, f"a Markdown file with the {what} markers ({exc})") from None
    return text
