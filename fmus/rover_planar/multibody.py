"""The planar rocker-bogie multibody model in pymunk (Chipmunk2D).

Bodies: chassis, rocker, bogie and three wheels (1 front, 2 middle, 3 rear), each a
rigid body with mass and pitch inertia. Joints: pin joints (pymunk ``PivotJoint``)
chassis-rocker, rocker-bogie, rocker-wheel 1, bogie-wheel 2, bogie-wheel 3, and the
differential (pymunk ``GearJoint``) that ties the chassis pitch to the rocker's angle.
No collision shapes: the ground acts only through the wheel loads of the co-simulation
interface, applied at the wheel centres at every internal step.

Axes: pymunk's (x, y) is the rover's (x, z); pymunk angles are counter-clockwise
positive, which is nose up for the chassis and links, and backward rolling for a wheel
(the rover's wheel angle and spin are minus pymunk's).

Differential. On a rover the two rockers are joined through a differential, which
keeps the chassis pitch at the mean of the two rocker angles. A planar model of one
side needs an assumption about the other side; ``differential_ratio`` = lambda imposes
pitch = lambda * (rocker angle in the world frame):

- lambda = 1: both sides run over the same profile (the chassis pitches with the
  rockers, rocker angle relative to the chassis stays zero). This is the assumption
  under which one side carries half of the rover, and the default.
- lambda = 1/2: the other side stays on level ground (a one-sided obstacle); the
  differential's reaction on the other rocker is an external torque on this model.
Values in between are not a physical configuration of a two-sided rover but can
represent partly correlated left and right profiles.

Integration. Chipmunk's fixed step first moves every body with its current velocity,
then updates the velocities with the applied forces and solves the joints (iterative
sequential impulses, warm-started from the previous step's impulses). A load computed
from the positions before the step would make this explicit Euler, which amplifies any
undamped oscillation; the wheel loads are therefore evaluated at the height the wheel
has after the position update, z + vz dt, which makes the whole update semi-implicit
(symplectic) Euler: stable for a contact of stiffness k and damping c on a mass m while
c dt / m < 2 and k dt^2 / m < 4 - 2 c dt / m (Jury's criterion on the step's
characteristic polynomial), with m at least the wheel mass. The velocity terms of the
wheel load are explicit too: stable while |dF/dv| dt / m < 2 for the mass m of every mode
that moves a wheel centre (at least the wheel mass); the internal step is cut to that
bound, with a factor 2 to spare, whenever the wheel loads need it (:meth:`stable_step`:
on soft soil at the working point about 1.3 to 2.5 ms, on a 40 deg ramp under 100 N
0.2 ms). The soil moment's slope in the spin rate is taken implicitly together with the
motor's proportional term (the wheel's spin equation is exact for a wheel pinned at its
centre of mass; drive.WheelSpeedPI), since against the wheel's small spin inertia it is
stiff. The communication step h is split into n = ceil(h / min(dt_max, stable step))
equal internal steps.

Blow-up bounds (a stated physical bound, checked after every communication step):
any body speed above SPEED_LIMIT, any spin rate above SPEED_LIMIT / wheel radius, a
chassis vertical acceleration (internal-step value) above ACCEL_LIMIT, a joint gap above
JOINT_GAP_LIMIT, or a non-finite state raise :class:`BlowUp`.
"""
import atexit
import ctypes
import math
import weakref

import pymunk
from pymunk._chipmunk_cffi import ffi, lib

from rover_planar import rover_native
from rover_planar.fmi_support import load_compiled
from rover_planar.drive import VehicleSpeedPI, WheelSpeedPI
from rover_planar.linkage import box_pitch_inertia, two_bar_link
from rover_planar.mounts import MOUNTS, mount_accelerations
from rover_planar.rover_types import StepSummary
from rover_planar.wheel_load import (LOAD_SIZE, MIN_INTERNAL_STEP,
                                     linearized_wheel_load, stable_internal_step,
                                     substep_count, thrust_law)

