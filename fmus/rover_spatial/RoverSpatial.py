"""RoverSpatial FMU: the six-wheel rocker-bogie lunar rover in three dimensions (MuJoCo).

Wheel loads in (per wheel the contract of RoverPlanar, docs/architecture.md, and the
lateral force of wheel_soil.lateral), wheel states, the chassis attitude and the
centroid's accelerations out. Wheels 1, 2, 3 are the left side's front, middle and rear,
4, 5, 6 the right side's (rover_spatial.spatial_model.WHEEL_NAMES). See readme.md for
the parameters, the definitions of the outputs and the limits.
"""

from pythonfmu import Fmi2Slave  # noqa: F401  (pythonfmu looks for it)

from rover_spatial.linkage import Linkage
from rover_spatial.rover_interface import (CONTROL, GEOMETRY, LOAD_INPUTS, MASSES,
                                           WHEEL_OUTPUTS, RoverSlave, table_fields)
from rover_spatial.rover_types import Drive, MassModel, SpeedControl
from rover_spatial.spatial_model import DEFAULT_CHASSIS_WIDTH, DEFAULT_TRACK, WHEEL_NAMES
from rover_spatial.spatial_multibody import (DEFAULT_HEADING_GAIN, MOUNTS, SpatialBlowUp,
                                             SpatialRover)

WHEEL_IDS = tuple(range(1, len(WHEEL_NAMES) + 1))
#: The lateral load inputs of one wheel (after LOAD_INPUTS, in SpatialRover's order):
#: connect from the WheelSoil outputs force.y, dFy_*, origin.vy.
LATERAL_INPUTS = (
    ("Fy", "N", "lateral soil force on wheel {i} along its axle, positive to its left"),
    ("dFy_dz", "N/m", "dFy/dz of the lateral soil force on wheel {i}"),
    ("dFy_dvx", "N.s/m", "dFy/dvx of the lateral soil force on wheel {i}"),
    ("dFy_dvz", "N.s/m", "dFy/dvz of the lateral soil force on wheel {i}"),
    ("dFy_dvy", "N.s/m", "dFy/dvy of the lateral soil force on wheel {i}"),
    ("vy0", "m/s", "lateral velocity of wheel {i} the lateral force was evaluated at"),
)
#: The wheel outputs: RoverPlanar's, and the lateral velocity.
SPATIAL_WHEEL_OUTPUTS = WHEEL_OUTPUTS + (
    ("vy", "m/s", "wheel centre velocity along the wheel's axle, positive to its left"),)
#: RoverPlanar's control parameters but its differential's ratio (the spatial rover has
#: the differential itself).
SPATIAL_CONTROL = tuple(p for p in CONTROL if p[0] != "differential.ratio")
#: The spatial rover's own parameters (name, default, unit, description, min, max).
SPATIAL = (
    ("track", DEFAULT_TRACK, "m", "lateral distance between the left and right wheel "
     "planes (our choice; the paper gives none)", 0.1, 10.0),
    ("chassis.width", DEFAULT_CHASSIS_WIDTH, "m", "chassis box width (roll and yaw "
     "inertia; our choice)", 0.01, 10.0),
    ("heading.kp", DEFAULT_HEADING_GAIN, "1/s", "heading loop gain: yaw rate per yaw "
     "error, by the sides' wheel speeds (0: off; our choice)", 0.0, 100.0),
)
CHASSIS_OUTPUTS = (
    ("chassis.x", "m", "chassis centroid x"), ("chassis.y", "m", "chassis centroid y"),
    ("chassis.z", "m", "chassis centroid z"),
    ("chassis.vx", "m/s", "chassis centroid forward speed along its heading"),
    ("chassis.vy", "m/s", "chassis centroid velocity y"),
    ("chassis.roll", "rad", "chassis roll, right side down positive"),
    ("chassis.pitch", "rad", "chassis pitch, nose up positive"),
    ("chassis.yaw", "rad", "chassis yaw from +x, to the left positive"),
    ("chassis.az", "m/s2", "centroid vertical acceleration, mean over the last step"),
    ("chassis.az_peak", "m/s2", "largest-magnitude internal-step centroid vertical "
                                "acceleration of the last step (signed)"),
    ("rocker.left", "rad", "left rocker angle relative to the chassis, front end up"),
    ("rocker.right", "rad", "right rocker angle relative to the chassis, front end up"),
    ("tipover.margin", "rad", "static tip-over margin: the smaller of the two sides' "
                              "force-angle measures with gravity alone (Papadopoulos and "
                              "Rey 1996; 0: tipping over)"),
    ("chassis.ax", "m/s2", "centroid acceleration along world x, mean over the last step"),
    ("chassis.ay", "m/s2", "centroid acceleration along world y, mean over the last step"),
)


