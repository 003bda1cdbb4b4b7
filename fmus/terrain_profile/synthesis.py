"""Random road-profile synthesis from a one-sided PSD by inverse FFT.

A profile of length L sampled at N equal intervals dx = L/N is the sum of
harmonics at the frequencies n_k = k dn, dn = 1/L, k = 1 .. N//2 (up to the
Nyquist frequency 1/(2 dx)):

    h(x) = sum_k A_k cos(2 pi n_k x + phi_k),  A_k = sqrt(2 G(n_k) dn),

with independent phases phi_k ~ U[0, 2 pi) drawn from ``numpy.random.default_rng(seed)``.
The sum is evaluated at x_j = j dx by one inverse real FFT: X_k = (N/2) A_k e^{i phi_k}
(below Nyquist), X_{N/2} = N A_{N/2} cos(phi_{N/2}) (the Nyquist harmonic, real on
the grid, for even N), h = irfft(X). The profile is periodic with period L, its mean
is zero and its variance is sum_k A_k^2 / 2 = sum_k G(n_k) dn exactly (Parseval; the
Nyquist harmonic contributes A^2 cos^2 phi instead of A^2/2).

References: ISO 8608:2016, annex; Agostinacchio, Ciampa, Olita, Eur. Transp. Res.
Rev. 6:267 (2014); Da Silva, Computers & Structures 82:871 (2004).
"""
import math

import numpy as np


def _check_grid(length, n_intervals):
    if not (isinstance(length, (int, float)) and math.isfinite(length) and length > 0.0):
        raise ValueError(f"profile length {length} m is out of range: must be finite and > 0")
    if not (isinstance(n_intervals, (int, np.integer)) and n_intervals >= 2):
        raise ValueError(f"number of sample intervals {n_intervals} is out of range: "
                         "must be an integer >= 2")


