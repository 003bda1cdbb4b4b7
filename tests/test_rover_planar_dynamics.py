"""RoverPlanar dynamics in-process, on the stand-in ground of tests/rover_planar_standin.py:
static load split, speed following, linkage kinematics, accelerations, independence
of instances, determinism."""
import math

import numpy as np
import pytest

from rover_planar.rover_interface import SPEED_200_M_PER_H
from rover_planar_standin import StandInGround, drive, make_rover

WHEEL_IDS = (1, 2, 3)


def wheel_centres(model):
    return {i: (model[f"wheel[{i}].x"], model[f"wheel[{i}].z"]) for i in WHEEL_IDS}


def lever_rule_loads(model):
    """Normal loads of the level rover from the statics of its rigid parts [N].

    Unknowns: the vertical forces P1, P2, P3 of the wheels on their links and the
    force R of the bogie on the rocker at the bogie pivot. Chassis and rocker form one
    body (their relative pitch carries no load: the chassis centre of mass lies on the
    differential's neutral axis or the differential is rigid); wheel i carries
    N_i = P_i + m_wheel g. Horizontal positions only (level rover).
    """
    g = model["gravity"]
    rover = model.rover
    x = {i: model[f"wheel[{i}].x"] for i in WHEEL_IDS}
    x_bogie_pivot = x[3] + model["bogie.rear"]
    m_c, m_r, m_b = rover.chassis.mass, rover.rocker.mass, rover.bogie.mass
    x_c, x_r, x_b = rover.chassis.position.x, rover.rocker.position.x, rover.bogie.position.x
    # rows: rocker+chassis force, moment about x = 0; bogie force, moment about x = 0
    a = np.array([[1.0, 0.0, 0.0, 1.0],
                  [x[1], 0.0, 0.0, x_bogie_pivot],
                  [0.0, 1.0, 1.0, -1.0],
                  [0.0, x[2], x[3], -x_bogie_pivot]])
    b = g * np.array([m_c + m_r, m_c * x_c + m_r * x_r, m_b, m_b * x_b])
    p = np.linalg.solve(a, b)
    return p[:3] + model["wheels.mass"] * g


@pytest.mark.parametrize("settings", [
    {},
    {"chassis.cg_x": 0.12},
    {"differential.ratio": 0.5},
    {"rocker.front": 0.6, "bogie.front": 0.3, "bogie.rear": 0.2, "chassis.cg_x": -0.05},
])
def test_static_equilibrium_splits_the_weight_by_the_lever_rule(settings):
    model = make_rover(**settings)
    expected = lever_rule_loads(model)   # at the reference configuration
    history = drive(model, StandInGround(), t_end=4.0, record=("chassis.az", "chassis.vx"))
    loads = np.array([history[f"wheel[{i}].Fz"][-1] for i in WHEEL_IDS])
    weight = model["side.mass"] * model["gravity"]
    assert loads.sum() == pytest.approx(weight, rel=1e-3)
    assert loads == pytest.approx(expected, rel=1e-3)
    assert abs(history["chassis.az"][-1]) < 1e-6 and abs(history["chassis.vx"][-1]) < 1e-6
    assert model.rover.joint_gap() < 1e-6


def test_offset_centre_of_mass_moves_load_forward():
    # a check that the lever rule above is not trivially equal loads
    even = lever_rule_loads(make_rover())
    forward = lever_rule_loads(make_rover(**{"chassis.cg_x": 0.12}))
    assert forward[0] > even[0] + 3.0 and forward[2] < even[2] - 1.0


