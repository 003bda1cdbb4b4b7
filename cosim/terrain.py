"""Export a terrain profile for people: ``python -m cosim.terrain --surface rough_mare
--seed 1 --out DIR``.

Writes, into DIR:

- ``terrain_<surface>_seed<seed>.csv``: the profile knots, columns x [m], height [m],
  slope [rad], from x = 0 to run_in + length;
- ``terrain_<surface>_seed<seed>_profile.png``: the roughness curve (height against x,
  as the paper's Figures 25 to 27);
- ``terrain_<surface>_seed<seed>_psd.png`` (PSD and landing-area surfaces): the
  periodogram of the synthesized section against the model G(n) with its valid band
  (as the paper's Figures 21 to 24); for the mare surfaces also the paper's printed,
  garbled fit, for the upland the SP-8023 "rough" curve.
"""
import argparse
import math
import sys
from pathlib import Path

from cosim import cli

if __name__ == "__main__":  # Ctrl-C and SIGTERM while the modules import: one line, 130
    cli.quiet_interrupts()

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "fmus") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmus"))

from cosim.outputs.staging import whole_file  # noqa: E402
from terrain_profile import psd, synthesis  # noqa: E402
from terrain_profile.profile import (DEFAULT_LENGTH, DEFAULT_RESOLUTION,  # noqa: E402
                                     DEFAULT_RUN_IN, SURFACES, build_profile)

CODES = {name: code for code, name in SURFACES.items()}


def _surface_code(text):
    """Surface given by name or code."""
    if text in CODES:
        return CODES[text]
    if text.lstrip("-").isdigit():
        return int(text)
    raise argparse.ArgumentTypeError(
        f"unknown surface {text!r}: valid are {', '.join(f'{c} {n}' for c, n in SURFACES.items())}")


def write_csv(path, profile):
    """Write the profile knots in [0, x_end] as CSV (x [m], height [m], slope [rad])."""
    x = profile.knots
    x = x[(x >= -1e-12) & (x <= profile.x_end + 1e-12)]
    height, slope = profile.evaluate(np.clip(x, 0.0, profile.x_end))
    np.savetxt(path, np.column_stack((x, height, slope)), delimiter=",", fmt="%.9g",
               header="x [m],height [m],slope [rad]", comments="")


