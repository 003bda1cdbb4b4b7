"""The vibration environment of a run's mount points (issue 27) as a user gets it from
``python cosim/run.py --mount NAME=X,Z [--test-level FILE]``: the files, the summary,
Parseval between the PSD and the time series, the test level's margins, one-line
errors, and the same mount record from the FMU in fmpy's simulate_fmu."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim import analysis
from cosim.build import ensure_fmu

ROOT = Path(__file__).resolve().parent.parent
RUN = [sys.executable, str(ROOT / "cosim" / "run.py")]
CASE = ["--surface", "rough_mare", "--length", "1", "--quiet"]


def run(*args):
    return subprocess.run([*RUN, *map(str, args)], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)


def read_csv(path):
    header = [name.strip('"').rsplit(" [", 1)[0]
              for name in path.read_text().splitlines()[0].split(",")]
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.fixture(scope="module")
def environment(tmp_path_factory):
    out = tmp_path_factory.mktemp("env") / "run"
    level = out.parent / "gevs.csv"
    level.write_text("frequency [Hz],level [g2/Hz]\n0.5,1e-4\n20,1e-4\n150,1e-6\n")
    # the command (the default 10 m: a window of 200 s, 197 PSD segments)
    done = run("--surface", "rough_mare", "--quiet", "--mount", "payload=0.2,0.3",
               "--mount", "camera=-0.3,0.45", "--test-level", level, "--out", out)
    assert done.returncode == 0, done.stderr
    return out, json.loads((out / "summary.json").read_text())


def test_the_run_folder_holds_the_environment(environment):
    out, summary = environment
    names = {p.name for p in out.iterdir()}
    assert {"mounts.csv", "psd.csv", "srs.csv", "psd.png", "srs.png"} <= names
    header, mounts = read_csv(out / "mounts.csv")
    assert header == ["time", "payload.az", "payload.ax", "camera.az", "camera.ax",
                      "centroid.az", "centroid.ax"]
    columns, record = read_csv(out / "timeseries.csv")
    assert mounts.shape[0] == record.shape[0]
    # the points are RoverPlanar's mount[1], mount[2], the centroid its mount[4]
    for j, name in ((1, "payload"), (2, "camera"), (4, "centroid")):
        for axis in ("az", "ax"):
            assert np.array_equal(mounts[:, header.index(f"{name}.{axis}")],
                                  record[:, columns.index(f"rover.mount[{j}].{axis}")])
    assert np.array_equal(mounts[:, header.index("centroid.az")],
                          record[:, columns.index("rover.chassis.az")])
    psd_header, psd = read_csv(out / "psd.csv")
    srs_header, srs = read_csv(out / "srs.csv")
    assert psd_header[0] == "frequency" and srs_header[0] == "natural frequency"
    assert psd_header[1:] == srs_header[1:] == header[1:]
    assert psd[1, 0] - psd[0, 0] == pytest.approx(0.5)     # the resolution
    np.testing.assert_allclose(srs[1:, 0] / srs[:-1, 0], 2 ** (1 / 12))
    assert srs[0, 0] == 1.0 and srs[-1, 0] <= 0.1 / 0.0025
    env = summary["environment"]
    assert set(env["points"]) == {"payload", "camera", "centroid"}
    assert env["points"]["camera"]["x_m"] == -0.3 and env["srs"]["q"] == 10.0
    assert env["psd"]["resolution_hz"] == 0.5 and env["psd"]["dof"] > 2 * 10


def test_parseval_holds_between_the_psd_and_the_time_series(environment):
    """Each point's GRMS (the PSD's integral) against the standard deviation of its
    accelerations over the analysis window, within 1 %."""
    out, summary = environment
    header, mounts = read_csv(out / "mounts.csv")
    start, end = summary["window_s"]
    window = (mounts[:, 0] >= start) & (mounts[:, 0] <= end)
    for j, column in enumerate(header[1:], start=1):
        name, axis = column.split(".")
        grms = summary["environment"]["points"][name][axis]["grms_g"]
        assert grms == pytest.approx(np.std(mounts[window, j]) / analysis.G0, rel=0.01), column


def test_the_test_level_margins_per_octave_band(environment):
    out, summary = environment
    level = summary["environment"]["test_level"]
    assert level["frequencies_hz"] == [0.5, 20.0, 150.0]
    margins = summary["environment"]["points"]["payload"]["az"]["test_level_margins_db"]
    assert [m["centre_hz"] for m in margins] == [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
    worst = min((m["margin_db"], m["centre_hz"])
                for point in summary["environment"]["points"].values()
                for axis in ("az", "ax") for m in point[axis]["test_level_margins_db"])
    assert (level["worst"]["margin_db"], level["worst"]["band_hz"]) == worst
    assert worst[0] > 0.0        # this level lies above the rover's environment


@pytest.mark.parametrize("args, message", [
    (["--mount", "payload=0.2"], "--mount 'payload=0.2': expected NAME=X,Z"),
    (["--mount", "centroid=0,0"], "mount name 'centroid'"),
    (["--mount", "a=0,0", "--mount", "b=0,0", "--mount", "c=0,0", "--mount", "d=0,0"],
     "4 mount points: at most 3"),
    (["--mount", "a=11,0"], "mount a: x = 11.0 m is out of range: must be in [-10, 10] m"),
    (["--set", "rover.mount[1].x=0.2"], "rover.mount[1].x is set by --mount"),
    (["--test-level", "gevs.csv"], "--test-level compares the mount points' PSDs"),
])
def test_bad_mounts_and_levels_are_one_line_and_exit_2(args, message, tmp_path):
    done = run(*CASE, *args, "--out", tmp_path / "out")
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert message in done.stderr and not (tmp_path / "out").exists()


@pytest.mark.parametrize("level, message", [
    ("1,1e-4\n", "needs at least 2 points"),
    ("1,1e-4\n0.5,1e-4\n", "increasing frequency"),
    ("1;2\n3;4\n", "each line must be frequency [Hz], level [g2/Hz]"),
])
def test_a_bad_test_level_file_is_named(level, message, tmp_path):
    path = tmp_path / "level.csv"
    path.write_text(level)
    done = run(*CASE, "--mount", "p=0,0.3", "--test-level", path, "--out", tmp_path / "out")
    assert done.returncode == 2 and message in done.stderr, done.stderr


def test_another_host_gets_the_same_mount_record():
    """fmpy.simulate_fmu runs RoverPlanar with mount points set as start values: its
    mount outputs are those of the in-process class stepped with the same inputs, and the
    point at (0, 0) is chassis.az."""
    sys.path.insert(0, str(ROOT / "tests"))
    from rover_planar_standin import make_rover
    points = {"mount[1].x": 0.2, "mount[1].z": 0.3, "mount[2].x": -0.3, "mount[2].z": 0.45}
    names = [f"mount[{j}].{a}" for j in (1, 2, 4) for a in ("ax", "az")] + ["chassis.az"]
    fmi = simulate_fmu(str(ensure_fmu("RoverPlanar")), stop_time=0.2, step_size=0.0025,
                       output_interval=0.0025, start_values={**points, "initial.z": 0.15},
                       output=names)
    local = make_rover(**points)
    rows = [[local[n] for n in names]]
    for k in range(80):   # fmpy's communication points k h, its steps their differences
        t, t_next = k * 0.0025, (k + 1) * 0.0025
        local.do_step(t, t_next - t)
        rows.append([local[n] for n in names])
    rows = np.array(rows)
    for j, name in enumerate(names):
        np.testing.assert_array_equal(fmi[name], rows[:, j], err_msg=name)
    assert np.array_equal(fmi["mount[4].az"], fmi["chassis.az"])
    assert not np.array_equal(fmi["mount[1].ax"], fmi["mount[4].ax"])


def test_a_window_shorter_than_one_psd_segment_says_so(tmp_path):
    """0.1 m at 3600 m/h: a window of 0.1 s, under the PSD's 2 s segment: the summary
    says there is no environment, and no spectra or their PNGs are written."""
    done = run("--surface", "flat", "--length", "0.1", "--speed", "3600", "--quiet",
               "--mount", "p=0,0.3", "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["environment"] == {"note": "the analysis window holds fewer samples than "
                                              "one PSD segment (2 s): no environment"}
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert "mounts.csv" in names and not names & {"psd.csv", "srs.csv", "psd.png", "srs.png"}
