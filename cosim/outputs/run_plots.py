"""The PNGs of a run (:func:`write_plots`): the centroid acceleration, its amplitude
spectrum, the road under the wheels and the wheel forces, drawn from the run's
:class:`PlotRecord` (its RunStats' traces and spectrum), in this process or in the
processes of cosim.outputs.plot_process (:func:`draw_groups`)."""
import os
import sys
import traceback
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from cosim import analysis
from cosim.outputs import PLOTS
from cosim.outputs.png_file import write_png
from cosim.outputs.run_summary import analysis_window, run_stats

#: Resolution of the PNGs [dots per inch]; a 9 in wide figure is 990 pixels wide.
PLOT_DPI = 110


#: zlib level of the PNGs: level 1 compresses the run's PNGs in a third to a half of the
#: time of level 6 (zlib's default), for files 7 to 22 % larger.
PNG_COMPRESSION = 1


#: Each PNG's figure: height [in], rows of axes, and the minor ticks of its x axis that a
#: blank figure made in advance gets (the spectrum's log axis draws about 40).
FIGURE_LAYOUT = {"acceleration.png": (4, 1, 0), "forces.png": (6, 2, 0),
                 "spectrum.png": (4, 1, 40), "profile.png": (4, 1, 0),
                 "psd.png": (4, 1, 0), "srs.png": (4, 1, 0)}
#: The environment's PNGs of a run with mount points, each drawn with a PNG of PLOTS (in
#: its group of the plots' processes): {that PNG: environment PNG}.
ENVIRONMENT_PLOTS = {"acceleration.png": "psd.png", "spectrum.png": "srs.png"}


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
        for i in run.wheels:
            x, height = run.traces[f"height[{i}]"]
            ax.plot(x, height * 1e3, lw=0.8, label=f"ground under wheel {i}")
        ax.set(xlabel="x [m]", ylabel="height [mm]",
               title=f"road profile under the wheels, {title}")
        ax.legend(fontsize=8)
        return fig

    def forces():
        fig, axes = figure("forces.png")
        for i in run.wheels:
            axes[0].plot(*run.traces[f"force.z[{i}]"], lw=0.6, label=f"wheel {i}")
            axes[1].plot(*run.traces[f"force.x[{i}]"], lw=0.6, label=f"wheel {i}")
        axes[0].set(ylabel="Fz [N]", title=f"soil forces on the wheels, {title}")
        axes[1].set(xlabel="time [s]", ylabel="Fx [N]")
        axes[0].legend(fontsize=8)
        return fig

    def environment(kind):
        def draw():
            fig, ax = figure(f"{kind}.png")
            for label, f, values in run.environment[kind]:
                keep = f > 0
                ax.plot(f[keep], values[keep], lw=0.8, label=label,
                        ls="-" if label.endswith(".az") else "--")
            level = (figures.get("environment") or {}).get("test_level")
            if kind == "psd" and level is not None:
                ax.plot(level["frequencies_hz"], level["levels_g2_per_hz"], color="black",
                        lw=1.2, label="test level")
            unit = "PSD [g2/Hz]" if kind == "psd" else "SRS, Q = 10 [g]"
            what = ("acceleration PSD (Welch)" if kind == "psd" else
                    "shock response spectrum (maximax absolute acceleration)")
            ax.set(xlabel="frequency [Hz]" if kind == "psd" else "natural frequency [Hz]",
                   ylabel=unit, xscale="log", yscale="log", title=f"{what}, {title}")
            ax.legend(fontsize=7, ncol=2)
            return fig
        return draw

    drawers = {"acceleration.png": acceleration, "spectrum.png": spectrum,
               "profile.png": profile, "forces.png": forces,
               "psd.png": environment("psd"), "srs.png": environment("srs")}
    wanted = [name for name in PLOTS if name in names]
    if run.environment is not None:  # each group draws its companion
        wanted += [ENVIRONMENT_PLOTS[name] for name in wanted if name in ENVIRONMENT_PLOTS]
    return [_save(drawers[name](), folder / name) for name in wanted]


def _save(fig, path):
    """Draw ``fig`` on the Agg canvas and write its pixels to the PNG ``path`` (as savefig
    would draw them, with its resolution and "Software" text) by cosim.outputs.png_file, which
    writes the same pixels in a quarter of the time of the Pillow encoder that savefig
    uses."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"
    return write_png(path, np.asarray(canvas.buffer_rgba()), dpi=fig.dpi,
                     text={"Software": software}, level=PNG_COMPRESSION)


def _environment_curves(stats):
    """{"psd": [(label, f, psd)], "srs": [(label, f, srs)]} of the mount points (g^2/Hz;
    g), or None: no environment, or a window shorter than one PSD segment."""
    env = stats.environment
    if env is None or not env.ready:
        return None
    return {"psd": [(f"{name}.{axis}", *env.psd[(name, axis)].result()[:2])
                    for name, axis in env.keys],
            "srs": [(f"{name}.{axis}", env.srs_frequencies, env.srs[(name, axis)].peak)
                    for name, axis in env.keys]}


class PlotRecord:
    """What :func:`write_plots` draws of a run (a cosim.master.Result), from its RunStats
    (run_stats): the case's surface, speed and seed, the plotted traces ({name of
    cosim.outputs.stats.traces_of: (x, y)}, every row of a run of up to 2 PLOT_BINS rows,
    else min/max per bin), the analysis window's first and last time [s] and the
    centroid acceleration's amplitude spectrum. A class of this module, so that the
    processes of :class:`PlotProcess` unpickle a run without importing cosim.master
    (fmpy and the FMU layer, 0.3 s)."""

    def __init__(self, result):
        stats = analysis_window(run_stats(result))
        self.environment = _environment_curves(stats)
        if stats.traces is None:
            raise ValueError("the run gathered no plotted traces (its record was streamed "
                             "for a run without plots)")
        case = result.case
        self.case = SimpleNamespace(surface=case.surface, speed=case.speed, seed=case.seed)
        self.traces = {name: stats.traces.trace(name) for name in stats.traces.names}
        self.wheels = stats.wheels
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
