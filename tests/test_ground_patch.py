"""The ground plane taken from where the terrain answered to the wheel
(wheel_soil.ground_patch; WheelSoil's ground.from_x and ground.x, TerrainProfile's
origin.x[i]): a Jacobi host passes the wheel the terrain's answer of the step before,
and the wheel takes that plane along its slope to its own abscissa."""
import dataclasses
import math

import numpy as np
import pytest

from cosim import master, spatial
from cosim.build import ensure_fmu
from cosim.fmi_host import FmuInstance
from cosim.studies.crosscheck import record_inputs
from terrain_profile.TerrainProfile import TerrainProfile
from wheel_soil.ground_patch import ground_at
from wheel_soil.WheelSoil import OUTPUTS, WheelSoil

OUTPUT_NAMES = [name for name, *_ in OUTPUTS]


def test_the_plane_given_at_one_abscissa_is_its_line_at_another():
    """h + tan(theta) (x - x_q), by hand: 1 mm at x_q = 1 m on a 1 in 10 slope is 1.2 mm
    2 mm further on, 0.8 mm 2 mm before; at x_q itself the height as given."""
    slope = math.atan(0.1)
    assert ground_at(0.001, slope, 1.0, 1.002) == pytest.approx(0.0012, abs=1e-15)
    assert ground_at(0.001, slope, 1.0, 0.998) == pytest.approx(0.0008, abs=1e-15)
    assert ground_at(0.001, slope, 1.0, 1.0) == 0.001
    assert ground_at(0.001, 0.0, 1.0, 7.0) == 0.001


def _terrain_answers(xs):
    """(height, slope) of the default rough mare's rim envelope at each abscissa of xs."""
    terrain = TerrainProfile(instance_name="terrain")
    terrain["surface"], terrain["seed"] = 2, 1
    terrain.exit_initialization_mode()
    answers = []
    for x in xs:
        terrain["x[1]"] = x
        terrain.do_step(0.0, 0.0025)
        answers.append((terrain["height[1]"], terrain["slope[1]"]))
        assert terrain["origin.x[1]"] == x
    return answers


def _sinkage(x, z, height, slope, ground_x, from_x):
    """sinkage [m] of a wheel at (x, z) rolling at 200 m/h on the ground given."""
    wheel = WheelSoil(instance_name="w")
    wheel["ground.from_x"] = from_x
    for name, value in {"wheel.x": x, "wheel.z": z, "wheel.vx": 0.0556,
                        "wheel.omega": 0.38, "ground.height": height,
                        "ground.slope": slope, "ground.x": ground_x}.items():
        wheel[name] = value
    wheel.exit_initialization_mode()
    return wheel["sinkage"]


def test_the_moved_plane_stands_for_the_terrains_answer_at_the_wheel():
    """A wheel 35 um past the abscissa the terrain answered at (200 m/h over 0.625 ms),
    5 mm deep in rough mare, at four places: on the moved plane its sinkage is the one on
    the terrain's own answer at its abscissa to within a third of the error of the answer
    a step behind everywhere, a fifth over all four (measured: 4e-11 to 3.6e-7 m against
    2.8e-7 to 1.9e-6 m). What remains is the slope, the step before's: the lowest vane
    tip along the normal turns with it."""
    moved_errors, behind_errors = [], []
    for x_q in (3.1, 4.3, 5.7, 7.25):
        x_w = x_q + 200.0 / 3600.0 * 0.000625
        (h_q, s_q), (h_w, s_w) = _terrain_answers((x_q, x_w))
        assert s_q != s_w and h_q != h_w
        z = ground_at(h_q, s_q, x_q, x_w) + 0.145  # the same wheel in every case
        exact = _sinkage(x_w, z, h_w, s_w, x_w, 0)
        assert exact > 0.004
        moved_errors.append(abs(_sinkage(x_w, z, h_q, s_q, x_q, 1) - exact))
        behind_errors.append(abs(_sinkage(x_w, z, h_q, s_q, x_q, 0) - exact))
    assert all(m < b / 3.0 for m, b in zip(moved_errors, behind_errors)), (
        moved_errors, behind_errors)
    assert sum(moved_errors) < sum(behind_errors) / 5.0


