"""The lateral soil force (fmus/wheel_soil/lateral.py, issue 28): zero without side slip
and odd in it, the lateral damping of its linear range and the shear strength it
saturates at (by hand), its Jacobian against central differences, and the compiled step
(wheel_soil_core.c, lateral_force inside wheel_soil_step) bit for bit the Python's over
random states."""
import ctypes
import math
import random

import pytest

from wheel_soil import soil_native
from wheel_soil.bekker import contact_length
from wheel_soil.contact import SinkageOutOfRange, WheelSoilModel
from wheel_soil.geometry import VaneWheel
from wheel_soil.lateral import NO_LATERAL, OUTPUTS, lateral_force
from wheel_soil.soils import SOIL_SETS
from wheel_soil.WheelSoil import GEOMETRY

WHEEL = VaneWheel(**{field: start for field, start, *_ in GEOMETRY})
SOIL = SOIL_SETS["lrv_medium"]
V_MIN = 0.01
#: A loaded wheel at 200 m/h: v_t [m/s], slope [rad], N [N], sinkage [m], stiffness [N/m]
POINT = dict(v_tangent=0.0556, slope=0.0, normal=30.0, sinkage=0.005, stiffness=8e3)


def force(v_lateral, **changes):
    point = {**POINT, **changes}
    return lateral_force(v_lateral, point["v_tangent"], point["slope"], point["normal"],
                         point["sinkage"], point["stiffness"], SOIL.c, math.tan(SOIL.phi),
                         WHEEL.width, WHEEL.radius, SOIL.K, V_MIN)


def strength(normal=POINT["normal"], sinkage=POINT["sinkage"]):
    length, _ = contact_length(sinkage, WHEEL.radius)
    return SOIL.c * WHEEL.width * length + normal * math.tan(SOIL.phi), length


def test_no_side_slip_no_lateral_force_and_the_force_is_odd_in_it():
    assert force(0.0)[0] == 0.0
    for v in (1e-4, 0.003, 0.05):
        assert force(-v)[0] == -force(v)[0] and force(v)[0] < 0.0  # it resists
    assert force(0.01, normal=0.0) == NO_LATERAL
    assert force(0.01, sinkage=-0.001) == NO_LATERAL
    assert len(OUTPUTS) == len(NO_LATERAL)


def test_small_side_slip_is_a_lateral_damping_by_hand():
    """J(x) = x/2 - x^2/6 + ... near 0, x = l v_y / (K v_t): F_y = -S J(x), about
    -S l v_y / (2 K v_t), S = c b l + N tan(phi)."""
    s, length = strength()
    v = 1e-6
    x = length * v / (SOIL.K * POINT["v_tangent"])
    assert force(v)[0] == pytest.approx(-s * (x / 2 - x * x / 6), rel=1e-9)
    damping = s * length / (2.0 * SOIL.K * POINT["v_tangent"])
    assert force(v)[4] == pytest.approx(-damping, rel=1e-4)


def test_large_side_slip_mobilises_the_shear_strength_of_the_patch():
    """J(x) = 1 - (1 - exp(-x)) / x, about 1 - 1/x for large x."""
    s, length = strength()
    x = length * 10.0 / (SOIL.K * POINT["v_tangent"])
    assert x > 100.0
    assert force(10.0)[0] == pytest.approx(-s * (1.0 - 1.0 / x), rel=1e-12)
    # a slower wheel mobilises the same side slip sooner: tan(beta) = v_y / v_t
    assert abs(force(0.005, v_tangent=0.02)[0]) > abs(force(0.005)[0])
    # below v_min the slip angle is regularised: the speed v_min stands for v_t
    assert force(0.005, v_tangent=0.001)[:1] == force(0.005, v_tangent=-0.004)[:1]


