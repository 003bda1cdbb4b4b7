"""Results of a run: the summary figures, the CSV time series and the plots.

The analysis window is the time the rover spends on the profile: from the front
wheel reaching the start of the rough section (x = run_in) to the end of the record
(the rear wheel passing the end of the profile, or the time limit).

Peak and RMS are those of ``rover.chassis.az``, the centroid vertical acceleration
averaged over each communication step (the reading of an accelerometer sampled at 1/h,
100 Hz by default). The within-step extreme ``rover.chassis.az_peak`` is recorded and
plotted, but it depends on the rover's internal step and does not converge with it.
"""
import json
from pathlib import Path

import numpy as np

from cosim import analysis

WHEELS = (1, 2, 3)
#: Lunar gravity [m/s^2], as in wheel_soil.soils (the mass share of a wheel is N / g).
LUNAR_GRAVITY = 1.62


def _setting(case, instances, variable, default):
    """The value of ``variable`` set on the first of ``instances`` that sets it."""
    for instance in instances:
        if variable in case.settings.get(instance, {}):
            return case.settings[instance][variable]
    return default


def spectrum_figures(result, mask, f, amp):
    """The spectrum's identified lines and the terrain band (cosim.analysis).

    Vane line: the vane passing frequency, the mean over the wheels of the fundamental
    of their contact radius (the ripple that excites the rover), or where that does not
    ripple (a chevron whose tips cover the pitch) the wheels' mean spin rate times the
    number of vane groups over 2 pi; bounce mode: sqrt(k / m) / (2 pi) with k the mean of the wheels' soil stiffness
    and m the mean wheel load over lunar gravity; terrain band: the temporal frequencies
    v / lambda of the profile's wavelengths, from the section length down to two sample
    spacings, at the mean speed v. Amplitudes in g.
    """
    from wheel_soil.WheelSoil import GEOMETRY
    from terrain_profile.profile import DEFAULT_RESOLUTION

    case = result.case
    wheels = ["wheels", "wheel1"]
    count = _setting(case, wheels, "vane.count",
                     next(start for field, start, *_ in GEOMETRY if field == "vane_count"))
    dt = float(case.step)
    ripples = [result[f"wheel{i}.contact_radius"][mask] for i in WHEELS]
    if all(np.ptp(r) > 0.0 for r in ripples):
        vane_hz = float(np.mean([analysis.dominant_frequency(*analysis.amplitude_spectrum(r, dt))
                                 for r in ripples]))
    else:
        omega = np.mean([np.mean(result[f"rover.wheel[{i}].omega"][mask]) for i in WHEELS])
        vane_hz = float(omega * count / (2.0 * np.pi))
    stiffness = np.mean([np.mean(result[f"wheel{i}.stiffness"][mask]) for i in WHEELS])
    load = np.mean([np.mean(result[f"wheel{i}.normal_force"][mask]) for i in WHEELS])
    bounce_hz = float(np.sqrt(stiffness * LUNAR_GRAVITY / load) / (2.0 * np.pi))
    speed = float(np.mean(result["rover.chassis.vx"][mask]))
    resolution = _setting(case, ["terrain"], "resolution", DEFAULT_RESOLUTION)
    band = [speed / case.length, speed / (2.0 * resolution)]
    lines = analysis.spectral_lines(f, amp, vane_hz, bounce_hz)
    for line in lines:
        line["amplitude_g"] = line.pop("amplitude") / analysis.G0
    az = result["rover.chassis.az"][mask]
    in_band = (f >= band[0]) & (f <= band[1])
    dominant = analysis.dominant_frequency(f, amp)
    return {
        "dominant_frequency_is": analysis.identify(dominant, lines, band),
        "vane_line_hz": vane_hz,
        "bounce_mode_hz": bounce_hz,
        "lines": lines,
        "terrain_band_hz": band,
        "terrain_band_rms_g": analysis.band_rms(az, dt, *band) / analysis.G0,
        "terrain_band_peak_hz": float(f[in_band][np.argmax(amp[in_band])]),
        "terrain_band_peak_g": float(np.max(amp[in_band])) / analysis.G0,
        "above_band_rms_g": analysis.band_rms(az, dt, band[1], np.inf) / analysis.G0,
    }


def analysis_window(result):
    """Boolean mask of the rows inside the analysis window."""
    mask = result["rover.query[1].x"] >= result.profile_start
    if mask.sum() < 8:
        raise ValueError("the rover did not reach the rough section: no analysis window "
                         f"(front wheel at most at x = {result['rover.query[1].x'].max():.3f} m, "
                         f"section starts at {result.profile_start:.3f} m)")
    return mask


