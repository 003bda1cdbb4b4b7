"""Sweeps with a stand-in run function (no FMUs): the index, resume after an interruption,
dying workers, the Dask cluster, the report, and bad input."""
import json
import math
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cosim.experiment import report as experiment_report
from cosim.experiment.execute import DaskPool, ModelChanged, PoolError
from cosim.experiment.index import Index, RunIndexError
from cosim.experiment.spec import SpecError, check_against_model, parse
from cosim.experiment.sweep import INDEX_FILE, SweepBusy, run_sweep, sweep_lock, write_report
from cosim.outputs.run_summary import OUTPUT_FILES

ROOT = Path(__file__).resolve().parent.parent

SPEC = """
[experiment]
name = "fake"
[fixed]
length = 1.0
[factors]
surface = ["smooth_mare", "rough_mare"]
speed = [100.0, 200.0]
seed = { first = 1, last = 4 }
"""
MODEL = {"TerrainProfile": {"resolution": "Real"}, "WheelSoil": {"soil.c": "Real"},
         "RoverPlanar": {"internal_step": "Real"}}
SURFACE_CODE = {"smooth_mare": 1, "rough_mare": 2, "rough_upland": 3}


class FakeRunner:
    """Stands in for CaseRunner: deterministic figures made from the parameters.

    ``log``: a file to which every call appends its surface, speed and seed;
    ``delay`` [s]: time a run takes; ``die_on_seed``: the worker process exits abruptly
    (os._exit) on that seed; ``fail_on_seed``: the run raises ValueError on that seed.
    """

    def __init__(self, log=None, delay=0.0, die_on_seed=None, fail_on_seed=None,
                 version="fake-1"):
        self.log, self.delay = log, delay
        self.die_on_seed, self.fail_on_seed = die_on_seed, fail_on_seed
        self._version = version

    def version(self):
        return self._version

    def prepare(self):
        pass

    def check(self, spec):
        check_against_model(spec, MODEL, ["lrv_medium"])

    def __call__(self, parameters, folder):
        seed = parameters["seed"]
        if self.log:
            with open(self.log, "a") as f:
                f.write(f"{parameters['surface']} {parameters['speed']:g} {seed}\n")
        time.sleep(self.delay)
        if seed == self.die_on_seed:
            os._exit(3)
        if seed == self.fail_on_seed:
            raise ValueError(f"seed {seed} is cursed")
        rng = np.random.default_rng(seed)
        code = SURFACE_CODE[parameters["surface"]]
        peak = 0.5 * code * parameters["speed"] / 200.0 * (1.0 + 0.2 * rng.standard_normal())
        summary = {"surface": parameters["surface"], "seed": seed, "peak_az_g": peak,
                   "rms_az_g": peak / 4.0, "dominant_frequency_hz": 0.4 + 0.01 * seed,
                   "complete": seed != 2}   # seed 2: the rover stalls
        for name in OUTPUT_FILES["all"]:   # what a real run writes (placeholders)
            (Path(folder) / name).write_text("")
        (Path(folder) / "summary.json").write_text(json.dumps(summary))
        return summary


def sweep(out, runner=None, text=SPEC, **kwargs):
    return run_sweep(parse(text), out, runner or FakeRunner(), **kwargs)


def index_rows(out, status=None):
    with Index(out / INDEX_FILE) as index:
        assert index.integrity() == "ok"
        return index.rows(status)


def calls(log):
    return log.read_text().splitlines() if log.exists() else []


def test_sweep_records_every_run_once(tmp_path):
    log = tmp_path / "calls.log"
    outcome = sweep(tmp_path / "out", FakeRunner(log, delay=0.1), workers=2)
    assert (outcome.total, outcome.ran, outcome.done, outcome.failed) == (16, 16, 16, 0)
    rows = index_rows(tmp_path / "out")
    assert len(rows) == 16 and len({r["key"] for r in rows}) == 16
    assert len({r["worker"] for r in rows}) == 2  # both local workers did runs
    for row in rows:  # the index holds what the run's folder holds
        summary = json.loads((tmp_path / "out" / row["folder"] / "summary.json").read_text())
        assert row["peak_az_g"] == summary["peak_az_g"]
        assert row["seed"] == summary["seed"]
    assert sorted(p.name for p in (tmp_path / "out" / "runs").iterdir()) \
        == sorted(Path(r["folder"]).name for r in rows)  # no leftovers
    again = sweep(tmp_path / "out", FakeRunner(log), workers=2)
    assert (again.recorded_before, again.ran) == (16, 0)
    assert len(calls(log)) == 16


