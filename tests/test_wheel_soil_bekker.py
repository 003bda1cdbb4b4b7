"""Bekker, Terzaghi and Janosi pieces of wheel_soil against hand calculations,
published values and independent formulations; the soil checks."""
import dataclasses
import math
import re

import pytest
from scipy.integrate import quad

from wheel_soil import bekker
from wheel_soil.soils import SOIL_SETS, Soil, check_soil, soil_by_code

LRV = SOIL_SETS["lrv_medium"]
LOAD = 120.0 * 1.62 / 6.0  # the rover's share per wheel [N]: 32.4 N
D = 0.30


def test_static_sinkage_and_compaction_match_hand_calculation_for_the_rover_load():
    # hand: kc + b kphi = 1400 + 0.1225 * 820e3 = 101850 N/m^2 (n = 1)
    #       z0 = (3 * 32.4 / (2 * 101850 * sqrt(0.3)))^(2/3) = (8.7120e-4)^(2/3) = 9.1217 mm
    #       Rc = 101850 * z0^2 / 2 = 4.2373 N
    z0 = bekker.static_sinkage(LOAD, LRV, 0.1225, D)
    assert z0 == pytest.approx(9.1217e-3, rel=2e-4)
    assert bekker.compaction_resistance(z0, LRV, 0.1225) == pytest.approx(4.2373, rel=2e-4)
    # the plain rigid wheel of the paper's width 140 mm: z0 = 8.355 mm
    assert bekker.static_sinkage(LOAD, LRV, 0.14, D) == pytest.approx(8.3548e-3, rel=2e-4)


def test_compaction_matches_nasa_closed_form_for_n_equal_1():
    # NASA LTV white paper: Rc = 0.85854 (W^4 / ((kc + b kphi) D^2))^(1/3) for n = 1
    for load in (10.0, LOAD, 100.0):
        z0 = bekker.static_sinkage(load, LRV, 0.14, D)
        closed = 0.85854 * (load ** 4 / ((LRV.kc + 0.14 * LRV.kphi) * D * D)) ** (1.0 / 3.0)
        assert bekker.compaction_resistance(z0, LRV, 0.14) == pytest.approx(closed, rel=1e-4)


def test_normal_force_inverts_the_sinkage_formula():
    for soil in SOIL_SETS.values():
        for load in (1.0, LOAD, 200.0):
            z0 = bekker.static_sinkage(load, soil, 0.1225, D)
            assert bekker.normal_force(z0, soil, 0.1225, D) == pytest.approx(load, rel=1e-12)


@pytest.mark.parametrize("sinkage, tolerance", [(0.002, 0.005), (0.009, 0.012), (0.02, 0.025)])
def test_normal_force_agrees_with_integrated_bekker_pressure(sinkage, tolerance):
    """Closed form (contact length sqrt(D z)) against the vertical resultant of the
    radial Bekker pressure over the true front arc: close for z << D."""
    b, radius = 0.1225, D / 2.0
    theta1 = math.acos(1.0 - sinkage / radius)
    k = LRV.kc / b + LRV.kphi

    def vertical(theta):
        depth = radius * (math.cos(theta) - math.cos(theta1))
        return k * depth ** LRV.n * radius * math.cos(theta)

    integrated = b * quad(vertical, 0.0, theta1)[0]
    assert bekker.normal_force(sinkage, LRV, b, D) == pytest.approx(integrated, rel=tolerance)


def test_terzaghi_factors_match_published_tables():
    nq, nc, _ = bekker.terzaghi_factors(math.radians(35.0))
    assert (nq, nc) == pytest.approx((41.44, 57.75), rel=5e-4)  # Terzaghi's table (Das)
    nq, nc, _ = bekker.terzaghi_factors(math.radians(30.0))
    assert (nq, nc) == pytest.approx((22.46, 37.16), rel=5e-4)


def test_bulldozing_moduli_match_nasa_lunar_values():
    # NASA LTV white paper (phi = 33 deg): Nq 32.23, Nc 48.09, Ngamma 33.27, Kc 33.37, Kg 72.77
    phi = math.radians(33.0)
    assert bekker.terzaghi_factors(phi) == pytest.approx((32.23, 48.09, 33.27), rel=5e-4)
    assert bekker.bulldozing_moduli(phi) == pytest.approx((33.37, 72.77), rel=5e-4)


