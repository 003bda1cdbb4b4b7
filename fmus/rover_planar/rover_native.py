"""The compiled internal-step loop (rover_substeps.c) and how it is found.

The build (cosim/build.py) compiles ``rover_substeps.c`` into ``rover_substeps.so`` next
to this module: inside the FMU at ``resources/rover_planar/`` (linux64), in the source
tree in place. Where the library is missing or cannot be loaded (another platform, a
source tree that was never built), :class:`~rover_planar.multibody.PlanarRover` runs the
same loop in Python; the two agree bit for bit (tests/test_rover_planar_native.py), so
which one ran changes the speed, never the numbers.
"""
import ctypes
import struct
from pathlib import Path

from pymunk._chipmunk_cffi import ffi, lib

from rover_planar.mounts import MOUNTS
from rover_planar.wheel_load import LOAD_SIZE, SOIL_LAW_SIZE

#: The compiled loop, next to this module.
LIBRARY = Path(__file__).with_name("rover_substeps.so")
#: Chipmunk functions the loop calls, in the order of Core's fields.
CHIPMUNK_FUNCTIONS = ("cpSpaceStep", "cpBodyGetPosition", "cpBodyGetVelocity",
                      "cpBodyGetAngle", "cpBodyGetAngularVelocity", "cpBodySetForce",
                      "cpBodySetTorque")
#: Length of the loop's output: 6 summary values, 6 state values of 6 bodies, and the
#: 3 bound figures (PlanarRover.bound_figures).
OUT_SIZE = 6 + 6 * 6 + 3
#: Load values per wheel: the 15 of the load and its Jacobian, the expansion point (4),
#: the soil's law (rover_substeps.c STATION_SIZE).
STATION_SIZE = LOAD_SIZE + 4 + SOIL_LAW_SIZE


class Core(ctypes.Structure):
    """Mirror of the C struct ``Core`` in rover_substeps.c."""
    _fields_ = ([(name, ctypes.c_void_p) for name in CHIPMUNK_FUNCTIONS]
                + [("space", ctypes.c_void_p), ("body", ctypes.c_void_p * 6)]
                + [(name, ctypes.c_double) for name in ("kp", "ki", "torque_max", "inertia")]
                + [("joint_body", (ctypes.c_long * 2) * 5),
                   ("joint_anchor", (ctypes.c_double * 4) * 5)])


class RoverStep(ctypes.Structure):
    """Mirror of the C struct ``RoverStep`` in rover_substeps.c: the context of the FMU's
    compiled step (``rover_step``), with the rover's state between steps."""
    _fields_ = ([("core", ctypes.POINTER(Core))]
                + [(name, ctypes.c_void_p)
                   for name in ("set_angle", "set_position", "set_velocity", "set_spin")]
                + [("pin_impulse", ctypes.c_void_p * 5), ("gear_impulse", ctypes.c_void_p),
                   ("space_dt", ctypes.c_void_p)]
                + [(name, ctypes.c_double)
                   for name in ("h_max", "dt_max", "min_step", "wheel_mass", "radius",
                                "speed_limit", "accel_limit", "gap_limit")]
                + [("speed_loop", ctypes.c_long)]
                + [(name, ctypes.c_double)
                   for name in ("loop_kp", "loop_ki", "loop_slip_max", "loop_integral")]
                + [("integral", ctypes.c_double * 3), ("state", ctypes.c_double * 36),
                   ("mount", ctypes.c_double * (2 * MOUNTS)),
                   ("space_iterations", ctypes.c_void_p), ("short_step", ctypes.c_double),
                   ("iterations", ctypes.c_long), ("short_iterations", ctypes.c_long)])


#: Chipmunk functions the compiled step calls to put the bodies back (RoverStep's setters).
RESTORE_FUNCTIONS = ("cpBodySetAngle", "cpBodySetPosition", "cpBodySetVelocity",
                     "cpBodySetAngularVelocity")


def _address(cdata):
    return int(ffi.cast("uintptr_t", cdata))


