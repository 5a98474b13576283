"""FMUs with a Python runtime inside: ``make fmus-portable`` (needs a source checkout's build).

`build_runtime` assembles, once, what a Linux x86-64 machine without Python needs to run the
FMUs, in the layout of a Python prefix (the FMU's loader finds it as ``resources/python``, see
docs/fmus.md):

``lib/libpython3.11.so.1.0``
    the build Python's shared library;
``lib/python3.11/``
    its standard library without what an FMU never imports (`EXCLUDED_STDLIB`,
    `EXCLUDED_EXTENSIONS`) and without bytecode;
``lib/python3.11/site-packages/``
    numpy, scipy, control and everything they require (their installed files, as pip put them,
    without tests, C headers and typing stubs); the packed FMU's master also needs fmpy, of which
    only the parts its FMU loading imports: fmpy itself, attrs and lxml (fmpy's other requirements,
    cmake, nbformat, jinja2, lark, msgpack, serve its GUI, compiler and templates);
``lib/wavecat-deps/``
    the shared libraries that the bundled extension modules link beyond glibc (libffi, ...),
    which the loader loads before libpython.

Shared libraries are stripped of debug information (``strip --strip-unneeded``).

`make_portable` copies an FMU with that runtime added and a description that says what it needs:
Linux x86-64 with glibc no older than the build machine's. The FMU's own `wavecat` (and, in a
packed FMU, its orchestrator) is already in its resources.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import sysconfig
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from importlib.metadata import distribution
from pathlib import Path

__all__ = ["RUNTIME_FOLDER", "build_runtime", "distributions", "glibc_version", "make_portable", "main"]

RUNTIME_FOLDER = "resources/python"
EXCLUDED_STDLIB = {"site-packages", "test", "tests", "idlelib", "tkinter", "turtledemo", "ensurepip", "lib2to3",
                   "__pycache__", "pydoc_data", "venv"}  # fmt: skip
"""Folders of the standard library left out (anywhere in its tree), and ``config-*`` (the static library)."""
EXCLUDED_EXTENSIONS = ("_tkinter", "_test", "_ctypes_test", "xxlimited", "_xxtestfuzz", "xxsubtype", "readline",
                       "_curses", "_dbm", "_gdbm", "_sqlite3", "_ssl", "_hashlib", "nis", "_crypt", "spwd",
                       "ossaudiodev")  # fmt: skip
"""Extension modules of lib-dynload left out (by name prefix): GUI, terminal, databases, test
modules, and the OpenSSL/Kerberos/NIS bindings (hashlib falls back to its built-in hashes)."""
UNUSED_SUBPACKAGES = {
    "scipy": {"cluster", "datasets", "differentiate", "fftpack", "io", "misc", "odr"},
    "matplotlib": {"mpl-data/fonts", "mpl-data/images", "backends/web_backend"},
}
"""Parts of the bundled distributions that no FMU uses: scipy sub-packages that neither wavecat,
control nor fmpy import; matplotlib's fonts, toolbar images and web backend (control imports
matplotlib.pyplot, but nothing is ever drawn in an FMU)."""
ONLY = {"fmpy": lambda parts: len(parts) == 2 and parts[1].endswith(".py") or parts[1] in ("schema", "logging")}
"""Distributions of which only part is bundled: fmpy's modules, FMI schemas and logger proxy
(FMU2Slave and read_model_description), not its GUI, remoting servers, solvers, container FMUs and
C sources."""
REQUIREMENTS = ("numpy", "scipy", "control")
PACKED_EXTRAS = ("fmpy", "attrs", "lxml")
_SKIP_SUFFIXES = (".pyi", ".pxd", ".pyx", ".c", ".h", ".hpp", ".cpp", ".a", ".pyc")
_SKIP_PARTS = {"tests", "test", "__pycache__", "sample_data", "include"}
_GLIBC = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1", "libutil.so.1", "libresolv.so.2",
          "ld-linux-x86-64.so.2", "linux-vdso.so.1", "libgcc_s.so.1"}  # fmt: skip
"""Libraries every glibc system has (libgcc_s with it): never bundled."""


def glibc_version() -> str:
    """The build machine's glibc, e.g. '2.36'."""
    return os.confstr("CS_GNU_LIBC_VERSION").split()[-1]


