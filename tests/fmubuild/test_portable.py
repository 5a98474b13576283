"""Issue 12 section 4: the packed FMU with a Python runtime inside runs where the build's Python is not.

The portable packed FMU is made here (orchestrator/fmubuild/portable.py, as ``make fmus-portable`` makes
it) and run by the C host of tests/native under ``env -i`` in a mount namespace in which the
build Python's prefix, the venv and any system Python are covered by empty tmpfs mounts
(``unshare -m``, as root). Its CSV must equal the plain packed FMU's run to 1e-12.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import sysconfig
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from wavecat.orchestrator.fmubuild.portable import RUNTIME_FOLDER, glibc_version

from fmu_util import blas_environment

LIMIT_MB = 80.0


def _blas() -> str:
    """`fmu_util.blas_environment` for a shell's env -i: the reference's kernels."""
    return " ".join(shlex.quote(f"{k}={v}") for k, v in blas_environment().items())


@pytest.fixture(scope="module")
def portable(packed_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("portable")
    subprocess.run([sys.executable, "-m", "wavecat.orchestrator.fmubuild.portable", "--fmus", str(packed_dir), "--out",
                    str(out), "SemiActiveCatamaran"], check=True, capture_output=True)  # fmt: skip
    return out / "SemiActiveCatamaran.fmu"


def _hidden() -> list[str]:
    """What the namespace covers: the build Python, the venv, every system Python."""
    paths = {sys.base_prefix, sys.prefix, *(str(p) for p in Path("/usr/lib").glob("python3*"))}
    return sorted(p for p in paths if Path(p).is_dir())


def _run_c_host(host: Path, fmu: Path, folder: Path, csv: Path, hide: bool, stop: float = 1.0, h: float = 0.01):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    root = ET.parse(folder / "modelDescription.xml").getroot()
    outs = [v.get("valueReference") for v in root.iter("ScalarVariable") if v.get("causality") == "output"]
    script = (
        f"clock\ninstantiate c 1 {root.get('guid')} {(folder / 'resources').as_uri()} 0\nclock\n"
        f"setup 0 0 0 1 {stop!r}\nenter\nexit\nrun 0 {stop!r} {h!r} {','.join(outs)} {csv}\nterminate\nfree\n"
    )
    run = (f"exec env -i {_blas()} {shlex.quote(str(host))} "
           f"{shlex.quote(str(folder / 'binaries/linux64/SemiActiveCatamaran.so'))}")  # fmt: skip
    if hide:
        libpython = Path(sys.base_prefix) / "lib" / sysconfig.get_config_var("INSTSONAME")
        mounts = " && ".join(f"mount -t tmpfs none {shlex.quote(p)}" for p in _hidden())
        # prove the hiding before running: the build's libpython must be gone
        run = f"{mounts} && test ! -e {shlex.quote(str(libpython))} && {run}"
        cmd = ["unshare", "-m", "sh", "-c", run]
    else:
        cmd = ["sh", "-c", run]
    proc = subprocess.run(cmd, input=script, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "run 0" in proc.stdout, proc.stdout[-3000:] + proc.stderr[-3000:]
    clocks = [float(line.split()[1]) for line in proc.stdout.splitlines() if line.startswith("clock ")]
    return np.loadtxt(csv, delimiter=",", ndmin=2), clocks[1] - clocks[0], proc.stdout


@pytest.mark.long
@pytest.mark.skipif(os.geteuid() != 0, reason="a mount namespace needs root (CI runs as root)")
def test_portable_packed_fmu_runs_with_the_build_python_hidden_and_equals_the_plain_one(portable, packed_dir, tmp_path):
    from fuzz_harness import compile_c_host

    host = compile_c_host(tmp_path)
    plain, _, _ = _run_c_host(host, packed_dir / "SemiActiveCatamaran.fmu", tmp_path / "plain", tmp_path / "p.csv",
                              hide=False)  # fmt: skip
    ours, seconds, out = _run_c_host(host, portable, tmp_path / "dé %41" / "portable", tmp_path / "q.csv", hide=True)
    assert "instantiate ptr" in out
    protocol = {"clock", "instantiate", "setup", "enter", "exit", "run", "terminate", "free", "LOG", "end"}
    assert [line for line in out.splitlines() if line.split()[0] not in protocol] == []  # nothing else on stdout
    assert ours.shape == plain.shape == (101, plain.shape[1])
    assert np.abs(ours - plain).max() <= 1e-12
    assert np.ptp(ours[:, 1:], axis=0).max() > 1e-3  # the loop moved
    print(f"portable instantiate: {seconds:.2f} s")


@pytest.mark.long
def test_portable_fmu_is_under_the_size_limit_and_says_what_it_needs(portable):
    assert portable.stat().st_size / 1e6 < LIMIT_MB
    with zipfile.ZipFile(portable) as z:
        names = set(z.namelist())
        md = ET.fromstring(z.read("modelDescription.xml"))
    lib = f"{RUNTIME_FOLDER}/lib"
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    assert f"{lib}/{sysconfig.get_config_var('INSTSONAME')}" in names
    for needed in ("numpy/__init__.py", "scipy/linalg/__init__.py", "control/__init__.py", "fmpy/fmi2.py",
                   "lxml/etree.cpython-311-x86_64-linux-gnu.so"):  # fmt: skip
        assert f"{lib}/{version}/site-packages/{needed}" in names, needed
    assert f"{lib}/{version}/os.py" in names and f"{lib}/wavecat-deps/libffi.so.8" in names
    trimmed = ("/test/", "/tests/", "/tkinter/", "/idlelib/", "/ensurepip/", "/config-", "__pycache__", "/fmpy/gui/")
    assert not [n for n in names if n.startswith(RUNTIME_FOLDER) and any(t in n for t in trimmed)]
    assert f"glibc {glibc_version()} or newer" in md.get("description")


@pytest.mark.hosts
@pytest.mark.skipif(os.geteuid() != 0, reason="a mount namespace needs root (CI runs as root)")
def test_portable_packed_fmu_in_a_python_312_fmpy_host_with_the_build_python_hidden(portable, packed_dir,
                                                                                    other_host, tmp_path):  # fmt: skip
    """`fmpy simulate` of the portable packed FMU in a Python 3.12 venv that holds only fmpy, with the
    build Python and the project's venv hidden: the host's Python cannot serve it, so it runs in a
    worker process on the runtime inside the FMU; its CSV equals the plain packed FMU's in-process run."""
    own = Path(sys.executable).with_name("fmpy")
    plain_run = [str(own), "simulate", str(packed_dir / "SemiActiveCatamaran.fmu"), "--output-file",
                 str(tmp_path / "plain.csv"), "--stop-time", "5"]  # fmt: skip
    subprocess.run(plain_run, check=True, capture_output=True, env=dict(os.environ, TMPDIR=str(tmp_path)))
    libpython = Path(sys.base_prefix) / "lib" / sysconfig.get_config_var("INSTSONAME")
    mounts = " && ".join(f"mount -t tmpfs none {shlex.quote(p)}" for p in _hidden())
    fmpy_312 = shlex.quote(str(other_host("3.12")))
    run = (f"{mounts} && test ! -e {shlex.quote(str(libpython))} && exec env -i {_blas()} PATH=/usr/bin:/bin "
           f"TMPDIR={shlex.quote(str(tmp_path))} {fmpy_312} simulate {shlex.quote(str(portable))} --output-file "
           f"{shlex.quote(str(tmp_path / 'portable.csv'))} --stop-time 5")  # fmt: skip
    proc = subprocess.run(["unshare", "-m", "sh", "-c", run], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "runs out of process" in proc.stdout and "Python 3.12" in proc.stdout, proc.stdout[-2000:]
    plain = np.genfromtxt(tmp_path / "plain.csv", delimiter=",", names=True)
    ours = np.genfromtxt(tmp_path / "portable.csv", delimiter=",", names=True)
    assert ours.dtype.names == plain.dtype.names and len(ours) == len(plain) > 100
    assert max(np.abs(ours[n] - plain[n]).max() for n in plain.dtype.names) <= 1e-12
