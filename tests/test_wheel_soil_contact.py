"""The per-step wheel-soil model: no force when lifted, the force turns with the slope,
thrust against slip (monotonic, saturating, braking, rest), the semistep ripple, the
moment, the damping term and the analytic linearization; the slip-sinkage exponent and
the interface shear of the calibrated model (interaction), the smooth rim.

The tests of the rigid-wheel chain itself run it without the calibrated laws
(interaction.before: the plate exponent, one mobilisation over K), where their hand
values hold; the calibrated laws have tests of their own."""
import dataclasses
import math
import random

import pytest

from wheel_soil.bekker import static_sinkage
from wheel_soil.contact import SinkageOutOfRange, WheelSoilModel
from wheel_soil.geometry import VaneWheel, contact_radius
from wheel_soil.interaction import (DING_2011, FITTED_LUG_RATIO, FITTED_SLIP, Interaction,
                                    before)
from wheel_soil.mobilisation import janosi_mobilisation
from wheel_soil.soils import SOIL_SETS

WHEEL = VaneWheel(diameter=0.30, width=0.14, vane_width=0.1225, vane_height=0.02,
                  vane_count=12, vane_rows=2, vane_angle=math.radians(15.0),
                  vane_thickness=0.004)
LRV = SOIL_SETS["lrv_medium"]
V = 200.0 / 3600.0
Z0 = static_sinkage(32.4, LRV, 0.1225, 0.30)
#: The memory arguments of a virgin soil (WheelSoilModel.evaluate: rut and own memory).
MEMORY = (0.0, 0.0, 0.0, 0.0)


def model(soil=LRV, damping=5.0, wheel=WHEEL, **kwargs):
    """The model; without the calibrated laws unless ``interaction`` is given."""
    kwargs.setdefault("interaction", before(soil))
    return WheelSoilModel(wheel, soil, damping, 0.01, **kwargs)


def at_slip(m, slip, angle=0.0, sinkage=Z0, speed=V):
    """Forces on level ground with the given sinkage and slip (driving: 0 <= slip < 1)."""
    radius = contact_radius(m.wheel, angle, 0.0)[0]
    return m.evaluate(radius - sinkage, speed, 0.0, speed / (radius * (1.0 - slip)), angle,
                      0.0, 0.0)


def peak(forces):
    return forces.thrust_max


def test_no_force_when_lifted():
    f = model().evaluate(0.2, V, -0.1, 1.0, 0.3, 0.0, 0.1)
    assert f.sinkage < 0.0
    assert (f.force_x, f.force_z, f.torque, f.normal_force, f.thrust,
            f.drawbar_pull) == (0.0,) * 6
    assert all(getattr(f, output) == 0.0 for output, *_ in LINEARIZATION)
    assert f.contact_radius == contact_radius(WHEEL, 0.3, 0.1)[0]


def test_force_turns_with_the_ground_slope():
    m = model()
    level = m.evaluate(0.15 - Z0 + 0.002, V, -0.01, 0.45, 0.05, 0.0, 0.0)
    for slope in (0.1, -0.3, 0.6):
        c, s = math.cos(slope), math.sin(slope)
        # the same state in ground axes: clearance, speeds along t and n, vanes vs normal
        clearance = 0.15 - Z0 + 0.002
        vt, vn = V, -0.01
        tilted = m.evaluate(0.3 + clearance / c, vt * c - vn * s, vt * s + vn * c, 0.45,
                            0.05 - slope, 0.3, slope)
        assert tilted.normal_force == pytest.approx(level.normal_force, rel=1e-12)
        assert tilted.drawbar_pull == pytest.approx(level.drawbar_pull, rel=1e-12)
        assert tilted.force_x == pytest.approx(level.drawbar_pull * c - level.normal_force * s)
        assert tilted.force_z == pytest.approx(level.drawbar_pull * s + level.normal_force * c)
        assert math.hypot(tilted.force_x, tilted.force_z) == pytest.approx(
            math.hypot(level.force_x, level.force_z))


