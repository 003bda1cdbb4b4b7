"""rover_planar building blocks against hand calculations: link mass properties,
geometry checks, the wheel speed controller with the implicit spin, the vehicle speed
loop, the interface wheel load, step splitting and its stability bound."""
import math

import pytest

from rover_planar.drive import VehicleSpeedPI, WheelSpeedPI
from rover_planar.linkage import Linkage, box_pitch_inertia, two_bar_link
from rover_planar.multibody import PlanarRover
from rover_planar.rover_types import Drive, MassModel
from rover_planar.wheel_load import (LOAD_SIZE, MIN_INTERNAL_STEP, SOIL_LAW_SIZE,
                                     linearized_wheel_load, substep_count)

DEFAULT_LINKAGE = dict(wheel_radius=0.15, rocker_front=0.5, rocker_rear=0.25,
                       rocker_pivot_height=0.25, bogie_front=0.25, bogie_rear=0.25,
                       bogie_pivot_height=0.15)


# -- linkage ------------------------------------------------------------------------
def test_symmetric_two_bar_link_matches_hand_calculation():
    # inverted V: hub (0, 0.3), ends (-0.4, 0) and (0.4, 0): bars of 0.5 m, 1 kg each
    com, inertia = two_bar_link((0.0, 0.3), (-0.4, 0.0), (0.4, 0.0), 2.0)
    assert com == pytest.approx((0.0, 0.15), abs=1e-15)
    # each bar: m l^2/12 about its centre (0.2, 0.15) + m d^2 with d = 0.2 m
    assert inertia == pytest.approx(2 * (1.0 * 0.25 / 12 + 1.0 * 0.04), rel=1e-14)


def test_two_bar_link_mass_follows_bar_length():
    # bars of 1 m and 3 m along x from the hub: centre at (1 * 0.5 + 3 * (-1.5)) / 4
    com, inertia = two_bar_link((0.0, 0.0), (1.0, 0.0), (-3.0, 0.0), 4.0)
    assert com == pytest.approx((-1.0, 0.0))
    # one straight rod of 4 m, 4 kg, centre at -1: m L^2 / 12
    assert inertia == pytest.approx(4.0 * 16.0 / 12.0)


def test_box_pitch_inertia():
    assert box_pitch_inertia(12.0, 1.0, 0.5) == pytest.approx(1.25)
    with pytest.raises(ValueError, match="chassis height 0.0 m is out of range: must be > 0"):
        box_pitch_inertia(12.0, 1.0, 0.0)


def test_reference_points_and_wheelbase():
    linkage = Linkage(**DEFAULT_LINKAGE)
    pts = linkage.reference_points(x_rear=2.0, z_axle=0.15)
    assert pts["axle3"] == (2.0, 0.15)
    assert pts["axle2"] == pytest.approx((2.5, 0.15))
    assert pts["axle1"] == pytest.approx((3.0, 0.15))
    assert pts["bogie_pivot"] == pytest.approx((2.25, 0.30))
    assert pts["rocker_pivot"] == pytest.approx((2.5, 0.40))
    assert linkage.wheelbase == pytest.approx(1.0)


@pytest.mark.parametrize("change, text", [
    ({"bogie_front": 0.1, "bogie_rear": 0.1},
     "middle-rear axle spacing 0.2 m is out of range: must be at least the wheel diameter"),
    ({"rocker_front": 0.2}, "front-middle axle spacing 0.2 m is out of range"),
    ({"bogie_front": 0.9}, "bogie front 0.9 m is out of range: the middle axle must lie"),
    ({"rocker_pivot_height": -0.1}, "rocker pivot height -0.1 m is out of range: must be > 0"),
])
def test_bad_geometry_is_rejected_with_message(change, text):
    with pytest.raises(ValueError, match=text.replace("(", r"\(")):
        Linkage(**{**DEFAULT_LINKAGE, **change})


def test_chassis_mass_is_the_rest_of_the_side():
    masses = MassModel(side_mass=60.0, wheel_mass=2.0, wheel_inertia=0.02, rocker_mass=3.0,
                       bogie_mass=2.0, chassis_length=1.0, chassis_height=0.4,
                       chassis_cg_x=0.0, chassis_cg_height=0.1)
    assert masses.chassis_mass == pytest.approx(49.0)
    with pytest.raises(ValueError, match="side mass 10 kg is out of range: must exceed"):
        MassModel(10, 2.0, 0.02, 3.0, 2.0, 1.0, 0.4, 0.0, 0.1)
    with pytest.raises(ValueError, match="wheel mass 0.0 kg is out of range: must be > 0"):
        MassModel(60, 0.0, 0.02, 3.0, 2.0, 1.0, 0.4, 0.0, 0.1)


