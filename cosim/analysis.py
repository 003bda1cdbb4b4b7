"""Signal analysis of the centroid acceleration: amplitude spectrum, dominant frequency,
peak and RMS, the identified lines (vane line and harmonics, bounce mode) and the
terrain band.

The paper (section 5.3, Figures 31 to 33) processes the centroid acceleration "by
Fourier transform (FFT) and window function" into an amplitude-frequency curve; it does
not name the window. We use a Hann window with amplitude (coherent-gain) correction, so
that a sine of amplitude A shows a peak of height A at its frequency.
"""
import math

import numpy as np

#: Standard gravity [m/s^2], the "g" of the paper's acceleration figures.
G0 = 9.80665


def hann_window(n):
    """The periodic Hann window w_k = (1 - cos(2 pi k / n)) / 2, k = 0 .. n-1 [1]
    (for spectral analysis: the DFT-even form).

    Computed as scipy.signal.get_window("hann", n) computes it, to the last bit (cosine
    of linspace(-pi, pi, n + 1), the last point dropped), without importing scipy.signal
    (about 0.6 s).

    Parameters
    ----------
    n : int
        Number of samples [1], >= 2.

    Returns
    -------
    numpy.ndarray
        The window [1].

    References
    ----------
    Harris, "On the use of windows for harmonic analysis with the discrete Fourier
    transform", Proc. IEEE 66:51 (1978): DFT-even windows; the cos^2 (Hann) window.
    """
    return (0.5 + 0.5 * np.cos(np.linspace(-np.pi, np.pi, n + 1)))[:-1]


def amplitude_spectrum(x, dt):
    """One-sided amplitude spectrum of a uniformly sampled signal.

    A(f_k) = 2 |X_k| / sum(w), X = rfft(w (x - mean x)) with the Hann window w
    (:func:`hann_window`); the DC and (for even length) Nyquist bins are not doubled.
    With the coherent-gain normalisation ``sum(w)`` a sine of amplitude A whose frequency
    falls on a bin has A(f) = A.

    Parameters
    ----------
    x : array_like
        Signal samples [any unit].
    dt : float
        Sample interval [s], > 0.

    Returns
    -------
    f : numpy.ndarray
        Frequencies [Hz].
    amplitude : numpy.ndarray
        Amplitude [unit of x].

    References
    ----------
    Heinzel, Rüdiger, Schilling, "Spectrum and spectral density estimation by the
    Discrete Fourier transform (DFT)", Max-Planck-Institut für Gravitationsphysik, 2002,
    sections 9 and 10 (coherent gain normalisation).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 4:
        raise ValueError(f"signal must be 1-D with at least 4 samples, got shape {x.shape}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"sample interval {dt} s is out of range: must be > 0")
    if not np.all(np.isfinite(x)):
        raise ValueError("signal contains NaN or infinite samples")
    w = hann_window(x.size)
    spectrum = one_sided(np.abs(np.fft.rfft(w * (x - x.mean()))) / w.sum(), x.size)
    return np.fft.rfftfreq(x.size, dt), spectrum


def one_sided(spectrum, n):
    """Fold the rfft of n samples into one side: every bin doubled but DC and (n even)
    Nyquist."""
    spectrum[1:] *= 2.0
    if n % 2 == 0:
        spectrum[-1] /= 2.0
    return spectrum


def dominant_frequency(f, amplitude, f_min=0.0):
    """Frequency [Hz] of the largest amplitude at f > max(f_min, 0) (DC excluded)."""
    mask = f > max(f_min, 0.0)
    if not mask.any():
        raise ValueError(f"no spectral line above f_min = {f_min} Hz")
    return float(f[mask][np.argmax(amplitude[mask])])


def peak(x):
    """Largest magnitude of a signal [unit of x]."""
    return float(np.max(np.abs(x)))


def window_means(t, x, step, window):
    """Means of a step-mean signal over fixed windows of absolute time.

    ``x[k]`` is the mean of a quantity over the communication step (t_k - step, t_k]
    (as ``chassis.az``: (vz(t_k) - vz(t_k - step)) / step). The windows are
    (m W, (m + 1) W], m integer, W = ``window``; each one wholly covered by the samples
    gives the mean of its n = W / step samples, which is the mean of the quantity over
    the window. Unlike the step means themselves, these cover the same stretches of
    time at every step that divides W, so their peak is comparable between steps (a
    shorter step's means resolve an impulsive response more sharply, and their peak
    grows with it: docs/results.md, "Communication step").

    Parameters
    ----------
    t : array_like
        Sample times t_k [s], ``step`` apart.
    x : array_like
        Step means at t_k [any unit].
    step : float
        Communication step [s], > 0.
    window : float
        Window W [s], an integer multiple of ``step`` (to 1e-9).

    Returns
    -------
    ends : numpy.ndarray
        End time (m + 1) W of each window [s].
    means : numpy.ndarray
        Mean over each window [unit of x].
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    n = window_samples(step, window)
    if n is None:
        raise ValueError(f"window {window} s is not an integer multiple of the step "
                         f"{step} s")
    first = first_in_window(t, step, window)
    if first is None:
        return np.empty(0), np.empty(0)
    count = (t.size - first) // n
    means = x[first:first + count * n].reshape(count, n).mean(axis=1)
    return t[first + n - 1:first + count * n:n], means


