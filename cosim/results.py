"""Results of a run: the summary figures, the CSV time series and the plots.

The analysis window is the time the rover spends on the profile: from the front
wheel reaching the start of the rough section (x = run_in) to the end of the record
(the rear wheel passing the end of the profile, or the time limit).

Peak and RMS are those of ``rover.chassis.az``, the centroid vertical acceleration
averaged over each communication step (the reading of an accelerometer sampled at 1/h,
100 Hz by default). The within-step extreme ``rover.chassis.az_peak`` is recorded and
plotted, but it depends on the rover's internal step and does not converge with it.

A run's folder is written whole or not at all (``cosim.staging.staged``): its files go into a
temporary folder beside it, which then replaces it, so a folder never mixes the files
of two runs and a run that could not be written leaves the previous one as it was.
"""
import ctypes
import json
import math
import os
import sys
import traceback
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from cosim import analysis
from cosim.outputs.stats import RECORD_CHUNK, TRACES, RunStats
from cosim.plot_process import PLOTS
from cosim.png_file import write_png
from cosim.staging import check_name, check_own_folder

WHEELS = (1, 2, 3)
#: What a run writes into its folder, by name (run.py --outputs, experiment specs).
OUTPUTS = {"all": "timeseries.csv, summary.json and the four PNGs",
           "data": "timeseries.csv and summary.json (no plots)",
           "summary": "summary.json only (for sweeps)"}
#: The files each OUTPUTS setting writes into a run folder.
OUTPUT_FILES = {"all": ("summary.json", "timeseries.csv") + PLOTS,
                "data": ("summary.json", "timeseries.csv"),
                "summary": ("summary.json",)}
#: The files a run folder holds (cosim/run.py, the runs of a sweep). A folder holding
#: nothing else is a run's: a new run may replace it whole.
RUN_FILES = ("timeseries.csv", "timeseries.parquet", "summary.json", "acceleration.png", "spectrum.png",
             "profile.png", "forces.png", "error.txt")
#: Lunar gravity [m/s^2], as in wheel_soil.soils (the mass share of a wheel is N / g).
LUNAR_GRAVITY = 1.62
#: Window of the step-independent peak [s]: means over fixed 20 ms stretches of time
#: (cosim.analysis.window_means), the master's default step.
PEAK_WINDOW = 0.02


def _setting(case, instances, variable, default):
    """The value of ``variable`` set on the first of ``instances`` that sets it."""
    for instance in instances:
        if variable in case.settings.get(instance, {}):
            return case.settings[instance][variable]
    return default


def vane_heights(case):
    """Each wheel's vane height [m], None for a smooth rim: the ``vane.height`` setting
    (wheel<i>, then wheels) or the FMU's default; a rim with ``vane.count`` 0 has none.
    Sinking deeper than it, the collar rim would bear on the soil, which the wheel-soil
    model leaves out (fmus/wheel_soil/readme.md, "Errors and limits")."""
    from cosim.build import source_attribute

    geometry = {field: start for field, start, *_ in
                source_attribute("wheel_soil.geometry", "GEOMETRY")}
    heights = []
    for i in WHEELS:
        instances = [f"wheel{i}", "wheels"]
        smooth = _setting(case, instances, "vane.count", geometry["vane_count"]) == 0
        heights.append(None if smooth else
                       _setting(case, instances, "vane.height", geometry["vane_height"]))
    return heights


def new_stats(case, columns, n_max, profile_start):
    """The empty RunStats of a run of ``case`` (cosim.outputs.stats)."""
    return RunStats(columns, case.step, profile_start, vane_heights(case), n_max, PEAK_WINDOW)


def run_stats(result):
    """What the summary and the plots need of a run (a cosim.master.Result): its
    ``stats``, gathered as it ran, or those of its kept record."""
    if result.stats is not None:
        return result.stats
    stats = new_stats(result.case, result.columns, len(result.data), result.profile_start)
    result.stats = stats
    for start in range(0, len(result.data), RECORD_CHUNK):
        stats.add(result.data[start:start + RECORD_CHUNK])
    return stats.finish()


