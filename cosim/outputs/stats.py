"""What the summary and the plots need of a run, gathered as its record streams by
(:class:`RunStats`), so that a run's memory does not grow with its length.

The master hands the record over in chunks of rows (cosim.master.RECORD_CHUNK); each
chunk is added here and may then be dropped. What is kept:

- sums, extremes and counts over the analysis window (peak, RMS, means, the largest
  sinkage, the time past the vanes, ...): exact, whatever the run's length;
- the 20 ms window means' peak (cosim.analysis.window_means), each window's mean over
  the same samples in the same order as the whole-record computation;
- the spectra of the centroid acceleration and of the wheels' contact radii
  (:class:`Spectrum`): of the whole window while it has at most SPECTRUM_SEGMENT
  samples (every run up to about 2600 s of window at 2.5 ms, i.e. 145 m at 200 m/h:
  the same arrays as cosim.analysis computes from the whole record), beyond it Welch's
  average over segments of that length;
- the plotted traces (:class:`Traces`): every row while the run can have at most
  2 PLOT_BINS rows, beyond it per bin of rows the minimum and the maximum.
"""
import math
import re

import numpy as np

from cosim import analysis, vibration

#: Rows of the record a run holds at once: the master hands its record over in chunks
#: of this many rows (cosim.master; 8192 lines of 130 values: 8.5 MB), and
#: cosim.outputs.run_summary.run_stats adds a kept record in the same chunks, so that
#: its figures are the same bit for bit.
RECORD_CHUNK = 8192
#: Samples of the longest spectrum taken whole, and of Welch's segments beyond it
#: (2^20: 2621 s at 2.5 ms, a resolution of 0.38 mHz; 8 MB per signal).
SPECTRUM_SEGMENT = 2 ** 20
#: Bins of a plotted trace of a long run (2 points each: its minimum and maximum); a run
#: of at most 2 PLOT_BINS rows is plotted with every row.
PLOT_BINS = 2 ** 17
def wheels_of(columns):
    """The wheels i whose soil forces a record holds (its columns ``wheel<i>.force.z``):
    1, 2, 3 for the planar rover (cosim.master), 1 to 6 for the spatial one
    (cosim.spatial)."""
    return tuple(sorted(int(c[len("wheel"):-len(".force.z")]) for c in columns
                        if re.fullmatch(r"wheel\d+\.force\.z", c)))


def traces_of(wheels):
    """The plotted traces of a run with ``wheels``: name -> (x column, y column)."""
    return {"az_peak": ("time", "rover.chassis.az_peak"),
            "az": ("time", "rover.chassis.az"),
            **{f"height[{i}]": (f"rover.query[{i}].x", f"terrain.height[{i}]") for i in wheels},
            **{f"force.z[{i}]": ("time", f"wheel{i}.force.z") for i in wheels},
            **{f"force.x[{i}]": ("time", f"wheel{i}.force.x") for i in wheels}}


def means_of(wheels):
    """Columns whose mean over the analysis window the summary uses, for ``wheels``."""
    return (("rover.chassis.vx",)
            + tuple(f"wheel{i}.{n}" for n in ("slip", "drawbar_pull", "normal_force",
                                              "stiffness", "unload.stiffness") for i in wheels)
            + tuple(f"rover.wheel[{i}].omega" for i in wheels))


