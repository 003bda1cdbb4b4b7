"""Sweeps of real co-simulation runs (the built FMUs) from the command line, locally and
on a Dask cluster: short cases (0.3 m run-in and 0.5 m of roughness at 800 m/h)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import run
from cosim.experiment.index import Index
from cosim.experiment.spec import parse
from cosim.experiment.sweep import INDEX_FILE, run_sweep

ROOT = Path(__file__).resolve().parent.parent
SPEC = """
[experiment]
name = "tiny"
[fixed]
length = 0.5
speed = 800.0
"terrain.run_in" = 0.3
[factors]
surface = ["flat", "smooth_mare"]
seed = { first = 1, last = 2 }
"""
PLOTS = ("acceleration.png", "spectrum.png", "profile.png", "forces.png")


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "cosim.experiment", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def rows_of(out):
    with Index(out / INDEX_FILE) as index:
        assert index.integrity() == "ok"
        return index.rows()


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The tiny spec swept once from the command line with two local workers."""
    folder = tmp_path_factory.mktemp("e2e")
    spec = folder / "tiny.toml"
    spec.write_text(SPEC)
    out = folder / "out"
    done = run_cli("run", str(spec), "--out", str(out), "--workers", "2")
    return spec, out, done


def test_command_line_sweep(swept):
    spec, out, done = swept
    assert done.returncode == 0, done.stderr
    assert "4 runs in the spec, 0 already recorded, 4 to run on 2 local worker processes" \
        in done.stderr
    assert "4/4 runs [" in done.stderr and " left, " in done.stderr  # the bar and time left
    rows = rows_of(out)
    assert [r["status"] for r in rows] == ["done"] * 4
    for row in rows:
        folder = out / row["folder"]
        assert {p.name for p in folder.iterdir()} == {"timeseries.csv", "summary.json", *PLOTS}
        summary = json.loads((folder / "summary.json").read_text())
        assert row["summary"] == summary
        for metric in ("peak_az_g", "rms_az_g", "dominant_frequency_hz", "max_sinkage_m"):
            assert row[metric] == summary[metric]
        assert (summary["surface"], summary["seed"]) == (row["surface"], row["seed"])
    for name in ("summary.csv", "summary.md", "runs.csv", "peak_az_g.png", "rms_az_g.png",
                 "dominant_frequency_hz.png"):
        assert (out / "report" / name).is_file()
    assert "| flat | 800 | 2 | 0 |" in done.stdout


def test_same_command_again_runs_nothing(swept):
    spec, out, _ = swept
    before = rows_of(out)
    again = run_cli("run", str(spec), "--out", str(out), "--no-report")
    assert again.returncode == 0, again.stderr
    assert "4 runs in the spec, 4 already recorded, 0 to run" in again.stderr
    assert rows_of(out) == before
    plan = run_cli("plan", str(spec), "--out", str(out))
    assert plan.returncode == 0, plan.stderr
    assert "tiny: 4 runs" in plan.stdout and "4 recorded in" in plan.stdout


def test_run_folder_is_what_the_command_line_writes(swept, tmp_path):
    _, out, _ = swept
    row = next(r for r in rows_of(out) if r["surface"] == "smooth_mare" and r["seed"] == 2)
    assert run.main(["--surface", "smooth_mare", "--seed", "2", "--length", "0.5",
                     "--speed", "800", "--set", "terrain.run_in=0.3", "--out", str(tmp_path),
                     "--quiet"]) == 0
    for name in ("summary.json", "timeseries.csv"):  # bit for bit
        assert (tmp_path / name).read_bytes() == (out / row["folder"] / name).read_bytes()


