"""Sweeps and Monte Carlo studies over terrains, speeds, seeds, soils and any FMU
parameter: ``python -m cosim.experiment run experiments/paper_study.toml``.

Commands::

    run SPEC [--out DIR] [--workers N | --scheduler ADDRESS] [--max-runs N]
             [--retry-failed] [--no-report] [--quiet]
        run the full factorial of SPEC (see cosim.experiment_spec for the format) on
        local processes (default: one per CPU) or on a Dask distributed cluster, with a
        progress bar and an estimate of the time left; runs already recorded in DIR are
        not run again, so the same command resumes an interrupted sweep
    plan SPEC [--out DIR] [--max-runs N]
        check SPEC against the model and list its runs, and how many DIR already holds
    report DIR
        write DIR/report/ (summary.csv, summary.md, runs.csv, PNGs) from the index

The output folder (default ``results/experiments/<spec name>``) holds::

    index.sqlite      the run index: parameters, summary figures, status of every run
    spec.toml         the spec of the last sweep written here
    runs/<run>/       one folder per run, as ``python cosim/run.py`` writes it
    report/           the report

Exit codes: 0 every run of the spec done; 1 some runs failed (recorded, with their
error); 2 bad spec, command line, output folder or cluster; 130 interrupted (the runs
recorded so far are kept; run the same command again to resume).
"""
import fcntl
import signal
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from cosim import cli, experiment_report
from cosim.experiment_exec import (CaseRunner, DaskPool, LocalPool, ModelChanged, PoolError,
                                   dispatch, remove_partials)
from cosim.experiment_index import Index, RunIndexError
from cosim.experiment_spec import SpecError, load

INDEX_FILE = "index.sqlite"
RUNS_DIR = "runs"
REPORT_DIR = "report"
LOCK_FILE = ".sweep.lock"
DEFAULT_OUT = Path("results") / "experiments"


class SweepBusy(RuntimeError):
    """Another sweep is writing to the same output folder."""


@dataclass
class SweepOutcome:
    """What a sweep did: runs in the spec, recorded before it, and after it."""
    total: int
    recorded_before: int
    ran: int = 0
    done: int = 0
    failed: int = 0
    pool: str = ""  # where the runs ran
    failures: list = field(default_factory=list)  # (run, error) of this sweep


@contextmanager
def sweep_lock(out):
    """Hold ``out/.sweep.lock``; SweepBusy if another sweep holds it."""
    with open(Path(out) / LOCK_FILE, "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepBusy(f"another sweep is writing to {str(out)!r}: wait for it to end "
                            "or use another output folder") from None
        yield


def pending_runs(spec, recorded, retry_failed=False):
    """The runs of ``spec`` not recorded in {key: status} (and the failed ones when
    retrying)."""
    return [run for run in spec.runs()
            if run.key not in recorded or (retry_failed and recorded[run.key] == "failed")]


def run_sweep(spec, out, runner=None, workers=None, scheduler=None, retry_failed=False,
              progress=None):
    """Run the runs of ``spec`` that ``out`` does not hold yet; returns a SweepOutcome.

    Parameters
    ----------
    spec : cosim.experiment_spec.Spec
    out : path-like
        Output folder (created).
    runner : callable, optional
        ``runner(parameters, folder) -> summary dict`` with methods ``version()``,
        ``prepare()`` and ``check(spec)``; default CaseRunner(spec.backend, spec.outputs).
    workers : int, optional
        Local worker processes (default: one per CPU).
    scheduler : str, optional
        Address of a Dask scheduler, e.g. "tcp://10.0.0.5:8786"; overrides ``workers``.
    retry_failed : bool
        Run again the runs recorded as failed.
    progress : object, optional
        With ``start(n_to_run, outcome)`` and ``advance(run, outcome_dict)``.
    """
    if scheduler is None:
        LocalPool.check_workers(workers)
    runner = runner or CaseRunner(spec.backend, spec.outputs)
    runner.prepare()
    runner.check(spec)
    out = Path(out)
    runs_dir = out / RUNS_DIR
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"output folder {str(out)!r} cannot be created: "
                         f"{exc.strerror or exc}") from None
    keys = {run.key for run in spec.runs()}
    with sweep_lock(out), Index(out / INDEX_FILE) as index:
        version = runner.version()
        index.bind_model(version)
        (out / "spec.toml").write_text(spec.text)
        remove_partials(runs_dir)
        todo = pending_runs(spec, index.statuses(), retry_failed)
        outcome = SweepOutcome(total=spec.n_runs, recorded_before=spec.n_runs - len(todo))
        if not todo:
            if progress is not None:
                progress.start(0, outcome)
        else:
            pool = DaskPool(scheduler) if scheduler else LocalPool(workers)
            outcome.pool = pool.describe()
            interrupted = True
            try:
                pool.preflight(runner, runs_dir)
                if progress is not None:
                    progress.start(len(todo), outcome)

                def record(run, result):
                    index.record(run, result, f"{RUNS_DIR}/{run.folder_name}")
                    outcome.ran += 1
                    if result["status"] == "failed":
                        outcome.failures.append((run, result["error"]))
                    if progress is not None:
                        progress.advance(run, result)

                dispatch(pool, runner, todo, runs_dir, version, record)
                interrupted = False
            finally:
                pool.close(interrupted)
            remove_partials(runs_dir)
        statuses = [s for k, s in index.statuses().items() if k in keys]
        outcome.done = statuses.count("done")
        outcome.failed = statuses.count("failed")
    return outcome


def write_report(out):
    """Write ``out/report/`` from the index; returns (paths, markdown table)."""
    out = Path(out)
    if not (out / INDEX_FILE).is_file():
        raise ValueError(f"{str(out)!r} holds no run index ({INDEX_FILE}): run a sweep "
                         "into it first")
    with Index(out / INDEX_FILE) as index:
        rows = index.rows()
    paths = experiment_report.write_report(rows, out / REPORT_DIR)
    return paths, (out / REPORT_DIR / "summary.md").read_text()


# -- command line ----------------------------------------------------------------------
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
    todo = pending_runs(spec, recorded)
    print(f"{spec.n_runs - len(todo)} recorded in {out}, {len(todo)} to run")
    return 0


def _command_report(args):
    paths, text = write_report(args.out)
    print(text)
    print(f"report in {paths[0].parent}", file=sys.stderr)
    return 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None):
    args = build_parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)  # a batch system's stop: end as on Ctrl-C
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