class Spectrum:
    """The amplitude spectrum and band RMS of a signal whose samples come in pieces.

    While the signal has at most ``segment`` samples they are kept, and the spectrum is
    cosim.analysis.amplitude_spectrum of them all and the band RMS cosim.analysis.band_rms
    (the same arrays, bit for bit). Beyond it, Welch's method: Hann-windowed segments of
    ``segment`` samples overlapping by half, each less its own mean; the amplitude
    spectrum is the square root of the segments' mean power, with the coherent-gain
    normalisation of amplitude_spectrum (a sine of amplitude A on a bin still shows A),
    and the band RMS the square root of the band's power in the noise-equivalent
    normalisation (sum of the one-sided 2 |X_k|^2 / (N sum w^2): for a stationary
    signal, the variance in the band). The samples after the last whole segment are not
    used.

    Parameters
    ----------
    dt : float
        Sample interval [s], > 0.
    segment : int, optional
        Samples of the longest whole spectrum and of Welch's segments [1], even, >= 4
        (default SPECTRUM_SEGMENT).

    References
    ----------
    Welch, "The use of fast Fourier transform for the estimation of power spectra: a
    method based on time averaging over short, modified periodograms", IEEE Trans.
    Audio Electroacoustics 15:70 (1967). Heinzel, Rüdiger, Schilling, "Spectrum and
    spectral density estimation by the Discrete Fourier transform (DFT)", 2002, sections
    8 to 10 (normalisations of linear and density spectra).
    """

    def __init__(self, dt, segment=None):
        self.dt = float(dt)
        self.segment = int(SPECTRUM_SEGMENT if segment is None else segment)
        self._segments = analysis.HannSegments(self.segment)

    def add(self, x):
        """Add samples ``x`` [unit of the signal] (1-D)."""
        self._segments.add(x)

    @property
    def segments(self):
        """Welch segments taken (0: the spectrum is of the whole signal)."""
        return self._segments.segments

    @property
    def whole(self):
        """True while the spectrum is of all the samples (no Welch segment taken)."""
        return self.segments == 0

    def _mean_power(self):
        """The segments' mean |rfft|^2, the last whole segment taken (Welch)."""
        self._segments.settle()
        return self._segments.power / self.segments

    def amplitude(self):
        """(frequencies [Hz], amplitude [unit of the signal]), as
        analysis.amplitude_spectrum."""
        if self.whole:
            return analysis.amplitude_spectrum(self._segments.held(), self.dt)
        w = self._segments.window
        amp = analysis.one_sided(np.sqrt(self._mean_power()) / w.sum(), self.segment)
        return np.fft.rfftfreq(self.segment, self.dt), amp

    def band_rms(self, f_low, f_high):
        """RMS between ``f_low`` and ``f_high`` [Hz] [unit of the signal], as
        analysis.band_rms."""
        if self.whole:
            return analysis.band_rms(self._segments.held(), self.dt, f_low, f_high)
        w = self._segments.window
        power = analysis.one_sided(self._mean_power(), self.segment)
        power /= self.segment * np.sum(w * w)
        f = np.fft.rfftfreq(self.segment, self.dt)
        return float(np.sqrt(power[(f >= f_low) & (f <= f_high)].sum()))


class WindowMeans:
    """The peak of cosim.analysis.window_means of a signal whose samples come in pieces:
    the same windows and, for each, the mean of the same samples."""

    def __init__(self, step, window):
        self.step, self.window = float(step), float(window)
        self.n = analysis.window_samples(self.step, self.window)
        self._started = False
        self._carry = np.empty(0)
        self.peak = None

    def add(self, t, x):
        """Add samples ``x`` at times ``t`` [s]."""
        if self.n is None:
            return
        x = np.asarray(x, dtype=float)
        if not self._started:
            first = analysis.first_in_window(t, self.step, self.window)
            if first is None:
                return
            self._started = True
            x = x[first:]
        x = np.concatenate([self._carry, x])
        count = x.size // self.n
        if count:
            means = x[:count * self.n].reshape(count, self.n).mean(axis=1)
            peak = analysis.peak(means)
            self.peak = peak if self.peak is None else max(self.peak, peak)
        self._carry = x[count * self.n:]


