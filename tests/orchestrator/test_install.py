"""Packaging: one distribution `wavecat`; orchestrator/ installed as wavecat.orchestrator."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import wavecat
import wavecat.orchestrator


def test_editable_install_maps_both_folders(repo: Path):
    assert Path(wavecat.__file__).resolve() == repo / "pysrc" / "wavecat" / "__init__.py"
    assert Path(wavecat.orchestrator.__file__).resolve() == repo / "orchestrator" / "__init__.py"


def test_normal_install_holds_one_namespace(repo: Path, tmp_path: Path):
    # built from a copy: setuptools writes build/ and *.egg-info beside the sources it builds
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(repo / name, source / name)
    for folder in ("pysrc", "orchestrator"):
        shutil.copytree(repo / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyc"))
    build_before = sorted(p.name for p in (repo / "build").iterdir()) if (repo / "build").is_dir() else []
    wheels = tmp_path / "wheels"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(wheels),
            str(source),
        ],
        check=True,
        cwd=tmp_path,
    )
    (wheel,) = wheels.glob("wavecat-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for required in (
        "wavecat/__init__.py",
        "wavecat/plant.py",
        "wavecat/orchestrator/__init__.py",
        "wavecat/orchestrator/cli.py",
    ):
        assert required in names, required
    assert not any(n.startswith(("orchestrator/", "pysrc/", "tests/")) for n in names)
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(wheel)],
        check=True,
    )
    code = (
        "import wavecat, wavecat.orchestrator.cli as c, sys; "
        "print(wavecat.__file__); print(c.__file__); sys.exit(c.main(['analyze', '--json']))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"},
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith(str(target)) and lines[1].startswith(str(target))
    assert '"reduction_pct"' in lines[2]
    after = sorted(p.name for p in (repo / "build").iterdir()) if (repo / "build").is_dir() else []
    assert after == build_before  # no build/lib, build/bdist.* left in the checkout
