"""Fast access to an fmpy ``FMU2Slave``'s Real variables: preallocated value arrays.

fmpy's ``getReal``/``setReal`` build new ctypes arrays on every call; a
:class:`RealPort` builds them once and exposes the values as a numpy view,
which matters in a master that steps hundreds of thousands of times.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class RealPort:
    """A fixed list of Real value references of one slave.

    ``values`` is a numpy view of the ctypes buffer: write it then :meth:`set`,
    or :meth:`get` then read it.
    """

    def __init__(self, slave, vrs: Sequence[int]) -> None:
        from fmpy.fmi2 import fmi2Real, fmi2ValueReference

        self.slave = slave
        self.n = len(vrs)
        self._vr = (fmi2ValueReference * self.n)(*vrs)
        self._buf = (fmi2Real * self.n)()
        self.values = np.frombuffer(self._buf, dtype=np.float64)

    def get(self) -> np.ndarray:
        """Read the variables into :attr:`values` (returned: a view, copy to keep)."""
        self.slave.fmi2GetReal(self.slave.component, self._vr, self.n, self._buf)
        return self.values

    def set(self, values=None) -> None:
        """Write :attr:`values` (after copying ``values`` into it, if given)."""
        if values is not None:
            self.values[:] = values
        self.slave.fmi2SetReal(self.slave.component, self._vr, self.n, self._buf)


def instantiate_logged(md, unzip_dir, instance_name: str, on_message):
    """An instantiated fmpy ``FMU2Slave`` whose log messages go to ``on_message(status, text)``.

    Returns ``(slave, callbacks)``; keep ``callbacks`` alive as long as the slave.
    """
    from fmpy.fmi2 import (
        FMU2Slave,
        calloc,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        free,
    )

    def logger(env, inst, status, category, message):
        on_message(status, message.decode(errors="replace") if message else "")

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
    slave.instantiate(loggingOn=True, callbacks=cb)
    return slave, cb
