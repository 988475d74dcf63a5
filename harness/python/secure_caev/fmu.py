"""One FMU instance through FMPy whose log messages go to Python's :mod:`logging` (the logger
``secure_caev.fmu``), never to stdout, with the FMU's log categories chosen by name.

    from secure_caev.fmu import Instance
    inst = Instance("SecureCaev.fmu", log_categories=["logBmsLimit"])  # () = every category off
    inst.slave.setupExperiment(startTime=0.0)                          # FMPy's FMU2Slave
    ...
    inst.close()

The categories are the FMU's ``<LogCategories>`` (``logEvents``, ``logStatusWarning`` …,
``logAll``, ``logBmsLimit`` in the SecureCaev FMU); a name it does not declare is refused with
the declared ones. A message is logged at WARNING for fmi2Warning, ERROR for fmi2Discard and
fmi2Error, CRITICAL for fmi2Fatal and INFO otherwise; the last message of a call that failed
(Discard or worse) is kept in :attr:`Instance.last_failure` when its category is on.
"""

from __future__ import annotations

import logging
import shutil
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)

LOGGER = logging.getLogger("secure_caev.fmu")
# fmi2Status -> logging level (fmi2OK, Warning, Discard, Error, Fatal, Pending).
LEVELS = (logging.INFO, logging.WARNING, logging.ERROR, logging.ERROR, logging.CRITICAL, logging.INFO)
DISCARD = 2


def declared_categories(model_description) -> tuple[str, ...]:
    """The log category names the FMU declares, in its order."""
    return tuple(c.name for c in model_description.logCategories)


def check_categories(model_description, categories, where="log_categories") -> tuple[str, ...]:
    """`categories` (names, or one name) as a tuple, each declared by the FMU."""
    names = (categories,) if isinstance(categories, str) else tuple(categories or ())
    declared = declared_categories(model_description)
    unknown = [n for n in names if n not in declared]
    if unknown:
        raise ValueError(f"{where}: {', '.join(map(repr, unknown))} is not a log category of the FMU "
                         f"(allowed: {', '.join(declared)})")
    return names


class Instance:
    """An instantiated FMU2 co-simulation slave (``.slave``) over an extracted copy of `fmu`,
    with only `log_categories` switched on (``fmi2SetDebugLogging``)."""

    def __init__(self, fmu, instance_name="secure_caev", log_categories=(), model_description=None):
        fmu = str(fmu)
        self.model_description = md = model_description or read_model_description(fmu)
        self.log_categories = check_categories(md, log_categories)
        self.last_failure = None
        self._unzipdir = extract(fmu, tempfile.mkdtemp(prefix="secure_caev_"))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self._unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        # Kept on the instance: the FMU holds these pointers until fmi2FreeInstance.
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            self.slave.instantiate(callbacks=self._callbacks, loggingOn=False)
            self._set_categories()
        except Exception:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            raise

    def _set_categories(self):
        self.slave.setDebugLogging(False, [])        # every category off ...
        if self.log_categories:                      # ... then the chosen ones on
            self.slave.setDebugLogging(True, list(self.log_categories))

    def reset(self):
        """fmi2Reset (back to the state after instantiation), the log categories kept."""
        self.slave.reset()
        self._set_categories()

    def _log(self, _env, instance, status, category, message):
        text = (message or b"").decode("utf-8", "replace").replace("%%", "%")
        if status >= DISCARD:
            self.last_failure = text
        level = LEVELS[status] if 0 <= status < len(LEVELS) else logging.ERROR
        LOGGER.log(level, "%s [%s]: %s", (instance or b"").decode("utf-8", "replace"),
                   (category or b"").decode("utf-8", "replace"), text)

    def close(self):
        slave, self.slave = self.slave, None
        if slave is not None:
            try:
                slave.freeInstance()
            finally:
                shutil.rmtree(self._unzipdir, ignore_errors=True)
