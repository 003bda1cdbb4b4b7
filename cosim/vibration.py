"""The vibration environment an equipment engineer works with (issue 27): the
acceleration power spectral density by Welch's method, its GRMS, the shock response
spectrum (maximax absolute acceleration, Smallwood's ramp-invariant filter), the margin
of a test level over a predicted environment per octave band, and the P95/50 envelope
of several runs (the maximum predicted environment of NASA-HDBK-7005).

Accelerations in g here (cosim.analysis.G0 = 9.80665 m/s^2 per g); PSDs in g^2/Hz.

A run imports no scipy for it (scipy.signal takes 0.6 to 0.8 s to import here): the
streamed PSD (WelchPsd) is numpy's FFT of Hann segments, the SRS's oscillators run in a
small compiled filter (cosim/outputs/srs_filter.c, scipy.signal.lfilter's arithmetic bit
for bit, built by cosim.build.build_master) or, where it is not built, in lfilter itself.
"""
import ctypes
import math
from pathlib import Path

import numpy as np

from cosim.analysis import HannSegments, one_sided

#: Correlation of Hann-windowed segments overlapping by half (Harris 1978, Table 1:
#: 16.7 %), for the degrees of freedom of Welch's estimate.
HANN_HALF_OVERLAP_CORRELATION = 0.167
#: One-sided normal quantile of the P95/50 limit (95 % of cases at 50 % confidence:
#: the mean plus 1.645 standard deviations of the logarithms, NASA-HDBK-7005 sec. 4.3).
P95_50 = 1.6449
#: Quality factor of the SRS (Q = 10: 5 % of critical damping, the usual choice).
DEFAULT_Q = 10.0


def welch_psd(x, dt, resolution):
    """One-sided acceleration PSD by Welch's method: Hann segments overlapping by half,
    each less its mean, density scaling (scipy.signal.welch).

    Parameters
    ----------
    x : array_like
        Acceleration samples [g], uniformly spaced.
    dt : float
        Sample interval [s], > 0.
    resolution : float
        Frequency resolution wanted [Hz], > 0: segments of round(1 / (resolution dt))
        samples, at most the signal's length.

    Returns
    -------
    f : numpy.ndarray
        Frequencies [Hz], 0 to the Nyquist frequency 1 / (2 dt).
    psd : numpy.ndarray
        PSD [g^2/Hz].
    info : dict
        ``resolution_hz`` (fs / segment), ``segments`` (K), ``dof`` (the equivalent
        chi-square degrees of freedom, 2K / (1 + 2 (1 - 1/K) rho^2), rho the overlap
        correlation; Percival and Walden 1993, eq. 292b).

    References
    ----------
    Welch, IEEE Trans. Audio Electroacoustics 15:70 (1967); Harris, Proc. IEEE 66:51
    (1978); Percival and Walden, Spectral Analysis for Physical Applications (1993),
    sec. 6.17.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 8 or not np.all(np.isfinite(x)):
        raise ValueError(f"the signal must be 1-D, finite, of at least 8 samples; got "
                         f"shape {x.shape}")
    if not (dt > 0 and math.isfinite(dt)) or not (resolution > 0 and math.isfinite(resolution)):
        raise ValueError(f"sample interval {dt} s and resolution {resolution} Hz must be > 0")
    segment = min(x.size, segment_samples(dt, resolution))
    from scipy import signal

    f, psd = signal.welch(x, fs=1.0 / dt, window="hann", nperseg=segment,
                          noverlap=segment // 2, detrend="constant", scaling="density")
    return f, psd, welch_info(dt, segment, 1 + (x.size - segment) // (segment - segment // 2))


def segment_samples(dt, resolution):
    """Samples of a Welch segment for the resolution ``resolution`` [Hz] at the sample
    interval ``dt`` [s]: round(1 / (resolution dt)), at least 8."""
    return int(max(8, round(1.0 / (resolution * dt))))


def welch_info(dt, segment, k):
    """welch_psd's ``info`` of ``k`` segments of ``segment`` samples: the resolution [Hz],
    k, and the equivalent degrees of freedom 2K / (1 + 2 (1 - 1/K) rho^2)."""
    rho2 = HANN_HALF_OVERLAP_CORRELATION ** 2 if k > 1 else 0.0
    return {"resolution_hz": 1.0 / (segment * dt), "segments": int(k),
            "dof": 2.0 * k / (1.0 + 2.0 * (1.0 - 1.0 / k) * rho2)}


def grms(f, psd, f_low=0.0, f_high=math.inf):
    """Root mean square of the acceleration between ``f_low`` and ``f_high`` [Hz]: the
    square root of the PSD's integral over the band (trapezoidal rule) [g]."""
    band = (f >= f_low) & (f <= f_high)
    f, psd = f[band], psd[band]
    return float(math.sqrt(max(np.sum((psd[1:] + psd[:-1]) * np.diff(f)) / 2.0, 0.0)))


