"""The command line `python cosim/run.py`: outputs and bad input."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import master

ROOT = Path(__file__).resolve().parent.parent
RUN = [sys.executable, str(ROOT / "cosim" / "run.py")]


def run(*args, cwd=None):
    return subprocess.run(RUN + list(args), capture_output=True, text=True, cwd=cwd,
                          timeout=600)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    proc = run("--surface", "rough_mare", "--length", "1", "--speed", "400", "--out", str(out))
    return proc, out


def test_short_run_writes_csv_summary_and_plots(short_run):
    proc, out = short_run
    assert proc.returncode == 0, proc.stderr
    assert "peak" in proc.stdout and "results in" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    for key in ("peak_az_m_s2", "peak_az_g", "rms_az_m_s2", "dominant_frequency_hz",
                "mean_speed_m_per_h", "max_sinkage_m", "mean_slip", "mean_drawbar_pull_n"):
        assert np.isfinite(summary[key]), key
    assert summary["peak_az_g"] == pytest.approx(summary["peak_az_m_s2"] / 9.80665)
    assert summary["peak_az_m_s2"] >= summary["rms_az_m_s2"] > 0
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith('"time [s]","rover.chassis.x [m]"')
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert np.all(np.diff(data[:, 0]) > 0) and np.all(np.isfinite(data))
    for name in ("acceleration", "spectrum", "profile", "forces"):
        assert (out / f"{name}.png").stat().st_size > 10_000


def test_quiet_mode_prints_nothing(tmp_path):
    proc = run("--surface", "flat", "--length", "0.5", "--speed", "400", "--quiet",
               "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("outputs, written", [
    ("summary", {"summary.json"}),
    ("data", {"summary.json", "timeseries.csv"})])
def test_outputs_switch_leaves_out_the_plots_and_the_csv(outputs, written, tmp_path):
    proc = run("--surface", "flat", "--length", "0.5", "--speed", "400", "--quiet",
               "--outputs", outputs, "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in tmp_path.iterdir()} == written


def test_help_documents_every_option():
    proc = run("--help")
    assert proc.returncode == 0
    for option in ("--surface", "--speed", "--length", "--seed", "--step", "--soil", "--out",
                   "--set", "--quiet", "--outputs"):
        assert option in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["--surface", "cheese"], "unknown surface 'cheese': valid surfaces are flat, smooth_mare"),
    (["--speed", "0"], "speed 0 m/h is out of range: must be in (0, 3600] m/h"),
    (["--speed", "-5"], "speed -5 m/h is out of range"),
    (["--speed", "3601"], "speed 3601 m/h is out of range: must be in (0, 3600] m/h"),
    (["--speed", "0.001"],
     "the run of up to 2.59e+10 communication steps is longer than a run may be"),
    (["--length", "-1"], "length -1.0 m is out of range: must be > 0"),
    (["--step", "0"], "communication step 0.0 s is out of range"),
    (["--set", "rover.speed"], "expected INSTANCE.VARIABLE=VALUE"),
    (["--set", "rover.x=abc"], "value 'abc' is not a number"),
    (["--set", "moon.gravity=1"], "unknown instance 'moon'"),
    (["--soil", "cheese"], "unknown soil 'cheese': valid soils are lrv_medium"),
])
def test_bad_command_line_exits_2_with_one_line(args, message, tmp_path):
    proc = run(*args, "--out", str(tmp_path))
    assert proc.returncode == 2
    assert message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


def test_set_unknown_variable_exits_2(tmp_path):
    proc = run("--set", "rover.warp_drive=1", "--length", "0.5", "--out", str(tmp_path))
    assert proc.returncode == 2
    assert "rover has no variable 'warp_drive'" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_unwritable_output_folder_exits_2(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = run("--out", str(blocker / "sub"))
    assert proc.returncode == 2
    assert "is not writable" in proc.stderr and "Traceback" not in proc.stderr
    # the run writes its folder beside it: the folder named, then its parent
    assert proc.stderr.strip() == (
        f"error: output folder '{blocker / 'sub'}' cannot be written: its parent folder "
        f"'{blocker}' is not writable: it is a file, not a folder")


def test_the_folder_check_leaves_another_commands_probe_alone(tmp_path):
    """Two runs started side by side into one parent folder: one said "output folder ...
    is not writable: No such file or directory", its probe file (one name for all)
    deleted by the other's check. Each check now writes a probe of its own name."""
    from cosim import cli
    other = tmp_path / ".write-test"  # the probe of the other command, checking now
    other.write_text("")
    assert cli.writable_folder(tmp_path) == tmp_path
    assert other.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".write-test"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_read_only_output_folder_exits_2(tmp_path):
    tmp_path.chmod(0o500)
    try:
        proc = run("--out", str(tmp_path / "sub"))
    finally:
        tmp_path.chmod(0o700)
    assert proc.returncode == 2 and "is not writable" in proc.stderr


