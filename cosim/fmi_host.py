"""A thin host for one FMI 2.0 co-simulation instance on fmpy's FMU2Slave.

It resolves variable names to value references once, groups set/get calls by type,
and keeps the instance's log messages (so a failing call can be reported with the
FMU's own words). Used by the master and the tests.
"""
import hashlib
import os
import shutil
import sys
import tempfile
import time
from ctypes import byref
from functools import lru_cache
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, defaultCallbacks, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")


def exit_without_teardown(code):
    """Leave the process with exit status ``code`` after flushing stdout and stderr,
    without the C-level exit handlers.

    Why: in a process that has run the pythonfmu FMUs, the exit handlers intermittently
    abort with a heap corruption ("corrupted double-linked list", SIGABRT, exit status
    134) after pythonfmu's static objects are torn down behind the finalized interpreter
    (cf. NTNU-IHB/PythonFMU issue 228); measured on this machine in 2 to 4 % of the
    exits of a short co-simulation through the FMUs, both before and after the compiled
    hot paths, never with the in-process coupling. The backtrace ends in libgfortran's
    finalizer, which finds the damaged heap. A command whose results are written and
    closed loses nothing by skipping that teardown; a script that checks its exit status
    would otherwise see a failure in a few percent of good runs.

    Parameters
    ----------
    code : int
        Exit status.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)

#: Log messages by instance name. fmpy's logger proxy (which formats the variadic
#: message) holds one Python logger per process, so a single logger dispatches by the
#: instance name the FMU passes.
_LOGS = {}


def _dispatch_log(env, name, status, category, message):
    text = f"[{STATUS_NAMES[status]}] {message.decode('utf-8', 'replace')}"
    _LOGS.setdefault(name.decode("utf-8", "replace"), []).append(text)


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch_log)


#: Where FMUs are extracted: one folder per FMU file content (its SHA-256), shared by
#: every process and kept between runs, so that loading an FMU leaves nothing in the
#: temporary folder and extracts it once.
UNPACK_DIR = Path(__file__).resolve().parent.parent / "build" / "unpacked"
#: An extracted FMU not used for this long is removed when another is extracted [s].
UNPACK_KEEP = 7 * 86400.0


@lru_cache(maxsize=None)
def unpacked(fmu_path):
    """(model description, unzip directory) of an FMU, extracted once per content.

    The directory is ``UNPACK_DIR/<SHA-256 of the file>``: extracted beside it under a
    temporary name and renamed into place (a process that finds it there uses it), its
    modification time marking the last use. The cache key is the path; callers pass the
    path of a built FMU, which cosim.build replaces atomically when it rebuilds.
    """
    fmu_path = str(fmu_path)
    digest = hashlib.sha256(Path(fmu_path).read_bytes()).hexdigest()
    folder = UNPACK_DIR / digest
    if folder.is_dir():
        os.utime(folder)
    else:
        UNPACK_DIR.mkdir(parents=True, exist_ok=True)
        partial = Path(tempfile.mkdtemp(prefix=f".{digest[:16]}-", dir=UNPACK_DIR))
        try:
            extract(fmu_path, partial)
            os.rename(partial, folder)
        except OSError:
            shutil.rmtree(partial, ignore_errors=True)
            if not folder.is_dir():  # else another process extracted it first
                raise
        _remove_unused(folder)
    return read_model_description(fmu_path), str(folder)


def _remove_unused(current):
    """Remove the extracted FMUs (and leftover partial extractions) of UNPACK_DIR not
    used for UNPACK_KEEP seconds, except ``current``."""
    limit = time.time() - UNPACK_KEEP
    for path in UNPACK_DIR.iterdir():
        try:
            if path != current and path.stat().st_mtime < limit:
                shutil.rmtree(path, ignore_errors=True)
        except FileNotFoundError:  # removed by another process meanwhile
            pass


class FmuCallError(RuntimeError):
    """An FMI call returned a status worse than warning."""

    def __init__(self, instance, call, status, messages):
        self.instance = instance
        self.call = call
        self.status = status
        self.messages = list(messages)
        log = "; ".join(self.messages) or "no log message"
        super().__init__(f"{instance}: {call} returned fmi2{STATUS_NAMES[status].capitalize()}"
                         f" ({log})")


class FmuInstance:
    """One instantiated co-simulation FMU.

    Parameters
    ----------
    fmu_path : path-like
        The .fmu file.
    instance_name : str
        Instance name passed to fmi2Instantiate and used in messages; the log of the
        latest instance of that name is ``messages``.
    logging : bool
        loggingOn of fmi2Instantiate (warnings and errors are logged regardless).
    """

    def __init__(self, fmu_path, instance_name, logging=False):
        md, unzipdir = unpacked(fmu_path)
        self.name = instance_name
        self.model_description = md
        self.variables = {v.name: v for v in md.modelVariables}
        self.messages = _LOGS[instance_name] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = _LOGGER
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(self._callbacks))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging)
        self._alive = True

    def _call(self, call, *args):
        first = len(self.messages)
        try:
            return getattr(self.fmu, call)(*args)
        except FMICallException as exc:
            raise FmuCallError(self.name, call, exc.status, self.messages[first:]) from None

    def refs(self, names):
        """Value references of ``names``; ValueError naming an unknown variable."""
        try:
            return [self.variables[n].valueReference for n in names]
        except KeyError as exc:
            raise ValueError(f"{self.name} has no variable {exc.args[0]!r}") from None

    def set(self, values):
        """Set {name: value}, Reals and Integers grouped into one call each."""
        reals = {n: v for n, v in values.items() if self.variables_type(n) == "Real"}
        ints = {n: v for n, v in values.items() if self.variables_type(n) == "Integer"}
        if reals:
            self._call("setReal", self.refs(reals), [float(v) for v in reals.values()])
        if ints:
            self._call("setInteger", self.refs(ints), [int(v) for v in ints.values()])

    def variables_type(self, name):
        """FMI type name ("Real", "Integer", ...) of a variable."""
        self.refs([name])
        return self.variables[name].type

    def get_real(self, refs):
        return self._call("getReal", refs)

    def set_real(self, refs, values):
        self._call("setReal", refs, values)

    def get(self, names):
        """Values of ``names`` (Reals and Integers)."""
        out = {}
        reals = [n for n in names if self.variables_type(n) == "Real"]
        ints = [n for n in names if self.variables_type(n) == "Integer"]
        if reals:
            out.update(zip(reals, self._call("getReal", self.refs(reals))))
        if ints:
            out.update(zip(ints, self._call("getInteger", self.refs(ints))))
        return [out[n] for n in names]

    def initialize(self, parameters=None, start_time=0.0):
        """setupExperiment, set ``parameters``, enter and exit initialization mode."""
        self.enter_initialization(parameters, start_time)
        self.exit_initialization()

    def enter_initialization(self, parameters=None, start_time=0.0):
        """setupExperiment, set ``parameters`` and enter initialization mode."""
        self._call("setupExperiment", None, start_time)
        self._call("enterInitializationMode")
        if parameters:
            self.set(parameters)

    def exit_initialization(self):
        self._call("exitInitializationMode")

    def step(self, t, h):
        self._call("doStep", t, h)

    def close(self):
        """terminate (if possible) and free the instance; safe to call twice."""
        if not self._alive:
            return
        self._alive = False
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()
