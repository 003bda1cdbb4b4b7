"""The six-wheel rocker-bogie as a MuJoCo multibody system, stepped with the wheel loads
of the co-simulation interface.

The model is spatial_model's (both sides of rover_planar, a differential between the
rockers). Each wheel gets, per communication step, the load values rover_planar gets
(the contract of docs/architecture.md: force, moment, their Jacobian in the wheel state,
the expansion point and the soil's law, two-slope and the thrust's mobilisation), applied
inside every internal step by the same expansion (wheel_load.linearized_wheel_load, one
shared module) and
the same motors (drive.WheelSpeedPI: PI on the wheel's spin relative to its link, the
soil moment's slope implicit; drive.VehicleSpeedPI on the chassis forward speed), and
with them the lateral soil force (wheel_soil.lateral) by its own first-order expansion
(:func:`lateral_wheel_load`).

The wheel's frame: its axle a (the wheel body's y axis), its forward direction
f = a x z / |a x z| (horizontal) and its lateral direction l = z x f (horizontal, to the
left). The soil model sees the wheel centre's velocity along f (vx), along l (vy) and
along the world z (vz); the load acts as Fx f + Fy l + Fz z at the wheel centre and the
moment My about a.

Heading: a skid-steered rover holds its heading by the difference of its sides' wheel
speeds. The wheels' rim speed reference is u + k_psi psi b / 2 on the left and
u - k_psi psi b / 2 on the right (u the speed loop's, psi the chassis yaw from the +x
direction of travel, b the track, k_psi = ``heading_gain`` [1/s], a proportional yaw
loop: our choice, slow against the wheels' spin loops), so that a yaw to the left
speeds the left wheels up and turns the rover back.

Integration: MuJoCo's semi-implicit Euler (velocities first, then positions with the new
velocities), so a load evaluated at the positions at the start of an internal step makes
the normal contact symplectic, as rover_planar's load at the positions after pymunk's
position update does. Each internal step runs mj_step1 (positions and velocities), the
loads and motors from that state, then mj_step2. The communication step h is cut into
n = ceil(h / min(dt_max, stable step)) equal internal steps (wheel_load.substep_count,
wheel_load.stable_internal_step).

Blow-up bounds, checked after every communication step: a non-finite state, a chassis
speed or a wheel's rim speed (relative to its link) above rover_planar's SPEED_LIMIT
raise :class:`SpatialBlowUp`.
"""
import ctypes
import math

import mujoco
import numpy as np

from rover_spatial import spatial_native
from rover_spatial.drive import VehicleSpeedPI, WheelSpeedPI
from rover_spatial.fmi_support import load_compiled
from rover_spatial.rover_types import StepSummary
from rover_spatial.spatial_model import (DEFAULT_CHASSIS_WIDTH, DEFAULT_TRACK, SIDES,
                                         WHEEL_NAMES, model_xml)
from rover_spatial.wheel_load import (LOAD_SIZE, MIN_INTERNAL_STEP, SOIL_LAW_SIZE,
                                      linearized_wheel_load, stable_internal_step,
                                      substep_count, thrust_law)

#: Speed bound [m/s] (rover_planar.multibody.SPEED_LIMIT: 90 times 200 m/h).
SPEED_LIMIT = 5.0
#: Load values per wheel: the contract's 15, the expansion point (z0, vx0, vz0,
#: omega0), the soil's law (wheel_load.SOIL_LAW_SIZE: the two-slope law and the
#: mobilisation's), then the lateral force Fy, its Jacobian dFy/dz, dFy/dvx, dFy/dvz,
#: dFy/dvy and the lateral velocity vy0 it was evaluated at (wheel_soil.lateral).
PLANAR_VALUES = LOAD_SIZE + 4 + SOIL_LAW_SIZE
LOAD_VALUES = PLANAR_VALUES + 6
#: Default heading gain k_psi [1/s] (module docstring): our choice.
DEFAULT_HEADING_GAIN = 1.0
#: Mount points on the chassis (as rover_planar.mounts.MOUNTS: the master's last one is
#: the centroid).
MOUNTS = 4
#: Lateral side of each wheel (WHEEL_NAMES order): +1 left, -1 right.
SIDE_SIGNS = tuple(1.0 if name.endswith("left") else -1.0 for name in WHEEL_NAMES)
#: The body that carries each wheel's motor (WHEEL_NAMES order).
CARRIERS = tuple(("rocker_" if name.startswith("front") else "bogie_") + name.split("_")[1]
                 for name in WHEEL_NAMES)


class SpatialBlowUp(RuntimeError):
    """The state left the physical bounds (module docstring)."""


def lateral_wheel_load(lateral, dz, dvx, dvz, dvy):
    """Lateral soil force on a wheel at an instant inside the communication step: the
    first-order expansion Fy = Fy0 + dFy/dz dz + dFy/dvx dvx + dFy/dvz dvz + dFy/dvy dvy
    of the soil's lateral force about the expansion point (docs/architecture.md, as
    wheel_load.linearized_wheel_load for Fx, Fz, My).

    Parameters
    ----------
    lateral : sequence of 5 floats
        Fy0 [N], dFy/dz [N/m], dFy/dvx, dFy/dvz, dFy/dvy [N.s/m] (wheel_soil.lateral).
    dz : float
        Wheel centre height now minus at the expansion point [m].
    dvx, dvz, dvy : float
        Wheel centre velocity (forward, vertical, lateral) now minus at the expansion
        point [m/s].

    Returns
    -------
    float
        Fy [N], positive to the wheel's left.
    """
    fy0, fy_z, fy_vx, fy_vz, fy_vy = lateral
    return fy0 + fy_z * dz + fy_vx * dvx + fy_vz * dvz + fy_vy * dvy


def point_velocity(qvel, xmat, point):
    """World velocity of a point fixed to the chassis: v = v_c + omega x (R r), with the
    chassis centroid's velocity v_c (the free joint's qvel[0:3], world axes), its angular
    velocity omega = R qvel[3:6] (MuJoCo's free joint gives it in the body's axes) and R
    its orientation (xmat, row-major, world = R body); rigid-body kinematics (e.g.
    Meriam & Kraige, Engineering Mechanics: Dynamics, section 5/4). Plain floats, as
    spatial_substeps.c computes it.

    Parameters
    ----------
    qvel : sequence of floats
        The chassis free joint's velocities (at least 6).
    xmat : sequence of 9 floats
        The chassis' orientation matrix, row-major.
    point : sequence of 3 floats
        (x, y, z) of the point in the chassis frame from its centre of mass [m].

    Returns
    -------
    tuple of 3 floats
        (vx, vy, vz) [m/s], world axes.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = map(float, xmat)
    px, py, pz = point
    wx, wy, wz = map(float, qvel[3:6])
    ox = r00 * wx + r01 * wy + r02 * wz
    oy = r10 * wx + r11 * wy + r12 * wz
    oz = r20 * wx + r21 * wy + r22 * wz
    rx = r00 * px + r01 * py + r02 * pz
    ry = r10 * px + r11 * py + r12 * pz
    rz = r20 * px + r21 * py + r22 * pz
    return (float(qvel[0]) + (oy * rz - oz * ry), float(qvel[1]) + (oz * rx - ox * rz),
            float(qvel[2]) + (ox * ry - oy * rx))


def wheel_frame(axle):
    """The wheel's forward and lateral directions (module docstring) from its axle.

    Parameters
    ----------
    axle : sequence of 3 floats
        The wheel's y axis in world axes, a unit vector not vertical.

    Returns
    -------
    forward, lateral : tuple of 3 floats
        f = a x z / |a x z| and l = z x f, both horizontal unit vectors.
    """
    ax, ay, _ = axle
    norm = math.sqrt(ax * ax + ay * ay)  # as spatial_substeps.c computes it
    forward = (ay / norm, -ax / norm, 0.0)
    return forward, (-forward[1], forward[0], 0.0)


def tipover_margin(com, front, rear, inside):
    """Static tip-over stability angle of the rover about one side's tip-over axis.

    The force-angle measure of Papadopoulos and Rey [1]_ with gravity alone: in the
    plane normal to the axis through the side's front and rear wheel contacts, the angle
    between the vertical and the line from the axis to the centre of mass, positive
    while the centre of mass stands inside the axis: atan2(s, h), h the centre of
    mass's height above the axis along that plane's "up", s its distance inwards. On
    level ground atan((b / 2) / h); rolling the rover towards the axis by phi lowers it
    by phi; at 0 the rover tips over.

    Parameters
    ----------
    com : sequence of 3 floats
        The rover's centre of mass [m].
    front, rear : sequence of 3 floats
        The side's front and rear wheel contact points (the wheel bottoms) [m].
    inside : sequence of 3 floats
        A point on the rover's side of the axis (a contact point of the other side) [m].

    Returns
    -------
    float
        The margin [rad].

    References
    ----------
    .. [1] E. G. Papadopoulos, D. A. Rey, A new measure of tipover stability margin for
       mobile manipulators, IEEE International Conference on Robotics and Automation,
       Minneapolis, 1996, 3111-3116.
    """
    # plain floats, not numpy's dot and cross: BLAS may round a dot product differently
    # from one process's set-up to another's, and the FMU's outputs must not
    ax, ay, az = map(float, front)
    ex, ey, ez = (float(r) - a for r, a in zip(rear, (ax, ay, az)))
    norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    ex, ey, ez = ex / norm, ey / norm, ez / norm
    ux, uy, uz = -ez * ex, -ez * ey, 1.0 - ez * ez   # z less its part along the axis
    norm = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / norm, uy / norm, uz / norm
    wx, wy, wz = ey * uz - ez * uy, ez * ux - ex * uz, ex * uy - ey * ux  # e x up
    ix, iy, iz = (float(r) - a for r, a in zip(inside, (ax, ay, az)))
    if ix * wx + iy * wy + iz * wz < 0.0:
        wx, wy, wz = -wx, -wy, -wz
    dx, dy, dz = (float(r) - a for r, a in zip(com, (ax, ay, az)))
    return math.atan2(dx * wx + dy * wy + dz * wz, dx * ux + dy * uy + dz * uz)


def euler_angles(quaternion):
    """Roll, pitch and yaw of a body from its orientation quaternion.

    Tait-Bryan z-y'-x'' angles (yaw about z, then pitch about the new y, then roll about
    the new x) of the rotation q = (w, x, y, z): roll = atan2(2 (w x + y z),
    1 - 2 (x^2 + y^2)), pitch_y = asin(2 (w y - z x)), yaw = atan2(2 (w z + x y),
    1 - 2 (y^2 + z^2)) (e.g. J. Diebel, Representing attitude: Euler angles, unit
    quaternions, and rotation vectors, Stanford, 2006, eq. 290 for the 3-2-1 sequence).
    The pitch returned is minus pitch_y: positive nose up, as rover_planar's.

    Parameters
    ----------
    quaternion : sequence of 4 floats
        (w, x, y, z), unit.

    Returns
    -------
    tuple of float
        (roll [rad], positive right side down; pitch [rad], positive nose up; yaw [rad],
        positive to the left).
    """
    w, x, y, z = quaternion
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    sine = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, -math.asin(sine), yaw


class SpatialRover:
    """The six-wheel rocker-bogie rover in MuJoCo.

    Parameters
    ----------
    linkage : linkage.Linkage
        Each side's geometry (rover_planar's).
    masses : rover_planar.multibody.MassModel
        Masses and inertias of one side (side_mass is half the rover).
    drive : rover_planar.multibody.Drive
        Motor controller settings, shared by the six motors.
    gravity : float
        Gravitational acceleration [m/s2], > 0.
    dt_max : float
        Largest internal step [s], > 0.
    x_rear, z_axle : float
        Initial rear axles' x and axle height [m]; the rover starts level and at rest.
    speed_control : rover_planar.multibody.SpeedControl or None
        Outer loop on the chassis forward speed; None: every wheel's spin reference is
        speed_command / wheel radius.
    track, chassis_width : float
        spatial_model's choices [m].
    heading_gain : float
        k_psi of the heading loop [1/s], >= 0 (0: no heading loop).
    mounts : sequence of (float, float, float)
        MOUNTS points fixed to the chassis, (x, y, z) in its frame [m] from its centre of
        mass, whose accelerations each step gives (StepSummary.mounts); default: all at
        the centre of mass.
    native : bool or None
        Run the internal steps by the compiled loop (:mod:`rover_spatial.spatial_native`):
        True requires it (ValueError where it cannot be loaded), False runs them in
        Python, None (default) uses the compiled loop where it can be loaded. The results
        are the same bit for bit; :attr:`native` tells which one runs.
    """

    def __init__(self, linkage, masses, drive, gravity, dt_max, x_rear, z_axle,
                 speed_control=None, track=DEFAULT_TRACK, chassis_width=DEFAULT_CHASSIS_WIDTH,
                 heading_gain=DEFAULT_HEADING_GAIN, mounts=None, native=None):
        if not (math.isfinite(dt_max) and dt_max > 0.0):
            raise ValueError(f"internal step {dt_max} s is out of range: must be > 0")
        if not (math.isfinite(heading_gain) and heading_gain >= 0.0):
            raise ValueError(f"heading gain {heading_gain} 1/s is out of range: must be >= 0")
        self.track = track
        self.heading_gain = heading_gain
        self.mounts = (tuple(tuple(map(float, m)) for m in mounts) if mounts is not None
                       else ((0.0, 0.0, 0.0),) * MOUNTS)
        if len(self.mounts) != MOUNTS or any(len(m) != 3 for m in self.mounts):
            raise ValueError(f"mount points: the rover has {MOUNTS} of (x, y, z)")
        self.linkage = linkage
        self.masses = masses
        self.dt_max = dt_max
        self.radius = linkage.wheel_radius
        self.model = mujoco.MjModel.from_xml_string(
            model_xml(linkage, masses, gravity, x_rear, z_axle, track, chassis_width,
                      dt=dt_max))
        self.data = mujoco.MjData(self.model)
        body = self._body_id
        self._chassis = body("chassis")
        self._wheels = [body(f"wheel_{name}") for name in WHEEL_NAMES]
        self._carriers = [body(name) for name in CARRIERS]
        self._wheel_dof = [int(self.model.jnt_dofadr[self._joint_id(f"wheel_{name}")])
                           for name in WHEEL_NAMES]
        self._wheel_qpos = [int(self.model.jnt_qposadr[self._joint_id(f"wheel_{name}")])
                            for name in WHEEL_NAMES]
        self._rockers = [int(self.model.jnt_qposadr[self._joint_id(f"rocker_{side}")])
                         for side, _ in SIDES]
        self.controllers = [WheelSpeedPI(drive.kp, drive.ki, drive.torque_max,
                                         masses.wheel_inertia) for _ in WHEEL_NAMES]
        self.speed_loop = (None if speed_control is None else
                           VehicleSpeedPI(speed_control.kp, speed_control.ki,
                                          speed_control.slip_max))
        self._velocity = np.zeros(6)
        self._kinematics()
        self._native = None
        function = load_compiled(spatial_native.LIBRARY, "spatial_substeps", None, native)
        library = None if function is None else spatial_native.mujoco_library()
        if function is not None and library is None and native:
            raise ValueError("the compiled internal steps need libmujoco, which was not "
                             "found beside the mujoco package")
        if library is not None:
            self._native = spatial_native.NativeSubsteps(
                function, library, self.model, self.data, self._wheels, self._wheel_dof,
                self.controllers[0])

    @property
    def native(self):
        """True when the compiled loop runs the internal steps."""
        return self._native is not None

    # -- the FMU's compiled step -----------------------------------------------------
    def compiled_step(self, h_max):
        """(``spatial_step`` of the compiled library, its StepContext) where the compiled
        loop runs, else None: :meth:`advance` and RoverSpatial's outputs in C
        (spatial_substeps.c, spatial_step), the FMU's compiled step
        (RoverSpatial.native_step); it declines a step longer than ``h_max`` [s] and a
        blow-up, the state put back. The context holds the loops' integrals as they are
        now (:meth:`pull_compiled`, :meth:`push_compiled`); the bodies' state is
        MuJoCo's, shared. None also where mjModel's opt.timestep is not found
        (spatial_native.timestep_address)."""
        if self._native is None:
            return None
        function = load_compiled(spatial_native.LIBRARY, "spatial_step", ctypes.c_int)
        timestep = spatial_native.timestep_address(self.model)
        if function is None or timestep is None:
            return None
        library = self._native.library
        model, data = self.model, self.data
        c = spatial_native.StepContext()
        c.core = ctypes.pointer(self._native.core)
        for name, symbol in (("get_state", "mj_getState"), ("set_state", "mj_setState"),
                             ("kinematics", "mj_kinematics"), ("com_pos", "mj_comPos"),
                             ("com_vel", "mj_comVel")):
            setattr(c, name, ctypes.cast(getattr(library, symbol), ctypes.c_void_p).value)
        spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        snapshot = (ctypes.c_double * mujoco.mj_stateSize(model, spec))()
        c.state_spec, c.snapshot = spec, snapshot
        c.timestep = ctypes.cast(timestep, ctypes.POINTER(ctypes.c_double))
        c.qpos = ctypes.cast(data.qpos.ctypes.data, ctypes.POINTER(ctypes.c_double))
        c.subtree_com = ctypes.cast(data.subtree_com.ctypes.data,
                                    ctypes.POINTER(ctypes.c_double))
        c.nq, c.nv, c.chassis = model.nq, model.nv, self._chassis
        c.carrier[:] = self._carriers
        c.wheel_qpos[:] = self._wheel_qpos
        c.rocker_qpos[:] = self._rockers
        c.h_max, c.dt_max, c.min_step = h_max, self.dt_max, MIN_INTERNAL_STEP
        c.wheel_mass, c.radius, c.speed_limit = self.masses.wheel_mass, self.radius, SPEED_LIMIT
        c.heading_gain, c.track = self.heading_gain, self.track
        c.mount[:] = [v for m in self.mounts for v in m]
        loop = self.speed_loop
        c.speed_loop = loop is not None
        if loop is not None:
            c.loop_kp, c.loop_ki, c.loop_slip_max = loop.kp, loop.ki, loop.slip_max
        self._step_keep = (snapshot, c)
        self.push_compiled(c)
        return function, c

    def pull_compiled(self, context):
        """Take the loops' integrals the compiled steps left in ``context``."""
        for controller, integral in zip(self.controllers, context.integral):
            controller.integral = integral
        if self.speed_loop is not None:
            self.speed_loop.integral = context.loop_integral

    def push_compiled(self, context):
        """Give ``context`` this rover's loops' integrals."""
        context.integral[:] = [c.integral for c in self.controllers]
        context.loop_integral = 0.0 if self.speed_loop is None else self.speed_loop.integral

    def _body_id(self, name):
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)

    def _joint_id(self, name):
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)

    @property
    def mass(self):
        """The whole rover's mass as MuJoCo has it [kg]."""
        return float(self.model.body_subtreemass[self._chassis])

    # -- integration ---------------------------------------------------------------
    def advance(self, h, loads, speed_command):
        """Integrate one communication step.

        Parameters
        ----------
        h : float
            Communication step [s], > 0.
        loads : sequence of 6 sequences
            Per wheel (WHEEL_NAMES order) its LOAD_VALUES load values: the contract's 15
            (wheel_load.linearized_wheel_load), the expansion point z0 [m], vx0, vz0
            [m/s], omega0 [rad/s] (forward rolling), then kz_unload [N/m], kz_yield
            [N/m], yield_dz [m].
        speed_command : float
            Commanded forward speed [m/s] (as rover_planar's).

        Returns
        -------
        rover_types.StepSummary (no mounts)

        Raises
        ------
        SpatialBlowUp
            The state left the physical bounds; the model must not be stepped again.
        """
        if len(loads) != len(WHEEL_NAMES) or any(len(v) != LOAD_VALUES for v in loads):
            raise ValueError(f"loads: {len(WHEEL_NAMES)} wheels of {LOAD_VALUES} values each")
        n = substep_count(h, min(self.dt_max, stable_internal_step(loads,
                                                                     self.masses.wheel_mass)))
        dt = h / n
        model, data = self.model, self.data
        model.opt.timestep = dt
        if self.speed_loop is None:
            rim = speed_command
        else:  # sampled at the communication point, held over the step
            rim = self.speed_loop.rim_speed(speed_command, self.forward_speed(), h)
        # the heading loop (module docstring), sampled with it
        turn = self.heading_gain * euler_angles(data.qpos[3:7])[2] * 0.5 * self.track
        omega_refs = [(rim + SIDE_SIGNS[k] * turn) / self.radius
                      for k in range(len(WHEEL_NAMES))]
        loads = [tuple(map(float, load)) for load in loads]
        vx_start, vy_start = float(data.qvel[0]), float(data.qvel[1])
        chassis_xmat = data.xmat[self._chassis]
        before = [point_velocity(data.qvel, chassis_xmat, m) for m in self.mounts]
        if self._native is None:
            out = self._python_substeps(loads, omega_refs, dt, n)
        else:
            out = self._native_substeps(loads, omega_refs, dt, n)
        vc_start, vc, peak = out[:3]
        sums = out[3:]
        # mj_step2 leaves the positions' kinematics at the last step's start: bring them
        # to the state the step ended in, which wheel_state and chassis_state report
        self._kinematics()
        self._check_bounds()
        after = [point_velocity(data.qvel, data.xmat[self._chassis], m) for m in self.mounts]
        mounts = [(v1 - v0) / h for a, b in zip(before, after) for v0, v1 in zip(a, b)]
        return StepSummary(az_mean=(vc - vc_start) / h, az_peak=peak, mounts=mounts,
                           horizontal=((float(data.qvel[0]) - vx_start) / h,
                                       (float(data.qvel[1]) - vy_start) / h),
                           torque_mean=[s / n for s in sums])

    def _python_substeps(self, loads, omega_refs, dt, n):
        """The n internal steps of :meth:`advance` in Python; the same loop as
        spatial_substeps.c (:class:`NativeCore`), operation for operation.

        Parameters
        ----------
        loads : list of tuples of LOAD_VALUES floats
            Per wheel, as :meth:`advance`'s.
        omega_refs : list of float
            Per wheel, its motor's spin reference [rad/s].
        dt : float
            Internal step [s].
        n : int
            Internal steps.

        Returns
        -------
        list of floats
            Chassis vz at the start and the end [m/s], the signed internal-step chassis
            acceleration of largest magnitude [m/s2], the sums over the internal steps
            of each wheel's drive torque [N.m].
        """
        model, data = self.model, self.data
        stations = []
        for k, values in enumerate(loads):
            origin, soil = values[LOAD_SIZE:LOAD_SIZE + 4], values[LOAD_SIZE + 4:PLANAR_VALUES]
            stations.append((self._wheels[k], self._wheel_dof[k], self.controllers[k].step,
                             omega_refs[k], values[:LOAD_SIZE], origin, soil,
                             thrust_law(soil, *origin[1:]),
                             values[PLANAR_VALUES:PLANAR_VALUES + 5], values[-1]))
        lowest = [0.0] * len(WHEEL_NAMES)
        sums = [0.0] * len(WHEEL_NAMES)
        velocity = self._velocity
        vc_start = vc = float(data.qvel[2])
        peak = 0.0
        for _ in range(n):
            mujoco.mj_step1(model, data)
            for k, (wheel, dof, drive, omega_ref, load, origin, soil, thrust, lateral,
                    vy0) in enumerate(stations):
                z0, vx0, vz0, omega0 = origin
                mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, wheel,
                                         velocity, 0)
                axle = data.xmat[wheel, 1::3]  # the wheel's y axis in world axes
                (fx_, fy_, _), (lx_, ly_, _) = wheel_frame(axle)
                spin = float(velocity[0] * axle[0] + velocity[1] * axle[1]
                             + velocity[2] * axle[2])
                vx = float(velocity[3] * fx_ + velocity[4] * fy_)
                vy = float(velocity[3] * lx_ + velocity[4] * ly_)
                vz = float(velocity[5])
                dz = float(data.xpos[wheel, 2]) - z0
                fx, fz, my, slope = linearized_wheel_load(
                    load, dz, vx - vx0, vz - vz0, spin - omega0, soil, lowest[k], thrust)
                fy = (0.0 if fx == fz == my == slope == 0.0 else
                      lateral_wheel_load(lateral, dz, vx - vx0, vz - vz0, vy - vy0))
                if dz < lowest[k]:
                    lowest[k] = dz
                tau, my = drive(omega_ref, float(data.qvel[dof]), my, slope, dt)
                data.xfrc_applied[wheel, :3] = (fx * fx_ + fy * lx_, fx * fy_ + fy * ly_, fz)
                data.xfrc_applied[wheel, 3:] = my * axle
                data.qfrc_applied[dof] = tau
                sums[k] += tau
            mujoco.mj_step2(model, data)
            vc_new = float(data.qvel[2])
            accel = (vc_new - vc) / dt
            if not abs(accel) <= abs(peak):
                peak = accel
            vc = vc_new
        return [vc_start, vc, peak] + sums

    def _native_substeps(self, loads, omega_refs, dt, n):
        """:meth:`_python_substeps` by the compiled loop (spatial_substeps.c)."""
        integrals = [c.integral for c in self.controllers]
        out = self._native.run(loads, omega_refs, integrals, dt, n)
        for controller, integral in zip(self.controllers, integrals):
            controller.integral = integral
        return out

    def _kinematics(self):
        """Body positions, orientations and velocities of the current qpos and qvel
        (MuJoCo's position and velocity stages: what mj_forward computes before the
        forces)."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_comVel(self.model, self.data)

    def _check_bounds(self):
        data = self.data
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            raise SpatialBlowUp(f"the state is not finite at t = {data.time!r} s")
        vx, vy, vz = map(float, data.qvel[:3])
        chassis = math.sqrt(vx * vx + vy * vy + vz * vz)  # as spatial_substeps.c
        rim = max(abs(float(data.qvel[d])) for d in self._wheel_dof) * self.radius
        for what, speed in (("the chassis", chassis), ("a wheel's rim", rim)):
            if speed > SPEED_LIMIT:
                raise SpatialBlowUp(f"{what} moves at {speed:.4g} m/s at t = "
                                    f"{data.time!r} s, beyond the bound of {SPEED_LIMIT} m/s")

    # -- state ---------------------------------------------------------------------
    def forward_speed(self):
        """Chassis centroid speed along its heading in the horizontal plane [m/s]."""
        _, _, yaw = euler_angles(self.data.qpos[3:7])
        return float(self.data.qvel[0] * math.cos(yaw) + self.data.qvel[1] * math.sin(yaw))

    def wheel_state(self, i):
        """State of wheel i (WHEEL_NAMES order) for its soil model.

        Returns
        -------
        tuple of float
            x, y, z [m] of the wheel centre; vx, vy [m/s], its velocity along the wheel's
            forward and lateral directions (:func:`wheel_frame`), vz [m/s] the vertical
            one; omega [rad/s] (spin about its axle relative to the world, positive
            forward rolling); angle [rad] (its rotation: the joint angle plus the
            carrier's rotation about y, positive forward rolling).
        """
        model, data = self.model, self.data
        wheel = self._wheels[i]
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, wheel, velocity, 0)
        axle = data.xmat[wheel, 1::3]
        forward, lateral = wheel_frame(axle)
        carrier = data.xmat[self._carriers[i]]
        carrier_angle = math.atan2(carrier[2], carrier[8])  # rotation about y: R02, R22
        x, y, z = map(float, data.xpos[wheel])
        return (x, y, z, float(velocity[3] * forward[0] + velocity[4] * forward[1]),
                float(velocity[3] * lateral[0] + velocity[4] * lateral[1]),
                float(velocity[5]), float(velocity[0] * axle[0] + velocity[1] * axle[1]
                                          + velocity[2] * axle[2]),
                float(data.qpos[self._wheel_qpos[i]]) + carrier_angle)

    def chassis_state(self):
        """(x, y, z [m], vx, vy, vz [m/s], roll, pitch, yaw [rad]) of the chassis
        centroid; angles as :func:`euler_angles`."""
        data = self.data
        return (*map(float, data.qpos[:3]), *map(float, data.qvel[:3]),
                *euler_angles(data.qpos[3:7]))

    def tipover_margins(self):
        """(left, right) static tip-over margins [rad] (:func:`tipover_margin`), about the
        axes through each side's front and rear wheel bottoms (the wheel centres a
        wheel radius lower)."""
        data = self.data
        bottom = [data.xpos[w] - (0.0, 0.0, self.radius) for w in self._wheels]
        com = data.subtree_com[self._chassis]
        # WHEEL_NAMES: 0 front left, 2 rear left, 3 front right, 5 rear right
        return (tipover_margin(com, bottom[0], bottom[2], bottom[3]),
                tipover_margin(com, bottom[3], bottom[5], bottom[0]))

    def rocker_angles(self):
        """(left, right) rocker angles relative to the chassis [rad], positive front end
        up (the differential holds them opposite)."""
        return tuple(-float(self.data.qpos[a]) for a in self._rockers)

    def get_state(self):
        """Everything the next steps depend on, as plain numbers (for an FMU state)."""
        data = self.data
        return {"time": float(data.time), "qpos": data.qpos.tolist(),
                "qvel": data.qvel.tolist(), "qacc_warmstart": data.qacc_warmstart.tolist(),
                "integrals": [c.integral for c in self.controllers],
                "loop": None if self.speed_loop is None else self.speed_loop.integral}

    def set_state(self, state):
        """Restore a :meth:`get_state`."""
        data = self.data
        data.time = state["time"]
        data.qpos[:] = state["qpos"]
        data.qvel[:] = state["qvel"]
        data.qacc_warmstart[:] = state["qacc_warmstart"]
        for controller, integral in zip(self.controllers, state["integrals"]):
            controller.integral = integral
        if self.speed_loop is not None:
            self.speed_loop.integral = state["loop"]
        self._kinematics()
