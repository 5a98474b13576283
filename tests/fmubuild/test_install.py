"""Packaging: one distribution `wavecat`; orchestrator/ installed as wavecat.orchestrator, fmus/ as
wavecat.fmus; and (marker ``install``, make test-install) the package as a user installs it: an sdist,
a wheel built from it in a fresh venv, the commands run there outside any checkout."""

import functools
import json
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

import wavecat
import wavecat.orchestrator
from wavecat import __version__ as wavecat_version
from wavecat.orchestrator.fmubuild.registry import FMUS, PACKED

from fmu_util import blas_environment


def test_editable_install_maps_both_folders(repo: Path):
    assert Path(wavecat.__file__).resolve() == repo / "pysrc" / "wavecat" / "__init__.py"
    assert Path(wavecat.orchestrator.__file__).resolve() == repo / "orchestrator" / "__init__.py"


@pytest.mark.install
def test_normal_install_holds_one_namespace(repo: Path, tmp_path: Path):
    # built from a copy: setuptools writes build/ and *.egg-info beside the sources it builds
    source = _tracked_copy(repo, tmp_path / "source")
    build_before = sorted(p.name for p in (repo / "build").iterdir()) if (repo / "build").is_dir() else []
    wheels = tmp_path / "wheels"
    wheel_build = subprocess.run(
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
        capture_output=True,
        text=True,
    )
    (wheel,) = wheels.glob("wavecat-*.whl")
    built = wheel_build.stdout + wheel_build.stderr  # setuptools says nothing: each data folder is a named package
    assert "would be ignored" not in built and "absent from the `packages`" not in built, built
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


# -- the package as a user installs it (make test-install) ------------------------------------------------
def _tracked_copy(repo: Path, target: Path) -> Path:
    """The checkout's tracked files (what a clone holds, and so what the sdist is made from)."""
    names = subprocess.run(["git", "-C", str(repo), "ls-files", "-z"], capture_output=True, check=True).stdout
    for name in names.decode().split("\0"):
        if name and (repo / name).is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(repo / name, target / name)
    return target


HANG = 1800
"""[s] A command of the installed package that runs longer has hung: a guard, not a measure of speed (the whole
vessel's sea state with its speeds held took more than 600 s on a 2-core machine shared with another study)."""