class NativeSubsteps:
    """The compiled loop bound to one pymunk space.

    Parameters
    ----------
    function : ctypes function
        ``rover_substeps`` of LIBRARY (fmi_support.load_compiled), called with ctypes
        objects of its C types: (Core*, double*, double*, double, double, long,
        double*), returning nothing.
    space_ptr : cffi cdata
        The space's ``cpSpace*`` (pymunk ``Space._space``).
    body_ptrs : sequence of 6 cffi cdata
        ``cpBody*`` of chassis, rocker, bogie, wheel 1, wheel 2, wheel 3. Only their
        addresses are kept: the caller owns the space and the bodies and must outlive
        this object (PlanarRover does; holding the cdata here would change the order
        in which pymunk frees them).
    motor : rover_planar.drive.WheelSpeedPI
        The settings shared by the three wheel motors (kp, ki, torque_max, inertia).
    joints : sequence of 5 tuples
        The pin joints as (body a, body b, (anchor x, z) on a, (anchor x, z) on b), body
        indices in the order of ``body_ptrs`` (PlanarRover's joint index).
    """

    def __init__(self, function, space_ptr, body_ptrs, motor, joints):
        core = Core(*(_address(ffi.addressof(lib, name)) for name in CHIPMUNK_FUNCTIONS))
        core.space = _address(space_ptr)
        core.body[:] = [_address(b) for b in body_ptrs]
        core.kp, core.ki = motor.kp, motor.ki
        core.torque_max, core.inertia = motor.torque_max, motor.inertia
        for j, (a, b, anchor_a, anchor_b) in enumerate(joints):
            core.joint_body[j][:] = (a, b)
            core.joint_anchor[j][:] = anchor_a + anchor_b
        self._core = core
        self._core_ref = ctypes.byref(core)
        self._function = function
        self._loads = (ctypes.c_double * (3 * STATION_SIZE))()
        self._integral = (ctypes.c_double * 3)()
        self._out = (ctypes.c_double * OUT_SIZE)()
        # the buffers are read and written through struct (exact: native doubles), which
        # costs less per step than ctypes' element-wise slice access
        self._pack_loads = struct.Struct(f"{3 * STATION_SIZE}d").pack_into
        self._pack_integral = struct.Struct("3d").pack_into
        self._unpack_integral = struct.Struct("3d").unpack_from
        self._unpack_out = struct.Struct(f"{OUT_SIZE}d").unpack_from

    def step_context(self, impulses, constants):
        """A RoverStep on this loop's Core (kept alive by it).

        Parameters
        ----------
        impulses : sequence of 8 cffi cdata
            ``double*`` of the five pin joints' accumulated impulses, the gear joint's and
            the space's last step, then ``int*`` of the space's solver iterations
            (PlanarRover.compiled_step).
        constants : dict
            {field: value} of RoverStep's constants (h_max ... short_iterations).
        """
        context = RoverStep(ctypes.pointer(self._core),
                            *(_address(ffi.addressof(lib, name)) for name in RESTORE_FUNCTIONS))
        context.pin_impulse[:] = [_address(p) for p in impulses[:5]]
        context.gear_impulse, context.space_dt, context.space_iterations = (
            _address(p) for p in impulses[5:])
        for name, value in constants.items():
            if name == "mount":
                context.mount[:] = value
            else:
                setattr(context, name, value)
        return context

    def run(self, loads, integrals, omega_ref, dt, n):
        """Run n internal steps.

        Parameters
        ----------
        loads : sequence of 3 sequences of STATION_SIZE floats
            As in PlanarRover.advance.
        integrals : list of 3 floats
            The motors' integrals [N.m]; updated in place.
        omega_ref : float
            Spin-rate reference of every motor [rad/s].
        dt : float
            Internal step [s].
        n : int
            Number of internal steps.

        Returns
        -------
        tuple of 45 floats
            Chassis vz at the start and the end [m/s], peak internal-step acceleration
            [m/s2], sums of the three drive torques [N.m], (x, y, vx, vy, angle, spin)
            of the six bodies (pymunk axes and signs), then PlanarRover.bound_figures.
        """
        front, middle, rear = loads
        self._pack_loads(self._loads, 0, *front, *middle, *rear)
        self._pack_integral(self._integral, 0, *integrals)
        self._function(self._core_ref, self._loads, self._integral, ctypes.c_double(omega_ref),
                       ctypes.c_double(dt), ctypes.c_long(n), self._out)
        integrals[:] = self._unpack_integral(self._integral)
        return self._unpack_out(self._out)
