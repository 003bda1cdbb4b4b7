"""The compiled internal-step loop of RoverPlanar (fmus/rover_planar/rover_substeps.c)
against its Python twin (PlanarRover._python_substeps): bit-identical results on the
branches of the loop (contact and lift-off, saturated and unsaturated motors, a
one-sided differential) and in the coupled co-simulation; the FMU carries and loads it;
a required but missing library is an error that names it."""
import ctypes
import zipfile

import numpy as np
import pytest

from cosim import master
from cosim.build import ensure_fmu
from rover_planar import multibody, rover_native, rover_types
from rover_planar.fmi_support import load_compiled
from rover_planar_standin import StandInGround, drive, make_rover

RECORD = ("chassis.x", "chassis.z", "chassis.vx", "chassis.pitch", "chassis.az",
          "chassis.az_peak", "rocker.angle", "bogie.angle", "wheel[1].omega",
          "wheel[2].z", "wheel[3].vx", "motor[1].torque", "motor[2].torque",
          "motor[3].torque")


@pytest.fixture(scope="module", autouse=True)
def compiled():
    # (tests/conftest.py compiled the packages' C sources in place)
    assert load_compiled(rover_native.LIBRARY, "rover_substeps", None) is not None


@pytest.fixture
def python_only(monkeypatch):
    """PlanarRover falls back to the Python loop (as where the library cannot load)."""
    monkeypatch.setattr(rover_native, "LIBRARY", rover_native.LIBRARY.with_name("missing.so"))


def bumpy(t):
    """Ground heights under the three wheels [m]: 60 mm steps that the wheels drop off
    and hit again (lift-off and impact)."""
    return tuple(0.06 * (int(4.0 * t + phase) % 2) for phase in (0.0, 0.5, 0.25))


def run(monkeypatch_python, unload=0.0, mobilisation=(), **parameters):
    model = make_rover(**parameters)
    assert model.rover.native is (not monkeypatch_python)
    ground = StandInGround(stiffness=2.0e4, damping=200.0, traction=300.0, unload=unload,
                           mobilisation=mobilisation)
    return drive(model, ground, 3.0, heights=bumpy, speed=lambda t: 0.2 * (t > 0.5),
                 record=RECORD)


CASES = {
    "default": {},
    "saturating motors, one-sided differential": {"motors.torque_max": 0.5,
                                                  "differential.ratio": 0.5},
    "spin control, fine internal step": {"speed_control.mode": 0, "step.internal": 5e-4},
    "a soil that unloads stiffly (two-slope load)": {"unload": 1.0e6},
    "a thrust that mobilises with the slip": {"mobilisation": (2.0, 5.0, 2.0, 0.5)},
}


@pytest.mark.parametrize("name", CASES)
def test_compiled_loop_equals_python_loop_bit_for_bit(name, monkeypatch):
    compiled_run = run(False, **CASES[name])
    monkeypatch.setattr(rover_native, "LIBRARY", rover_native.LIBRARY.with_name("missing.so"))
    python_run = run(True, **CASES[name])
    fz = np.array([compiled_run[f"wheel[{i}].Fz"] for i in (1, 2, 3)])
    assert (fz == 0.0).any() and (fz > 0.0).any()          # lift-off and contact both ran
    for key in compiled_run:
        assert compiled_run[key] == python_run[key], key     # exact, not approximate


def test_saturation_branch_is_exercised():
    model = make_rover(**{"motors.torque_max": 0.5})
    result = drive(model, StandInGround(traction=300.0), 1.0, speed=lambda t: 0.2,
                   record=("motor[1].torque",))
    assert max(abs(v) for v in result["motor[1].torque"]) == pytest.approx(0.5)


def test_coupled_co_simulation_is_bit_identical_with_either_loop(monkeypatch):
    case = master.Case(surface="rough_mare", length=0.3)
    compiled_result = master.simulate(case, master.DirectBackend())
    monkeypatch.setattr(rover_native, "LIBRARY", rover_native.LIBRARY.with_name("missing.so"))
    python_result = master.simulate(case, master.DirectBackend())
    assert np.array_equal(compiled_result.data, python_result.data)


def test_the_fmu_carries_the_compiled_loop_and_it_loads(tmp_path):
    with zipfile.ZipFile(ensure_fmu("RoverPlanar")) as fmu:
        library = fmu.extract("resources/rover_planar/rover_substeps.so", tmp_path)
        assert "resources/rover_planar/rover_substeps.c" in fmu.namelist()
    assert ctypes.CDLL(library).rover_substeps is not None
    assert load_compiled(tmp_path / "missing.so", "rover_substeps", None) is None


def test_requiring_a_missing_library_is_an_error_naming_it(monkeypatch, python_only):
    model = make_rover()            # native=None: falls back silently
    assert not model.rover.native
    rover = model.rover
    with pytest.raises(ValueError, match="missing.so cannot be loaded.*python -m cosim.build"):
        multibody.PlanarRover(rover.linkage, rover.masses, rover_types.Drive(50.0, 250.0, 10.0),
                              1.62, 1.0, 2e-3, 10, 0.0, 0.15, native=True)


def test_compiled_bound_figures_equal_the_python_ones():
    """Largest speed, spin rate and joint gap, which the blow-up bounds are checked on
    (math.hypot and C's hypot may round differently in the last bit)."""
    model = make_rover(**{"differential.ratio": 0.5})
    drive(model, StandInGround(traction=300.0), 1.0, heights=bumpy, speed=lambda t: 0.2)
    rover = model.rover
    assert rover.native
    compiled_figures = list(rover._native._out[42:45])
    assert compiled_figures == pytest.approx(rover.bound_figures(rover._state), rel=1e-14)
    assert min(compiled_figures) > 0.0