def test_a_done_run_whose_folder_was_removed_is_run_again(tmp_path):
    """Issue 25, defect 15: it was counted done and neither rerun nor reported."""
    import shutil
    log = tmp_path / "calls.log"
    sweep(tmp_path / "out", FakeRunner(log), workers=1)
    removed = index_rows(tmp_path / "out")[3]
    shutil.rmtree(tmp_path / "out" / removed["folder"])
    again = sweep(tmp_path / "out", FakeRunner(log), workers=1)
    assert (again.recorded_before, again.ran, again.done) == (15, 1, 16)
    assert (tmp_path / "out" / removed["folder"] / "summary.json").is_file()
    assert len(calls(log)) == 17
    assert len(index_rows(tmp_path / "out")) == 16


class SummaryOnly(FakeRunner):
    """A runner that writes summary.json only, as outputs = "summary" does."""

    def __call__(self, parameters, folder):
        summary = super().__call__(parameters, folder)
        for name in OUTPUT_FILES["all"]:
            if name != "summary.json":
                (Path(folder) / name).unlink()
        return summary


def test_a_spec_asking_for_more_outputs_runs_again_what_lacks_them(tmp_path):
    """Issue 25, defect 7: a "summary" sweep, then a "data" spec into the same folder,
    said every run done, and the runs had no CSV."""
    log = tmp_path / "calls.log"
    sweep(tmp_path / "out", SummaryOnly(log), text=SPEC.replace(
        "[experiment]", '[experiment]\noutputs = "summary"'), workers=1)
    again = sweep(tmp_path / "out", FakeRunner(log), text=SPEC.replace(
        "[experiment]", '[experiment]\noutputs = "data"'), workers=1)
    assert (again.recorded_before, again.ran, again.done) == (0, 16, 16)
    assert all((tmp_path / "out" / r["folder"] / "timeseries.csv").is_file()
               for r in index_rows(tmp_path / "out"))


def test_extended_spec_runs_only_the_new_runs(tmp_path):
    log = tmp_path / "calls.log"
    sweep(tmp_path / "out", FakeRunner(log), workers=2)
    more = SPEC.replace("last = 4", "last = 6")
    outcome = sweep(tmp_path / "out", FakeRunner(log), text=more, workers=2)
    assert (outcome.total, outcome.recorded_before, outcome.ran) == (24, 16, 8)
    assert sorted(calls(log)[16:]) == sorted(f"{s} {v} {seed}" for s in SURFACE_CODE
                                             if s != "rough_upland" for v in (100, 200)
                                             for seed in (5, 6))


KILLED_SWEEP = """
import sys
sys.path[:0] = [{tests!r}, {root!r}]
from cosim.experiment.spec import parse
from cosim.experiment.sweep import run_sweep
from test_experiment_sweep import FakeRunner, SPEC
run_sweep(parse(SPEC), {out!r}, FakeRunner({log!r}, delay=0.2), workers=2)
"""