def test_fmu_failing_mid_run_is_reported_and_the_record_saved(tmp_path):
    # a soil so soft that the wheels sink to the axle a fraction of a second in:
    # WheelSoil discards that step
    proc = run("--surface", "flat", "--length", "0.5", "--set", "wheels.soil.kphi=2000",
               "--set", "wheels.soil.kc=0", "--out", str(tmp_path))
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    first = proc.stderr.splitlines()[0]
    assert first.startswith("error: wheel") and " failed at t = " in first
    assert "in DoStep" in first and "sinkage" in first and "reaches the wheel radius" in first
    failed_at = float(first.split(" failed at t = ")[1].split(" s")[0])
    data = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    # the record holds every complete communication point before the failing step
    step = master.default_step("flat")
    assert 0.0 < failed_at and data[-1, 0] == pytest.approx(failed_at - step)
    assert np.all(np.isfinite(data))
    # the summary says that the run failed and what ran; no figures, no plots
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["complete"] is False
    assert summary["error"] == first.removeprefix("error: ")
    assert summary["failed_after_s"] == pytest.approx(failed_at - step)
    assert summary["settings"] == {"wheels": {"soil.kphi": 2000.0, "soil.kc": 0.0}}
    assert "peak_az_g" not in summary
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json", "timeseries.csv"]


#: Runs the module given as argv[1] as __main__ (with --help: it parses its command line
#: and exits) and prints OPENBLAS_NUM_THREADS as it was when numpy was first imported.
BLAS_AT_NUMPY = """
import importlib.abc, os, runpy, sys
seen = []
class Watch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "numpy" and not seen:
            seen.append(os.environ.get("OPENBLAS_NUM_THREADS"))
sys.meta_path.insert(0, Watch())
sys.argv = [sys.argv[1], "--help"]
try:
    if sys.argv[0].endswith(".py"):
        runpy.run_path(sys.argv[0], run_name="__main__")
    else:
        runpy.run_module(sys.argv[0], run_name="__main__", alter_sys=True)
except SystemExit:
    pass
import numpy
print(seen)
"""


@pytest.mark.parametrize("command", [str(ROOT / "cosim" / "run.py"), "cosim.experiment"])
@pytest.mark.parametrize("user", [None, "2"])
def test_commands_set_one_blas_thread_before_numpy_unless_the_user_chose(command, user):
    """cosim.cli.single_threaded_blas runs before the commands import numpy (and start
    the plot process or the workers, which inherit it); a user's own setting stays."""
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if user is not None:
        env["OPENBLAS_NUM_THREADS"] = user
    out = subprocess.run([sys.executable, "-c", BLAS_AT_NUMPY, command], capture_output=True,
                         text=True, cwd=ROOT, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == repr([user or "1"])


@pytest.mark.parametrize("closed", ["1", "2"])
def test_a_run_with_a_closed_output_stream_writes_its_results(tmp_path, closed):
    """With its standard output or error closed (Python's sys.stdout or sys.stderr is
    then None), the run and its plots' process still write every file."""
    out = tmp_path / "run"
    proc = subprocess.run(["sh", "-c", f'exec "$0" "$@" {closed}>&-', *RUN, "--surface",
                           "rough_mare", "--length", "1", "--speed", "400", "--quiet",
                           "--out", str(out)], capture_output=closed != "1", text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["timeseries.csv", "summary.json", "acceleration.png", "spectrum.png", "profile.png",
         "forces.png"])


def test_a_rover_that_never_reaches_the_section_is_a_failed_run_kept(tmp_path):
    """Issue 25, defect 5: it exited 2 ("before any work starts") after the whole
    co-simulation and kept nothing. With Bekker's bulldozing on, the rover cannot move."""
    import json
    proc = run("--surface", "flat", "--length", "0.3", "--set", "wheels.bulldozing.enabled=1",
               "--quiet", "--out", str(tmp_path / "stuck"))
    assert proc.returncode == 1
    assert "the rover did not reach the rough section" in proc.stderr
    summary = json.loads((tmp_path / "stuck" / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["complete"] is False
    assert "did not reach the rough section" in summary["error"]
    assert (tmp_path / "stuck" / "timeseries.csv").stat().st_size > 1000


def test_an_output_folder_name_too_long_to_stage_is_refused_before_the_run(tmp_path):
    """Issue 25, defect 8: a name of 229 to 255 characters ran the whole co-simulation,
    then failed with a traceback (its staging lock file's name was too long)."""
    proc = run("--surface", "flat", "--length", "0.3", "--out", str(tmp_path / ("a" * 240)))
    assert proc.returncode == 2
    assert "is 240 bytes long: at most 228" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []
