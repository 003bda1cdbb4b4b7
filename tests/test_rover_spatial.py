"""The spatial rover's multibody core (fmus/rover_spatial, issue 28): its mass
properties, gravity, static wheel loads against the planar side's, roll on a raised
side, the differential, and its state round trip. The ground is a linear spring-damper
under each wheel, evaluated at every communication step and handed over as the
interface's load and Jacobian (the wheel_soil FMU's place)."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "fmus"))

from rover_planar.linkage import Linkage, two_bar_link  # noqa: E402
from rover_planar.multibody import PlanarRover  # noqa: E402
from rover_planar.rover_types import Drive, MassModel, SpeedControl  # noqa: E402
from rover_spatial.spatial_model import (DEFAULT_TRACK, WHEEL_NAMES, box_inertia,  # noqa: E402
                                         planar_link_inertia)
from rover_spatial.spatial_multibody import (LOAD_VALUES, PLANAR_VALUES,  # noqa: E402
                                             SpatialRover, euler_angles)
from rover_spatial.wheel_load import SOIL_LAW_SIZE  # noqa: E402

#: RoverPlanar's defaults (its readme).
LINKAGE = Linkage(wheel_radius=0.15, rocker_front=0.5, rocker_rear=0.25,
                  rocker_pivot_height=0.25, bogie_front=0.25, bogie_rear=0.25,
                  bogie_pivot_height=0.15)
MASSES = MassModel(side_mass=60.0, wheel_mass=2.0, wheel_inertia=0.02, rocker_mass=3.0,
                   bogie_mass=2.0, chassis_length=1.0, chassis_height=0.4,
                   chassis_cg_x=0.0, chassis_cg_height=0.1)
DRIVE = Drive(kp=50.0, ki=250.0, torque_max=10.0)
GRAVITY = 1.62
START_Z = 0.146
#: The spring ground: stiffness [N/m], normal and longitudinal damping [N.s/m].
K, C, CX = 2e4, 300.0, 300.0
H = 0.005


def spring_load(z, vx, vz, omega, ground=0.0, vy=0.0):
    """The LOAD_VALUES load values of a wheel on a linear spring-damper ground at ``ground``:
    Fz = K (ground + r - z) - C vz, Fx = -CX vx, Fy = -CX vy, with their Jacobian,
    expanded about the wheel state itself (a Gauss-Seidel exchange)."""
    origin = [z, vx, vz, omega] + [0.0] * SOIL_LAW_SIZE
    penetration = ground + LINKAGE.wheel_radius - z
    if penetration <= 0.0:
        return [0.0] * 15 + origin + [0.0] * 5 + [vy]
    return ([-CX * vx, K * penetration - C * vz, 0.0, K, C, 0.0, -CX] + [0.0] * 8
            + origin + [-CX * vy, 0.0, 0.0, 0.0, -CX, vy])


def spatial(**kwargs):
    return SpatialRover(LINKAGE, MASSES, DRIVE, GRAVITY, 0.002, 0.0, START_Z, **kwargs)


def settle(rover, grounds, seconds=10.0):
    """Step ``rover`` (SpatialRover) at rest on the spring grounds (one height per
    wheel) for ``seconds``; returns the last step's loads."""
    for _ in range(round(seconds / H)):
        loads = []
        for i, ground in enumerate(grounds):
            _, _, z, vx, vy, vz, omega, _ = rover.wheel_state(i)
            loads.append(spring_load(z, vx, vz, omega, ground, vy))
        rover.advance(H, loads, 0.0)
    return loads


def test_the_rover_weighs_what_the_two_planar_sides_weigh():
    assert spatial().mass == pytest.approx(2.0 * MASSES.side_mass, rel=1e-12)


def test_a_link_in_its_plane_has_the_planar_pitch_inertia_and_the_plane_body_laws():
    hub, a, b = (0.0, 0.25), (0.5, 0.0), (-0.25, 0.15)
    com, (ixx, iyy, izz, ixy, ixz, iyz) = planar_link_inertia(hub, a, b, 3.0)
    planar_com, planar_iyy = two_bar_link(hub, a, b, 3.0)
    assert com == planar_com and iyy == pytest.approx(planar_iyy, rel=1e-12)
    assert ixy == iyz == 0.0 and iyy == ixx + izz
    # one horizontal bar and one vertical bar of equal length: by hand
    com, (ixx, iyy, izz, _, ixz, _) = planar_link_inertia((0.0, 0.0), (1.0, 0.0),
                                                          (0.0, 1.0), 2.0)
    assert com == pytest.approx((0.25, 0.25))
    # each bar 1 kg: I_xx = 1 (1/12) + 1 (0.25^2) + 1 (0.25^2) [the vertical bar's own
    # 1/12 about x, both centres 0.25 from the link's in z]
    assert ixx == pytest.approx(1.0 / 12.0 + 2.0 * 0.0625)
    assert izz == pytest.approx(ixx)
    # I_xz = -sum m dx dz over the bars' centres (0.5, 0) and (0, 0.5) from (0.25, 0.25)
    assert ixz == pytest.approx(-(0.25 * -0.25 + -0.25 * 0.25))
    assert box_inertia(12.0, 1.0, 2.0, 3.0) == pytest.approx((13.0, 10.0, 5.0))