#: Standard gravity [m/s2], the unit of the acceleration bound.
G0 = 9.80665
#: Speed bound [m/s]: 90 times the nominal 200 m/h and above the 4 m/s of a 5 m free
#: fall in lunar gravity; no part of this rover can reach it on any terrain.
SPEED_LIMIT = 5.0
#: Bound on the chassis vertical acceleration [m/s2]: 100 g0, about 55 times the
#: largest peak the paper reports (1.8 g on rough upland).
ACCEL_LIMIT = 100.0 * G0
#: Communication steps shorter than this [s] move no body (RoverPlanar.step): the
#: motion in them is below 1e-10 m at the rover's speeds, while Chipmunk's position
#: correction would change a velocity by a finite amount in any step, which over 1 ns or
#: less reads as an acceleration of hundreds of g (8.9 km/s2 in 1.24e-10 s, the last
#: step of a host that sums its time). Mirrored in rover_substeps.c (rover_step).
TINY_STEP = 1e-9
#: Communication steps shorter than this [s] run Chipmunk's joint solver with at least
#: SHORT_STEP_ITERATIONS iterations (PlanarRover.advance). The solver is iterative with
#: a fixed count: each step removes a fraction of the joints' velocity error, however
#: short the step, and in a step far shorter than the rover's own time scales that
#: finite change reads as a large acceleration (measured on the stand-in ground after
#: 0.5 s at 5 ms: at 10 iterations two consecutive steps of 5e-7 s discard at 1450 m/s2;
#: one step of 1e-6 s against two of 5e-7 s moves a wheel's vz by 0.38 mm/s at 30
#: iterations, by 4e-8 m/s at 100). Only a host that takes such steps (an
#: error-controlled one) sees the difference: the fixed steps of our runs and of the
#: archives are all longer. Mirrored in rover_substeps.c (rover_step).
SHORT_STEP = 1e-4
SHORT_STEP_ITERATIONS = 100
#: Before a communication step shorter than SHORT_STEP (and not shorter than TINY_STEP)
#: the joints are first settled by one step of Chipmunk's solver this long [s], with no
#: load (PlanarRover._settle_joints): it removes the joints' velocity error the step
#: before left (at the rover's 10 iterations some 7e-5 m/s after 5 ms steps on the
#: stand-in ground of the tests), which the short step would otherwise read as its own
#: acceleration, that error over its length (there 237 m/s2 in 2.8e-7 s, a discard at
#: 1330 m/s2 in 5e-8 s: steps of an error-controlled host). In it gravity moves a
#: velocity by 1.6e-12 m/s and the bodies by 1e-13 m.
#: Mirrored in rover_substeps.c (rover_step).
SETTLE_STEP = 1e-12
#: Bound on the separation of a pin joint's two anchor points [m].
JOINT_GAP_LIMIT = 0.005

WHEELS = (0, 1, 2)
BODY_NAMES = ("chassis", "rocker", "bogie", "wheel 1", "wheel 2", "wheel 3")

#: Byte offsets, in Chipmunk 7's structs (chipmunk_structs.h, 64-bit), of the state
#: that pymunk does not expose for writing: a pin joint's accumulated impulse
#: (cpPivotJoint.jAcc, 2 doubles), the gear joint's (cpGearJoint.jAcc) and the space's
#: last step (cpSpace.curr_dt, which scales the warm start of the next step). Used only
#: by PlanarRover.get_state/set_state, which check them against pymunk's read-only
#: Constraint.impulse and Space.current_time_step before relying on them.
PIVOT_JACC_OFFSET = 200
GEAR_JACC_OFFSET = 144
SPACE_DT_OFFSET = 88
#: cpSpace.iterations (an int, the struct's first field), which pymunk's
#: Space.iterations sets; the compiled step sets it in C (compiled_step checks it).
SPACE_ITERATIONS_OFFSET = 0


def solver_iterations(iterations, h):
    """Joint solver iterations per internal step in a communication step of ``h`` [s]:
    ``iterations``, at least SHORT_STEP_ITERATIONS where h < SHORT_STEP (the constant's
    comment has the measurement).

    Parameters
    ----------
    iterations : int
        The rover's setting (solver.iterations), >= 1.
    h : float
        Communication step [s], > 0.

    Returns
    -------
    int
    """
    return iterations if h >= SHORT_STEP else max(iterations, SHORT_STEP_ITERATIONS)


def _double_pointer(handle, offset):
    """``double*`` to byte ``offset`` of a Chipmunk object (cffi pointer)."""
    return ffi.cast("double *", ffi.cast("char *", handle) + offset)


def _int_pointer(handle, offset):
    """``int*`` to byte ``offset`` of a Chipmunk object (cffi pointer)."""
    return ffi.cast("int *", ffi.cast("char *", handle) + offset)


def _doubles(handle, offset, count):
    """The ``count`` doubles at byte ``offset`` of a Chipmunk object (cffi pointer)."""
    return list(_double_pointer(handle, offset)[0:count])


def _set_doubles(handle, offset, values):
    pointer = _double_pointer(handle, offset)
    for k, value in enumerate(values):
        pointer[k] = value