def test_thrust_rises_monotonically_with_slip_below_the_coulomb_maximum():
    m = model()
    slips = [k / 50 for k in range(50)]
    states = [at_slip(m, s) for s in slips]
    thrusts = [f.thrust for f in states]
    assert thrusts[0] == 0.0
    assert all(b > a for a, b in zip(thrusts, thrusts[1:]))
    assert all(f.thrust < peak(f) for f in states)
    assert peak(states[0]) == pytest.approx(peak(states[-1]))  # the maximum is slip-free
    assert [f.slip for f in states] == pytest.approx(slips)


def test_thrust_saturates_at_the_coulomb_maximum_for_short_shear_modulus():
    stiff = dataclasses.replace(LRV, K=1e-5)
    f = at_slip(model(stiff), 0.3)
    assert f.thrust == pytest.approx(peak(f), rel=2e-3)


def test_maximum_thrust_never_exceeds_the_soil_shear_capacity():
    """shear + N tan(phi): the soil between the vanes shearing along the tips carries
    the whole normal load; the vane mechanism may be weaker, never stronger."""
    rng = random.Random(4)
    for soil in SOIL_SETS.values():
        m = model(soil)
        capped = free = 0
        for state in random_states(rng, 400):
            f = m.evaluate(*state)
            capacity = f.thrust_shear + f.normal_force * math.tan(soil.phi)
            assert f.thrust_max <= capacity * (1 + 1e-12)
            assert abs(f.thrust) <= f.thrust_max
            vanes = f.thrust_passive + f.thrust_shear + f.thrust_friction
            assert f.thrust_max == pytest.approx(min(vanes, capacity), rel=1e-12)
            capped += vanes > capacity
            free += vanes < capacity
        assert capped and free


def test_braking_gives_negative_thrust_bounded_by_the_same_maximum():
    m = model()
    radius = 0.15
    for omega_fraction in (0.9, 0.5, 0.1):
        f = m.evaluate(radius - Z0, V, 0.0, omega_fraction * V / radius, 0.0, 0.0, 0.0)
        assert f.slip == pytest.approx(omega_fraction - 1.0)
        assert -peak(f) < f.thrust < 0.0
    locked = m.evaluate(radius - Z0, V, 0.0, 0.0, 0.0, 0.0, 0.0)
    length = 0.15 * math.acos(1 - Z0 / 0.15)
    assert locked.slip == -1.0
    assert locked.thrust == pytest.approx(-peak(locked) * janosi_mobilisation(length / LRV.K)[0])
    assert locked.torque > 0.0  # the soil drives a braked wheel forward


