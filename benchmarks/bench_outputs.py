"""Time of writing the default run's ``timeseries.csv``: the compiled writer
(``cosim.outputs.time_series.write_table``, cosim/csv_rows.c) and numpy.savetxt (its fallback,
``write_table_numpy``), side by side in one run, in interleaved rounds so that both see the
same machine load; the two files are compared byte for byte.

    python benchmarks/bench_outputs.py [--repeat N] [--surface S]

The record is that of ``master.simulate`` through the FMUs (about 3 s, once). Medians and
minima of N rounds (after one warm-up round) and the machine's load average are printed.
"""
import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cosim import master  # noqa: E402
from cosim.outputs import time_series  # noqa: E402
from cosim.build import ensure_all  # noqa: E402


def rounds(writers, header, data, folder, repeat):
    """({name: wall time of each round [s]}, load averages, {name: file}): every writer
    of ``writers`` writes ``header`` and ``data`` once a round, in turn; round 0 warms
    the caches and is not counted."""
    times = {name: [] for name in writers}
    loads = []
    paths = {name: Path(folder) / f"{i}.csv" for i, name in enumerate(writers)}
    for round_ in range(repeat + 1):
        for name, write in writers.items():
            start = time.perf_counter()
            write(paths[name], header, data)
            if round_:
                times[name].append(time.perf_counter() - start)
        loads.append(os.getloadavg()[0])
    return times, loads[1:], paths


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="rounds (default 5)")
    parser.add_argument("--surface", default="rough_mare", help="the run's surface")
    args = parser.parse_args()
    ensure_all()
    if time_series.csv_formatter() is None:
        sys.exit(f"error: {time_series.CSV_LIBRARY} cannot be loaded")
    result = master.simulate(master.Case(surface=args.surface))
    writers = {"compiled (write_table)": time_series.write_table,
               "numpy.savetxt": time_series.write_table_numpy}
    with tempfile.TemporaryDirectory() as folder:
        times, loads, paths = rounds(writers, time_series.csv_header(result.columns),
                                     result.data, folder, args.repeat)
        same = len({path.read_bytes() for path in paths.values()}) == 1
        size = paths["numpy.savetxt"].stat().st_size
    rows, cols = result.data.shape
    print(f"timeseries.csv of the run on {args.surface}: {rows} rows x {cols} "
          f"columns, {size / 1e6:.1f} MB, median of {args.repeat} rounds, load average "
          f"{min(loads):.1f} to {max(loads):.1f} on {os.cpu_count()} cores")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {name:<22}: {median:.3f} s ({median / (rows * cols) * 1e9:.0f} ns/value), "
              f"minimum {min(values):.3f} s")
    ratio = statistics.median(n / c for c, n in zip(*times.values()))
    print(f"  numpy / compiled      : {ratio:.1f} (median of the rounds' ratios)")
    print(f"  files identical       : {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
