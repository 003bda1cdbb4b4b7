"""Reports of a sweep: the spread over seeds of the peak and RMS centroid acceleration
and of the dominant frequency, per surface and speed (and per level of any other factor
that varies), next to the paper's values.

For each group of runs that differ only in their seed: the mean, the sample standard
deviation (n - 1), the 95 % confidence interval of the mean from Student's t
(mean +- t(0.975, n - 1) s / sqrt(n)), and the smallest and largest value. The dominant
frequency jumps between spectral lines from seed to seed (a few widely spread values,
whose t interval can reach below zero), so its interval is the percentile bootstrap
interval of the mean instead (cosim.analysis.bootstrap_mean_interval; within the range
of the values, so positive). With one seed the standard deviation and interval are
undefined and left empty.

The paper's values are shown for comparison only; nothing is tuned to them.
"""
import csv
import math
from pathlib import Path

import numpy as np

from cosim import analysis, master

#: (column, label, unit) of the reported figures.
REPORT_METRICS = (("peak_az_g", "peak centroid vertical acceleration", "g"),
                  ("rms_az_g", "RMS centroid vertical acceleration", "g"),
                  ("dominant_frequency_hz", "dominant frequency of the centroid acceleration",
                   "Hz"))
PAPER_SURFACES = ("smooth_mare", "rough_mare", "rough_upland")
#: Gao et al. 2014, section 5.3: peak centroid vertical acceleration "approximately
#: 0.5 g, 1.5 g and 1.8 g" at 200 m/h on smooth mare, rough mare and rough upland; the
#: main frequency "maintains approximately 0.5 Hz" on the three surfaces at both speeds
#: (the paper's "200 km/h and 100 km/h" is read as m/h, its driving speed elsewhere).
#: The paper gives no RMS value.
PAPER = {
    "peak_az_g": {("smooth_mare", 200.0): 0.5, ("rough_mare", 200.0): 1.5,
                  ("rough_upland", 200.0): 1.8},
    "dominant_frequency_hz": {(s, v): 0.5 for s in PAPER_SURFACES for v in (100.0, 200.0)},
}
STATISTICS = ("mean", "std", "ci95_low", "ci95_high", "min", "max")
FIRST_GROUP = ("surface", "speed")


def paper_value(metric, surface, speed):
    """The paper's value of ``metric`` on ``surface`` at ``speed`` [m/h], or None."""
    return PAPER.get(metric, {}).get((surface, float(speed)))


def spread(values, bootstrap=False):
    """Mean, sample standard deviation, 95 % interval of the mean, min and max.

    Parameters
    ----------
    values : sequence of float
        One figure per seed [any unit]; at least one.
    bootstrap : bool
        The interval from the percentile bootstrap (cosim.analysis) instead of
        Student's t.

    Returns
    -------
    dict
        STATISTICS -> float [unit of values]; std and the interval are NaN for one value.

    References
    ----------
    Student's t confidence interval of a mean, e.g. NIST/SEMATECH e-Handbook of
    Statistical Methods, section 7.2.2.1.
    """
    from scipy import stats  # here: it takes a second to import, and workers never need it
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        raise ValueError("no values: the spread needs at least one")
    mean = float(x.mean())
    if x.size > 1:
        std = float(x.std(ddof=1))
        half = float(stats.t.ppf(0.975, x.size - 1)) * std / math.sqrt(x.size)
        low, high = (analysis.bootstrap_mean_interval(x) if bootstrap
                     else (mean - half, mean + half))
    else:
        std = low = high = math.nan
    return {"mean": mean, "std": std, "ci95_low": low, "ci95_high": high,
            "min": float(x.min()), "max": float(x.max())}


def levels_of(row):
    """{factor name: value} of a recorded run (settings as INSTANCE.VARIABLE)."""
    p = row["parameters"]
    levels = {name: p[name] for name in ("surface", "speed", "length", "step", "soil", "seed")}
    levels["rover"] = p.get("rover", "planar")
    levels["exchange"] = p.get("exchange", "gauss-seidel")
    levels["backend"] = row["backend"]
    for instance, values in sorted(p["settings"].items()):
        for variable, value in sorted(values.items()):
            levels[f"{instance}.{variable}"] = value
    return levels


def group_columns(rows):
    """Surface, speed, then every other name whose value varies among ``rows`` (not the
    seed): the runs of one group differ only in their seed."""
    names = []
    for row in rows:
        for name in levels_of(row):
            if name not in names:
                names.append(name)
    varying = [n for n in names if n not in FIRST_GROUP and n != "seed"
               and len({repr(levels_of(r).get(n)) for r in rows}) > 1]
    return list(FIRST_GROUP) + varying


def _sort_key(values):
    surface = values[0]
    order = list(master.SURFACES).index(surface) if surface in master.SURFACES else 99
    return (order,) + tuple((v is None, str(type(v)), v if v is not None else 0)
                            for v in values[1:])