def recorded_count(path):
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
            return db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def test_killed_sweep_resumes_without_recomputing(tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    code = KILLED_SWEEP.format(tests=str(ROOT / "tests"), root=str(ROOT), out=str(out),
                               log=str(log))
    process = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    try:
        deadline = time.monotonic() + 30
        while recorded_count(out / INDEX_FILE) < 5:
            assert process.poll() is None, "the sweep ended before it was stopped"
            assert time.monotonic() < deadline
            time.sleep(0.02)
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the sweep and its workers, at once
        process.wait()
    before = index_rows(out)
    assert 5 <= len(before) < 16
    finished = {f"{r['surface']} {r['speed_m_per_h']:g} {r['seed']}" for r in before}
    n_calls = len(calls(log))

    outcome = sweep(out, FakeRunner(log), workers=2)
    assert (outcome.recorded_before, outcome.ran, outcome.done) \
        == (len(before), 16 - len(before), 16)
    assert not finished & set(calls(log)[n_calls:])  # nothing finished was run again
    after = index_rows(out)
    assert after[:len(before)] == before  # the earlier records are untouched

    outcome = sweep(tmp_path / "uninterrupted", FakeRunner(), workers=2)
    reference = index_rows(tmp_path / "uninterrupted")
    fields = ("key", "status", "folder", "peak_az_g", "rms_az_g", "dominant_frequency_hz")
    assert sorted(tuple(r[f] for f in fields) for r in after) \
        == sorted(tuple(r[f] for f in fields) for r in reference)
    assert sorted(p.name for p in (out / "runs").iterdir()) \
        == sorted(p.name for p in (tmp_path / "uninterrupted" / "runs").iterdir())


class StopAfter:
    """Progress that raises KeyboardInterrupt (as Ctrl-C would) after ``n`` runs."""

    def __init__(self, n):
        self.n = n

    def start(self, n, outcome):
        pass

    def advance(self, run, result):
        self.n -= 1
        if self.n == 0:
            raise KeyboardInterrupt


def test_interrupted_sweep_stops_cleanly_and_resumes(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        sweep(tmp_path / "out", FakeRunner(delay=0.05), workers=2, progress=StopAfter(3))
    assert len(index_rows(tmp_path / "out")) == 3
    # issue 25, defect 10: the runs in flight leave no staging folders or locks behind
    assert not [p.name for p in (tmp_path / "out" / "runs").iterdir()
                if p.name.startswith(".")]
    outcome = sweep(tmp_path / "out", workers=2)
    assert (outcome.recorded_before, outcome.ran, outcome.done) == (3, 13, 16)
    assert not list((tmp_path / "out" / "runs").glob("*.partial-*"))


def test_dying_worker_fails_only_its_run(tmp_path):
    out = tmp_path / "out"
    text = SPEC.replace('surface = ["smooth_mare", "rough_mare"]', 'surface = ["rough_mare"]')
    outcome = sweep(out, FakeRunner(die_on_seed=2), text=text, workers=2)
    assert (outcome.ran, outcome.done, outcome.failed) == (8, 6, 2)
    failed = index_rows(out, "failed")
    assert sorted(r["seed"] for r in failed) == [2, 2]
    assert all("the worker process died while running this case" in r["error"] for r in failed)
    assert sorted(r["seed"] for r in index_rows(out, "done")) == [1, 1, 3, 3, 4, 4]
    assert not list((out / "runs").glob("*.partial-*"))
    assert sweep(out, FakeRunner(), text=text, workers=2).ran == 0  # failed stay failed
    retried = sweep(out, FakeRunner(), text=text, workers=2, retry_failed=True)
    assert (retried.ran, retried.done, retried.failed) == (2, 8, 0)
    assert len(index_rows(out)) == 8  # replaced, not duplicated


def test_failing_run_is_recorded_with_its_error(tmp_path):
    out = tmp_path / "out"
    outcome = sweep(out, FakeRunner(fail_on_seed=3), workers=1)
    assert (outcome.done, outcome.failed) == (12, 4)
    assert [e for _, e in outcome.failures] == ["ValueError: seed 3 is cursed"] * 4
    row = index_rows(out, "failed")[0]
    assert row["peak_az_g"] is None and row["summary"] is None
    assert "seed 3 is cursed" in (out / row["folder"] / "error.txt").read_text()


@pytest.fixture(scope="module")
def cluster():
    """A two-worker Dask LocalCluster whose scheduler gives up on the first worker death."""
    import dask
    from distributed import LocalCluster
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=":0") as local:
            yield local


def test_sweep_on_a_dask_cluster(tmp_path, cluster):
    out = tmp_path / "out"
    outcome = sweep(out, FakeRunner(delay=0.05), scheduler=cluster.scheduler_address)
    assert (outcome.ran, outcome.done) == (16, 16)
    assert outcome.pool.startswith(f"Dask cluster {cluster.scheduler_address}")
    rows = index_rows(out)
    assert len({r["worker"] for r in rows}) == 2
    sweep(tmp_path / "local", workers=1)
    local = index_rows(tmp_path / "local")
    assert sorted((r["key"], r["peak_az_g"]) for r in rows) \
        == sorted((r["key"], r["peak_az_g"]) for r in local)


def test_dying_worker_on_a_dask_cluster(tmp_path, cluster):
    out = tmp_path / "out"
    text = SPEC.replace('surface = ["smooth_mare", "rough_mare"]', 'surface = ["rough_mare"]')
    outcome = sweep(out, FakeRunner(die_on_seed=2), text=text, scheduler=cluster.scheduler_address)
    assert (outcome.ran, outcome.done, outcome.failed) == (8, 6, 2)
    failed = index_rows(out, "failed")
    assert [r["seed"] for r in failed] == [2, 2]
    assert all("the worker process died while running this case" in r["error"]
               for r in failed)


def test_threaded_dask_workers_are_refused(tmp_path):
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True,
                      dashboard_address=":0") as threaded:
        with pytest.raises(PoolError, match="more than one thread: start them with one "
                                            "thread each"):
            sweep(tmp_path / "out", scheduler=threaded.scheduler_address)
    assert index_rows(tmp_path / "out") == []  # nothing was run


