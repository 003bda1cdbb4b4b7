"""The slip and the thrust it mobilises (fmus/common/mobilisation.py, shared by the soil
model and the rovers) and the rovers' use of it inside a communication step
(wheel_load.thrust_law and linearized_wheel_load: the mobilisation's departure from its
tangent, docs/architecture.md "The thrust's mobilisation crosses the interface")."""
import math

import pytest

from rover_planar.wheel_load import LOAD_SIZE, linearized_wheel_load, thrust_law
from wheel_soil.bekker import static_sinkage
from wheel_soil.contact import WheelSoilModel
from wheel_soil.geometry import VaneWheel, contact_radius
from wheel_soil.mobilisation import janosi_mobilisation, mobilised_thrust, slip
from wheel_soil.soils import SOIL_SETS

WHEEL = VaneWheel(diameter=0.30, width=0.14, vane_width=0.1225, vane_height=0.02,
                  vane_count=12, vane_rows=2, vane_angle=math.radians(15.0),
                  vane_thickness=0.004)
LRV = SOIL_SETS["lrv_medium"]
V = 100.0 / 3600.0
V_MIN = 0.01
#: The model with the calibrated interface shear (interaction.DING_2011, the default).
MODEL = WheelSoilModel(WHEEL, LRV, 5.0, V_MIN)
RADIUS = contact_radius(WHEEL, 0.0, 0.0)[0]
Z = RADIUS - static_sinkage(32.4, LRV, 0.1225, 0.30)


def omega_at(s, v=V):
    """Spin rate at slip s when driving at speed v on level ground [rad/s]."""
    return v / (RADIUS * (1.0 - s))


def test_janosi_rises_to_one_and_is_accurate_at_small_shear():
    xs = [0.0, 1e-8, 1e-4, 9.99e-4, 1.001e-3, 0.01, 0.3, 1.0, 3.0, 30.0, 3000.0]
    values = [janosi_mobilisation(x)[0] for x in xs]
    assert values[0] == 0.0
    assert all(b > a for a, b in zip(values, values[1:]))
    assert values[-1] == pytest.approx(1.0, abs=1e-3) and values[-1] < 1.0
    for x in xs[1:]:
        exact = (1.0 + math.expm1(-x) / x if x > 1e-3
                 else x / 2 - x * x / 6 + x ** 3 / 24 - x ** 4 / 120)
        assert janosi_mobilisation(x)[0] == pytest.approx(exact, rel=1e-9)
    for x in (5e-4, 0.2, 2.0, 20.0):
        h = 1e-6 * x
        numeric = (janosi_mobilisation(x + h)[0]
                   - janosi_mobilisation(x - h)[0]) / (2 * h)
        assert janosi_mobilisation(x)[1] == pytest.approx(numeric, rel=1e-6)


def test_slip_definitions_and_derivatives():
    # driving: s = 1 - v / (r omega); braking: s = r omega / v - 1; both at rest / v_min
    assert slip(0.2, 0.1, V_MIN)[0] == pytest.approx(0.5)
    assert slip(0.1, 0.2, V_MIN)[0] == pytest.approx(-0.5)
    assert slip(0.003, -0.002, V_MIN)[0] == pytest.approx(0.5)
    for rolling, ground in ((0.2, 0.1), (0.1, 0.2), (0.003, -0.002), (-0.3, -0.1)):
        s, ds_dv, ds_drolling = slip(rolling, ground, V_MIN)
        h = 1e-7
        assert ds_dv == pytest.approx((slip(rolling, ground + h, V_MIN)[0]
                                       - slip(rolling, ground - h, V_MIN)[0]) / (2 * h),
                                      rel=1e-6)
        assert ds_drolling == pytest.approx((slip(rolling + h, ground, V_MIN)[0]
                                             - slip(rolling - h, ground, V_MIN)[0]) / (2 * h),
                                            rel=1e-6)