def groups(rows):
    """(group columns, [group dict]) of the recorded runs: each group has its column
    values, "done" and "failed" rows."""
    columns = group_columns(rows)
    found = {}
    for row in rows:
        levels = levels_of(row)
        values = tuple(levels.get(c) for c in columns)
        group = found.setdefault(values, {"values": values, "done": [], "failed": []})
        group[row["status"]].append(row)
    return columns, [found[k] for k in sorted(found, key=_sort_key)]


def stalled(row):
    """True for a done run whose rover did not cross its section before the time limit
    (summary.json's ``complete`` false: the rear wheel never passed the section's end)."""
    return not (row.get("summary") or {}).get("complete", True)


def table(rows):
    """(header, records) of the report table: one record per group."""
    columns, found = groups(rows)
    header = columns + ["n_runs", "n_failed", "n_stalled", "seeds"]
    for metric, _, _ in REPORT_METRICS:
        header += [f"{metric}_{s}" for s in STATISTICS]
        if metric in PAPER:
            header.append(f"paper_{metric}")
    records = []
    for group in found:
        record = dict(zip(columns, group["values"]))
        surface, speed = group["values"][:2]
        record.update(n_runs=len(group["done"]), n_failed=len(group["failed"]),
                      n_stalled=sum(stalled(r) for r in group["done"]),
                      seeds=" ".join(str(r["seed"]) for r in sorted(group["done"],
                                                                    key=lambda r: r["seed"])))
        for metric, _, _ in REPORT_METRICS:
            values = [r[metric] for r in group["done"] if r[metric] is not None]
            figures = (spread(values, bootstrap=metric == "dominant_frequency_hz") if values
                       else dict.fromkeys(STATISTICS, math.nan))
            record.update({f"{metric}_{s}": v for s, v in figures.items()})
            if metric in PAPER:
                record[f"paper_{metric}"] = paper_value(metric, surface, speed)
        records.append(record)
    return header, records