def srs_frequencies(f_low, f_high, per_octave=12):
    """Natural frequencies of an SRS [Hz]: ``per_octave`` per octave (1/12 octave: 2^(1/12)
    apart) from ``f_low`` up to at most ``f_high``."""
    if not (0 < f_low < f_high):
        raise ValueError(f"SRS band {f_low} to {f_high} Hz: need 0 < f_low < f_high")
    n = int(math.floor(per_octave * math.log2(f_high / f_low) + 1e-9)) + 1
    return f_low * 2.0 ** (np.arange(n) / per_octave)


def shock_response_spectrum(x, dt, frequencies, q=DEFAULT_Q):
    """Maximax absolute-acceleration shock response spectrum: for each natural frequency
    f_n, the largest |absolute acceleration| of a single-degree-of-freedom oscillator of
    quality factor Q (damping ratio 1 / (2 Q)) whose base moves with ``x``.

    Smallwood's ramp-invariant recursive filter (the input linear between samples):
    y_k = b0 x_k + b1 x_k-1 + b2 x_k-2 + 2 C y_k-1 - E^2 y_k-2 with E = exp(-zeta wn dt),
    K = wd dt, C = E cos K, S = E sin K, S' = S / K, b0 = 1 - S', b1 = 2 (S' - C),
    b2 = E^2 - S' (scipy.signal.lfilter). Accurate where f_n is well below the sample
    rate (f_n dt < about 0.1).

    Parameters
    ----------
    x : array_like
        Base acceleration [g], uniformly sampled (append zeros after a pulse to include
        the residual response).
    dt : float
        Sample interval [s].
    frequencies : array_like
        Natural frequencies [Hz], each below 1 / (2 dt).
    q : float
        Quality factor [1], > 0.5.

    Returns
    -------
    numpy.ndarray
        SRS [g] at ``frequencies``.

    References
    ----------
    Smallwood, "An improved recursive formula for calculating shock response spectra",
    Shock and Vibration Bulletin 51 (1981) 211-217; ISO 18431-4:2007.
    """
    srs = StreamedSrs(dt, frequencies, q)
    srs.add(x)
    return srs.peak


def _srs_filter(dt, fn, q):
    """(b, a) of Smallwood's ramp-invariant filter of the natural frequency ``fn`` [Hz]
    and quality factor ``q`` at the sample interval ``dt`` [s] (shock_response_spectrum)."""
    if not q > 0.5:
        raise ValueError(f"Q = {q} is out of range: must be > 0.5")
    if not 0 < fn < 0.5 / dt:
        raise ValueError(f"natural frequency {fn} Hz is out of range: (0, {0.5 / dt:g}) Hz")
    zeta = 1.0 / (2.0 * q)
    wn = 2.0 * math.pi * fn
    e = math.exp(-zeta * wn * dt)
    k = wn * math.sqrt(1.0 - zeta * zeta) * dt
    c, s = e * math.cos(k), e * math.sin(k)
    sp = s / k
    return [1.0 - sp, 2.0 * (sp - c), e * e - sp], [1.0, -2.0 * c, e * e]


def loglog_interpolate(f, f_points, values):
    """``values`` at ``f_points`` (a test level's breakpoints, e.g. a GEVS curve)
    interpolated on log-log axes at ``f`` (straight lines in dB per octave between
    breakpoints); NaN outside the breakpoints."""
    f = np.asarray(f, dtype=float)
    out = np.full(f.shape, np.nan)
    inside = (f >= f_points[0]) & (f <= f_points[-1])
    out[inside] = 10.0 ** np.interp(np.log10(f[inside]), np.log10(f_points),
                                    np.log10(values))
    return out


def octave_margins(f, psd, f_points, levels):
    """Margin of a test level over a PSD per octave band: 10 log10(level power / PSD
    power) [dB] over each band [f_c / sqrt 2, f_c sqrt 2], f_c = 2^n Hz, that the level
    covers wholly and the PSD has bins in; positive where the test is above.

    Returns
    -------
    list of dict
        ``centre_hz``, ``margin_db``, in frequency order.
    """
    level = loglog_interpolate(f, f_points, levels)
    rows = []
    n_low = math.ceil(math.log2(f_points[0]) + 0.5)
    n_high = math.floor(math.log2(f_points[-1]) - 0.5)
    for n in range(n_low, n_high + 1):
        lo, hi = 2.0 ** (n - 0.5), 2.0 ** (n + 0.5)
        band = (f >= lo) & (f < hi) & np.isfinite(level)
        if np.count_nonzero(band) < 1 or not np.sum(psd[band]) > 0:
            continue
        rows.append({"centre_hz": 2.0 ** n,
                     "margin_db": float(10.0 * math.log10(np.sum(level[band])
                                                          / np.sum(psd[band])))})
    return rows


