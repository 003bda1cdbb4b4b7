"""The numpy piecewise cubics of terrain_profile.piecewise_cubic against scipy.interpolate,
and a TerrainProfile FMU without scipy."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator

from cosim.build import FMU_SOURCES, _requirements
from terrain_profile.piecewise_cubic import (clamped_spline_slopes, hermite_coefficients,
                                             linear_recurrence, pchip_slopes)
from terrain_profile.profile import build_profile

SPLINE_SURFACES = (1, 2, 3, 6)  # PSD and landing-area sections
PCHIP_SURFACES = (0, 4, 5)      # flat and the obstacles


def test_linear_recurrence_is_the_sequential_loop():
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 17, 1000):
        a, b = rng.uniform(-0.9, 0.9, n), rng.normal(size=n)
        z = [b[0]]
        for i in range(1, n):
            z.append(a[i] * z[-1] + b[i])
        assert linear_recurrence(a, b) == pytest.approx(z, rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("n", [2, 3, 4, 40, 201, 5000])
def test_clamped_spline_is_scipys_to_round_off(n):
    rng = np.random.default_rng(n)
    h = 0.05
    x, y = np.arange(n + 1) * h, rng.normal(size=n + 1)
    ref = CubicSpline(x, y, bc_type="clamped")
    slopes = clamped_spline_slopes(y, h)
    assert slopes[0] == 0.0 and slopes[-1] == 0.0
    assert np.abs(slopes - ref(x, 1)).max() <= 1e-12 * np.abs(slopes).max()
    c = hermite_coefficients(x, y, slopes)
    assert np.abs(c - ref.c).max() <= 1e-12 * np.abs(ref.c).max()


def test_pchip_is_scipys_bit_for_bit():
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.uniform(0.5, 1.5, 300))
    y = np.where(rng.uniform(size=300) < 0.3, 0.0, rng.normal(size=300)).cumsum()
    y[100:120] = y[100]  # flat stretch: zero secants
    np.testing.assert_array_equal(hermite_coefficients(x, y, pchip_slopes(x, y)),
                                  PchipInterpolator(x, y).c)


@pytest.mark.parametrize("code", PCHIP_SURFACES)
def test_flat_and_obstacle_profiles_are_scipys_pchip_bit_for_bit(code):
    p = build_profile(code, length=3.0, resolution=0.01, run_in=0.7)
    np.testing.assert_array_equal(np.array(p.coefficients).T,
                                  PchipInterpolator(p.knots, p.heights).c)


@pytest.mark.parametrize("code", SPLINE_SURFACES)
def test_rough_profiles_are_scipys_clamped_spline_to_round_off(code):
    p = build_profile(code, seed=2)
    start = round((p.section_start - p.x0) / p.dx)
    ref = CubicSpline(p.knots[start:], p.heights[start:], bc_type="clamped").c
    c = np.array(p.coefficients).T
    assert not c[:, :start].any()
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert (np.abs(c[:, start:] - ref) <= 1e-12 * scale).all()


def test_terrain_profile_fmu_neither_imports_nor_requires_scipy():
    code = ("import sys; import terrain_profile.TerrainProfile as t; "
            "t.build_profile(2, seed=1); print(any(m.split('.')[0] == 'scipy' "
            "for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={"PYTHONPATH": str(FMU_SOURCES)})
    assert out.stdout.strip() == "False"
    assert "scipy" not in _requirements(FMU_SOURCES / "terrain_profile")
