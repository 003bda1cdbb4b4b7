"""The paper's experiments in one command: ``python -m cosim.paper_cases --out DIR``.

Runs straight driving on flat ground, the two obstacle crossings (section 3) and the
three PSD surfaces at 100 and 200 m/h (section 5.3) with the default models, saves each
run's folder as ``python cosim/run.py`` does, and writes ``DIR/table.md``: peak and RMS
centroid vertical acceleration (the peak of the step means, and of means over fixed
20 ms windows, comparable between steps) and dominant frequency beside the paper's reported values
(about 0.5 g, 1.5 g and 1.8 g peak at 200 m/h on smooth mare, rough mare and rough
upland; a dominant frequency of about 0.5 Hz), then the spectrum's identified lines and
the terrain band of each run. Nothing is tuned to those values.

The cases are checked before the first one runs. Each case's folder
``DIR/<surface>_<speed>`` is written whole (cosim.outputs.staging.staged), a failed case's with
its time series up to the failure and a summary saying so.

Exit codes: 0 every case done; 1 a case failed, or the environment did (no C compiler,
a full disk); 2 bad command line or output folder; 130 interrupted (the cases run so far
are kept and listed in the table).
"""
import sys
import time
from contextlib import nullcontext
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from cosim import cli, master, systems  # noqa: E402
from cosim.outputs import run_summary  # noqa: E402
from cosim.experiment.report import paper_value  # noqa: E402
from cosim.runs import (parse_mount, prepare, run_record, save, save_failure,  # noqa: E402
                        streamed_record)
from cosim.outputs.staging import staged  # noqa: E402

#: (surface, speed [m/h]) of the paper's cases, in its order.
CASES = (("flat", 200.0), ("obstacle_two_side", 200.0), ("obstacle_one_side", 200.0),
         ("smooth_mare", 100.0), ("smooth_mare", 200.0), ("rough_mare", 100.0),
         ("rough_mare", 200.0), ("rough_upland", 100.0), ("rough_upland", 200.0))


def paper_cases(length=None, seed=1, step=None, cases=CASES, mounts=(), rover="planar"):
    """The master.Case of each (surface, speed) of ``cases`` (with the mount points
    ``mounts``, (name, x, z), on ``rover``), checked (ValueError naming the bad value)
    before any is run."""
    out = []
    for surface, speed in cases:
        case = master.Case(surface=surface, speed=speed, seed=seed, mounts=tuple(mounts),
                           rover=rover)
        if length is not None:
            case.length = length
        if step is not None:
            case.step = step
        systems.parameters(case, master.soil_codes())
        out.append(case)
    return out


def run_cases(out, cases, echo=print, flag=None):
    """Run ``cases`` (master.Case), each into ``out/<surface>_<speed>`` (written whole,
    cosim.outputs.staging.staged); returns a list of (surface, speed, summary or error text).

    ``flag`` (cli.InterruptFlag): checked at every step; cli.Interrupted ends the loop
    and the rows of the cases run so far are returned with it (``exc.rows``).
    """
    rows = []
    for case in cases:
        folder = Path(out) / f"{case.surface}_{case.speed:g}"
        start = time.perf_counter()
        try:
            run_summary.check_run_folder(folder)
            with staged(folder) as staging:
                try:
                    with flag.deferred() if flag is not None else nullcontext():
                        result = systems.simulate(case, progress=flag and flag.check,
                                                  record=streamed_record(staging, case))
                except master.SimulationFailed as exc:
                    failure = exc
                    save_failure(exc.result, staging, run_record(case, "fmi"), exc)
                else:
                    failure = None
                    figures = save(result, staging, run_record(case, "fmi"))
                    figures["wall_time_s"] = time.perf_counter() - start
                    run_summary.write_summary(figures, staging / "summary.json")
        except cli.Interrupted as exc:
            exc.rows = rows
            raise
        if failure is not None:
            rows.append((case.surface, case.speed, str(failure)))
            echo(f"{case.surface} at {case.speed:g} m/h: FAILED: {failure}")
            continue
        rows.append((case.surface, case.speed, figures))
        echo(f"{case.surface} at {case.speed:g} m/h: peak {figures['peak_az_g']:.3g} g, "
             f"RMS {figures['rms_az_g']:.3g} g, {figures['dominant_frequency_hz']:.3g} Hz "
             f"({figures['wall_time_s']:.1f} s)")
    return rows