# -- speed controller ------------------------------------------------------------------
def test_pi_unsaturated_matches_hand_calculation():
    # kp dt / J = 2 * 0.01 / 0.02 = 1: the implicit proportional term halves the kick
    pi = WheelSpeedPI(kp=2.0, ki=4.0, torque_max=10.0, inertia=0.02)
    e, m, dt = 0.5, -0.3, 0.01
    expected = (2.0 * (e - dt * m / 0.02) + 4.0 * e * dt) / 2.0
    assert pi.step(1.0, 0.5, m, 0.0, dt) == pytest.approx((expected, m))
    assert pi.integral == pytest.approx(4.0 * e * dt)


def test_pi_with_load_slope_matches_hand_calculation():
    # slope -2 N.m.s/rad: effective inertia 0.02 + 2 * 0.01 = 0.04, kp dt / J' = 0.5
    pi = WheelSpeedPI(kp=2.0, ki=0.0, torque_max=10.0, inertia=0.02)
    e, m, dt = 0.5, -0.3, 0.01
    tau = (2.0 * e - 0.5 * m) / 1.5
    moment = m - 0.02 * (tau + m) / 0.04
    assert pi.step(1.0, 0.5, m, -2.0, dt) == pytest.approx((tau, moment))
    # a positive slope is held (explicit)
    assert pi.step(1.0, 0.5, m, 2.0, dt)[1] == m


def exact_spin_run(kp, slope, steps=2000, inertia=0.02, dt=1e-3, torque_max=1e9):
    """A wheel under a soil moment M = slope (omega - 1) - 1.5 [N.m], driven towards
    omega_ref = 1 by a P controller; the spin equation J domega/dt = tau + M is stepped
    with the moment the controller returns, as the rover does."""
    pi = WheelSpeedPI(kp=kp, ki=0.0, torque_max=torque_max, inertia=inertia)
    omega, history = 0.0, []
    for _ in range(steps):
        moment = slope * (omega - 1.0) - 1.5
        tau, applied = pi.step(1.0, omega, moment, slope, dt)
        new = omega + dt * (tau + applied) / inertia
        history.append((tau, applied, new))
        omega = new
    return history


def test_pi_and_load_slope_are_implicit_in_the_spin_rate():
    """The torque is the P-law at the end of the step and the applied moment the soil
    moment there (backward Euler), so the wheel lands where the implicit law says and
    stays monotone at any gain and load slope, including slopes for which the explicit
    step would diverge (|slope| dt / J = 5 and 50)."""
    for kp in (1.0, 40.0, 1e4):        # kp dt / J from 0.05 to 500
        for slope in (0.0, -100.0, -1000.0):
            history = exact_spin_run(kp, slope)
            for tau, applied, new in history:
                assert tau == pytest.approx(kp * (1.0 - new), rel=1e-9, abs=1e-9)
                assert applied == pytest.approx(slope * (new - 1.0) - 1.5, rel=1e-9, abs=1e-9)
            omegas = [new for *_, new in history]
            # steady state of a P controller against the load: kp (1 - w) = 1.5 - slope (w - 1)
            assert omegas[-1] == pytest.approx(1.0 - 1.5 / (kp - slope), rel=1e-6)
            diffs = [b - a for a, b in zip(omegas, omegas[1:])]
            assert all(d <= 1e-12 for d in diffs) or all(d >= -1e-12 for d in diffs)


def test_saturated_motor_stays_stable_under_a_stiff_load_slope():
    # the motor is saturated (no proportional stabilisation); |slope| dt / J = 12.5,
    # explicitly the spin error would grow by a factor 11.5 per step
    history = exact_spin_run(kp=1000.0, slope=-250.0, torque_max=0.5, steps=200)
    assert all(tau == 0.5 for tau, *_ in history[1:])
    omegas = [new for *_, new in history]
    assert all(0.0 <= w < 1.0 for w in omegas)
    # the torque limit against the load: 0.5 - 1.5 + 250 (1 - w) = 0
    assert omegas[-1] == pytest.approx(1.0 - 1.0 / 250.0, rel=1e-9)