def test_local_workers_without_semaphores_are_one_error(tmp_path, monkeypatch):
    """A machine whose /dev/shm is read-only (some containers) cannot give
    multiprocessing its locks: a PoolError naming it, not a traceback (found in the
    session of 2026-12-24)."""
    from cosim.experiment import execute

    def read_only(*args, **kwargs):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(execute, "ProcessPoolExecutor", read_only)
    with pytest.raises(PoolError, match="cannot be started: .*Read-only file system.*"
                                        "writable /dev/shm"):
        sweep(tmp_path / "out", workers=1)
    assert index_rows(tmp_path / "out") == []  # nothing was run


def test_unreachable_scheduler():
    with socket.socket() as probe:  # a port that nothing listens on
        probe.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{probe.getsockname()[1]}"
    start = time.perf_counter()
    with pytest.raises(PoolError, match=f"cannot connect to the Dask scheduler at '{address}'"):
        DaskPool(address, timeout=2.0)
    assert time.perf_counter() - start < 20


def test_bad_spec_leaves_no_output(tmp_path):
    text = SPEC + '"wheels.soil.cohesion" = [1.0, 2.0]\n'
    with pytest.raises(SpecError, match="WheelSoil has no parameter 'soil.cohesion'"):
        sweep(tmp_path / "out", text=text)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("workers", [0, -2, 1.5])
def test_bad_number_of_workers(tmp_path, workers):
    with pytest.raises(ValueError, match=f"number of workers {workers} is out of range"):
        sweep(tmp_path / "out", workers=workers)
    assert not (tmp_path / "out").exists()


def test_one_sweep_per_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with sweep_lock(out):
        with pytest.raises(SweepBusy, match="another sweep is writing to"):
            sweep(out, workers=1)


def test_model_change_is_refused(tmp_path):
    out = tmp_path / "out"
    sweep(out, FakeRunner(), workers=1, text=SPEC.replace("last = 4", "last = 1"))
    with pytest.raises(RunIndexError, match="would mix two models"):
        sweep(out, FakeRunner(version="fake-2"), workers=1)
    assert len(index_rows(out)) == 4


class DriftingRunner(FakeRunner):
    """A runner whose model version in the workers differs from the sweep's, as when
    the model sources are edited while a sweep runs."""

    def version(self):
        return f"fake-{os.getpid()}"


def test_model_change_during_a_sweep_stops_it(tmp_path):
    with pytest.raises(ModelChanged, match="the model sources changed while the sweep ran"):
        sweep(tmp_path / "out", DriftingRunner(), workers=2)
    assert index_rows(tmp_path / "out") == []  # nothing of the other model was recorded


