"""The figures of a run: summary.json (:func:`summary`), from the run's RunStats
(cosim.outputs.stats), and what a run folder holds.

The analysis window is the time the rover spends on the profile: from the front
wheel reaching the start of the rough section (x = run_in) to the end of the record
(the rear wheel passing the end of the profile, or the time limit).

Peak and RMS are those of ``rover.chassis.az``, the centroid vertical acceleration
averaged over each communication step (the reading of an accelerometer sampled at 1/h,
100 Hz by default). The within-step extreme ``rover.chassis.az_peak`` is recorded and
plotted, but it depends on the rover's internal step and does not converge with it.

A run's folder is written whole or not at all (``cosim.outputs.staging.staged``): its files go into a
temporary folder beside it, which then replaces it, so a folder never mixes the files
of two runs and a run that could not be written leaves the previous one as it was.
"""
import json
import math
from pathlib import Path

import numpy as np

from cosim import analysis, vibration
from cosim.outputs import PLOTS
from cosim.outputs.staging import check_name, check_own_folder
from cosim.outputs.stats import RECORD_CHUNK, SRS_Q, RunStats, wheels_of


#: What a run writes into its folder, by name (run.py --outputs, experiment specs).
OUTPUTS = {"all": "timeseries.csv, summary.json and the four PNGs",
           "data": "timeseries.csv and summary.json (no plots)",
           "summary": "summary.json only (for sweeps)"}


#: The files each OUTPUTS setting writes into a run folder, with the default time series
#: file (output_files: another time series format).
OUTPUT_FILES = {"all": ("summary.json", "timeseries.csv") + PLOTS,
                "data": ("summary.json", "timeseries.csv"),
                "summary": ("summary.json",)}


def output_files(outputs, timeseries_files=("timeseries.csv",)):
    """The files a run with ``outputs`` (a key of OUTPUTS) writes into its folder, its
    time series being ``timeseries_files`` (cosim.outputs.time_series.TIMESERIES)."""
    return tuple(f for f in OUTPUT_FILES[outputs] if f != "timeseries.csv") + (
        tuple(timeseries_files) if outputs != "summary" else ())


#: The files a run folder holds (cosim/run.py, the runs of a sweep). A folder holding
#: nothing else is a run's: a new run may replace it whole.
RUN_FILES = ("timeseries.csv", "timeseries.parquet", "mounts.csv", "psd.csv", "srs.csv",
             "psd.png", "srs.png", "summary.json", "acceleration.png", "spectrum.png",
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


def vane_heights(case, wheels):
    """Each of ``wheels``' vane height [m], None for a smooth rim: the ``vane.height`` setting
    (wheel<i>, then wheels) or the FMU's default; a rim with ``vane.count`` 0 has none.
    Sinking deeper than it, the collar rim would bear on the soil, which the wheel-soil
    model leaves out (fmus/wheel_soil/readme.md, "Errors and limits")."""
    from cosim.build import source_attribute

    geometry = {field: start for field, start, *_ in
                source_attribute("wheel_soil.geometry", "GEOMETRY")}
    heights = []
    for i in wheels:
        instances = [f"wheel{i}", "wheels"]
        smooth = _setting(case, instances, "vane.count", geometry["vane_count"]) == 0
        heights.append(None if smooth else
                       _setting(case, instances, "vane.height", geometry["vane_height"]))
    return heights


def new_stats(case, columns, n_max, profile_start, traces=True):
    """The empty RunStats of a run of ``case`` (cosim.outputs.stats); ``traces``: gather
    the plotted traces (False for a run without plots); the environment of the case's
    mount points (cosim.master.mount_points), where it names any."""
    from cosim.master import mount_points

    return RunStats(columns, case.step, profile_start, vane_heights(case, wheels_of(columns)),
                    n_max, PEAK_WINDOW, traces, mount_points(case))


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
    omega = np.mean([stats.mean(f"rover.wheel[{i}].omega") for i in stats.wheels])
    passing_hz = float(omega * count / (2.0 * np.pi))
    order = 1
    if passing_hz > 0.0 and all(high > low for low, high in stats.radius_range.values()):
        tallest = np.mean([analysis.dominant_frequency(
            *stats.spectra[f"wheel{i}.contact_radius"].amplitude()) for i in stats.wheels])
        order = max(1, round(tallest / passing_hz))
    vane_hz = order * passing_hz
    # the soil's spring: where it remembers, the elastic slope the wheel bounces on
    # (unload.stiffness, issue 24), else the Bekker slope
    unload = np.mean([stats.mean(f"wheel{i}.unload.stiffness") for i in stats.wheels])
    stiffness = unload if unload > 0.0 else np.mean(
        [stats.mean(f"wheel{i}.stiffness") for i in stats.wheels])
    load = np.mean([stats.mean(f"wheel{i}.normal_force") for i in stats.wheels])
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


def summary(result, record=None, test_level=None):
    """Dict of the run's figures (SI units, accelerations also in g), after ``record``
    (what ran: cosim.runs.run_record) when given. From the RunStats of the run
    (run_stats): the same figures whether the record was kept or streamed. With mount
    points, "environment" (environment_figures; ``test_level``: its margins)."""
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
        "mean_slip": float(np.mean([stats.mean(f"wheel{i}.slip") for i in stats.wheels])),
        "mean_drawbar_pull_n": float(np.mean([stats.mean(f"wheel{i}.drawbar_pull")
                                              for i in stats.wheels])),
        "spectrum": {**spectrum_figures(result.case, stats, f, amp),
                     "method": ("whole window" if az.whole else
                                f"Welch, {az.segments} Hann segments of {az.segment} "
                                "samples overlapping by half")},
        **({} if stats.environment is None else
           {"environment": environment_figures(stats, test_level)}),
        **({} if stats.attitude is None else attitude_figures(stats.attitude)),
    }