def test_pi_saturates_without_winding_up():
    pi = WheelSpeedPI(kp=2.0, ki=4.0, torque_max=1.0, inertia=0.02)
    for _ in range(100):
        assert pi.step(10.0, 0.0, 0.0, 0.0, 0.01)[0] == 1.0
    # the integral froze while saturated: one step with zero error and load gives zero
    assert pi.integral == 0.0
    assert pi.step(0.0, 0.0, 0.0, 0.0, 0.01)[0] == 0.0
    assert pi.step(-10.0, 0.0, 0.0, 0.0, 0.01)[0] == -1.0


def test_pi_integral_removes_the_droop():
    inertia, dt, load = 0.02, 1e-3, -1.5
    pi = WheelSpeedPI(kp=50.0, ki=250.0, torque_max=10.0, inertia=inertia)
    omega = 0.0
    for _ in range(20000):
        tau, moment = pi.step(0.4, omega, load, 0.0, dt)
        omega += dt * (tau + moment) / inertia
    assert omega == pytest.approx(0.4, rel=1e-9)
    assert tau == pytest.approx(-load, rel=1e-9)


def test_pi_rejects_bad_settings():
    with pytest.raises(ValueError, match="motor torque limit 0.0 N.m is out of range: must be > 0"):
        WheelSpeedPI(1.0, 1.0, 0.0, 0.02)
    with pytest.raises(ValueError, match="proportional gain -1.0 N.m.s/rad is out of range"):
        WheelSpeedPI(-1.0, 1.0, 1.0, 0.02)
    with pytest.raises(ValueError, match="wheel inertia 0.0 kg.m2 is out of range"):
        WheelSpeedPI(1.0, 1.0, 1.0, 0.0)


# -- vehicle speed loop -------------------------------------------------------------------
def test_speed_loop_feeds_the_command_forward_and_integrates_the_error():
    loop = VehicleSpeedPI(kp=0.2, ki=0.5, slip_max=0.5)
    v_cmd, v, dt = 0.0556, 0.05, 0.01
    error = v_cmd - v
    assert loop.rim_speed(v_cmd, v, dt) == pytest.approx(v_cmd + 0.2 * error + 0.5 * error * dt)
    assert loop.integral == pytest.approx(0.5 * error * dt)


def test_speed_loop_supplies_the_rim_speed_the_slip_takes():
    """A plant whose speed is the rim speed times (1 - s): the loop settles at
    u = v_cmd / (1 - s), the vehicle at the command."""
    loop = VehicleSpeedPI(kp=0.2, ki=0.5, slip_max=0.5)
    v_cmd, slip, v = 0.0556, 0.08, 0.0
    for _ in range(5000):
        u = loop.rim_speed(v_cmd, v, 0.01)
        v += 0.01 / 0.05 * (u * (1.0 - slip) - v)   # 50 ms lag of the vehicle
    assert v == pytest.approx(v_cmd, rel=1e-6)
    assert u == pytest.approx(v_cmd / (1.0 - slip), rel=1e-6)


def test_speed_loop_is_bounded_and_does_not_wind_up():
    loop = VehicleSpeedPI(kp=0.2, ki=0.5, slip_max=0.5)
    v_cmd = 0.0556
    rims = [loop.rim_speed(v_cmd, 0.0, 0.01) for _ in range(3000)]   # a stuck vehicle
    # it asks for at most v_cmd / (1 - slip_max), and the integral stopped there
    assert max(rims) == rims[-1] == pytest.approx(2.0 * v_cmd)
    frozen = loop.integral
    assert frozen == pytest.approx(v_cmd - 0.2 * v_cmd, abs=0.5 * v_cmd * 0.01)
    # free again at the command: the output leaves the bound at once
    assert loop.rim_speed(v_cmd, v_cmd, 0.01) == pytest.approx(v_cmd + frozen)
    # never against the command, and holding at zero command
    assert VehicleSpeedPI(0.2, 0.5, 0.5).rim_speed(v_cmd, 1.0, 0.01) == 0.0
    assert VehicleSpeedPI(0.2, 0.5, 0.5).rim_speed(-v_cmd, 0.0, 0.01) == pytest.approx(
        -v_cmd - 0.2 * v_cmd - 0.5 * v_cmd * 0.01)
    assert VehicleSpeedPI(0.2, 0.5, 0.5).rim_speed(0.0, 0.03, 0.01) == 0.0