def test_without_ground_the_chassis_falls_at_lunar_gravity():
    rover = spatial()
    loads = [[0.0] * 15 + [rover.wheel_state(i)[2]] + [0.0] * (LOAD_VALUES - 16)
             for i in range(len(WHEEL_NAMES))]
    for _ in range(20):
        step = rover.advance(H, loads, 0.0)
        assert step.az_mean == pytest.approx(-GRAVITY, rel=1e-12)
        assert step.az_peak == pytest.approx(-GRAVITY, rel=1e-12)
    assert rover.chassis_state()[5] == pytest.approx(-GRAVITY * 20 * H, rel=1e-12)


def test_static_wheel_loads_sum_to_the_weight_and_are_the_planar_sides():
    """Issue 28: static wheel loads sum to the weight within 1 %; on level ground each
    side carries what the planar side carries, wheel by wheel."""
    rover = spatial()
    loads = settle(rover, [0.0] * 6)
    vertical = [load[1] for load in loads]
    assert sum(vertical) == pytest.approx(2.0 * MASSES.side_mass * GRAVITY, rel=1e-3)
    planar = PlanarRover(LINKAGE, MASSES, DRIVE, GRAVITY, 1.0, 0.002, 10, 0.0, START_Z)
    for _ in range(2000):
        planar_loads = [spring_load(*planar.wheel_state(i)[1:5])[:PLANAR_VALUES] for i in range(3)]
        planar.advance(H, planar_loads, 0.0)
    planar_vertical = [load[1] for load in planar_loads]
    assert vertical[:3] == pytest.approx(planar_vertical, rel=1e-4)
    assert vertical[3:] == pytest.approx(planar_vertical, rel=1e-4)
    # front wheels carry less than the bogie's: the geometry's, not a tie
    assert vertical[0] < vertical[1]


def test_a_raised_side_rolls_the_chassis_by_its_height_over_the_track():
    rover = spatial()
    rise = 0.05
    loads = settle(rover, [rise] * 3 + [0.0] * 3)
    roll = rover.chassis_state()[6]
    # the left side up: the right side down, positive roll; the springs' deflections
    # differ a little with the load transfer
    assert roll == pytest.approx(math.asin(rise / DEFAULT_TRACK), rel=0.02)
    vertical = [load[1] for load in loads]
    assert sum(vertical) == pytest.approx(2.0 * MASSES.side_mass * GRAVITY, rel=1e-3)
    # the centre of mass above the contact plane moves downhill: the low side carries more
    assert sum(vertical[3:]) > sum(vertical[:3])


def test_the_differential_holds_the_rockers_opposite_and_the_chassis_between():
    """A bump under the left front wheel alone: the left rocker turns front-up, the
    right one as much front-down, and the chassis pitches half the left rocker's world
    angle (the mean of the two rockers')."""
    rover = spatial()
    settle(rover, [0.04, 0.0, 0.0, 0.0, 0.0, 0.0])
    left, right = rover.rocker_angles()
    assert left > 0.01
    assert right == pytest.approx(-left, rel=1e-4)
    pitch = rover.chassis_state()[7]
    assert pitch == pytest.approx(0.5 * ((pitch + left) + (pitch + right)), abs=1e-6)
    # one raised wheel lifts its side: the chassis rolls
    assert rover.chassis_state()[6] > 1e-3


def test_euler_angles_of_known_rotations():
    half = math.radians(10.0) / 2.0
    assert euler_angles((math.cos(half), math.sin(half), 0.0, 0.0)) == pytest.approx(
        (math.radians(10.0), 0.0, 0.0))
    # a rotation about +y lowers the nose: pitch (nose up) is minus it
    assert euler_angles((math.cos(half), 0.0, math.sin(half), 0.0)) == pytest.approx(
        (0.0, -math.radians(10.0), 0.0))
    assert euler_angles((math.cos(half), 0.0, 0.0, math.sin(half))) == pytest.approx(
        (0.0, 0.0, math.radians(10.0)))