def harmonic_frequencies(length, n_intervals):
    """Frequencies of the synthesized harmonics, n_k = k / L, k = 1 .. N//2.

    Parameters
    ----------
    length : float
        Profile length L [m], > 0.
    n_intervals : int
        Number of sample intervals N [1], >= 2.

    Returns
    -------
    numpy.ndarray
        n_k [cycles/m], from 1/L up to the Nyquist frequency N/(2L) = 1/(2 dx).

    References
    ----------
    ISO 8608:2016, annex (discrete spectrum with spacing dn = 1/L).
    """
    _check_grid(length, n_intervals)
    return np.arange(1, n_intervals // 2 + 1) / length


def harmonic_amplitudes(psd, length, n_intervals):
    """Cosine amplitudes A_k = sqrt(2 G(n_k) dn) of the harmonics.

    Parameters
    ----------
    psd : callable
        One-sided displacement PSD G(n) [m^3] of n [cycles/m].
    length : float
        Profile length L [m], > 0; dn = 1/L [cycles/m].
    n_intervals : int
        Number of sample intervals N [1], >= 2.

    Returns
    -------
    numpy.ndarray
        A_k [m] for n_k of :func:`harmonic_frequencies`.

    References
    ----------
    ISO 8608:2016, annex; Agostinacchio et al. (2014), eq. for A_k.
    """
    n = harmonic_frequencies(length, n_intervals)
    return np.sqrt(2.0 * psd(n) / length)


def random_phases(count, seed, stream=0):
    """Independent phases phi_k ~ U[0, 2 pi) [rad].

    Parameters
    ----------
    count : int
        Number of phases [1], >= 0.
    seed : int
        Seed of ``numpy.random.default_rng`` [1], >= 0.
    stream : int
        0 (default): the phases of ``default_rng(seed)``; k > 0: those of
        ``default_rng([seed, k])``, a stream independent of the first (numpy's
        SeedSequence of the pair), for a second track of the same seed.

    Returns
    -------
    numpy.ndarray
        ``count`` phases [rad]; the same seed gives the same phases bit for bit.

    References
    ----------
    ISO 8608:2016, annex (uniformly distributed random phase angles).
    """
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ValueError(f"seed {seed} is out of range: must be an integer >= 0")
    if not (isinstance(stream, (int, np.integer)) and stream >= 0):
        raise ValueError(f"phase stream {stream} is out of range: must be an integer >= 0")
    rng = np.random.default_rng(seed if stream == 0 else [seed, stream])
    return rng.uniform(0.0, 2.0 * math.pi, size=count)


def _spectrum(amplitudes, phases, n_intervals):
    """The rfft spectrum X of harmonics of ``amplitudes`` and ``phases`` (module
    docstring): X_k = (N/2) A_k e^{i phi_k}, the Nyquist term N A cos(phi) for even N."""
    spectrum = np.zeros(n_intervals // 2 + 1, dtype=complex)
    spectrum[1:] = 0.5 * n_intervals * amplitudes * np.exp(1j * phases)
    if n_intervals % 2 == 0:
        spectrum[-1] = n_intervals * amplitudes[-1] * math.cos(phases[-1])
    return spectrum


def synthesize(psd, length, n_intervals, seed, stream=0):
    """Random profile heights at x_j = j L / N, j = 0 .. N-1 (one period).

    Parameters
    ----------
    psd : callable
        One-sided displacement PSD G(n) [m^3] of n [cycles/m].
    length : float
        Profile length (and period) L [m], > 0.
    n_intervals : int
        Number of sample intervals N [1], >= 2; spacing dx = L/N [m].
    seed : int
        Seed of the random phases [1], >= 0.
    stream : int
        Stream of the phases (:func:`random_phases`): 0 the seed's own, k > 0 an
        independent realisation of the same PSD.

    Returns
    -------
    numpy.ndarray
        N heights [m]; h(L) = h(0) by periodicity.

    References
    ----------
    ISO 8608:2016, annex; inverse-FFT form: Da Silva (2004); module docstring.
    """
    amplitudes = harmonic_amplitudes(psd, length, n_intervals)
    phases = random_phases(amplitudes.size, seed, stream)
    return np.fft.irfft(_spectrum(amplitudes, phases, n_intervals), n=n_intervals)


def log_slope(psd, n):
    """The PSD's local exponent w(n) = -d ln G / d ln n [1] (G ~ n^-w locally), by a
    central difference over n (1 -+ 1e-4).

    Parameters
    ----------
    psd : callable
        One-sided displacement PSD G(n) [m^3].
    n : array_like
        Spatial frequencies [cycles/m], > 0.

    Returns
    -------
    numpy.ndarray
        w(n) [1].
    """
    n = np.asarray(n, dtype=float)
    step = 1e-4
    return -(np.log(psd(n * (1.0 + step))) - np.log(psd(n * (1.0 - step)))) / (
        math.log1p(step) - math.log1p(-step))


def isotropic_coherence(psd, n, separation):
    """Coherence of two parallel tracks ``separation`` apart on an isotropic surface
    whose profiles have the one-sided PSD ``psd``: their cross-spectrum over the PSD.

    For an isotropic surface whose 2D spectrum is the power law that gives the track PSD
    G(n) ~ n^-w, the ratio is the Matern correlation

        rho(n) = 2^(1 - nu) / Gamma(nu) a^nu K_nu(a),   a = 2 pi n b,   nu = w / 2,

    (the track PSD is the 2D spectrum integrated across the track, the cross-spectrum
    the same integral weighted by cos(2 pi n_y b); the integral is Basset's for K_nu:
    Kamash and Robson, J. Sound Vib. 57 (1978) 89-100, for the parallel-track
    cross-spectrum of an isotropic road; Bogsjo, Vehicle fatigue and road roughness,
    Lund 2007, for the Matern form). rho is 1 at b = 0, exp(-a) for w = 1, a K_1(a) for
    w = 2. Here w is the model's local exponent at each n (:func:`log_slope`), exact
    for a power law and our approximation for the curved lunar PSDs; where w <= 0 (the
    plateau below a model's band, where no isotropic surface has that track PSD)
    rho = 0.

    Parameters
    ----------
    psd : callable
        One-sided displacement PSD G(n) [m^3].
    n : array_like
        Spatial frequencies [cycles/m], > 0.
    separation : float
        b, the distance between the tracks [m], >= 0.

    Returns
    -------
    numpy.ndarray
        rho(n) in [0, 1].
    """
    from scipy.special import gamma, kv

    n = np.asarray(n, dtype=float)
    nu = 0.5 * log_slope(psd, n)
    a = 2.0 * math.pi * n * separation
    rho = np.zeros_like(n)
    positive = nu > 0.0
    if separation == 0.0:
        rho[positive] = 1.0
        return rho
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        value = (2.0 ** (1.0 - nu) / gamma(nu)) * a ** nu * kv(nu, a)
    rho[positive] = np.clip(np.nan_to_num(value[positive], nan=0.0), 0.0, 1.0)
    return rho


def synthesize_track(psd, length, n_intervals, seed, separation):
    """The heights of a second track ``separation`` beside the profile of
    :func:`synthesize` (stream 0) on an isotropic surface of the same PSD: each harmonic
    rho_k times the first track's plus sqrt(1 - rho_k^2) times an independent one's
    (stream 1), rho = :func:`isotropic_coherence`. Its expected PSD is G (the two parts'
    powers add to G), its cross-spectrum with the first track rho G.

    Parameters
    ----------
    psd, length, n_intervals, seed :
        As :func:`synthesize`.
    separation : float
        Distance between the tracks [m], >= 0.

    Returns
    -------
    numpy.ndarray
        N heights [m].
    """
    amplitudes = harmonic_amplitudes(psd, length, n_intervals)
    first = _spectrum(amplitudes, random_phases(amplitudes.size, seed, 0), n_intervals)
    other = _spectrum(amplitudes, random_phases(amplitudes.size, seed, 1), n_intervals)
    rho = np.concatenate(([0.0], isotropic_coherence(
        psd, harmonic_frequencies(length, n_intervals), separation)))
    return np.fft.irfft(rho * first + np.sqrt(1.0 - rho * rho) * other, n=n_intervals)
