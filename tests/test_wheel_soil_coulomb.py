"""Coulomb passive pressure on the vane: Rankine limit, an independent trial-wedge
construction, the surcharge device h0 = q0 / gamma, and the invalid combinations."""
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from wheel_soil import coulomb

RAD = math.radians


def trial_wedge_kp(phi, delta, theta):
    """Kp = 2 P / (gamma H^2) from Coulomb's construction itself: a plane failure surface
    from the wall foot at angle rho; force balance of the wedge (weight, wall force at
    delta to the face normal, base reaction at phi to its normal, both frictions against
    the wedge rising); the passive force is the minimum over rho."""
    height, gamma = 1.0, 1.0
    top = np.array([-height * math.tan(theta), height])  # face top; soil on the +x side
    normal = np.array([math.cos(theta), math.sin(theta)])  # face normal into the soil
    up_face = np.array([-math.sin(theta), math.cos(theta)])
    wall = math.cos(delta) * normal - math.sin(delta) * up_face

    def force(rho):
        corner = np.array([height / math.tan(rho), height])
        weight = gamma * 0.5 * abs(top[0] * corner[1] - top[1] * corner[0])
        along = np.array([math.cos(rho), math.sin(rho)])
        base = math.cos(phi) * np.array([-math.sin(rho), math.cos(rho)]) - math.sin(phi) * along
        p, r = np.linalg.solve(np.column_stack([wall, base]), [0.0, weight])
        return p if p > 0 and r > 0 else np.inf

    grid = np.linspace(1e-3, math.pi / 2 - 1e-3, 4001)
    values = [force(rho) for rho in grid]
    i = int(np.argmin(values))
    best = minimize_scalar(force, bounds=(grid[max(i - 1, 0)], grid[min(i + 1, 4000)]),
                           method="bounded", options={"xatol": 1e-12})
    return 2.0 * best.fun / (gamma * height ** 2)


@pytest.mark.parametrize("phi_deg", [20.0, 28.0, 35.0, 40.0])
def test_vertical_frictionless_wall_gives_rankine(phi_deg):
    phi = RAD(phi_deg)
    rankine = math.tan(math.pi / 4 + phi / 2) ** 2
    assert coulomb.passive_coefficient(phi, 0.0, 0.0) == pytest.approx(rankine, rel=1e-12)


@pytest.mark.parametrize("phi, delta, theta", [
    (35.0, 0.0, 15.0), (35.0, 18.9, 15.0), (35.0, 18.9, -10.0), (28.0, 15.1, 0.0),
    (40.0, 20.0, 25.0)])
def test_closed_form_equals_the_trial_wedge_minimum(phi, delta, theta):
    kp = coulomb.passive_coefficient(RAD(phi), RAD(delta), RAD(theta))
    assert kp == pytest.approx(trial_wedge_kp(RAD(phi), RAD(delta), RAD(theta)), rel=1e-6)


def test_forward_bent_vane_and_wall_friction_trends():
    phi = RAD(35.0)
    assert (coulomb.passive_coefficient(phi, 0.0, RAD(15.0))
            < coulomb.passive_coefficient(phi, 0.0, 0.0)
            < coulomb.passive_coefficient(phi, 0.0, RAD(-15.0)))
    assert (coulomb.passive_coefficient(phi, RAD(18.9), 0.0)
            > coulomb.passive_coefficient(phi, 0.0, 0.0))


def test_along_ground_factor():
    assert coulomb.along_ground_factor(0.3, 0.3) == 1.0
    assert coulomb.along_ground_factor(0.0, RAD(20.0)) == pytest.approx(math.cos(RAD(20.0)))


def test_passive_force_hand_value_and_surcharge_as_extra_depth():
    # one wall H = 10 mm, gamma 2470, c 170, q0 5000, Kp 4:
    # 0.5*2470*1e-4*4 + 2*170*0.01*2 + 5000*0.01*4 = 0.494 + 6.8 + 200 = 207.294 N/m
    h, gamma, c, q, kp = 0.01, 2470.0, 170.0, 5000.0, 4.0
    assert coulomb.passive_force_per_width(h, h * h, h, gamma, c, q, kp) == pytest.approx(207.294)
    # the paper's h0 = q0 / gamma: pressure gamma (z + h0) Kp integrated over [0, H]
    h0 = q / gamma
    frictional = 0.5 * gamma * kp * ((h + h0) ** 2 - h0 ** 2)
    assert coulomb.passive_force_per_width(h, h * h, h, gamma, 0.0, q, kp) == pytest.approx(frictional)
    # two walls: the sum of the single-wall forces
    one = coulomb.passive_force_per_width(0.004, 0.004 ** 2, 0.004, gamma, c, q, kp)
    two = coulomb.passive_force_per_width(0.006, 0.006 ** 2, 0.006, gamma, c, q, kp)
    both = coulomb.passive_force_per_width(0.01, 0.004 ** 2 + 0.006 ** 2, 0.01, gamma, c, q, kp)
    assert both == pytest.approx(one + two)
    # a wedge loaded over half its surface: half the surcharge force
    half = coulomb.passive_force_per_width(h, h * h, 0.5 * h, gamma, c, q, kp)
    assert half == pytest.approx(207.294 - 100.0)


def test_no_coulomb_solution_is_an_error_naming_the_angles():
    with pytest.raises(ValueError, match="vane.angle = -1.2"):
        coulomb.passive_coefficient(RAD(35.0), RAD(18.9), -1.2)
    with pytest.raises(ValueError, match="soil.phi"):
        coulomb.passive_coefficient(RAD(35.0), RAD(18.9), RAD(60.0))