def test_a_restored_state_repeats_the_steps_bit_for_bit():
    rover = spatial()
    settle(rover, [0.0, 0.01, 0.0, 0.0, 0.0, 0.02], seconds=0.5)

    def drive(steps):
        out = []
        for _ in range(steps):
            loads = [spring_load(*(lambda s: (s[2], s[3], s[5], s[6], 0.0, s[4]))(
                rover.wheel_state(i))) for i in range(6)]
            step = rover.advance(H, loads, 200.0 / 3600.0)
            out.append((step.az_mean, step.az_peak, *step.torque_mean,
                        *rover.chassis_state()))
        return out

    state = rover.get_state()
    first = drive(40)
    rover.set_state(state)
    assert drive(40) == first


def test_bad_loads_name_the_expected_shape():
    rover = spatial()
    with pytest.raises(ValueError, match=f"6 wheels of {LOAD_VALUES} values"):
        rover.advance(H, [[0.0] * 22] * 6, 0.0)
    with pytest.raises(ValueError, match="internal step"):
        SpatialRover(LINKAGE, MASSES, DRIVE, GRAVITY, 0.0, 0.0, START_Z)
    with pytest.raises(ValueError, match="track"):
        spatial(track=-1.0)
    assert np.isfinite(rover.chassis_state()).all()


#: The traction ground: Fx = CT (r omega - vx), a linear slip law that lets the motors
#: drive the rover [N.s/m].
CT = 400.0


def traction_load(z, vx, vz, omega, vy):
    """spring_load with a tangential force that follows the rim's slip velocity, and
    the moment it puts on the wheel (My = -r Fx), with their Jacobian."""
    r = LINKAGE.wheel_radius
    load = spring_load(z, vx, vz, omega, 0.0, vy)
    if load[1] == 0.0:
        return load
    fx = CT * (r * omega - vx)
    load[0], load[6], load[8] = fx, -CT, CT * r
    load[2], load[12], load[14] = -r * fx, r * CT, -r * r * CT
    return load


def drive(rover, seconds, speed=200.0 / 3600.0):
    for _ in range(round(seconds / H)):
        loads = []
        for i in range(6):
            _, _, z, vx, vy, vz, omega, _ = rover.wheel_state(i)
            loads.append(traction_load(z, vx, vz, omega, vy))
        rover.advance(H, loads, speed)


def test_the_drive_reaches_the_commanded_speed_straight_ahead():
    rover = spatial(speed_control=SpeedControl(kp=0.2, ki=0.5, slip_max=0.5))
    settle(rover, [0.0] * 6, seconds=2.0)
    drive(rover, 20.0)
    assert rover.forward_speed() == pytest.approx(200.0 / 3600.0, rel=0.02)
    x, y, *_, yaw = rover.chassis_state()
    assert abs(y) < 1e-9 and abs(yaw) < 1e-9


def yawed(rover, angle):
    state = rover.get_state()
    state["qpos"][3:7] = [math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)]
    rover.set_state(state)


@pytest.mark.parametrize("gain, turns_back", [(1.0, True), (0.0, False)])
def test_the_heading_loop_turns_a_yawed_rover_back(gain, turns_back):
    rover = spatial(heading_gain=gain)
    settle(rover, [0.0] * 6, seconds=2.0)
    yawed(rover, 0.05)
    settle(rover, [0.0] * 6, seconds=1.0)
    drive(rover, 10.0)
    yaw = rover.chassis_state()[8]
    if turns_back:
        assert yaw < 0.5 * 0.05
    else:
        assert yaw == pytest.approx(0.05, rel=0.05)


def test_the_soil_resists_a_side_slip():
    """A rover set sliding sideways at 5 cm/s on level ground: the lateral force brings
    it to rest (about m / (6 CX) = 0.07 s)."""
    rover = spatial()
    settle(rover, [0.0] * 6, seconds=2.0)
    state = rover.get_state()
    state["qvel"][1] = 0.05
    rover.set_state(state)
    settle(rover, [0.0] * 6, seconds=1.0)
    assert abs(rover.chassis_state()[4]) < 1e-4
    assert 0.0 < rover.chassis_state()[1] < 0.05 * 0.2