def _key(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def distributions(names: tuple[str, ...] = REQUIREMENTS, closed: bool = True) -> dict[str, object]:
    """The installed distributions `names` and (with `closed`) everything they require, transitively."""
    from packaging.markers import Marker

    seen: dict[str, object] = {}
    todo = list(names)
    while todo:
        name = todo.pop()
        if _key(name) in seen:
            continue
        dist = distribution(name)
        seen[_key(name)] = dist
        if not closed:
            continue
        for req in dist.requires or []:
            spec, _, marker = req.partition(";")
            if marker and not Marker(marker).evaluate({"extra": ""}):
                continue
            todo.append(re.split(r"[ <>=!~\[(]", spec.strip(), maxsplit=1)[0])
    return seen


def _site_files(dists: dict[str, object]) -> list[tuple[Path, str]]:
    """(installed file, path relative to site-packages) of the distributions, trimmed."""
    out = []
    for dist in dists.values():
        for f in dist.files or []:
            rel = Path(str(f))
            if rel.parts[0] == ".." or rel.suffix in _SKIP_SUFFIXES or _SKIP_PARTS & set(rel.parts[:-1]):
                continue
            top = rel.parts[0]
            inner = rel.parts[1:-1]
            if any("/".join(inner[:n]) in UNUSED_SUBPACKAGES.get(top, ()) for n in (1, 2)):
                continue
            if top in ONLY and len(rel.parts) > 1 and not ONLY[top](rel.parts):
                continue
            src = Path(dist.locate_file(f))
            if src.is_file():
                out.append((src, rel.as_posix()))
    return out


def _ldd(path: Path) -> dict[str, str]:
    proc = subprocess.run(["ldd", str(path)], capture_output=True, text=True)
    deps = {}
    for line in proc.stdout.splitlines():
        m = re.match(r"\s*(\S+) => (\S+)", line)
        if m and m.group(2) != "not":
            deps[m.group(1)] = m.group(2)
    return deps


def _loadable(path: Path) -> bool:
    """The check ld.so makes of an ELF64 file's PT_LOAD segments: (p_vaddr - p_offset) page-aligned."""
    data = path.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2:
        return False
    (phoff,) = struct.unpack_from("<Q", data, 32)
    phentsize, phnum = struct.unpack_from("<HH", data, 54)
    for i in range(phnum):
        p_type, _flags, p_offset, p_vaddr = struct.unpack_from("<IIQQ", data, phoff + i * phentsize)
        if p_type == 1 and (p_vaddr - p_offset) % 4096:
            return False
    return True


def _strip(strip: str, so: Path) -> None:
    """Strip symbols a shared library does not need (libpython 23 MB -> 6 MB), keeping the original
    where strip would break it: libraries rewritten by patchelf (auditwheel) come out with segments
    that ld.so rejects ("ELF load command address/offset not page-aligned")."""
    trial = so.with_name(so.name + ".strip")
    proc = subprocess.run([strip, "--strip-unneeded", "-o", str(trial), str(so)], capture_output=True)
    if proc.returncode == 0 and _loadable(trial) and trial.stat().st_size < so.stat().st_size:
        shutil.copymode(so, trial)
        trial.replace(so)
    else:
        trial.unlink(missing_ok=True)


def build_runtime(folder: Path, packed: bool = False) -> dict[str, float]:
    """Assemble the runtime (see the module docstring) in `folder`; return its size in MB by part."""
    base = Path(sys.base_prefix)
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    libname = sysconfig.get_config_var("INSTSONAME")
    lib = folder / "lib"
    stdlib_src, stdlib = Path(sysconfig.get_paths()["stdlib"]), lib / version
    lib.mkdir(parents=True)
    shutil.copy2(base / "lib" / libname, lib / libname)

    def ignore(directory: str, names: list[str]) -> set[str]:
        skip = {n for n in names if n in EXCLUDED_STDLIB or n.startswith("config-") or n.endswith(".pyc")}
        if Path(directory).name == "lib-dynload":
            skip |= {n for n in names if n.startswith(EXCLUDED_EXTENSIONS)}
        return skip

    shutil.copytree(stdlib_src, stdlib, ignore=ignore)
    site = stdlib / "site-packages"
    dists = distributions()
    if packed:
        dists.update(distributions(PACKED_EXTRAS, closed=False))
    for src, rel in _site_files(dists):
        dst = site / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
    deps = lib / "wavecat-deps"
    deps.mkdir()
    inside = {p.name for p in folder.rglob("*.so*")}
    for so in list(folder.rglob("*.so*")):
        for soname, resolved in _ldd(so).items():
            if soname in _GLIBC or soname in inside or soname == libname or (deps / soname).exists():
                continue
            shutil.copy2(resolved, deps / soname)
    strip = shutil.which("strip")
    if strip:
        for so in folder.rglob("*.so*"):
            if so.is_file():
                _strip(strip, so)
    sizes = {
        "libpython": (lib / libname).stat().st_size,
        "stdlib": sum(f.stat().st_size for f in stdlib.rglob("*") if f.is_file() and site not in f.parents),
        "site_packages": sum(f.stat().st_size for f in site.rglob("*") if f.is_file()),
        "deps": sum(f.stat().st_size for f in deps.iterdir()),
    }
    return {k: v / 1e6 for k, v in sizes.items()} | {"packages": sorted(dists)}


def make_portable(fmu: Path, runtime: Path, target: Path) -> Path:
    """Copy `fmu` to `target` with `runtime` (from `build_runtime`) as resources/python; the
    modelDescription's description says what the FMU needs."""
    note = (f" [portable: a Python {sys.version_info.major}.{sys.version_info.minor} runtime with numpy, scipy and "
            f"control inside (resources/python); runs on Linux x86-64 with glibc {glibc_version()} or newer, no "
            "Python needed]")  # fmt: skip
    partial = target.with_name(f".{target.name}.tmp")
    target.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED, compresslevel=6) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                root = ET.fromstring(data)
                root.set("description", (root.get("description") or "") + note)
                ET.indent(root, space="  ")
                data = (ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n").encode("utf-8")
            dst.writestr(item, data)
        for f in sorted(runtime.rglob("*")):
            if f.is_file():
                dst.write(f, f"{RUNTIME_FOLDER}/{f.relative_to(runtime).as_posix()}")
    partial.replace(target)
    return target


def _mb(path: Path) -> float:
    return path.stat().st_size / 1e6


def measure(fmu: Path, host: Path, work: Path) -> dict[str, float]:
    """Sizes (zipped, unpacked) and the time of fmi2Instantiate in the C host under ``env -i``
    (no Python in the process: the loader starts the runtime inside the FMU)."""
    folder = work / fmu.stem
    with zipfile.ZipFile(fmu) as z:
        unpacked = sum(i.file_size for i in z.infolist())
        z.extractall(folder)
    root = ET.parse(folder / "modelDescription.xml").getroot()
    name = root.find("CoSimulation").get("modelIdentifier")
    script = f"clock\ninstantiate m 1 {root.get('guid')} {(folder / 'resources').as_uri()} 0\nclock\nfree\n"
    proc = subprocess.run(["env", "-i", str(host), str(folder / "binaries" / "linux64" / f"{name}.so")],
                          input=script, capture_output=True, text=True, timeout=600)  # fmt: skip
    clocks = [float(line.split()[1]) for line in proc.stdout.splitlines() if line.startswith("clock ")]
    ok = proc.returncode == 0 and "instantiate ptr" in proc.stdout and len(clocks) == 2
    shutil.rmtree(folder, ignore_errors=True)
    return {"zipped_MB": _mb(fmu), "unpacked_MB": unpacked / 1e6,
            "instantiate_seconds": clocks[1] - clocks[0] if ok else math.nan}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """``python -m wavecat.orchestrator.fmubuild.portable --fmus build/fmus --out build/fmus-portable [NAME ...]``"""
    from .fmu_build import FMUS
    from .native import build_host
    from .pack import PACKED

    parser = argparse.ArgumentParser(prog="python -m wavecat.orchestrator.fmubuild.portable", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("names", nargs="*", help="FMUs to make portable (default: all, packed ones too)")
    parser.add_argument("--fmus", type=Path, required=True, help="folder of the built FMUs (make fmus)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument(
        "--report",
        action="store_true",
        help="measure sizes and instantiate times (the C host c/fmi2_host.c) into report.json/.md",
    )
    args = parser.parse_args(argv)
    names = args.names or [*FMUS, *PACKED]
    missing = [n for n in names if not (args.fmus / f"{n}.fmu").is_file()]
    if missing:
        print(f"portable: error: no {', '.join(missing)} in {args.fmus} (make fmus)", file=sys.stderr)
        return 2
    runtimes: dict[bool, Path] = {}  # the packed FMUs' runtime also holds fmpy (their master loads the members)
    with tempfile.TemporaryDirectory(prefix="wavecat_runtime_") as tmp:
        for name in names:
            packed = name in PACKED
            if packed not in runtimes:
                runtimes[packed] = Path(tmp) / ("packed" if packed else "plain") / "python"
                sizes = build_runtime(runtimes[packed], packed=packed)
                print(f"runtime{' (packed FMUs)' if packed else ''}: libpython {sizes['libpython']:.1f} MB, standard "
                      f"library {sizes['stdlib']:.1f} MB, site-packages {sizes['site_packages']:.1f} MB "
                      f"({', '.join(sizes['packages'])}), other libraries {sizes['deps']:.1f} MB")  # fmt: skip
            t0 = time.perf_counter()
            out = make_portable(args.fmus / f"{name}.fmu", runtimes[packed], args.out / f"{name}.fmu")
            print(f"built {out}: {_mb(out):.1f} MB zipped ({time.perf_counter() - t0:.1f} s)")
        if args.report:
            host = build_host(Path(tmp) / "fmi2_host")
            rows = {n: measure(args.out / f"{n}.fmu", host, Path(tmp)) for n in names}
            report = {"glibc": glibc_version(), "python": sys.version.split()[0], "limit_packed_MB": 80.0,
                      "fmus": rows}  # fmt: skip
            (args.out / "report.json").write_text(json.dumps(report, indent=1) + "\n")
            lines = [f"Portable FMUs (Python {report['python']} inside; Linux x86-64, glibc {report['glibc']} or "
                     "newer). Instantiate: fmi2Instantiate in a C host under env -i.", "",
                     "| FMU | zipped [MB] | unpacked [MB] | instantiate [s] |", "|---|---|---|---|"]  # fmt: skip
            lines += [f"| {n} | {r['zipped_MB']:.1f} | {r['unpacked_MB']:.1f} | {r['instantiate_seconds']:.2f} |"
                      for n, r in rows.items()]  # fmt: skip
            (args.out / "report.md").write_text("\n".join(lines) + "\n")
            print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