def test_index_refuses_duplicates_and_damaged_files(tmp_path):
    run = next(parse(SPEC).runs())
    done = {"status": "done", "summary": {"peak_az_g": 1.0}, "error": None,
            "wall_time_s": 0.1, "worker": "w"}
    with Index(tmp_path / "index.sqlite") as index:
        index.record(run, done, "runs/a")
        with pytest.raises(sqlite3.IntegrityError):
            index.record(run, {**done, "summary": {"peak_az_g": 2.0}}, "runs/a")
        with pytest.raises(ValueError, match="run status 'lost' is unknown"):
            index.record(run, {**done, "status": "lost"}, "runs/a")
        assert [r["peak_az_g"] for r in index.rows()] == [1.0]
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(RunIndexError, match="not a usable SQLite database"):
        Index(junk)


def test_spread_is_students_t_interval():
    figures = experiment_report.spread([1.0, 2.0, 3.0])
    assert figures["mean"] == 2.0 and figures["std"] == 1.0
    half = 4.30265 / math.sqrt(3)  # t(0.975, 2) = 4.30265 from a t table
    assert figures["ci95_low"] == pytest.approx(2.0 - half, abs=1e-5)
    assert figures["ci95_high"] == pytest.approx(2.0 + half, abs=1e-5)
    single = experiment_report.spread([0.7])
    assert single["mean"] == 0.7 and math.isnan(single["std"]) and math.isnan(single["ci95_low"])


def test_dominant_frequency_interval_is_never_negative():
    """Issue 14: frequencies jumping between the vane line and its third harmonic over
    three seeds gave a t interval reaching below zero; the bootstrap interval of the
    dominant frequency stays inside the range of the values."""
    values = [0.76, 2.3, 0.76]
    assert experiment_report.spread(values)["ci95_low"] < 0.0
    figures = experiment_report.spread(values, bootstrap=True)
    assert 0.76 <= figures["ci95_low"] < figures["mean"] < figures["ci95_high"] <= 2.3
    assert experiment_report.spread(values, bootstrap=True) == figures     # deterministic


def test_report_per_surface_and_speed_with_paper_values(tmp_path):
    out = tmp_path / "out"
    sweep(out, FakeRunner(fail_on_seed=4), workers=2)
    paths, text = write_report(out)
    report = out / "report"
    assert {p.name for p in paths} == {"summary.csv", "summary.md", "runs.csv",
                                       "peak_az_g.png", "rms_az_g.png",
                                       "dominant_frequency_hz.png"}
    for png in report.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import csv
    table = list(csv.DictReader(open(report / "summary.csv")))
    assert [(r["surface"], r["speed"]) for r in table] == [
        ("smooth_mare", "100"), ("smooth_mare", "200"), ("rough_mare", "100"),
        ("rough_mare", "200")]
    rows = index_rows(out, "done")
    for record in table:
        peaks = [r["peak_az_g"] for r in rows if r["surface"] == record["surface"]
                 and r["speed_m_per_h"] == float(record["speed"])]
        assert len(peaks) == 3 and record["n_runs"] == "3" and record["n_failed"] == "1"
        assert record["n_stalled"] == "1"   # seed 2 of 1, 2, 3
        assert record["seeds"] == "1 2 3"
        assert float(record["peak_az_g_mean"]) == pytest.approx(np.mean(peaks), rel=1e-5)
        assert float(record["peak_az_g_std"]) == pytest.approx(np.std(peaks, ddof=1), rel=1e-5)
    paper = {(r["surface"], r["speed"]): r["paper_peak_az_g"] for r in table}
    assert paper == {("smooth_mare", "100"): "", ("smooth_mare", "200"): "0.5",
                     ("rough_mare", "100"): "", ("rough_mare", "200"): "1.5"}
    assert {r["paper_dominant_frequency_hz"] for r in table} == {"0.5"}
    assert "| smooth_mare | 200 | 3 | 1 |" in text
    assert len(list(csv.DictReader(open(report / "runs.csv")))) == 16


