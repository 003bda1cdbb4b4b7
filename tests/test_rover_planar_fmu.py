"""The built RoverPlanar FMU through fmpy: validation, bad input and faults, the
model's state for getFMUstate, and equality with the in-process model (the FMU state
through fmpy: tests/test_fmi_semantics.py)."""
import json
import math
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from lxml import etree

from cosim.build import ensure_fmu
from cosim.fmi_host import FmuCallError, FmuInstance
from rover_planar.linkage import Linkage
from rover_planar.multibody import PlanarRover
from rover_planar.rover_types import Drive, MassModel
from rover_planar.rover_interface import SPEED_200_M_PER_H
from rover_planar.wheel_load import SOIL_LAW_SIZE
from rover_planar_standin import StandInGround, drive, make_rover

#: The start make_rover gives the in-process rover: touching the stand-in ground.
STAND_IN_START = {"initial.z": 0.15}

WHEEL_IDS = (1, 2, 3)
SETTLED = {f"wheel[{i}].{k}": v for i in WHEEL_IDS
           for k, v in (("Fx", 0.0), ("Fz", 32.4), ("My", 0.0), ("kz", 1e5), ("cz", 1e3))}


@pytest.fixture(scope="module")
def fmu():
    return ensure_fmu("RoverPlanar")


class FmuModel:
    """The item access and do_step of the in-process class, on an FMU instance."""

    def __init__(self, fmu, name, **parameters):
        self.inst = FmuInstance(fmu, name)
        self.inst.initialize(parameters)
        self._failure = None

    def __getitem__(self, name):
        return self.inst.get([name])[0]

    def __setitem__(self, name, value):
        self.inst.set({name: value})

    def do_step(self, t, h):
        self.inst.step(t, h)
        return True

    def outputs(self):
        names = [v.name for v in self.inst.model_description.modelVariables
                 if v.causality == "output"]
        return dict(zip(names, self.inst.get(names)))


@pytest.fixture
def instance(fmu):
    model = FmuModel(fmu, "rover", **STAND_IN_START)
    yield model
    model.inst.close()


def test_fmu_validates(fmu):
    assert validate_fmu(str(fmu)) == []


def test_fmu_advertises_fmu_state(fmu):
    with zipfile.ZipFile(fmu) as z:
        cs = etree.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true"
    assert cs.get("canSerializeFMUstate") == "true"


def small_rover(native=None):
    linkage = Linkage(0.15, 0.5, 0.25, 0.25, 0.25, 0.25, 0.15)
    masses = MassModel(60.0, 2.0, 0.02, 3.0, 2.0, 1.0, 0.4, 0.0, 0.1)
    return PlanarRover(linkage, masses, Drive(2.0, 4.0, 10.0), 1.62, 1.0, 1e-3, 10, 0.0, 0.15,
                       native=native)


#: A stiff spring-damper load about the start height (15 load values, expansion point,
#: no soil law).
LOADS = [(0.0, 30.0, 0.0, 1e5, 1e3) + (0.0,) * 10 + (0.15, 0.0, 0.0, 0.0)
         + (0.0,) * SOIL_LAW_SIZE] * 3


def test_pymunk_copy_does_not_continue_the_trajectory():
    """Why PlanarRover.get_state reads the joints' accumulated impulses itself: a copy
    of the pymunk space (pickle) drops the joint solver's warm-start impulses, so the
    copy's next steps differ from the original's."""
    rover = small_rover()
    for _ in range(20):
        rover.advance(0.01, LOADS, SPEED_200_M_PER_H)
    copy = rover.space.copy()
    rover.space.step(1e-3)
    copy.step(1e-3)
    original = [tuple(b.velocity) for b in rover.space.bodies]
    assert original != [tuple(b.velocity) for b in copy.bodies]


@pytest.mark.parametrize("native", [False, None])
def test_rover_state_continues_bit_for_bit_in_another_rover(native):
    rover = small_rover(native)
    for _ in range(20):
        rover.advance(0.01, LOADS, SPEED_200_M_PER_H)
    state = json.loads(json.dumps(rover.get_state()))
    other = small_rover(native)
    other.set_state(state)
    for _ in range(20):
        a = rover.advance(0.01, LOADS, SPEED_200_M_PER_H)
        b = other.advance(0.01, LOADS, SPEED_200_M_PER_H)
        assert (a.az_mean, a.az_peak, rover._state) == (b.az_mean, b.az_peak, other._state)


