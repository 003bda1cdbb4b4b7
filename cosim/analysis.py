"""Signal analysis of the centroid acceleration: amplitude spectrum, dominant frequency,
peak and RMS.

The paper (section 5.3, Figures 31 to 33) processes the centroid acceleration "by
Fourier transform (FFT) and window function" into an amplitude-frequency curve; it does
not name the window. We use a Hann window with amplitude (coherent-gain) correction, so
that a sine of amplitude A shows a peak of height A at its frequency.
"""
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
    spectrum = np.abs(np.fft.rfft(w * (x - x.mean()))) / w.sum()
    spectrum[1:] *= 2.0
    if x.size % 2 == 0:
        spectrum[-1] /= 2.0
    return np.fft.rfftfreq(x.size, dt), spectrum


def dominant_frequency(f, amplitude, f_min=0.0):
    """Frequency [Hz] of the largest amplitude at f > max(f_min, 0) (DC excluded)."""
    mask = f > max(f_min, 0.0)
    if not mask.any():
        raise ValueError(f"no spectral line above f_min = {f_min} Hz")
    return float(f[mask][np.argmax(amplitude[mask])])


def peak(x):
    """Largest magnitude of a signal [unit of x]."""
    return float(np.max(np.abs(x)))


def rms(x):
    """Root mean square about zero [unit of x]."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))
