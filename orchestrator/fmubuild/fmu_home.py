"""Where the FMUs are: one answer for every command, in a checkout and in an installed package.

`fmu_dir` gives the folder that holds the FMUs of the registry (and `fmu_path` one FMU, plain or
packed), in this order:

1. ``$WAVECAT_FMU_DIR``, when set: the user's folder (it must hold the FMU asked for).
2. A source checkout (this file beside ``fmus/`` and a ``Makefile``): its ``build/fmus``, which
   ``make fmus`` builds; missing FMUs are an error that says so.
3. An installed package: a per-user cache, ``$WAVECAT_CACHE`` (default: platformdirs' user cache
   folder for ``wavecat``, ``~/.cache/wavecat`` on Linux) ``/fmus/<key>``, built on first use from
   what the package carries (the slave scripts, the bundled library, the native layer precompiled
   in the wheel) with a progress line on stderr. The key names the wavecat version, the Python and
   the environment (the FMUs record which Python runs them) and a digest of the sources, so another
   environment or version builds its own. Two processes building at once wait for each other (a lock file).

The shipped systems (orchestrator/systems/*.ssd) name their FMUs ``../../build/fmus/<Name>.fmu``,
which third-party tools resolve in a checkout; `read_installed` resolves them through `shipped_source`,
so they work from an installed package and honour ``$WAVECAT_FMU_DIR``.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from ..cosim import BuildUnavailable, System, cache_dir, read_system
from .errors import FmusUnavailable
from .registry import FMUS, PACKED
from .sources import SYSTEMS_DIR, checkout, shipped_name

__all__ = [
    "BuildUnavailable",
    "FmusUnavailable",
    "SYSTEMS_DIR",
    "cache_dir",
    "checkout",
    "fmu_dir",
    "fmu_path",
    "read_installed",
    "shipped_source",
]


def _sources_digest() -> str:
    """A digest of what the FMUs are built from (the slave scripts, the native layer, the library)."""
    import wavecat

    from . import fmu_build

    h = hashlib.sha256()
    roots = [fmu_build.FMU_SOURCES, Path(wavecat.__file__).resolve().parent]
    for root in roots:
        for path in sorted(root.rglob("*")):
            if path.suffix in (".py", ".c", ".h", ".ssd") and "__pycache__" not in path.parts:
                h.update(str(path.relative_to(root)).encode())
                h.update(path.read_bytes())
    return h.hexdigest()[:12]


@functools.lru_cache(maxsize=1)
def _key() -> str:
    """The cache folder's name (hashing the sources once per process: every shipped component asks)."""
    import wavecat

    env = hashlib.sha256(f"{sys.prefix}\0{sys.version}".encode()).hexdigest()[:8]
    return f"{wavecat.__version__}-py{sys.version_info.major}{sys.version_info.minor}-{env}-{_sources_digest()}"


def _names(packed: bool) -> list[str]:
    return list(FMUS) + (list(PACKED) if packed else [])


def fmu_dir(packed: bool = False, progress: bool | None = None) -> Path:
    """The folder holding the FMUs of the registry (with `packed`, the packed ones too), built into
    the user cache first if this is an installed package (see the module docstring).

    Parameters
    ----------
    packed : bool
        Also the packed FMUs of `registry.PACKED`.
    progress : bool, optional
        Show the first build's progress on stderr (default: when stderr is a terminal; one line
        otherwise).

    Raises
    ------
    FmusUnavailable
        $WAVECAT_FMU_DIR or the checkout lacks them, or they cannot be built here (the message
        names what is missing and the fix).
    """
    env = os.environ.get("WAVECAT_FMU_DIR")
    if env:
        folder = Path(env)
        missing = [n for n in _names(packed) if not (folder / f"{n}.fmu").is_file()]
        if missing:
            files = ", ".join(f"{n}.fmu" for n in missing)
            raise FmusUnavailable(f"WAVECAT_FMU_DIR = {env!r} has no {files}: point it at a folder of wavecat FMUs, "
                                  "or unset it to use the package's own")  # fmt: skip
        return folder
    root = checkout()
    if root is not None:
        folder = root / "build" / "fmus"
        missing = [n for n in _names(packed) if not (folder / f"{n}.fmu").is_file()]
        if missing:
            raise FmusUnavailable(f"the checkout {root} has not built {', '.join(missing)}: run `make fmus` there "
                                  "(or set WAVECAT_FMU_DIR to a folder of wavecat FMUs)")  # fmt: skip
        return folder
    folder = cache_dir() / "fmus" / _key()
    if all((folder / f"{n}.fmu").is_file() for n in _names(packed)):
        return folder
    _build_into(folder, packed, progress)
    return folder


