"""Every results folder says how its results were made: ``manifest.json``.

A command that writes into an ``--out`` folder records one entry there: the command line, its
settings (every option but the output ones), the versions of wavecat, Python, fmpy, numpy and scipy,
the source it ran from (a checkout's git commit, and whether its tree had changes), the SHA-256 of the
FMUs of this installation (`provenance`), the platform and the time. ``wavecat optimize`` records
its run too (its folder also holds the GA's own config and checkpoint). An entry is identified by
the command and the options that name its files (`NAMING`: ``compare --preset P`` writes
``compare_P.*``); a second run of the same identity
with other settings would overwrite the first one's files under the same names, so it is refused
unless ``--force`` (as an interrupted GA's checkpoint is). Runs of other identities live side by
side (``make run`` writes both presets' comparisons into one folder).
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["FILE", "NAMING", "OutputConflict", "claim", "provenance", "record"]

FILE = "manifest.json"
NAMING: dict[str, tuple[str, ...]] = {
    "kp-sweep": (),
    "simulate": ("system",),
    "compare": ("preset",),
    "seastate": ("state", "speed_kn", "heading"),
    "actuators": ("preset",),
    "pontoon curves": (),
    "pontoon compare": ("measured",),
    "pontoon lag-study": ("preset", "mode"),
}
"""command -> the options that name its output files (the commands with an --out folder of results)."""
_NOT_SETTINGS = {"spec", "command", "pontoon_command", "out", "force", "json", "verbose", "quiet", "progress"}


class OutputConflict(Exception):
    """The folder holds results of the same command and names made with other settings."""


def _plain(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _identity(command: str, settings: dict[str, Any]) -> dict[str, Any]:
    return {k: settings.get(k) for k in NAMING[command]}


def settings_of(args) -> dict[str, Any]:
    """The options of a parsed command line that decide its results."""
    return {k: _plain(v) for k, v in sorted(vars(args).items()) if k not in _NOT_SETTINGS}


def _load(folder: Path) -> list[dict[str, Any]]:
    try:
        data = json.loads((folder / FILE).read_text())
    except (OSError, ValueError):
        return []
    runs = data.get("runs") if isinstance(data, dict) else None
    return [r for r in runs if isinstance(r, dict)] if isinstance(runs, list) else []


def claim(folder: Path, command: str, settings: dict[str, Any], force: bool = False) -> None:
    """Raise OutputConflict if `folder` holds this command's results under the same names with other settings."""
    if command not in NAMING or force:
        return
    ident = _identity(command, settings)
    for run in _load(folder):
        if run.get("command") == command and run.get("identity") == ident and run.get("settings") != settings:
            mine, theirs = settings, run.get("settings") or {}
            diff = [k for k in sorted(set(mine) | set(theirs)) if mine.get(k) != theirs.get(k)]
            shown = "; ".join(f"{k}: {theirs.get(k)!r} there, {mine.get(k)!r} now" for k in diff[:3])
            raise OutputConflict(f"{folder} holds the results of `{' '.join(run.get('argv') or [command])}` with "
                                 f"other settings ({shown}); this run would overwrite them under the same names: "
                                 "give another --out, or --force")  # fmt: skip


def provenance() -> dict[str, Any]:
    """Where the results come from: ``commit`` (a source checkout's ``git rev-parse HEAD``, None for an
    installed package), ``changed`` (its tracked files differ from that commit), and ``fmus``: the SHA-256
    of each FMU of the installation's folder (`wavecat.orchestrator.fmubuild.fmu_dir`; {} when not built)."""
    import hashlib
    import subprocess

    from .fmubuild import fmu_dir
    from .fmubuild.errors import FmusUnavailable
    from .fmubuild.sources import checkout

    commit = changed = None
    root = checkout()
    if root is not None:
        try:
            git = ["git", "-C", str(root)]
            head = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True, timeout=30)
            if head.returncode == 0:
                commit = head.stdout.strip()
                diff = subprocess.run([*git, "diff", "--quiet", "HEAD"], capture_output=True, timeout=60)
                changed = diff.returncode != 0
        except (OSError, subprocess.SubprocessError):
            pass
    try:
        folder = fmu_dir(progress=False)
    except FmusUnavailable:
        return {"commit": commit, "changed": changed, "fmus": {}}
    fmus = {}
    for fmu in sorted(folder.glob("*.fmu")):
        h = hashlib.sha256()
        with fmu.open("rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        fmus[fmu.name] = h.hexdigest()
    return {"commit": commit, "changed": changed, "fmus": fmus}


def blas_kernels() -> list[dict[str, Any]]:
    """numpy's BLAS libraries: their API, version, the kernels' architecture and threads (threadpoolctl). The
    kernels decide the last bits of a product, and a GA's path through a flat minimum follows them: on one
    numpy and scipy, OpenBLAS's Haswell kernels give the analytic GA fitness 0.993303, its generic (Prescott)
    ones 0.993331 (README)."""
    from threadpoolctl import threadpool_info

    keys = ("internal_api", "version", "architecture", "num_threads")
    return [{k: lib.get(k) for k in keys} for lib in threadpool_info() if lib.get("user_api") == "blas"]


def record(folder: Path, command: str, settings: dict[str, Any], argv: Sequence[str], seconds: float) -> Path:
    """Add this run's entry to ``folder/manifest.json`` (replacing an entry of the same identity)."""
    import control
    import fmpy
    import numpy
    import scipy

    import wavecat

    ident = _identity(command, settings) if command in NAMING else {}
    runs = [r for r in _load(folder) if not (r.get("command") == command and r.get("identity") == ident)]
    runs.append({
        "command": command,
        "identity": ident,
        "settings": settings,
        "argv": ["wavecat", *argv],
        "versions": {"wavecat": wavecat.__version__, "python": sys.version.split()[0], "fmpy": fmpy.__version__,
                     "numpy": numpy.__version__, "scipy": scipy.__version__, "control": control.__version__},
        "blas": blas_kernels(),
        **provenance(),
        "platform": platform.platform(),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "seconds": round(seconds, 3),
    })  # fmt: skip
    path = folder / FILE
    tmp = path.with_name(f".{FILE}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"manifest": "how the results in this folder were made (wavecat)", "runs": runs},
                              indent=1) + "\n")  # fmt: skip
    tmp.replace(path)
    return path