@pytest.mark.parametrize("mode", [0, 1])
def test_speed_command_step_is_followed(mode):
    """Mode 0: the wheels' spin follows the command; mode 1: the chassis speed does (on
    the slip-free stand-in traction both end at the command)."""
    model = make_rover(**{"speed_control.mode": mode})
    v = SPEED_200_M_PER_H
    history = drive(model, StandInGround(traction=50.0), t_end=12.0,
                    speed=lambda t: 0.0 if t < 1.0 else v,
                    record=("chassis.vx", "wheel[1].omega", "wheel[3].omega"))
    time = np.array(history["time"])
    vx = np.array(history["chassis.vx"])
    # settling on the stiff stand-in only (the links move a little as the rover sinks)
    assert np.max(np.abs(vx[time <= 1.0])) < 2e-3 * v
    settled = time > 10.0
    assert vx[settled] == pytest.approx(v, rel=0.01)
    for i in (1, 3):
        omega = np.array(history[f"wheel[{i}].omega"])[settled]
        assert omega * model["wheels.radius"] == pytest.approx(v, rel=0.01)
    # it gets there: within 10 % of the command 3 s after the step (the vehicle lags
    # the rim by 0.4 s on this weak traction, which the outer loop's integral overshoots)
    assert vx[np.searchsorted(time, 4.0)] == pytest.approx(v, rel=0.1)


def test_motor_torque_respects_its_limit():
    model = make_rover(**{"motors.torque_max": 0.05})
    history = drive(model, StandInGround(traction=50.0), t_end=3.0,
                    speed=lambda t: SPEED_200_M_PER_H,
                    record=tuple(f"motor[{i}].torque" for i in WHEEL_IDS))
    torques = np.array([history[f"motor[{i}].torque"] for i in WHEEL_IDS])
    assert np.max(np.abs(torques)) <= 0.05 + 1e-15
    assert np.max(torques) == pytest.approx(0.05, rel=1e-12)   # the limit was reached


def predicted_link_angles(model, reference):
    """(rocker world rotation theta, bogie world rotation beta) [rad] from the wheel
    centres alone: the rigid bogie follows axles 2-3; its pivot goes with it; the rocker
    follows the line from the bogie pivot to axle 1."""
    now = wheel_centres(model)
    ref_pivot = (reference[3][0] + model["bogie.rear"],
                 reference[3][1] + model["bogie.pivot_height"])

    def direction(p, q):
        return math.atan2(q[1] - p[1], q[0] - p[0])

    beta = direction(now[3], now[2]) - direction(reference[3], reference[2])
    dx, dz = ref_pivot[0] - reference[2][0], ref_pivot[1] - reference[2][1]
    pivot = (now[2][0] + math.cos(beta) * dx - math.sin(beta) * dz,
             now[2][1] + math.sin(beta) * dx + math.cos(beta) * dz)
    theta = direction(pivot, now[1]) - direction(ref_pivot, reference[1])
    return theta, beta


@pytest.mark.parametrize("ratio", [1.0, 0.5])
@pytest.mark.parametrize("wheel, lift", [(1, 0.05), (3, 0.04), (2, 0.03)])
def test_lifting_a_wheel_turns_the_links_as_the_linkage_predicts(ratio, wheel, lift):
    model = make_rover(**{"differential.ratio": ratio})
    reference = wheel_centres(model)

    def heights(t):
        return tuple(lift * min(1.0, t / 2.0) if i == wheel else 0.0 for i in WHEEL_IDS)

    drive(model, StandInGround(), t_end=6.0, heights=heights)
    theta, beta = predicted_link_angles(model, reference)
    assert model["chassis.pitch"] == pytest.approx(ratio * theta, abs=1e-6)
    assert model["rocker.angle"] == pytest.approx((1.0 - ratio) * theta, abs=1e-6)
    assert model["bogie.angle"] == pytest.approx(beta - theta, abs=1e-6)
    assert abs(theta) > 0.02 or abs(beta) > 0.02   # the links did move


def test_front_lift_rotates_the_rocker_by_the_nominal_geometry():
    # the bogie stays level, the rocker turns about the bogie pivot until axle 1 is
    # `lift` higher: theta = asin((dz0 + lift)/d) - asin(dz0/d)
    lift = 0.05
    model = make_rover(**{"differential.ratio": 0.5})
    drive(model, StandInGround(), t_end=6.0, heights=lambda t: (lift * min(1.0, t / 2.0), 0.0, 0.0))
    dz0 = -model["bogie.pivot_height"]
    d = math.hypot(model["rocker.front"] + model["rocker.rear"], dz0)
    theta = math.asin((dz0 + lift) / d) - math.asin(dz0 / d)
    assert theta == pytest.approx(0.0662, abs=1e-3)
    assert model["rocker.angle"] == pytest.approx(0.5 * theta, rel=0.01)
    assert model["chassis.pitch"] == pytest.approx(0.5 * theta, rel=0.01)
    # the bogie stays level: relative to the rocker it turns back by theta
    assert model["bogie.angle"] == pytest.approx(-theta, rel=0.01)