def fmu_path(name: str, progress: bool | None = None) -> Path:
    """The FMU `name` of the registry (plain or packed): `fmu_dir` / ``<name>.fmu``."""
    if name not in FMUS and name not in PACKED:
        raise KeyError(f"no FMU named {name!r}: the FMUs are {', '.join(_names(True))}")
    return fmu_dir(packed=name in PACKED, progress=progress) / f"{name}.fmu"


def shipped_source(ssd: Path, source: str, fmus: Path | str | None = None) -> Path | None:
    """The FMU a shipped system's component names (``../../build/fmus/<Name>.fmu``): ``<Name>.fmu`` of
    `fmus` where that file exists (``wavecat regress --fmus``: a user's own pontoon FMU in the shipped
    loop), else `fmu_path`; None for any other file or source (the reader resolves it relative to the
    file). A `wavecat.orchestrator.cosim.Resolver` once `fmus` is bound."""
    name = shipped_name(ssd, source)
    if name is None:
        return None
    if fmus is not None:
        found = Path(fmus) / f"{name}.fmu"
        if found.is_file():
            return found.resolve()
    return fmu_path(name)


def read_installed(path: Path | str, *, fmus: Path | str | None = None) -> System:
    """`read_system` with this installation's FMUs in the shipped systems (`shipped_source`; `fmus`
    first); any other system's sources are relative to its file."""
    return read_system(path, resolve=functools.partial(shipped_source, fmus=fmus))


@contextlib.contextmanager
def _locked(folder: Path):
    folder.parent.mkdir(parents=True, exist_ok=True)
    with open(folder.parent / f".{folder.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _say(progress: bool | None) -> Callable[[str], None]:
    tty = sys.stderr.isatty() if progress is None else progress

    def say(text: str) -> None:
        if tty or text.startswith("wavecat:"):
            print(text, file=sys.stderr, flush=True)

    return say


def _build_into(folder: Path, packed: bool, progress: bool | None) -> None:
    """Build the missing FMUs into `folder` (atomically per FMU), under the folder's lock."""
    from . import fmu_build

    say = _say(progress)
    try:
        with _locked(folder):
            missing = [n for n in _names(packed) if not (folder / f"{n}.fmu").is_file()]
            if not missing:
                return  # another process built them while this one waited
            say(f"wavecat: first use of this installation: building {len(missing)} FMUs into {folder} (once, a few "
                "seconds)")  # fmt: skip
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(prefix=".build-", dir=folder) as tmp:
                native = fmu_build.build_native(Path(tmp) / "native")
                for i, name in enumerate(missing, 1):
                    say(f"  [{i}/{len(missing)}] {name}")
                    if name in PACKED:
                        from .pack import pack_system

                        system = read_installed(SYSTEMS_DIR / f"{PACKED[name].system}.ssd")
                        out = pack_system(system, Path(tmp) / f"{name}.fmu", native=native)
                    else:
                        out = fmu_build.build_fmu(name, Path(tmp), native)
                    os.replace(out, folder / f"{name}.fmu")
    except BuildUnavailable as exc:
        raise FmusUnavailable(f"the FMUs are not built and cannot be built here: {exc}") from None
    except OSError as exc:
        raise FmusUnavailable(f"cannot build the FMUs into {folder}: {exc.strerror or exc} (set WAVECAT_CACHE to a "
                              "writable folder, or WAVECAT_FMU_DIR to a folder of wavecat FMUs)") from None  # fmt: skip
