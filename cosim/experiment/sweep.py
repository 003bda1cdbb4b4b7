"""A sweep: the runs of a spec that an output folder does not hold yet, run on a pool
and recorded in its index; and the report of an output folder.

The output folder (default ``results/experiments/<spec name>``) holds::

    index.sqlite      the run index: parameters, summary figures, status of every run
    spec.toml         the spec of the last sweep written here
    runs/<run>/       one folder per run, as ``python cosim/run.py`` writes it
    report/           the report

One sweep at a time writes to a folder (``sweep_lock``).
"""
import fcntl
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from cosim.experiment import report
from cosim.outputs.run_summary import output_files
from cosim.outputs.time_series import TIMESERIES
from cosim.experiment.execute import CaseRunner, DaskPool, LocalPool, dispatch
from cosim.experiment.index import Index
from cosim.outputs.staging import check_own_folder, remove_stale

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


#: What a sweep folder holds (the index with SQLite's journal files, the spec, the runs,
#: the report, the lock): a folder holding anything else is not a sweep's.
SWEEP_FILES = {INDEX_FILE, f"{INDEX_FILE}-wal", f"{INDEX_FILE}-shm", f"{INDEX_FILE}-journal",
               "spec.toml", RUNS_DIR, REPORT_DIR, LOCK_FILE}


def check_sweep_folder(out):
    """ValueError unless ``out`` may receive a sweep: new, empty, or a sweep's (holding
    only SWEEP_FILES), and not a file (issue 25: a folder of unrelated files was used)."""
    check_own_folder(out, SWEEP_FILES, "sweep")


def pending_runs(spec, recorded, retry_failed=False):
    """The runs of ``spec`` not recorded in {key: status} (and the failed ones when
    retrying)."""
    return [run for run in spec.runs()
            if run.key not in recorded or (retry_failed and recorded[run.key] == "failed")]


def count_pending(spec, recorded):
    """How many runs of ``spec`` are not recorded in {key: status} (from their keys
    alone: a plan of millions of runs makes no Run objects)."""
    return sum(1 for key in spec.keys() if key not in recorded)


def incomplete_runs(spec, recorded, runs_dir):
    """Keys of the runs of ``spec`` recorded done whose folder lacks a file the spec's
    ``outputs`` and ``timeseries`` write (run_summary.output_files): a folder removed by hand, or a run of an
    earlier spec that wrote less (``outputs = "summary"``, then ``"data"``). They are run
    again, not counted done."""
    needed = output_files(spec.outputs, TIMESERIES[spec.timeseries])
    return [run.key for run in spec.runs() if recorded.get(run.key) == "done"
            and not all((Path(runs_dir) / run.folder_name / name).is_file() for name in needed)]


def run_sweep(spec, out, runner=None, workers=None, scheduler=None, retry_failed=False,
              progress=None):
    """Run the runs of ``spec`` that ``out`` does not hold yet; returns a SweepOutcome.

    Parameters
    ----------
    spec : cosim.experiment.spec.Spec
    out : path-like
        Output folder (created).
    runner : callable, optional
        ``runner(parameters, folder) -> summary dict`` with methods ``version()``,
        ``prepare()`` and ``check(spec)``; default CaseRunner(spec.backend, spec.outputs, spec.timeseries).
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
    runner = runner or CaseRunner(spec.backend, spec.outputs, spec.timeseries)
    runner.prepare()
    runner.check(spec)
    out = Path(out)
    check_sweep_folder(out)
    runs_dir = out / RUNS_DIR
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a read-only folder, or one inside it (issue 25, defect 8)
        where = "is not writable" if out.is_dir() else "cannot be created"
        raise ValueError(f"output folder {str(out)!r} {where}: {exc.strerror or exc}") from None
    keys = {run.key for run in spec.runs()}
    with sweep_lock(out), Index(out / INDEX_FILE) as index:
        version = runner.version()
        index.bind_model(version)
        (out / "spec.toml").write_text(spec.text)
        remove_stale(runs_dir)  # runs of a killed sweep (each run's own staging cleans too)
        index.forget(incomplete_runs(spec, index.statuses(), runs_dir))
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
                # runs of workers that died, or that an interruption stopped (their
                # writers are gone once the pool is closed: issue 25, defect 10)
                remove_stale(runs_dir)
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
    paths = report.write_report(rows, out / REPORT_DIR, sweep=out)
    return paths, (out / REPORT_DIR / "summary.md").read_text()