def summary(result):
    """Dict of the run's figures (SI units, accelerations also in g)."""
    mask = analysis_window(result)
    t = result["time"][mask]
    az = result["rover.chassis.az"][mask]
    dt = float(result.case.step)
    f, amp = analysis.amplitude_spectrum(az, dt)
    # the peak of the step-mean acceleration: the within-step extreme (az_peak) depends
    # on the rover's internal step and is only plotted
    peak = analysis.peak(az)
    rms = analysis.rms(az)
    slip = np.concatenate([result[f"wheel{i}.slip"][mask] for i in WHEELS])
    return {
        "surface": result.case.surface,
        "speed_command_m_per_h": result.case.speed,
        "length_m": result.case.length,
        "seed": result.case.seed,
        "communication_step_s": dt,
        "complete": result.complete,
        "window_s": [float(t[0]), float(t[-1])],
        "peak_az_m_s2": peak,
        "peak_az_g": peak / analysis.G0,
        "rms_az_m_s2": rms,
        "rms_az_g": rms / analysis.G0,
        "dominant_frequency_hz": analysis.dominant_frequency(f, amp),
        "mean_speed_m_per_h": float(np.mean(result["rover.chassis.vx"][mask]) * 3600.0),
        "max_sinkage_m": float(max(np.max(result[f"wheel{i}.sinkage"][mask]) for i in WHEELS)),
        "mean_slip": float(np.mean(slip)),
        "mean_drawbar_pull_n": float(np.mean([np.mean(result[f"wheel{i}.drawbar_pull"][mask])
                                              for i in WHEELS])),
        "spectrum": spectrum_figures(result, mask, f, amp),
    }


def write_csv(result, path):
    """Time series in the FMI cross-check CSV style: time first, quoted names."""
    header = ",".join(f'"{c}"' for c in result.columns)
    np.savetxt(path, result.data, delimiter=",", header=header, comments="", fmt="%.10g")


def write_summary(figures, path):
    Path(path).write_text(json.dumps(figures, indent=2) + "\n")


def write_plots(result, figures, folder):
    """The four PNGs of a run; returns their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    mask = analysis_window(result)
    t = result["time"]
    title = f"{result.case.surface}, {result.case.speed:g} m/h, seed {result.case.seed}"
    paths = []

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, result["rover.chassis.az_peak"] / analysis.G0, lw=0.5, color="0.6",
            label="peak within each step")
    ax.plot(t, result["rover.chassis.az"] / analysis.G0, lw=0.8, label="mean over each step")
    ax.axvspan(t[mask][0], t[mask][-1], color="tab:green", alpha=0.07, label="analysis window")
    ax.set(xlabel="time [s]", ylabel="centroid vertical acceleration [g]", title=title)
    ax.legend(loc="upper right", fontsize=8)
    paths.append(_save(fig, folder / "acceleration.png"))

    f, amp = analysis.amplitude_spectrum(result["rover.chassis.az"][mask], result.case.step)
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(f, amp / analysis.G0, lw=0.8)
    ax.axvline(figures["dominant_frequency_hz"], color="tab:red", ls="--", lw=0.8,
               label=f"dominant {figures['dominant_frequency_hz']:.3g} Hz")
    ax.set(xlabel="frequency [Hz]", ylabel="amplitude [g]", xscale="log",
           title=f"amplitude spectrum of the centroid acceleration (Hann window), {title}")
    ax.set_xlim(f[1], f[-1])
    ax.legend(fontsize=8)
    paths.append(_save(fig, folder / "spectrum.png"))

    fig, ax = plt.subplots(figsize=(9, 4))
    for i in WHEELS:
        ax.plot(result[f"rover.query[{i}].x"], result[f"terrain.height[{i}]"] * 1e3, lw=0.8,
                label=f"ground under wheel {i}")
    ax.set(xlabel="x [m]", ylabel="height [mm]", title=f"road profile under the wheels, {title}")
    ax.legend(fontsize=8)
    paths.append(_save(fig, folder / "profile.png"))

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i in WHEELS:
        axes[0].plot(t, result[f"wheel{i}.force.z"], lw=0.6, label=f"wheel {i}")
        axes[1].plot(t, result[f"wheel{i}.force.x"], lw=0.6, label=f"wheel {i}")
    axes[0].set(ylabel="Fz [N]", title=f"soil forces on the wheels, {title}")
    axes[1].set(xlabel="time [s]", ylabel="Fx [N]")
    axes[0].legend(fontsize=8)
    paths.append(_save(fig, folder / "forces.png"))
    return paths


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path