#: Offsets of the wheels' (x, z, vx, vz, angle, spin) in PlanarRover's body state (the
#: bodies 3, 4, 5 of BODY_NAMES).
_WHEEL_OFFSETS = tuple(6 * k for k in (3, 4, 5))
class BlowUp(RuntimeError):
    """The state left the physical bounds (see the module docstring)."""


#: The rovers alive in this process, whose spaces _empty_spaces empties at its exit.
_LIVE = weakref.WeakSet()


def _empty_spaces():
    """Take every live rover's joints and bodies out of its space, at the interpreter's
    exit while Python still runs (an atexit handler).

    pymunk frees each Chipmunk object by a finalizer of its own, and a space's
    finalizer takes its bodies out through Python callbacks. A host that keeps an FMU
    instance to its own teardown (PyFMI frees its models as the interpreter clears its
    modules) leaves them to the interpreter's last garbage collection, where those
    callbacks no longer run (CFFI: "@ffi.def_extern() was not called in the current
    subinterpreter") and the finalizers' order is arbitrary: a body's finalizer then
    took itself out of a space already freed (SIGSEGV in cpSpaceRemoveBody, at the exit
    of a PyFMI script, docs/interoperability.md). Out of the space, no finalizer touches
    another object."""
    for rover in list(_LIVE):
        rover.space.remove(*rover.pins, rover.gear, *rover.bodies)


atexit.register(_empty_spaces)