@pytest.fixture(scope="module")
def fmu():
    return ensure_fmu("WheelSoil")


def _outputs(fmu, parameters, inputs):
    instance = FmuInstance(fmu, "w")
    try:
        instance.enter_initialization(parameters)
        instance.set(inputs)
        instance.exit_initialization()
        for k in range(3):
            instance.step(k * 0.0025, 0.0025)
        return instance.get(OUTPUT_NAMES)
    finally:
        instance.close()


def test_the_built_fmu_moves_the_plane_only_when_asked(fmu):
    """ground.from_x 0 (the default): ground.x is not used; 1: the plane given at
    ground.x, the same numbers as its height at wheel.x given at wheel.x (the compiled
    step's and the Python step's alike: tests/test_fast_access.py)."""
    state = {"wheel.x": 1.0, "wheel.z": 0.146, "wheel.vx": 0.05, "wheel.omega": 0.4,
             "ground.height": 0.001, "ground.slope": 0.1}
    at_wheel = _outputs(fmu, {}, state)
    assert at_wheel == _outputs(fmu, {}, {**state, "ground.x": 0.7})
    assert at_wheel == _outputs(fmu, {"ground.from_x": 1}, {**state, "ground.x": 1.0})
    x_q = 0.999
    given_behind = {**state, "ground.x": x_q,
                    "ground.height": 0.001 - math.tan(0.1) * (1.0 - x_q)}
    moved = _outputs(fmu, {"ground.from_x": 1}, given_behind)
    assert moved == pytest.approx(at_wheel, rel=1e-9, abs=1e-9)
    assert _outputs(fmu, {}, given_behind) != pytest.approx(at_wheel, rel=1e-6)


@pytest.mark.parametrize("exchange", master.EXCHANGES)
def test_each_exchange_passes_the_wheel_the_abscissa_the_terrain_answered_at(exchange):
    """The inputs each wheel stepped with: the terrain's answer and its abscissa, the
    wheel's own abscissa (the terrain's query of the same step) and ground.from_x 1.
    Gauss-Seidel and feedthrough set the terrain's query before getting its answer:
    ground.x is wheel.x. Jacobi gets every output before setting any input: ground.x is
    the query of the step before."""
    case = master.Case(surface="rough_mare", speed=800.0, length=0.2, step=0.0025,
                       exchange=exchange)
    rows = record_inputs(case, stop_time=0.05)
    terrain = [values for _, values in rows["terrain"]]
    for i in master.WHEELS:
        wheel = [values for _, values in rows[f"wheel{i}"]]
        assert all(v["ground.from_x"] == 1 for v in wheel)
        assert [v["wheel.x"] for v in wheel] == [v[f"x[{i}]"] for v in terrain]
        ground_x = [v["ground.x"] for v in wheel]
        if exchange == "jacobi":
            assert ground_x[1:] == [v[f"x[{i}]"] for v in terrain[:-1]]
        else:
            assert ground_x == [v["wheel.x"] for v in wheel]
        assert len(set(ground_x)) > 10  # the wheel moves


def test_the_spatial_wheels_take_the_abscissa_of_their_own_track():
    case = master.Case(surface="rough_mare", speed=800.0, length=0.2, step=0.0025,
                       exchange="jacobi", rover="spatial")
    rows = record_inputs(case, stop_time=0.03)
    for i in spatial.WHEELS:
        track, j = spatial.side_of(i)
        query = [values[f"x[{j}]"] for _, values in rows[track]]
        ground_x = [values["ground.x"] for _, values in rows[f"wheel{i}"]]
        assert ground_x[1:] == query[:-1]


@pytest.mark.parametrize("exchange", master.EXCHANGES)
def test_the_plane_moves_only_in_the_jacobi_exchange(exchange):
    """Where the terrain answers at the wheel's abscissa the move is zero: the run is
    the same bit for bit with ground.from_x 0; in the Jacobi exchange it is not."""
    case = master.Case(surface="rough_mare", speed=800.0, length=0.2, exchange=exchange)
    moved = master.simulate(case)
    still = master.simulate(dataclasses.replace(
        case, settings={"wheels": {"ground.from_x": 0}}))
    assert np.array_equal(moved.data, still.data) == (exchange != "jacobi")