def spectrum_figures(case, stats, f, amp):
    """The spectrum's identified lines and the terrain band (cosim.analysis).

    Vane line: the mean rate of the contact radius' ripple (what excites the rover): the
    vane passing frequency, the wheels' mean spin rate times the number of vane groups
    over 2 pi, times the ripple's order per vane pitch, the whole multiple of it nearest
    to the tallest line of the wheels' contact-radius spectra (1 with the paper's mirror
    rows, 2 with rows half a pitch apart; 1 where the radius does not ripple, a chevron
    whose tips cover the pitch). Not that tallest line itself: the spin rate wanders with
    the slip over the terrain's long slopes, which spreads the ripple over a band whose
    tallest bin is one stretch's rate (rough mare at 200 m/h, seed 1: 10 s means of the
    passing rate from 0.76 to 0.94 Hz, tallest bin 0.909 Hz, mean rate 0.854 Hz;
    docs/results.md); bounce mode: sqrt(k / m) / (2 pi) with k the mean of the wheels' soil stiffness
    (the elastic slope unload.stiffness where the soil remembers, else stiffness)
    and m the mean wheel load over lunar gravity; terrain band: the temporal frequencies
    v / lambda of the profile's wavelengths, from the section length down to two sample
    spacings, at the mean speed v. Amplitudes in g.
    """
    from cosim.build import source_attribute

    geometry = source_attribute("wheel_soil.geometry", "GEOMETRY")
    wheels = ["wheel1", "wheels"]
    count = _setting(case, wheels, "vane.count",
                     next(start for field, start, *_ in geometry if field == "vane_count"))
    omega = np.mean([stats.mean(f"rover.wheel[{i}].omega") for i in WHEELS])
    passing_hz = float(omega * count / (2.0 * np.pi))
    order = 1
    if passing_hz > 0.0 and all(high > low for low, high in stats.radius_range.values()):
        tallest = np.mean([analysis.dominant_frequency(
            *stats.spectra[f"wheel{i}.contact_radius"].amplitude()) for i in WHEELS])
        order = max(1, round(tallest / passing_hz))
    vane_hz = order * passing_hz
    # the soil's spring: where it remembers, the elastic slope the wheel bounces on
    # (unload.stiffness, issue 24), else the Bekker slope
    unload = np.mean([stats.mean(f"wheel{i}.unload.stiffness") for i in WHEELS])
    stiffness = unload if unload > 0.0 else np.mean(
        [stats.mean(f"wheel{i}.stiffness") for i in WHEELS])
    load = np.mean([stats.mean(f"wheel{i}.normal_force") for i in WHEELS])
    # undefined (nan) without a positive stiffness and load: no spring to bounce on
    bounce_hz = (float(np.sqrt(stiffness * LUNAR_GRAVITY / load) / (2.0 * np.pi))
                 if stiffness > 0.0 and load > 0.0 else math.nan)
    speed = float(stats.mean("rover.chassis.vx"))
    resolution = _setting(case, ["terrain"], "resolution",
                          source_attribute("terrain_profile.profile", "DEFAULT_RESOLUTION"))
    band = [speed / case.length, speed / (2.0 * resolution)]
    lines = analysis.spectral_lines(f, amp, vane_hz, bounce_hz)
    for line in lines:
        line["amplitude_g"] = line.pop("amplitude") / analysis.G0
    az = stats.spectra["rover.chassis.az"]
    in_band = (f >= band[0]) & (f <= band[1])
    dominant = analysis.dominant_frequency(f, amp)
    figures = {
        "dominant_frequency_is": analysis.identify(dominant, lines, band),
        "vane_line_hz": vane_hz,
        "bounce_mode_hz": bounce_hz,
        "lines": lines,
        "terrain_band_hz": band,
        "terrain_band_rms_g": None, "terrain_band_peak_hz": None, "terrain_band_peak_g": None,
        "above_band_rms_g": None,
    }
    if speed > 0.0 and in_band.any():  # a rover that did not move has no terrain band
        figures.update(
            terrain_band_rms_g=az.band_rms(*band) / analysis.G0,
            terrain_band_peak_hz=float(f[in_band][np.argmax(amp[in_band])]),
            terrain_band_peak_g=float(np.max(amp[in_band])) / analysis.G0,
            above_band_rms_g=az.band_rms(band[1], np.inf) / analysis.G0)
    return figures


class NoAnalysisWindow(ValueError):
    """The run has no analysis window: the rover did not reach the rough section. The
    run's outcome, found after the co-simulation (its record is kept as a failed run's),
    not a bad command line."""