@pytest.mark.parametrize("name, value, text", [
    ("wheel[2].Fz", math.nan, "input 'wheel[2].Fz' = nan is not a finite number"),
    ("wheel[1].Fx", math.inf, "input 'wheel[1].Fx' = inf is not a finite number"),
    ("wheel[3].My", -math.inf, "input 'wheel[3].My' = -inf is not a finite number"),
    ("wheel[1].kz", math.nan, "input 'wheel[1].kz' = nan is not a finite number"),
    ("wheel[2].cz", math.inf, "input 'wheel[2].cz' = inf is not a finite number"),
    ("speed_command", math.nan, "input 'speed_command' = nan is not a finite number"),
    ("wheel[3].dMy_domega", math.nan, "input 'wheel[3].dMy_domega' = nan is not a finite"),
    ("wheel[2].dFz_dvx", -math.inf, "input 'wheel[2].dFz_dvx' = -inf is not a finite"),
    ("speed_command", 3.0, "input 'speed_command' = 3 m/s is out of range"),
    ("wheel[2].floor_dz", 1e-4, "input 'wheel[2].floor_dz' = 0.0001 m is out of range"),
    ("wheel[1].yield_dz", 1e-4, "input 'wheel[1].yield_dz' = 0.0001 m is out of range"),
])
def test_bad_input_is_fmi2error_with_message(instance, name, value, text):
    instance.inst.set(SETTLED)
    instance.do_step(0.0, 0.01)
    instance[name] = value
    with pytest.raises(FmuCallError) as err:
        instance.do_step(0.01, 0.01)
    assert err.value.status == 3
    assert any(text in m for m in err.value.messages), err.value.messages


def test_negative_stiffness_and_damping_are_accepted(instance):
    """They are true derivatives of the soil force and can be negative on a steep
    downhill slope (docs/architecture.md); the wheel load stays clipped at zero."""
    instance.inst.set(SETTLED)
    instance.do_step(0.0, 0.01)
    instance.inst.set({"wheel[2].kz": -400.0, "wheel[2].cz": -30.0})
    for k in range(1, 20):
        instance.do_step(0.01 * k, 0.01)
    assert all(math.isfinite(v) for v in instance.outputs().values())


@pytest.mark.parametrize("loads, text", [
    ({"wheel[1].Fz": 1e7}, "speed"),                     # a kick far beyond any soil force
    ({"wheel[2].Fz": 500.0, "wheel[2].kz": 1e10}, "exceeds the bound"),   # unstable stiffness
])
def test_blow_up_is_discarded_and_outputs_stay_finite(instance, loads, text):
    instance.inst.set(SETTLED)
    instance.do_step(0.0, 0.01)
    before = instance.outputs()
    instance.inst.set(loads)
    with pytest.raises(FmuCallError) as err:
        for k in range(1, 100):
            instance.do_step(0.01 * k, 0.01)
            before = instance.outputs()
    assert err.value.status == 2
    assert any("blow-up" in m and text in m for m in err.value.messages), err.value.messages
    after = instance.outputs()
    assert all(math.isfinite(v) for v in after.values())
    assert after == before   # the outputs of the last valid step
    with pytest.raises(FmuCallError) as again:
        instance.do_step(1.0, 0.01)
    assert again.value.status == 3
    assert any("invalid since the blow-up" in m for m in again.value.messages)


@pytest.mark.parametrize("parameters, text", [
    ({"side.mass": 5.0}, "side mass 5.0 kg is out of range: must exceed"),
    ({"rocker.front": 0.1}, "front-middle axle spacing"),
    ({"step.internal": 0.0}, "'step.internal' = 0 s is out of range"),
    ({"gravity": math.nan}, "parameter 'gravity' = nan is not a finite number"),
])
def test_bad_parameters_are_fmi2error_with_message(fmu, parameters, text):
    inst = FmuInstance(fmu, "bad")
    try:
        with pytest.raises(FmuCallError) as err:
            inst.initialize(parameters)
        assert err.value.status == 3 and err.value.call == "exitInitializationMode"
        assert any(text in m for m in err.value.messages), err.value.messages
    finally:
        inst.close()


RUN = dict(t_end=1.0, heights=lambda t: (0.02 * math.sin(4.0 * t), 0.0, 0.01 * math.sin(3.0 * t)),
           speed=lambda t: SPEED_200_M_PER_H,
           record=("chassis.az", "chassis.az_peak", "chassis.pitch", "wheel[1].omega",
                   "motor[2].torque", "rocker.angle", "query[3].x"))


def test_fmu_equals_the_in_process_model_bit_for_bit(instance):
    ground = StandInGround(traction=50.0)
    direct = drive(make_rover(), ground, **RUN)
    through_fmi = drive(instance, ground, **RUN)
    assert through_fmi == direct


#: A host's step sequence: 5 ms steps, one of 1e-6 s, two of 5e-7 s (the compiled step
#: raises the joint solver's iterations in them as the Python step does), one of
#: 1.24e-10 s (the last step of a host that sums its time) and one of 1e-3 s between them.
ODD_STEPS = ([0.005] * 60 + [1e-6] + [0.005] * 10 + [5e-7] * 2 + [0.005] * 10
             + [1.24e-10] + [1e-3] + [0.005] * 20)


