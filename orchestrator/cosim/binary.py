"""An FMU's binary, checked before anything loads it: a damaged shared library must be a message, not a SIGBUS.

The dynamic loader maps an ELF file's loadable segments as its program headers describe them; a file cut short
(a truncated download, a full disk) maps pages past its end, and the first touch of one kills the process with
SIGBUS, before any FMI call could return an error. `check_binary` reads the FMU's
``binaries/<platform>/<modelIdentifier>.so`` inside the archive and refuses it, naming the FMU and what is wrong,
when it is not a shared library this machine can load: not ELF, another class, byte order or architecture,
not a shared object, or a program header table or a loadable segment that reaches past the end of the file.
"""

from __future__ import annotations

import platform
import struct
import zipfile
from pathlib import Path

__all__ = ["BinaryError", "check_binary", "PLATFORM_DIR"]

PLATFORM_DIR = "linux64"
"""The binaries folder this machine loads (FMI 2.0's name for Linux x86-64)."""

_MACHINES = {62: "x86-64", 183: "AArch64", 3: "x86", 40: "ARM", 243: "RISC-V"}
_PT_LOAD = 1
_ET_DYN = 3
_HEADER = 64  # an ELF64 file header
_MAX_TABLE = 1 << 20  # a program header table ends within the first MiB of any real library


class BinaryError(ValueError):
    """The FMU's binary is missing or cannot be loaded here; the message names the FMU and what is wrong."""


def _machine() -> int:
    return {"x86_64": 62, "amd64": 62, "aarch64": 183, "arm64": 183}.get(platform.machine().lower(), 62)


def check_binary(fmu: Path | str, model_identifier: str) -> None:
    """Raise `BinaryError` unless the FMU's Linux binary is a whole ELF64 shared object for this machine.

    Reads the archive's member (no extraction); the checks are the loader's own preconditions: the ELF
    identification (64-bit, little-endian), the type (a shared object), the architecture (this machine's),
    and that the program header table and every loadable segment's file extent lie within the file.
    """
    fmu = Path(fmu)
    member = f"binaries/{PLATFORM_DIR}/{model_identifier}.so"
    try:
        with zipfile.ZipFile(fmu) as z:
            try:
                info = z.getinfo(member)
            except KeyError:
                raise BinaryError(f"{fmu}: has no {member} (no binary for this platform)") from None
            size = info.file_size
            with z.open(info) as f:
                head = f.read(_HEADER)
                if len(head) < _HEADER or head[:4] != b"\x7fELF":
                    raise BinaryError(f"{fmu}: {member} is not an ELF file ({size} bytes)")
                ei_class, ei_data = head[4], head[5]
                if ei_class != 2 or ei_data != 1:
                    raise BinaryError(f"{fmu}: {member} is a {'32' if ei_class == 1 else '?'}-bit or big-endian ELF "
                                      "file; this machine loads 64-bit little-endian ones")  # fmt: skip
                e_type, e_machine = struct.unpack_from("<HH", head, 16)
                (e_phoff,) = struct.unpack_from("<Q", head, 32)
                e_phentsize, e_phnum = struct.unpack_from("<HH", head, 54)
                if e_type != _ET_DYN:
                    raise BinaryError(f"{fmu}: {member} is an ELF file of type {e_type}, not a shared object (3)")
                if e_machine != _machine():
                    built = _MACHINES.get(e_machine, f"machine {e_machine}")
                    here = _MACHINES.get(_machine(), platform.machine())
                    raise BinaryError(f"{fmu}: {member} is built for {built}, not this machine's {here}")
                table_end = e_phoff + e_phentsize * e_phnum
                if e_phentsize < 56 or e_phnum == 0 or table_end > size:
                    raise BinaryError(f"{fmu}: {member} is damaged: its program header table ({e_phnum} entries at "
                                      f"byte {e_phoff}) ends past the file's {size} bytes (truncated?)")  # fmt: skip
                if table_end > _MAX_TABLE:
                    raise BinaryError(f"{fmu}: {member} is damaged: its program header table ends at byte "
                                      f"{table_end}")  # fmt: skip
                data = head + f.read(max(0, table_end - _HEADER))
                table = data[e_phoff:table_end]
    except zipfile.BadZipFile as exc:
        raise BinaryError(f"{fmu}: not a readable FMU archive ({exc})") from None
    for i in range(e_phnum):
        p_type, _, p_offset, _, _, p_filesz = struct.unpack_from("<IIQQQQ", table, i * e_phentsize)
        if p_type == _PT_LOAD and p_offset + p_filesz > size:
            raise BinaryError(f"{fmu}: {member} is truncated: its loadable segment {i} reaches byte "
                              f"{p_offset + p_filesz}, the file has {size}")  # fmt: skip
