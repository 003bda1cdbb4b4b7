"""The compiled wheel-soil evaluation (wheel_soil_core.c) and how it is found.

The build (cosim/build.py) compiles ``wheel_soil_core.c`` into ``wheel_soil_core.so``
next to this module: inside the FMU at ``resources/wheel_soil/`` (linux64), in the
source tree in place. Where the library is missing or cannot be loaded (another
platform, a source tree that was never built),
:class:`~wheel_soil.contact.WheelSoilModel` evaluates in Python; the two agree bit for
bit (tests/test_wheel_soil_native.py), so which one ran changes the speed, never the
numbers.
"""
import ctypes
import struct
from pathlib import Path

#: The compiled evaluation, next to this module.
LIBRARY = Path(__file__).with_name("wheel_soil_core.so")
#: Fields of the C struct Core, in order (all doubles but ``bulldozing``).
CORE_FIELDS = ("radius", "rim_radius", "pitch", "vane_width", "vane_rows",
               "wedge_ratio", "damping", "v_min", "kp", "along_ground", "cohesive_passive",
               "capacity_ratio", "exponent_base", "exponent_growth", "interface_K",
               "sinkage_slip", "slip_max", "memory", "k0", "Au", "own_depth", "own_travel",
               "lead_x", "lead_depth", "lead_pressure", "spacing",
               "kc", "kphi", "c", "K", "gamma", "mu_m", "width", "ground_from_x")
BULLDOZING_FIELDS = ("tan_phi", "cohesive", "frictional", "l0_ratio", "end_gamma", "end_c")
#: Number of results: the fields of ContactForces.
OUT_SIZE = 36
#: Number of state values an evaluation takes (contact.STATE).
STATE_SIZE = 12


class Core(ctypes.Structure):
    """Mirror of the C struct ``Core`` in wheel_soil_core.c."""
    _fields_ = ([(name, ctypes.c_double) for name in CORE_FIELDS]
                + [("bulldozing", ctypes.c_long)]
                + [(name, ctypes.c_double) for name in BULLDOZING_FIELDS]
                + [("element_count", ctypes.c_long),
                   ("elements", ctypes.POINTER(ctypes.c_double)),
                   ("nodes", ctypes.c_long),
                   ("trace_index", ctypes.POINTER(ctypes.c_long)),
                   ("trace_depth", ctypes.POINTER(ctypes.c_double)),
                   ("trace_pressure", ctypes.POINTER(ctypes.c_double))])


class NativeEvaluation:
    """The compiled evaluation bound to one model's constants.

    Parameters
    ----------
    function : ctypes function
        ``wheel_soil_evaluate`` of LIBRARY (fmi_support.load_compiled), called with
        ctypes objects of its C types: (Core*, double*, double*), returning int.
    values : dict
        {field: value} for every name of CORE_FIELDS [SI units, as in WheelSoilModel],
        and ``elements``: the tread elements (geometry.tread), (shift, half-angle,
        weight) triples. The trace (soil_memory.Trace) is attached by
        :meth:`attach_trace`.
    bulldozing : BulldozingTerms or None
        The bulldozing terms, None when bulldozing is left out.
    """

    def __init__(self, function, values, bulldozing):
        core = Core(**{name: float(values[name]) for name in CORE_FIELDS})
        flat = [float(x) for element in values["elements"] for x in element]
        self._elements = (ctypes.c_double * len(flat))(*flat)
        core.element_count = len(values["elements"])
        core.elements = self._elements
        core.bulldozing = bulldozing is not None
        if bulldozing is not None:
            for name in BULLDOZING_FIELDS:
                setattr(core, name, getattr(bulldozing, name))
        self._core = ctypes.byref(core)
        self._keep = core
        self._state = (ctypes.c_double * STATE_SIZE)()
        self._out = (ctypes.c_double * OUT_SIZE)()
        self._function = function
        # the buffers are read and written through struct (exact: native doubles), which
        # costs less per step than ctypes' element-wise slice access
        self._pack_state = struct.Struct(f"{STATE_SIZE}d").pack_into
        self._unpack_out = struct.Struct(f"{OUT_SIZE}d").unpack_from

    @property
    def core(self):
        """The C struct Core of this model's constants (the compiled step's context)."""
        return self._keep

    def attach_trace(self, trace):
        """Let the compiled step read and write ``trace`` (a soil_memory.Trace, whose
        ctypes arrays it shares; held here)."""
        core = self._keep
        core.spacing = trace.spacing
        core.nodes = trace.nodes
        core.trace_index = trace.index
        core.trace_depth = trace.depth
        core.trace_pressure = trace.pressure
        self._trace = trace

    def evaluate(self, state):
        """The OUT_SIZE results for state (contact.STATE: z, vx, vz, omega, angle,
        ground height, slope, sinkage_slip, rut depth and pressure, own depth and
        travel).

        Returns
        -------
        status : int
            0, or 1 when the sinkage reaches the wheel radius.
        out : tuple of OUT_SIZE floats
            The fields of ContactForces (with status 1, only the sinkage, index 15).
        """
        self._pack_state(self._state, 0, *state)
        status = self._function(self._core, self._state, self._out)
        return status, self._unpack_out(self._out)
