"""The wavecat native layer leaves a host's process without an invalid access at exit (valgrind).

pythonfmu 0.7.0's own binary double-frees its PyState at process exit on Linux (docs/fmus.md): the
corruption aborts a process ("corrupted double-linked list", exit code 134) only for some heap
layouts, so an exit-code test would pass by luck; valgrind reports an invalid access
deterministically. This project promises its layer (fmus/native) has none: the do-nothing FMU with
the native layer runs in a Python host under valgrind, and valgrind's report of that run (which it
must have written: its error summary) names no invalid, mismatched or uninitialised access of the
layer. (Whether pythonfmu's own binary still has its bug is pythonfmu's business, not a test here.)
"""

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from wavecat.orchestrator.fmubuild.fmu_build import build_native, build_plain, rewrite_fmu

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
    return rewrite_fmu(plain, out / "NullSlaveNative.fmu", "NullSlave", build_native(out / "native"))


def _valgrind_logs(fmus: list[Path], tmp: Path) -> list[str]:
    """valgrind's reports of the host running each FMU (the runs side by side)."""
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


@pytest.mark.long
def test_native_layer_has_no_exit_time_double_free(null_fmus, tmp_path):
    (native,) = _valgrind_logs([null_fmus], tmp_path)
    assert re.search(r"ERROR SUMMARY: \d+ errors", native), native[-2000:]  # valgrind ran the host to its end
    records = re.split(r"==\d+== \n", native)  # one block per report
    ours = [r for r in records if "wavecat_fmi2" in r and re.search(r"Invalid|Mismatched|uninitialised", r)]
    assert not ours, ours[:3]  # (the dynamic linker's own strncmp over-reads are not about this FMU)
