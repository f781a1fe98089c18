"""A thin fmpy FMU2Slave wrapper for stepping an FMU by hand and reading its log.

[`LoggedSlave`][auvlab.fmu.slave.LoggedSlave] instantiates an extracted FMI 2.0 co-simulation FMU
with a logger
callback that keeps every message (status, category, text), sets parameters by name,
initialises and steps. The tests use it to drive instances side by side, save and
restore FMU states and check the messages of refused calls.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np


class LoggedSlave:
    """One FMU instance plus the log messages it sent.

    Args:
        unzipdir: folder of an extracted FMU (``fmpy.extract``).
        name: instance name.
        guid: the GUID to instantiate with (default: the modelDescription's).
        logging_on: debug logging (the ``logCalls`` category) from the start.
    """

    def __init__(self, unzipdir: str, name: str = "instance", guid: str | None = None,
                 logging_on: bool = False) -> None:
        import fmpy
        from fmpy import read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        md = read_model_description(unzipdir)
        self.model_description = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []

        def log(env: Any, instance: Any, status: int, category: bytes, message: bytes) -> None:
            self.messages.append((int(status), category.decode(),
                                  message.decode().replace("%%", "%")))

        self._logger = fmi2CallbackLoggerTYPE(log)  # keep a reference: C holds a pointer
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self._callbacks = cb
        self.fmu = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=logging_on)
        self.time = 0.0

    def set(self, values: dict[str, Any]) -> None:
        """Set variables by name (type from the modelDescription)."""
        for name, value in values.items():
            vr = [self.vr[name]]
            kind = self.types[name]
            if kind == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif kind == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            else:
                self.fmu.setReal(vr, [float(value)])

    def initialize(self, values: dict[str, Any] | None = None, start_time: float = 0.0,
                   stop_time: float | None = None) -> None:
        """Set ``values``, set up the experiment and run the initialisation mode."""
        if values:
            self.set(values)
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = start_time

    def get(self, *names: str) -> list[float]:
        """Real variables by name."""
        return list(self.fmu.getReal([self.vr[n] for n in names]))

    def step(self, h: float) -> None:
        """One communication step of ``h`` from the current time."""
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def run(self, n: int, h: float, names: tuple[str, ...]) -> np.ndarray:
        """``n`` steps of ``h``; the Real outputs ``names`` after each, shape (n, len)."""
        t0 = self.time
        rows = []
        for k in range(n):
            self.fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
            rows.append(self.get(*names))
        self.time = t0 + n * h
        return np.array(rows)

    def errors(self) -> list[str]:
        """Texts of the messages logged with status fmi2Error."""
        return [m for st, _, m in self.messages if st == 3]

    def close(self) -> None:
        """Free the instance (terminating it first when possible)."""
        with contextlib.suppress(Exception):  # an instance in error state cannot terminate
            self.fmu.terminate()
        self.fmu.freeInstance()