def textbook_bulldozing(z, b, diameter, soil):
    """Bekker's formula as printed (arccos and sines), written independently."""
    kc_mod, kg_mod = bekker.bulldozing_moduli(soil.phi)
    a = math.acos(1.0 - 2.0 * z / diameter)
    l0 = z * math.tan(math.pi / 4 - soil.phi / 2) ** 2
    return (b * math.sin(a + soil.phi) / (2 * math.sin(a) * math.cos(soil.phi))
            * (2 * z * soil.c * kc_mod + soil.gamma * z * z * kg_mod)
            + l0 ** 3 * soil.gamma / 3 * (math.pi / 2 - soil.phi)
            + soil.c * l0 ** 2 * (1 + math.tan(math.pi / 4 + soil.phi / 2)))


@pytest.mark.parametrize("name", list(SOIL_SETS))
@pytest.mark.parametrize("z", [1e-4, 0.003, 0.0091, 0.04, 0.12])
def test_bulldozing_matches_textbook_formula_and_its_derivative(name, z):
    soil = SOIL_SETS[name]
    terms = bekker.bulldozing_terms(soil)
    value, rate = bekker.bulldozing_resistance(z, 0.1225, D, terms)
    assert value == pytest.approx(textbook_bulldozing(z, 0.1225, D, soil), rel=1e-10)
    h = 1e-7 * z
    numeric = (textbook_bulldozing(z + h, 0.1225, D, soil)
               - textbook_bulldozing(z - h, 0.1225, D, soil)) / (2 * h)
    assert rate == pytest.approx(numeric, rel=1e-6)


def test_bulldozing_hand_value_at_rover_load():
    # z0 = 9.1217 mm: a = arccos(1 - 2 z0 / D) = 0.35048 rad; factor b sin(a+phi)/(2 sin a
    # cos phi) = 0.1225 * 0.82031 / 0.56239 = 0.17868 m; Kc = 38.284, Kg = 91.283;
    # 2 z c Kc + gamma z^2 Kg = 118.73 + 18.76 = 137.49 N/m -> 24.57 N; l0 terms ~ 0.
    z0 = bekker.static_sinkage(LOAD, LRV, 0.1225, D)
    value, _ = bekker.bulldozing_resistance(z0, 0.1225, D, bekker.bulldozing_terms(LRV))
    assert value == pytest.approx(24.55, rel=2e-3)


def test_contact_length_and_rigid_thrust_hand_values():
    # l = R arccos(1 - z/R): z = R(1 - cos 30 deg) -> l = R pi/6, dl/dz = 1 / sin 30 deg
    length, rate = bekker.contact_length(0.15 * (1 - math.cos(math.pi / 6)), 0.15)
    assert (length, rate) == pytest.approx((0.15 * math.pi / 6, 2.0))
    assert bekker.contact_length(1e-20, 0.15)[0] == pytest.approx(math.sqrt(2 * 0.15 * 1e-20))
    soil = Soil(n=1.0, kc=0.0, kphi=1e6, c=200.0, phi=math.radians(30.0), K=0.01,
                gamma=2500.0, delta=0.2, mu_m=0.3)
    # A c + W tan(phi) = 0.14 * 0.05 * 200 + 30 tan 30 = 1.4 + 17.3205
    assert bekker.rigid_wheel_thrust_max(30.0, soil, 0.14, 0.05) == pytest.approx(18.7205, rel=1e-5)


@pytest.mark.parametrize("field, value, message", [
    ("n", 3.0, "soil.n = 3 is out of range: must be in (0, 3)"),
    ("kc", -1.0, "soil.kc = -1 is out of range"),
    ("phi", 0.0, "soil.phi = 0 is out of range"),
    ("delta", 0.7, "soil.delta = 0.7 is out of range: must be in [0, soil.phi"),
    ("mu_m", math.nan, "soil.mu_m = nan is not a finite number"),
])
def test_bad_soil_values_are_named(field, value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        check_soil(dataclasses.replace(LRV, **{field: value}))


def test_every_soil_set_is_valid_and_reachable_by_code():
    for code, (name, soil) in enumerate(SOIL_SETS.items()):
        assert soil_by_code(code) == (name, check_soil(soil))
    with pytest.raises(ValueError, match="soil.set 2 is out of range"):
        soil_by_code(2)