def analysis_window(stats):
    """``stats`` (a RunStats) of a run that has an analysis window: NoAnalysisWindow
    where the front wheel did not reach the section (fewer than 8 rows in it)."""
    if stats.window_rows < 8:
        raise NoAnalysisWindow("the rover did not reach the rough section: no analysis window "
                               f"(front wheel at most at x = {stats.front_x_max:.3f} m, "
                               f"section starts at {stats.profile_start:.3f} m)")
    return stats


def summary(result, record=None):
    """Dict of the run's figures (SI units, accelerations also in g), after ``record``
    (what ran: cosim.run.run_record) when given. From the RunStats of the run
    (run_stats): the same figures whether the record was kept or streamed."""
    stats = analysis_window(run_stats(result))
    az = stats.spectra["rover.chassis.az"]
    f, amp = az.amplitude()
    # the peak of the step-mean acceleration: the within-step extreme (az_peak) depends
    # on the rover's internal step and is only plotted; the peak of means over the same
    # 20 ms stretches at every step dividing 20 ms (the step means' peak grows as the
    # step shrinks over an impulsive response): None for a step that does not divide
    # 20 ms, or without a whole window
    peak = stats.peak_az
    rms = stats.rms_az
    window_peak = stats.window_means.peak
    return {
        **case_fields(result.case),
        **(record or {}),
        "status": "done",
        "complete": result.complete,
        "window_s": [stats.window_start, stats.window_end],
        "peak_az_m_s2": peak,
        "peak_az_g": peak / analysis.G0,
        "peak_az_20ms_g": None if window_peak is None else window_peak / analysis.G0,
        "rms_az_m_s2": rms,
        "rms_az_g": rms / analysis.G0,
        "dominant_frequency_hz": analysis.dominant_frequency(f, amp),
        "mean_speed_m_per_h": float(stats.mean("rover.chassis.vx") * 3600.0),
        "max_sinkage_m": stats.max_sinkage,
        "sinkage_past_vanes_s": float(stats.deep_rows * result.case.step),
        "mean_slip": float(np.mean([stats.mean(f"wheel{i}.slip") for i in WHEELS])),
        "mean_drawbar_pull_n": float(np.mean([stats.mean(f"wheel{i}.drawbar_pull")
                                              for i in WHEELS])),
        "spectrum": {**spectrum_figures(result.case, stats, f, amp),
                     "method": ("whole window" if az.whole else
                                f"Welch, {az.segments} Hann segments of {az.segment} "
                                "samples overlapping by half")},
    }


def case_fields(case):
    """The case's own fields as the summary names them."""
    return {"surface": case.surface, "speed_command_m_per_h": case.speed,
            "length_m": case.length, "seed": case.seed,
            "communication_step_s": float(case.step)}


def failure_summary(result, record, error):
    """The summary of a run that an FMU stopped: what ran, and the error (no figures)."""
    return {**case_fields(result.case), **(record or {}), "status": "failed",
            "complete": False, "error": error,
            "failed_after_s": run_stats(result).last_time}


def check_run_folder(folder):
    """ValueError unless ``folder`` may receive a run: new, empty, or a run's (holding
    only RUN_FILES), and not a file. Run folders are replaced whole, so this is what
    keeps a run from deleting anything else."""
    check_own_folder(check_name(folder), RUN_FILES, "run",
                     ": a run replaces its folder whole")


def column_units(columns):
    """{column: unit} of recorded columns (``time`` and ``<instance>.<variable>``): the
    unit of each variable in its FMU's model description (the built FMUs)."""
    from fmpy import read_model_description

    from cosim.build import ensure_fmu
    from cosim.master import INSTANCES
    units = {}
    for fmu in sorted(set(INSTANCES.values())):
        md = read_model_description(str(ensure_fmu(fmu)))
        units[fmu] = {v.name: v.unit for v in md.modelVariables}
    out = {"time": "s"}
    for column in columns[1:]:
        instance, _, variable = column.partition(".")
        out[column] = units[INSTANCES[instance]][variable] or "1"
    return out


def csv_header(columns, units=None):
    """The CSV header: quoted names with their units in brackets, e.g.
    ``"rover.chassis.az [m/s2]"``; ``units``: column_units(columns), found when not
    given."""
    units = column_units(columns) if units is None else units
    return ",".join(f'"{c} [{units[c]}]"' for c in columns)