def test_the_tipover_margin_by_hand_and_on_a_raised_side():
    """Level: atan((b/2) / h), h the centre of mass above the wheel bottoms; a side raised
    by 5 cm rolls the rover by asin(0.05 / b) towards the other side, whose margin drops
    by that roll and this side's grows by it."""
    from rover_spatial.spatial_multibody import tipover_margin
    assert tipover_margin((0, 0, 0.4), (1, 0.5, 0), (-1, 0.5, 0), (1, -0.5, 0)) == \
        pytest.approx(math.atan2(0.5, 0.4))
    assert tipover_margin((0, 0.6, 0.4), (1, 0.5, 0), (-1, 0.5, 0), (1, -0.5, 0)) < 0.0
    rover = spatial()
    settle(rover, [0.0] * 6)
    left, right = rover.tipover_margins()
    assert left == pytest.approx(right, abs=1e-9)
    # body 1, the chassis, roots the rover: its subtree centre of mass is the rover's
    com_height = rover.data.subtree_com[1][2] - (rover.wheel_state(0)[2] - 0.15)
    assert left == pytest.approx(math.atan2(DEFAULT_TRACK / 2, com_height), rel=1e-3)
    raised = spatial()
    settle(raised, [0.05] * 3 + [0.0] * 3)
    roll = math.asin(0.05 / DEFAULT_TRACK)
    new_left, new_right = raised.tipover_margins()
    assert new_right == pytest.approx(right - roll, abs=0.01)
    assert new_left == pytest.approx(left + roll, abs=0.01)


def test_the_compiled_internal_steps_are_the_python_ones_bit_for_bit():
    """spatial_substeps.c against SpatialRover._python_substeps: two rovers, one each
    way, driven from their own states over a raised wheel, an odd step sequence (every
    internal-step count from 1 to 4, a step the velocity bound cuts) and a lateral
    force and, on three wheels, the mobilisation's law: every output of every step
    equal."""
    from rover_planar.rover_types import SpeedControl as Loop
    rovers = [spatial(native=False, speed_control=Loop(0.2, 0.5, 0.5)),
              spatial(native=True, speed_control=Loop(0.2, 0.5, 0.5))]
    assert [r.native for r in rovers] == [False, True]
    records = []
    for rover in rovers:
        record = []
        for k in range(300):
            loads = []
            for i in range(6):
                _, _, z, vx, vy, vz, omega, _ = rover.wheel_state(i)
                load = traction_load(z, vx, vz, omega, vy + 0.002 * (i - 2.5))
                if load[1] > 0.0 and i % 2:  # the mobilisation's law on three wheels
                    law = 15 + 4 + 3
                    load[law:law + 7] = [12.0, 20.0, 40.0, 4.0, LINKAGE.wheel_radius, 0.05,
                                         0.01]
                if i == 0 and k > 100:
                    load[1] += 5.0                  # a bump under the front left wheel
                loads.append(load)
            h = (0.0021, 0.0047, 0.0063, 0.0079)[k % 4]
            step = rover.advance(h, loads, 200.0 / 3600.0)
            record.append((step.az_mean, step.az_peak, *step.torque_mean,
                           *rover.chassis_state(), *rover.tipover_margins(),
                           *(v for i in range(6) for v in rover.wheel_state(i))))
        records.append(record)
    assert records[0] == records[1]


def test_mount_points_move_with_the_rigid_chassis():
    """A point at the centre of mass has the chassis' accelerations; the velocity of a
    point fixed to the chassis (spatial_multibody.point_velocity, from the free joint's
    velocities) is the rate of its position (the chassis' position plus R r) over a
    10 us step of a rover that falls and tumbles freely."""
    from rover_spatial.spatial_multibody import point_velocity
    points = [(0.0, 0.0, 0.0), (0.0, 0.5, 0.0), (0.3, -0.2, 0.25), (0.0, 0.0, 0.0)]
    rover = spatial(mounts=points)
    state = rover.get_state()
    state["qvel"][3:6] = [1.0, 0.5, -0.3]  # angular velocity, body axes
    rover.set_state(state)
    no_load = [[0.0] * 15 + [rover.wheel_state(i)[2]] + [0.0] * (LOAD_VALUES - 16) for i in range(6)]
    step = rover.advance(0.001, no_load, 0.0)
    assert step.mounts[0:3] == pytest.approx((*step.horizontal, step.az_mean), abs=1e-12)

    def position_and_velocity(point):
        data = rover.data
        R = np.array(data.xmat[1]).reshape(3, 3)  # body 1: the chassis
        return (np.array(data.xpos[1]) + R @ np.array(point),
                np.array(point_velocity(data.qvel, data.xmat[1], point)))
    h = 1e-5
    for point in points[1:3]:
        x0, v0 = position_and_velocity(point)
        rover.advance(h, no_load, 0.0)
        x1, v1 = position_and_velocity(point)
        # semi-implicit Euler moves the bodies with the velocities at the step's end
        assert (x1 - x0) / h == pytest.approx(v1, abs=1e-5)  # omega^2 r h / 2: 4e-6
