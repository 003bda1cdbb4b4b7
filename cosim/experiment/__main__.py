"""Sweeps and Monte Carlo studies over terrains, speeds, seeds, soils and any FMU
parameter: ``python -m cosim.experiment run experiments/paper_study.toml``.

Commands::

    run SPEC [--out DIR] [--workers N | --scheduler ADDRESS] [--max-runs N]
             [--retry-failed] [--no-report] [--quiet]
        run the full factorial of SPEC (see cosim.experiment.spec for the format) on
        local processes (default: one per CPU) or on a Dask distributed cluster, with a
        progress bar and an estimate of the time left; runs already recorded in DIR are
        not run again, so the same command resumes an interrupted sweep
    plan SPEC [--out DIR] [--max-runs N]
        check SPEC against the model and list its runs, and how many DIR already holds
    report DIR
        write DIR/report/ (summary.csv, summary.md, runs.csv, PNGs) from the index

The output folder is described in cosim.experiment.sweep.

Exit codes: 0 every run of the spec done; 1 some runs failed (recorded, with their
error); 2 bad spec, command line, output folder or cluster; 130 interrupted (the runs
recorded so far are kept; run the same command again to resume).
"""
import signal
import sys
import time
from pathlib import Path

from cosim import cli

cli.single_threaded_blas()  # before numpy's import here and in the workers
if __name__ == "__main__":  # Ctrl-C and SIGTERM while the modules import: one line, 130
    cli.quiet_interrupts()

from cosim.experiment.execute import CaseRunner, ModelChanged, PoolError  # noqa: E402
from cosim.experiment.index import Index, RunIndexError  # noqa: E402
from cosim.experiment.spec import SpecError, load  # noqa: E402
from cosim.experiment.sweep import (  # noqa: E402
    DEFAULT_OUT, INDEX_FILE, RUNS_DIR, SweepBusy, count_pending, run_sweep, write_report)


class ProgressBar:
    """tqdm bar over the runs of a sweep: count, rate, elapsed time and time left."""

    def __init__(self, quiet=False):
        self.quiet = quiet
        self.bar = None

    def start(self, n, outcome):
        if self.quiet:
            return
        where = f" on {outcome.pool}" if n else ""
        print(f"{outcome.total} runs in the spec, {outcome.recorded_before} already "
              f"recorded, {n} to run{where}", file=sys.stderr)
        if n:
            from tqdm import tqdm
            self.bar = tqdm(total=n, unit="run", desc="sweep", file=sys.stderr,
                            bar_format="{desc}: {percentage:3.0f}%|{bar:24}| {n_fmt}/"
                                       "{total_fmt} runs [{elapsed} elapsed, {remaining} "
                                       "left, {rate_fmt}]")

    def advance(self, run, result):
        if self.bar is None:
            return
        if result["status"] == "failed":
            self.bar.write(f"failed: {run.folder_name}: {result['error']}", file=sys.stderr)
        self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def build_parser():
    parser = cli.ArgumentParser(
        prog="python -m cosim.experiment",
        description="Sweeps and Monte Carlo studies of the lunar rover co-simulation.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or resume) the full factorial of a spec")
    run.add_argument("spec", help="experiment spec (TOML), e.g. experiments/paper_study.toml")
    run.add_argument("--out", type=cli.folder,
                     help="output folder (default results/experiments/<name>)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: CPUs)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the Dask cluster of this scheduler, e.g. tcp://host:8786")
    run.add_argument("--max-runs", type=int, help="refuse a spec with more runs than this "
                                                 "(default: the spec's max_runs, else 10000)")
    run.add_argument("--retry-failed", action="store_true",
                     help="run again the runs recorded as failed")
    run.add_argument("--no-report", action="store_true", help="do not write the report")
    run.add_argument("--quiet", action="store_true", help="no progress bar and no table")
    plan = sub.add_parser("plan", help="check a spec and list its runs")
    plan.add_argument("spec")
    plan.add_argument("--out", type=cli.folder,
                      help="output folder to compare with (default as for run)")
    plan.add_argument("--max-runs", type=int)
    report = sub.add_parser("report", help="write the report of an output folder")
    report.add_argument("out", type=cli.folder, help="output folder of a sweep")
    return parser


def _out(args, spec):
    return Path(args.out) if args.out else DEFAULT_OUT / spec.name


def _command_run(args):
    spec = load(args.spec, max_runs=args.max_runs)
    out = _out(args, spec)
    progress = ProgressBar(args.quiet)
    start = time.perf_counter()
    try:
        outcome = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                            retry_failed=args.retry_failed, progress=progress)
    finally:
        progress.close()
    if not args.quiet:
        print(f"{outcome.ran} runs in {time.perf_counter() - start:.1f} s; of the "
              f"{outcome.total} runs of the spec {outcome.done} are done and "
              f"{outcome.failed} failed; results in {out}", file=sys.stderr)
    if args.quiet:  # else the progress bar showed each failure as it came
        for run, error in outcome.failures:
            print(f"failed: {out / RUNS_DIR / run.folder_name}: {error}", file=sys.stderr)
    if not args.no_report and outcome.done + outcome.failed:
        paths, text = write_report(out)
        if not args.quiet:
            print(text)
            print(f"report in {paths[0].parent}", file=sys.stderr)
    return 1 if outcome.failed else 0


def _command_plan(args):
    spec = load(args.spec, max_runs=args.max_runs)
    runner = CaseRunner(spec.backend)
    runner.prepare()
    runner.check(spec)
    out = _out(args, spec)
    recorded = {}
    if (out / INDEX_FILE).is_file():
        with Index(out / INDEX_FILE) as index:
            recorded = index.statuses()
    print(f"{spec.name}: {spec.n_runs} runs, backend {spec.backend}")
    for name, value in spec.fixed.items():
        print(f"  fixed  {name} = {value!r}")
    for factor in spec.factors:
        levels = factor.levels
        shown = (f"{levels[0]}..{levels[-1]}" if isinstance(levels, range)
                 else ", ".join(map(repr, levels)))
        print(f"  factor {factor.name}: {len(levels)} levels: {shown}")
    todo = count_pending(spec, recorded)
    print(f"{spec.n_runs - todo} recorded in {out}, {todo} to run")
    return 0


def _command_report(args):
    paths, text = write_report(args.out)
    print(text)
    print(f"report in {paths[0].parent}", file=sys.stderr)
    return 0


def main(argv=None):
    args = build_parser().parse_args(argv)
    cli.interrupts_raise()
    signal.signal(signal.SIGINT, cli.raise_interrupt)
    signal.signal(signal.SIGTERM, cli.raise_interrupt)  # a batch system's stop: as Ctrl-C
    commands = {"run": _command_run, "plan": _command_plan, "report": _command_report}
    try:
        return commands[args.command](args)
    except (SpecError, RunIndexError, PoolError, SweepBusy, ModelChanged, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: the runs recorded so far are kept; run the same command again "
              "to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