#: The compiled row formatter of write_table (cosim/csv_rows.c), built in place by
#: cosim.build.build_master.
CSV_LIBRARY = Path(__file__).with_name("csv_rows.so")
#: Rows formatted per call of the compiled formatter (a buffer of 1.8 MB at 99 columns).
CSV_CHUNK = 1024
#: Buffer bytes per value: the longest '%.10g' text of a double, "-1.234567891e-308"
#: (17 characters), and its separator.
CSV_VALUE_BYTES = 18


def csv_formatter():
    """``csv_rows`` of CSV_LIBRARY, loaded through ctypes.PyDLL (it calls the Python C
    API, so it runs holding the GIL, and an exception it sets is raised), or None where
    the library cannot be loaded (not built, another platform)."""
    try:
        function = ctypes.PyDLL(str(CSV_LIBRARY)).csv_rows
    except (OSError, AttributeError):
        return None
    function.restype = ctypes.c_ssize_t
    function.argtypes = (ctypes.c_void_p, ctypes.c_ssize_t, ctypes.c_ssize_t, ctypes.c_char_p)
    return function


def write_table_numpy(path, header, data):
    """The CSV of write_table by numpy.savetxt: ``header``, then the rows of ``data``
    with each value as Python's ``'%.10g' % value``, joined by commas."""
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")


class TableWriter:
    """The CSV of write_table_numpy written a block of rows at a time (:meth:`write`),
    byte for byte, several times faster (benchmarks/bench_outputs.py).

    The compiled ``csv_rows`` (csv_formatter) formats CSV_CHUNK rows of a float64 array
    per call. numpy.savetxt formats each row with Python's ``%``, which formats a float
    by CPython's ``PyOS_double_to_string(value, 'g', 10, 0, NULL)`` (David Gay's
    correctly rounded dtoa); csv_rows computes the same correctly rounded digits (ties to
    even) with exact 128-bit integers and lays them out the same way, and passes the
    values outside that path's range (nan, inf, subnormals, below 1e-18, from 1e37) to
    PyOS_double_to_string itself. The file is opened as numpy opens it (text, the
    locale's encoding). Without the library, numpy.savetxt formats each block.

    Parameters
    ----------
    path : path-like
        The CSV file, created (replaced) with ``header`` as its first line.
    header : str
        The header line (without its newline).
    """

    def __init__(self, path, header):
        self._formatter = csv_formatter()
        self._buffer = None
        self._out = open(path, "w")
        self._out.write(header + "\n")

    def write(self, block):
        """Append the rows of ``block`` (2-D)."""
        if self._formatter is None:
            np.savetxt(self._out, block, delimiter=",", fmt="%.10g")
            return
        block = np.ascontiguousarray(block, dtype=np.float64)
        rows, cols = block.shape
        size = min(rows, CSV_CHUNK) * (cols * CSV_VALUE_BYTES + 1)
        if self._buffer is None or len(self._buffer) < size:
            self._buffer = ctypes.create_string_buffer(size)
        for start in range(0, rows, CSV_CHUNK):
            chunk = block[start:start + CSV_CHUNK]
            written = self._formatter(chunk.ctypes.data, len(chunk), cols, self._buffer)
            self._out.write(str(memoryview(self._buffer)[:written], "ascii"))

    def close(self):
        self._out.close()


def write_table(path, header, data):
    """The CSV of write_table_numpy, byte for byte, several times faster: a TableWriter
    of the whole of ``data``."""
    writer = TableWriter(path, header)
    try:
        writer.write(data)
    finally:
        writer.close()


def write_summary(figures, path):
    """summary.json: ``figures`` as strict JSON (RFC 8259), an undefined figure (a float
    nan or infinite, e.g. a spectral line with no spectrum bin near it) as null."""
    Path(path).write_text(json.dumps(_strict(figures), indent=2, allow_nan=False) + "\n")


