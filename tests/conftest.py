"""Shared fixtures. Tests assert values derived independently of the code under test."""

import concurrent.futures
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

import wavecat  # noqa: F401  - the installed package first, before any FMU is loaded (docs/fmus.md)
from wavecat.orchestrator.fmubuild.registry import FMUS

REPO = Path(__file__).resolve().parents[1]
if os.environ.get("WAVECAT_FMU_DIR"):  # absolute, for the subprocesses that run in other folders
    os.environ["WAVECAT_FMU_DIR"] = str(Path(os.environ["WAVECAT_FMU_DIR"]).resolve())
# a command's plain progress lines (stderr not a terminal) would reach the stderr tests read: only the tests of
# them ask for lines (tests/cli/test_progress.py sets its own period)
os.environ["WAVECAT_PROGRESS_EVERY"] = "1e9"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


class CliRun(NamedTuple):
    """One command line run: its exit code and what it printed."""

    code: int
    out: str
    err: str


@pytest.fixture
def cli(capsys):
    """The one runner of the ``wavecat`` command line in the tests: ``cli("analyze", "--json")``.

    In this process by default (`main`, as the ``wavecat`` script calls it; argparse's own exits give
    their code); with ``process=True`` in a child process (``python -m wavecat.orchestrator``), for
    what needs one: a working folder (`cwd`), an environment (`env`), a clean interpreter.
    """

    def run(*argv, process: bool = False, cwd=None, env=None, timeout: float = 600) -> CliRun:
        argv = [str(a) for a in argv]
        if process or cwd is not None or env is not None:
            r = subprocess.run([sys.executable, "-m", "wavecat.orchestrator", *argv], capture_output=True, text=True,
                               cwd=cwd, env=env, timeout=timeout)  # fmt: skip
            return CliRun(r.returncode, r.stdout, r.stderr)
        from wavecat.orchestrator.cli import main

        capsys.readouterr()
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's errors and --version
            code = exc.code
        out, err = capsys.readouterr()
        return CliRun(code, out, err)

    return run


FMU_NAMES = tuple(FMUS)  # wavecat.orchestrator.fmubuild.registry: one row per FMU


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """The FMUs of the registry: $WAVECAT_FMU_DIR (make test builds them there) or a fresh build.

    The build runs in a subprocess: building imports the slave scripts, and a module imported at
    build time would serve the FMUs of this process instead of their bundled copies.
    """
    given = os.environ.get("WAVECAT_FMU_DIR")
    if given:
        path = Path(given).resolve()
    else:
        path = tmp_path_factory.mktemp("fmus")
        subprocess.run(
            [sys.executable, "-m", "wavecat.orchestrator.fmubuild.fmu_build", "--out", str(path)], check=True
        )
    missing = [n for n in FMU_NAMES if not (path / f"{n}.fmu").is_file()]
    assert not missing, f"FMUs missing in {path}: {missing}"
    return path


@pytest.fixture(scope="session")
def packed_dir(fmu_dir, systems_dir, tmp_path_factory) -> Path:
    """The packed FMUs (wavecat pack): beside the others in $WAVECAT_FMU_DIR (make fmus builds them), or packed here."""
    from wavecat.orchestrator.fmubuild.pack import PACKED

    if os.environ.get("WAVECAT_FMU_DIR") and all((fmu_dir / f"{n}.fmu").is_file() for n in PACKED):
        return fmu_dir
    out = tmp_path_factory.mktemp("packed")
    for name, system in PACKED.items():  # in a subprocess: packing imports the slave scripts
        subprocess.run([sys.executable, "-m", "wavecat.orchestrator", "pack", str(systems_dir / f"{system}.ssd"),
                        "-o", str(out / f"{name}.fmu")], check=True)  # fmt: skip
    return out


@pytest.fixture(scope="session")
def fmus(fmu_dir):
    """Extracted FMUs by name (tests/fmu_util.Fmu)."""
    from fmu_util import Fmu

    loaded = {n: Fmu.load(fmu_dir / f"{n}.fmu") for n in FMU_NAMES}
    yield loaded
    for f in loaded.values():
        f.cleanup()


@pytest.fixture(scope="session")
def systems_dir(fmu_dir, tmp_path_factory) -> Path:
    """The shipped systems, written against the FMUs of `fmu_dir` (absolute sources)."""
    from wavecat.orchestrator.studies.shipped_systems import write_systems

    out = tmp_path_factory.mktemp("systems")
    write_systems(out, fmu_prefix=str(fmu_dir))
    return out


@pytest.fixture(scope="session")
def counter_fmu(tmp_path_factory) -> Path:
    """Test-only FMU (tests/data/wavecat_test_counter.py): an Integer output, and y = NaN from t = 0.5 s."""
    from wavecat.orchestrator.fmubuild.fmu_build import build_plain

    return build_plain(Path(__file__).parent / "data" / "wavecat_test_counter.py", tmp_path_factory.mktemp("counter"))


# -- Python hosts of other versions (out-of-process execution) ----------------------------------------
def _other_python(version: str) -> str | None:
    """pyenv's Python `version` (its versions folder: pyenv's shims run only a selected version), or
    python<version> on PATH."""
    root = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"
    for candidate in sorted(root.glob(f"{version}.*/bin/python{version}"), reverse=True):
        return str(candidate)
    found = shutil.which(f"python{version}")
    return found if found and "/shims/" not in found else None


def _bare_311() -> str:
    """This venv's own base interpreter (3.11): a venv of it holds only what is installed there."""
    base = Path(sys.base_prefix) / "bin" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    return str(base)


def _make_venv(python: str, folder: Path) -> Path:
    subprocess.run([python, "-m", "venv", str(folder)], check=True, capture_output=True, timeout=300)
    import fmpy

    pip = [str(folder / "bin" / "python"), "-m", "pip", "install", "--quiet", f"fmpy=={fmpy.__version__}"]
    subprocess.run(pip, check=True, capture_output=True, timeout=600)
    return folder / "bin" / "fmpy"


@pytest.fixture(scope="session")
def other_host(tmp_path_factory):
    """`other_host(version)`: the `fmpy` of a venv with only fmpy in it, for "3.12", "3.13" or "3.11
    bare" (this Python's base interpreter: no numpy, scipy or control), made once per session."""
    made: dict[str, Path] = {}
    root = tmp_path_factory.mktemp("hosts")

    def get(version: str) -> Path:
        if version not in made:
            python = _bare_311() if version == "3.11 bare" else _other_python(version)
            if not python:
                if os.environ.get("WAVECAT_ALLOW_NO_OTHER_PYTHON") == "1":
                    pytest.skip(f"no Python {version} here (WAVECAT_ALLOW_NO_OTHER_PYTHON=1)")
                pytest.fail(f"no Python {version} on this machine (pyenv install {version}, or set "
                            "WAVECAT_ALLOW_NO_OTHER_PYTHON=1 to test without it)")  # fmt: skip
            made[version] = _make_venv(python, root / version.replace(" ", "-"))
        return made[version]

    return get


@pytest.fixture(scope="session")
def other_hosts(other_host) -> dict[str, Path]:
    """The three of `other_host`, made side by side."""
    versions = ("3.12", "3.13", "3.11 bare")
    with concurrent.futures.ThreadPoolExecutor(3) as pool:
        return dict(zip(versions, pool.map(other_host, versions), strict=True))
