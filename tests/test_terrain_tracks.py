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


@pytest.mark.parametrize("surface", ["smooth_mare", "rough_mare", "rough_upland"])
def test_the_right_track_is_another_realisation_of_the_same_psd(surface):
    model = psd.MODELS[surface]
    left = synthesis.synthesize(model, 10.0, 200, 3)
    right = synthesis.synthesize(model, 10.0, 200, 3, stream=1)
    # the same harmonic amplitudes, other phases: the same mean square (Parseval), but
    # for the Nyquist term, whose real part carries cos(phase)
    assert np.mean(right ** 2) == pytest.approx(np.mean(left ** 2), rel=1e-5)
    assert not np.allclose(left, right)
    # independent phases (a 10 m profile holds few of the long waves that carry most of
    # the variance, so one pair of profiles' correlation scatters widely: the phases
    # are what is drawn): 10 000 of each stream, correlation within 4 sigma of 0
    first, second = (synthesis.random_phases(10_000, 3, k) for k in (0, 1))
    assert abs(np.corrcoef(first, second)[0, 1]) < 0.04
    assert not np.array_equal(heights(surface, 2), heights(surface, 1))
    # the stream is part of the seed: the same inputs, the same track
    assert np.array_equal(heights(surface, 2), heights(surface, 2))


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
