"""Sweep throughput in runs per minute with one and with two local workers, and the
speed-up, measured side by side in one run.

    python benchmarks/bench_experiment.py [--runs N] [--length M] [--surface S]
                                          [--speed V] [--repeat K] [--outputs O] [--dask]

Each measurement is a fresh sweep of N runs (seeds 1..N) into an empty folder, timed
from the call to the end of the last record: pool start-up, the runs (master.simulate
through the FMUs, and what --outputs asks of each run: timeseries.csv, summary.json and
the PNGs by default, summary.json alone with --outputs summary) and the index.
With --dask the same is measured on a Dask LocalCluster of one and of two workers.
Also printed: the mean wall time of one run inside its worker (if it grows with two
workers, the cores are shared with other work, which bounds the speed-up) and the share
of the sweep's wall time the workers spent running cases (the rest is start-up and
dispatch).

Target on a 2-core machine: speed-up of two local workers over one at least 1.8.
"""
import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cosim import cli  # noqa: E402

cli.single_threaded_blas()  # as python -m cosim.experiment does, before numpy's import

from cosim.experiment.execute import CaseRunner, ModelChanged  # noqa: E402
from cosim.experiment.index import Index  # noqa: E402
from cosim.experiment.spec import parse  # noqa: E402
from cosim.experiment.sweep import INDEX_FILE, run_sweep  # noqa: E402
from cosim.outputs.run_summary import OUTPUTS  # noqa: E402

TARGET_SPEEDUP = 1.8


def spec_text(args):
    return (f'[experiment]\nname = "bench"\noutputs = "{args.outputs}"\n'
            f'[fixed]\nlength = {args.length!r}\n'
            f'surface = "{args.surface}"\nspeed = {args.speed!r}\n'
            f"[factors]\nseed = {{ first = 1, last = {args.runs} }}\n")


def timed_sweep(spec, **where):
    """(wall time [s], outcome, [wall time of each run in its worker, s]) of one sweep
    into a fresh folder."""
    with tempfile.TemporaryDirectory(prefix="bench_experiment_") as out:
        start = time.perf_counter()
        outcome = run_sweep(spec, out, CaseRunner(spec.backend, spec.outputs),
                                       **where)
        elapsed = time.perf_counter() - start
        with Index(Path(out) / INDEX_FILE) as index:
            runs = [row["wall_time_s"] for row in index.rows()]
        return elapsed, outcome, runs


def measure(spec, label, settings, repeat):
    """Best wall time of each setting, interleaved so that all see the same load."""
    best = {name: (float("inf"), None) for name in settings}
    failed = 0
    for _ in range(repeat):
        for name, where in settings.items():
            elapsed, outcome, runs = timed_sweep(spec, **where())
            if elapsed < best[name][0]:
                best[name] = (elapsed, runs)
            failed = max(failed, outcome.failed)
    n = spec.n_runs
    print(f"{label}:")
    for (name, (elapsed, runs)), workers in zip(best.items(), (1, 2)):
        busy = sum(runs) / (workers * elapsed)
        print(f"  {name:>10}: {elapsed:7.2f} s for {n} runs = {60.0 * n / elapsed:6.1f} runs/min"
              f"; one run takes {statistics.mean(runs):.2f} s in its worker; workers busy "
              f"{100 * busy:.0f} % of the time")
    names = list(best)
    speedup = best[names[0]][0] / best[names[1]][0]
    verdict = "meets" if speedup >= TARGET_SPEEDUP else "MISSES"
    print(f"  speed-up {names[1]} / {names[0]}: {speedup:.2f} ({verdict} the target "
          f"{TARGET_SPEEDUP})")
    if failed:
        print(f"  note: {failed} of the {n} runs failed (their time is included)")
    return speedup


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=8, help="runs per sweep (default 8)")
    parser.add_argument("--length", type=float, default=5.0,
                        help="rough section per run in m (default 5)")
    parser.add_argument("--surface", default="rough_mare")
    parser.add_argument("--speed", type=float, default=200.0, help="m/h (default 200)")
    parser.add_argument("--repeat", type=int, default=1, help="best of K (default 1)")
    parser.add_argument("--outputs", default="all", choices=OUTPUTS,
                        help="what each run writes (default all)")
    parser.add_argument("--dask", action="store_true",
                        help="also measure on a Dask LocalCluster of one and two workers")
    args = parser.parse_args()
    spec = parse(spec_text(args))
    runner = CaseRunner(spec.backend)
    runner.prepare()  # the FMUs are built before any timing
    print(f"sweep of {spec.n_runs} runs: {args.surface}, {args.length:g} m at "
          f"{args.speed:g} m/h, seeds 1..{args.runs}, outputs {args.outputs}; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    measure(spec, "local processes",
            {"1 worker": lambda: {"workers": 1}, "2 workers": lambda: {"workers": 2}},
            args.repeat)
    if args.dask:
        from distributed import LocalCluster
        with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as one, \
                LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as two:
            measure(spec, "Dask LocalCluster",
                    {"1 worker": lambda: {"scheduler": one.scheduler_address},
                     "2 workers": lambda: {"scheduler": two.scheduler_address}},
                    args.repeat)


if __name__ == "__main__":
    try:
        main()
    except ModelChanged as exc:  # the sources were edited while measuring
        sys.exit(f"error: {exc}")