def _strict(value):
    """``value`` with every non-finite float in it replaced by None (JSON's null)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _strict(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(item) for item in value]
    return value


#: Resolution of the PNGs [dots per inch]; a 9 in wide figure is 990 pixels wide.
PLOT_DPI = 110
#: zlib level of the PNGs: level 1 compresses the run's PNGs in a third to a half of the
#: time of level 6 (zlib's default), for files 7 to 22 % larger.
PNG_COMPRESSION = 1


#: Each PNG's figure: height [in], rows of axes, and the minor ticks of its x axis that a
#: blank figure made in advance gets (the spectrum's log axis draws about 40).
FIGURE_LAYOUT = {"acceleration.png": (4, 1, 0), "forces.png": (6, 2, 0),
                 "spectrum.png": (4, 1, 40), "profile.png": (4, 1, 0)}
#: Major ticks per axis of a blank figure made in advance (the default run draws 6 to 10).
BLANK_TICKS = 10


def blank_figure(name, ticks=0):
    """The empty figure of the PNG ``name`` (of PLOTS) and its axes, placed with fixed
    margins (no layout pass).

    With ``ticks`` > 0, each axis also gets that many major ticks (and the x axis the minor
    ticks of FIGURE_LAYOUT) now: matplotlib makes them when it first draws the axis, with
    the same properties, and draws only as many as the data asks for, so a figure made in
    advance gives the same PNG byte for byte (tests/test_results_plots.py) while about a
    quarter of the drawing's cost has been paid before the data came (PlotProcess).

    Returns
    -------
    (matplotlib.figure.Figure, Axes or array of Axes)
    """
    from matplotlib import rc_context
    from matplotlib.figure import Figure

    height, rows, minor = FIGURE_LAYOUT[name]
    fig = Figure(figsize=(9, height), dpi=PLOT_DPI)
    # titles at the top of the axes, where matplotlib would place them (nothing is drawn
    # above the axes): without the search for tick labels in their way
    with rc_context({"axes.titley": 1.0}):
        axes = fig.subplots(rows, 1, sharex=True)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.6 / height,
                        top=1.0 - 0.35 / height, hspace=0.08)
    if ticks > 0:
        for ax in fig.axes:
            ax.xaxis.get_major_ticks(ticks)
            ax.yaxis.get_major_ticks(ticks)
            ax.xaxis.get_minor_ticks(minor)
    return fig, axes


def blank_figures(names, ticks=BLANK_TICKS, ready=None):
    """{name: blank_figure(name, ticks)} for the PNGs ``names``, in their order: what
    write_plots' ``blanks`` takes. ``ready``: a function telling that the run has come,
    asked before each figure; the figures not made by then are left to write_plots (the
    run is not kept waiting)."""
    blanks = {}
    for name in names:
        if ready is not None and ready():
            break
        blanks[name] = blank_figure(name, ticks)
    return blanks


def write_plots(result, figures, folder, names=PLOTS, blanks=None):
    """The PNGs ``names`` (of PLOTS; default all four) of a run; returns their paths.

    Drawn with matplotlib's object-oriented API on the Agg canvas (no pyplot), with fixed
    margins (no layout pass), plain tick labels on the spectrum's log axis (no mathtext)
    and a fast PNG compression: a third of the former cost. ``result``: a
    cosim.master.Result or its PlotRecord. The traces keep all their samples up to
    2 PLOT_BINS rows (cosim.outputs.stats.Traces; the default run has 0.13 million): at
    12 samples per pixel column, min/max (M4) decimation saved 0.1 s and, its runs not
    aligned to the pixel columns, drew spike flanks into neighbouring columns; a longer
    run's traces are its min/max per bin of rows, so that its memory and drawing time do
    not grow with its length. ``blanks``: figures made in advance ({name: blank_figure(name, ...)}), used
    (and taken out) for the PNGs they name; the others are made here.
    """
    from matplotlib.ticker import FormatStrFormatter, NullFormatter

    unknown = sorted(set(names) - set(PLOTS))
    if unknown:
        raise ValueError(f"unknown plots {unknown}: the plots are {', '.join(PLOTS)}")
    folder = Path(folder)
    run = result if isinstance(result, PlotRecord) else PlotRecord(result)
    title = f"{run.case.surface}, {run.case.speed:g} m/h, seed {run.case.seed}"
    blanks = {} if blanks is None else blanks

    def figure(name):
        return blanks.pop(name) if name in blanks else blank_figure(name)

    def acceleration():
        fig, ax = figure("acceleration.png")
        t, peak = run.traces["az_peak"]
        ax.plot(t, peak / analysis.G0, lw=0.5, color="0.6", label="peak within each step")
        t, az = run.traces["az"]
        ax.plot(t, az / analysis.G0, lw=0.8, label="mean over each step")
        ax.axvspan(*run.window, color="tab:green", alpha=0.07, label="analysis window")
        ax.set(xlabel="time [s]", ylabel="centroid vertical acceleration [g]", title=title)
        ax.legend(loc="upper right", fontsize=8)
        return fig

    def spectrum():
        f, amp = run.spectrum
        fig, ax = figure("spectrum.png")
        ax.plot(f, amp / analysis.G0, lw=0.8)
        ax.axvline(figures["dominant_frequency_hz"], color="tab:red", ls="--", lw=0.8,
                   label=f"dominant {figures['dominant_frequency_hz']:.3g} Hz")
        ax.set(xlabel="frequency [Hz]", ylabel="amplitude [g]", xscale="log",
               title=f"amplitude spectrum of the centroid acceleration (Hann window), {title}")
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlim(f[1], f[-1])
        ax.legend(fontsize=8)
        return fig

    def profile():
        fig, ax = figure("profile.png")
        for i in WHEELS:
            x, height = run.traces[f"height[{i}]"]
            ax.plot(x, height * 1e3, lw=0.8, label=f"ground under wheel {i}")
        ax.set(xlabel="x [m]", ylabel="height [mm]",
               title=f"road profile under the wheels, {title}")
        ax.legend(fontsize=8)
        return fig

    def forces():
        fig, axes = figure("forces.png")
        for i in WHEELS:
            axes[0].plot(*run.traces[f"force.z[{i}]"], lw=0.6, label=f"wheel {i}")
            axes[1].plot(*run.traces[f"force.x[{i}]"], lw=0.6, label=f"wheel {i}")
        axes[0].set(ylabel="Fz [N]", title=f"soil forces on the wheels, {title}")
        axes[1].set(xlabel="time [s]", ylabel="Fx [N]")
        axes[0].legend(fontsize=8)
        return fig

    drawers = {"acceleration.png": acceleration, "spectrum.png": spectrum,
               "profile.png": profile, "forces.png": forces}
    return [_save(drawers[name](), folder / name) for name in PLOTS if name in names]


def _save(fig, path):
    """Draw ``fig`` on the Agg canvas and write its pixels to the PNG ``path`` (as savefig
    would draw them, with its resolution and "Software" text) by cosim.png_file, which
    writes the same pixels in a quarter of the time of the Pillow encoder that savefig
    uses."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"
    return write_png(path, np.asarray(canvas.buffer_rgba()), dpi=fig.dpi,
                     text={"Software": software}, level=PNG_COMPRESSION)