def _cell(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return f"{value:.6g}" if isinstance(value, float) else value


def write_table_csv(header, records, path):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for record in records:
            writer.writerow([_cell(record[h]) for h in header])
    return path


RUN_COLUMNS = ("key", "status", "folder", "backend", "surface", "speed_m_per_h", "length_m",
               "seed", "step_s", "soil", "settings", "peak_az_g", "rms_az_g",
               "dominant_frequency_hz", "peak_az_m_s2", "rms_az_m_s2", "mean_speed_m_per_h",
               "max_sinkage_m", "mean_slip", "mean_drawbar_pull_n", "wall_time_s", "worker",
               "error")


def write_runs_csv(rows, path):
    """Every recorded run, one line each."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(RUN_COLUMNS)
        for row in rows:
            writer.writerow([_cell(row[c]) if c != "settings" else
                             " ".join(f"{i}.{v}={x}" for i, vs in sorted(row[c].items())
                                      for v, x in sorted(vs.items()))
                             for c in RUN_COLUMNS])
    return path


def _interval(record, metric):
    mean, std = record[f"{metric}_mean"], record[f"{metric}_std"]
    if math.isnan(mean):
        return "no run"
    if math.isnan(std):
        return f"{mean:.3g}"
    return (f"{mean:.3g} ± {std:.2g} [{record[f'{metric}_ci95_low']:.3g}, "
            f"{record[f'{metric}_ci95_high']:.3g}]")


def markdown(header, records):
    """The report table as Markdown: mean ± std [95 % interval] per figure."""
    columns = header[:header.index("n_runs")]
    head = columns + ["runs", "failed", "stalled"]
    for metric, label, unit in REPORT_METRICS:
        head.append(f"{metric} [{unit}]")
        if metric in PAPER:
            head.append(f"paper [{unit}]")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in records:
        cells = ([str(_cell(r[c])) for c in columns]
                 + [str(r["n_runs"]), str(r["n_failed"]), str(r["n_stalled"])])
        for metric, _, _ in REPORT_METRICS:
            cells.append(_interval(r, metric))
            if metric in PAPER:
                cells.append("" if r[f"paper_{metric}"] is None else f"{r[f'paper_{metric}']:g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_metric(columns, found, metric, label, unit, path):
    """One PNG: per surface, each series (speed and other factors) as its seeds (dots),
    mean with 95 % interval (error bar) and the paper's value (star)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    surfaces = list(dict.fromkeys(g["values"][0] for g in found))
    series = list(dict.fromkeys(g["values"][1:] for g in found))
    width = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(max(6.0, 2.2 * len(surfaces) + 2), 4.5))
    paper_shown = False
    for j, key in enumerate(series):
        name = ", ".join([f"{key[0]:g} m/h"] + [f"{c}={v}" for c, v in zip(columns[2:], key[1:])])
        color = f"C{j % 10}"
        for g in (g for g in found if g["values"][1:] == key):
            x = surfaces.index(g["values"][0]) - 0.4 + width * (j + 0.5)
            values = [r[metric] for r in g["done"] if r[metric] is not None]
            if values:
                figures = spread(values)
                jitter = np.linspace(-0.25, 0.25, len(values)) * width
                ax.plot(x + jitter, values, "o", ms=3, color=color, alpha=0.45)
                err = [[figures["mean"] - figures["ci95_low"]],
                       [figures["ci95_high"] - figures["mean"]]]
                if math.isnan(err[0][0]):
                    err = None
                ax.errorbar([x], [figures["mean"]], yerr=err, fmt="s", color=color, ms=6,
                            capsize=4, label=name)
                name = None  # one legend entry per series
            paper = paper_value(metric, g["values"][0], g["values"][1])
            if paper is not None:
                ax.plot([x], [paper], "*", ms=13, mfc="none", mec="k",
                        label=None if paper_shown else "paper (section 5.3)")
                paper_shown = True
    ax.set_xticks(range(len(surfaces)), [s.replace("_", " ") for s in surfaces])
    ax.set_xlim(-0.6, len(surfaces) - 0.4)
    ax.set(ylabel=f"{label} [{unit}]",
           title=f"{label}\nmean over seeds with 95 % interval of the mean; dots: seeds")
    ax.title.set_fontsize(10)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def environment_envelopes(columns, found, sweep, folder):
    """The maximum predicted environment of each group of runs (issue 27): per frequency
    the P95/50 envelope (cosim.vibration.p95_50: 95 % of the cases at 50 % confidence) of
    the PSDs and SRSs of its done runs (their psd.csv and srs.csv, folders relative to
    the sweep folder ``sweep``), for groups of at least 2 such runs.

    Writes ``<kind>_p95_50_<group>.csv`` (kind psd or srs; the runs' columns, the group's
    column values joined by "_") into ``folder``; returns (paths, markdown lines: per
    group and column the envelope's peak)."""
    from cosim import vibration
    from cosim.outputs.time_series import write_table

    paths, lines = [], []
    for group in found:
        runs = [Path(sweep) / row["folder"] for row in group["done"]]
        runs = [r for r in runs if (r / "psd.csv").is_file() and (r / "srs.csv").is_file()]
        if len(runs) < 2:
            continue
        label = "_".join(str(v) for v in group["values"])
        for kind, unit in (("psd", "g2/Hz"), ("srs", "g")):
            header = (runs[0] / f"{kind}.csv").read_text().splitlines()[0]
            tables = [np.loadtxt(r / f"{kind}.csv", delimiter=",", skiprows=1, ndmin=2)
                      for r in runs]
            if any(t.shape != tables[0].shape or not np.array_equal(t[:, 0], tables[0][:, 0])
                   for t in tables):
                raise ValueError(f"group {label}: the runs' {kind}.csv have other frequencies "
                                 "or points: no envelope")
            stack = np.stack(tables)
            envelope = np.column_stack([tables[0][:, 0]] + [
                vibration.p95_50(stack[:, :, j]) for j in range(1, stack.shape[2])])
            path = folder / f"{kind}_p95_50_{label}.csv"
            write_table(path, header, envelope)
            paths.append(path)
            names = [n.strip('"').rsplit(" [", 1)[0] for n in header.split(",")[1:]]
            for j, name in enumerate(names, start=1):
                k = int(np.nanargmax(envelope[:, j]))
                lines.append(f"| {label} | {len(runs)} | {kind} | {name} | "
                             f"{envelope[k, j]:.3g} {unit} at {envelope[k, 0]:.3g} Hz |")
    if lines:
        lines = ["", "Maximum predicted environment (P95/50 over the seeds of each group):", "",
                 "| group | runs | spectrum | point.axis | envelope's peak |",
                 "|---|---|---|---|---|"] + lines
    return paths, lines


def write_report(rows, folder, sweep=None):
    """Write the report of the recorded runs into ``folder``; returns the paths:
    summary.csv (one line per group), summary.md, runs.csv (one line per run) and one
    PNG per figure; with the sweep folder ``sweep`` the P95/50 envelopes of the runs'
    vibration environment where they have one (environment_envelopes)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if not rows:
        raise ValueError("the index has no recorded runs: nothing to report")
    header, records = table(rows)
    paths = [write_table_csv(header, records, folder / "summary.csv"),
             write_runs_csv(rows, folder / "runs.csv")]
    (folder / "summary.md").write_text(markdown(header, records))
    paths.append(folder / "summary.md")
    columns, found = groups(rows)
    if any(g["done"] for g in found):
        for metric, label, unit in REPORT_METRICS:
            paths.append(plot_metric(columns, found, metric, label, unit,
                                     folder / f"{metric}.png"))
    if sweep is not None:
        envelopes, lines = environment_envelopes(columns, found, sweep, folder)
        paths += envelopes
        if lines:
            with open(folder / "summary.md", "a") as md:
                md.write("\n".join(lines) + "\n")
    return paths
