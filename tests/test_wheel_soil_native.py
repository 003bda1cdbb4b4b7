"""The compiled wheel-soil evaluation (fmus/wheel_soil/wheel_soil_core.c) against
WheelSoilModel.evaluate in Python: bit-identical results over states that take every
branch (no contact, contact, the sinkage limit, driving and braking, the slip and
travel regularisations near rest, the series form of the Janosi mobilisation at zero
slip, the vane mechanism and the soil's capacity governing the maximum thrust, a rising wheel whose damping factor goes negative, steep slopes, bulldozing on and
off, both soil sets, the slip-sinkage exponent below and beyond |s| = 1, vanes and a
smooth rim, the soil's memory: virgin soil, a rut of the wheel ahead and the wheel's own
pressing, plastic loading, elastic reloading and a wheel above the rut floor); the FMU
carries and loads it; a required but missing library is an error that names it."""
import ctypes
import dataclasses
import math
import random
import zipfile

import pytest

from cosim.build import ensure_fmu
from wheel_soil import soil_native
from wheel_soil.contact import SinkageOutOfRange, WheelSoilModel
from wheel_soil.fmi_support import load_compiled
from wheel_soil.geometry import VaneWheel
from wheel_soil.soils import SOIL_SETS
from wheel_soil.WheelSoil import GEOMETRY

#: The FMU's default wheel (chevron, mirror rows), and straight vanes in staggered rows.
WHEEL = VaneWheel(**{field: start for field, start, *_ in GEOMETRY})
STAGGERED = dataclasses.replace(WHEEL, vane_sweep=0.0, row_phase=0.2)
SMOOTH = dataclasses.replace(WHEEL, vane_count=0)


@pytest.fixture(scope="module", autouse=True)
def compiled():
    # (tests/conftest.py compiled the packages' C sources in place)
    assert load_compiled(soil_native.LIBRARY, "wheel_soil_evaluate", ctypes.c_int) is not None


def states(rng, count):
    """(z, vx, vz, omega, angle, ground height, slope, s_f, rut depth and pressure, own
    depth and travel), mostly in contact."""
    for k in range(count):
        kind = k % 6
        z = 0.15 - rng.uniform(-0.01, 0.035)           # clear of the ground .. 35 mm deep
        vx, vz = rng.uniform(-0.1, 0.1), rng.uniform(-0.08, 0.08)
        omega = rng.uniform(-1.0, 1.0)
        if kind == 1:                                   # near rest: regularised slip
            vx, omega = rng.uniform(-0.005, 0.005), rng.uniform(-0.03, 0.03)
        elif kind == 2:                                 # at rest: zero slip
            vx = vz = omega = 0.0
        elif kind == 3:                                 # rising fast: damping factor < 0
            vz = rng.uniform(0.2, 0.5)
        elif kind == 5 and k % 4 == 1:                  # centre at the ground: the limit
            z = rng.uniform(-0.02, 0.0)
        memory = k % 3                                  # virgin, a rut, own pressing
        rut = (rng.uniform(0.0, 0.03), rng.uniform(0.0, 3e4)) if memory == 1 else (0.0, 0.0)
        own = (rng.uniform(0.0, 0.03), rng.uniform(0.0, 0.05)) if memory == 2 else (0.0, 0.0)
        yield [z, vx, vz, omega, rng.uniform(-7.0, 7.0), rng.uniform(-0.01, 0.01),
               rng.uniform(-1.2, 1.2) if kind == 4 else rng.uniform(-0.3, 0.3),
               rng.uniform(0.0, 1.0), *rut, *own]


def evaluate(model, state):
    try:
        return tuple(model.evaluate(*state))
    except SinkageOutOfRange as exc:
        return str(exc)


@pytest.mark.parametrize("soil", sorted(SOIL_SETS))
@pytest.mark.parametrize("bulldozing", (False, True))
@pytest.mark.parametrize("wheel", (WHEEL, STAGGERED, SMOOTH),
                         ids=("chevron", "staggered", "smooth"))