class Traces:
    """The plotted traces ``names`` (traces_of) of a run of at most ``n_max`` rows: every
    row where
    n_max <= 2 ``bins`` (default PLOT_BINS), else, per bin of ``bin_rows`` =
    ceil(n_max / bins) rows,
    the row of the trace's minimum and that of its maximum, in their order (min/max
    decimation: every extreme of the trace is drawn)."""

    def __init__(self, n_max, names, bins=None):
        bins = PLOT_BINS if bins is None else bins
        self.bin_rows = 1 if n_max <= 2 * bins else int(math.ceil(n_max / bins))
        self.names = dict(names)
        self._parts = {name: ([], []) for name in self.names}
        self._carry = None

    def add(self, columns):
        """Add rows: ``columns`` {column name: values}."""
        if self.bin_rows == 1:
            for name, (x, y) in self.names.items():
                self._parts[name][0].append(columns[x])
                self._parts[name][1].append(columns[y])
            return
        if self._carry is not None:
            columns = {c: np.concatenate([self._carry[c], v]) for c, v in columns.items()}
        rows = len(next(iter(columns.values())))
        whole = rows - rows % self.bin_rows
        self._reduce({c: v[:whole] for c, v in columns.items()})
        self._carry = {c: v[whole:] for c, v in columns.items()}

    def _reduce(self, columns, bin_rows=None):
        b = bin_rows or self.bin_rows
        for name, (x_name, y_name) in self.names.items():
            x, y = columns[x_name], columns[y_name]
            if y.size == 0:
                continue
            bins = y.reshape(-1, b)
            base = np.arange(bins.shape[0]) * b
            low, high = base + bins.argmin(axis=1), base + bins.argmax(axis=1)
            pick = np.stack([np.minimum(low, high), np.maximum(low, high)], axis=1).ravel()
            self._parts[name][0].append(x[pick])
            self._parts[name][1].append(y[pick])

    def finish(self):
        """The last, partial bin."""
        if self._carry is not None:
            rows = len(next(iter(self._carry.values())))
            if rows:
                self._reduce(self._carry, rows)
            self._carry = None

    def trace(self, name):
        """(x, y) of the trace ``name`` (of :attr:`names`)."""
        xs, ys = self._parts[name]
        return (np.concatenate(xs) if xs else np.empty(0),
                np.concatenate(ys) if ys else np.empty(0))


#: The environment's analysis (cosim.vibration): the PSD's resolution [Hz], the SRS's
#: quality factor, its lowest natural frequency [Hz] and its highest as a fraction of
#: the sample rate (Smallwood's filter wants f_n dt below about 0.1), 1/12 octave apart.
PSD_RESOLUTION = 0.5
SRS_Q = 10.0
SRS_LOWEST = 1.0
SRS_HIGHEST_PER_RATE = 0.1
AXES = ("az", "ax")
#: The axes of the spatial rover's mount points (their points carry a y).
AXES_3D = ("az", "ax", "ay")


class Environment:
    """The vibration environment of mount points (issue 27), gathered in pieces: per
    point and axis the acceleration's Welch PSD and maximax SRS over the analysis window
    [g] (cosim.vibration.WelchPsd, StreamedSrs), its samples the communication step's
    means.

    Parameters
    ----------
    points : list of tuples
        (name, mount slot j, x [m], z [m]), and y [m] after z for the spatial rover
        (cosim.master.mount_points): its points have three axes (AXES_3D), the planar
        rover's two (AXES).
    step : float
        Sample interval: the communication step [s].
    """

    def __init__(self, points, step):
        self.points = points
        self.step = float(step)
        self.srs_frequencies = vibration.srs_frequencies(SRS_LOWEST,
                                                         SRS_HIGHEST_PER_RATE / self.step)
        #: The points' axes (AXES or AXES_3D).
        self.axes = AXES_3D if any(len(p) == 5 for p in points) else AXES
        #: (point name, axis) of each spectrum, the points in order, az before ax
        self.keys = [(name, axis) for name, *_ in points for axis in self.axes]
        self.psd = {key: vibration.WelchPsd(self.step, PSD_RESOLUTION) for key in self.keys}
        self.srs = {key: vibration.StreamedSrs(self.step, self.srs_frequencies, SRS_Q)
                    for key in self.keys}

    @property
    def ready(self):
        """True where the window has given every PSD a whole segment (else the run has no
        environment to report)."""
        return next(iter(self.psd.values())).ready

    def columns(self):
        """The record's columns of the points' accelerations, with (name, axis)."""
        return [((name, axis), f"rover.mount[{j}].{axis}")
                for name, j, *_ in self.points for axis in self.axes]

    def add(self, col, mask):
        """Add the rows ``mask`` of the record's columns ``col`` ({name: values})."""
        for key, column in self.columns():
            x = col[column][mask] / analysis.G0
            self.psd[key].add(x)
            self.srs[key].add(x)