def test_speed_loop_rejects_bad_settings():
    with pytest.raises(ValueError, match="speed loop slip limit 1.0 is out of range"):
        VehicleSpeedPI(0.2, 0.5, 1.0)
    with pytest.raises(ValueError, match="speed loop integral gain -1.0 1/s is out of range"):
        VehicleSpeedPI(0.2, -1.0, 0.5)


# -- interface wheel load ---------------------------------------------------------------
#: A loaded wheel: Fx0 6 N, Fz0 30 N, My0 -0.9 N.m, kz 1e4 N/m, cz 100 N.s/m, then
#: dFx/dz, dFx/dvx, dFx/dvz, dFx/domega, dFz/dvx, dFz/domega, dMy/dz, dMy/dvx, dMy/dvz,
#: dMy/domega.
LOAD = (6.0, 30.0, -0.9, 1e4, 100.0, -300.0, -1000.0, -50.0, 130.0, -20.0, 5.0,
        190.0, 145.0, 10.0, -20.0)


def test_wheel_load_is_the_first_order_expansion():
    # the wheel sank 1 mm, runs 0.01 m/s faster, moves down 0.01 m/s, spins 0.1 rad/s more
    dz, dvx, dvz, dw = -1e-3, 0.01, -0.01, 0.1
    fx, fz, my, slope = linearized_wheel_load(LOAD, dz, dvx, dvz, dw)
    assert fz == pytest.approx(30.0 + 10.0 + 1.0 - 0.2 + 0.5)
    assert fx == pytest.approx(6.0 + 0.3 - 10.0 + 0.5 + 13.0)
    assert my == pytest.approx(-0.9 - 0.19 + 1.45 - 0.1 - 2.0)
    assert slope == -20.0


def test_wheel_load_vanishes_at_lift_off():
    assert linearized_wheel_load(LOAD, 0.004, 0.0, 0.0, 0.0) == (0.0, 0.0, 0.0, 0.0)


def test_wheel_load_with_negative_world_z_force_is_not_clipped():
    load = (1.0, -2.0, 0.5) + LOAD[3:]
    fx, fz, my, slope = linearized_wheel_load(load, 0.01, 0.0, 0.0, 0.0)
    assert (fx, fz, my, slope) == pytest.approx((1.0 - 3.0, -2.0 - 100.0, 0.5 + 1.9, -20.0))


def test_wheel_load_can_touch_down_inside_the_step():
    # no load at the communication point; the wheel moves 2 mm down into a 1e4 N/m soil
    touch = (0.0, 0.0, 0.0, 1e4) + (0.0,) * 11
    assert linearized_wheel_load(touch, -2e-3, 0.0, 0.0, 0.0) == (0.0, 20.0, 0.0, 0.0)
    # ... or up, away from it
    assert linearized_wheel_load(touch, 2e-3, 0.0, 0.0, 0.0) == (0.0, 0.0, 0.0, 0.0)


def test_wheel_load_accepts_negative_stiffness_and_damping():
    # true derivatives on a steep downhill slope: the soil pushes up harder as the wheel rises
    load = (6.0, 30.0, -0.9, -500.0, -50.0) + (0.0,) * 10
    assert linearized_wheel_load(load, 2e-3, 0.0, 0.01, 0.0)[1] == pytest.approx(31.5)


