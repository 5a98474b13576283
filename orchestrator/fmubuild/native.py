"""The FMUs' native layer compiled (fmus/native: the loader, the bridge, the process object, the worker),
and the scripted C FMI host the tests, the fuzz and the portable report run (`build_host`).

What is compiled from what, with which flags, is the table ``fmus/native/build.json`` (setup.py reads
it too, to compile the layer into a wheel).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path
from typing import NamedTuple

import wavecat.fmus as _fmu_sources

from ..cosim import BuildUnavailable

__all__ = ["BRIDGE_FILE", "HOST_SOURCE", "NATIVE_BUILD", "NATIVE_SOURCES", "PREBUILT", "PROCESS_FILE", "SANITIZE",
           "WORKER_FILE", "Native", "build_host", "build_native", "prebuilt_native", "sanitizer_env"]  # fmt: skip

NATIVE_SOURCES = Path(_fmu_sources.__file__).resolve().parent / "native"
PREBUILT = NATIVE_SOURCES / "prebuilt"
"""The native layer compiled when the wheel was built (setup.py), with prebuilt.json naming its Python."""
BRIDGE_FILE = "wavecat_fmi2_python.so"
PROCESS_FILE = "wavecat_process.so"
WORKER_FILE = "wavecat_worker"


class Native(NamedTuple):
    """The compiled native layer: the loader (the FMU's binary), the bridge and the process object
    beside it (fmus/native: the files and their jobs)."""

    loader: Path
    bridge: Path
    process: Path
    worker: Path


#: The native layer's files, sources and flags (fmus/native/build.json, which setup.py reads too).
NATIVE_BUILD = json.loads((NATIVE_SOURCES / "build.json").read_text())
_CFLAGS = [*NATIVE_BUILD["cflags"], "-Werror", f"-I{NATIVE_SOURCES / 'fmi2'}", f"-I{NATIVE_SOURCES}"]
#: The flags of `build_native(sanitize=True)`: AddressSanitizer and UndefinedBehaviorSanitizer (make fuzz).
SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=undefined"]


def _native_files(folder: Path) -> Native:
    return Native(folder / "wavecat_fmi2_loader.so", folder / BRIDGE_FILE, folder / PROCESS_FILE, folder / WORKER_FILE)


def prebuilt_native() -> Native | None:
    """The native layer the wheel carries (`PREBUILT`), if it was compiled for this Python; else None."""
    import json

    try:
        facts = json.loads((PREBUILT / "prebuilt.json").read_text())
    except (OSError, ValueError):
        return None
    native = _native_files(PREBUILT)
    this = f"{sys.version_info.major}.{sys.version_info.minor}"
    if facts.get("python_version") != this or not all(p.is_file() for p in native):
        return None
    return native


def build_native(out_dir: Path, sanitize: bool = False, prebuilt: bool = True) -> Native:
    """Compile the loader, the bridge (gcc, this Python's headers) and the process object; return
    their paths. With `sanitize`, under AddressSanitizer and UndefinedBehaviorSanitizer (the host
    must load libasan first: `SANITIZE`, make fuzz). With `prebuilt` (and not `sanitize`), the
    layer the wheel carries for this Python is used as it is, without a compiler.

    Raises
    ------
    BuildUnavailable
        No C compiler, no Python headers, or the compiler failed (its last lines).
    """
    if prebuilt and not sanitize and (ready := prebuilt_native()) is not None:
        return ready
    out_dir.mkdir(parents=True, exist_ok=True)
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise BuildUnavailable("building the FMUs' native layer needs a C compiler (gcc or cc) on PATH")
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        version = f"{sys.version_info.major}.{sys.version_info.minor}"
        raise BuildUnavailable(f"building the FMUs' native layer needs the Python headers: no Python.h in {include} "
                               f"(install the python{version}-dev package)")  # fmt: skip
    native = _native_files(out_dir)
    for file, t in NATIVE_BUILD["targets"].items():
        flags = [*_CFLAGS, *(SANITIZE if sanitize and t["sanitize"] else []), *t["flags"]]
        flags += [f"-I{include}"] if t["python"] else []
        sources = [str(NATIVE_SOURCES / f) for f in t["sources"]]
        proc = subprocess.run([cc, *flags, "-o", str(out_dir / file), *sources, *NATIVE_BUILD["libs"]],
                              capture_output=True, text=True)  # fmt: skip
        if proc.returncode != 0:
            tail = " / ".join(proc.stderr.strip().splitlines()[-3:])
            raise BuildUnavailable(f"{Path(cc).name} failed on {', '.join(t['sources'])}: {tail}")
    return native


HOST_SOURCE = Path(__file__).resolve().parent / "c" / "fmi2_host.c"


def build_host(target: Path, sanitize: bool = False, source: Path = HOST_SOURCE) -> Path:
    """Compile a C FMI 2.0 host (default: the scripted host ``fmi2_host.c``, no Python in its process)
    against the standard's headers; with `sanitize` under the sanitizers of `build_native`."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise BuildUnavailable("building a C FMI host needs a C compiler (gcc or cc) on PATH")
    target.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([cc, "-O2", "-g", "-Wall", "-Wextra", "-Werror", f"-I{NATIVE_SOURCES / 'fmi2'}",
                    *(SANITIZE if sanitize else []), "-o", str(target), str(source), "-ldl", "-lpthread"],
                   check=True)  # fmt: skip
    return target


def sanitizer_env(preload: bool = False) -> dict[str, str]:
    """The environment of a host that runs the sanitized layer: the sanitizers' options (no leak
    check: Python is never finalized, so its memory at exit is no leak of the layer; stop at the
    first report) and, for a host that is not sanitized itself (a Python host), `preload`: the
    sanitizers' runtimes in LD_PRELOAD."""
    env = {"ASAN_OPTIONS": "detect_leaks=0:halt_on_error=1:detect_odr_violation=2",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}  # fmt: skip
    if preload:
        cc = shutil.which("gcc") or "gcc"
        libs = [subprocess.run([cc, f"-print-file-name={lib}"], capture_output=True, text=True,
                               check=True).stdout.strip() for lib in ("libasan.so", "libubsan.so")]  # fmt: skip
        env["LD_PRELOAD"] = " ".join(libs)
    return env