class RunStats:
    """What the summary (cosim.outputs.run_summary.summary) and the plots need of a run, gathered
    from its record chunk by chunk (:meth:`add`).

    Parameters
    ----------
    columns : list of str
        The record's columns, "time" first (cosim.master.record_columns).
    step : float
        Communication step [s].
    profile_start : float
        Start of the analysis window: the front wheel's x from which rows count [m].
    vane_heights : sequence of float or None
        Each wheel's vane height [m] (None: a smooth rim), for the time past the vanes.
    n_max : int
        Rows the run can have at most (it sets the plotted traces' bins).
    peak_window : float
        Window of the window means' peak [s].
    traces : bool
        Gather the plotted traces (``traces``: a Traces, else None: a run without plots).
    mounts : list
        The environment's points (Environment; ``environment``: None without them).
    """

    def __init__(self, columns, step, profile_start, vane_heights, n_max, peak_window,
                 traces=True, mounts=()):
        self.columns = list(columns)
        self.step = float(step)
        self.profile_start = float(profile_start)
        self.vane_heights = list(vane_heights)
        self.rows = 0
        self.last_time = 0.0
        self.window_rows = 0
        self.window_start = self.window_end = None
        self.front_x_max = -math.inf
        self.peak_az = 0.0
        self._sum_az2 = 0.0
        self.window_means = WindowMeans(step, peak_window)
        #: The record's wheels (wheels_of).
        self.wheels = wheels_of(self.columns)
        self.spectra = {name: Spectrum(step) for name in
                        ["rover.chassis.az"] + [f"wheel{i}.contact_radius" for i in self.wheels]}
        self._sums = dict.fromkeys(means_of(self.wheels), 0.0)
        self.radius_range = {i: [math.inf, -math.inf] for i in self.wheels}
        self.max_sinkage = -math.inf
        self.deep_rows = 0
        self.traces = Traces(n_max, traces_of(self.wheels)) if traces else None
        #: The spatial rover's attitude over the window (a record with its columns):
        #: the largest |roll| and |pitch| [rad], the smallest tip-over margin [rad].
        self.attitude = ({"roll": 0.0, "pitch": 0.0, "tipover": math.inf}
                         if "rover.chassis.roll" in self.columns else None)
        self.environment = Environment(list(mounts), step) if mounts else None

    def add(self, chunk):
        """Add rows of the record (a 2-D array in ``columns`` order)."""
        if len(chunk) == 0:
            return
        col = {name: chunk[:, j] for j, name in enumerate(self.columns)}
        self.rows += len(chunk)
        self.last_time = float(col["time"][-1])
        if self.traces is not None:  # copies: the master reuses the chunk's memory
            self.traces.add({c: col[c].copy()
                             for c in {c for pair in self.traces.names.values() for c in pair}})
        front = col["rover.query[1].x"]
        self.front_x_max = max(self.front_x_max, float(front.max()))
        mask = front >= self.profile_start
        if not mask.any():
            return
        t = col["time"][mask]
        if self.window_start is None:
            self.window_start = float(t[0])
        self.window_end = float(t[-1])
        self.window_rows += t.size
        az = col["rover.chassis.az"][mask]
        self.peak_az = max(self.peak_az, analysis.peak(az))
        self._sum_az2 += float(np.sum(az * az))
        self.window_means.add(t, az)
        for name, spectrum in self.spectra.items():
            spectrum.add(col[name][mask])
        for name in self._sums:
            self._sums[name] += float(np.sum(col[name][mask]))
        deep = np.zeros(t.size, dtype=bool)
        for i, height in zip(self.wheels, self.vane_heights):
            radius = col[f"wheel{i}.contact_radius"][mask]
            low, high = self.radius_range[i]
            self.radius_range[i] = [min(low, float(radius.min())), max(high, float(radius.max()))]
            sinkage = col[f"wheel{i}.sinkage"][mask]
            self.max_sinkage = max(self.max_sinkage, float(sinkage.max()))
            if height is not None:
                deep |= sinkage > height
        self.deep_rows += int(np.count_nonzero(deep))
        if self.environment is not None:
            self.environment.add(col, mask)
        if self.attitude is not None:
            a = self.attitude
            a["roll"] = max(a["roll"], analysis.peak(col["rover.chassis.roll"][mask]))
            a["pitch"] = max(a["pitch"], analysis.peak(col["rover.chassis.pitch"][mask]))
            a["tipover"] = min(a["tipover"], float(col["rover.tipover.margin"][mask].min()))

    def finish(self):
        """Close the plotted traces' last bin; returns self."""
        if self.traces is not None:
            self.traces.finish()
        return self

    def mean(self, name):
        """Mean of the column ``name`` (of means_of) over the analysis window."""
        return self._sums[name] / self.window_rows

    @property
    def rms_az(self):
        """RMS of the centroid acceleration over the analysis window [m/s^2]."""
        return math.sqrt(self._sum_az2 / self.window_rows)
