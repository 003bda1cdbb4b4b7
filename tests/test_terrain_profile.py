"""Profile assembly, interpolation and parameter checks (terrain_profile.profile)."""
import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from terrain_profile import profile as tp
from terrain_profile import psd, synthesis
from terrain_profile.profile import build_profile

ALL_BUILT = [0, 1, 2, 3, 4, 5]


@pytest.mark.parametrize("code", ALL_BUILT)
def test_layout_run_in_section_and_flat_continuation(code):
    p = build_profile(code, seed=2, length=10.0, resolution=0.05, run_in=1.0)
    assert p.x_end == 11.0 and p.section_start == 1.0 and p.dx == 0.05
    run_in, _ = p.evaluate(np.linspace(0.0, 1.0, 101))
    assert np.all(np.abs(run_in) < 1e-12)
    # section starts and ends at 0 with zero slope: no step into the run-in / beyond
    for x in (1.0, 11.0):
        h, s, inside = p.query(x)
        assert inside and abs(h) < 1e-12 and abs(s) < 1e-9
    for x in (-3.0, -1e-9, 11.0 + 1e-9, 50.0):
        h, s, inside = p.query(x)
        assert not inside and h == pytest.approx(p.query(0.0 if x < 0 else 11.0)[0]) and s == 0.0


@pytest.mark.parametrize("code", ALL_BUILT)
def test_height_is_continuous_and_slope_agrees_with_height(code):
    p = build_profile(code, seed=4, length=10.0, resolution=0.05, run_in=1.0)
    rng = np.random.default_rng(0)
    x = rng.uniform(0.01, 10.99, 300)
    # continuity of height and slope across every knot
    knots = p.knots[1:-1]
    h_left, s_left = p.evaluate(knots - 1e-9)
    h_right, s_right = p.evaluate(knots + 1e-9)
    assert h_left == pytest.approx(p.heights[1:-1], abs=1e-8)
    assert h_right == pytest.approx(p.heights[1:-1], abs=1e-8)
    assert s_right == pytest.approx(s_left, abs=1e-6)
    # slope = atan(dh/dx) by central finite differences
    step = 1e-6
    h_plus = np.array([p.query(v + step)[0] for v in x])
    h_minus = np.array([p.query(v - step)[0] for v in x])
    slope = np.array([p.query(v)[1] for v in x])
    assert np.tan(slope) == pytest.approx((h_plus - h_minus) / (2 * step), abs=1e-6)


def test_query_of_nan_raises():
    with pytest.raises(ValueError, match="query abscissa nan m is not a finite number"):
        build_profile(1).query(float("nan"))


def test_interpolant_is_the_clamped_cubic_spline_through_the_section_samples():
    p = build_profile(2, seed=9, length=10.0, resolution=0.05, run_in=1.0)
    start = round((p.section_start - p.x0) / p.dx)
    spline = CubicSpline(p.knots[start:], p.heights[start:], bc_type="clamped")
    x = np.random.default_rng(1).uniform(1.0, 11.0, 500)
    scalar = np.array([p.query(v)[:2] for v in x])
    assert scalar[:, 0] == pytest.approx(spline(x), abs=1e-12)
    assert scalar[:, 1] == pytest.approx(np.arctan(spline(x, 1)), abs=1e-12)
    h, s = p.evaluate(x)
    assert h == pytest.approx(scalar[:, 0], abs=1e-15) and s == pytest.approx(scalar[:, 1], abs=1e-15)


def test_resolution_is_adjusted_to_a_whole_number_of_intervals():
    p = build_profile(1, length=10.0, resolution=0.03, run_in=0.5)
    assert p.dx == pytest.approx(10.0 / 333)
    assert p.x0 <= 0.0 < p.x0 + p.dx
    assert p.knots[-1] == pytest.approx(10.5)


def test_psd_section_is_shifted_to_the_run_in_level_and_blended_flat():
    p = build_profile(3, seed=1, length=10.0, resolution=0.05, run_in=1.0)
    start = round((p.section_start - p.x0) / p.dx)
    section = p.heights[start:]
    raw = synthesis.synthesize(psd.ROUGH_UPLAND, 10.0, 200, 1)
    # a periodic section shifted to start at 0 also ends at 0
    assert section[0] == 0.0 and section[-1] == pytest.approx(0.0, abs=1e-15)
    # unchanged (up to the datum shift) farther than the blend length (0.5 m) from the ends
    assert section[10:191] == pytest.approx(raw[10:191] - raw[0], abs=1e-15)
    assert p.rms == pytest.approx(np.std(section[:-1]), rel=1e-12)
    assert 0.85 < p.rms / np.std(raw) < 1.05
    w = tp.cosine_taper(200, 10)
    assert w[0] == 0.0 and w[10] == 1.0 and w[5] == pytest.approx(0.5) and w[-1] == 0.0