def test_fmu_equals_the_in_process_model_bit_for_bit_at_any_steps(instance):
    """The compiled step (rover_step) holds the warm start as the Python step does."""
    ground = StandInGround(traction=50.0)
    run = {k: v for k, v in RUN.items() if k != "t_end"}
    direct = drive(make_rover(), ground, None, steps=ODD_STEPS, **run)
    through_fmi = drive(instance, ground, None, steps=ODD_STEPS, **run)
    assert through_fmi == direct


def test_two_fmu_instances_are_independent(fmu):
    ground = StandInGround(traction=50.0)
    alone = drive(make_rover(), ground, **RUN)
    a = FmuModel(fmu, "a", **STAND_IN_START)
    b = FmuModel(fmu, "b", **{"gravity": 3.0, "motors.kp": 5.0})
    try:
        mine = {name: [] for name in alone}
        for k in range(100):
            t = 0.01 * k
            drive(b, ground, t_end=t + 0.01, t_start=t, speed=lambda t: -0.1)
            step = drive(a, ground, **{**RUN, "t_end": t + 0.01}, t_start=t)
            for name in alone:
                mine[name] += step[name]
        assert mine == alone
    finally:
        a.inst.close()
        b.inst.close()


def test_a_huge_communication_step_is_refused_at_once():
    """Issue 15: doStep(1e6 s) kept the rover busy for minutes (5e8 internal steps)
    before it discarded; it is an fmi2Error naming the limit, before any work."""
    import time
    inst = FmuInstance(ensure_fmu("RoverPlanar"), "huge_step")
    try:
        inst.initialize()
        start = time.perf_counter()
        with pytest.raises(FmuCallError) as err:
            inst.step(0.0, 1e6)
        assert time.perf_counter() - start < 2.0
        assert err.value.status == 3  # fmi2Error
        assert "communication step size 1e+06 s is out of range: at most 1 s" in str(err.value)
    finally:
        inst.close()


#: Three mount points (issue 27): above the front, behind and below, the fourth at the
#: centroid.
MOUNT_POINTS = {"mount[1].x": 0.45, "mount[1].z": 0.3, "mount[2].x": -0.4,
                "mount[2].z": -0.1, "mount[3].x": 0.0, "mount[3].z": 0.5}
MOUNT_OUTPUTS = tuple(f"mount[{j}].{axis}" for j in range(1, 5) for axis in ("ax", "az"))


def test_mount_points_of_the_fmu_are_the_in_process_models(fmu):
    """The FMU's compiled step (rover_step in C) gives the mount accelerations of the
    in-process model's Python step, bit for bit; the mount at the centroid is
    chassis.az; the others differ by the pitch terms."""
    ground = StandInGround(traction=50.0)
    run = {**RUN, "record": RUN["record"] + MOUNT_OUTPUTS}
    direct = drive(make_rover(**MOUNT_POINTS), ground, **run)
    model = FmuModel(fmu, "mounts", **STAND_IN_START, **MOUNT_POINTS)
    try:
        through_fmi = drive(model, ground, **run)
    finally:
        model.inst.close()
    assert through_fmi == direct
    assert direct["mount[4].az"] == direct["chassis.az"]
    front = np.array(direct["mount[1].az"]) - np.array(direct["chassis.az"])
    assert np.abs(front).max() > 1e-3 * np.abs(direct["chassis.az"]).max()


def test_a_mount_point_moves_with_the_chassis_rigidly():
    """Step means of a point's acceleration against the chassis' motion: a point ahead of
    the centre of mass by x rises with the pitch, a_z = a_Cz + x alpha (alpha = the
    change of the pitch rate over the step / h) less the centripetal x omega^2 and the
    pitch's tilt of the arm, which are small here: within 2 % of the pitch term's range."""
    from rover_planar.mounts import mount_accelerations
    rover = make_rover(**{"mount[1].x": 1.0, "mount[1].z": 0.0})
    ground = StandInGround(traction=50.0)
    h = 0.01
    states, rows = [], []
    for k in range(100):
        before = rover.rover._state[:6]
        drive(rover, ground, t_end=(k + 1) * h, t_start=k * h, h=h,
              heights=lambda t: (0.02 * math.sin(6.0 * t), 0.0, 0.0))
        after = rover.rover._state[:6]
        states.append((before, after))
        rows.append((rover["mount[1].az"], rover["chassis.az"], (after[5] - before[5]) / h))
    mount_az, centre_az, alpha = map(np.array, zip(*rows))
    assert np.abs(mount_az - centre_az - alpha).max() <= 0.02 * np.ptp(alpha)
    before, after = states[-1]
    assert [rover["mount[1].ax"], rover["mount[1].az"]] == \
        mount_accelerations(before, after, h, [(1.0, 0.0)])
