"""The terrain's left and right tracks (fmus/terrain_profile/profile.py, TRACKS; issue
28): the left track is the centre line's profile (what the planar rover meets), the
right one an independent realisation of the same PSD, flat beside the one-sided
obstacle, the two-sided obstacle's on both; on the landing area both are cuts of one
generated area; bad tracks are errors naming them."""
import numpy as np
import pytest

from terrain_profile import psd, synthesis
from terrain_profile.landing_area import cut_profile
from terrain_profile.profile import SURFACES, build_profile

CODE = {name: code for code, name in SURFACES.items()}


def heights(surface, track, **kwargs):
    return build_profile(CODE[surface], seed=3, length=10.0, track=track, **kwargs).heights


@pytest.mark.parametrize("surface", ["flat", "smooth_mare", "rough_mare", "rough_upland",
                                     "obstacle_two_side", "obstacle_one_side"])
def test_the_left_track_is_the_centre_line_bit_for_bit(surface):
    assert np.array_equal(heights(surface, 1), heights(surface, 0))


def power_law(w):
    """A one-sided PSD G = 1e-4 n^-w [m^3]."""
    return lambda n: 1e-4 * np.asarray(n, dtype=float) ** -w


def test_the_isotropic_coherence_has_its_closed_forms():
    """Matern: exp(-a) for w = 1, a K_1(a) for w = 2 (a = 2 pi n b), 1 at b = 0, and 0
    on a plateau (w = 0)."""
    from scipy.special import k1
    n = np.array([0.05, 0.2, 1.0, 3.0])
    a = 2 * np.pi * n * 0.8
    assert synthesis.isotropic_coherence(power_law(1.0), n, 0.8) == pytest.approx(np.exp(-a), rel=1e-6)
    assert synthesis.isotropic_coherence(power_law(2.0), n, 0.8) == pytest.approx(a * k1(a), rel=1e-6)
    assert np.all(synthesis.isotropic_coherence(power_law(2.0), n, 0.0) == 1.0)
    assert np.all(synthesis.isotropic_coherence(lambda f: np.full_like(f, 1e-3), n, 0.8) == 0.0)
    assert synthesis.log_slope(power_law(3.3), n) == pytest.approx(3.3, rel=1e-6)
    # the written-out a^nu K_nu(a) (the terrain FMU needs no scipy) against scipy's
    from scipy.special import kv
    a = np.array([1e-3, 0.05, 0.7, 3.0, 20.0, 49.0])
    for nu in (0.15, 1.65, 4.0):
        assert synthesis.scaled_bessel_k(np.full_like(a, nu), a) == pytest.approx(
            a ** nu * kv(nu, a), rel=1e-12)


def test_beside_itself_the_right_track_is_the_left_one():
    model = psd.MODELS["rough_mare"]
    left = synthesis.synthesize(model, 10.0, 200, 3)
    assert synthesis.synthesize_track(model, 10.0, 200, 3, 0.0) == pytest.approx(left, abs=1e-15)


@pytest.mark.parametrize("surface", ["smooth_mare", "rough_mare", "rough_upland"])
def test_the_right_track_has_the_psd_and_the_coherence_of_an_isotropic_surface(surface):
    """Over 200 seeds: the right track's mean power per harmonic is G's (within 15 %),
    its mean cross-spectrum with the left track rho G (within 0.1 G)."""
    model, length, n_int, b = psd.MODELS[surface], 10.0, 200, 1.0
    amplitudes = synthesis.harmonic_amplitudes(model, length, n_int)
    power = amplitudes ** 2 / 2.0
    rho = synthesis.isotropic_coherence(
        model, synthesis.harmonic_frequencies(length, n_int), b)
    own, cross = np.zeros(power.size), np.zeros(power.size)
    seeds = range(200)
    for seed in seeds:
        left = np.fft.rfft(synthesis.synthesize(model, length, n_int, seed))[1:]
        right = np.fft.rfft(synthesis.synthesize_track(model, length, n_int, seed, b))[1:]
        # a harmonic of amplitude A has |X|^2 = (N A / 2)^2: its power A^2 / 2 = 2 |X|^2 / N^2
        own += 2.0 * np.abs(right) ** 2 / n_int ** 2
        cross += 2.0 * np.real(left * np.conj(right)) / n_int ** 2
    own, cross = own / len(seeds), cross / len(seeds)
    k = slice(0, 20)  # the first 20 harmonics (2 Hz wavelength and up), the tall ones
    assert own[k] == pytest.approx(power[k], rel=0.15)
    assert np.all(np.abs(cross[k] / power[k] - rho[k]) < 0.1)
    assert rho[0] > 0.8 and rho[19] < 0.05  # 10 m waves shared, 0.5 m ones not
    assert not np.array_equal(heights(surface, 2), heights(surface, 1))
    assert np.array_equal(heights(surface, 2), heights(surface, 2))  # the seed's, each time


def test_the_one_sided_obstacle_is_under_the_left_track_only():
    assert heights("obstacle_one_side", 1).max() == pytest.approx(0.15)
    assert not np.any(heights("obstacle_one_side", 2))
    assert np.array_equal(heights("obstacle_two_side", 2), heights("obstacle_two_side", 1))


def test_the_landing_area_tracks_are_cuts_of_one_area():
    centre = cut_profile(6.0, 0.05, 3)
    assert np.array_equal(cut_profile(6.0, 0.05, 3, 0.0), centre)
    above = cut_profile(6.0, 0.05, 3, 0.05)  # the next row of the same grid
    between = cut_profile(6.0, 0.05, 3, 0.025)
    assert between == pytest.approx(0.5 * (centre + above), abs=1e-12)
    left = heights("landing_area", 1, track_width=1.0)
    right = heights("landing_area", 2, track_width=1.0)
    assert not np.allclose(left, right)
    with pytest.raises(ValueError, match="offset y = 6.0 m is out of range"):
        cut_profile(6.0, 0.05, 3, 6.0)


@pytest.mark.parametrize("kwargs, message", [
    ({"track": 3}, "track 3 is out of range: valid tracks are 0 centre, 1 left, 2 right"),
    ({"track": 1, "track_width": 0.0}, r"track width 0.0 m is out of range: must be in \(0, 10\]"),
])
def test_a_bad_track_is_an_error_naming_it(kwargs, message):
    with pytest.raises(ValueError, match=message):
        build_profile(CODE["rough_mare"], seed=1, length=10.0, **kwargs)


def test_a_cross_slope_raises_the_left_track_and_lowers_the_right_by_hand():
    from terrain_profile.profile import CROSS_SLOPE_RAMP, cross_slope_heights
    slope, width = 0.2, 1.2
    left = heights("flat", 1, track_width=width, cross_slope=slope)
    right = heights("flat", 2, track_width=width, cross_slope=slope)
    rise = 0.6 * np.tan(slope)
    assert left[-1] == pytest.approx(rise) and right[-1] == pytest.approx(-rise)
    assert not np.any(heights("flat", 0, cross_slope=slope))  # the centre line: none
    assert cross_slope_heights([0.0, 0.5 * CROSS_SLOPE_RAMP, 5.0], 0.5, slope) == \
        pytest.approx([0.0, 0.25 * np.tan(slope), 0.5 * np.tan(slope)])
    with pytest.raises(ValueError, match=r"cross slope 0.8 rad is out of range"):
        build_profile(CODE["flat"], seed=1, length=10.0, track=1, cross_slope=0.8)
