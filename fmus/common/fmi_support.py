"""FMI layer shared by the project's FMUs: variable registration with units and
bounds, input and parameter checking, and error reporting.

Every FMU package ships its own copy of this module (``<package>/fmi_support.py`` is a
symlink to ``fmus/common/fmi_support.py`` in the source tree and a real file inside
the FMU), so that FMUs built from different versions never share it in one process
(pythonfmu puts every FMU's resources folder on ``sys.path``).

Error reporting. pythonfmu 0.7.0 turns any Python exception into fmi2Fatal and
releases the Python instance, after which further calls on that instance are
unsafe. This module therefore never lets an exception escape an FMI call: it logs the
message with the status it deserves (error, discard, warning) and returns normally.
The FMU's binary is a small status shim (``fmus/common/status_shim.c``) in front of
pythonfmu's binary: it returns the worst status logged during a call as that call's
status, so a logged error becomes fmi2Error, with the message in the host's log.

Used without FMI (tests, the in-process coupling of ``cosim.direct``) the same checks
raise :class:`FmuError`, and a discarded step makes ``do_step`` return False.

Fast Real access. After exitInitializationMode the model attaches a mirror of its Real
variables to its instance in the status shim (``lunarFastAttach``), which then answers
fmi2GetReal and fmi2SetReal of inputs from it without calling Python (the shim's header
"Fast Real access" has the rules). This class keeps the mirror exact: it reads the inputs
the shim has set before it runs (:meth:`_pull`) and writes back every value a call
changes (:meth:`_push`); the shared flags say when outputs are stale (``_stale``).

Compiled step. A model whose step is a compiled function of its inputs offers it
(:meth:`LunarSlave.native_step`); the shim then runs the steps it may without Python
(the shim's header, "Compiled step": finite inputs within their bounds, a finite positive
step, the model in no error state and ready, :meth:`LunarSlave.native_ready`), and hands
every other step to :meth:`do_step`, which does it or reports why it cannot. The outputs
the shim computed are read back before Python next uses them (:meth:`_pull`).
"""
import base64
import ctypes
import hashlib
import json
import math
import os
import struct
import sys
import traceback
from abc import abstractmethod
from operator import itemgetter
from pathlib import Path

from pythonfmu import DefaultExperiment, Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Integer, Real


#: The DefaultExperiment of every FMU: the system's default case (rough mare at 200 m/h,
#: 2 m of run-in and the 10 m section: 216 s at the commanded speed, 221 s to cover the
#: analysis window, cosim.ssp.cases.nominal_stop_time) at the communication step the
#: SSP archive declares (cosim/ssp/, docs/interoperability.md).
SYSTEM_STOP_TIME = 221.0
SYSTEM_STEP = 0.000625


#: Flags shared with the status shim (status_shim.c: FAST_ENABLED, FAST_DIRTY, FAST_STALE,
#: FAST_NATIVE, FAST_AHEAD): the shim may answer; it has set inputs since the model last
#: read them; outputs must be recomputed before they are read; the shim may run the
#: model's compiled step; it has, and its outputs are newer than the model's.
ENABLED, DIRTY, STALE, NATIVE, AHEAD = range(5)
#: What the shim may do with a value reference (status_shim.c: KIND_*): read it; set it
#: (an input); setting it makes the outputs stale (an input of a model with feedthrough).
KIND_READ, KIND_WRITE, KIND_FEED = 1, 2, 4
#: The environment variable that turns the fast Real access off when it is "0" (every
#: fmi2GetReal and fmi2SetReal then goes through pythonfmu into Python, as without it).
FAST_SWITCH = "LUNAR_FMU_FAST_ACCESS"
#: The shim's Directional function type (status_shim.c, fmi2GetDirectionalDerivative):
#: (unknowns, nUnknown, knowns, nKnown, seed, result) -> fmi2Status.
DIRECTIONAL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                               ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                               ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double))


#: The Python sources of each FMU resources folder this process has loaded an instance
#: from: {resolved folder: {path relative to it: SHA-256}}, recorded at the first
#: instance (remember_sources). A host may delete an extraction once its instance is
#: freed and extract the FMU again for the next load (fmpy's simulate_fmu, PyFMI): the
#: modules imported from the first are then known by what they were.
LOADED_SOURCES = {}


def _digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def remember_sources(resources):
    """Record the Python sources of the resources folder ``resources`` in LOADED_SOURCES
    (once per folder)."""
    resources = Path(resources).resolve()
    if resources not in LOADED_SOURCES:
        LOADED_SOURCES[resources] = {p.relative_to(resources).as_posix(): _digest(p)
                                     for p in resources.rglob("*.py")}


def _source_was(file):
    """The SHA-256 that the module file ``file`` had when its resources folder was loaded
    (remember_sources), or None where it was not in such a folder."""
    for folder, digests in LOADED_SOURCES.items():
        if folder in file.parents:
            return digests.get(file.relative_to(folder).as_posix())
    return None


