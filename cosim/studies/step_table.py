"""The communication-step table of docs/results.md from a step study's runs:
``python -m cosim.step_table DIR`` (DIR: the output folder of
``python -m cosim.experiment run experiments/step_study.toml --out DIR``).

For every surface and speed of the study: the peak of the step means of the centroid
vertical acceleration and the peak of its means over fixed 20 ms windows
(``peak_az_20ms_g``, cosim.results: the same stretches of time at every step), the RMS,
at each step of the study, and the change on halving the master's default step
(cosim.master.default_step) of each. A step mean is a mean over a shorter stretch of time
the shorter the step, so its peak over an impulsive response grows as the step shrinks
even where the motion has converged; the 20 ms windows compare like with like. A run an
FMU stopped is "failed"; a run that reached its time limit before the rear wheel passed
the end of the section (``complete`` false) is marked "(stalled)".

Exit codes: 0 done; 2 no runs in DIR.
"""
import argparse
import json
import sys
from pathlib import Path

from cosim import master


def load_runs(folder):
    """{(surface, speed [m/h], step [s]): summary dict} of every run under ``folder``."""
    runs = {}
    for path in sorted(Path(folder).glob("runs/*/summary.json")):
        summary = json.loads(path.read_text())
        key = (summary["surface"], float(summary["speed_command_m_per_h"]),
               float(summary["communication_step_s"]))
        runs[key] = summary
    return runs


def _change(value, reference):
    """Relative change in percent, signed, or "–"."""
    if value is None or reference is None:
        return "–"
    return f"{100.0 * (value / reference - 1.0):+.1f} %"


def _value(summary, name):
    """A figure of a run, None where the run failed or has none."""
    if summary is None or summary.get("status") != "done":
        return None
    return summary.get(name)


def _cells(runs, surface, speed, steps, name, spec):
    cells = []
    for step in steps:
        summary = runs.get((surface, speed, step))
        value = _value(summary, name)
        if summary is None:
            cells.append("–")
        elif value is None:
            cells.append("failed" if summary.get("status") != "done" else "–")
        else:
            cells.append(format(value, spec))
    return " / ".join(cells)


def table(runs):
    """Markdown table of the study (rows in master.SURFACES order, then speed)."""
    steps = sorted({step for _, _, step in runs})
    labels = " / ".join(f"{1e3 * s:g}" for s in steps)
    lines = [f"| surface | speed [m/h] | default step [s] | peak az [g], step means, at "
             f"{labels} ms | peak az [g], 20 ms means, at {labels} ms | RMS az [g] at "
             f"{labels} ms | halving the default: peak, step means | peak, 20 ms means "
             "| RMS |",
             "|---|---|---|---|---|---|---|---|---|"]
    order = list(master.SURFACES)
    cases = sorted({(surface, speed) for surface, speed, _ in runs},
                   key=lambda c: (order.index(c[0]) if c[0] in order else len(order), c[1]))
    for surface, speed in cases:
        default = master.default_step(surface)
        full = runs.get((surface, speed, default))
        half = runs.get((surface, speed, 0.5 * default))
        stalled = any(s.get("status") == "done" and not s.get("complete")
                      for (a, b, _), s in runs.items() if (a, b) == (surface, speed))
        name = f"{surface} (stalled)" if stalled else surface
        lines.append(
            f"| {name} | {speed:g} | {default:g} | "
            f"{_cells(runs, surface, speed, steps, 'peak_az_g', '.4g')} | "
            f"{_cells(runs, surface, speed, steps, 'peak_az_20ms_g', '.4g')} | "
            f"{_cells(runs, surface, speed, steps, 'rms_az_g', '.4g')} | "
            + " | ".join(_change(_value(half, n), _value(full, n))
                         for n in ("peak_az_g", "peak_az_20ms_g", "rms_az_g")) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m cosim.step_table",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("folder", help="output folder of the step study")
    args = parser.parse_args(argv)
    runs = load_runs(args.folder)
    if not runs:
        print(f"error: no runs (runs/*/summary.json) in {args.folder}", file=sys.stderr)
        return 2
    print(table(runs), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