def test_real_runs_on_a_dask_cluster(swept, tmp_path):
    from distributed import LocalCluster
    _, out, _ = swept
    spec = parse(SPEC.replace('["flat", "smooth_mare"]', '["smooth_mare"]'))
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as cluster:
        outcome = run_sweep(spec, tmp_path / "dask",
                                       scheduler=cluster.scheduler_address)
    assert (outcome.done, outcome.failed) == (2, 0)
    rows = rows_of(tmp_path / "dask")
    assert len({r["worker"] for r in rows}) == 2
    local = {r["key"]: r["summary"] for r in rows_of(out)}
    assert {r["key"]: r["summary"] for r in rows} == {r["key"]: local[r["key"]] for r in rows}


def test_run_rejected_by_an_fmu_is_recorded_as_failed(tmp_path):
    spec = tmp_path / "bad_value.toml"
    spec.write_text(SPEC.replace('"terrain.run_in" = 0.3\n', "")
                    .replace("seed = { first = 1, last = 2 }", '"terrain.run_in" = [0.3, -1.0]')
                    .replace('["flat", "smooth_mare"]', '["flat"]'))
    done = run_cli("run", str(spec), "--out", str(tmp_path / "out"), "--workers", "2")
    assert done.returncode == 1
    rows = rows_of(tmp_path / "out")
    assert sorted(r["status"] for r in rows) == ["done", "failed"]
    failed = next(r for r in rows if r["status"] == "failed")
    assert failed["settings"] == {"terrain": {"run_in": -1.0}}
    assert not (tmp_path / "out" / failed["folder"] / "timeseries.csv").exists()
    assert "terrain rejected its parameters" in failed["error"] and "run_in" in failed["error"]
    assert failed["error"] in done.stderr


