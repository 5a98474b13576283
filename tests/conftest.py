"""Shared fixtures. Tests assert values derived independently of the code under test."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import wavecat  # noqa: F401  - the installed package first, before any FMU is loaded (docs/fmus.md)
from wavecat.orchestrator.cosim.registry import FMUS

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


FMU_NAMES = tuple(FMUS)  # wavecat.orchestrator.cosim.registry: one row per FMU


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
        subprocess.run([sys.executable, "-m", "wavecat.orchestrator.cosim.fmu_build", "--out", str(path)], check=True)
    missing = [n for n in FMU_NAMES if not (path / f"{n}.fmu").is_file()]
    assert not missing, f"FMUs missing in {path}: {missing}"
    return path


@pytest.fixture(scope="session")
def packed_dir(fmu_dir, systems_dir, tmp_path_factory) -> Path:
    """The packed FMUs (wavecat pack): beside the others in $WAVECAT_FMU_DIR (make fmus builds them), or packed here."""
    from wavecat.orchestrator.cosim.pack import PACKED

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
    from wavecat.orchestrator.cosim.shipped_systems import write_systems

    out = tmp_path_factory.mktemp("systems")
    write_systems(out, fmu_prefix=str(fmu_dir))
    return out


@pytest.fixture(scope="session")
def counter_fmu(tmp_path_factory) -> Path:
    """Test-only FMU (tests/data/wavecat_test_counter.py): an Integer output, and y = NaN from t = 0.5 s."""
    from wavecat.orchestrator.cosim.fmu_build import build_plain

    return build_plain(Path(__file__).parent / "data" / "wavecat_test_counter.py", tmp_path_factory.mktemp("counter"))