@pytest.mark.parametrize("s", [0.002, 0.02, 0.3, -0.05])
def test_the_outputs_give_the_soil_models_own_thrust(s):
    """T_friction, T_max, the two gains and the contact radius (the model's outputs)
    give, through mobilised_thrust, the model's thrust at its own slip to rounding."""
    omega = omega_at(s) if s > 0 else (1.0 + s) * V / RADIUS
    f = MODEL.evaluate(Z, V, 0.0, omega, 0.0, 0.0, 0.0)
    assert f.thrust != 0.0 and f.friction_gain > 0.0 and f.rest_gain > 0.0
    thrust, rate, slip_, _, _ = mobilised_thrust(
        f.thrust_friction, f.thrust_max - f.thrust_friction, f.friction_gain, f.rest_gain,
        f.contact_radius * omega, V, V_MIN)
    assert slip_ == pytest.approx(f.slip, rel=1e-12)
    assert thrust == pytest.approx(f.thrust, rel=1e-12)
    # its slope in the slip: the model's dMy/domega through the slip (level ground, no
    # vane-strike term at angle 0 on its plateau: the damping factor's rate is 0 there)
    ds_drolling = slip(f.contact_radius * omega, V, V_MIN)[2]
    assert -f.contact_radius ** 2 * rate * ds_drolling == pytest.approx(f.dmy_domega,
                                                                          rel=1e-9)


def soil_law(f):
    """The SOIL_LAW_SIZE values the rover gets from the model's outputs ``f``."""
    return (f.unload_stiffness, f.yield_stiffness, f.yield_offset, f.thrust_friction,
            f.thrust_max, f.friction_gain, f.rest_gain, f.contact_radius, 0.0, V_MIN,
            f.floor_offset)


def rover_fx_my(f, omega0, omega, law):
    """The rover's Fx and My after a spin change from omega0 to omega at the expansion
    point's height and speed: the expansion alone (law False) or with the mobilisation's."""
    load = tuple(f[:LOAD_SIZE])
    soil = soil_law(f)
    thrust = thrust_law(soil, V, 0.0, omega0) if law else None
    fx, _, my, _ = linearized_wheel_load(load, 0.0, 0.0, 0.0, omega - omega0, soil, 0.0,
                                         thrust)
    return fx, my


@pytest.mark.parametrize("s0, s1", [(0.3, 0.01), (0.01, 0.3), (0.02, -0.02)])
def test_inside_the_step_the_thrust_follows_the_models_law_far_from_the_expansion_point(
        s0, s1):
    """A spin change across the mobilisation's core (slip 0.3 to 0.01 and back, and
    through zero): with the law the rover's Fx and My are the soil model's at the new
    spin rate within 2 % of the change, where the expansion alone misses by far more."""
    omega0 = omega_at(s0)
    omega1 = omega_at(s1) if s1 > 0 else (1.0 + s1) * V / RADIUS
    f0 = MODEL.evaluate(Z, V, 0.0, omega0, 0.0, 0.0, 0.0)
    f1 = MODEL.evaluate(Z, V, 0.0, omega1, 0.0, 0.0, 0.0)
    change = abs(f1.force_x - f0.force_x)
    assert change > 5.0                                     # the law matters here
    fx, my = rover_fx_my(f0, omega0, omega1, law=True)
    assert fx == pytest.approx(f1.force_x, abs=0.02 * change)
    assert my == pytest.approx(f1.torque, abs=0.02 * change * RADIUS)
    fx_alone, _ = rover_fx_my(f0, omega0, omega1, law=False)
    assert abs(fx_alone - f1.force_x) > 0.2 * change


def test_the_law_leaves_the_first_order_expansion_as_it_is():
    """Its departure from the tangent is of second order in the spin change."""
    omega0 = omega_at(0.02)
    f0 = MODEL.evaluate(Z, V, 0.0, omega0, 0.0, 0.0, 0.0)
    errors = []
    for d in (1e-4, 1e-5):
        with_law = rover_fx_my(f0, omega0, omega0 + d, law=True)[0]
        alone = rover_fx_my(f0, omega0, omega0 + d, law=False)[0]
        errors.append(abs(with_law - alone))
    assert errors[0] > 0.0
    assert errors[1] == pytest.approx(errors[0] / 100.0, rel=0.05)


def test_without_load_or_connection_there_is_no_law():
    assert thrust_law((0.0,) * 10, V, 0.0, 1.0) is None