@pytest.fixture(scope="module")
def built(repo: Path, tmp_path_factory):
    """An sdist of the checkout and a wheel built from it in a fresh venv: (the folder, the venv's pip, the wheel)."""
    tmp = tmp_path_factory.mktemp("install")
    source = _tracked_copy(repo, tmp / "source")
    run = functools.partial(subprocess.run, capture_output=True, text=True, check=True)
    run([sys.executable, "-m", "build", "--sdist", "--no-isolation", "-o", str(tmp / "dist"), str(source)])
    (sdist,) = (tmp / "dist").glob("wavecat-*.tar.gz")
    members = tarfile.open(sdist).getnames()
    for needed in ("setup.py", "fmus/native/loader/wavecat_fmi2_loader.c", "fmus/native/build.json",
                   "fmus/wavecat_fmu_lqr.py", "docs/data/compression_test_synthetic.csv",
                   "orchestrator/systems/semi_active.ssd"):  # fmt: skip
        assert any(m.endswith("/" + needed) for m in members), needed
    venv = tmp / "venv"
    run([sys._base_executable, "-m", "venv", str(venv)])
    pip = [str(venv / "bin" / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    run([*pip, "wheel", "--no-deps", "-w", str(tmp / "wheels"), str(sdist)], cwd=tmp)
    (wheel,) = (tmp / "wheels").glob("wavecat-*.whl")
    tag = f"cp{sys.version_info.major}{sys.version_info.minor}"
    assert wheel.name.endswith(f"-{tag}-{tag}-linux_x86_64.whl"), wheel.name  # a platform wheel: it carries the bridge
    names = zipfile.ZipFile(wheel).namelist()
    assert "wavecat/fmus/native/prebuilt/wavecat_fmi2_python.so" in names and "wavecat/fmus/wavecat_fmu_lqr.py" in names
    assert not any(n.endswith(".fmu") for n in names)
    return tmp, pip, wheel


@pytest.fixture(scope="module")
def installed(repo: Path, built):
    """The wheel installed in its venv with the pins: (venv bin folder, a run helper with PATH = that folder
    only, HOME = a temporary one)."""
    tmp, pip, wheel = built
    venv = tmp / "venv"
    subprocess.run([*pip, "install", "-c", str(repo / "constraints.txt"), str(wheel)], cwd=tmp, capture_output=True,
                   text=True, check=True)  # fmt: skip
    home, work = tmp / "home", tmp / "work"
    home.mkdir()
    work.mkdir()
    env = {"PATH": str(venv / "bin"), "HOME": str(home), "LANG": "C.UTF-8"}  # no gcc, no checkout, no cache yet
    env.update(blas_environment())  # but the kernels of the checkout's reference run below

    def wavecat(*args: str, extra: dict | None = None, tool: str = "wavecat") -> subprocess.CompletedProcess:
        return subprocess.run([str(venv / "bin" / tool), *args], capture_output=True, text=True, cwd=work,
                              env={**env, **(extra or {})}, timeout=HANG)  # fmt: skip

    return venv, wavecat, home, work


@pytest.mark.install
def test_the_installed_package_builds_its_fmus_once_without_a_compiler(installed, fmu_dir):
    venv, wavecat, home, _ = installed
    first = wavecat("fmus", "--packed")
    assert first.returncode == 0, first.stderr
    folder = Path(first.stdout.strip())
    assert folder.is_relative_to(home / ".cache" / "wavecat" / "fmus"), folder  # the per-user cache (platformdirs)
    assert f"first use of this installation: building {len(FMUS) + len(PACKED)} FMUs" in first.stderr
    assert sorted(p.name for p in folder.glob("*.fmu")) == sorted(f"{n}.fmu" for n in (*FMUS, *PACKED))
    again = wavecat("fmus", "--packed")
    assert again.returncode == 0 and again.stdout == first.stdout and again.stderr == ""  # built once
    version = wavecat("--version")
    assert version.returncode == 0 and version.stdout.startswith(f"wavecat {wavecat_version}")
    site = next((venv / "lib").glob("python3*/site-packages/wavecat"))
    assert not (site / "build").exists()  # nothing written into the installed package
    for name in FMUS:  # the same FMU as the checkout's make fmus, but for its GUID and build time
        with zipfile.ZipFile(folder / f"{name}.fmu") as mine, zipfile.ZipFile(fmu_dir / f"{name}.fmu") as theirs:
            assert _comparable(mine.read("modelDescription.xml")) == _comparable(theirs.read("modelDescription.xml"))
            assert sorted(mine.namelist()) == sorted(theirs.namelist()), name
            assert not any(n.startswith("binaries/") and not n.startswith("binaries/linux64/") for n in mine.namelist())


def _comparable(xml: bytes) -> str:
    import re

    return re.sub(r'(guid|generationDateAndTime)="[^"]*"', r'\1=""', xml.decode())


@pytest.mark.install
def test_the_installed_package_runs_every_command_that_needs_the_fmus(installed, fmu_dir, tmp_path):
    _, wavecat, _, work = installed
    sim = wavecat("simulate", "semi_active", "--stop-time", "2", "--out", "sim")
    assert sim.returncode == 0, sim.stderr
    # the checkout's FMUs on the same system give the same numbers, bit for bit
    ref = subprocess.run([sys.executable, "-m", "wavecat.orchestrator.cli", "simulate", "semi_active", "--stop-time",
                          "2", "--out", str(tmp_path)], capture_output=True, text=True, check=True,
                         env={**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir)})  # fmt: skip
    assert (work / "sim" / "semi_active.csv").read_text() == (tmp_path / "semi_active.csv").read_text()
    assert ref.returncode == 0
    export = wavecat("export", "semi_active", "-o", "x.ssp")
    assert export.returncode == 0, export.stderr
    assert sum(n.endswith(".fmu") for n in zipfile.ZipFile(work / "x.ssp").namelist()) == 4
    pack = wavecat("pack", "semi_active", "-o", "x.fmu")
    assert pack.returncode == 0, pack.stderr
    packed = wavecat("simulate", str(work / "x.fmu"), "--stop-time", "1", "--output-file", "x.csv", tool="fmpy")
    assert packed.returncode == 0, packed.stderr
    plain = wavecat("simulate", str(Path(wavecat("fmus").stdout.strip()) / "VesselPlant.fmu"), tool="fmpy")
    assert plain.returncode == 0, plain.stderr
    cmp = wavecat("compare", "--stop-time", "10", "--transient", "1", "--out", "cmp")
    assert cmp.returncode == 0 and (work / "cmp" / "compare_paper-as-printed.json").is_file(), cmp.stderr
    sea = wavecat("seastate", "--state", "4", "--stop-time", "20", "--out", "sea")
    assert sea.returncode == 0, sea.stderr
    lag = wavecat("pontoon", "lag-study", "--stop-time", "4", "--conductances", "1e-6", "--out", "lag")
    assert lag.returncode == 0 and (work / "lag" / "actuator_lag_paper-as-printed_gas.json").is_file(), lag.stderr
    opt = wavecat("optimize", "--fitness", "analytic", "--generations", "2", "--population", "10", "--elite", "2",
                  "--json", "--out", "opt", "--report-stop-time", "5")  # fmt: skip
    assert opt.returncode == 0, opt.stderr
    assert json.loads(opt.stdout.splitlines()[-1])["evaluations"] > 0


@pytest.mark.install
def test_the_installed_package_runs_the_studies_on_the_whole_vessel(installed):
    """Section 2.1's 7-DOF vessel from the installed package: simulate, compare, seastate --operability, optimize
    (cosim) and the lag study, each on the shipped whole-vessel systems."""
    _, wavecat, _, work = installed
    sim = wavecat("simulate", "whole_semi_active", "--stop-time", "1", "--out", "wsim")
    assert sim.returncode == 0 and (work / "wsim" / "whole_semi_active.csv").is_file(), sim.stderr
    cmp = wavecat("compare", "--vessel", "whole", "--stop-time", "4", "--transient", "1", "--out", "wcmp", "--json")
    assert cmp.returncode == 0, cmp.stderr
    assert json.loads(cmp.stdout)["vessel"] == "whole"
    sea = wavecat("seastate", "--vessel", "whole", "--preset", "wamv-12m", "--water", "floating", "--state", "3",
                  "--stop-time", "30", "--transient", "5", "--operability", "--workers", "2",
                  "--out", "wsea")  # fmt: skip
    assert sea.returncode == 0 and "seat" in sea.stdout, sea.stderr
    lag = wavecat("pontoon", "lag-study", "--vessel", "whole", "--stop-time", "2", "--conductances", "1e-6",
                  "--out", "wlag")  # fmt: skip
    assert lag.returncode == 0, lag.stderr
    assert (work / "wlag" / "actuator_lag_paper-as-printed_gas_whole.json").is_file()
    opt = wavecat("optimize", "--vessel", "whole", "--generations", "1", "--population", "4", "--elite", "1",
                  "--stop-time", "1", "--transient", "0.2", "--bounds", "1", "100", "--figures", "none", "--json",
                  "--out", "wopt")  # fmt: skip
    assert opt.returncode == 0, opt.stderr
    assert json.loads(opt.stdout.splitlines()[-1])["evaluations"] > 0
    assert "whole vessel" in (work / "wopt" / "optimize.md").read_text()


@pytest.mark.install
def test_a_folder_without_the_fmus_is_one_line_and_exit_1(installed):
    _, wavecat, _, work = installed
    (work / "empty").mkdir(exist_ok=True)
    proc = wavecat("simulate", "semi_active", "--stop-time", "1", extra={"WAVECAT_FMU_DIR": str(work / "empty")})
    assert proc.returncode == 1 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "WAVECAT_FMU_DIR" in proc.stderr and "WaveSource.fmu" in proc.stderr and "Traceback" not in proc.stderr


def _example_commands(repo: Path) -> list[str]:
    """The ``wavecat regress`` lines of the CI examples a user copies (docs/examples)."""
    lines = []
    for name in ("github-actions-regress.yml", "gitlab-ci-regress.yml"):
        text = (repo / "docs" / "examples" / name).read_text()
        lines.append([ln.strip().removeprefix("- ").strip() for ln in text.splitlines()
                      if ln.strip().removeprefix("- ").startswith("wavecat regress")])  # fmt: skip
    assert lines[0] == lines[1] and len(lines[0]) == 1, lines
    return lines[0]


@pytest.mark.install
def test_the_ci_examples_regress_a_users_case_folder_outside_the_checkout(installed, repo: Path):
    """What docs/examples run, from the installed wheel, on cases that live outside the checkout: two of the
    project's (by name), and a user's own FMU beside its case (by path); JUnit and report; then a failure."""
    import shlex

    from junitparser import JUnitXml

    _, wavecat, _, work = installed
    cases = work / "regression"
    for name in ("WaveSource", "passive"):
        shutil.copytree(repo / "tests" / "regression" / name, cases / name)
    own = cases / "my_vessel"
    own.mkdir()
    shutil.copy(Path(wavecat("fmus").stdout.strip()) / "VesselPlant.fmu", own / "MyVessel.fmu")
    (own / "my_vessel_case.toml").write_text('target = "MyVessel.fmu"\nvariables = ["zs", "zu"]\n\n'
                                             '[start_values]\nms = 14.0\n')  # fmt: skip
    (own / "my_vessel_ref.opt").write_text("StartTime, 0\nStopTime, 2\nStepSize, 0.01\nRelTol, 1e-6\n")
    update = wavecat("regress", "update", "regression", "--only", "my_vessel")
    assert update.returncode == 0 and "NEW       my_vessel" in update.stdout, update.stdout + update.stderr
    (command,) = _example_commands(repo)
    check = wavecat(*shlex.split(command)[1:])
    assert check.returncode == 0, check.stdout + check.stderr
    assert [ln.split(" (")[0] for ln in check.stdout.splitlines()[:3]] == ["PASS WaveSource", "PASS my_vessel",
                                                                          "PASS passive"]  # fmt: skip
    junit = JUnitXml.fromfile(str(work / "regress-results" / "junit.xml"))
    assert junit.tests == 2 + 2 + 6 and junit.failures == 0
    assert "| my_vessel | zs | exact" in (work / "regress-results" / "report" / "report.md").read_text()
    toml = own / "my_vessel_case.toml"
    toml.write_text(toml.read_text().replace("ms = 14.0", "ms = 14.14"))  # 1 % heavier
    failed = wavecat(*shlex.split(command)[1:])
    assert failed.returncode == 1 and "FAIL my_vessel: " in failed.stdout
    assert (work / "regress-results" / "report" / "my_vessel__zs.png").stat().st_size > 0


@pytest.mark.install
def test_a_users_controller_fmu_runs_in_the_loop_from_the_installed_package(installed, repo: Path):
    """docs/control.md "Your own controller": the example built with the installed pythonfmu, put into the shipped
    LQG-strut loop by `with_controller`, run by compare and seastate with --systems."""
    venv, wavecat, _, work = installed
    build = wavecat("build", "-f", str(repo / "fmus" / "examples" / "travel_damper.py"), "-d", str(work / "mine"),
                    tool="pythonfmu")  # fmt: skip
    assert build.returncode == 0, build.stdout + build.stderr
    script = ("from pathlib import Path; from wavecat.orchestrator.studies.shipped_systems import with_controller\n"
              "for n in ('semi_active_strut_output', 'semi_active_strut_output_comfort'):\n"
              "    with_controller(n, Path('mine/TravelDamper.fmu'), Path('mine'))\n")  # fmt: skip
    made = wavecat("-c", script, tool="python")
    assert made.returncode == 0, made.stderr
    cmp = wavecat("compare", "--feedback", "output", "--force-at", "strut", "--systems", "mine", "--stop-time", "4",
                  "--transient", "1", "--out", "ucmp", "--json")  # fmt: skip
    assert cmp.returncode == 0, cmp.stderr
    assert json.loads(cmp.stdout)["controller"] == "TravelDamper"
    sea = wavecat("seastate", "--feedback", "output", "--force-at", "strut", "--systems", "mine", "--stop-time", "6",
                  "--transient", "1", "--out", "usea")  # fmt: skip
    assert sea.returncode == 0 and "TravelDamper (a user's controller)" in sea.stdout, sea.stderr


def _avx2() -> bool:
    try:
        return " avx2 " in Path("/proc/cpuinfo").read_text().split("flags", 1)[1].split("\n", 1)[0] + " "
    except (OSError, IndexError):
        return False


@pytest.mark.install
@pytest.mark.skipif(not _avx2(), reason="the README's GA figure is OpenBLAS's Haswell kernels' (AVX2): none here")
def test_a_plain_pip_install_reproduces_the_readmes_ga_figure(repo: Path, built):
    """The wheel in a fresh venv with a plain `pip install` (the index's newest numpy, scipy, python-control: no
    constraint file) gives the README's analytic GA fitness to the digit, on the kernels the README's was made with
    (OpenBLAS's Haswell: the GA's path through its flat minimum follows the last bits of the products, the generic
    kernels give 0.993331). If this fails, the index has a newer numerical stack than constraints.txt: raise the
    pins and refresh the README's figures (constraints.txt says how)."""
    import re

    tmp, pip, wheel = built
    venv = tmp / "plain"
    subprocess.run([sys._base_executable, "-m", "venv", str(venv)], check=True)
    plain = [str(venv / "bin" / "python"), *pip[1:]]
    done = subprocess.run([*plain, "install", str(wheel)], capture_output=True, text=True, cwd=tmp)
    assert done.returncode == 0, done.stderr
    readme = (repo / "README.md").read_text()
    want = re.search(r"the analytic\s+GA's optimum has fitness (\d\.\d+)", readme)
    assert want, "the README no longer states the analytic GA's fitness"
    home = tmp / "plain-home"
    home.mkdir()
    env = {"PATH": str(venv / "bin"), "HOME": str(home), "LANG": "C.UTF-8", "OPENBLAS_CORETYPE": "Haswell"}
    ga = subprocess.run([str(venv / "bin" / "wavecat"), "optimize", "--fitness", "analytic", "--no-figures", "--json",
                         "--out", str(tmp / "plain-ga")], capture_output=True, text=True, cwd=tmp, env=env,
                        timeout=HANG)  # fmt: skip
    assert ga.returncode == 0, ga.stderr
    fitness = json.loads(ga.stdout.splitlines()[-1])["fitness"]
    assert f"{fitness:.6f}" == want.group(1), (fitness, want.group(1))
    versions = json.loads((tmp / "plain-ga" / "manifest.json").read_text())["runs"][-1]
    assert versions["blas"][0]["architecture"] == "Haswell"
