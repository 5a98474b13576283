"""Files read with a stated size bound: a command given /dev/zero or a gigabyte refuses it at once.

Every file a command reads (a system, a case, a reference, a measured curve, a checkpoint) is read through
`read_bounded`: a regular file larger than the bound is refused from its size, before a byte is read; anything
else (a device, a pipe) is read up to one byte past the bound and refused there. The bounds are far above any real
input of its kind (`LIMITS`) and named in the message.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["LIMITS", "TooLarge", "read_bounded", "check_size"]

MiB = 1 << 20
LIMITS = {
    "system": 64 * MiB,  #: an .ssd, or an .ssp archive (its FMUs inside)
    "archive member": 256 * MiB,  #: one file unpacked from an .ssp
    "case": 1 * MiB,  #: a regression case's TOML and its .opt
    "table": 256 * MiB,  #: a CSV of results, inputs or a reference
    "curve": 16 * MiB,  #: a measured compression curve
    "text": 16 * MiB,  #: a README, a run's JSON config and checkpoint
}
"""Bound of each kind of input [bytes]."""


class TooLarge(ValueError):
    """A file beyond its bound: the message names it, its size (or "endless") and the bound."""


def _words(n: int) -> str:
    return f"{n / MiB:g} MiB" if n >= MiB else f"{n} bytes"


def check_size(path: Path | str, kind: str) -> None:
    """Refuse a regular file of `kind` above its bound from its size alone (`TooLarge`); others pass here."""
    limit = LIMITS[kind]
    try:
        st = os.stat(path)
    except OSError:
        return  # the reader says what is wrong with it
    if stat.S_ISREG(st.st_mode) and st.st_size > limit:
        raise TooLarge(f"{path}: {_words(st.st_size)}, more than a {kind} file may be ({_words(limit)})")


def read_bounded(path: Path | str, kind: str) -> bytes:
    """The bytes of `path`, a file of `kind` (`LIMITS`); `TooLarge` past its bound, read no further than that."""
    check_size(path, kind)
    limit = LIMITS[kind]
    with open(path, "rb") as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise TooLarge(f"{path}: more than a {kind} file may be ({_words(limit)}; a device or a pipe without end?)")
    return data
