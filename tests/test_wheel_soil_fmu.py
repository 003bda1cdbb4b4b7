"""The built WheelSoil FMU through fmpy: bad input gives fmi2Error naming the value, a
wheel lowered under a fixed load settles at the Bekker sinkage without the soil's memory
and rests on the soil it pressed with it, soil sets, and the FMU agrees with the
in-process model."""
import dataclasses
import math
import zipfile

import pytest
from lxml import etree

from cosim.build import ensure_fmu
from cosim.fmi_host import FmuCallError, FmuInstance
from wheel_soil.bekker import static_sinkage
from wheel_soil.contact import ContactForces
from wheel_soil.geometry import VaneWheel, contact_radius
from wheel_soil.interaction import DING_2011, before
from wheel_soil.interaction import PARAMETER_NAMES as INTERACTION_NAMES
from wheel_soil.soils import SOIL_SETS
from wheel_soil.WheelSoil import GEOMETRY, OUTPUTS, WheelSoil

FMI_ERROR, FMI_DISCARD = 3, 2
OUTPUT_NAMES = [name for name, *_ in OUTPUTS]
WHEEL = VaneWheel(**{field: start for field, start, *_ in GEOMETRY})


def test_outputs_are_written_in_the_order_of_the_model_fields():
    assert tuple(field for _, field, *_ in OUTPUTS) == ContactForces._fields


@pytest.fixture(scope="module")
def fmu():
    return ensure_fmu("WheelSoil")


@pytest.fixture
def wheel(fmu):
    instance = FmuInstance(fmu, "wheel1")
    yield instance
    instance.close()


@pytest.mark.parametrize("name, value, message", [
    ("wheel.diameter", 0.0, "wheel.diameter = 0 m is out of range: must be > 0"),
    ("wheel.diameter", -0.3, "'wheel.diameter' = -0.3 m is out of range: valid range is [0, inf] m"),
    ("vane.count", 250, "vane.count = 250 is out of range: 250 vanes"),
    ("soil.kc", -1400.0, "'soil.kc' = -1400 Pa is out of range"),
    ("soil.c", -1.0, "'soil.c' = -1 Pa is out of range"),
    ("soil.K", 0.0, "soil.K = 0 is out of range: must be > 0 m"),
    ("soil.gamma", -2470.0, "'soil.gamma' = -2470 N/m3 is out of range"),
    ("soil.phi", math.nan, "'soil.phi' = nan is not a finite number"),
    ("soil.kphi", math.inf, "'soil.kphi' = inf is not a finite number"),
    ("soil.delta", 0.7, "soil.delta = 0.7 is out of range"),
    ("vane.angle", -1.2, "vane.angle = -1.2 rad"),
    ("contact.damping", -5.0, "'contact.damping' = -5 s/m is out of range"),
    ("slip_v_min", 0.0, "slip_v_min = 0 m/s is out of range: must be > 0"),
    ("soil.set", 5, "'soil.set' = 5 is out of range: valid range is [0, 1]"),
    ("vane.count", -1, "'vane.count' = -1 is out of range"),
    ("interface.K", 0.0, "interface.K = 0 m is out of range: must be > 0"),
    ("slip_sinkage.n0_shift", -1.5, "slip_sinkage.n0_shift = -1.5 is out of range"),
    ("slip_sinkage.n1", 5.0, "slip_sinkage.n1 = 5 with slip_sinkage.n1_lug"),
    ("memory.k0", 0.0, "memory.k0 = 0 Pa/m is out of range: must be > 0"),
    ("track.spacing", 0.0, "track.spacing = 0 m is out of range: must be > 0"),
    ("track.window", 0.001, "track.window = 0.001 m is out of range: must be >= 2"),
    ("memory.enabled", 2, "'memory.enabled' = 2 is out of range"),
    ("ground.from_x", 2, "'ground.from_x' = 2 is out of range"),
])
def test_bad_parameter_is_fmi2error_naming_the_value(wheel, name, value, message):
    with pytest.raises(FmuCallError) as error:
        wheel.initialize({name: value})
    assert error.value.status == FMI_ERROR
    assert error.value.call == "exitInitializationMode"
    assert any(message in m for m in error.value.messages), error.value.messages


@pytest.mark.parametrize("name, value", [
    ("wheel.z", math.nan), ("wheel.vx", math.inf), ("wheel.omega", -math.inf),
    ("wheel.angle", math.nan), ("ground.height", math.inf), ("ground.slope", math.nan),
    ("wheel.x", math.nan), ("wheel.vz", math.nan)])
