"""The native stepping kernel (orchestrator/native/wavecat_stepper.c), compiled on first use.

`stepper()` returns the loaded kernel, or None when there is no C compiler or ``WAVECAT_NATIVE=0``;
the master then runs its Python loop, which makes the same calls (bit-identical results). The
library is cached by the hash of its source in ``$WAVECAT_CACHE`` (default ``~/.cache/wavecat``).
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

__all__ = ["WsOp", "stepper"]

SOURCE = Path(__file__).resolve().parent / "native" / "wavecat_stepper.c"
log = logging.getLogger("wavecat.orchestrator")


class WsOp(ctypes.Structure):
    """One operation of the plan (mirrors ws_op in wavecat_stepper.c)."""

    _fields_ = [
        ("kind", ctypes.c_int),
        ("tag", ctypes.c_int),
        ("fn", ctypes.c_void_p),
        ("component", ctypes.c_void_p),
        ("vr", ctypes.c_void_p),
        ("n", ctypes.c_size_t),
        ("buf", ctypes.c_void_p),
        ("n_route", ctypes.c_int),
        ("route_pos", ctypes.c_void_p),
        ("route_src", ctypes.c_void_p),
        ("h", ctypes.c_double),
    ]


@lru_cache(maxsize=1)
def stepper():
    """The kernel's ws_run function, or None (see the module docstring)."""
    if os.environ.get("WAVECAT_NATIVE", "1") == "0":
        return None
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None or not SOURCE.is_file():
        log.info("no C compiler: the master runs its Python loop")
        return None
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
    cache = Path(os.environ.get("WAVECAT_CACHE", Path.home() / ".cache" / "wavecat"))
    lib_path = cache / f"wavecat_stepper_{digest}.so"
    if not lib_path.is_file():
        cache.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=cache) as tmp:
            out = Path(tmp) / lib_path.name
            proc = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-o", str(out), str(SOURCE),
                                   "-lm"], capture_output=True, text=True)  # fmt: skip
            if proc.returncode != 0:
                why = proc.stderr[-500:]
                log.warning("stepping kernel did not compile (%s); the master runs its Python loop", why)
                return None
            os.replace(out, lib_path)
    lib = ctypes.CDLL(str(lib_path))
    fn = lib.ws_run
    fn.restype = ctypes.c_int
    fn.argtypes = [
        ctypes.POINTER(WsOp),
        ctypes.POINTER(ctypes.c_int),
        ctypes.c_int,
        ctypes.c_long,
        ctypes.c_long,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.POINTER(WsOp),
        ctypes.c_int,
        ctypes.c_long,
        ctypes.c_long,
        ctypes.c_void_p,
        ctypes.c_long,
        ctypes.POINTER(ctypes.c_long),
        ctypes.POINTER(ctypes.c_long),
        ctypes.POINTER(ctypes.c_int),
    ]
    return fn
