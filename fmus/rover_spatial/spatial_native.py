"""The compiled internal steps of the spatial rover (spatial_substeps.c) and how they are
found.

The build (cosim/build.py) compiles ``spatial_substeps.c`` into ``spatial_substeps.so``
next to this module (inside the FMU at ``resources/rover_spatial/`` on linux64, in the
source tree in place). It calls MuJoCo through function pointers of the libmujoco the
mujoco package has loaded, and reaches mjData's arrays through the addresses of the
Python bindings' numpy views of them. Where the library is missing or cannot be loaded,
the internal steps run in Python; the two agree bit for bit
(tests/test_rover_spatial.py), so which one ran changes the speed, never the numbers.
"""
import ctypes
import struct
from pathlib import Path

import mujoco

from rover_spatial.wheel_load import LOAD_SIZE, SOIL_LAW_SIZE

#: The compiled internal steps, next to this module.
LIBRARY = Path(__file__).with_name("spatial_substeps.so")
#: Wheels, load values per wheel, results (spatial_substeps.c: WHEELS, LOAD_VALUES, out).
WHEELS = 6
LOAD_VALUES = LOAD_SIZE + 4 + SOIL_LAW_SIZE + 6
RESULTS = 3 + WHEELS
#: Mount points (spatial_substeps.c MOUNTS; spatial_multibody.MOUNTS).
MOUNTS = 4

_STEP = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)
_OBJECT_VELOCITY = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                                    ctypes.c_int, ctypes.POINTER(ctypes.c_double),
                                    ctypes.c_int)
_DOUBLES = ctypes.POINTER(ctypes.c_double)


class NativeCore(ctypes.Structure):
    """Mirror of the C struct ``NativeCore`` in spatial_substeps.c."""
    _fields_ = [("step1", ctypes.c_void_p), ("step2", ctypes.c_void_p),
                ("object_velocity", ctypes.c_void_p),
                ("model", ctypes.c_void_p), ("data", ctypes.c_void_p),
                ("body_type", ctypes.c_int),
                ("xpos", _DOUBLES), ("xmat", _DOUBLES), ("qvel", _DOUBLES),
                ("xfrc", _DOUBLES), ("qfrc", _DOUBLES),
                ("wheel", ctypes.c_long * WHEELS), ("dof", ctypes.c_long * WHEELS),
                ("kp", ctypes.c_double), ("ki", ctypes.c_double),
                ("torque_max", ctypes.c_double), ("inertia", ctypes.c_double)]


def mujoco_library():
    """The libmujoco of the mujoco package (ctypes.CDLL: the library the bindings loaded,
    found beside them), or None where it is not found."""
    folder = Path(mujoco.__file__).parent
    for path in sorted(folder.glob("libmujoco.so*")):
        try:
            return ctypes.CDLL(str(path))
        except OSError:
            continue
    return None


def _address(array):
    return ctypes.cast(array.ctypes.data, _DOUBLES)


