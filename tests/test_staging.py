"""Run folders are staged beside their destination (cosim.outputs.staging): the staging folder of
a process killed outright (kill -9) is removed by the next run or sweep into the same
parent folder, while that of a live writer, of another process, is kept."""
import os
import signal
import subprocess
import sys
from pathlib import Path

from cosim.outputs.staging import LOCK_SUFFIX, remove_stale, staged

ROOT = Path(__file__).resolve().parent.parent
#: A writer that stages ``argv[1]``, writes into it, says where and waits to be killed.
WRITER = f"""
import sys, time
sys.path[:0] = [{str(ROOT)!r}]
from cosim.outputs.staging import staged
with staged(sys.argv[1]) as folder:
    (folder / "timeseries.csv").write_text("time\\n0.0\\n")
    print(folder, flush=True)
    time.sleep(600)
"""


def start_writer(folder):
    """(process, its staging folder) of a WRITER inside its ``with staged`` block."""
    process = subprocess.Popen([sys.executable, "-c", WRITER, str(folder)],
                               stdout=subprocess.PIPE, text=True)
    return process, Path(process.stdout.readline().strip())


def lock_of(staging):
    return staging.with_name(staging.name + LOCK_SUFFIX)


def test_killed_run_is_removed_by_the_next_run_and_a_live_one_is_kept(tmp_path):
    parent = tmp_path / "results"
    killed, killed_staging = start_writer(parent / "a")
    live, live_staging = start_writer(parent / "b")
    try:
        killed.send_signal(signal.SIGKILL)
        killed.wait(timeout=30)
        assert killed_staging.is_dir() and lock_of(killed_staging).exists()  # left behind

        proc = subprocess.run([sys.executable, "cosim/run.py", "--surface", "flat", "--length",
                               "0.3", "--speed", "800", "--quiet", "--direct", "--outputs",
                               "summary", "--out", str(parent / "c")],
                              cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert (parent / "c" / "summary.json").is_file()
        assert not killed_staging.exists() and not lock_of(killed_staging).exists()
        assert (live_staging / "timeseries.csv").is_file()  # the live writer's, kept
        assert live.poll() is None
        assert sorted(p.name for p in parent.iterdir()) == sorted(
            ["c", live_staging.name, lock_of(live_staging).name])
    finally:
        live.send_signal(signal.SIGKILL)
        live.wait(timeout=30)
    assert remove_stale(parent) == [live_staging]  # its writer is gone now
    assert sorted(p.name for p in parent.iterdir()) == ["c"]


def test_a_sweep_keeps_a_live_writer_in_its_runs_folder(tmp_path):
    from test_experiment_sweep import SPEC, FakeRunner

    from cosim.experiment.spec import parse
    from cosim.experiment.sweep import run_sweep
    runs = tmp_path / "out" / "runs"
    killed, killed_staging = start_writer(runs / "x")
    live, live_staging = start_writer(runs / "y")
    try:
        killed.send_signal(signal.SIGKILL)
        killed.wait(timeout=30)
        outcome = run_sweep(parse(SPEC), tmp_path / "out", FakeRunner(), workers=1)
        assert outcome.done == 16
        assert not killed_staging.exists() and not lock_of(killed_staging).exists()
        assert (live_staging / "timeseries.csv").is_file()
    finally:
        live.send_signal(signal.SIGKILL)
        live.wait(timeout=30)


def dead_writer(parent, name, tag="0123456789ab"):
    """The lock file of a staging of ``name`` whose writer is gone: nobody holds it."""
    lock = parent / f".{name}.partial-{tag}{LOCK_SUFFIX}"
    lock.touch()
    return lock, parent / f".{name}.partial-{tag}", parent / f".{name}.old-{tag}"


def test_writer_killed_between_the_two_renames_leaves_the_earlier_run(tmp_path):
    lock, staging, old = dead_writer(tmp_path, "run")
    old.mkdir()
    (old / "summary.json").write_text("earlier")  # the earlier run, put aside
    staging.mkdir()
    (staging / "summary.json").write_text("new")
    with staged(tmp_path / "other") as folder:
        (folder / "summary.json").write_text("other")
    assert (tmp_path / "run" / "summary.json").read_text() == "earlier"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other", "run"]


def test_writer_killed_while_deleting_the_earlier_run_leaves_the_new_one(tmp_path):
    lock, staging, old = dead_writer(tmp_path, "run")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "summary.json").write_text("new")
    old.mkdir()
    (old / "summary.json").write_text("earlier, half deleted")
    assert remove_stale(tmp_path) == [staging]
    assert (tmp_path / "run" / "summary.json").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_lock_without_folder_is_removed_and_foreign_folders_are_kept(tmp_path):
    dead_writer(tmp_path, "run")  # killed before its folder was made, or after the rename
    (tmp_path / ".run.partial-1234abcd").mkdir()  # no lock file: not staged by this code
    (tmp_path / "notes.partial-x.lock").write_text("not hidden: not a staging lock")
    remove_stale(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".run.partial-1234abcd",
                                                          "notes.partial-x.lock"]


def test_failed_block_leaves_nothing_and_the_folder_as_it_was(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "summary.json").write_text("earlier")
    try:
        with staged(tmp_path / "run") as folder:
            (folder / "summary.json").write_text("new")
            raise OSError("disk full")
    except OSError:
        pass
    assert os.listdir(tmp_path) == ["run"]
    assert (tmp_path / "run" / "summary.json").read_text() == "earlier"


def test_a_symlinked_folder_is_written_where_it_points_and_stays_a_link(tmp_path):
    """Issue 25, defect 12."""
    target = tmp_path / "real"
    target.mkdir()
    (target / "old.txt").write_text("old")
    link = tmp_path / "link"
    link.symlink_to(target)
    with staged(link) as folder:
        (folder / "new.txt").write_text("new")
    assert link.is_symlink() and sorted(p.name for p in target.iterdir()) == ["new.txt"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "later" / "run")
    with staged(dangling) as folder:
        (folder / "new.txt").write_text("new")
    assert dangling.is_symlink() and (tmp_path / "later" / "run" / "new.txt").is_file()