def plot_profile(path, profile, title):
    """Roughness curve: height [mm] against x [m] (figure saved to ``path``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.linspace(0.0, profile.x_end, max(2000, 4 * profile.heights.size))
    height, _ = profile.evaluate(x)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(x, 1e3 * height, lw=0.8)
    ax.axvline(profile.section_start, color="0.6", ls=":", lw=0.8, label="end of run-in")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("height [mm]")
    ax.set_title(f"{title}, RMS of section {1e3 * profile.rms:.1f} mm")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def band_variance(model, n_from, n_to):
    """Integral of a band-extended PSD model over [n_from, n_to] [m^2].

    Parameters
    ----------
    model : terrain_profile.psd.PsdModel
        The PSD model G(n) [m^3].
    n_from, n_to : float
        Integration limits [cycles/m], 0 < n_from < n_to.

    Returns
    -------
    float
        Profile height variance carried by that band [m^2].

    References
    ----------
    Variance = integral of the one-sided PSD (Parseval; ISO 8608). Here, outside the
    FMU, so that the TerrainProfile FMU does not need scipy.
    """
    from scipy.integrate import quad

    if not (math.isfinite(n_from) and math.isfinite(n_to) and 0.0 < n_from < n_to):
        raise ValueError(f"frequency band [{n_from}, {n_to}] cycles/m is out of range: "
                         "must be finite with 0 < n_from < n_to")

    def integrand(u):  # in ln n, where every model is smooth and of moderate slope
        n = math.exp(u)
        return float(model(n)) * n

    edges = sorted({math.log(n_from), math.log(n_to),
                    *(math.log(e) for e in (model.n_low, model.n_high) if n_from < e < n_to)})
    return sum(quad(integrand, a, b, limit=200, epsabs=0.0, epsrel=1e-10)[0]
               for a, b in zip(edges[:-1], edges[1:]))


def section_periodogram(profile):
    """Periodogram (scipy.signal, boxcar, one-sided density) of the delivered section.

    Returns
    -------
    tuple of numpy.ndarray
        Frequencies [cycles/m] (> 0) and PSD [m^3].
    """
    from scipy.signal import periodogram

    start = round((profile.section_start - profile.x0) / profile.dx)
    section = profile.heights[start:-1]
    n, g = periodogram(section, fs=1.0 / profile.dx)
    return n[1:], g[1:]


def plot_psd(path, profile, length, n_intervals, seed, title):
    """Periodogram of the section against the model (figure saved to ``path``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import periodogram

    fig, ax = plt.subplots(figsize=(7, 5))
    n_sec, g_sec = section_periodogram(profile)
    model = psd.MODELS.get(profile.surface)
    if model is not None:
        raw = synthesis.synthesize(model, length, n_intervals, seed)
        n_raw, g_raw = periodogram(raw, fs=n_intervals / length)
        ax.loglog(n_raw[1:], g_raw[1:], ".", ms=3, color="C0",
                  label="periodogram of the synthesis (before end blending)")
    ax.loglog(n_sec, np.where(g_sec > 0, g_sec, np.nan), "-", lw=0.6, color="C1",
              label="periodogram of the delivered section (blended)")
    if model is not None:
        n = np.logspace(-2, np.log10(max(10.0, n_sec[-1])), 400)
        ax.loglog(n, model(n), "k-", lw=1.5, label=f"model: {model.source}")
        ax.axvspan(model.n_low, model.n_high, color="0.9", zorder=0, label="valid band of the model")
        fits = psd.PAPER_MARE_RATIONAL.get(profile.surface)
        if fits is not None:
            poles = ", ".join(f"{p:.3g}" for p in psd.printed_fit_poles(fits["q"]) if p < n[-1])
            ax.loglog(n, psd.printed_fit_psd(n, fits["p"], fits["q"]), "r:", lw=1,
                      label=f"paper's printed fit (garbled, pole at n = {poles})")
        if profile.surface == "rough_upland":
            ax.loglog(n, psd.sp8023_rough_psd(n), "g--", lw=1, label="SP-8023 'rough' curve")
        ax.set_ylim(1e-12, 1e2)
    ax.set_xlabel("spatial frequency n [cycles/m]")
    ax.set_ylabel("displacement PSD G [m^3]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def export(out, surface, seed=1, length=DEFAULT_LENGTH, resolution=DEFAULT_RESOLUTION,
           run_in=DEFAULT_RUN_IN, obstacle_height=0.0, obstacle_length=0.0, obstacle_angle=0.0):
    """Build a profile and write its CSV and figures into ``out``; returns the paths."""
    profile = build_profile(surface, seed, length, resolution, run_in,
                            obstacle_height, obstacle_length, obstacle_angle)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"terrain_{profile.surface}_seed{seed}"
    title = (f"{profile.surface}, seed {seed}, length {length:g} m, "
             f"dx {1e3 * profile.dx:.4g} mm")
    paths = [out / f"{stem}.csv", out / f"{stem}_profile.png"]
    with whole_file(paths[0]) as path:
        write_csv(path, profile)
    with whole_file(paths[1]) as path:
        plot_profile(path, profile, title)
    if profile.surface in psd.MODELS or profile.surface == "landing_area":
        paths.append(out / f"{stem}_psd.png")
        with whole_file(paths[2]) as path:
            plot_psd(path, profile, float(length), round(length / profile.dx), seed, title)
    return profile, paths


def main(argv=None):
    parser = cli.ArgumentParser(prog="python -m cosim.terrain",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--surface", type=_surface_code, required=True,
                        help="surface name or code: " + ", ".join(
                            f"{c} {n}" for c, n in SURFACES.items()))
    parser.add_argument("--seed", type=cli.seed, default=1,
                        help=f"seed of the random phases, 0 to {cli.MAX_SEED} (default 1)")
    parser.add_argument("--length", type=float, default=DEFAULT_LENGTH, help="section length [m]")
    parser.add_argument("--resolution", type=float, default=DEFAULT_RESOLUTION,
                        help="sample spacing [m]")
    parser.add_argument("--run-in", type=float, default=DEFAULT_RUN_IN, help="flat run-in [m]")
    parser.add_argument("--obstacle-height", type=float, default=0.0, help="[m], 0 = default")
    parser.add_argument("--obstacle-length", type=float, default=0.0,
                        help="flat top length [m], 0 = default")
    parser.add_argument("--obstacle-angle", type=float, default=0.0,
                        help="ramp angle [rad], 0 = default")
    parser.add_argument("--out", type=cli.folder, required=True, help="output folder")
    args = parser.parse_args(argv)
    cli.interrupts_raise()
    try:
        cli.writable_folder(args.out)
        profile, paths = export(args.out, args.surface, args.seed, args.length, args.resolution,
                                args.run_in, args.obstacle_height, args.obstacle_length,
                                args.obstacle_angle)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # writing (a full disk ...)
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM (cli.quiet_interrupts)
        return cli.files_interrupted()
    print(f"{profile.surface}: RMS of the section {profile.rms * 1e3:.2f} mm, "
          f"dx {profile.dx * 1e3:.4g} mm, x from 0 to {profile.x_end:g} m")
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