def p95_50(spectra):
    """P95/50 envelope of spectra (PSDs or SRSs) of N >= 2 runs on the same frequencies:
    10^(mean + 1.645 std) of their base-10 logarithms per frequency (the normal tolerance
    limit of 95 % of cases at 50 % confidence, NASA-HDBK-7005 sec. 4.3.2); a frequency
    where a run is not positive is NaN."""
    spectra = np.asarray(spectra, dtype=float)
    if spectra.ndim != 2 or spectra.shape[0] < 2:
        raise ValueError(f"need the spectra of at least 2 runs, got shape {spectra.shape}")
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.where(spectra > 0, np.log10(spectra), np.nan)
    return 10.0 ** (np.mean(logs, axis=0) + P95_50 * np.std(logs, axis=0, ddof=1))


class WelchPsd:
    """welch_psd of a signal whose samples come in pieces (:meth:`add`), in a memory that
    does not grow with its length: each whole segment is taken as it fills (Hann,
    overlapping by half, less its mean), and :meth:`result` gives what welch_psd gives
    for all the samples at once (the same segments, cosim.analysis.HannSegments; equal
    to rounding).

    Parameters
    ----------
    dt : float
        Sample interval [s].
    resolution : float
        Frequency resolution wanted [Hz] (segments of round(1 / (resolution dt)) samples).
    """

    def __init__(self, dt, resolution):
        self.dt = float(dt)
        self.segment = segment_samples(dt, resolution)
        self._segments = HannSegments(self.segment)

    def add(self, x):
        """Add samples ``x`` [g]."""
        self._segments.add(x)

    @property
    def ready(self):
        """True once a whole segment has come (:meth:`result` has a PSD to give)."""
        self._segments.settle()
        return self._segments.segments > 0

    def result(self):
        """(f [Hz], PSD [g^2/Hz], info) as welch_psd; ValueError before a whole segment."""
        if not self.ready:
            raise ValueError(f"fewer samples than one segment of {self.segment}: no PSD")
        k, w = self._segments.segments, self._segments.window
        psd = one_sided(self._segments.power / k / (np.sum(w ** 2) / self.dt), self.segment)
        return np.fft.rfftfreq(self.segment, self.dt), psd, welch_info(self.dt, self.segment, k)


#: The compiled oscillators of StreamedSrs, built in place by cosim.build.build_master.
SRS_LIBRARY = Path(__file__).with_name("outputs") / "srs_filter.so"


def _compiled_srs():
    """``srs_maximax`` of SRS_LIBRARY, or None where it cannot be loaded."""
    try:
        function = ctypes.CDLL(str(SRS_LIBRARY)).srs_maximax
    except (OSError, AttributeError):
        return None
    function.restype = None
    function.argtypes = (ctypes.c_void_p,) * 4 + (ctypes.c_long, ctypes.c_long)
    return function


class StreamedSrs:
    """shock_response_spectrum of a signal whose samples come in pieces (:meth:`add`):
    each oscillator's filter carries its state from piece to piece, so :attr:`peak` is
    the maximax of the whole signal. The filters run in srs_filter.c where it is built,
    else in scipy.signal.lfilter (its ``zi``), with the same numbers."""

    def __init__(self, dt, frequencies, q=DEFAULT_Q):
        self.frequencies = np.asarray(frequencies, dtype=float)
        filters = [_srs_filter(dt, fn, q) for fn in self.frequencies]
        self._coef = np.array([b + a[1:] for b, a in filters])   # b0 b1 b2 a1 a2
        self._state = np.zeros((self.frequencies.size, 2))
        self.peak = np.zeros(self.frequencies.size)
        self._compiled = _compiled_srs()

    def add(self, x):
        """Add samples ``x`` [g]."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.size == 0:
            return
        if self._compiled is not None:
            self._compiled(self._coef.ctypes.data, self._state.ctypes.data,
                           self.peak.ctypes.data, x.ctypes.data, x.size, self.peak.size)
            return
        from scipy import signal

        for i, (b0, b1, b2, a1, a2) in enumerate(self._coef):
            y, self._state[i] = signal.lfilter([b0, b1, b2], [1.0, a1, a2], x,
                                               zi=self._state[i])
            self.peak[i] = max(self.peak[i], float(np.max(np.abs(y))))
