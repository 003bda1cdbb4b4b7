"""Time and peak memory of long traverses (issue 25): the whole command
``python cosim/run.py --surface S --length L --quiet --outputs data`` (the time series
written as the run goes, no plots unless --plots) for each length, in a new process:

    python benchmarks/bench_long_run.py [--lengths 100 1000] [--surface S]
        [--timeseries csv|parquet|both] [--plots]

Prints per length the wall time, the time per km, the peak resident memory of the
largest process (the run's; its plot processes are counted apart, each a process of its
own) and the size of the files, then the peak memory of each length over the first's:
issue 25's target is at most 1.5 for 1 km over 100 m with the CSV written.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET_RATIO = 1.5

#: Runs the command given as its arguments and prints its peak RSS [kB] (the largest of
#: its process and the processes it waited for: RUSAGE_CHILDREN's ru_maxrss) and exit code.
MEASURE = ("import resource, subprocess, sys\n"
           "code = subprocess.call(sys.argv[1:])\n"
           "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, code)\n")


def measure(args, surface, length, folder):
    command = [sys.executable, str(ROOT / "cosim" / "run.py"), "--surface", surface,
               "--length", str(length), "--quiet", "--out", str(folder)]
    command += ["--outputs", "all" if args.plots else "data", "--timeseries", args.timeseries]
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", MEASURE, *command], capture_output=True,
                         text=True, cwd=ROOT)
    wall = time.perf_counter() - start
    rss_kb, code = (int(v) for v in out.stdout.split())
    if code != 0:
        sys.exit(f"error: the run of {length} m exited with {code}: {out.stderr.strip()}")
    sizes = {p.name: p.stat().st_size for p in folder.iterdir()
             if p.name.startswith("timeseries")}
    summary = json.loads((folder / "summary.json").read_text())
    return wall, rss_kb * 1024, sizes, summary


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lengths", type=float, nargs="+", default=[100.0, 1000.0],
                        help="section lengths [m] (default 100 1000)")
    parser.add_argument("--surface", default="rough_mare")
    parser.add_argument("--timeseries", default="csv", choices=("csv", "parquet", "both"))
    parser.add_argument("--plots", action="store_true", help="also draw the PNGs")
    args = parser.parse_args()
    subprocess.run([sys.executable, "-m", "cosim.build"], check=True, cwd=ROOT,
                   stdout=subprocess.DEVNULL)
    print(f"{args.surface} at 200 m/h, --timeseries {args.timeseries}"
          f"{', with plots' if args.plots else ''}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f}")
    peaks = []
    for length in args.lengths:
        with tempfile.TemporaryDirectory() as tmp:
            wall, rss, sizes, summary = measure(args, args.surface, length, Path(tmp) / "run")
        peaks.append(rss)
        files = ", ".join(f"{name} {size / 1e9:.3g} GB" for name, size in sorted(sizes.items()))
        print(f"  {length:>8g} m: {wall:8.1f} s ({wall / length * 1000:.0f} s/km), peak RSS "
              f"{rss / 2**20:.0f} MiB, {files}; peak {summary['peak_az_g']:.4g} g, RMS "
              f"{summary['rms_az_g']:.4g} g, spectrum: {summary['spectrum']['method']}")
    for length, rss in zip(args.lengths[1:], peaks[1:]):
        ratio = rss / peaks[0]
        print(f"  peak RSS {length:g} m / {args.lengths[0]:g} m: {ratio:.2f} (target at most "
              f"{TARGET_RATIO}: {'met' if ratio <= TARGET_RATIO else 'NOT met'})")


if __name__ == "__main__":
    main()
