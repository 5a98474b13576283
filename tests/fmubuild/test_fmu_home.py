"""Where the commands find the FMUs (orchestrator/fmubuild/fmu_home.py): $WAVECAT_FMU_DIR, the checkout's
build/fmus, or an installed package's cache (built there on first use: tests/fmubuild/test_install.py)."""

import shutil

import pytest

from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.orchestrator.fmubuild import fmu_home
from wavecat.orchestrator.fmubuild.registry import FMUS


def test_the_shipped_systems_take_their_fmus_from_wavecat_fmu_dir(fmu_dir, tmp_path, monkeypatch):
    mine = tmp_path / "my fmus"
    mine.mkdir()
    for name in FMUS:
        shutil.copy2(fmu_dir / f"{name}.fmu", mine / f"{name}.fmu")
    monkeypatch.setenv("WAVECAT_FMU_DIR", str(mine))
    system = fmu_home.read_installed(fmu_home.SYSTEMS_DIR / "semi_active.ssd")
    assert {c.source.parent for c in system.components.values()} == {mine}
    plain = read_system(fmu_home.SYSTEMS_DIR / "semi_active.ssd")  # no resolver: SSP's rule, relative to the file
    assert {c.source.parent for c in plain.components.values()} == {
        (fmu_home.SYSTEMS_DIR / "../../build/fmus").resolve()
    }
    assert sorted(c.source.name for c in system.components.values()) == sorted(
        f"{n}.fmu" for n in ("WaveSource", "PontoonGasSpring", "VesselPlant", "LqrController")
    )


def test_another_systems_relative_sources_are_its_own(systems_dir, fmu_dir, tmp_path, monkeypatch):
    """Only the shipped files are redirected: a user's .ssd resolves its sources relative to itself."""
    monkeypatch.setenv("WAVECAT_FMU_DIR", str(tmp_path / "elsewhere"))  # would fail if it were consulted
    system = fmu_home.read_installed(systems_dir / "semi_active.ssd")
    assert all(c.source.is_file() and c.source.parent != tmp_path / "elsewhere" for c in system.components.values())


def test_a_folder_without_the_fmus_names_them_and_the_fix(tmp_path, monkeypatch):
    monkeypatch.setenv("WAVECAT_FMU_DIR", str(tmp_path))
    with pytest.raises(fmu_home.FmusUnavailable, match=r"WAVECAT_FMU_DIR = .* has no WaveSource\.fmu, .*unset it"):
        fmu_home.fmu_dir()
    with pytest.raises(fmu_home.FmusUnavailable, match="has no WaveSource.fmu"):
        fmu_home.read_installed(fmu_home.SYSTEMS_DIR / "passive.ssd")


def test_a_checkout_uses_its_build_and_says_make_fmus_when_it_is_missing(repo, monkeypatch, tmp_path):
    monkeypatch.delenv("WAVECAT_FMU_DIR", raising=False)
    assert fmu_home.checkout() == repo
    if all((repo / "build" / "fmus" / f"{n}.fmu").is_file() for n in FMUS):
        assert fmu_home.fmu_dir() == repo / "build" / "fmus"
    monkeypatch.setattr(fmu_home, "checkout", lambda: tmp_path)  # a checkout that has not run make fmus
    with pytest.raises(fmu_home.FmusUnavailable, match=r"run `make fmus` there"):
        fmu_home.fmu_dir()


def test_the_cache_follows_wavecat_cache_and_the_user_cache_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("WAVECAT_CACHE", str(tmp_path / "c"))
    assert fmu_home.cache_dir() == tmp_path / "c"
    monkeypatch.delenv("WAVECAT_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert fmu_home.cache_dir() == tmp_path / "xdg" / "wavecat"