class NativeSubsteps:
    """The compiled loop bound to one rover's MuJoCo model and data.

    Parameters
    ----------
    function : ctypes function
        ``spatial_substeps`` of LIBRARY (fmi_support.load_compiled).
    library : ctypes.CDLL
        libmujoco (mujoco_library).
    model, data : mujoco.MjModel, mujoco.MjData
        The rover's (their arrays must not be reallocated while this is bound: MuJoCo
        never does).
    wheels, dofs : sequence of int
        The wheels' body ids and their hinges' dof addresses.
    controller : drive.WheelSpeedPI
        One of the motors (they share their gains).
    """

    def __init__(self, function, library, model, data, wheels, dofs, controller):
        core = NativeCore()
        core.step1 = ctypes.cast(library.mj_step1, ctypes.c_void_p).value
        core.step2 = ctypes.cast(library.mj_step2, ctypes.c_void_p).value
        core.object_velocity = ctypes.cast(library.mj_objectVelocity, ctypes.c_void_p).value
        core.model, core.data = model._address, data._address
        core.body_type = int(mujoco.mjtObj.mjOBJ_BODY)
        self._arrays = (data.xpos, data.xmat, data.qvel, data.xfrc_applied, data.qfrc_applied)
        for name, array in zip(("xpos", "xmat", "qvel", "xfrc", "qfrc"), self._arrays):
            if not (array.flags.c_contiguous and array.dtype == "float64"):
                raise ValueError(f"mjData.{name} is not a C-contiguous float64 array")
            setattr(core, name, _address(array))
        core.wheel[:] = list(wheels)
        core.dof[:] = list(dofs)
        core.kp, core.ki = controller.kp, controller.ki
        core.torque_max, core.inertia = controller.torque_max, controller.inertia
        self._core = core
        self._core_ref = ctypes.byref(core)
        #: The libmujoco whose functions the compiled steps call.
        self.library = library
        self._keep = (model, data)
        self._loads = (ctypes.c_double * (WHEELS * LOAD_VALUES))()
        self._refs = (ctypes.c_double * WHEELS)()
        self._integrals = (ctypes.c_double * WHEELS)()
        self._out = (ctypes.c_double * RESULTS)()
        self._pack_loads = struct.Struct(f"{WHEELS * LOAD_VALUES}d").pack_into
        self._function = function
        function.argtypes = (ctypes.POINTER(NativeCore), _DOUBLES, _DOUBLES, _DOUBLES,
                             ctypes.c_double, ctypes.c_long, _DOUBLES)

    @property
    def core(self):
        """The C struct NativeCore of this rover (the compiled step's too)."""
        return self._core

    def run(self, loads, omega_refs, integrals, dt, n):
        """The results of :meth:`SpatialRover._python_substeps`; ``integrals`` (the
        motors' integrals, a list) is updated in place."""
        self._pack_loads(self._loads, 0, *(v for load in loads for v in load))
        self._refs[:] = omega_refs
        self._integrals[:] = integrals
        self._function(self._core_ref, self._loads, self._refs, self._integrals, dt, n,
                       self._out)
        integrals[:] = self._integrals[:]
        return list(self._out)


class StepContext(ctypes.Structure):
    """Mirror of the C struct ``StepContext`` in spatial_substeps.c."""
    _fields_ = [("core", ctypes.POINTER(NativeCore)),
                ("get_state", ctypes.c_void_p), ("set_state", ctypes.c_void_p),
                ("kinematics", ctypes.c_void_p), ("com_pos", ctypes.c_void_p),
                ("com_vel", ctypes.c_void_p), ("state_spec", ctypes.c_int),
                ("snapshot", _DOUBLES), ("timestep", _DOUBLES), ("qpos", _DOUBLES),
                ("subtree_com", _DOUBLES), ("nq", ctypes.c_long), ("nv", ctypes.c_long),
                ("chassis", ctypes.c_long), ("carrier", ctypes.c_long * WHEELS),
                ("wheel_qpos", ctypes.c_long * WHEELS), ("rocker_qpos", ctypes.c_long * 2),
                ("h_max", ctypes.c_double), ("dt_max", ctypes.c_double),
                ("min_step", ctypes.c_double), ("wheel_mass", ctypes.c_double),
                ("radius", ctypes.c_double), ("speed_limit", ctypes.c_double),
                ("heading_gain", ctypes.c_double), ("track", ctypes.c_double),
                ("mount", ctypes.c_double * (3 * MOUNTS)),
                ("speed_loop", ctypes.c_long), ("loop_kp", ctypes.c_double),
                ("loop_ki", ctypes.c_double), ("loop_slip_max", ctypes.c_double),
                ("loop_integral", ctypes.c_double),
                ("integral", ctypes.c_double * WHEELS)]


#: The bytes of mjModel searched for its opt.timestep (timestep_address): the struct's
#: size fields and mjOption come first, and the struct is far longer than this.
MODEL_SEARCH = 4096


def timestep_address(model):
    """The address of ``model``'s opt.timestep in MuJoCo's mjModel, or None where it is
    not found: the Python bindings give no address of mjOption, so it is searched for
    among the first MODEL_SEARCH bytes of mjModel as the one double that takes two probe
    values set through the bindings, which must then read back the value written there.
    The model's timestep is restored."""
    saved = model.opt.timestep
    base = model._address
    hits = None
    try:
        for probe in (1.2345678901234567e-4, 7.654321098765432e-3):
            model.opt.timestep = probe
            raw = ctypes.string_at(base, MODEL_SEARCH)
            found = {k for k in range(0, MODEL_SEARCH - 7, 8)
                     if struct.unpack_from("d", raw, k)[0] == probe}
            hits = found if hits is None else hits & found
        if len(hits) != 1:
            return None
        address = base + hits.pop()
        ctypes.c_double.from_address(address).value = 2.5e-3
        if model.opt.timestep != 2.5e-3:
            return None
        return address
    finally:
        model.opt.timestep = saved