def test_flat_surface_is_zero_everywhere():
    p = build_profile(0, length=3.0)
    assert p.rms == 0.0 and not np.any(p.heights)


def test_same_seed_same_profile_different_seed_different_profile():
    a = build_profile(2, seed=11)
    b = build_profile(2, seed=11)
    c = build_profile(2, seed=12)
    assert np.array_equal(a.heights, b.heights) and a.coefficients == b.coefficients
    assert np.max(np.abs(a.heights - c.heights)) > a.rms


BAD = [
    ({"surface": 7}, r"surface code 7 is out of range: must be one of 0 flat, .* 6 landing_area"),
    ({"surface": -1}, "surface code -1 is out of range"),
    ({"seed": -1}, r"seed -1 is out of range: must be an integer in \[0, 2147483647\]"),
    ({"length": 0.0}, r"profile length 0 m is out of range: must be in \(0, 100000\] m"),
    ({"length": -2.0}, "profile length -2 m is out of range"),
    ({"length": float("nan")}, "profile length nan is not a finite number"),
    ({"length": float("inf")}, "profile length inf is not a finite number"),
    ({"resolution": 0.0}, r"resolution 0 m is out of range: must be in \(0, length/2\] = "
                          r"\(0, 5\] m for length 10 m"),
    ({"resolution": -0.05}, "resolution -0.05 m is out of range"),
    ({"resolution": 6.0}, r"resolution 6 m is out of range: must be in \(0, length/2\]"),
    ({"resolution": 20.0}, "resolution 20 m is out of range"),
    ({"resolution": float("nan")}, "resolution nan is not a finite number"),
    ({"resolution": float("-inf")}, "resolution -inf is not a finite number"),
    ({"run_in": -1.0}, r"run-in -1 m is out of range: must be in \[0, 10000\] m"),
    ({"run_in": float("nan")}, "run-in nan is not a finite number"),
    ({"length": 1e5, "resolution": 1e-3}, r"samples is out of range: must be <= 1e\+07"),
    ({"obstacle_height": -0.1}, "obstacle height -0.1 m is out of range"),
    ({"obstacle_angle": float("nan")}, "obstacle angle nan is not a finite number"),
]


@pytest.mark.parametrize("kwargs, message", BAD, ids=[str(k) for k, _ in BAD])
def test_bad_parameters_raise_value_error_naming_value_and_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        build_profile(**kwargs)


def _fake_landing_area(monkeypatch, heights_of):
    """Replace the landing-area cut that build_profile uses; returns its calls."""
    calls = []

    def cut_profile(length, resolution, seed, y=0.0):
        calls.append((length, resolution, seed))
        return heights_of(np.arange(round(length / resolution) + 1) * resolution)

    monkeypatch.setattr(tp, "cut_profile", cut_profile)
    return calls


def test_landing_area_cut_is_blended_and_continues_at_its_end_height(monkeypatch):
    calls = _fake_landing_area(monkeypatch, lambda x: 0.1 + 0.02 * np.sin(x) - 0.1 * x)
    p = build_profile(6, seed=3, length=10.0, resolution=0.05, run_in=1.0)
    assert calls == [(10.0, 0.05, 3)]
    end = 0.02 * math.sin(10.0) - 1.0  # shifted to start at the run-in level 0
    assert p.query(1.0)[:2] == pytest.approx((0.0, 0.0), abs=1e-12)
    assert p.query(11.0)[:2] == pytest.approx((end, 0.0), abs=1e-12)
    assert p.query(30.0) == (pytest.approx(end, abs=1e-12), 0.0, False)
    assert p.query(6.0)[0] == pytest.approx(0.02 * math.sin(5.0) - 0.5, abs=1e-6)
    # no ramp is added: the blended heights stay between the cut's own extremes
    assert p.heights.min() >= end - 1e-12 and p.heights.max() <= 0.02 + 1e-12


def test_landing_area_cut_of_wrong_size_is_an_error(monkeypatch):
    _fake_landing_area(monkeypatch, lambda x: np.zeros(x.size - 1))
    with pytest.raises(ValueError, match=r"landing-area cut has shape \(200,\).*expected 201"):
        build_profile(6, length=10.0, resolution=0.05)


def test_landing_area_surface_uses_the_generated_landing_area():
    from terrain_profile.landing_area import cut_profile

    p = build_profile(6, seed=2, length=10.0, resolution=0.05, run_in=1.0)
    cut = cut_profile(10.0, 0.05, 2)
    start = round((p.section_start - p.x0) / p.dx)
    # away from the blends the section is the cut, shifted to start at the run-in level
    assert p.heights[start + 10:start + 191] == pytest.approx(cut[10:191] - cut[0], abs=1e-12)
    assert p.query(11.0)[0] == pytest.approx(cut[-1] - cut[0], abs=1e-12)
    assert np.array_equal(p.heights, build_profile(6, seed=2, run_in=1.0).heights)
