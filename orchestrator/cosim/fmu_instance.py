"""FMU instances for the master: fmpy's FMU2Slave for loading, raw fmi2 calls for stepping.

`FmuInstance` extracts and instantiates one FMU. It forwards the FMU's log messages to Python
logging (logger ``wavecat.fmu.<instance>``) and exposes the raw ctypes functions (``fmi2GetReal``,
``fmi2SetReal``, ``fmi2DoStep``) that the master calls with preallocated buffers. Every status
above fmi2Warning becomes a `CosimError`, whose message names the instance, the time, the call
and the FMU's last error message.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing.util
import os
import shutil
from pathlib import Path
from typing import Any

from fmpy import calloc, extract, free
from fmpy import freeLibrary as fmpy_free_library
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .errors import CosimError

__all__ = ["CosimError", "FmuInstance", "STATUS"]

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_EXTRACTIONS: dict[str, int] = {}  # FMU folder -> the process that extracted it (a fork inherits the parent's)


def remove_extractions() -> None:
    """Remove the FMU extractions of this process (for a process that ends without closing its instances)."""
    for folder, pid in list(_EXTRACTIONS.items()):
        if pid == os.getpid():
            shutil.rmtree(folder, ignore_errors=True)
            del _EXTRACTIONS[folder]


_LEVELS = (logging.INFO, logging.WARNING, logging.WARNING, logging.ERROR, logging.CRITICAL, logging.INFO)


class FmuInstance:
    """One instantiated FMU.

    Parameters
    ----------
    name : str
        Instance name (used in log messages and errors).
    path : Path
        The ``.fmu`` file.
    model_description : fmpy ModelDescription
    unzip_dir : str, optional
        An extraction of the FMU to share; by default the FMU is extracted for this instance.
    on_log : callable, optional
        ``on_log(instance, status, text)`` receives the FMU's log messages (and this class's own
        shutdown warnings) instead of Python logging: an FMU that runs other FMUs forwards them to
        its own host this way.
    """

    def __init__(self, name: str, path: Path, model_description, unzip_dir: str | None = None, on_log=None):
        self.name = name
        self.on_log = on_log
        self.md = model_description
        self.owns_dir = unzip_dir is None
        self.unzip_dir = extract(str(path)) if unzip_dir is None else unzip_dir
        if self.owns_dir:  # removed at process exit even if close() never runs (worker processes too)
            _EXTRACTIONS[self.unzip_dir] = os.getpid()
            multiprocessing.util.Finalize(None, shutil.rmtree, args=(self.unzip_dir, True), exitpriority=0)
        self.vars = {v.name: v for v in model_description.modelVariables}
        self.last_error = ""
        self.log = logging.getLogger(f"wavecat.fmu.{name}")
        self._callbacks = fmi2CallbackFunctions()
        self._logger_fn = fmi2CallbackLoggerTYPE(self._on_log)  # keep alive as long as the instance
        self._callbacks.logger = self._logger_fn
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.slave = FMU2Slave(
            guid=model_description.guid,
            unzipDirectory=self.unzip_dir,
            modelIdentifier=model_description.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=self.log.isEnabledFor(logging.DEBUG))
        # the hot path: a second handle on the FMU binary, whose functions carry no argtypes (fmpy's
        # keep theirs), called with ready ctypes arguments: about 1 us less per call than through
        # argtypes conversion. Callers pass c_void_p, arrays, c_size_t, c_double and int.
        self._raw = ctypes.CDLL(self.slave.dll._name)
        self.get_real, self.set_real, self.do_step = (self._raw.fmi2GetReal, self._raw.fmi2SetReal,
                                                      self._raw.fmi2DoStep)  # fmt: skip
        for fn in (self.get_real, self.set_real, self.do_step):
            fn.restype = ctypes.c_int
        self.c = ctypes.c_void_p(self.slave.component)
        self.alive = True
        self.initialized = False  # fmi2ExitInitializationMode succeeded: fmi2Terminate is legal
        self.failed = False  # a call returned fmi2Error or fmi2Fatal: only fmi2Reset or fmi2FreeInstance now

    def _on_log(self, env, instance, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        if status >= 3:
            self.last_error = text
        if self.on_log is not None:
            self.on_log(self.name, status, text)
            return
        self.log.log(_LEVELS[status] if 0 <= status < len(_LEVELS) else logging.ERROR, "%s", text)

    def vr(self, names) -> Any:
        """A preallocated ctypes array of the value references of `names`."""
        refs = [self.vars[n].valueReference for n in names]
        return (ctypes.c_uint * len(refs))(*refs)

    def check(self, status: int, time: float, what: str) -> None:
        """Raise CosimError for a status above fmi2Warning."""
        if status > 1:
            if status >= 3:  # fmi2Error, fmi2Fatal: from now on only fmi2Reset or fmi2FreeInstance
                self.failed = True
            label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
            raise CosimError(self.name, time, f"{what} returned fmi2{label.capitalize()}", self.last_error)

    def set_values(self, values: dict[str, Any], time: float) -> None:
        """Set start values by name, with the setter of each variable's type."""
        for name, value in values.items():
            var = self.vars[name]
            vr = [var.valueReference]
            try:
                if var.type == "Real":
                    self.slave.setReal(vr, [float(value)])
                elif var.type == "Integer":
                    self.slave.setInteger(vr, [int(value)])
                elif var.type == "Boolean":
                    self.slave.setBoolean(vr, [bool(value)])
                else:
                    self.slave.setString(vr, [str(value)])
            except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException
                self.failed = True
                raise CosimError(self.name, time, f"setting {name} = {value!r}", self.last_error or str(exc)) from None

    def enter_initialization(self, start: float, stop: float, values: dict[str, Any]) -> None:
        """setupExperiment, start values, enterInitializationMode."""
        self._call(lambda: self.slave.setupExperiment(startTime=start, stopTime=stop), start, "fmi2SetupExperiment")
        self.set_values(values, start)
        self._call(self.slave.enterInitializationMode, start, "fmi2EnterInitializationMode")

    def reset(self, time: float) -> None:
        """fmi2Reset: back to the state after instantiation, ready for `enter_initialization`."""
        self._call(self.slave.reset, time, "fmi2Reset")
        self.initialized = self.failed = False

    def exit_initialization(self, start: float) -> None:
        """exitInitializationMode."""
        self._call(self.slave.exitInitializationMode, start, "fmi2ExitInitializationMode")
        self.initialized = True

    def _call(self, call, time: float, what: str) -> None:
        try:
            call()
        except CosimError:
            raise
        except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException
            self.failed = True
            raise CosimError(self.name, time, what, self.last_error or str(exc)) from None

    def close(self) -> None:
        """Terminate (only where FMI 2.0 allows it: initialized, and no fmi2Error or fmi2Fatal since) and
        free; errors during shutdown are logged, not raised; remove the extraction."""
        if self.alive:
            self.alive = False
            calls = (self.slave.terminate,) if self.initialized and not self.failed else ()
            for call in (*calls, self.slave.freeInstance):
                try:
                    call()
                except Exception as exc:  # noqa: BLE001
                    if self.on_log is not None:
                        self.on_log(self.name, 1, f"{call.__name__} during shutdown: {exc}")
                    else:
                        self.log.warning("%s during shutdown: %s", call.__name__, exc)
            fmpy_free_library(self._raw._handle)  # our second handle on the binary
        if self.owns_dir:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)
            _EXTRACTIONS.pop(self.unzip_dir, None)