def test_free_fall_acceleration_is_gravity():
    model = make_rover(**{"initial.z": 1.0})
    history = drive(model, StandInGround(), t_end=0.2, record=("chassis.az", "chassis.az_peak"))
    g = model["gravity"]
    assert history["chassis.az"] == pytest.approx([-g] * 20, rel=1e-12)
    assert history["chassis.az_peak"] == pytest.approx([-g] * 20, rel=1e-12)


def test_peak_bounds_mean_acceleration_in_a_drop():
    model = make_rover(**{"initial.z": 0.2})
    history = drive(model, StandInGround(), t_end=2.0, record=("chassis.az", "chassis.az_peak"))
    mean, peak = np.array(history["chassis.az"]), np.array(history["chassis.az_peak"])
    assert np.all(np.abs(peak) >= np.abs(mean) - 1e-12)
    assert np.max(np.abs(peak)) > 10 * model["gravity"]   # the landing is an impact
    assert np.max(np.abs(mean)) < np.max(np.abs(peak))


ROUGH = dict(heights=lambda t: (0.02 * math.sin(3.0 * t), 0.01 * math.sin(2.0 * t + 1.0), 0.0),
             speed=lambda t: SPEED_200_M_PER_H * min(1.0, t),
             record=("chassis.az", "chassis.az_peak", "chassis.pitch", "wheel[2].omega",
                     "motor[3].torque", "bogie.angle"))


def test_runs_are_deterministic():
    first = drive(make_rover(), StandInGround(traction=50.0), t_end=3.0, **ROUGH)
    second = drive(make_rover(), StandInGround(traction=50.0), t_end=3.0, **ROUGH)
    assert first == second   # bit for bit


def test_instances_do_not_share_state():
    alone = drive(make_rover("a"), StandInGround(traction=50.0), t_end=2.0, **ROUGH)
    a, b = make_rover("a"), make_rover("b", **{"gravity": 3.0, "initial.x": 5.0})
    ground = StandInGround(traction=50.0)
    interleaved = {name: [] for name in alone}
    for k in range(200):
        t = k * 0.01
        other = drive(b, ground, t_end=t + 0.01, t_start=t, speed=lambda t: -0.1,
                      heights=lambda t: (0.0, 0.01 * min(1.0, t), 0.0))
        mine = drive(a, ground, t_end=t + 0.01, t_start=t, **ROUGH)
        for name in alone:
            interleaved[name] += mine[name]
        assert other["time"] == [pytest.approx(t + 0.01)]
    assert interleaved == alone


@pytest.mark.parametrize("short", [1e-3, 1e-4, 1e-5, 1e-6, 1.24e-10])
def test_a_short_step_does_not_corrupt_the_steps_after_it(short):
    """One step of ``short`` at t = 2 s among 5 ms steps (a variable-step host, or the
    last step of one that sums its time): the chassis acceleration in the 0.25 s after
    it stays within 10 % of the same run's without it, and the short step itself is
    accepted (below 1 ns nothing moves in it: multibody.TINY_STEP). Before the warm start
    was held (PlanarRover._hold_warm_start) the acceleration after a 1e-5 s step rang at
    11 m/s2 and a 1e-6 s step blew up."""
    ground = StandInGround(stiffness=2e4, damping=300.0, traction=300.0)
    bumps = dict(heights=lambda t: (0.01 * math.sin(3.0 * t), 0.0, 0.005 * math.sin(2.0 * t)),
                 speed=lambda t: SPEED_200_M_PER_H, record=("chassis.az",))
    plain = drive(make_rover(), ground, None, steps=[0.005] * 450, **bumps)
    odd = drive(make_rover(), ground, None, steps=[0.005] * 400 + [short] + [0.005] * 50,
                **bumps)
    after = np.abs(odd["chassis.az"][401:451])
    reference = np.abs(plain["chassis.az"][400:450])
    assert np.max(after) <= 1.1 * np.max(reference) + 1e-4
    assert math.isfinite(odd["chassis.az"][400])
    if short < 1e-9:   # multibody.TINY_STEP: nothing moves, the outputs are held
        assert odd["chassis.az"][400] == odd["chassis.az"][399]


