"""The native stepping kernel (orchestrator/cosim/c/wavecat_stepper.c), compiled on first use.

`stepper()` returns the loaded kernel, or None when there is no C compiler; the master then runs
its Python loop, which makes the same calls (bit-identical results; the master's ``kernel``
argument chooses one or the other by name). The
library is named by the hash of its source: a copy compiled beside the source (`compile_beside`,
what a packed FMU carries) is used first, then one cached in ``$WAVECAT_CACHE`` (default
the user cache folder, ``~/.cache/wavecat``), compiled on first use. A cache that cannot be
written means the Python loop.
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

__all__ = ["WsOp", "compile_beside", "stepper"]

SOURCE = Path(__file__).resolve().parent / "c" / "wavecat_stepper.c"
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


def _library_name() -> str:
    return f"wavecat_stepper_{hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]}.so"


def cache_dir() -> Path:
    """``$WAVECAT_CACHE``, else the user cache folder of platformdirs for ``wavecat``."""
    env = os.environ.get("WAVECAT_CACHE")
    if env:
        return Path(env)
    try:
        from platformdirs import user_cache_dir
    except ImportError:  # a packed FMU's master (its runtime need not have platformdirs): the XDG default
        return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wavecat"
    return Path(user_cache_dir("wavecat", appauthor=False))


def _compile(cc: str, out: Path) -> str | None:
    """Compile the kernel to `out`; the compiler's complaint, or None on success."""
    proc = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-o", str(out), str(SOURCE), "-lm"],
                          capture_output=True, text=True)  # fmt: skip
    return None if proc.returncode == 0 else proc.stderr[-500:]


def compile_beside(folder: Path | None = None) -> Path:
    """Compile the kernel next to its source (or into `folder`, next to a copy of the source), where
    `stepper` finds it without a compiler or a writable cache; return the library's path."""
    from .errors import BuildUnavailable

    folder = SOURCE.parent if folder is None else Path(folder)
    out = folder / _library_name()
    beside = SOURCE.parent / _library_name()
    if beside.is_file() and beside != out:  # compiled when the wheel was built (setup.py): no compiler needed
        shutil.copyfile(beside, out)
        return out
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise BuildUnavailable("compiling the stepping kernel needs a C compiler (gcc or cc) on PATH")
    why = _compile(cc, out)
    if why is not None:
        raise BuildUnavailable(f"the stepping kernel did not compile: {why}")
    return out


def _cached_library() -> Path | None:
    """The kernel compiled into the cache (compiling it on first use), or None."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        log.info("no C compiler: the master runs its Python loop")
        return None
    cache = cache_dir()
    lib_path = cache / _library_name()
    if lib_path.is_file():
        return lib_path
    try:
        cache.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=cache) as tmp:
            out = Path(tmp) / lib_path.name
            why = _compile(cc, out)
            if why is not None:
                log.warning("stepping kernel did not compile (%s); the master runs its Python loop", why)
                return None
            os.replace(out, lib_path)
    except OSError as exc:  # a read-only or missing home: the Python loop (same results)
        log.info("stepping kernel cache %s is not writable (%s); the master runs its Python loop", cache, exc)
        return None
    return lib_path


@lru_cache(maxsize=1)
def stepper():
    """The kernel's ws_run function, or None (see the module docstring)."""
    if not SOURCE.is_file():
        return None
    beside = SOURCE.parent / _library_name()
    lib_path = beside if beside.is_file() else _cached_library()
    if lib_path is None:
        return None
    lib = ctypes.CDLL(str(lib_path))
    fn = lib.ws_run
    fn.restype = ctypes.c_int
    fn.argtypes = [
        ctypes.POINTER(WsOp),  # ops
        ctypes.POINTER(ctypes.c_int),  # phase_start
        ctypes.POINTER(ctypes.c_int),  # phase_lead
        ctypes.c_int,  # n_phases
        ctypes.c_long,  # k0
        ctypes.c_long,  # n
        ctypes.c_double,  # t0
        ctypes.c_double,  # base
        ctypes.c_void_p,  # rec: n_phases + 1 record plans
        ctypes.c_long,  # rec_every
        ctypes.c_long,  # k_total
        ctypes.c_void_p,  # rows (NULL: nothing recorded)
        ctypes.c_long,  # stride
        ctypes.POINTER(ctypes.c_long),  # n_rows
        ctypes.POINTER(ctypes.c_long),  # fail_step
        ctypes.POINTER(ctypes.c_int),  # fail_op
    ]
    return fn