def test_rest_and_creep_are_defined():
    m = model()
    rest = m.evaluate(0.15 - Z0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert (rest.slip, rest.thrust, rest.resistance_compaction, rest.force_x) == (0.0,) * 4
    assert rest.force_z == pytest.approx(32.4, rel=1e-12)
    # creeping backwards at rest: slip velocity / v_min, thrust holds the wheel
    creep = m.evaluate(0.15 - Z0, -0.001, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert creep.slip == pytest.approx(0.001 / 0.01)
    assert creep.thrust > 0.0 and creep.force_x > 0.0
    # reverse driving: classic slip is positive, thrust points backwards
    reverse = m.evaluate(0.15 - Z0, -V, 0.0, -1.25 * V / 0.15, 0.0, 0.0, 0.0)
    assert reverse.slip == pytest.approx(0.2)
    assert reverse.thrust < 0.0 and reverse.resistance_compaction < 0.0


def test_driven_wheel_gets_a_negative_moment_at_the_contact_radius():
    f = at_slip(model(), 0.2, angle=0.1)
    assert f.torque == pytest.approx(-f.thrust * f.contact_radius)
    assert f.torque < 0.0


def test_semistep_ripple_of_the_force_at_fixed_height():
    m = model(damping=0.0)  # geometry only: no vane-strike damping
    height = 0.15 - Z0
    angles = [k * WHEEL.pitch / 60 for k in range(61)]
    forces = [m.evaluate(height, V, 0.0, 0.4, a, 0.0, 0.0) for a in angles]
    normals = [f.normal_force for f in forces]
    assert normals[0] == pytest.approx(normals[-1], rel=1e-12)  # one pitch later
    assert max(normals) == normals[0] == pytest.approx(32.4)  # a vane under the centre
    # straddling: the sinkage is less by the ripple R (1 - cos(pitch/2 - tau/2)), N ~ z^1.5
    ripple = 0.15 * (1 - math.cos(WHEEL.pitch / 2 - WHEEL.tip_half_angle))
    assert min(normals) == pytest.approx(normals[30])
    assert min(normals) == pytest.approx(32.4 * ((Z0 - ripple) / Z0) ** 1.5, rel=1e-9)


def test_damping_adds_force_when_sinking_and_removes_it_when_rising():
    m = model()
    still = m.evaluate(0.15 - Z0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).normal_force
    sinking = m.evaluate(0.15 - Z0, 0.0, -0.05, 0.0, 0.0, 0.0, 0.0).normal_force
    rising = m.evaluate(0.15 - Z0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0).normal_force
    assert sinking == pytest.approx(still * (1 + 5.0 * 0.05))
    assert rising == pytest.approx(still * (1 - 5.0 * 0.05))
    assert m.evaluate(0.15 - Z0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0).normal_force == 0.0  # no pull


def test_bulldozing_can_be_left_out():
    with_b = at_slip(model(include_bulldozing=True), 0.2)
    without = at_slip(model(), 0.2)  # the default leaves it out
    assert with_b.resistance_bulldozing > 20.0
    assert without.resistance_bulldozing == 0.0
    assert without.drawbar_pull == pytest.approx(with_b.drawbar_pull + with_b.resistance_bulldozing)


#: (output field, force field, index of the state variable, sign): each output of the
#: linearization is sign * d(force) / d(state[index]); evaluate's state is
#: (z, vx, vz, omega, angle, ground height, slope).
LINEARIZATION = (("stiffness", "force_z", 0, -1.0), ("damping", "force_z", 2, -1.0),
                 ("dfz_dvx", "force_z", 1, 1.0), ("dfz_domega", "force_z", 3, 1.0),
                 ("dfx_dz", "force_x", 0, 1.0), ("dfx_dvx", "force_x", 1, 1.0),
                 ("dfx_dvz", "force_x", 2, 1.0), ("dfx_domega", "force_x", 3, 1.0),
                 ("dmy_dz", "torque", 0, 1.0), ("dmy_dvx", "torque", 1, 1.0),
                 ("dmy_dvz", "torque", 2, 1.0), ("dmy_domega", "torque", 3, 1.0))


def random_states(rng, count):
    """Wheel states in contact: sinking 0.5..30 mm, driving and braking, at rest and
    in the slip regularisation, on slopes up to 0.6 rad, on soil worked at any slip."""
    for _ in range(count):
        yield [0.15 - rng.uniform(5e-4, 0.03), rng.uniform(-0.1, 0.1),
               rng.uniform(-0.08, 0.08), rng.uniform(-1.0, 1.0), rng.uniform(0.0, 6.3),
               rng.uniform(-0.01, 0.01), rng.uniform(-0.6, 0.6), rng.uniform(0.0, 1.0)]


def central_difference(m, state, index, field, h=1e-8):
    up, down = list(state), list(state)
    up[index] += h
    down[index] -= h
    return (getattr(m.evaluate(*up), field) - getattr(m.evaluate(*down), field)) / (2 * h)


def assert_linearization_is_the_finite_differences(m, states):
    for state in states:
        f = m.evaluate(*state)
        for output, field, index, sign in LINEARIZATION:
            numeric = sign * central_difference(m, state, index, field)
            assert getattr(f, output) == pytest.approx(numeric, rel=1e-4, abs=1e-3), \
                (output, state)


@pytest.mark.parametrize("calibrated", [False, True])
def test_linearization_equals_finite_differences(calibrated):
    rng = random.Random(11)
    for soil in SOIL_SETS.values():
        interaction = DING_2011 if calibrated else before(soil)
        for include in (True, False):
            assert_linearization_is_the_finite_differences(
                model(soil, include_bulldozing=include, interaction=interaction),
                random_states(rng, 150))


def test_linearization_of_the_chevron_wheel_equals_finite_differences():
    chevron = dataclasses.replace(WHEEL, vane_sweep=math.radians(30.0), row_phase=0.1)
    assert_linearization_is_the_finite_differences(WheelSoilModel(chevron, LRV, 5.0, 0.01),
                                                   random_states(random.Random(12), 100))


def test_linearization_of_the_smooth_rim_equals_finite_differences():
    smooth = dataclasses.replace(WHEEL, vane_count=0)
    assert_linearization_is_the_finite_differences(WheelSoilModel(smooth, LRV, 5.0, 0.01),
                                                   random_states(random.Random(13), 100))


def test_slip_sinkage_exponent_enters_the_normal_force_and_the_compaction():
    """Ding et al.'s exponent n_s = n + dn0 + (n1 + n1_lug h/R) s_f of the state s_f, by
    hand: the normal force (3 - n_s)/3 (kc + b0 kphi) sqrt(D) z^(n_s + 1/2) and the
    compaction resistance (kc + b0 kphi) z^(n_s + 1)/(n_s + 1) at a vane-centred angle
    (no damping term); the current slip does not enter."""
    laws = Interaction(n0_shift=-0.2, n1=0.5, n1_lug=3.0, interface_K=0.002)
    m = model(interaction=laws)
    modulus = LRV.kc + 0.1225 * LRV.kphi
    radius = contact_radius(WHEEL, 0.0, 0.0)[0]
    lug_ratio = min(0.02 / 0.15, FITTED_LUG_RATIO)   # held at the data's largest
    for worked in (0.0, 0.3, 0.6):
        exponent = LRV.n - 0.2 + (0.5 + 3.0 * lug_ratio) * worked
        for slip in (0.0, 0.5):
            f = m.evaluate(radius - Z0, V, 0.0, V / (radius * (1 - slip)), 0.0, 0.0, 0.0,
                           worked)
            assert f.normal_force == pytest.approx(
                (3 - exponent) / 3 * modulus * math.sqrt(0.3) * Z0 ** (exponent + 0.5),
                rel=1e-12)
            assert f.resistance_compaction == pytest.approx(
                modulus * Z0 ** (exponent + 1) / (exponent + 1), rel=1e-12)


def test_the_state_relaxes_to_the_slip_over_a_contact_length_of_rim_travel():
    """s_f' = t + (s_f - t) exp(-travel / l), t = min(|s|, 0.6), travel = max(|r_c omega|,
    |v_t|) h; no contact, no change."""
    m = model(interaction=DING_2011)
    radius = contact_radius(WHEEL, 0.0, 0.0)[0]
    length = 0.15 * math.acos(1 - Z0 / 0.15)
    omega = V / (radius * 0.7)                       # slip 0.3
    state = (radius - Z0, V, 0.0, omega, 0.0, 0.0, 0.0, 0.1) + MEMORY
    values = m.values(state)
    assert values[16] == pytest.approx(0.3)
    for h in (0.0, 0.5, 2.0):
        travel = radius * omega * h
        assert m.advance(state, values, h)[0] == pytest.approx(
            values[16] + (0.1 - values[16]) * math.exp(-travel / length), rel=1e-12)
    assert m.advance(state, values, 1e6)[0] == pytest.approx(0.3)
    # spinning against the motion, |s| = 2: the state goes to the data's largest slip
    backwards = (radius - Z0, -V, 0.0, V / radius, 0.0, 0.0, 0.0, 0.5) + MEMORY
    assert m.advance(backwards, m.values(backwards), 1e6)[0] == FITTED_SLIP == 0.6
    lifted = (0.2, V, 0.0, omega, 0.0, 0.0, 0.0, 0.4) + MEMORY
    assert m.advance(lifted, m.values(lifted), 10.0)[0] == 0.4


def test_interface_friction_mobilises_over_its_own_modulus():
    """T = F_m J(|s| l / K_i) + (F_max - F_m) J(|s| l / K): with K_i -> 0 the interface
    friction is whole at any slip, with K_i = K the old single mobilisation."""
    length = 0.15 * math.acos(1 - Z0 / 0.15)
    for k_i in (1e-6, 0.002, LRV.K):
        f = at_slip(model(damping=0.0, interaction=Interaction(0.0, 0.0, 0.0, k_i)), 0.1)
        friction, rest = f.thrust_friction, f.thrust_max - f.thrust_friction
        expected = (friction * janosi_mobilisation(0.1 * length / k_i)[0]
                    + rest * janosi_mobilisation(0.1 * length / LRV.K)[0])
        assert f.thrust == pytest.approx(expected, rel=1e-12)
    assert f.thrust == pytest.approx(f.thrust_max * janosi_mobilisation(0.1 * length / LRV.K)[0],
                                     rel=1e-12)


def test_the_calibrated_wheel_sinks_less_at_low_slip_and_more_at_high_slip():
    """Holding the height: N rises above Bekker's plate value on soil worked at small
    slip (n_s < n) and falls below it at large slip (n_s > n), the slip sinkage of the
    tests."""
    plate = at_slip(model(damping=0.0), 0.0).normal_force
    calibrated = model(damping=0.0, interaction=DING_2011)
    radius = contact_radius(WHEEL, 0.0, 0.0)[0]
    worked = [calibrated.evaluate(radius - Z0, V, 0.0, V / radius, 0.0, 0.0, 0.0, s_f)
              for s_f in (0.0, 0.9)]
    assert worked[0].normal_force > plate > worked[1].normal_force


def test_smooth_rim_has_no_vane_thrust_and_no_ripple():
    m = model(wheel=dataclasses.replace(WHEEL, vane_count=0), damping=0.0)
    forces = [at_slip(m, 0.2, angle=a) for a in (0.0, 0.1, 0.2, 1.0)]
    assert all(f.contact_radius == 0.15 for f in forces)
    assert all(f.thrust_passive == 0.0 for f in forces)
    assert len({f.normal_force for f in forces}) == 1
    # no vanes: the maximum thrust is the cohesive shear plus the interface friction
    f = forces[0]
    assert f.thrust_max == pytest.approx(f.thrust_shear + LRV.mu_m * f.normal_force, rel=1e-12)


def test_tangential_linearization_at_the_working_point():
    """Driving at 200 m/h on level ground at 7.7 % slip under the static load: the
    derivatives have the signs of a stable contact (more speed or less spin, less
    thrust) and dFx/dvx = -dFx/domega / r_c exactly, since only the slip depends on
    vx and omega there (no damping term at a vane-centred angle, level ground)."""
    f = at_slip(model(), 0.077)
    radius = f.contact_radius
    assert f.dfx_dvx < 0.0 < f.dfx_domega
    assert f.dmy_domega < 0.0 < f.dmy_dvx
    assert f.dfx_domega == pytest.approx(-f.dfx_dvx * radius * (1 - 0.077), rel=1e-12)
    assert f.dmy_domega == pytest.approx(-radius * f.dfx_domega, rel=1e-12)
    # why a held moment fails at the master's 10 ms step (docs/wheel_soil.md): for the
    # rover's wheel spin inertia of 0.02 kg.m2, h |dMy/domega| / J > 2
    assert 0.01 * abs(f.dmy_domega) / 0.02 > 2.0


def test_sinkage_reaching_the_radius_is_out_of_range():
    with pytest.raises(SinkageOutOfRange, match="reaches the wheel radius"):
        model().evaluate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("kwargs, name", [
    ({"damping": -1.0}, "contact.damping"), ({"damping": math.inf}, "contact.damping"),
    ({"interaction": Interaction(-1.2, 0.8, 4.5, 0.001)}, "slip_sinkage.n0_shift = -1.2"),
    ({"interaction": Interaction(-0.2, 4.0, 4.5, 0.001)}, "slip_sinkage.n1 = 4"),
    ({"interaction": Interaction(-0.2, 0.8, 4.5, 0.0)}, "interface.K = 0"),
    ({"interaction": Interaction(math.nan, 0.8, 4.5, 0.001)}, "slip_sinkage.n0_shift = nan")])
def test_bad_model_parameters_are_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        model(**kwargs)