def attitude_figures(attitude):
    """The spatial rover's attitude over the window (RunStats.attitude) in degrees: the
    largest |roll| and |pitch| of the chassis and the smallest static tip-over margin
    (RoverSpatial's tipover.margin: Papadopoulos and Rey's force-angle measure with
    gravity alone)."""
    return {"peak_roll_deg": math.degrees(attitude["roll"]),
            "peak_pitch_deg": math.degrees(attitude["pitch"]),
            "min_tipover_margin_deg": math.degrees(attitude["tipover"])}


def environment_figures(stats, test_level=None):
    """summary.json's "environment" of a run with mount points (cosim.outputs.stats.
    Environment), None without: per point its position and, per axis, GRMS and the PSD's
    and SRS's peaks; how the PSD and SRS were taken; with ``test_level`` ((frequencies
    [Hz], levels [g^2/Hz]), a test's breakpoints) each PSD's margin below it per octave
    band and the worst of them (cosim.vibration.octave_margins)."""
    env = stats.environment
    if env is None:
        return None
    if not env.ready:
        segment = next(iter(env.psd.values())).segment
        return {"note": f"the analysis window holds fewer samples than one PSD segment "
                        f"({segment * env.step:g} s): no environment"}
    out = {"points": {}}
    worst = None
    for name, _, x, z, *y in env.points:
        point = {"x_m": x, **({"y_m": y[0]} if y else {}), "z_m": z}
        for axis in env.axes:
            f, psd, info = env.psd[(name, axis)].result()
            k = 1 + int(np.argmax(psd[1:]))
            srs = env.srs[(name, axis)].peak
            i = int(np.argmax(srs))
            figures = {"grms_g": vibration.grms(f, psd), "psd_peak_g2_per_hz": float(psd[k]),
                       "psd_peak_hz": float(f[k]), "srs_peak_g": float(srs[i]),
                       "srs_peak_hz": float(env.srs_frequencies[i])}
            if test_level is not None:
                bands = vibration.octave_margins(f, psd, *test_level)
                figures["test_level_margins_db"] = bands
                for band in bands:
                    if worst is None or band["margin_db"] < worst["margin_db"]:
                        worst = {"margin_db": band["margin_db"], "band_hz": band["centre_hz"],
                                 "at": f"{name}.{axis}"}
            point[axis] = figures
        out["points"][name] = point
    out["psd"] = {"method": "Welch: Hann segments overlapping by half, each less its mean, "
                            "density scaling, of the step means",
                  "resolution_hz": info["resolution_hz"], "segments": info["segments"],
                  "dof": info["dof"], "band_hz": [0.0, 0.5 / env.step]}
    out["srs"] = {"method": "maximax absolute acceleration, Smallwood's ramp-invariant filter",
                  "q": SRS_Q, "per_octave": 12,
                  "band_hz": [float(env.srs_frequencies[0]), float(env.srs_frequencies[-1])]}
    if test_level is not None:
        out["test_level"] = {"frequencies_hz": [float(v) for v in test_level[0]],
                             "levels_g2_per_hz": [float(v) for v in test_level[1]],
                             "worst": worst}
    return out


def environment_tables(env):
    """(psd rows, psd header, srs rows, srs header) of psd.csv and srs.csv of a run's
    environment ``env`` (cosim.outputs.stats.Environment, ready): frequency first, then
    NAME.az and NAME.ax of each point (g^2/Hz; g)."""
    keys = env.keys
    f = env.psd[keys[0]].result()[0]
    psd = np.column_stack([f] + [env.psd[k].result()[1] for k in keys])
    srs = np.column_stack([env.srs_frequencies] + [env.srs[k].peak for k in keys])
    names = [f"{name}.{axis}" for name, axis in keys]
    return (psd, ",".join(['"frequency [Hz]"'] + [f'"{n} [g2/Hz]"' for n in names]),
            srs, ",".join(['"natural frequency [Hz]"'] + [f'"{n} [g]"' for n in names]))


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
