"""A C host with no variable set finds a suitable Python in the usual places (fmus/native/loader/wavecat_search.c):
the FMU records what it needs (the Python version and library, the modules its slave imports), not only
the build's paths, which are a hint that holds on the build's machine."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import pytest

from wavecat.orchestrator.fmubuild.native import NATIVE_SOURCES, SANITIZE, build_host

HERE = Path(__file__).resolve().parent
LIB = "libpython3.11.so.1.0"


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("search") / "search_driver"
    subprocess.run(["gcc", "-g", "-Wall", "-Wextra", "-Werror", "-Wno-format-truncation", *SANITIZE,
                    f"-I{NATIVE_SOURCES}", "-o", str(exe), str(HERE / "search_driver.c"),
                    str(NATIVE_SOURCES / "loader" / "wavecat_search.c")], check=True)  # fmt: skip
    return exe


def _python(prefix: Path, lib_dir: str = "lib", modules=(), site: str = "lib/python3.11/site-packages") -> Path:
    """A fake Python 3.11 installation: its stdlib marker, its shared library, modules in a site folder."""
    (prefix / "lib" / "python3.11").mkdir(parents=True, exist_ok=True)
    (prefix / "lib" / "python3.11" / "os.py").write_text("")
    (prefix / lib_dir).mkdir(parents=True, exist_ok=True)
    (prefix / lib_dir / LIB).write_text("")
    for m in modules:
        (prefix / site / m).mkdir(parents=True, exist_ok=True)
        (prefix / site / m / "__init__.py").write_text("")
    return prefix


def _find(driver, env, modules="numpy,scipy,control"):
    out = subprocess.run([str(driver), "3.11", LIB, modules], capture_output=True, text=True, env=env, check=True)
    first, tried = out.stdout.splitlines()
    return (first.removeprefix("found ").split("|") if first.startswith("found ") else None), tried


def test_a_virtual_environment_names_its_base_and_its_own_site_folder(driver, tmp_path):
    base = _python(tmp_path / "base", modules=("numpy",))  # the base lacks scipy and control
    venv = tmp_path / "venv"
    (venv / "lib/python3.11/site-packages").mkdir(parents=True)
    for m in ("numpy", "scipy", "control"):
        (venv / "lib/python3.11/site-packages" / m).mkdir()
        (venv / "lib/python3.11/site-packages" / m / "__init__.py").write_text("")
    (venv / "pyvenv.cfg").write_text(f"home = {base}/bin\ninclude-system-site-packages = false\nversion = 3.11.7\n")
    found, _ = _find(driver, {"VIRTUAL_ENV": str(venv), "HOME": str(tmp_path / "nohome")})
    assert found == ["$VIRTUAL_ENV, based on", str(base), str(base / "lib" / LIB),
                     str(venv / "lib/python3.11/site-packages")]  # fmt: skip


def test_pyenv_newest_patch_release_with_the_modules_and_the_notes_of_the_others(driver, tmp_path):
    versions = tmp_path / "pyenv" / "versions"
    _python(versions / "3.11.2", modules=("numpy", "scipy", "control"))
    _python(versions / "3.11.10", modules=("numpy", "scipy"))  # newer, but without control
    _python(versions / "3.12.1", modules=("numpy", "scipy", "control"))  # another version
    found, tried = _find(driver, {"PYENV_ROOT": str(tmp_path / "pyenv"), "HOME": str(tmp_path / "nohome")})
    assert found[1] == str(versions / "3.11.2") and found[3] == str(versions / "3.11.2/lib/python3.11/site-packages")
    assert f"pyenv {versions / '3.11.10'} (Python 3.11 without control)" in tried
    assert "3.12.1" not in tried


def test_a_conda_prefix_a_debian_layout_and_a_python_without_its_shared_library(driver, tmp_path):
    conda = _python(tmp_path / "conda", lib_dir="lib/x86_64-linux-gnu", modules=("numpy", "scipy", "control", "fmpy"))
    found, _ = _find(driver, {"CONDA_PREFIX": str(conda), "HOME": str(tmp_path)}, "numpy,scipy,control,fmpy")
    assert found[0] == "$CONDA_PREFIX" and found[2] == str(conda / "lib/x86_64-linux-gnu" / LIB)
    static = tmp_path / "static"
    (static / "lib/python3.11").mkdir(parents=True)
    (static / "lib/python3.11/os.py").write_text("")
    found, tried = _find(driver, {"CONDA_PREFIX": str(static), "HOME": str(tmp_path)})
    assert f"$CONDA_PREFIX {static} (no {LIB}: a Python without its shared library)" in tried
    assert found is None or found[0] == "the system's"  # only a system Python with the modules could serve


def _fmu_without_the_build_python(fmu: Path, folder: Path) -> Path:
    """The FMU extracted with its build hint pointing nowhere (the FMU on another machine)."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    runtime = folder / "resources" / "wavecat_runtime.txt"
    facts = dict(line.split("=", 1) for line in runtime.read_text().splitlines())
    facts.update(python_home="/nonexistent/python", python_path="/nonexistent/site-packages")
    runtime.write_text("".join(f"{k}={v}\n" for k, v in facts.items()))
    return folder


def test_a_c_host_finds_an_activated_venv_and_says_where_it_looked_otherwise(fmu_dir, repo, tmp_path):
    import re

    host = build_host(tmp_path / "fmi2_host")
    folder = _fmu_without_the_build_python(fmu_dir / "VesselPlant.fmu", tmp_path / "VesselPlant")
    guid = re.search(r'guid="([^"]+)"', (folder / "modelDescription.xml").read_text()).group(1)
    script = f"instantiate v 1 {guid} {(folder / 'resources').as_uri()} 0\nsetup 0 0 0 0 0\nenter\nexit\n" \
             "dostep 0 0.001\nfree\n"  # fmt: skip
    binary = folder / "binaries" / "linux64" / "VesselPlant.so"

    def run(*env: str) -> str:
        proc = subprocess.run(["env", "-i", *env, str(host), str(binary)], input=script, capture_output=True,
                              text=True, timeout=120, env=None)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        return proc.stdout

    served = run(f"VIRTUAL_ENV={repo / '.venv'}", "WAVECAT_PROCESS=in")
    assert "instantiate ptr" in served and "dostep 0" in served, served
    refused = run(f"HOME={tmp_path}", "WAVECAT_PROCESS=in")
    assert "instantiate null" in refused and "the usual places:" in refused, refused
    assert "the Python the FMU was built with (/nonexistent/python/lib/" in refused