def table(rows):
    """Markdown table of the rows, with the paper's values beside."""
    lines = ["| surface | speed [m/h] | peak az [g] | peak az, 20 ms means [g] | "
             "paper peak [g] | RMS az [g] | dominant f [Hz] | paper f [Hz] | "
             "mean speed [m/h] | max sinkage [mm] | mean slip | crossed |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for surface, speed, figures in rows:
        paper = paper_value("peak_az_g", surface, speed)
        paper_s = f"{paper:g}" if paper is not None else "–"
        frequency = paper_value("dominant_frequency_hz", surface, speed)
        paper_f = f"{frequency:g}" if frequency is not None else "–"
        if isinstance(figures, str):
            lines.append(f"| {surface} | {speed:g} | failed: {figures} | | {paper_s} | | | "
                         f"{paper_f} | | | | no |")
            continue
        window = figures.get("peak_az_20ms_g")
        lines.append(
            f"| {surface} | {speed:g} | {figures['peak_az_g']:.3f} | "
            f"{'–' if window is None else format(window, '.3f')} | {paper_s} | "
            f"{figures['rms_az_g']:.4f} | {figures['dominant_frequency_hz']:.3g} | {paper_f} | "
            f"{figures['mean_speed_m_per_h']:.1f} | {figures['max_sinkage_m'] * 1e3:.1f} | "
            f"{figures['mean_slip']:.3f} | {'yes' if figures['complete'] else 'no'} |")
    return "\n".join(lines) + "\n"


def lines_table(rows):
    """Markdown table of the spectrum of each run: what the dominant frequency is, the
    identified lines (vane line with its 2nd and 3rd harmonics, soil bounce mode) and
    the terrain band, apart (summary.json "spectrum", cosim.outputs.run_summary.spectrum_figures)."""
    lines = ["| surface | speed [m/h] | dominant f [Hz]: what it is | vane line [Hz]: "
             "amplitude [mg] | 2nd / 3rd harmonic [mg] | bounce mode [Hz]: line [mg] | "
             "terrain band [Hz] | terrain band RMS [mg] | RMS above the band [mg] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for surface, speed, figures in rows:
        if isinstance(figures, str):
            lines.append(f"| {surface} | {speed:g} | failed | | | | | | |")
            continue
        s = figures["spectrum"]
        found = {line["name"]: line for line in s["lines"]}
        mg = {name: 1e3 * line["amplitude_g"] for name, line in found.items()}
        lines.append(
            f"| {surface} | {speed:g} | {figures['dominant_frequency_hz']:.3g}: "
            f"{s['dominant_frequency_is']} | {s['vane_line_hz']:.3g}: {mg['vane']:.2f} | "
            f"{mg['vane x2']:.2f} / {mg['vane x3']:.2f} | {s['bounce_mode_hz']:.3g}: "
            f"{mg['bounce']:.2f} | {s['terrain_band_hz'][0]:.3g} .. "
            f"{s['terrain_band_hz'][1]:.3g} | {_mg(s['terrain_band_rms_g'], '.3f')} | "
            f"{_mg(s['above_band_rms_g'], '.2f')} |")
    return "\n".join(lines) + "\n"


def environment_table(rows):
    """Markdown table of the vibration environment of each run's mount points (summary.json
    "environment"): per point and axis GRMS, the PSD's peak and the SRS's (Q = 10); empty
    where the runs have no mount points."""
    if not any(not isinstance(f, str) and f.get("environment") for _, _, f in rows):
        return ""
    lines = ["| surface | speed [m/h] | point | axis | GRMS [mg] | PSD peak [g2/Hz] at [Hz] | "
             "SRS peak [g] at [Hz] |", "|---|---|---|---|---|---|---|"]
    for surface, speed, figures in rows:
        if isinstance(figures, str) or "points" not in (figures.get("environment") or {}):
            continue
        for name, point in figures["environment"]["points"].items():
            for axis in [a for a in ("az", "ax", "ay") if a in point]:
                e = point[axis]
                lines.append(f"| {surface} | {speed:g} | {name} ({point['x_m']:g}, "
                             f"{point['z_m']:g} m) | {axis} | {1e3 * e['grms_g']:.2f} | "
                             f"{e['psd_peak_g2_per_hz']:.2g} at {e['psd_peak_hz']:.3g} | "
                             f"{e['srs_peak_g']:.3f} at {e['srs_peak_hz']:.3g} |")
    return "\n" + "\n".join(lines) + "\n"


def attitude_table(rows):
    """Markdown table of the spatial rover's attitude in each run (summary.json's
    peak_roll_deg, peak_pitch_deg, min_tipover_margin_deg); empty for the planar rover."""
    if not any(not isinstance(f, str) and "peak_roll_deg" in f for _, _, f in rows):
        return ""
    lines = ["| surface | speed [m/h] | peak roll [deg] | peak pitch [deg] | "
             "smallest tip-over margin [deg] |", "|---|---|---|---|---|"]
    for surface, speed, figures in rows:
        if isinstance(figures, str):
            continue
        lines.append(f"| {surface} | {speed:g} | {figures['peak_roll_deg']:.2f} | "
                     f"{figures['peak_pitch_deg']:.2f} | "
                     f"{figures['min_tipover_margin_deg']:.1f} |")
    return "\n" + "\n".join(lines) + "\n"


def _mg(value_g, spec):
    """A value in g as mg for the table; a dash where there is none (a rover that did
    not move has no terrain band)."""
    return "-" if value_g is None else format(1e3 * value_g, spec)


def main(argv=None):
    parser = cli.ArgumentParser(prog="python -m cosim.paper_cases",
                                description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=cli.folder, default=Path("results/paper_cases"),
                        help="output folder (default results/paper_cases)")
    parser.add_argument("--length", type=float, default=None,
                        help="rough-section length in m (default: the FMU's, 10 m)")
    parser.add_argument("--seed", type=cli.seed, default=1,
                        help=f"terrain seed, 0 to {cli.MAX_SEED} (default 1)")
    parser.add_argument("--step", type=float, default=None, help="communication step in s")
    parser.add_argument("--mount", dest="mounts", action="append", default=[],
                        metavar="NAME=X,Z",
                        help="a mount point on the chassis for every case (as cosim/run.py "
                             "--mount): the table then gives its and the centroid's "
                             "vibration environment")
    parser.add_argument("--rover", choices=master.ROVERS, default="planar",
                        help="the rover (as cosim/run.py --rover; default planar): spatial "
                             "adds its roll, pitch and tip-over margin to the table")
    args = parser.parse_args(argv)
    out = args.out
    try:
        cases = paper_cases(args.length, args.seed, args.step,
                            mounts=[parse_mount(text) for text in args.mounts],
                            rover=args.rover)
        cli.writable_folder(out)
        for case in cases:
            run_summary.check_run_folder(out / f"{case.surface}_{case.speed:g}")
        prepare("fmi")
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # building the FMUs (no C compiler ...)
        print(f"error: {exc}", file=sys.stderr)
        return 1
    flag = cli.InterruptFlag()
    code = 0
    try:
        with flag.installed():
            rows = run_cases(out, cases, flag=flag)
    except cli.Interrupted as exc:
        rows = exc.rows
        code = cli.EXIT_INTERRUPTED
        print(f"interrupted: the {len(rows)} cases run before are kept; the table lists them",
              file=sys.stderr)
    except OSError as exc:
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    (out / "table.md").write_text(table(rows) + "\n" + lines_table(rows)
                                  + environment_table(rows) + attitude_table(rows))
    print(f"table in {out / 'table.md'}")
    if code:
        return code
    return 0 if all(not isinstance(f, str) for _, _, f in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
