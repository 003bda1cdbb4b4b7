"""The single-wheel testbed (python -m cosim.single_wheel): the issue's command on the
Ding et al. 2011 series within the errors asked for, its forces equal to the built
WheelSoil FMU's for the same states (through fmpy), the rig's steady state, its outputs
and its one-line errors."""
import csv
import json
import math
import subprocess
import sys

import pytest

from cosim.studies import single_wheel
from cosim.build import ensure_fmu
from cosim.fmi_host import FmuInstance
from cosim.studies.validation import load_series
from wheel_soil.WheelSoil import OUTPUTS

DING = ["--radius", "0.15735", "--width", "0.165", "--load", "80", "--gravity", "9.81",
        "--soil-params", "c=250,phi=31.9,kc=15600,kphi=2407400,n=1.10,K=0.011,rho=1605",
        "--slips", "0.1,0.2,0.3,0.4,0.6"]
LUGGED = ["--lugs", "30", "--lug-height", "0.010"]
SMOOTH = ["--lugs", "0"]


def command(*args):
    return subprocess.run([sys.executable, "-m", "cosim.single_wheel", *args],
                          capture_output=True, text=True, timeout=120)


#: The memory arguments of WheelSoilModel.values on virgin soil (rut, own memory).
VIRGIN = (0.0, 0.0, 0.0, 0.0)


def rmse(pairs):
    return math.sqrt(sum((a - b) ** 2 for a, b in pairs) / len(pairs))


@pytest.mark.parametrize("wheel, series", [(LUGGED, "ding2011_lugged"),
                                           (SMOOTH, "ding2011_smooth")])
def test_the_issue_command_meets_the_ding_2011_series(wheel, series):
    """Drawbar-pull RMSE at most 0.05 W and sinkage RMSE at most 3 mm on each series."""
    done = command(*DING, *wheel, "--json")
    assert done.returncode == 0, done.stderr
    results = json.loads(done.stdout)
    assert [set(r) for r in results] == [{"slip", "drawbar_pull_n", "torque_nm",
                                          "sinkage_m"}] * 5
    measured = {row["slip"]: row for row in load_series()[series]}
    dp = rmse([(r["drawbar_pull_n"], measured[r["slip"]]["drawbar_pull_n"]) for r in results])
    sinkage = rmse([(r["sinkage_m"], measured[r["slip"]]["sinkage_m"]) for r in results])
    assert dp <= 0.05 * 80.0
    assert sinkage <= 0.003
    # the model turns the data's way: more pull and deeper sinkage with slip at first
    assert results[1]["drawbar_pull_n"] > results[0]["drawbar_pull_n"] > 0.0
    assert all(b["sinkage_m"] > a["sinkage_m"] for a, b in zip(results, results[1:]))


@pytest.fixture(scope="module")
def fmu():
    return ensure_fmu("WheelSoil")


@pytest.mark.parametrize("wheel", [LUGGED, SMOOTH, ["--wheel", "semistep"]],
                         ids=["lugged", "smooth", "semistep"])
def test_the_testbed_forces_are_the_built_fmus(fmu, wheel):
    """The rig's states run through the WheelSoil FMU in fmpy, with the FMU's parameters
    set to the testbed's wheel and soil and its state slip_sinkage.slip started at the
    rig's slip: the same forces, bit for bit (outputs got after the inputs are set), and
    a step at the rig's steady state keeps the state where it is."""
    args = single_wheel.build_parser().parse_args(DING + wheel)
    model, load, speed = single_wheel.rig_from_args(args)
    names = [name for name, *_ in OUTPUTS]
    inputs = ("wheel.z", "wheel.vx", "wheel.vz", "wheel.omega", "wheel.angle",
              "ground.height", "ground.slope")
    for slip in (0.1, 0.4):
        state = single_wheel.steady_state(model, load, slip, speed, samples=8)
        instance = FmuInstance(fmu, "rig")
        try:
            # set down at the rig's axle height: the soil it presses there is the rig's
            instance.initialize({**single_wheel.fmu_parameters(model),
                                 "slip_sinkage.initial": slip, "wheel.z": state.height})
            for angle in state.angles:
                rig = single_wheel.rig_inputs(state.height, speed, state.omega, angle, slip)
                instance.set(dict(zip(inputs, rig)))
                # the FMU pressed the soil to the rig's depth as it was set down, where the
                # rig's wheel presses virgin soil: the same forces
                assert instance.get(names) == list(model.values(rig + VIRGIN)), (slip, angle)
            instance.step(0.0, 0.01)
            assert instance.get(["slip_sinkage.slip"])[0] == pytest.approx(slip, abs=0.01)
        finally:
            instance.close()


def test_the_rig_carries_the_load_free_to_sink():
    args = single_wheel.build_parser().parse_args(DING + LUGGED)
    model, load, speed = single_wheel.rig_from_args(args)
    light = single_wheel.steady_state(model, 40.0, 0.2, speed)
    heavy = single_wheel.steady_state(model, load, 0.2, speed)
    assert heavy.normal_force == pytest.approx(80.0, rel=1e-9)
    assert light.normal_force == pytest.approx(40.0, rel=1e-9)
    assert heavy.sinkage > light.sinkage > 0.0
    assert heavy.torque == pytest.approx(heavy.thrust * 0.15735, rel=0.01)  # r_c ~ R
    assert heavy.drawbar_pull == pytest.approx(heavy.thrust - heavy.compaction, rel=1e-9)
    # a smooth rim has no ripple: one angle, and its range is a point
    smooth = single_wheel.steady_state(single_wheel.rig_from_args(
        single_wheel.build_parser().parse_args(DING + SMOOTH))[0], load, 0.2, speed)
    assert smooth.angles == (0.0,) and smooth.drawbar_pull_min == smooth.drawbar_pull_max


def test_table_csv_and_plot(tmp_path):
    done = command(*DING, *LUGGED, "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "DP/W" in done.stdout and "single_wheel.png" in done.stdout
    with open(tmp_path / "single_wheel.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r["slip"]) for r in rows] == [0.1, 0.2, 0.3, 0.4, 0.6]
    assert float(rows[0]["normal_force_n"]) == pytest.approx(80.0)
    assert (tmp_path / "single_wheel.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, message", [
    (["--slips", "0.2,1.2"], "slip 1.2 is out of range"),
    (["--soil-params", "phi=abc"], "--soil-params phi = 'abc' is not a number"),
    (["--soil-params", "grip=3"], "KEY one of c, phi"),
    (["--soil-params", "c=-5"], "soil.c = -5 is out of range"),
    (["--lugs", "-2"], "vane.count = -2 is out of range"),
    (["--load", "0"], "0 N is out of range"),
    (["--interaction", "n1=9"], "slip_sinkage.n1 = 9"),
    (["--lug-height", "0.2"], "vane.height = 0.2 m is out of range"),
    (["--passes", "0"], "--passes 0 is out of range: must be in [1, 100]"),
    (["--reloading", "k0=0"], "memory.k0 = 0 Pa/m is out of range: must be > 0"),
    (["--reloading", "stiff=3"], "KEY one of k0, Au"),
])
def test_bad_values_get_one_line_and_exit_2(args, message):
    done = command(*args)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr
    assert done.stdout == ""


def test_a_load_the_soil_cannot_carry_is_exit_1():
    done = command("--lugs", "0", "--load", "1e6", "--slips", "0.2")
    assert done.returncode == 1
    assert "cannot carry load = 1e+06 N" in done.stderr
