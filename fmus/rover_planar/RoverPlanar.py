"""RoverPlanar FMU: one side of a rocker-bogie lunar rover in the x-z plane (pymunk).

See readme.md (parameters, sources of the numbers, definitions of the outputs, the
blow-up bound and why the FMU does not offer getFMUstate) and docs/architecture.md
(the interface contract).
"""

from pythonfmu import Fmi2Slave  # noqa: F401  (pythonfmu looks for it)

from rover_planar.linkage import Linkage
from rover_planar.mounts import MOUNTS
from rover_planar.multibody import TINY_STEP, BlowUp, PlanarRover
from rover_planar.rover_interface import (CONTROL, GEOMETRY, LOAD_INPUTS, MASSES,
                                          WHEEL_OUTPUTS, RoverSlave, table_fields)
from rover_planar.rover_types import Drive, MassModel, SpeedControl

WHEEL_IDS = (1, 2, 3)


class RoverPlanar(RoverSlave):
    description = ("Planar rocker-bogie half-rover (pymunk): wheel loads in, wheel states "
                   "and chassis centroid acceleration out")
    blow_up_error = BlowUp

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, default, unit, text, lo, hi in GEOMETRY + MASSES + CONTROL:
            self.parameter(name, default, unit=unit, description=text, min=lo, max=hi)
        self.parameter("solver.iterations", 10, kind=int,
                       description="pymunk joint solver iterations per internal step "
                                   "(at least 100 in communication steps shorter than "
                                   "1e-4 s)",
                       min=1, max=1000)
        self.parameter("speed_control.mode", 1, kind=int, min=0, max=1,
                       description="0: each wheel's spin follows speed_command / wheel "
                                   "radius; 1: the chassis forward speed follows "
                                   "speed_command (cascade PI)")
        self.register_wheels(WHEEL_IDS, LOAD_INPUTS, WHEEL_OUTPUTS)
        self.output("chassis.x", unit="m", description="chassis centroid x")
        self.output("chassis.z", unit="m", description="chassis centroid z")
        self.output("chassis.vx", unit="m/s", description="chassis centroid forward speed")
        self.output("chassis.pitch", unit="rad", description="chassis pitch, nose up positive")
        self.output("chassis.az", unit="m/s2",
                    description="centroid vertical acceleration, mean over the last step")
        self.output("chassis.az_peak", unit="m/s2",
                    description="largest-magnitude internal-step centroid vertical "
                                "acceleration of the last step (signed)")
        self.output("rocker.angle", unit="rad", description="rocker angle relative to the chassis")
        self.output("bogie.angle", unit="rad", description="bogie angle relative to the rocker")
        for j in range(1, MOUNTS + 1):
            self.parameter(f"mount[{j}].x", 0.0, unit="m", min=-10.0, max=10.0,
                           description=f"mount point {j}: x in the chassis frame from the "
                                       "chassis centre of mass, forward (default 0: the "
                                       "centroid)")
            self.parameter(f"mount[{j}].z", 0.0, unit="m", min=-10.0, max=10.0,
                           description=f"mount point {j}: z in the chassis frame, up")
        for j in range(1, MOUNTS + 1):
            for axis, text in (("ax", "forward"), ("az", "vertical")):
                self.output(f"mount[{j}].{axis}", unit="m/s2",
                            description=f"mount point {j}: world {text} acceleration, mean "
                                        "over the last step (rigid chassis: translation and "
                                        "pitch terms; rover_planar.mounts)")
        # the outputs _publish sets, in its order
        self._published = [name for i in WHEEL_IDS
                           for name in ((f"query[{i}].x",)
                                        + tuple(f"wheel[{i}].{key}" for key, *_ in WHEEL_OUTPUTS)
                                        + (f"motor[{i}].torque",))]
        self._published += ["chassis.x", "chassis.z", "chassis.vx", "chassis.pitch",
                            "chassis.az", "chassis.az_peak", "rocker.angle", "bogie.angle"]
        self._published += [f"mount[{j}].{axis}" for j in range(1, MOUNTS + 1)
                            for axis in ("ax", "az")]
        self.rover = None
        self._blow_up = None

    can_handle_state = True

    def build(self):
        linkage = Linkage(**table_fields(self, GEOMETRY))
        masses = MassModel(**table_fields(self, MASSES))
        drive = Drive(self["motors.kp"], self["motors.ki"], self["motors.torque_max"])
        speed_control = (SpeedControl(self["speed_control.kp"], self["speed_control.ki"],
                                      self["speed_control.slip_max"])
                         if self["speed_control.mode"] == 1 else None)
        self.rover = PlanarRover(linkage, masses, drive, gravity=self["gravity"],
                                 differential_ratio=self["differential.ratio"],
                                 dt_max=self["step.internal"],
                                 iterations=self["solver.iterations"],
                                 x_rear=self["initial.x"], z_axle=self["initial.z"],
                                 speed_control=speed_control,
                                 mounts=[(self[f"mount[{j}].x"], self[f"mount[{j}].z"])
                                         for j in range(1, MOUNTS + 1)])
        self._blow_up = None

    def setup(self):
        self.build()
        self._publish(0.0, 0.0, (0.0, 0.0, 0.0), [0.0] * (2 * MOUNTS))

    def native_step(self):
        """The compiled step (PlanarRover.compiled_step): the outputs of _publish, in
        its order (RoverSlave.rover_native_step)."""
        inputs = ("speed_command",) + tuple(f"wheel[{i}].{key}" for i in WHEEL_IDS
                                            for key, *_ in LOAD_INPUTS)
        return self.rover_native_step(inputs, self._published)

    def step(self, t, h):
        if h < TINY_STEP:
            return  # nothing moves in it; the outputs stay those of the last step
        summary = self.advance_rover(t, h)
        self._publish(summary.az_mean, summary.az_peak, summary.torque_mean, summary.mounts)

    def _publish(self, az, az_peak, torques, mounts):
        rover = self.rover
        front, middle, rear = map(rover.wheel_state, range(len(WHEEL_IDS)))
        x, z, vx, _, pitch = rover.chassis_state()
        self._values.update(zip(self._published, (
            front[0], *front, torques[0], middle[0], *middle, torques[1],
            rear[0], *rear, torques[2], x, z, vx, pitch, az, az_peak, *rover.link_angles(),
            *mounts)))