def test_nan_or_infinite_input_is_fmi2error_naming_it(wheel, name, value):
    wheel.initialize()
    wheel.set({name: value})
    with pytest.raises(FmuCallError) as error:
        wheel.step(0.0, 0.01)
    assert error.value.status == FMI_ERROR
    assert any(f"'{name}' = {value}" in m for m in error.value.messages), error.value.messages


def test_vertical_slope_is_fmi2error(wheel):
    wheel.initialize()
    wheel.set({"ground.slope": 2.0})
    with pytest.raises(FmuCallError) as error:
        wheel.step(0.0, 0.01)
    assert error.value.status == FMI_ERROR
    assert any("'ground.slope' = 2 rad is out of range" in m for m in error.value.messages)


def test_wheel_centre_at_the_ground_is_discarded(wheel):
    wheel.initialize()
    wheel.set({"wheel.z": -0.001})
    with pytest.raises(FmuCallError) as error:
        wheel.step(0.0, 0.01)
    assert error.value.status == FMI_DISCARD
    assert any("reaches the wheel radius" in m for m in error.value.messages)


def lower_under_load(wheel, parameters, steps=5000):
    """A 20 kg load share (32.4 N in lunar gravity) set down with the vane tip touching
    level ground, no spin: symplectic Euler on the FMU's force, 1 ms steps. Returns the
    final (sinkage, force.z, vz) and the deepest sinkage reached."""
    mass, gravity, h = 20.0, 1.62, 1e-3
    wheel.initialize(parameters)
    z, vz = 0.15, 0.0
    refs = wheel.refs(["wheel.z", "wheel.vz"])
    force_ref, sinkage_ref = wheel.refs(["force.z", "sinkage"])
    deepest = 0.0
    for k in range(steps):
        wheel.set_real(refs, [z, vz])
        wheel.step(k * h, h)
        force, sinkage = wheel.get_real([force_ref, sinkage_ref])
        deepest = max(deepest, sinkage)
        vz += h * (force / mass - gravity)
        z += h * vz
    return sinkage, force, vz, deepest


def test_wheel_lowered_without_memory_settles_at_the_bekker_sinkage(wheel):
    """memory.enabled = 0, the former model: at rest the slip is 0 and the sinkage is
    Bekker's with the zero-slip exponent n + dn0 (the soil unloads along its loading
    curve, so the bounce dies out where that curve carries the load)."""
    sinkage, _, vz, _ = lower_under_load(wheel, {"memory.enabled": 0})
    soil = SOIL_SETS["lrv_medium"]
    assert static_sinkage(32.4, soil, 0.1225, 0.30) == pytest.approx(9.1217e-3, rel=2e-4)
    at_rest = dataclasses.replace(soil, n=soil.n + DING_2011.n0_shift)
    assert sinkage == pytest.approx(static_sinkage(32.4, at_rest, 0.1225, 0.30), rel=1e-4)
    assert abs(vz) < 1e-5


def test_wheel_lowered_onto_soil_with_memory_rests_on_what_it_pressed(wheel):
    """The soil remembers (the default): the wheel overshoots the Bekker sinkage as it is
    set down, presses the soil plastically to its deepest point, and comes to rest on the
    stiff reloading line just above it (0.07 mm of elastic range), carrying the load
    there: deeper than Bekker's static sinkage, and within the elastic range of the
    deepest."""
    sinkage, force, vz, deepest = lower_under_load(wheel, {})
    soil = SOIL_SETS["lrv_medium"]
    bekker = static_sinkage(32.4, dataclasses.replace(soil, n=soil.n + DING_2011.n0_shift),
                            0.1225, 0.30)
    assert force == pytest.approx(32.4, rel=1e-3) and abs(vz) < 1e-4
    assert deepest > 1.2 * bekker
    assert deepest - 1e-4 < sinkage <= deepest


def test_soil_set_and_individual_overrides():
    model = WheelSoil(instance_name="w")
    model["soil.set"] = 1
    model["soil.K"] = 0.01
    name, soil = model.soil()
    sand = SOIL_SETS["dry_sand_lll"]
    assert name == "dry_sand_lll"
    assert soil.K == 0.01
    assert (soil.n, soil.kphi, soil.c, soil.phi) == (sand.n, sand.kphi, sand.c, sand.phi)
    default = WheelSoil(instance_name="d")
    assert default.soil() == ("lrv_medium", SOIL_SETS["lrv_medium"])


