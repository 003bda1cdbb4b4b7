"""The paper's experiments in one command: ``python -m cosim.paper_cases --out DIR``.

Runs straight driving on flat ground, the two obstacle crossings (section 3) and the
three PSD surfaces at 100 and 200 m/h (section 5.3) with the default models, saves each
run's folder as ``python cosim/run.py`` does, and writes ``DIR/table.md``: peak and RMS
centroid vertical acceleration and dominant frequency beside the paper's reported values
(about 0.5 g, 1.5 g and 1.8 g peak at 200 m/h on smooth mare, rough mare and rough
upland; a dominant frequency of about 0.5 Hz), then the spectrum's identified lines and
the terrain band of each run. Nothing is tuned to those values.
"""
import argparse
import json
import sys
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cosim import master  # noqa: E402
from cosim.experiment_report import paper_value  # noqa: E402
from cosim.fmi_host import exit_without_teardown  # noqa: E402
from cosim.run import save  # noqa: E402

#: (surface, speed [m/h]) of the paper's cases, in its order.
CASES = (("flat", 200.0), ("obstacle_two_side", 200.0), ("obstacle_one_side", 200.0),
         ("smooth_mare", 100.0), ("smooth_mare", 200.0), ("rough_mare", 100.0),
         ("rough_mare", 200.0), ("rough_upland", 100.0), ("rough_upland", 200.0))



def run_cases(out, length=None, seed=1, step=None, cases=CASES, echo=print):
    """Run ``cases``; returns a list of (surface, speed, summary or error text)."""
    rows = []
    for surface, speed in cases:
        case = master.Case(surface=surface, speed=speed, seed=seed)
        if length is not None:
            case.length = length
        if step is not None:
            case.step = step
        folder = Path(out) / f"{surface}_{speed:g}"
        folder.mkdir(parents=True, exist_ok=True)
        start = time.perf_counter()
        try:
            figures = save(master.simulate(case), folder)
        except master.SimulationFailed as exc:
            rows.append((surface, speed, str(exc)))
            echo(f"{surface} at {speed:g} m/h: FAILED: {exc}")
            continue
        figures["wall_time_s"] = time.perf_counter() - start
        (folder / "summary.json").write_text(json.dumps(figures, indent=2) + "\n")
        rows.append((surface, speed, figures))
        echo(f"{surface} at {speed:g} m/h: peak {figures['peak_az_g']:.3g} g, "
             f"RMS {figures['rms_az_g']:.3g} g, {figures['dominant_frequency_hz']:.3g} Hz "
             f"({figures['wall_time_s']:.1f} s)")
    return rows


def table(rows):
    """Markdown table of the rows, with the paper's values beside."""
    lines = ["| surface | speed [m/h] | peak az [g] | paper peak [g] | RMS az [g] | "
             "dominant f [Hz] | paper f [Hz] | mean speed [m/h] | max sinkage [mm] | "
             "mean slip | crossed |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for surface, speed, figures in rows:
        paper = paper_value("peak_az_g", surface, speed)
        paper_s = f"{paper:g}" if paper is not None else "–"
        frequency = paper_value("dominant_frequency_hz", surface, speed)
        paper_f = f"{frequency:g}" if frequency is not None else "–"
        if isinstance(figures, str):
            lines.append(f"| {surface} | {speed:g} | failed: {figures} | {paper_s} | | | "
                         f"{paper_f} | | | | no |")
            continue
        lines.append(
            f"| {surface} | {speed:g} | {figures['peak_az_g']:.3f} | {paper_s} | "
            f"{figures['rms_az_g']:.4f} | {figures['dominant_frequency_hz']:.3g} | {paper_f} | "
            f"{figures['mean_speed_m_per_h']:.1f} | {figures['max_sinkage_m'] * 1e3:.1f} | "
            f"{figures['mean_slip']:.3f} | {'yes' if figures['complete'] else 'no'} |")
    return "\n".join(lines) + "\n"


def lines_table(rows):
    """Markdown table of the spectrum of each run: what the dominant frequency is, the
    identified lines (vane line with its 2nd and 3rd harmonics, soil bounce mode) and
    the terrain band, apart (summary.json "spectrum", cosim.results.spectrum_figures)."""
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
            f"{s['terrain_band_hz'][1]:.3g} | {1e3 * s['terrain_band_rms_g']:.3f} | "
            f"{1e3 * s['above_band_rms_g']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m cosim.paper_cases",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/paper_cases", help="output folder")
    parser.add_argument("--length", type=float, default=None,
                        help="rough-section length in m (default: the FMU's, 10 m)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--step", type=float, default=None, help="communication step in s")
    args = parser.parse_args(argv)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: output folder {str(out)!r} is not writable: {exc.strerror}", file=sys.stderr)
        return 2
    rows = run_cases(out, args.length, args.seed, args.step)
    (out / "table.md").write_text(table(rows) + "\n" + lines_table(rows))
    print(f"table in {out / 'table.md'}")
    return 0 if all(not isinstance(f, str) for _, _, f in rows) else 1


if __name__ == "__main__":
    exit_without_teardown(main())  # (the FMUs' teardown, see cosim.fmi_host)