@pytest.mark.parametrize("v_lateral", [0.002, -0.01, 0.03])
def test_the_velocity_partials_are_derivatives(v_lateral):
    fy, _, dvx, dvz, dvy = force(v_lateral, slope=0.2)
    d = 1e-7
    numeric = (force(v_lateral + d, slope=0.2)[0] - force(v_lateral - d, slope=0.2)[0]) / (2 * d)
    assert dvy == pytest.approx(numeric, rel=1e-6)
    # v_t = vx cos s + vz sin s
    vt = POINT["v_tangent"]
    dvt = (force(v_lateral, v_tangent=vt + d, slope=0.2)[0]
           - force(v_lateral, v_tangent=vt - d, slope=0.2)[0]) / (2 * d)
    assert dvx == pytest.approx(dvt * math.cos(0.2), rel=1e-6)
    assert dvz == pytest.approx(dvt * math.sin(0.2), rel=1e-6)


def test_the_height_partial_follows_the_contact_on_level_ground():
    """Through the model: the wheel lowered by dz changes the sinkage, the contact length
    and the normal force; on level ground dFy/dz from the model's stiffness is exact."""
    model = WheelSoilModel(WHEEL, SOIL, damping=5.0, v_min=V_MIN, reloading=None)
    state = [0.146, 0.0556, 0.0, 0.39, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    def lateral_at(z):
        r = model.evaluate(z, *state[1:])
        return lateral_force(0.004, state[1], 0.0, r.normal_force, r.sinkage, r.stiffness,
                             SOIL.c, math.tan(SOIL.phi), WHEEL.width, WHEEL.radius, SOIL.K,
                             V_MIN)
    d = 1e-7
    numeric = (lateral_at(state[0] + d)[0] - lateral_at(state[0] - d)[0]) / (2 * d)
    assert lateral_at(state[0])[1] == pytest.approx(numeric, rel=1e-4)


def test_the_compiled_step_gives_the_python_lateral_force_bit_for_bit():
    """wheel_soil_step's out[OUT_SIZE + 5 ...] against lateral_force of the same step's
    results, over 3000 random wheel states and lateral velocities (memory off: the step
    then has no trace)."""
    model = WheelSoilModel(WHEEL, SOIL, damping=5.0, v_min=V_MIN, reloading=None)
    compiled = model.compiled_step()
    assert compiled is not None
    function, core = compiled
    size = soil_native.OUT_SIZE + 5 + len(OUTPUTS)
    inputs, out = (ctypes.c_double * 12)(), (ctypes.c_double * size)()
    rng = random.Random(28)
    checked = 0
    for k in range(3000):
        z = 0.15 - rng.uniform(-0.005, 0.03)
        vx, vz, omega = rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05), rng.uniform(-1, 1)
        if k % 5 == 0:
            vx = rng.uniform(-0.005, 0.005)  # below v_min
        slope = rng.uniform(-0.4, 0.4)
        vy = (0.0, rng.uniform(-0.01, 0.01), rng.uniform(-0.3, 0.3))[k % 3]
        inputs[:] = [z, vx, vz, omega, rng.uniform(-5, 5), 0.0, slope, 1.0, 0.0, 0.0, 0.0, vy]
        core.sinkage_slip = 0.0
        if function(ctypes.byref(core), inputs, out, ctypes.c_double(0.002)) != 0:
            continue
        try:
            r = model.evaluate(z, vx, vz, omega, inputs[4], 0.0, slope, core.sinkage_slip,
                               0.0, 0.0, 0.0, 0.0)
        except SinkageOutOfRange:
            continue
        expected = lateral_force(vy, vx * math.cos(slope) + vz * math.sin(slope), slope,
                                 r.normal_force, r.sinkage, r.stiffness, SOIL.c,
                                 math.tan(SOIL.phi), WHEEL.width, WHEEL.radius, SOIL.K,
                                 V_MIN)
        assert tuple(out[soil_native.OUT_SIZE + 5:size]) == expected
        checked += expected[0] != 0.0
    assert checked > 1000
