"""Random profile synthesis of terrain_profile.synthesis."""
import math

import numpy as np
import pytest
from scipy.signal import periodogram

from cosim.terrain import band_variance
from terrain_profile import psd, synthesis

MODELS = list(psd.MODELS.values())
IDS = list(psd.MODELS)
SEEDS = range(16)


@pytest.mark.parametrize("n_intervals", [8, 9])
def test_inverse_fft_equals_the_sum_of_cosines(n_intervals):
    """h(x_j) = sum_k A_k cos(2 pi n_k x_j + phi_k), evaluated term by term."""
    length = 2.0
    model = psd.ROUGH_UPLAND
    heights = synthesis.synthesize(model, length, n_intervals, seed=5)
    n = synthesis.harmonic_frequencies(length, n_intervals)
    a = np.sqrt(2.0 * model(n) / length)
    phi = np.random.default_rng(5).uniform(0.0, 2.0 * math.pi, size=n.size)
    x = np.arange(n_intervals) * length / n_intervals
    direct = (a[:, None] * np.cos(2.0 * math.pi * n[:, None] * x[None, :] + phi[:, None])).sum(0)
    assert heights == pytest.approx(direct, abs=1e-15)
    assert n[-1] == pytest.approx((n_intervals // 2) / length)


def _octave_bands(n_from, n_to):
    edges = [n_from]
    while edges[-1] * 2.0 < n_to:
        edges.append(edges[-1] * 2.0)
    return list(zip(edges, edges[1:] + [n_to]))


@pytest.mark.parametrize("length", [10.0, 200.0])
@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_periodogram_matches_model_in_every_octave_of_the_valid_band(model, length):
    dx = 0.05
    n_intervals = round(length / dx)
    mean = 0.0
    for seed in SEEDS:
        f, p = periodogram(synthesis.synthesize(model, length, n_intervals, seed), fs=1.0 / dx)
        mean = mean + p / len(SEEDS)
    f, mean = f[1:], mean[1:]
    n_from = max(model.n_low, 1.0 / length)
    n_to = min(model.n_high, 0.5 / dx)
    bands = _octave_bands(n_from, n_to)
    assert len(bands) >= 4
    for lo, hi in bands:
        sel = (f >= lo) & (f <= hi)
        assert sel.any(), (lo, hi)
        ratio = mean[sel].mean() / model(f[sel]).mean()
        assert abs(ratio - 1.0) < 0.10, (model.name, lo, hi, ratio)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_rms_matches_the_integral_of_the_psd(model):
    """On a profile long enough that dn = 1/L resolves the spectrum (L = 1 km), the
    RMS matches sqrt(integral of G dn over [1/L, 1/(2 dx)]) (quadrature)."""
    length, dx = 1000.0, 0.05
    n_intervals = round(length / dx)
    rms = np.mean([np.std(synthesis.synthesize(model, length, n_intervals, seed))
                   for seed in range(4)])
    expected = math.sqrt(band_variance(model, 1.0 / length, 0.5 / dx))
    assert rms == pytest.approx(expected, rel=0.05)


def test_short_profile_variance_is_the_discrete_sum():
    """On the paper's 10 m profiles the variance is sum G(n_k) dn (Parseval), which
    exceeds the integral from 1/L by the weight of the steep low end (docs/terrain.md)."""
    model, length, n_intervals = psd.SMOOTH_MARE, 10.0, 200
    a = synthesis.harmonic_amplitudes(model, length, n_intervals)
    h = synthesis.synthesize(model, length, n_intervals, seed=3)
    phi_nyquist = synthesis.random_phases(a.size, 3)[-1]
    discrete = np.sum(a[:-1] ** 2) / 2.0 + (a[-1] * math.cos(phi_nyquist)) ** 2
    assert np.mean(h ** 2) == pytest.approx(discrete, rel=1e-12)
    assert math.sqrt(discrete / band_variance(model, 0.1, 10.0)) == pytest.approx(1.64, abs=0.01)


def test_same_seed_same_profile_and_different_seed_different_profile():
    model = psd.ROUGH_MARE
    first = synthesis.synthesize(model, 10.0, 200, seed=7)
    again = synthesis.synthesize(model, 10.0, 200, seed=7)
    other = synthesis.synthesize(model, 10.0, 200, seed=8)
    assert np.array_equal(first, again)
    assert np.max(np.abs(first - other)) > 0.5 * np.std(first)
    assert abs(np.corrcoef(first, other)[0, 1]) < 0.9


@pytest.mark.parametrize("args, message", [
    ((10.0, 1, 0), "number of sample intervals 1 is out of range"),
    ((10.0, 2.5, 0), "number of sample intervals 2.5 is out of range"),
    ((0.0, 100, 0), "profile length 0.0 m is out of range"),
    ((float("nan"), 100, 0), "profile length nan m is out of range"),
    ((10.0, 100, -1), "seed -1 is out of range"),
])
def test_bad_arguments_raise(args, message):
    with pytest.raises(ValueError, match=message):
        synthesis.synthesize(psd.ROUGH_MARE, *args)