def test_fmu_and_in_process_model_agree_on_both_soil_sets(fmu):
    state = {"wheel.z": 0.142, "wheel.vx": 0.05, "wheel.vz": -0.01, "wheel.omega": 0.42,
             "wheel.angle": 0.11, "ground.height": 0.001, "ground.slope": 0.08}
    for code in (0, 1):
        local = WheelSoil(instance_name="local")
        local["soil.set"] = code
        for key, value in state.items():
            local[key] = value
        local.exit_initialization_mode()
        assert local.do_step(0.0, 0.01)
        instance = FmuInstance(fmu, f"fmi{code}")
        try:
            instance.enter_initialization({"soil.set": code})
            instance.set(state)
            instance.exit_initialization()
            instance.step(0.0, 0.01)
            remote = instance.get(OUTPUT_NAMES)
        finally:
            instance.close()
        assert remote == [local[name] for name in OUTPUT_NAMES]
        assert local["force.z"] > 0.0 and local["stiffness"] > 0.0


def test_bulldozing_is_off_by_default_and_reports_what_is_applied(fmu):
    """Default: left out (Apostolopoulos' z/D < 0.06; readme "Bulldozing"), and the
    output is the applied value, 0. Switched on, the driven wheel at its static sinkage
    (z/D = 0.030) gets Bekker's 24.6 N and that much less drawbar pull."""
    with zipfile.ZipFile(fmu) as z:
        md = etree.fromstring(z.read("modelDescription.xml"))
    start = md.find("ModelVariables/ScalarVariable[@name='bulldozing.enabled']/Integer")
    assert start.get("start") == "0"
    sinkage = static_sinkage(32.4, SOIL_SETS["lrv_medium"], 0.1225, 0.30)
    assert sinkage / 0.30 == pytest.approx(0.030, abs=5e-4)
    state = {"wheel.z": 0.15 - sinkage, "wheel.vx": 200 / 3600, "wheel.omega": 0.45}
    outputs = {}
    for enabled in (None, 1):
        local = WheelSoil(instance_name="w")
        if enabled is not None:
            local["bulldozing.enabled"] = enabled
        for key, value in state.items():
            local[key] = value
        local.exit_initialization_mode()
        outputs[enabled] = {k: local[k] for k in ("resistance.bulldozing", "drawbar_pull")}
    assert outputs[None]["resistance.bulldozing"] == 0.0
    assert outputs[1]["resistance.bulldozing"] == pytest.approx(24.6, abs=0.05)
    assert outputs[None]["drawbar_pull"] - outputs[1]["drawbar_pull"] == pytest.approx(
        outputs[1]["resistance.bulldozing"], rel=1e-12)


def test_thrust_stays_within_the_soil_capacity_at_every_slip(fmu):
    """Issue 14: at W = 32.7 N on lrv_medium, 200 m/h, the mobilised thrust stays at or
    below 0.85 W and the drawbar pull below 0.8 W at every slip up to 0.8 and every
    rotation angle over a vane pitch (before the load was counted once over the vanes,
    the thrust reached 0.95 W at high slip and its maximum 1.43 W). Without the
    calibrated laws (interaction.before) and without the soil's memory, so that the
    normal force at the Bekker sinkage is the load at every slip and angle (with the
    memory, an angle whose tip circle is shallower than the one before would unload)."""
    load, speed, pitch = 32.7, 200.0 / 3600.0, 2.0 * math.pi / 12
    sinkage = static_sinkage(load, SOIL_SETS["lrv_medium"], 0.1225, 0.30)
    instance = FmuInstance(fmu, "bound")
    try:
        laws = before(SOIL_SETS["lrv_medium"])
        instance.initialize({"contact.damping": 0.0,   # steady state: no sinkage rate
                             "memory.enabled": 0,
                             **{INTERACTION_NAMES[f]: getattr(laws, f) for f in laws._fields}})
        time = 0.0
        for slip in [0.05 * k for k in range(17)]:
            for k in range(24):
                angle = k * pitch / 24
                radius = contact_radius(WHEEL, angle, 0.0)[0]
                instance.set({"wheel.z": radius - sinkage, "wheel.vx": speed,
                              "wheel.omega": speed / (radius * (1.0 - slip)),
                              "wheel.angle": angle})
                instance.step(time, 0.01)
                time += 0.01
                normal, thrust, pull = instance.get(["normal_force", "thrust",
                                                     "drawbar_pull"])
                assert normal == pytest.approx(load, rel=1e-9)
                assert thrust <= 0.85 * load, (slip, angle)
                assert pull < 0.8 * load, (slip, angle)
    finally:
        instance.close()