def test_report_groups_by_every_varying_factor(tmp_path):
    text = SPEC.replace('speed = [100.0, 200.0]', 'speed = [200.0]\n"wheels.soil.c" = [1.0, 2.0]')
    sweep(tmp_path / "out", text=text, workers=1)
    header, records = experiment_report.table(index_rows(tmp_path / "out"))
    assert header[:3] == ["surface", "speed", "wheels.soil.c"]
    assert [(r["surface"], r["wheels.soil.c"], r["n_runs"]) for r in records] == [
        ("smooth_mare", 1.0, 4), ("smooth_mare", 2.0, 4), ("rough_mare", 1.0, 4),
        ("rough_mare", 2.0, 4)]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "cosim.experiment", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("spec, message", [
    ("[factors]\nspeed = []\n", "factor 'speed' has no levels"),
    ("[factors]\nsurface_type = [\"flat\"]\n", "unknown name 'surface_type'"),
    ("[factors]\nseed = { first = 1, last = 20 }\nspeed = [100.0, 200.0]\n",
     "40 runs (20 seed x 2 speed), more than the maximum of 30"),
])
def test_command_line_rejects_bad_specs(tmp_path, spec, message):
    path = tmp_path / "bad.toml"
    path.write_text(spec)
    done = run_cli("run", str(path), "--out", str(tmp_path / "out"), "--max-runs", "30")
    assert done.returncode == 2
    assert message in done.stderr and done.stderr.startswith("error: ")
    assert not (tmp_path / "out").exists()


def test_command_line_report_needs_an_index(tmp_path):
    done = run_cli("report", str(tmp_path))
    assert done.returncode == 2 and "holds no run index" in done.stderr
    sweep(tmp_path, workers=1)
    done = run_cli("report", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "| rough_mare | 200 | 4 | 0 |" in done.stdout


@pytest.mark.parametrize("name", ["../../..", "/tmp/elsewhere", "", ".hidden", "a/b", " x"])
def test_a_spec_name_that_is_not_a_plain_folder_name_is_refused(name):
    """Issue 25, defect 4: the name was used as a raw path (outside results/experiments,
    or the index written into it)."""
    with pytest.raises(SpecError, match="is not a plain folder name"):
        parse(SPEC.replace('name = "fake"', f"name = {name!r}"))


def test_a_sweep_refuses_a_folder_of_other_files_and_a_foreign_index(tmp_path):
    """Issue 25, defect 4: a sweep --out with unrelated files was used, and a foreign
    SQLite file got the sweep's tables added."""
    import sqlite3
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="holds files that are not a sweep's \\(notes.txt\\)"):
        sweep(other)
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    with sqlite3.connect(foreign / INDEX_FILE) as db:
        db.execute("CREATE TABLE customers (id INTEGER)")
    with pytest.raises(RunIndexError, match="is not a run index of a sweep"):
        sweep(foreign)
    with sqlite3.connect(foreign / INDEX_FILE) as db:
        assert [r[0] for r in db.execute("SELECT name FROM sqlite_master")] == ["customers"]


#: A local pool whose new worker gets a Ctrl-C (SIGINT) while it starts.
CTRL_C_AT_START = """
import os, signal, sys
sys.path.insert(0, {root!r})
from cosim.experiment.execute import LocalPool

if __name__ == "__main__":
    pool = LocalPool(1)
    future = pool.submit(os.getpid)
    for process in list(pool._executor._processes.values()):
        os.kill(process.pid, signal.SIGINT)
    print(future.result() > 0)
    pool.close()
"""


def test_a_ctrl_c_while_a_worker_starts_leaves_it_running_and_silent(tmp_path):
    """Issue 25: a Ctrl-C while the local workers started ended them with a traceback of
    their own (multiprocessing's spawn bootstrap) after the sweep's one line. They start
    with SIGINT held back, which they then ignore: the worker runs, nothing is printed."""
    script = tmp_path / "ctrl_c.py"
    script.write_text(CTRL_C_AT_START.format(root=str(ROOT)))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert (done.returncode, done.stdout, done.stderr) == (0, "True\n", "")