class PlotRecord:
    """What :func:`write_plots` draws of a run (a cosim.master.Result), from its RunStats
    (run_stats): the case's surface, speed and seed, the plotted traces ({name of
    cosim.outputs.stats.TRACES: (x, y)}, every row of a run of up to 2 PLOT_BINS rows,
    else min/max per bin), the analysis window's first and last time [s] and the
    centroid acceleration's amplitude spectrum. A class of this module, so that the
    processes of :class:`PlotProcess` unpickle a run without importing cosim.master
    (fmpy and the FMU layer, 0.3 s)."""

    def __init__(self, result):
        stats = analysis_window(run_stats(result))
        case = result.case
        self.case = SimpleNamespace(surface=case.surface, speed=case.speed, seed=case.seed)
        self.traces = {name: stats.traces.trace(name) for name in TRACES}
        self.window = (stats.window_start, stats.window_end)
        self.spectrum = stats.spectra["rover.chassis.az"].amplitude()


def draw_groups(run, groups, blanks=None):
    """:func:`write_plots` of ``run`` (result, figures, folder) for each names of
    ``groups``: the first here, each other one at the same time in a forked copy of this
    process, which has done the imports already (and has a copy of ``blanks``, the
    figures made in advance). Ends with exit status 1 where a copy failed (the copy has
    written its traceback to stderr)."""
    copies = []
    for names in groups[1:]:
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the copy: draws its group and ends without returning
            status = 1
            try:
                write_plots(*run, names=names, blanks=blanks)
                status = 0
            except BaseException:
                traceback.print_exc()
            finally:
                sys.stderr.flush()
                os._exit(status)
        copies.append(pid)
    try:
        write_plots(*run, names=groups[0], blanks=blanks)
    finally:  # this one's own error, if any, written last
        failed = [pid for pid in copies if os.waitpid(pid, 0)[1] != 0]
    if failed:
        sys.exit(1)