def window_samples(step, window):
    """Samples n = W / step of a window of window_means [1], or None where ``window`` is
    not an integer multiple of ``step`` (to 1e-9) or ``step`` is not positive."""
    ratio = window / step if step > 0 else 0.0
    n = int(round(ratio))
    return n if n >= 1 and abs(ratio - n) <= 1e-9 * ratio else None


def first_in_window(t, step, window):
    """Index of the first sample of the first window of window_means: the one after the
    first sample whose time is a multiple of W (it ends a window), or None where no
    sample of ``t`` [s] ends one."""
    cycles = np.asarray(t, dtype=float) / window
    ends = np.flatnonzero(np.abs(cycles - np.round(cycles)) <= 1e-6 * step / window)
    return None if ends.size == 0 else int(ends[0]) + 1


class HannSegments:
    """Welch's periodograms of a signal whose samples come in pieces: the sum of
    |rfft(w (s - mean s))|^2 over its segments s of ``n`` samples overlapping by half, w
    the periodic Hann window (hann_window), in order, in a memory of n samples.

    A segment is taken when the samples held fill it and more come (:meth:`add`), or at
    :meth:`settle`; until one is taken every sample is held (:meth:`held`), so a signal
    of at most n samples can still be analysed whole. The samples after the last whole
    segment are not used.

    Parameters
    ----------
    n : int
        Samples of a segment [1], even, >= 4.

    References
    ----------
    Welch, IEEE Trans. Audio Electroacoustics 15:70 (1967).
    """

    def __init__(self, n):
        self.n = int(n)
        self.window = hann_window(self.n)
        self.power = np.zeros(self.n // 2 + 1)
        self.segments = 0
        self._buffer = np.empty(self.n)
        self._count = 0

    def add(self, x):
        """Add samples ``x`` (1-D)."""
        x = np.asarray(x, dtype=float)
        while x.size:
            if self._count == self.n:  # full, and more come: one segment
                self._take()
            room = min(x.size, self.n - self._count)
            self._buffer[self._count:self._count + room] = x[:room]
            self._count += room
            x = x[room:]

    def settle(self):
        """Take the held samples as a segment where they fill one."""
        if self._count == self.n:
            self._take()

    def held(self):
        """The samples held, not yet in a segment (a view)."""
        return self._buffer[:self._count]

    def _take(self):
        s = self._buffer
        self.power += np.abs(np.fft.rfft(self.window * (s - s.mean()))) ** 2
        self.segments += 1
        half = self.n // 2
        s[:half] = s[half:]
        self._count = half


def rms(x):
    """Root mean square about zero [unit of x]."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def band_rms(x, dt, f_low, f_high):
    """RMS of the part of a signal between two frequencies (Parseval on the plain DFT).

    RMS^2 = sum over f_low <= f_k <= f_high of 2 |X_k|^2 / N^2 (DC and Nyquist counted
    once), X = rfft(x - mean x): the RMS of the signal band-passed by an ideal filter.

    Parameters
    ----------
    x : array_like
        Signal samples [any unit].
    dt : float
        Sample interval [s], > 0.
    f_low, f_high : float
        Band edges [Hz], f_low <= f_high.

    Returns
    -------
    float
        Band RMS [unit of x].
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    spectrum = one_sided(np.abs(np.fft.rfft(x - x.mean())) ** 2 / (n * n), n)
    f = np.fft.rfftfreq(n, dt)
    return float(np.sqrt(spectrum[(f >= f_low) & (f <= f_high)].sum()))


def line_near(f, amplitude, expected, tolerance):
    """The largest spectral line within ``tolerance`` of an expected frequency.

    Parameters
    ----------
    f, amplitude : numpy.ndarray
        The amplitude spectrum (:func:`amplitude_spectrum`) [Hz], [any unit].
    expected : float
        Expected line frequency [Hz].
    tolerance : float
        Half-width of the search band [Hz], at least two bins wide.

    Returns
    -------
    tuple of (float, float)
        Frequency [Hz] and amplitude [unit of amplitude] of the line; (nan, nan) when the
        band holds no bin above DC.
    """
    half = max(tolerance, 2.0 * (f[1] - f[0]))
    mask = (f > 0.0) & (np.abs(f - expected) <= half)
    if not mask.any():
        return math.nan, math.nan
    k = np.argmax(np.where(mask, amplitude, -np.inf))
    return float(f[k]), float(amplitude[k])


def spectral_lines(f, amplitude, vane_hz, bounce_hz, harmonics=3, relative_tolerance=0.1):
    """Identified lines of the centroid-acceleration spectrum.

    The vane line is the vane passing frequency, the wheels' mean spin rate times the
    number of vane groups over 2 pi (each vane strike lifts the wheel: the semistep
    ripple of the contact radius), with its harmonics; the bounce mode is the undamped
    vertical mode of a load share on the soil, sqrt(k / m) / (2 pi) with the soil's
    linearised stiffness k and the share m = N / g of the mean wheel load. Each is searched
    within +-relative_tolerance of its expected frequency (:func:`line_near`).

    Parameters
    ----------
    f, amplitude : numpy.ndarray
        The amplitude spectrum [Hz], [any unit].
    vane_hz : float
        Vane passing frequency [Hz], > 0.
    bounce_hz : float
        Bounce-mode frequency [Hz], > 0.
    harmonics : int
        Number of vane-line orders (1 = the line itself) [1].
    relative_tolerance : float
        Half-width of each search band as a fraction of its frequency [1].

    Returns
    -------
    list of dict
        One per line: name ("vane" with its order, or "bounce"), expected_hz, hz and
        amplitude [unit of amplitude].
    """
    expected = [(f"vane x{k}" if k > 1 else "vane", k * vane_hz)
                for k in range(1, harmonics + 1)] + [("bounce", bounce_hz)]
    lines = []
    for name, frequency in expected:
        hz, amp = line_near(f, amplitude, frequency, relative_tolerance * frequency)
        lines.append({"name": name, "expected_hz": float(frequency), "hz": hz,
                      "amplitude": amp})
    return lines


def identify(frequency, lines, band, relative_tolerance=0.1):
    """Name of what a frequency belongs to: the nearest identified line within its
    tolerance, else "terrain band" inside ``band`` [Hz], else "unidentified"."""
    near = [(abs(frequency - line["expected_hz"]), line["name"]) for line in lines
            if abs(frequency - line["expected_hz"]) <= relative_tolerance * line["expected_hz"]]
    if near:
        return min(near)[1]
    if band[0] <= frequency <= band[1]:
        return "terrain band"
    return "unidentified"


def bootstrap_mean_interval(values, level=0.95, resamples=4000, seed=0):
    """Percentile bootstrap interval of the mean (Efron and Tibshirani, An Introduction
    to the Bootstrap, 1993, chapter 13).

    The resampled means lie within [min, max] of the values, so the interval of a
    positive quantity is positive (unlike the t interval of a few widely spread values).
    Deterministic: the resampling takes ``seed``.

    Parameters
    ----------
    values : sequence of float
        At least two values [any unit].
    level : float
        Coverage [1], in (0, 1).
    resamples : int
        Number of bootstrap resamples [1].
    seed : int
        Seed of the resampling [1].

    Returns
    -------
    tuple of (float, float)
        Lower and upper bound [unit of values].
    """
    x = np.asarray(values, dtype=float)
    if x.size < 2:
        raise ValueError(f"the bootstrap interval needs at least 2 values, got {x.size}")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    tail = 0.5 * (1.0 - level)
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return float(low), float(high)