def test_compiled_evaluation_equals_python_bit_for_bit(soil, bulldozing, wheel):
    compiled = WheelSoilModel(wheel, SOIL_SETS[soil], 5.0, 0.01, bulldozing, native=True)
    python = WheelSoilModel(wheel, SOIL_SETS[soil], 5.0, 0.01, bulldozing, native=False)
    assert compiled.native and not python.native
    rng = random.Random(7)
    seen = set()
    for state in states(rng, 3000):
        ours, reference = evaluate(compiled, state), evaluate(python, state)
        assert ours == reference, state                 # exact, not approximate
        if isinstance(reference, str):
            seen.add("sinkage limit")
        elif reference[15] <= 0.0:
            seen.add("no contact")
        elif reference[22] == 0.0:                      # NO_BREAKDOWN with a sinkage
            seen.add("above the rut floor")
            if reference[35] < 0.0 and reference[30] > 0.0:
                seen.add("the law below the floor")
        else:
            seen.add("plastic" if reference[27] == reference[15] else "reloading")
            seen.add("contact")
            if reference[17] == 0.0:
                seen.add("negative damping factor")
            if abs(reference[16]) < 1e-4:
                seen.add("zero slip")
            if abs(reference[16]) > 1.0:
                seen.add("slip beyond 1")
            if python.advance(state, reference, 0.01)[0] != state[7]:
                seen.add("state advances")
            vanes = reference[19] + reference[21]
            if vanes > 0.0:
                seen.add("soil capacity" if reference[22] < reference[20] + vanes
                         else "vane mechanism")
    # a smooth rim: the interface friction alone, below the soil's capacity
    vanes = {"vane mechanism"} | (set() if wheel.smooth else {"soil capacity"})
    assert seen == {"sinkage limit", "no contact", "contact", "negative damping factor",
                    "zero slip", "slip beyond 1", "state advances", "above the rut floor",
                    "the law below the floor", "plastic", "reloading"} | vanes


def test_the_sinkage_limit_message_is_the_same():
    state = [-0.001, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    messages = []
    for native in (True, False):
        with pytest.raises(SinkageOutOfRange) as info:
            model = WheelSoilModel(WHEEL, SOIL_SETS["lrv_medium"], 5.0, 0.01, native=native)
            model.evaluate(*state)
        messages.append(str(info.value))
    assert messages[0] == messages[1] and "reaches the wheel radius" in messages[0]


def test_the_fmu_carries_the_compiled_evaluation_and_it_loads(tmp_path):
    with zipfile.ZipFile(ensure_fmu("WheelSoil")) as fmu:
        library = fmu.extract("resources/wheel_soil/wheel_soil_core.so", tmp_path)
        assert "resources/wheel_soil/wheel_soil_core.c" in fmu.namelist()
    assert ctypes.CDLL(library).wheel_soil_evaluate is not None


def test_requiring_a_missing_library_is_an_error_naming_it(monkeypatch):
    monkeypatch.setattr(soil_native, "LIBRARY", soil_native.LIBRARY.with_name("missing.so"))
    assert not WheelSoilModel(WHEEL, SOIL_SETS["lrv_medium"], 5.0, 0.01).native
    with pytest.raises(ValueError, match="missing.so cannot be loaded.*python -m cosim.build"):
        WheelSoilModel(WHEEL, SOIL_SETS["lrv_medium"], 5.0, 0.01, native=True)


def test_python_modulo_of_the_vane_offset_is_kept():
    """The vane offset wraps with Python's float modulo (sign of the divisor), also for
    negative angles; a C fmod would give a different contact radius there."""
    compiled = WheelSoilModel(WHEEL, SOIL_SETS["lrv_medium"], 5.0, 0.01, native=True)
    python = WheelSoilModel(WHEEL, SOIL_SETS["lrv_medium"], 5.0, 0.01, native=False)
    for angle in (-math.pi, -0.3, -1e-12, 0.0, 1e-12, 2.0 * math.pi / 12.0, 50.0):
        state = [0.142, 0.05, 0.0, 0.4, angle, 0.0, 0.05]
        assert evaluate(compiled, state) == evaluate(python, state)


@pytest.mark.parametrize("native", (True, False))
def test_values_are_the_fields_of_evaluate(native):
    """WheelSoilModel.values, the FMU's per-step call, gives a plain tuple of evaluate's
    fields, compiled or not, and the same error at the sinkage limit."""
    model = WheelSoilModel(WHEEL, SOIL_SETS["lrv_medium"], 5.0, 0.01, native=native)
    for state in states(random.Random(3), 60):
        try:
            values = model.values(tuple(state))
        except SinkageOutOfRange as exc:
            values = str(exc)
        else:
            assert isinstance(values, tuple) and len(values) == soil_native.OUT_SIZE
            values = tuple(values)
        assert values == evaluate(model, state)


def test_the_compiled_sizes_are_the_models():
    """The C twin's buffers (soil_native.OUT_SIZE, STATE_SIZE) hold exactly the model's
    results and state (contact.RESULTS, contact.STATE: evaluate's arguments)."""
    import inspect
    from wheel_soil import contact
    assert soil_native.OUT_SIZE == contact.RESULTS == len(contact.ContactForces._fields)
    assert soil_native.STATE_SIZE == len(contact.STATE)
    parameters = list(inspect.signature(WheelSoilModel.evaluate).parameters)[1:]
    assert tuple(parameters) == contact.STATE