def foreign_modules(resources, names):
    """The modules of the top-level ``names`` (an FMU's script module and its package) that
    the FMU carries in its ``resources`` folder, but that this process imported from
    elsewhere with another source, as paths relative to that folder
    (["wheel_soil/bekker.py"]).

    An FMU imports its modules by name, so a process that imported a module of that name
    before (a source tree, another build of the FMU) has the FMU run that module. One of
    the same source is harmless, and one the FMU does not carry is not one it imports;
    this finds the others. A module whose file is gone is compared by the source it had
    when its folder was loaded (LOADED_SOURCES: an earlier extraction of the same FMU
    that the host has deleted, issue 26); gone from elsewhere, it is another source.
    """
    resources = Path(resources).resolve()
    found = []
    for name, module in list(sys.modules.items()):
        file = getattr(module, "__file__", None)
        if name.partition(".")[0] not in names or file is None:
            continue
        file = Path(file).resolve()
        if resources in file.parents:
            continue
        relative = Path(*name.split("."))
        relative = relative / "__init__.py" if file.name == "__init__.py" else \
            relative.with_suffix(".py")
        own = resources / relative
        if not own.is_file():  # not one of the FMU's modules
            continue
        try:
            same = own.read_bytes() == file.read_bytes()
        except OSError:  # its file is gone: the source it had, where it is known
            same = _source_was(file) == _digest(own)
        if not same:
            found.append(relative.as_posix())
    return sorted(found)


class FmuError(Exception):
    """An FMI call failed with fmi2Error; the message names the cause."""


class DiscardStep(Exception):
    """Raised by ``step`` when the step cannot be completed (fmi2Discard)."""


class NativeStep:
    """A model's compiled step, for the shim (:meth:`LunarSlave.native_step`).

    Parameters
    ----------
    function : ctypes function
        ``int f(void* context, const double* in, double* out, double h)``: fills the
        results ``out`` from the inputs ``in`` over a step of ``h`` [s]; returns 0 when it
        did the step, anything else when the Python step must do it (which then reports
        why it cannot), without having changed anything.
    context : ctypes object
        What the function's first argument points to: the model's constants, and the
        state the function advances, if any; held here while registered.
    inputs : sequence of str
        The variables whose values ``in`` holds, in order.
    results : int
        The number of results the function writes.
    written : sequence of (int, str)
        (index into the inputs then the results, output it is written to).
    pull, push : callable or None
        For a function with a state: ``pull()`` reads it from the context into the model
        (before the model next runs in Python after compiled steps), ``push()`` writes the
        model's into the context (after each step the model runs itself).
    """

    def __init__(self, function, context, inputs, results, written, pull=None, push=None):
        self.function = function
        self.context = context
        self.inputs = tuple(inputs)
        self.results = results
        self.written = tuple(written)
        self.pull = pull
        self.push = push


def _number(value, missing=""):
    """A bound or value as text: integers plainly, reals in %g."""
    if value is None:
        return missing
    return str(value) if isinstance(value, int) else f"{value:g}"


def load_compiled(path, symbol, restype, required=None):
    """A C function of a package's compiled library: the compiled twin of a Python hot
    path, built next to its module by cosim/build.py (linux64), called through ctypes.

    Parameters
    ----------
    path : pathlib.Path
        The shared library.
    symbol : str
        The function's name.
    restype : ctypes type or None
        Its return type (None: void).
    required : bool or None
        True: a library that cannot be loaded is a ValueError naming it; False: do not
        load it (return None); None: None where it cannot be loaded.

    Returns
    -------
    ctypes function or None
        Without argument types: the caller passes ctypes objects of the C types.
    """
    if required is False:
        return None
    try:
        function = getattr(ctypes.CDLL(str(path)), symbol)
    except (OSError, AttributeError):
        if required:
            raise ValueError(f"the compiled library {path} cannot be loaded (build it: "
                             "python -m cosim.build)") from None
        return None
    function.restype = restype
    return function


#: The key of a bytes value in a serialized FMU state (LunarSlave._fmu_state_to_bytes).
BYTES_KEY = "base64 bytes"


def _bytes_to_json(value):
    """json.dumps' default: a bytes value as {BYTES_KEY: its base64}."""
    if isinstance(value, bytes):
        return {BYTES_KEY: base64.b64encode(value).decode("ascii")}
    raise TypeError(f"an FMU state holds a {type(value).__name__}, which JSON cannot hold")


def _bytes_from_json(mapping):
    """json.loads' object_hook: :func:`_bytes_to_json` undone."""
    if len(mapping) == 1 and BYTES_KEY in mapping:
        return base64.b64decode(mapping[BYTES_KEY])
    return mapping


def _layout(refs):
    """struct.Struct reading the doubles at the value references ``refs`` (ascending)
    from an array of doubles indexed by value reference (the others are skipped)."""
    parts, at = ["="], 0
    for ref in refs:
        if ref > at:
            parts.append(f"{8 * (ref - at)}x")
        parts.append("d")
        at = ref + 1
    return struct.Struct("".join(parts))


