"""pythonfmu 0.7.0 double-frees its PyState at process exit on Linux; the wavecat native layer does not.

The corruption aborts a process ("corrupted double-linked list", exit code 134) only for some heap
layouts, so an exit-code test would pass by luck. valgrind reports the invalid access in
pythonfmu's finalizePythonInterpreter deterministically. Both builds of the do-nothing FMU are
checked: plain pythonfmu (the bug must show, or this test proves nothing) and with the native
layer (fmus/native), which must show no invalid access at all.
"""

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from wavecat.orchestrator.build.fmu_build import build_native, build_plain, rewrite_fmu

REPO = Path(__file__).resolve().parents[2]
HOST = textwrap.dedent(
    """
    import atexit, shutil, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(sys.argv[1])
    unzipped = extract(sys.argv[1])
    atexit.register(shutil.rmtree, unzipped, True)
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="NullSlave", instanceName="x")
    f.instantiate(); f.setupExperiment(startTime=0.0); f.enterInitializationMode(); f.exitInitializationMode()
    f.doStep(0.0, 1e-3); f.terminate(); f.freeInstance()
    """
)


@pytest.fixture(scope="module")
def null_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("null")
    plain = build_plain(REPO / "fmus" / "wavecat_fmu_null.py", out)
    native = rewrite_fmu(plain, out / "NullSlaveNative.fmu", "NullSlave", build_native(out / "native"))
    return plain, native


def _valgrind_logs(fmus: list[Path], tmp: Path) -> list[str]:
    """valgrind's reports of the host running each FMU (the runs side by side, one per core)."""
    valgrind = shutil.which("valgrind")
    assert valgrind, "valgrind is needed for this test (apt: valgrind)"
    env = dict(os.environ, PYTHONMALLOC="malloc")
    logs = [tmp / f"{fmu.stem}.vg" for fmu in fmus]
    procs = [subprocess.Popen([valgrind, "--error-limit=no", f"--log-file={log}", sys.executable, "-c", HOST, str(fmu)],
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
             for fmu, log in zip(fmus, logs, strict=True)]  # fmt: skip
    for proc in procs:
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err
    return [log.read_text() for log in logs]


def test_native_layer_has_no_exit_time_double_free(null_fmus, tmp_path):
    plain, native = _valgrind_logs(list(null_fmus), tmp_path)
    assert "finalizePythonInterpreter" in plain  # pythonfmu's own bug
    records = re.split(r"==\d+== \n", native)  # one block per report
    ours = [r for r in records if "wavecat_fmi2" in r and re.search(r"Invalid|Mismatched|uninitialised", r)]
    assert not ours, ours[:3]  # (the dynamic linker's own strncmp over-reads are not about this FMU)
