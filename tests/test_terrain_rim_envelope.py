"""The rim envelope over the terrain profile: the point values on straight ground, the
circle-over-corner law at a step, a dense brute-force maximum on the paper's obstacle
and rough upland, and the TerrainProfile FMU class using it."""
import math

import numpy as np
import pytest

from terrain_profile.profile import build_profile
from terrain_profile.rim_envelope import THETA_MAX, rim_contact

R = 0.15


class Stub:
    """A profile given by a function (Profile's evaluate and dx)."""

    def __init__(self, height, dx):
        self.height, self.dx = height, dx

    def evaluate(self, x):
        x = np.asarray(x, dtype=float)
        return self.height(x), np.zeros_like(x)


def centre_height(profile, x, radius=R):
    height, slope, _ = rim_contact(profile, x, radius)
    return height + radius / np.cos(slope)


def test_flat_and_straight_ground_give_the_point_values():
    flat = build_profile(0)
    x = np.linspace(0.5, 9.0, 37)
    height, slope, contact = rim_contact(flat, x, R)
    assert np.array_equal(height, flat.evaluate(x)[0]) and not slope.any()
    assert np.array_equal(contact, x)
    for gradient in (0.3, -0.6):
        ramp = Stub(lambda u, b=gradient: 0.02 + b * u, 0.05)
        height, slope, contact = rim_contact(ramp, x, R)
        # (the parabola through the grid angles: 1e-7 m, 1e-5 rad)
        assert height == pytest.approx(0.02 + gradient * x, abs=1e-7)
        assert slope == pytest.approx(np.full_like(x, math.atan(gradient)), abs=1e-5)
        assert contact - x == pytest.approx(R * math.sin(math.atan(gradient)), abs=1e-6)


def test_zero_radius_is_the_point_query():
    upland = build_profile(3, seed=4)
    x = np.linspace(2.0, 11.0, 50)
    height, slope, _ = rim_contact(upland, x, 0.0)
    assert np.array_equal(height, upland.evaluate(x)[0])
    assert np.array_equal(slope, upland.evaluate(x)[1])


def test_a_step_gives_the_circle_over_the_corner():
    """Step of H at x = 0: the centre rides at max(R, H + sqrt(R^2 - x^2)) while the
    corner is under the rim, the contact normal through the corner."""
    step_height = 0.05
    step = Stub(lambda u: np.where(u >= 0.0, step_height, 0.0), 0.0005)
    x = np.linspace(-0.16, 0.02, 181)
    law = np.maximum(R, step_height + np.sqrt(np.clip(R * R - x * x, 0.0, None)))
    law = np.where(x >= 0.0, step_height + R, law)
    # (a true discontinuity: resolved to the grid of rim angles, R dtheta = dx/8)
    assert centre_height(step, x) == pytest.approx(law, abs=1e-4)
    height, slope, contact = rim_contact(step, x, R)
    on_corner = (x < 0.0) & (step_height + np.sqrt(np.clip(R * R - x * x, 0, None)) > R)
    assert slope[on_corner] == pytest.approx(np.arcsin(-x[on_corner] / R), abs=2e-3)
    assert contact[on_corner] == pytest.approx(0.0, abs=3e-4)
    # before the rim reaches the corner: the flat ground below
    assert not slope[x < -math.sqrt(R * R - (R - step_height) ** 2) - 0.002].any()


@pytest.mark.parametrize("surface, seed", [(5, 0), (4, 0), (3, 2)])
def test_envelope_equals_a_dense_brute_force_maximum(surface, seed):
    profile = build_profile(surface, seed=seed)
    x = np.linspace(1.8, 4.5 if surface in (4, 5) else 11.0, 120)
    u = np.linspace(-R * math.sin(THETA_MAX), R * math.sin(THETA_MAX), 6001)
    dense = (profile.evaluate(x[:, None] + u)[0] + np.sqrt(R * R - u * u)).max(axis=1)
    assert centre_height(profile, x) == pytest.approx(dense, abs=5e-5)
    # the envelope never lets the rim into the ground
    height, slope, _ = rim_contact(profile, x, R)
    assert np.all(centre_height(profile, x) >= profile.evaluate(x)[0] + R * 0.999)
    assert np.all(np.abs(slope) <= THETA_MAX)


def test_negative_radius_is_an_error_naming_it():
    with pytest.raises(ValueError, match="wheel radius -0.1 m is out of range"):
        rim_contact(build_profile(0), [1.0], -0.1)