def _runs(refs):
    """[(struct.Struct, byte offset, first, end)]: the contiguous runs of the value
    references ``refs`` (ascending), each writing values[first:end] at its offset of an
    array of doubles (pack_into writes a skip as zeros, so each run is packed alone)."""
    runs, first = [], 0
    for k in range(1, len(refs) + 1):
        if k == len(refs) or refs[k] != refs[k - 1] + 1:
            runs.append((struct.Struct(f"={k - first}d"), 8 * refs[first], first, k))
            first = k
    return runs


def _picker(names):
    """values -> tuple of values[n] for n in names, as one C-level itemgetter where there
    are two names or more."""
    if len(names) < 2:
        return lambda values: tuple(values[n] for n in names)
    return itemgetter(*names)


def _reader(names):
    """values -> [values[n] for n in names] (the list pythonfmu's binary expects)."""
    pick = _picker(names)
    return lambda values: list(pick(values))


class LunarSlave(Fmi2Slave):
    """Base class of the project's FMUs.

    Subclasses register variables with :meth:`parameter`, :meth:`input` and
    :meth:`output` in ``__init__``, build their model in :meth:`setup` and advance
    it in :meth:`step`. Values are read and written as ``self[name]``.
    """

    #: Set to True in a subclass that implements get_state/set_state.
    can_handle_state = False
    #: Written to the model description by pythonfmu (a class attribute is what it reads).
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=SYSTEM_STOP_TIME,
                                           step_size=SYSTEM_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = {}
        self.meta = {}
        self._names_by_ref = []  # value reference -> name
        self._names_cache = {}  # (kind, value references) -> (names, reader)
        self._real_refs = set()
        self._int_refs = set()
        self._inputs = []
        self._outputs = []
        self._parameters = []
        self._fixed_refs = set()  # value references of the fixed parameters
        self._output_refs = set()
        self._feedthrough = False  # some output depends directly on an input
        self._failure = None
        self._initializing = False
        self._initialized = False  # exitInitializationMode has run
        self._flags = (ctypes.c_int * 5)()  # ENABLED ... AHEAD; the shim's once attached
        self._mirror = None  # the shim's Real values by value reference, once attached
        self._all_reals = self._input_view = self._output_view = None  # views (_view) of it
        self._shim_log = None  # the shim's lunarFastLog, once attached
        self._shim_native = None  # the shim's lunarFastNative, once attached
        self._native = None  # the NativeStep registered with the shim
        self._builds = 0  # how many times the model has been built (setup or a restore)
        self._registered = None  # the build (_builds) whose compiled step the shim has
        self._directional = None  # the DIRECTIONAL callback registered with the shim
        self._built_from = None  # the parameter values the model was built from
        self._bounded_inputs = None  # (input, min, max) of the bounded ones, at the first check
        self._input_values = None  # values -> tuple of the inputs' values, at the first check
        self._warned = set()
        # pythonfmu's binary passes a logger handle; in-process users do not.
        self.in_fmi = "logger" in kwargs

    # -- registration -------------------------------------------------------
    def _register(self, name, start, kind, causality, variability, unit, description,
                  minimum, maximum):
        if not description:
            raise ValueError(f"variable {name!r} needs a description")
        self._values[name] = kind(start)
        self.meta[name] = {"unit": unit, "min": minimum, "max": maximum}
        cls = Integer if kind is int else Real
        (self._int_refs if kind is int else self._real_refs).add(len(self._names_by_ref))
        self._names_by_ref.append(name)

        def getter(name=name):
            return self._values[name]

        def setter(value, name=name, kind=kind):
            self._values[name] = kind(value)

        self.register_variable(
            cls(name, causality=causality, variability=variability,
                description=description, getter=getter, setter=setter),
            nested=False)

    def parameter(self, name, start, unit="", description="", min=None, max=None,
                  kind=float, tunable=False):
        """Register a parameter (fixed unless ``tunable``)."""
        variability = Fmi2Variability.tunable if tunable else Fmi2Variability.fixed
        if not tunable:
            self._fixed_refs.add(len(self._names_by_ref))
        self._register(name, start, kind, Fmi2Causality.parameter, variability, unit,
                       description, min, max)
        self._parameters.append(name)

    def input(self, name, start, unit="", description="", min=None, max=None):
        """Register a continuous Real input."""
        self._register(name, start, float, Fmi2Causality.input,
                       Fmi2Variability.continuous, unit, description, min, max)
        self._inputs.append(name)

    def output(self, name, unit="", description="", min=None, max=None, start=0.0,
               depends=()):
        """Register a continuous Real output.

        ``depends`` names the inputs the output depends on directly: the model
        description lists them as its dependencies (ModelStructure), and after one of
        them is set the output follows it at the next get (:meth:`feedthrough`), without
        a step. An output that depends on no input (a state, a value of the last step)
        changes only in doStep.
        """
        unknown = [n for n in depends if n not in self._inputs]
        if unknown:
            raise ValueError(f"output {name!r} depends on {unknown}, which are not inputs "
                             "registered before it")
        self._output_refs.add(len(self._names_by_ref))
        self._register(name, start, float, Fmi2Causality.output,
                       Fmi2Variability.continuous, unit, description, min, max)
        self.meta[name]["depends"] = tuple(depends)
        self._feedthrough = self._feedthrough or bool(depends)
        self._outputs.append(name)

    # -- fast value access for the FMI layer (pythonfmu calls these) -----------------
    def _names(self, refs, allowed, kind):
        """(names, reader) of ``refs``, reader(values) being the list of their values;
        logs an error and returns None for a wrong reference. (A master asks for the
        same references at every step: the answer is cached.)"""
        key = (kind, tuple(refs))
        entry = self._names_cache.get(key)
        if entry is not None:
            return entry
        if allowed.issuperset(refs):
            names = [self._names_by_ref[r] for r in refs]
            entry = self._names_cache[key] = (names, _reader(names))
            return entry
        self.log(f"value references {sorted(set(refs) - allowed)} are not {kind} variables",
                 Fmi2Status.error)
        return None

    def get_real(self, vrs):
        self._pull()
        if self._stale:
            self._refresh_outputs()
        entry = self._names(vrs, self._real_refs, "Real")
        return [0.0] * len(vrs) if entry is None else entry[1](self._values)

    def get_integer(self, vrs):
        self._pull()
        if self._stale:
            self._refresh_outputs()
        entry = self._names(vrs, self._int_refs, "Integer")
        return [0] * len(vrs) if entry is None else entry[1](self._values)

    def set_real(self, vrs, new):
        self._pull()  # the values pushed back below include those the shim holds
        entry = self._names(vrs, self._real_refs, "Real")
        if entry is not None and self._settable(vrs, entry[0]):
            self._values.update(zip(entry[0], new))
            self._stale = True
            self._push(self._all_reals)

    def set_integer(self, vrs, new):
        entry = self._names(vrs, self._int_refs, "Integer")
        if entry is not None and self._settable(vrs, entry[0]):
            self._values.update(zip(entry[0], new))
            self._stale = True

    def _settable(self, vrs, names):
        """False, with an error logged, when the call sets an output (FMI 2.0: outputs
        are calculated, initial="calculated", and cannot be set) or a fixed parameter
        after initialization (FMI 2.0: fixed parameters may be set only before
        exitInitializationMode); the call then sets nothing."""
        if self._output_refs.isdisjoint(vrs) and (
                not self._initialized or self._fixed_refs.isdisjoint(vrs)):
            return True
        outputs = [n for r, n in zip(vrs, names) if r in self._output_refs]
        if outputs:
            message = (f"output{'s' if len(outputs) > 1 else ''} "
                       f"{', '.join(repr(n) for n in outputs)} cannot be set: the model "
                       "calculates its outputs (FMI 2.0: fmi2Set* sets inputs and "
                       "parameters); nothing was set")
        else:
            fixed = [n for r, n in zip(vrs, names) if r in self._fixed_refs]
            message = (f"fixed parameter{'s' if len(fixed) > 1 else ''} "
                       f"{', '.join(repr(n) for n in fixed)} cannot be set after "
                       "initialization (the model was built from the values at "
                       "exitInitializationMode; set it before, or instantiate anew); "
                       "nothing was set")
        if self.in_fmi:
            self.log(message, Fmi2Status.error)
            return False
        raise FmuError(message)

    # -- the shim's mirror of the Real variables (fast Real access) ---------------
    @property
    def _stale(self):
        """Outputs must be recomputed from inputs set since the last step or get."""
        return bool(self._flags[STALE])

    @_stale.setter
    def _stale(self, value):
        self._flags[STALE] = value

    def _shim_path(self):
        """The FMU's binary (the status shim) that loaded this model: beside the
        instance's resources folder (the one pythonfmu passes; not the folder of the
        model's module, which may be a copy imported earlier from elsewhere)."""
        platform, suffix = ("win64", ".dll") if os.name == "nt" else ("linux64", ".so")
        return (Path(self.resources).parent / "binaries" / platform
                / f"{type(self).__name__}{suffix}")

    def _shim_functions(self, *names):
        """The functions ``names`` of the status shim that loaded this model
        (_shim_path), or None where it has not got them (another binary, a copy of the
        model loaded from elsewhere)."""
        try:
            shim = ctypes.CDLL(str(self._shim_path()))
            return [getattr(shim, name) for name in names]
        except (OSError, AttributeError, KeyError, TypeError):
            return None

    def _kinds(self, inputs):
        """What the shim may do with each value reference (KIND_* bits), as bytes;
        ``inputs``: the inputs' value references."""
        written = KIND_READ | KIND_WRITE | (KIND_FEED if self._feedthrough else 0)
        return bytes(0 if ref not in self._real_refs else written if ref in inputs
                     else KIND_READ for ref in range(len(self._names_by_ref)))

    def _attach(self):
        """Attach a mirror of the Real variables to this instance in the shim (once per
        model); without a shim that offers it (another binary, a copy loaded from
        elsewhere, FAST_SWITCH "0") the model goes on without one."""
        if not self.in_fmi or self._mirror is not None or os.environ.get(FAST_SWITCH) == "0":
            return
        functions = self._shim_functions("lunarFastAttach", "lunarFastLog", "lunarFastNative")
        if functions is None:
            return
        attach, shim_log, native = functions
        n = len(self._names_by_ref)
        inputs = sorted(map(self._names_by_ref.index, self._inputs))
        values, flags = ctypes.POINTER(ctypes.c_double)(), ctypes.POINTER(ctypes.c_int)()
        attach.restype = shim_log.restype = native.restype = ctypes.c_int
        shim_log.argtypes = (ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
        # do_step and this model for the shim's fmi2DoStep: the class's function (not a
        # bound method, which would be made anew at each access) and the model, both
        # borrowed (pythonfmu holds the model while the shim may call it)
        if not attach(ctypes.c_size_t(n), self._kinds(inputs), ctypes.py_object(type(self).do_step),
                      ctypes.py_object(self), ctypes.byref(values), ctypes.byref(flags)):
            return
        self._shim_log, self._shim_native = shim_log, native
        shared = (ctypes.c_int * 5).from_address(ctypes.addressof(flags.contents))
        shared[STALE] = self._flags[STALE]
        self._flags = shared
        self._mirror = (ctypes.c_double * max(n, 1)).from_address(
            ctypes.addressof(values.contents))
        self._all_reals = self._view(sorted(self._real_refs))
        self._output_view = self._view(sorted(map(self._names_by_ref.index, self._outputs)))
        self._input_view = self._view(inputs)

    def _view(self, refs):
        """(names, values -> tuple of theirs, layout reading them, runs writing them:
        _layout, _runs) of the Real value references ``refs`` (ascending)."""
        names = [self._names_by_ref[r] for r in refs]
        return names, _picker(names), _layout(refs), _runs(refs)

    def _enable(self):
        """The shim may answer in stepping mode only: in initialization mode every set
        makes the outputs stale and every get rebuilds the model (_refresh_outputs).
        In stepping mode it gets the model's compiled step (:meth:`native_step`) for the
        model as it is now built: anew after each build, none in an error state; a
        restored FMU state of the same build keeps the one registered (its state goes
        to it in :meth:`_arm`), which makes fmi2SetFMUstate 20 to 40 times cheaper
        (benchmarks/bench_fmi_calls.py)."""
        self._flags[ENABLED] = enabled = self._initialized and not self._initializing
        if enabled and self._shim_native is not None:
            if self._failure is not None:
                self._registered = None
                self._register_native(None)
            elif self._registered != self._builds:
                self._register_native(self.native_step())
                self._registered = self._builds
        self._arm()

    def _register_native(self, native):
        """Register the compiled step ``native`` (a NativeStep or None) with the shim."""
        self._pull()  # what the one registered before has computed
        self._native = None
        if native is None:
            self._shim_native(None, None, ctypes.c_size_t(0), None, ctypes.c_size_t(0),
                              ctypes.c_size_t(0), None, None, None, None)
            return
        index = self._names_by_ref.index
        refs = [index(name) for name in native.inputs]
        written = [(k, index(name)) for k, name in native.written]
        bounds = [self.meta[name] for name in self._names_by_ref]
        low = [-math.inf if m["min"] is None else float(m["min"]) for m in bounds]
        high = [math.inf if m["max"] is None else float(m["max"]) for m in bounds]
        n = len(self._names_by_ref)
        if self._shim_native(
                ctypes.cast(native.function, ctypes.c_void_p), ctypes.byref(native.context),
                ctypes.c_size_t(len(refs)), (ctypes.c_uint * max(len(refs), 1))(*refs),
                ctypes.c_size_t(native.results), ctypes.c_size_t(len(written)),
                (ctypes.c_uint * max(len(written), 1))(*(k for k, _ in written)),
                (ctypes.c_uint * max(len(written), 1))(*(r for _, r in written)),
                (ctypes.c_double * max(n, 1))(*low), (ctypes.c_double * max(n, 1))(*high)):
            self._native = native

    def _arm(self):
        """Let the shim run the compiled step from now on when one is registered, the
        model is in no error state and ready for it (:meth:`native_ready`); give it the
        model's state."""
        native = self._native
        self._flags[NATIVE] = (native is not None and self._failure is None
                               and self.native_ready())
        if native is not None and native.push is not None:
            native.push()

    def _pull(self):
        """Read the inputs the shim has set since the model last read them, and the
        outputs of the compiled steps it has run since."""
        flags = self._flags
        if flags[DIRTY]:
            flags[DIRTY] = 0
            names, _, layout, _ = self._input_view
            self._values.update(zip(names, layout.unpack_from(self._mirror)))
        if flags[AHEAD]:
            flags[AHEAD] = 0
            names, _, layout, _ = self._output_view
            self._values.update(zip(names, layout.unpack_from(self._mirror)))
            if self._native is not None and self._native.pull is not None:
                self._native.pull()

    def _push(self, view):
        """Write the values of a view (:meth:`_view`) into the shim's mirror."""
        if self._mirror is not None:
            _, read, _, runs = view
            values = read(self._values)
            for pack, offset, first, end in runs:
                pack.pack_into(self._mirror, offset, *values[first:end])

    def __getitem__(self, name):
        return self._values[name]

    def __setitem__(self, name, value):
        self._values[name] = value

    # -- checks -------------------------------------------------------------
    def _check_range(self, name, what):
        value = self._values[name]
        meta = self.meta[name]
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{what} '{name}' = {value} is not a finite number")
        lo, hi = meta["min"], meta["max"]
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            unit = f" {meta['unit']}" if meta["unit"] not in ("", "1") else ""
            raise ValueError(f"{what} '{name}' = {_number(value)}{unit} is out of range: "
                             f"valid range is [{_number(lo, '-inf')}, {_number(hi, 'inf')}]"
                             f"{unit}")

    def check_parameters(self):
        """Check every parameter for finiteness and bounds."""
        for name in self._parameters:
            self._check_range(name, "parameter")

    def check_inputs(self):
        """Check every input for finiteness and bounds (the detailed check, with its
        message, runs only when the fast test over all inputs fails)."""
        values = self._values
        if self._bounded_inputs is None:
            self._bounded_inputs = [
                (n, -math.inf if m["min"] is None else m["min"],
                 math.inf if m["max"] is None else m["max"])
                for n, m in ((n, self.meta[n]) for n in self._inputs)
                if m["min"] is not None or m["max"] is not None]
            self._input_values = _picker(self._inputs)
        # a sum of finite values is finite unless it overflows (then the detailed check passes)
        ok = math.isfinite(sum(self._input_values(values)))
        for name, lo, hi in self._bounded_inputs if ok else ():
            if not lo <= values[name] <= hi:
                ok = False
                break
        if not ok:
            for name in self._inputs:
                self._check_range(name, "input")

    # -- reporting ----------------------------------------------------------
    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        """pythonfmu's log; once the mirror is attached the message goes to the host
        through the shim at once (lunarFastLog): the shim's fmi2DoStep does not pass
        through pythonfmu's bridge, which forwards the queued messages after each call."""
        super().log(msg, status, category, debug)
        if self._shim_log is not None:
            message = self.log_queue[-1]
            if self._shim_log(int(message.status), message.category.encode(),
                              message.msg.encode("utf-8", "replace")):
                self.log_queue.pop()

    def warn(self, message):
        """Log a warning once per distinct message (the call returns fmi2Warning)."""
        if message not in self._warned:
            self._warned.add(message)
            self.log(message, Fmi2Status.warning)

    def _fail(self, message):
        self._flags[NATIVE] = 0  # every step reports the error state from now on
        if self._failure is None:
            self._failure = message
        if self.in_fmi:
            self.log(message, Fmi2Status.error)
        else:
            raise FmuError(message)

    def _guard(self, action, *args):
        """Run ``action(*args)``; map its exceptions to FMI statuses. Returns the
        do_step result: True (done) or False (discarded)."""
        if self._failure is not None:
            self._fail(f"instance is in the error state since an earlier call: {self._failure}")
            return True
        try:
            action(*args)
        except DiscardStep as exc:
            message = f"step discarded: {exc}"
            if not self.in_fmi:
                self._failure = message
                return False
            self.log(message, Fmi2Status.discard)
            return False
        except (ValueError, ArithmeticError) as exc:
            self._fail(str(exc))
        except Exception as exc:  # a bug: report it as an error with the traceback
            self._fail(f"internal error {type(exc).__name__}: {exc}\n{traceback.format_exc()}")
        return True

    # -- FMI entry points -----------------------------------------------------
    def enter_initialization_mode(self):
        self._initializing = True
        self._stale = True
        self._offer_directional()
        if self.in_fmi:
            remember_sources(self.resources)
            foreign = foreign_modules(self.resources,
                                      {type(self).__module__, __name__.partition(".")[0]})
            if foreign:
                self.warn(f"this process imported {', '.join(foreign)} before this FMU, "
                          "from outside its resources and unlike the FMU's own copy: the FMU "
                          "runs those modules (Python imports a module once per process); "
                          "load it in a process that has not imported them")

    def _initialize(self):
        self.check_parameters()
        self._built_from = None
        self._builds += 1
        self.setup()
        self._built_from = self._parameter_values()

    def _refresh_outputs(self):
        """Bring the outputs up to date with what was set since the last get or step.

        In initialization mode, outputs follow the parameters and inputs set so far
        (the model description lists them as initial unknowns): the setup is rerun. A
        failure there is not reported; it is reported by exitInitializationMode, which
        runs the same checks. After it, the outputs that depend directly on inputs are
        recomputed (:meth:`feedthrough`); inputs the model cannot evaluate are an error
        of this get."""
        if self._failure is not None:
            return
        if self._initializing:
            self._stale = False
            try:
                self._initialize()
            except Exception:  # reported at exitInitializationMode
                pass
        elif self._initialized and self._feedthrough:
            self._stale = False
            self._guard(self._feed)
            self._push(self._output_view)

    def _feed(self):
        self.check_inputs()
        self.feedthrough()

    def exit_initialization_mode(self):
        self._initializing = False
        self._initialized = True
        self._stale = False
        self._guard(self._initialize)
        self._attach()
        self._push(self._all_reals)
        self._enable()

    # -- directional derivatives (fmi2GetDirectionalDerivative) ---------------
    #: Relative step of the central differences of directional_derivative: each input
    #: moves by about DIFFERENCE_STEP (1 + |its value|) in its unit.
    DIFFERENCE_STEP = 1e-6

    def partials(self):
        """{(output, input): d output / d input} of the partial derivatives the model
        computes itself at the current communication point (in the variables' units);
        the default: none. directional_derivative uses them in place of differences."""
        return {}

    def directional_derivative(self, unknowns, knowns, seed):
        """The outputs' increments for the inputs' increments ``seed``: dv_unknown =
        J dv_known, J = d(outputs ``unknowns``) / d(inputs ``knowns``) at the current
        communication point (FMI 2.0, fmi2GetDirectionalDerivative, section 2.1.9).

        J is the outputs' direct dependence on the inputs, the feedthrough of
        :meth:`feedthrough` (in initialization mode, of the setup the outputs then follow:
        a host computes its coupling's Jacobian there, as PyFMI's Master does) (the model
        description's dependencies): an output that
        depends on no input (a state, the value of the last step; every output of a
        model without feedthrough) has none, 0. Its entries are the model's own where
        :meth:`partials` gives them for every unknown; the rest is a central difference
        of the feedthrough along the seed's other components, (y(u + e d) - y(u - e d))
        / (2 e), with e so that no input moves by more than DIFFERENCE_STEP (1 + |u_j|)
        (an error of order e^2). The model is left as it was: its inputs, outputs and
        state bit for bit.

        Parameters
        ----------
        unknowns : list of str
            Outputs.
        knowns : list of str
            Inputs.
        seed : list of float
            Increments of the knowns [their units].

        Returns
        -------
        list of float
            Increments of the unknowns [their units].

        References
        ----------
        Modelica Association, Functional Mock-up Interface 2.0.4, section 2.1.9
        (partial derivatives); Nocedal and Wright, Numerical Optimization, 2nd ed.,
        section 8.1 (central differences).
        """
        wrong = [n for n in unknowns if n not in self._outputs]
        if wrong:
            raise ValueError(f"unknowns {wrong} are not outputs: the directional derivatives "
                             "are those of outputs")
        wrong = [n for n in knowns if n not in self._inputs]
        if wrong:
            raise ValueError(f"knowns {wrong} are not inputs: the directional derivatives "
                             "are with respect to inputs")
        bad = [v for v in seed if not math.isfinite(v)]
        if bad:
            raise ValueError(f"seed values {bad} are not finite numbers")
        if self._failure is not None:
            raise ValueError(f"instance is in the error state since an earlier call: "
                             f"{self._failure}")
        if not (self._initialized or self._initializing):
            raise ValueError("the directional derivatives are available from "
                             "enterInitializationMode")
        self._pull()
        if self._stale:
            self._refresh_outputs()
        if not self._feedthrough:
            return [0.0] * len(unknowns)
        own = self.partials()
        result = [0.0] * len(unknowns)
        rest = list(seed)
        for j, known in enumerate(knowns):
            if all((u, known) in own for u in unknowns):
                for i, unknown in enumerate(unknowns):
                    result[i] += own[(unknown, known)] * seed[j]
                rest[j] = 0.0
        if any(rest):
            for i, value in enumerate(self._difference(unknowns, knowns, rest)):
                result[i] += value
        return result

    def _difference(self, unknowns, knowns, direction):
        """Central difference of the outputs ``unknowns`` along ``direction`` of the
        inputs ``knowns`` (directional_derivative); the model restored after it."""
        values = self._values
        saved = dict(values)
        base = [values[k] for k in knowns]
        e = min(self.DIFFERENCE_STEP * (1.0 + abs(u)) / abs(d)
                for u, d in zip(base, direction) if d != 0.0)
        evaluate = self._initialize if self._initializing else self.feedthrough
        ends = []
        try:
            for sign in (1.0, -1.0):
                for k, u, d in zip(knowns, base, direction):
                    values[k] = u + sign * e * d
                evaluate()
                ends.append([values[u] for u in unknowns])
        finally:  # the model at its inputs again, then every value as it was
            values.update(saved)
            evaluate()
            values.update(saved)
        return [(p - m) / (2.0 * e) for p, m in zip(*ends)]

    def _offer_directional(self):
        """Register directional_derivative with the shim (fmi2GetDirectionalDerivative) at
        enterInitializationMode, once per model; without a shim that offers it, the call
        stays an error."""
        if not self.in_fmi or self._directional is not None:
            return
        functions = self._shim_functions("lunarDirectional")
        if functions is None:
            return
        (register,) = functions
        register.argtypes, register.restype = (DIRECTIONAL,), ctypes.c_int
        callback = DIRECTIONAL(self._directional_call)
        if register(callback):
            self._directional = callback  # kept alive while the shim may call it

    def _directional_call(self, unknowns, n_unknown, knowns, n_known, seed, result):
        """The shim's Directional: directional_derivative of the value references."""
        names = self._names_by_ref
        try:
            refs = [unknowns[i] for i in range(n_unknown)] + [knowns[j] for j in range(n_known)]
            outside = [r for r in refs if r >= len(names)]
            if outside:
                raise ValueError(f"value references {outside} are not variables of the model")
            values = self.directional_derivative([names[r] for r in refs[:n_unknown]],
                                                 [names[r] for r in refs[n_unknown:]],
                                                 [seed[j] for j in range(n_known)])
        except (ValueError, ArithmeticError) as exc:
            self.log(f"fmi2GetDirectionalDerivative: {exc}", Fmi2Status.error)
            return int(Fmi2Status.error)
        except Exception as exc:  # a bug: an error with the traceback, never a crash
            self.log(f"fmi2GetDirectionalDerivative: internal error {type(exc).__name__}: "
                     f"{exc}\n{traceback.format_exc()}", Fmi2Status.error)
            return int(Fmi2Status.error)
        for i, value in enumerate(values):
            result[i] = value
        return int(Fmi2Status.ok)

    def do_step(self, current_time, step_size):
        self._pull()
        done = self._guard(self._advance, current_time, step_size)
        self._push(self._output_view)
        self._arm()
        return done

    def _advance(self, current_time, step_size):
        if not (math.isfinite(step_size) and step_size > 0.0):
            raise ValueError(f"communication step size {step_size} s is out of range: "
                             "must be a finite number > 0")
        self.check_inputs()
        self._stale = False  # the step computes the outputs from the inputs set
        self.step(current_time, step_size)

    def setup(self):
        """Build the model from the parameters (:meth:`build`); compute the initial
        outputs."""
        self.build()

    def feedthrough(self):
        """Recompute the outputs registered with ``depends`` from the inputs as they
        are now (their values at the current communication point); the FMUs that have
        such outputs implement it."""
        raise NotImplementedError(f"{type(self).__name__} declares outputs that depend on "
                                  "inputs but no feedthrough")

    def native_step(self):
        """The model's step as a compiled function of its inputs (a NativeStep), which
        the shim may run in place of :meth:`step` (module docstring, "Compiled step"), or
        None (the default): every step runs in Python. Asked for in stepping mode, for
        the model as it is built then; the function must compute what :meth:`step` does,
        bit for bit, or decline the step."""
        return None

    def native_ready(self):
        """True when the compiled step may stand for :meth:`step` in the model's present
        state (asked after each Python step); the default: always."""
        return True

    @abstractmethod
    def step(self, t, h):
        """Advance the model from t to t + h [s]."""

    # -- FMU state (used only where can_handle_state is True) -------------------
    def build(self):
        """Build the model from the parameters (without computing outputs); what a
        state restored into another instance needs (:meth:`_set_fmu_state`)."""

    def get_state(self):
        """Hidden model state as a dict of JSON values and bytes (for getFMUstate; the
        bytes go into a serialized state as base64, :meth:`_fmu_state_to_bytes`); the
        model built from the parameters is not part of it (:meth:`build`)."""
        return {}

    def set_state(self, state):
        """Restore the hidden model state saved by :meth:`get_state`."""

    def _parameter_values(self):
        return [self._values[n] for n in self._parameters]

    def _get_fmu_state(self):
        """The FMU state: every variable, the FMI-layer flags, the parameter values the
        model was built from and the model's hidden state (None before the model is
        built). pythonfmu serializes it as JSON (Python's float repr: exact)."""
        self._pull()
        state = {"values": dict(self._values), "failure": self._failure,
                 "flags": [self._initializing, self._initialized, self._stale],
                 "built_from": self._built_from, "model": None}
        if self._built_from is not None:
            try:
                state["model"] = self.get_state()
            except ValueError as exc:
                self._fail(str(exc))
        return state

    @staticmethod
    def _fmu_state_to_bytes(state):
        """pythonfmu's fmi2SerializeFMUstate: the state as JSON, its bytes values (a
        model's arrays, kept as bytes in the state a host holds) in base64."""
        return json.dumps(state, default=_bytes_to_json).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data):
        """pythonfmu's fmi2DeSerializeFMUstate: :meth:`_fmu_state_to_bytes` undone."""
        return json.loads(data.decode("utf-8"), object_hook=_bytes_from_json)

    def _set_fmu_state(self, state):
        self._failure = None  # restoring a state is how a host recovers from an error
        self._flags[DIRTY] = self._flags[AHEAD] = 0  # the state's values replace the shim's
        self._guard(self._restore, state)
        self._push(self._all_reals)
        self._enable()

    def _restore(self, state):
        """Restore a state of :meth:`_get_fmu_state`, also one saved by another
        instance: the model is rebuilt when it was built from other parameters."""
        self._values.update(state["values"])
        self._initializing, self._initialized, self._stale = state["flags"]
        built_from = state["built_from"]
        if built_from is not None:
            if self._built_from != built_from:
                self._built_from = None
                self._builds += 1
                self.build()
                self._built_from = self._parameter_values()
            self.set_state(state["model"])
        self._failure = state["failure"]
