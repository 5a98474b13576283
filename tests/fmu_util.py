"""Helpers to drive the wavecat FMUs through fmpy's FMU2Slave with a capturing logger."""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)


def blas_environment() -> dict[str, str]:
    """This process's OPENBLAS_* variables, for a child started with a clean environment (env -i, a user's bare
    environment) whose numbers are compared bit for bit with this process's: they choose OpenBLAS's kernels
    (OPENBLAS_CORETYPE on some machines), which change the last bits of a product, not what the child finds."""
    return {k: v for k, v in os.environ.items() if k.startswith("OPENBLAS_")}


@dataclass
class Fmu:
    """An extracted FMU: model description, value references, and the extraction folder."""

    path: Path
    md: object
    unzipdir: str
    vr: dict[str, int] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)

    @classmethod
    def load(cls, path: Path) -> Fmu:
        md = read_model_description(str(path))
        fmu = cls(path, md, extract(str(path)))
        for v in md.modelVariables:
            fmu.vr[v.name] = v.valueReference
            fmu.types[v.name] = v.type
        return fmu

    def cleanup(self) -> None:
        shutil.rmtree(self.unzipdir, ignore_errors=True)


class Instance:
    """One FMU2Slave instance; `messages` collects (status, category, text) from the FMI logger."""

    def __init__(self, fmu: Fmu, name: str = "inst", logging_on: bool = False):
        self.fmu = fmu
        self.messages: list[tuple[int, str, str]] = []

        def log(env, instance, status, category, message):
            self.messages.append((status, (category or b"").decode(), message.decode()))

        self._cb = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(log)  # keep a reference: ctypes does not
        self._cb.logger = self._logger
        self._cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.slave = FMU2Slave(
            guid=fmu.md.guid,
            unzipDirectory=fmu.unzipdir,
            modelIdentifier=fmu.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=self._cb, loggingOn=logging_on)

    def set(self, **values) -> None:
        for name, value in values.items():
            kind = self.fmu.types[name]
            vr = [self.fmu.vr[name]]
            if kind == "Real":
                self.slave.setReal(vr, [float(value)])
            elif kind == "Integer":
                self.slave.setInteger(vr, [int(value)])
            elif kind == "Boolean":
                self.slave.setBoolean(vr, [bool(value)])
            else:
                self.slave.setString(vr, [str(value)])

    def get(self, *names: str) -> list[float]:
        return self.slave.getReal([self.fmu.vr[n] for n in names])

    def init(self, start: float = 0.0, **params) -> None:
        self.slave.setupExperiment(startTime=start)
        self.slave.enterInitializationMode()
        self.set(**params)
        self.slave.exitInitializationMode()

    def init_error(self, **params) -> str:
        """Initialise with `params`, which must end in fmi2Error (3); return the first error message it logged and
        free the instance."""
        from fmpy.fmi1 import FMICallException

        try:
            self.init(**params)
        except FMICallException as exc:
            assert exc.status == 3, exc.status
        else:
            raise AssertionError(f"{params} initialised without fmi2Error")
        message = next(m[2] for m in self.messages if m[0] == 3)
        self.slave.freeInstance()
        return message

    def step(self, t: float, h: float) -> None:
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


def all_gone(pids: list[str], within: float) -> bool:
    """No process of `pids` runs any more, waiting up to `within` seconds."""
    deadline = time.monotonic() + within
    while [p for p in pids if _running(p)]:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _running(pid: str) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie is dead
    except OSError:
        return False
