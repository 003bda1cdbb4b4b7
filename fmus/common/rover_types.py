"""The rovers' settings as dataclasses: the masses and inertias of one side, the
motor controllers, the outer speed loop; and what a communication step reports. One file (fmus/common/rover_types.py), in
rover_planar and rover_spatial through symlinks (the spatial rover is two of the planar
rover's sides).
"""
import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class MassModel:
    """Masses and inertias of one side of the rover.

    Attributes
    ----------
    side_mass : float
        Mass carried by this side: half the rover [kg].
    wheel_mass : float
        Mass of one wheel with its drive at the axle [kg].
    wheel_inertia : float
        Spin inertia of one wheel [kg.m2].
    rocker_mass, bogie_mass : float
        Link masses [kg].
    chassis_length, chassis_height : float
        Dimensions of the box that gives the chassis pitch inertia [m].
    chassis_cg_x : float
        Chassis centre of mass ahead of the rocker pivot [m].
    chassis_cg_height : float
        Chassis centre of mass above the rocker pivot [m].
    """
    side_mass: float
    wheel_mass: float
    wheel_inertia: float
    rocker_mass: float
    bogie_mass: float
    chassis_length: float
    chassis_height: float
    chassis_cg_x: float
    chassis_cg_height: float

    @property
    def chassis_mass(self):
        """The side's mass less the wheels and links [kg]."""
        return self.side_mass - 3.0 * self.wheel_mass - self.rocker_mass - self.bogie_mass

    def __post_init__(self):
        for name, unit in (("side_mass", "kg"), ("wheel_mass", "kg"), ("wheel_inertia", "kg.m2"),
                           ("rocker_mass", "kg"), ("bogie_mass", "kg")):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name.replace('_', ' ')} {value} {unit} is out of range: "
                                 "must be > 0")
        if not self.chassis_mass > 0.0:
            raise ValueError(
                f"side mass {self.side_mass} kg is out of range: must exceed three wheels, "
                f"rocker and bogie ({self.side_mass - self.chassis_mass:g} kg)")


@dataclass(frozen=True)
class Drive:
    """Speed controller settings, shared by the three wheel motors.

    Attributes
    ----------
    kp : float
        Proportional gain [N.m.s/rad].
    ki : float
        Integral gain [N.m/rad].
    torque_max : float
        Torque limit of each motor [N.m].
    """
    kp: float
    ki: float
    torque_max: float


@dataclass(frozen=True)
class SpeedControl:
    """Settings of the outer vehicle-speed loop (drive.VehicleSpeedPI).

    Attributes
    ----------
    kp : float
        Proportional gain [1] (rim speed per speed error).
    ki : float
        Integral gain [1/s].
    slip_max : float
        Largest slip the loop may command [1], in [0, 1).
    """
    kp: float
    ki: float
    slip_max: float


@dataclass
class StepSummary:
    """What happened inside the last communication step.

    Attributes
    ----------
    az_mean : float
        Chassis centroid vertical acceleration, velocity change over the step / h [m/s2].
    az_peak : float
        Internal-step chassis vertical acceleration of largest magnitude, signed [m/s2].
    torque_mean : list of float
        Mean drive torque of each wheel over the step [N.m], positive forward rolling.
    mounts : list of float
        ax, az of each mount point in turn, step means [m/s2] (rover_planar's
        mounts.mount_accelerations; none for the spatial rover).
    horizontal : tuple of float
        The spatial rover's centroid accelerations along world x and y, velocity change
        over the step / h [m/s2] (empty for the planar rover).
    """
    az_mean: float
    az_peak: float
    torque_mean: list
    mounts: list = field(default_factory=list)
    horizontal: tuple = ()