def test_wheel_load_follows_the_soils_two_slope_law():
    # pressing plastically at z0: the Bekker slope 5e3 N/m below the lowest point the
    # wheel reached in the step, the elastic slope 5e5 N/m above it
    load = (0.0, 30.0, 0.0, 5e3) + (0.0,) * 11
    plastic = (5e5, 5e3, 0.0) + (0.0,) * (SOIL_LAW_SIZE - 3)
    assert linearized_wheel_load(load, -1e-4, 0.0, 0.0, 0.0, plastic, -1e-4)[1] == \
        pytest.approx(30.5)                                    # at the lowest
    assert linearized_wheel_load(load, -4e-5, 0.0, 0.0, 0.0, plastic, -1e-4)[1] == \
        pytest.approx(30.5 - 5e5 * 6e-5)                       # risen 60 um from it
    assert linearized_wheel_load(load, 1e-5, 0.0, 0.0, 0.0, plastic, 0.0)[1] == \
        pytest.approx(25.0)                                    # risen from z0
    assert linearized_wheel_load(load, 1e-4, 0.0, 0.0, 0.0, plastic, 0.0) == (0.0,) * 4
    # on the reloading line at z0, 20 um above the depth remembered: elastic down to it,
    # plastic beyond
    elastic = (5e5, 5e3, -2e-5) + (0.0,) * (SOIL_LAW_SIZE - 3)
    load = (0.0, 20.0, 0.0, 5e5) + (0.0,) * 11
    assert linearized_wheel_load(load, -1e-5, 0.0, 0.0, 0.0, elastic, 0.0)[1] == \
        pytest.approx(25.0)
    assert linearized_wheel_load(load, -1e-4, 0.0, 0.0, 0.0, elastic, -1e-4)[1] == \
        pytest.approx(30.0 + 5e3 * 8e-5)
    # without the law, the one slope both ways
    assert linearized_wheel_load(load, -1e-4, 0.0, 0.0, 0.0)[1] == pytest.approx(70.0)
    # lifted 30 um above the rebounded floor, no load at z0: nothing above the floor, the
    # elastic line from it, the plastic beyond the depth remembered (100 um down)
    lifted = (0.0,) * LOAD_SIZE
    below = (5e5, 5e3, -1e-4) + (0.0,) * 7 + (-3e-5,)
    assert linearized_wheel_load(lifted, -1e-5, 0.0, 0.0, 0.0, below, -1e-5) == (0.0,) * 4
    assert linearized_wheel_load(lifted, -5e-5, 0.0, 0.0, 0.0, below, -5e-5)[1] == \
        pytest.approx(5e5 * 2e-5)
    assert linearized_wheel_load(lifted, -1.2e-4, 0.0, 0.0, 0.0, below, -1.2e-4)[1] == \
        pytest.approx(5e5 * 7e-5 + 5e3 * 2e-5)
    assert linearized_wheel_load(lifted, -5e-5, 0.0, 0.0, 0.0, below, -1.2e-4)[1] == \
        pytest.approx(5e5 * 7e-5 + 5e3 * 2e-5 - 5e5 * 7e-5)    # risen 70 um from there


def test_wheel_load_with_zero_linearization_is_a_zero_order_hold():
    hold = (6.0, 30.0, -0.9) + (0.0,) * 12
    assert linearized_wheel_load(hold, -0.02, 0.1, 0.3, 1.0) == (6.0, 30.0, -0.9, 0.0)


# -- step splitting -----------------------------------------------------------------------
@pytest.mark.parametrize("h, dt, n", [(0.01, 0.001, 10), (0.0105, 0.001, 11), (3e-4, 1e-3, 1),
                                      (0.02, 0.002, 10), (0.1, 1e-3, 100)])
def test_substep_count(h, dt, n):
    assert substep_count(h, dt) == n
    assert h / n <= dt * (1 + 1e-9)
    assert math.isclose(n * (h / n), h, rel_tol=1e-12)


def test_internal_step_stability_bound():
    linkage = Linkage(**DEFAULT_LINKAGE)
    masses = MassModel(60.0, 2.0, 0.02, 3.0, 2.0, 1.0, 0.4, 0.0, 0.1)
    rover = PlanarRover(linkage, masses, Drive(50.0, 250.0, 10.0), 1.62, 1.0, 1e-3, 10,
                        0.0, 0.15)
    quiet = (0.0, 30.0, 0.0, 5e3) + (0.0,) * 11
    # translational velocity Jacobian of wheel 2: dFx/dvx -3000, dFx/dvz 0, dFz/dvx 0,
    # dFz/dvz -4000 N.s/m: Frobenius norm 5000, bound m_wheel / 5000 = 0.4 ms
    stiff = (0.0, 30.0, 0.0, 5e3, 4000.0, 0.0, -3000.0, 0.0, 0.0, 0.0) + (0.0,) * 5
    assert rover.stable_step([quiet, stiff, quiet]) == pytest.approx(2.0 / 5000.0)
    assert rover.stable_step([quiet] * 3) == math.inf
    huge = (0.0, 30.0, 0.0, 5e3, 1e9) + (0.0,) * 10
    assert rover.stable_step([huge, quiet, quiet]) == MIN_INTERNAL_STEP
