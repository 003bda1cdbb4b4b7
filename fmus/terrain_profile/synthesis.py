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


#: Nodes of the trapezoidal rule of scaled_bessel_k (201 reach 2e-15 against
#: scipy.special.kv for orders 0.1 to 6 and arguments 1e-3 to 50).
BESSEL_NODES = 257
#: Harmonics evaluated at once by isotropic_coherence (a chunk of BESSEL_NODES x this
#: many doubles: 8 MB).
BESSEL_CHUNK = 4096
#: Above this a = 2 pi n b the coherence is taken as 0 (a^nu K_nu(a) ~ a^(nu - 1/2)
#: exp(-a): below 1e-18 there for the lunar PSDs' orders).
COHERENCE_A_MAX = 50.0


def scaled_bessel_k(nu, a):
    """a^nu K_nu(a), the modified Bessel function of the second kind scaled, for orders
    nu > 0 and arguments a > 0 (arrays of one shape), by its integral
    K_nu(a) = int_0^inf exp(-a cosh t) cosh(nu t) dt (Watson, A Treatise on the Theory
    of Bessel Functions, 2nd ed., 1944, section 6.22, eq. 5) over t from 0 to
    acosh(1 + 50 / a), where the integrand has fallen by exp(-50) against its t = 0
    value, on BESSEL_NODES nodes by the trapezoidal rule (spectrally accurate for this
    smooth, fast-decaying integrand). Written out,
    not scipy.special.kv, so that the terrain FMU needs numpy only.

    Parameters
    ----------
    nu : array_like
        Orders, > 0.
    a : array_like
        Arguments, > 0.

    Returns
    -------
    numpy.ndarray
        a^nu K_nu(a).
    """
    nu, a = np.broadcast_arrays(np.asarray(nu, dtype=float), np.asarray(a, dtype=float))
    span = np.arccosh(1.0 + 50.0 / a)
    t = np.linspace(0.0, 1.0, BESSEL_NODES)[:, None] * span.ravel()[None, :]
    # exp(-a cosh t + nu t) (1 + exp(-2 nu t)) / 2 = exp(-a cosh t) cosh(nu t), with a^nu
    # folded into the exponent: no overflow of cosh(nu t) or a^nu apart
    exponent = (-a.ravel() * np.cosh(t) + nu.ravel() * (t + np.log(a.ravel())))
    values = 0.5 * np.exp(exponent) * (1.0 + np.exp(-2.0 * nu.ravel() * t))
    step = span.ravel() / (BESSEL_NODES - 1)
    integral = step * (values.sum(axis=0) - 0.5 * (values[0] + values[-1]))
    return integral.reshape(a.shape)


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
    n = np.asarray(n, dtype=float)
    nu = 0.5 * log_slope(psd, n)
    rho = np.zeros_like(n)
    positive = nu > 0.0
    if separation == 0.0:
        rho[positive] = 1.0
        return rho
    a = 2.0 * math.pi * n * separation
    where = np.flatnonzero(positive & (a < COHERENCE_A_MAX))
    for start in range(0, where.size, BESSEL_CHUNK):
        k = where[start:start + BESSEL_CHUNK]
        gamma = np.array([math.gamma(v) for v in nu[k]])
        value = (2.0 ** (1.0 - nu[k]) / gamma) * scaled_bessel_k(nu[k], a[k])
        rho[k] = np.clip(value, 0.0, 1.0)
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