#: A loaded, rolling rover on a wavy stand-in ground (tests/test_rover_planar_fmu.py's RUN).
WAVY = dict(heights=lambda t: (0.02 * math.sin(4.0 * t), 0.0, 0.01 * math.sin(3.0 * t)),
            speed=lambda t: SPEED_200_M_PER_H)


def test_a_step_split_in_two_very_short_ones_moves_the_rover_alike():
    """A variable-step host halves a step to estimate its error. Chipmunk's joint solver
    removes a fraction of the joints' velocity error in every step however short, so at
    its 10 iterations two consecutive steps of 5e-7 s discarded (1450 m/s2 read from a
    finite velocity change). In communication steps shorter than 1e-4 s it now runs 100
    iterations: after 0.5 s of 5 ms steps, one step of 1e-6 s and two of 5e-7 s leave
    every wheel's velocities within 1e-6 m/s (rad/s) of each other, and the 5 ms step
    after them gives the chassis acceleration of a run without them within 0.1 m/s2
    (measured: 0.001 after the one step, 0.092 after the two, of -0.526 m/s2)."""
    ground = StandInGround(traction=50.0)
    rovers = []
    for steps in ([], [1e-6], [5e-7, 5e-7]):
        model = make_rover()
        drive(model, ground, t_end=0.5, h=0.005, **WAVY)
        if steps:
            drive(model, ground, None, t_start=0.5, steps=steps, **WAVY)
        rovers.append(model)
    names = [f"wheel[{i}].{k}" for i in WHEEL_IDS for k in ("vx", "vz", "omega")]
    _, one, two = rovers
    assert max(abs(one[n] - two[n]) for n in names) < 1e-6
    after = []
    for model, start in zip(rovers, (0.5, 0.500001, 0.500001)):
        drive(model, ground, None, t_start=start, steps=[0.005], **WAVY)
        after.append(model["chassis.az"])
    assert all(abs(az - after[0]) < 0.1 for az in after[1:]), after


#: A stiff, elastic stand-in ground (the soil's elastic contact is some 6e5 N/m).
STIFF = StandInGround(stiffness=6e5, damping=2e3, traction=300.0, unload=6e5)


@pytest.mark.parametrize("short", [1e-6, 2.8e-7, 5e-8])
def test_a_short_step_after_long_ones_reads_the_acceleration_in_it(short):
    """An error-controlled host shortens a step after 5 ms ones (PyFMI's Master tried
    2.8e-7 s at t = 23.17 s of the archive's case). Chipmunk's solver leaves the joints a
    velocity error after a 5 ms step, which a short step removed and read as its own
    acceleration (this test measured -91, -330 and a discard at -1855 m/s2 at these
    steps); the joints are now settled first (multibody.SETTLE_STEP): the chassis
    and a mount point read the same acceleration at every such step, that of the motion
    (about 1.5 m/s2 here)."""
    model = make_rover(**{"mount[1].x": 0.2, "mount[1].z": 0.3})
    drive(model, STIFF, t_end=2.0, h=0.005, **WAVY)
    step = drive(model, STIFF, None, t_start=2.0, steps=[short],
                 record=("chassis.az", "mount[1].az"), **WAVY)
    reference = make_rover(**{"mount[1].x": 0.2, "mount[1].z": 0.3})
    drive(reference, STIFF, t_end=2.0, h=0.005, **WAVY)
    settled = drive(reference, STIFF, None, t_start=2.0, steps=[1e-5],
                    record=("chassis.az", "mount[1].az"), **WAVY)
    for name in ("chassis.az", "mount[1].az"):
        assert abs(step[name][0]) < 10.0, step
        assert step[name][0] == pytest.approx(settled[name][0], abs=0.05), (step, settled)
