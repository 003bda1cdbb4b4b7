"""The spatial system through the built FMUs (cosim/spatial.py, issue 28): on two
identical tracks the spatial rover's RMS centroid acceleration, mean speed and sinkage
are within 10 % of the planar rover's, and it does not roll; over the one-sided obstacle
it rolls and the summary says by how much and what tip-over margin was left; the
command line's spatial errors are one line and exit 2."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from cosim import master, spatial, systems

ROOT = Path(__file__).resolve().parent.parent


def run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "cosim/run.py", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def identical_tracks(tmp_path_factory):
    """(spatial summary, planar summary) of rough mare at 200 m/h, 2 m, both of the
    spatial rover's tracks the planar rover's profile."""
    out = tmp_path_factory.mktemp("identical")
    spatial_run = run("--rover", "spatial", "--surface", "rough_mare", "--length", 2,
                      "--set", "terrain_right.track.side=1", "--outputs", "data",
                      "--mount", "payload=0.2,0.1,0.3", "--out", out / "spatial")
    planar_run = run("--surface", "rough_mare", "--length", 2, "--outputs", "summary",
                     "--out", out / "planar")
    assert spatial_run.returncode == 0, spatial_run.stderr
    assert planar_run.returncode == 0, planar_run.stderr
    return (json.loads((out / "spatial" / "summary.json").read_text()),
            json.loads((out / "planar" / "summary.json").read_text()), out / "spatial")


@pytest.mark.parametrize("figure", ["rms_az_g", "mean_speed_m_per_h", "max_sinkage_m"])
def test_on_two_identical_tracks_the_spatial_rover_is_the_planar_one(identical_tracks, figure):
    spatial_figures, planar_figures, _ = identical_tracks
    assert spatial_figures[figure] == pytest.approx(planar_figures[figure], rel=0.10)


def test_on_two_identical_tracks_it_neither_rolls_nor_slips_sideways(identical_tracks):
    figures, _, folder = identical_tracks
    assert figures["rover"] == "spatial"
    assert figures["peak_roll_deg"] < 1e-9
    with open(folder / "timeseries.csv") as f:
        header = next(csv.reader(f))
        rows = [list(map(float, row)) for row in csv.reader(f)]
    names = [h.split(" [")[0] for h in header]
    assert names == spatial.record_columns()
    assert '"rover.chassis.roll [rad]"' in ",".join(f'"{h}"' for h in header)
    assert '"terrain.height[6] [m]"' in ",".join(f'"{h}"' for h in header)
    for i in spatial.WHEELS:
        lateral = [row[names.index(f"wheel{i}.force.y")] for row in rows]
        assert max(map(abs, lateral)) < 1e-6
        # the record's force is the soil's, not another coupling value beside it
        assert any(row[names.index(f"wheel{i}.force.z")] > 10.0 for row in rows)


def test_the_one_sided_obstacle_rolls_the_rover_and_leaves_a_margin(tmp_path):
    """The obstacle under the left wheels only (150 mm, 40 deg ramps): the left side
    rises, the rover rolls right side down, and the tip-over margin drops below the level
    one (atan((b / 2) / h) = 48 deg at rest)."""
    proc = run("--rover", "spatial", "--surface", "obstacle_one_side", "--length", 1.5,
               "--outputs", "data", "--out", tmp_path / "one")
    assert proc.returncode == 0, proc.stderr
    assert "spatial rover: peak roll" in proc.stdout
    figures = json.loads((tmp_path / "one" / "summary.json").read_text())
    assert 1.0 < figures["peak_roll_deg"] < 15.0
    assert figures["min_tipover_margin_deg"] < 47.0
    assert "--rover spatial" in figures["rerun"]
    assert set(figures["fmus"]) == {"RoverSpatial", "TerrainProfile", "WheelSoil"}


@pytest.mark.parametrize("args, message", [
    (["--mount", "payload=0.2,0.3,0.1,0.4"], "expected NAME=X,Z"),
    (["--mount", "payload=0.2,11,0.1"], "mount payload: y = 11.0 m is out of range"),
    (["--set", "wheel7.soil.c=100"], "unknown instance 'wheel7'"),
    (["--set", "terrain_right.track.width=-1"], "terrain_right"),
])
def test_spatial_errors_are_one_line_and_exit_2(args, message, tmp_path):
    proc = run("--rover", "spatial", "--length", 1, *args, "--out", tmp_path / "bad")
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_the_spatial_parameters_put_the_case_on_both_tracks():
    case = master.Case(surface="landing_area", seed=4, rover="spatial",
                       settings={"terrain": {"resolution": 0.02}, "wheels": {"soil.c": 50.0},
                                 "wheel5": {"soil.c": 80.0}})
    params = systems.parameters(case, master.soil_codes())
    with pytest.raises(ValueError, match="cosim.systems.parameters"):
        case.parameters(master.soil_codes())  # the planar system's, not this case's
    assert params["terrain"]["track.side"] == 1 and params["terrain_right"]["track.side"] == 2
    assert params["terrain_right"]["resolution"] == 0.02 and params["terrain_right"]["seed"] == 4
    assert [params[f"wheel{i}"]["soil.c"] for i in spatial.WHEELS] == [50.0] * 4 + [80.0, 50.0]
    assert set(params) == set(spatial.INSTANCES)


def test_a_cross_slope_rolls_the_rover_and_takes_its_angle_off_the_tipover_margin(tmp_path):
    """Flat ground sloping 15 deg across (TerrainProfile's track.cross_slope): the rover
    rolls by the slope (within 1.5 deg: the downhill wheels sink deeper) and its
    tip-over margin, 48.3 deg on level ground, drops by about the slope (within 3 deg:
    the contact points are taken below the wheel centres, not along the slope's normal)."""
    proc = run("--rover", "spatial", "--surface", "flat", "--length", 2,
               "--set", "terrain.track.cross_slope=0.2618", "--outputs", "summary",
               "--out", tmp_path / "cross")
    assert proc.returncode == 0, proc.stderr
    figures = json.loads((tmp_path / "cross" / "summary.json").read_text())
    assert figures["peak_roll_deg"] == pytest.approx(15.0, abs=1.5)
    assert figures["min_tipover_margin_deg"] == pytest.approx(48.3 - 15.0, abs=3.0)


def test_the_spatial_rovers_mount_points_have_three_axes(identical_tracks):
    """Issue 27's environment at the spatial rover's mount points (--mount NAME=X,Y,Z):
    mounts.csv, psd.csv and srs.csv with each point's az, ax and ay, and the summary's
    GRMS per axis; a point at y = 0.1 m beside the centre line on tracks that do not roll
    the rover has a lateral acceleration of its own only through the yaw."""
    figures, _, folder = identical_tracks
    for name in ("mounts.csv", "psd.csv", "srs.csv"):
        header = (folder / name).read_text().splitlines()[0]
        assert all(f'"{point}.{axis} ' in header for point in ("payload", "centroid")
                   for axis in ("az", "ax", "ay")), (name, header)
    points = figures["environment"]["points"]
    assert (points["payload"]["x_m"], points["payload"]["y_m"], points["payload"]["z_m"]) == \
        (0.2, 0.1, 0.3)
    for axis in ("az", "ax", "ay"):
        assert points["centroid"][axis]["grms_g"] >= 0.0
    assert points["centroid"]["ay"]["grms_g"] < 0.1 * points["centroid"]["az"]["grms_g"]


def test_a_planar_mount_point_has_no_y(tmp_path):
    proc = run("--mount", "payload=0.2,0.1,0.3", "--length", 1, "--out", tmp_path / "bad")
    assert proc.returncode == 2
    assert "the planar rover's points are x, z" in proc.stderr