def test_unknown_fmu_parameter_is_a_clear_error(tmp_path):
    spec = tmp_path / "bad_name.toml"
    spec.write_text(SPEC + '"wheels.soil.cohesion" = [100.0, 170.0]\n')
    done = run_cli("run", str(spec), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert "'wheels.soil.cohesion': WheelSoil has no parameter 'soil.cohesion'" in done.stderr
    assert not (tmp_path / "out").exists()


def test_a_cluster_started_from_the_command_line_runs_the_sweep_bit_for_bit(swept, tmp_path):
    """Issue 25: `dask scheduler` and `dask worker --nthreads 1` as docs/experiments.md
    starts them (the worker script's interpreter spelled `python`), the sweep started
    under another spelling of the same interpreter (python3.11): the model version is the
    sources', so the workers are accepted, and the runs equal the local sweep's."""
    import os
    import signal
    import time
    _, out, _ = swept
    bin_dir = Path(sys.executable).parent
    dask = bin_dir / "dask"
    other = bin_dir / f"python{sys.version_info[0]}.{sys.version_info[1]}"
    if not dask.exists() or not other.exists():
        pytest.skip("needs the dask command and a python<major>.<minor> beside sys.executable")
    spec = tmp_path / "one.toml"
    spec.write_text(SPEC.replace('["flat", "smooth_mare"]', '["smooth_mare"]'))
    address_file = tmp_path / "scheduler.json"
    started = []
    try:
        started.append(subprocess.Popen(
            [str(dask), "scheduler", "--scheduler-file", str(address_file), "--port", "0",
             "--dashboard-address", ":0", "--host", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        deadline = time.monotonic() + 60
        while not address_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(0.5)  # the file is written whole once the scheduler listens
        address = json.loads(address_file.read_text())["address"]
        started.append(subprocess.Popen(
            [str(dask), "worker", address, "--nthreads", "1", "--nworkers", "2",
             "--dashboard-address", ":0"], cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)},   # this tree's cosim
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        done = subprocess.run([str(other), "-m", "cosim.experiment", "run", str(spec),
                               "--out", str(tmp_path / "dask"), "--scheduler", address],
                              cwd=ROOT, capture_output=True, text=True, timeout=300)
    finally:
        for process in reversed(started):
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(timeout=30)
    assert done.returncode == 0, done.stderr[-3000:]
    rows = rows_of(tmp_path / "dask")
    assert [r["status"] for r in rows] == ["done"] * 2
    local = {r["key"]: r["summary"] for r in rows_of(out)}
    assert {r["key"]: r["summary"] for r in rows} == {r["key"]: local[r["key"]] for r in rows}


@pytest.mark.parametrize("fixed, message", [
    ("length = 1e9", "the run of up to"),
    ("step = 1e-8\nlength = 0.5", "the run of up to"),
    ('speed = 0.001\nlength = 0.5', "the run of up to"),
])
def test_plan_refuses_runs_that_cannot_run(tmp_path, fixed, message):
    """Issue 25, defect 14: a run's memory was checked only when it failed."""
    spec = tmp_path / "bad.toml"
    spec.write_text(f'[experiment]\nname = "bad"\nbackend = "direct"\n[fixed]\n{fixed}\n'
                    '[factors]\nseed = [1]\n')
    done = run_cli("plan", str(spec))
    assert done.returncode == 2
    assert message in done.stderr and "run rough_mare-" in done.stderr  # names the run
    assert len(done.stderr.strip().splitlines()) == 1


def test_a_sweep_into_a_read_only_folder_is_one_line_before_any_run(tmp_path, monkeypatch,
                                                                    capsys):
    """Issue 25, defect 8: a read-only output folder (root writes anywhere, so the file
    system's refusal is what mkdir raises here) is exit 2 with one line."""
    import errno

    from cosim.experiment.__main__ import main

    mkdir = Path.mkdir

    def refused(self, *args, **kwargs):
        if not self.is_relative_to(tmp_path / "ro"):
            return mkdir(self, *args, **kwargs)
        raise PermissionError(errno.EACCES, "Permission denied", str(self))
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC.replace('name = "tiny"', 'name = "tiny"\nbackend = "direct"'))
    (tmp_path / "ro").mkdir()
    monkeypatch.setattr(Path, "mkdir", refused)
    assert main(["run", str(spec), "--out", str(tmp_path / "ro")]) == 2
    err = capsys.readouterr().err
    assert err.endswith(f"error: output folder '{tmp_path / 'ro'}' is not writable: "
                        "Permission denied\n") and "Traceback" not in err
    assert main(["run", str(spec), "--out", str(tmp_path / "ro" / "new")]) == 2
    assert capsys.readouterr().err.endswith("cannot be created: Permission denied\n")
    assert list((tmp_path / "ro").iterdir()) == []


def test_a_spec_chooses_the_runs_time_series_file(tmp_path):
    """`timeseries = "parquet"` in [experiment]: each run writes timeseries.parquet (as
    run.py --timeseries parquet), and a run without it is not counted done."""
    spec = tmp_path / "pq.toml"
    spec.write_text(SPEC.replace('name = "tiny"', 'name = "pq"\nbackend = "direct"\n'
                                 'outputs = "data"\ntimeseries = "parquet"')
                    .replace('surface = ["flat", "smooth_mare"]', 'surface = ["flat"]')
                    .replace("last = 2", "last = 1"))
    out = tmp_path / "out"
    done = run_cli("run", str(spec), "--out", str(out), "--workers", "1")
    assert done.returncode == 0, done.stderr
    (folder,) = (out / "runs").iterdir()
    assert sorted(p.name for p in folder.iterdir()) == ["summary.json", "timeseries.parquet"]
    (folder / "timeseries.parquet").unlink()
    done = run_cli("run", str(spec), "--out", str(out), "--workers", "1")
    assert done.returncode == 0 and "1 to run" in done.stderr
    assert (folder / "timeseries.parquet").is_file()


@pytest.mark.parametrize("head, message", [
    ('timeseries = "hdf5"', "timeseries 'hdf5' is unknown: valid are csv, parquet, both"),
    ('outputs = "summary"\ntimeseries = "csv"', 'which outputs = "summary" does not write'),
])
def test_a_bad_time_series_choice_is_a_spec_error(tmp_path, head, message):
    spec = tmp_path / "bad.toml"
    spec.write_text(SPEC.replace('name = "tiny"', f'name = "bad"\n{head}'))
    done = run_cli("plan", str(spec))
    assert done.returncode == 2 and message in done.stderr and done.stderr.count("\n") == 1


def test_a_sweep_with_mount_points_reports_their_p95_50_environment(tmp_path):
    """Issue 27: [experiment] mounts gives every run its environment (the key as
    cosim/run.py's with --mount), and the report the P95/50 envelope of the PSDs and
    SRSs over each group's seeds: 10^(mean + 1.645 std) of their logarithms."""
    spec = tmp_path / "env.toml"
    spec.write_text('[experiment]\nname = "env"\nbackend = "direct"\noutputs = "data"\n'
                    'mounts = ["payload=0.2,0.3"]\n[fixed]\nsurface = "rough_mare"\n'
                    'length = 1.0\nspeed = 800.0\n[factors]\nseed = [1, 2]\n')
    out = tmp_path / "out"
    done = run_cli("run", str(spec), "--out", str(out), "--workers", "2")
    assert done.returncode == 0, done.stderr
    folders = sorted((out / "runs").iterdir())
    assert all((f / "psd.csv").is_file() and (f / "mounts.csv").is_file() for f in folders)
    direct = run.main(["--surface", "rough_mare", "--length", "1", "--speed", "800",
                       "--seed", "1", "--direct", "--outputs", "data", "--quiet",
                       "--mount", "payload=0.2,0.3", "--out", str(tmp_path / "one")])
    assert direct == 0
    assert (tmp_path / "one" / "psd.csv").read_bytes() == \
        next(f for f in folders if "seed1" in f.name).joinpath("psd.csv").read_bytes()
    assert run.default_folder(run.master.Case(surface="rough_mare", length=1.0, speed=800.0,
                                              seed=1, mounts=(("payload", 0.2, 0.3),)),
                              "direct").name in {f.name for f in folders}
    report = run_cli("report", str(out))
    assert report.returncode == 0, report.stderr
    (psd_path,) = (out / "report").glob("psd_p95_50_*.csv")
    envelope = np.loadtxt(psd_path, delimiter=",", skiprows=1)
    runs = np.stack([np.loadtxt(f / "psd.csv", delimiter=",", skiprows=1) for f in folders])
    logs = np.log10(runs[:, 1:, 1:])
    np.testing.assert_allclose(np.log10(envelope[1:, 1:]),
                               logs.mean(axis=0) + 1.6449 * logs.std(axis=0, ddof=1),
                               rtol=1e-8)
    assert list((out / "report").glob("srs_p95_50_*.csv"))
    assert "Maximum predicted environment (P95/50" in (out / "report" / "summary.md").read_text()


def test_a_sweep_runs_both_rovers_and_the_report_keeps_them_apart(tmp_path):
    """``rover`` is a case field of a spec (issue 28): the spatial rover's runs go
    through cosim.systems and the report groups them apart from the planar ones."""
    spec = tmp_path / "rovers.toml"
    spec.write_text('[experiment]\nname = "rovers"\noutputs = "summary"\n[fixed]\n'
                    'length = 0.5\nspeed = 800.0\nsurface = "flat"\n"terrain.run_in" = 0.3\n'
                    '[factors]\nrover = ["planar", "spatial"]\n')
    out = tmp_path / "out"
    done = run_cli("run", str(spec), "--out", str(out))
    assert done.returncode == 0, done.stderr
    rows = rows_of(out)
    assert [r["status"] for r in rows] == ["done"] * 2
    summaries = [r["summary"] for r in rows]
    assert sorted(s["rover"] for s in summaries) == ["planar", "spatial"]
    assert sum("peak_roll_deg" in s for s in summaries) == 1
    report = run_cli("report", str(out))
    assert report.returncode == 0, report.stderr
    header, *lines = (out / "report" / "summary.csv").read_text().splitlines()
    assert "rover" in header and len(lines) == 2