#: The mount points' outputs: per point j, its accelerations along world x, y, z.
MOUNT_AXES = ("ax", "ay", "az")
MOUNT_OUTPUTS = tuple(f"mount[{j}].{axis}" for j in range(1, MOUNTS + 1) for axis in MOUNT_AXES)
#: The outputs _publish and the compiled step write, in their order (spatial_substeps.c,
#: spatial_step).
OUTPUTS = tuple(f"{prefix}[{i}].{key}" for i in WHEEL_IDS for prefix, key in (
    ("query", "x"), ("wheel", "x"), ("wheel", "z"), ("wheel", "vx"), ("wheel", "vz"),
    ("wheel", "omega"), ("wheel", "angle"), ("wheel", "vy"), ("motor", "torque"))
) + tuple(name for name, *_ in CHASSIS_OUTPUTS) + MOUNT_OUTPUTS


class RoverSpatial(RoverSlave):
    description = ("Spatial six-wheel rocker-bogie rover (MuJoCo): wheel loads in, wheel "
                   "states, chassis attitude and centroid acceleration out")
    can_handle_state = True
    blow_up_error = SpatialBlowUp

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, default, unit, text, lo, hi in GEOMETRY + MASSES + SPATIAL_CONTROL + SPATIAL:
            self.parameter(name, default, unit=unit, description=text, min=lo, max=hi)
        self.parameter("speed_control.mode", 1, kind=int, min=0, max=1,
                       description="0: each wheel's spin follows speed_command / wheel "
                                   "radius (and the heading loop); 1: the chassis forward "
                                   "speed follows speed_command (cascade PI)")
        self.register_wheels(WHEEL_IDS, LOAD_INPUTS + LATERAL_INPUTS, SPATIAL_WHEEL_OUTPUTS)
        for name, unit, text in CHASSIS_OUTPUTS:
            self.output(name, unit=unit, description=text)
        for j in range(1, MOUNTS + 1):
            for axis, text in (("x", "forward"), ("y", "to the left"), ("z", "up")):
                self.parameter(f"mount[{j}].{axis}", 0.0, unit="m", min=-10.0, max=10.0,
                               description=f"mount point {j}: {axis} in the chassis frame "
                                           f"from the chassis centre of mass, {text} "
                                           "(default 0: the centroid)")
        for j in range(1, MOUNTS + 1):
            for axis, text in zip(MOUNT_AXES, ("x", "y", "z")):
                self.output(f"mount[{j}].{axis}", unit="m/s2",
                            description=f"mount point {j}: acceleration along world {text}, "
                                        "mean over the last step (rigid chassis)")
        self.rover = None
        self._blow_up = None

    def build(self):
        speed_control = (SpeedControl(self["speed_control.kp"], self["speed_control.ki"],
                                      self["speed_control.slip_max"])
                         if self["speed_control.mode"] == 1 else None)
        self.rover = SpatialRover(
            Linkage(**table_fields(self, GEOMETRY)), MassModel(**table_fields(self, MASSES)),
            Drive(self["motors.kp"], self["motors.ki"], self["motors.torque_max"]),
            gravity=self["gravity"], dt_max=self["step.internal"], x_rear=self["initial.x"],
            z_axle=self["initial.z"], speed_control=speed_control, track=self["track"],
            chassis_width=self["chassis.width"], heading_gain=self["heading.kp"],
            mounts=[tuple(self[f"mount[{j}].{a}"] for a in "xyz") for j in range(1, MOUNTS + 1)])
        self._blow_up = None

    def setup(self):
        self.build()
        self._publish(0.0, 0.0, [0.0] * len(WHEEL_IDS), (0.0, 0.0), [0.0] * len(MOUNT_OUTPUTS))

    def step(self, t, h):
        step = self.advance_rover(t, h)
        self._publish(step.az_mean, step.az_peak, step.torque_mean, step.horizontal,
                      step.mounts)

    def native_step(self):
        """The compiled step (SpatialRover.compiled_step): the outputs of _publish, in
        OUTPUTS' order (RoverSlave.rover_native_step)."""
        inputs = ("speed_command",) + tuple(f"wheel[{i}].{key}" for i in WHEEL_IDS
                                            for key, *_ in LOAD_INPUTS + LATERAL_INPUTS)
        return self.rover_native_step(inputs, OUTPUTS)

    def _publish(self, az, az_peak, torques, horizontal, mounts):
        rover = self.rover
        published = []
        for i, torque in zip(WHEEL_IDS, torques):
            x, _, z, vx, vy, vz, omega, angle = rover.wheel_state(i - 1)
            published += [x, x, z, vx, vz, omega, angle, vy, torque]
        x, y, z, _, vy, _, roll, pitch, yaw = rover.chassis_state()
        published += [x, y, z, rover.forward_speed(), vy, roll, pitch, yaw, az, az_peak,
                      *rover.rocker_angles(), min(rover.tipover_margins()), *horizontal,
                      *mounts]
        self._values.update(zip(OUTPUTS, published))