class PlanarRover:
    """One side of a rocker-bogie rover as a pymunk multibody system.

    Parameters
    ----------
    linkage : rover_planar.linkage.Linkage
        Geometry.
    masses : MassModel
        Masses and inertias.
    drive : Drive
        Speed controller settings.
    gravity : float
        Gravitational acceleration [m/s2], > 0.
    differential_ratio : float
        lambda of pitch = lambda * rocker world angle, in [0.5, 1].
    dt_max : float
        Largest internal step [s], > 0.
    iterations : int
        Joint solver iterations per internal step, >= 1.
    x_rear, z_axle : float
        Initial rear axle x and axle height [m]; the rover starts level and at rest.
    speed_control : SpeedControl or None
        Outer loop on the chassis forward speed (cascade, drive.VehicleSpeedPI); None:
        every wheel's spin reference is speed_command / wheel radius.
    mounts : sequence of (float, float)
        MOUNTS points fixed to the chassis, (x, z) in its frame [m] from its centre of
        mass, whose accelerations each step gives (StepSummary.mounts); default: all at
        the centre of mass.
    native : bool or None
        Run the internal steps by the compiled loop (:mod:`rover_planar.rover_native`):
        True requires it (ValueError where it cannot be loaded), False runs them in
        Python, None (default) uses the compiled loop where it can be loaded. The results
        are the same bit for bit; :attr:`native` tells which one runs.
    """

    def __init__(self, linkage, masses, drive, gravity, differential_ratio, dt_max,
                 iterations, x_rear, z_axle, speed_control=None, mounts=None, native=None):
        if not (math.isfinite(gravity) and gravity > 0.0):
            raise ValueError(f"gravity {gravity} m/s2 is out of range: must be > 0")
        if not 0.5 <= differential_ratio <= 1.0:
            raise ValueError(f"differential ratio {differential_ratio} is out of range: "
                             "valid range is [0.5, 1]")
        if not (math.isfinite(dt_max) and dt_max > 0.0):
            raise ValueError(f"internal step {dt_max} s is out of range: must be > 0")
        if iterations < 1:
            raise ValueError(f"solver iterations {iterations} is out of range: must be >= 1")
        self.mounts = tuple(mounts) if mounts is not None else ((0.0, 0.0),) * MOUNTS
        if len(self.mounts) != MOUNTS:
            raise ValueError(f"{len(self.mounts)} mount points: the rover has {MOUNTS}")
        self.linkage = linkage
        self.masses = masses
        self.dt_max = dt_max
        #: The joint solver's iterations per internal step (at least SHORT_STEP_ITERATIONS
        #: in communication steps shorter than SHORT_STEP).
        self.iterations = int(iterations)
        self.radius = linkage.wheel_radius
        self.controllers = [WheelSpeedPI(drive.kp, drive.ki, drive.torque_max,
                                         masses.wheel_inertia) for _ in WHEELS]
        self.speed_loop = (None if speed_control is None else
                           VehicleSpeedPI(speed_control.kp, speed_control.ki,
                                          speed_control.slip_max))
        self._build(gravity, differential_ratio, iterations, x_rear, z_axle)
        function = load_compiled(rover_native.LIBRARY, "rover_substeps", None, native)
        # (no bound method kept on the instance: a reference cycle would leave the space
        # and its bodies to the cyclic garbage collector, whose order of freeing
        # pymunk's Chipmunk objects is arbitrary)
        self._native = (None if function is None else
                        rover_native.NativeSubsteps(function, self._space_ptr, self._body_ptr,
                                                    self.controllers[0], self._joint_index))
        _LIVE.add(self)

    @property
    def native(self):
        """True when the compiled loop runs the internal steps."""
        return self._native is not None

    # -- construction ------------------------------------------------------------
    def _build(self, gravity, differential_ratio, iterations, x_rear, z_axle):
        m = self.masses
        pts = self.linkage.reference_points(x_rear, z_axle)
        pivot, bogie_pivot = pts["rocker_pivot"], pts["bogie_pivot"]
        axles = [pts["axle1"], pts["axle2"], pts["axle3"]]
        rocker_com, rocker_inertia = two_bar_link(pivot, axles[0], bogie_pivot, m.rocker_mass)
        bogie_com, bogie_inertia = two_bar_link(bogie_pivot, axles[1], axles[2], m.bogie_mass)
        chassis_com = (pivot[0] + m.chassis_cg_x, pivot[1] + m.chassis_cg_height)
        chassis_inertia = box_pitch_inertia(m.chassis_mass, m.chassis_length, m.chassis_height)

        space = pymunk.Space()
        space.gravity = (0.0, -gravity)
        space.iterations = int(iterations)

        def body(mass, inertia, com):
            b = pymunk.Body(mass, inertia)
            b.position = com
            space.add(b)
            return b

        self.chassis = body(m.chassis_mass, chassis_inertia, chassis_com)
        self.rocker = body(m.rocker_mass, rocker_inertia, rocker_com)
        self.bogie = body(m.bogie_mass, bogie_inertia, bogie_com)
        self.wheels = [body(m.wheel_mass, m.wheel_inertia, axle) for axle in axles]
        carriers = [self.rocker, self.bogie, self.bogie]
        pins = [(self.chassis, self.rocker, pivot), (self.rocker, self.bogie, bogie_pivot)]
        pins += [(carriers[i], self.wheels[i], axles[i]) for i in WHEELS]
        self.bodies = [self.chassis, self.rocker, self.bogie] + self.wheels
        self._joint_index = []
        self.pins = []
        for a, b, point in pins:
            anchor_a, anchor_b = a.world_to_local(point), b.world_to_local(point)
            self.pins.append(pymunk.PivotJoint(a, b, anchor_a, anchor_b))
            space.add(self.pins[-1])
            self._joint_index.append((self.bodies.index(a), self.bodies.index(b),
                                      tuple(anchor_a), tuple(anchor_b)))
        # GearJoint(a, b, phase, ratio) holds ratio * angle_b - angle_a = phase
        self.gear = pymunk.GearJoint(self.chassis, self.rocker, 0.0, differential_ratio)
        space.add(self.gear)
        self.space = space
        # Raw Chipmunk handles for the per-step code: pymunk's properties build a Vec2d
        # per access and Space.step adds Python bookkeeping (body checks, post-step
        # callbacks) that this model does not use; together they cost more than the
        # physics. Every mass and inertia was checked > 0 above (MassModel, two_bar_link,
        # box_pitch_inertia), which is all Space.step's body check asserts.
        self._space_ptr = space._space
        self._body_ptr = [b._body for b in self.bodies]
        self._wheel_ptr = self._body_ptr[3:]
        self._carrier_ptr = (self.rocker._body, self.bogie._body)
        self._carrier_index = (0, 1, 1)
        self._state = self._read_state()

    # -- integration ---------------------------------------------------------------
    def advance(self, h, loads, speed_command):
        """Integrate one communication step.

        Parameters
        ----------
        h : float
            Communication step [s], > 0.
        loads : sequence of 3 tuples
            Per wheel (front, middle, rear): the 15 load values (force, moment and their
            Jacobian in the contract's order, see
            :func:`~rover_planar.wheel_load.linearized_wheel_load`), then the wheel
            state they were evaluated at, the expansion point: z0 [m], vx0, vz0 [m/s],
            omega0 [rad/s] (forward rolling). Applied through
            :func:`~rover_planar.wheel_load.linearized_wheel_load` about that point
            (docs/architecture.md: the point travels with the Jacobian, so the
            expansion is right whether the load was evaluated at this step's start
            state, as in a Gauss-Seidel master, or one step earlier, as in a Jacobi
            one), the moment's slope in the spin rate implicitly
            (:meth:`~rover_planar.drive.WheelSpeedPI.step`).
        speed_command : float
            Commanded forward speed [m/s]. Each motor's reference for the wheel's spin
            rate relative to its link is u / wheel radius, u = speed_command without
            the outer speed loop, else the loop's rim speed from the chassis forward
            speed at the start of the step, held over the step (a digital speed
            controller sampled at the communication points).

        Returns
        -------
        StepSummary

        Raises
        ------
        BlowUp
            The state left the physical bounds; the model must not be stepped again.
        """
        n = substep_count(h, min(self.dt_max, self.stable_step(loads)))
        dt = h / n
        self.space.iterations = solver_iterations(self.iterations, h)
        if h < SHORT_STEP:
            self._settle_joints()
        self._hold_warm_start(dt)
        if self.speed_loop is None:
            omega_ref = speed_command / self.radius
        else:  # sampled at the communication point, held over the step
            omega_ref = self.speed_loop.rim_speed(speed_command, self._state[2],
                                                  h) / self.radius
        if self._native is None:
            out = self._python_substeps(loads, omega_ref, dt, n)
        else:
            out = self._native_substeps(loads, omega_ref, dt, n)
        vc_start, vc, peak, sum_front, sum_middle, sum_rear = out[:6]
        before, self._state = self._state, out[6:42]
        summary = StepSummary(az_mean=(vc - vc_start) / h, az_peak=peak,
                              torque_mean=[sum_front / n, sum_middle / n, sum_rear / n],
                              mounts=mount_accelerations(before[:6], self._state[:6], h,
                                                         self.mounts))
        self._check_bounds(summary, *out[42:45])
        return summary

    def _settle_joints(self):
        """One step of SETTLE_STEP without load: the bodies' velocities onto the joints'
        (the solver at the short steps' iterations), before a communication step shorter
        than SHORT_STEP, so that the step's accelerations are those in it. The state it
        leaves is the step's start (its accelerations, the mount points' included, are
        measured from it)."""
        lib.cpSpaceStep(self._space_ptr, SETTLE_STEP)
        self._state = self._read_state()

    def _hold_warm_start(self, dt):
        """Never scale the joint solver's warm start up: where the last internal step
        was shorter than ``dt`` [s], its accumulated impulses start this one as they
        are.

        Chipmunk warm-starts each step with the last step's accumulated impulses times
        dt / dt_last (cpSpaceStep: dt_coef). The impulses that hold the joints against
        the loads scale with the step, those of its position correction do not (a bias
        velocity of the joint error times -ln(errorBias), whatever the step): after a
        step of 1e-5 s the next 2 ms step started from 200 times that correction, and
        the chassis acceleration rang at 11 m/s2 (issue 26). Scaled down (a shorter step
        after a longer one) they stay as Chipmunk has them. Written where Chipmunk's
        space is laid out as :meth:`get_state` expects (cpSpace.curr_dt, checked against
        pymunk's Space.current_time_step), as the compiled step does (rover_substeps.c,
        rover_step)."""
        last = _doubles(self._space_ptr, SPACE_DT_OFFSET, 1)[0]
        if last < dt and last == self.space.current_time_step:
            _set_doubles(self._space_ptr, SPACE_DT_OFFSET, [dt])

    def _python_substeps(self, loads, omega_ref, dt, n):
        """The n internal steps of :meth:`advance` in Python; the same loop as
        rover_substeps.c (:mod:`rover_planar.rover_native`), operation for operation.

        Returns
        -------
        list of 45 floats
            Chassis vz at the start and at the end [m/s], the signed internal-step
            chassis acceleration of largest magnitude [m/s2], the sums over the internal
            steps of the front, middle and rear drive torques [N.m], (x, y, vx, vy,
            angle, spin) of every body after the step (pymunk axes and signs), then
            :meth:`bound_figures` of that state.
        """
        get_pos, get_vel = lib.cpBodyGetPosition, lib.cpBodyGetVelocity
        get_spin = lib.cpBodyGetAngularVelocity
        set_force, set_torque = lib.cpBodySetForce, lib.cpBodySetTorque
        space_step, space = lib.cpSpaceStep, self._space_ptr
        rocker, bogie = self._carrier_ptr
        chassis = self._body_ptr[0]
        # per wheel: handle, carrier slot (0 rocker, 1 bogie), controller, the 15 load
        # values, the state the soil model saw (the expansion point): z0, vx0, vz0
        # and the pymunk spin, minus the forward-rolling omega0, the soil's law and the
        # mobilisation's at the expansion point (bound methods and locals: this loop is
        # the FMU's hot path)
        stations = []
        for w, slot, ctrl, load in zip(self._wheel_ptr, self._carrier_index,
                                       self.controllers, loads):
            z0, vx0, vz0, omega0 = map(float, load[LOAD_SIZE:LOAD_SIZE + 4])
            soil = tuple(map(float, load[LOAD_SIZE + 4:]))
            stations.append((w, slot, ctrl.step, tuple(map(float, load[:LOAD_SIZE])), z0,
                             vx0, vz0, -omega0, soil, thrust_law(soil, vx0, vz0, omega0)))
        wheel_load = linearized_wheel_load
        lowest = [0.0, 0.0, 0.0]  # per wheel, the lowest dz reached in the step
        vc_start = vc = get_vel(chassis).y
        peak = 0.0
        sum_front = sum_middle = sum_rear = 0.0
        for _ in range(n):
            # the motors measure the wheel's rotation relative to their link
            link_spin = (get_spin(rocker), get_spin(bogie))
            taus = []
            for k, (w, slot, drive, load, z0, vx0, vz0, spin0, soil,
                    thrust) in enumerate(stations):
                velocity = get_vel(w)
                vz = velocity.y
                spin = get_spin(w)
                # the height the wheel has after Chipmunk's position update (the first
                # thing a step does), so that the normal load update is semi-implicit;
                # pymunk spin is minus the forward-rolling omega
                dz = get_pos(w).y + vz * dt - z0
                fx, fz, my, slope = wheel_load(load, dz, velocity.x - vx0, vz - vz0,
                                               spin0 - spin, soil, lowest[k], thrust)
                if dz < lowest[k]:
                    lowest[k] = dz
                tau, my = drive(omega_ref, link_spin[slot] - spin, my, slope, dt)
                set_force(w, (fx, fz))
                set_torque(w, -(my + tau))
                taus.append(tau)
            tau_front, tau_middle, tau_rear = taus
            # motor reactions on the links that carry them (pymunk sign: + tau)
            set_torque(rocker, tau_front)
            set_torque(bogie, tau_middle + tau_rear)
            sum_front += tau_front
            sum_middle += tau_middle
            sum_rear += tau_rear
            space_step(space, dt)
            vc_new = get_vel(chassis).y
            accel = (vc_new - vc) / dt
            if not abs(accel) <= abs(peak):
                peak = accel
            vc = vc_new
        state = self._read_state()
        return [vc_start, vc, peak, sum_front, sum_middle, sum_rear] + state \
            + self.bound_figures(state)

    def _native_substeps(self, loads, omega_ref, dt, n):
        """:meth:`_python_substeps` by the compiled loop (rover_substeps.c)."""
        integrals = [c.integral for c in self.controllers]
        out = self._native.run(loads, integrals, omega_ref, dt, n)
        for controller, integral in zip(self.controllers, integrals):
            controller.integral = integral
        return out

    def stable_step(self, loads):
        """Largest internal step for which the explicit velocity terms of the wheel loads
        ``loads`` (as in :meth:`advance`) are stable [s]: stable_internal_step with this
        rover's wheel mass."""
        return stable_internal_step(loads, self.masses.wheel_mass)

    # -- the FMU's compiled step -----------------------------------------------------
    def compiled_step(self, h_max):
        """(``rover_step`` of the compiled library, its RoverStep) where the compiled loop
        runs, else None: :meth:`advance` and RoverPlanar's outputs in C (rover_substeps.c,
        rover_step), the FMU's compiled step (RoverPlanar.native_step); it declines a
        step longer than ``h_max`` [s] and a blow-up. The context holds the rover's state
        as it is now; :meth:`pull_compiled` and :meth:`push_compiled` keep the two equal.
        None also where Chipmunk's joints are not laid out as :meth:`get_state` expects
        (the compiled step puts them back after a blow-up)."""
        if self._native is None:
            return None
        function = load_compiled(rover_native.LIBRARY, "rover_step", ctypes.c_int)
        if function is None:
            return None
        try:
            self.get_state()  # checks the layout of the impulses
        except ValueError:
            return None
        if _int_pointer(self._space_ptr, SPACE_ITERATIONS_OFFSET)[0] != self.space.iterations:
            return None  # not the layout the compiled step writes the iterations into
        impulses = ([_double_pointer(j._constraint, PIVOT_JACC_OFFSET) for j in self.pins]
                    + [_double_pointer(self.gear._constraint, GEAR_JACC_OFFSET),
                       _double_pointer(self._space_ptr, SPACE_DT_OFFSET),
                       _int_pointer(self._space_ptr, SPACE_ITERATIONS_OFFSET)])
        loop = self.speed_loop
        constants = {"h_max": h_max, "dt_max": self.dt_max, "min_step": MIN_INTERNAL_STEP,
                     "mount": [c for point in self.mounts for c in point],
                     "wheel_mass": self.masses.wheel_mass, "radius": self.radius,
                     "speed_limit": SPEED_LIMIT, "accel_limit": ACCEL_LIMIT,
                     "gap_limit": JOINT_GAP_LIMIT, "speed_loop": loop is not None,
                     "short_step": SHORT_STEP, "iterations": self.iterations,
                     "short_iterations": SHORT_STEP_ITERATIONS}
        if loop is not None:
            constants.update(loop_kp=loop.kp, loop_ki=loop.ki, loop_slip_max=loop.slip_max)
        context = self._native.step_context(impulses, constants)
        self.push_compiled(context)
        return function, context

    def pull_compiled(self, context):
        """Take the state the compiled steps left in ``context`` (a RoverStep)."""
        self._state = tuple(context.state)
        for controller, integral in zip(self.controllers, context.integral):
            controller.integral = integral
        if self.speed_loop is not None:
            self.speed_loop.integral = context.loop_integral

    def push_compiled(self, context):
        """Give ``context`` (a RoverStep) this rover's state."""
        context.state[:] = self._state
        context.integral[:] = [c.integral for c in self.controllers]
        context.loop_integral = 0.0 if self.speed_loop is None else self.speed_loop.integral

    # -- state ---------------------------------------------------------------------
    def get_state(self):
        """Everything the next steps depend on, as plain numbers (for an FMU state).

        The bodies' (x, z, vx, vz, angle, spin), the joints' accumulated impulses (the
        warm start of the joint solver), the length of the last internal step (which
        scales that warm start), and the controllers' integrals. Restored by
        :meth:`set_state` into a rover built with the same parameters, the next steps
        give the same numbers bit for bit.

        Returns
        -------
        dict
        """
        pins = [_doubles(j._constraint, PIVOT_JACC_OFFSET, 2) for j in self.pins]
        gear = _doubles(self.gear._constraint, GEAR_JACC_OFFSET, 1)[0]
        dt = _doubles(self._space_ptr, SPACE_DT_OFFSET, 1)[0]
        if not (all(math.sqrt(x * x + z * z) == j.impulse for (x, z), j in zip(pins, self.pins))
                and abs(gear) == self.gear.impulse and dt == self.space.current_time_step):
            raise ValueError("the FMU state cannot be saved: this Chipmunk build does not "
                             "lay out its joints as Chipmunk 7.0 (pymunk 7)")
        return {"bodies": self._read_state(), "pins": pins, "gear": gear, "dt": dt,
                "motors": [c.integral for c in self.controllers],
                "speed_loop": None if self.speed_loop is None else self.speed_loop.integral}

    def set_state(self, state):
        """Restore a state of :meth:`get_state` (of a rover with the same parameters)."""
        bodies = state["bodies"]
        for k, b in enumerate(self._body_ptr):
            x, z, vx, vz, angle, spin = bodies[6 * k:6 * k + 6]
            lib.cpBodySetAngle(b, angle)
            lib.cpBodySetPosition(b, (x, z))
            lib.cpBodySetVelocity(b, (vx, vz))
            lib.cpBodySetAngularVelocity(b, spin)
        for joint, impulse in zip(self.pins, state["pins"]):
            _set_doubles(joint._constraint, PIVOT_JACC_OFFSET, impulse)
        _set_doubles(self.gear._constraint, GEAR_JACC_OFFSET, [state["gear"]])
        _set_doubles(self._space_ptr, SPACE_DT_OFFSET, [state["dt"]])
        for controller, integral in zip(self.controllers, state["motors"]):
            controller.integral = integral
        if self.speed_loop is not None:
            self.speed_loop.integral = state["speed_loop"]
        self._state = self._read_state()
        if self._state != list(bodies):
            raise ValueError("the FMU state's body positions could not be restored exactly")

    def _read_state(self):
        """(x, z, vx, vz, angle, spin) of every body (pymunk axes and signs), one flat
        list in the order of :attr:`bodies`."""
        get_pos, get_vel = lib.cpBodyGetPosition, lib.cpBodyGetVelocity
        get_angle, get_spin = lib.cpBodyGetAngle, lib.cpBodyGetAngularVelocity
        state = []
        for b in self._body_ptr:
            p, v = get_pos(b), get_vel(b)
            state += (p.x, p.y, v.x, v.y, get_angle(b), get_spin(b))
        return state

    def _body_state(self, k):
        """(x, z, vx, vz, angle, spin) of body k (pymunk axes and signs)."""
        return self._state[6 * k:6 * k + 6]

    def wheel_state(self, i):
        """(x [m], z [m], vx [m/s], vz [m/s], omega [rad/s], angle [rad]) of wheel i
        (0 front, 1 middle, 2 rear); omega and angle positive forward rolling."""
        s, k = self._state, _WHEEL_OFFSETS[i]
        return s[k], s[k + 1], s[k + 2], s[k + 3], -s[k + 5], -s[k + 4]

    def chassis_state(self):
        """(x [m], z [m], vx [m/s], vz [m/s], pitch [rad]) of the chassis centroid;
        pitch positive nose up."""
        x, z, vx, vz, angle, _ = self._body_state(0)
        return x, z, vx, vz, angle

    def link_angles(self):
        """(rocker angle relative to the chassis, bogie angle relative to the rocker)
        [rad], counter-clockwise (front end up) positive."""
        chassis, rocker, bogie = self._state[4:18:6]
        return rocker - chassis, bogie - rocker

    def bound_figures(self, state):
        """The figures the blow-up bounds are checked on (the same computation as
        bound_figures in rover_substeps.c).

        Parameters
        ----------
        state : list of 36 floats
            (x, z, vx, vz, angle, spin) of every body, as :meth:`_read_state` gives it.

        Returns
        -------
        list of 3 floats
            The largest body speed [m/s], the largest spin rate [rad/s] and the largest
            separation of the two anchor points of any pin joint [m].
        """
        speed = spin = gap = 0.0
        for k in range(len(self.bodies)):
            v, w = math.hypot(state[6 * k + 2], state[6 * k + 3]), abs(state[6 * k + 5])
            if v > speed:
                speed = v
            if w > spin:
                spin = w
        for a, b, (ax, az), (bx, bz) in self._joint_index:
            xa, za, angle_a = state[6 * a], state[6 * a + 1], state[6 * a + 4]
            xb, zb, angle_b = state[6 * b], state[6 * b + 1], state[6 * b + 4]
            ca, sa = math.cos(angle_a), math.sin(angle_a)
            cb, sb = math.cos(angle_b), math.sin(angle_b)
            d = math.hypot(xa + ca * ax - sa * az - xb - cb * bx + sb * bz,
                           za + sa * ax + ca * az - zb - sb * bx - cb * bz)
            if d > gap:
                gap = d
        return [speed, spin, gap]

    def joint_gap(self):
        """Largest separation of the two anchor points of any pin joint [m]."""
        return self.bound_figures(self._state)[2]

    def _check_bounds(self, summary, speed, spin, gap):
        """BlowUp when the state after a step leaves the bounds (module docstring);
        speed, spin and gap are :meth:`bound_figures` of that state."""
        spin_limit = SPEED_LIMIT / self.radius
        # a sum of finite values is finite unless it overflows (then _check_bodies finds
        # no culprit but the speed test does); _check_bodies names the body
        if not (math.isfinite(sum(self._state)) and speed <= SPEED_LIMIT
                and spin <= spin_limit):
            self._check_bodies(spin_limit)
        if not (abs(summary.az_peak) <= ACCEL_LIMIT and math.isfinite(summary.az_mean)):
            raise BlowUp(f"chassis vertical acceleration {summary.az_peak:.4g} m/s2 exceeds "
                         f"the bound {ACCEL_LIMIT:.4g} m/s2 (100 g)")
        if not gap <= JOINT_GAP_LIMIT:
            raise BlowUp(f"pin joint gap {gap:.4g} m exceeds the bound {JOINT_GAP_LIMIT:g} m "
                         "(joint solver failure)")

    def _check_bodies(self, spin_limit):
        """BlowUp naming the first body whose state is non-finite or out of bounds."""
        isfinite = math.isfinite
        for k, name in enumerate(BODY_NAMES):
            x, z, vx, vz, angle, spin = self._body_state(k)
            speed = math.hypot(vx, vz)
            if not (isfinite(x) and isfinite(z) and isfinite(angle) and isfinite(speed)
                    and isfinite(spin)):
                raise BlowUp(f"non-finite state of the {name}")
            if speed > SPEED_LIMIT:
                raise BlowUp(f"{name} speed {speed:.4g} m/s exceeds the bound "
                             f"{SPEED_LIMIT:g} m/s")
            if abs(spin) > spin_limit:
                raise BlowUp(f"{name} spin rate {abs(spin):.4g} rad/s exceeds the bound "
                             f"{spin_limit:.4g} rad/s")
