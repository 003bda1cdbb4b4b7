"""The TerrainProfile FMU, in process and as a built FMU under fmpy."""
import math
import re
from ctypes import byref

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, defaultCallbacks, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2True)
from fmpy.logging import addLoggerProxy

from cosim.build import ensure_fmu
from terrain_profile.fmi_support import FmuError
from terrain_profile.profile import build_profile
from terrain_profile.rim_envelope import rim_contact
from terrain_profile.TerrainProfile import TerrainProfile

HEIGHTS = [f"height[{i}]" for i in (1, 2, 3)]
SLOPES = [f"slope[{i}]" for i in (1, 2, 3)]
XS = [f"x[{i}]" for i in (1, 2, 3)]


# -- in process ---------------------------------------------------------------------
def _model(**parameters):
    model = TerrainProfile(instance_name="terrain")
    for name, value in parameters.items():
        model[name] = value
    return model


def test_in_process_outputs_are_the_profile_queries():
    model = _model(surface=3, seed=5, **{"wheel.radius": 0.0})
    model.exit_initialization_mode()
    profile = build_profile(3, 5)
    assert model["rms"] == profile.rms
    for k, x in enumerate((1.5, 4.25, 9.0)):
        model[XS[k]] = x
    model.do_step(0.0, 0.01)
    for k, x in enumerate((1.5, 4.25, 9.0)):
        h, s, _ = profile.query(x)
        assert (model[HEIGHTS[k]], model[SLOPES[k]]) == (h, s)
    assert model.log_queue == []


def test_in_process_outputs_are_the_rim_contact_planes_by_default():
    model = _model(surface=3, seed=5)
    model.exit_initialization_mode()
    xs = (1.5, 4.25, 9.0)
    for k, x in enumerate(xs):
        model[XS[k]] = x
    model.do_step(0.0, 0.01)
    heights, slopes, _ = rim_contact(build_profile(3, 5), xs, 0.15)
    assert [model[n] for n in HEIGHTS] == heights.tolist()
    assert [model[n] for n in SLOPES] == slopes.tolist()
    assert [model[n] for n in HEIGHTS] != [build_profile(3, 5).query(x)[0] for x in xs]


def test_in_process_query_outside_logs_one_message_per_wheel_and_end():
    model = _model(surface=2, seed=1)
    model.exit_initialization_mode()
    model["x[2]"] = -0.4
    model["x[3]"] = 13.0
    model.do_step(0.0, 0.01)
    model["x[2]"] = -0.5
    model.do_step(0.01, 0.01)
    messages = [m.msg for m in model.log_queue]
    assert len(messages) == 2
    assert "x[2] = -0.4 m is outside the profile [0, 12] m (before the start)" in messages[0]
    assert "x[3] = 13 m is outside the profile [0, 12] m (beyond the end)" in messages[1]
    assert [model[n] for n in HEIGHTS[1:] + SLOPES[1:]] == [0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("parameters, message", [
    ({"surface": 9}, r"'surface' = 9 is out of range: valid range is \[0, 6\]"),
    ({"length": 0.0}, r"profile length 0 m is out of range: must be in \(0, 100000\] m"),
    ({"resolution": float("inf")}, "'resolution' = inf is not a finite number"),
])
def test_in_process_bad_parameter_raises_fmu_error(parameters, message):
    with pytest.raises(FmuError, match=message):
        _model(**parameters).exit_initialization_mode()


# -- built FMU under fmpy -------------------------------------------------------------
@pytest.fixture(scope="module")
def unpacked(tmp_path_factory):
    path = ensure_fmu("TerrainProfile")
    md = read_model_description(str(path))
    return md, extract(str(path), unzipdir=str(tmp_path_factory.mktemp("terrain_fmu")))


class Instance:
    """FMU2Slave with a logger that keeps the messages."""

    def __init__(self, unpacked, name):
        md, unzipdir = unpacked
        self.refs = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(self.callbacks))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)

    def _log(self, env, name, status, category, message):
        self.messages.append((status, message.decode()))

    def initialize(self, parameters):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in parameters.items():
            if self.types[name] == "Integer":
                self.fmu.setInteger([self.refs[name]], [value])
            else:
                self.fmu.setReal([self.refs[name]], [value])
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        self.fmu.setReal([self.refs[name]], [value])

    def get(self, names):
        return self.fmu.getReal([self.refs[n] for n in names])

    def do_step(self, t, h):
        """doStep returning its status (fmpy's doStep drops warnings)."""
        return self.fmu.fmi2DoStep(self.fmu.component, t, h, fmi2True)


@pytest.fixture
def instance(unpacked):
    made = []

    def make(name="terrain"):
        made.append(Instance(unpacked, name))
        return made[-1]

    yield make
    for inst in made:
        inst.fmu.freeInstance()


def test_built_fmu_answers_the_profile_queries(instance):
    inst = instance()
    inst.initialize({"surface": 2, "seed": 4, "run_in": 0.5})
    profile = build_profile(2, 4, run_in=0.5)
    xs = (0.7, 3.3, 10.4)
    for name, x in zip(XS, xs):
        inst.set(name, x)
    assert inst.do_step(0.0, 0.01) == 0
    values = inst.get(HEIGHTS + SLOPES + ["rms"])
    heights, slopes, _ = rim_contact(profile, xs, 0.15)     # the default wheel.radius
    assert values == pytest.approx(heights.tolist() + slopes.tolist() + [profile.rms],
                                   abs=1e-15)
    # with each answer the abscissa it was answered at (a wheel's ground.x)
    assert inst.get([f"origin.x[{i}]" for i in (1, 2, 3)]) == list(xs)
    inst.set("x[2]", 3.4)
    assert inst.get(["origin.x[2]"]) == [3.4]  # between steps: at the input just set


def test_built_fmu_query_outside_is_ok_with_a_message_and_flat_continuation(instance):
    """The ground beyond the profile is defined (the flat continuation): fmi2OK, one
    message (a host that treats fmi2Warning as failure, PyFMI, carries on)."""
    inst = instance()
    inst.initialize({"surface": 3, "seed": 2})
    inst.set("x[1]", 20.0)
    assert inst.do_step(0.0, 0.01) == 0  # fmi2OK
    status, text = inst.messages[-1]
    assert status == 0
    assert "x[1] = 20 m is outside the profile [0, 12] m (beyond the end): flat continuation" in text
    assert inst.get(["height[1]", "slope[1]"]) == [0.0, 0.0]


BAD = [
    ({"surface": 9}, r"'surface' = 9 is out of range: valid range is \[0, 6\]"),
    ({"length": -1.0}, r"'length' = -1 m is out of range: valid range is \[0, 100000\] m"),
    ({"length": 0.0}, r"profile length 0 m is out of range"),
    ({"resolution": 0.0}, r"resolution 0 m is out of range: must be in \(0, length/2\]"),
    ({"resolution": 12.0}, r"resolution 12 m is out of range: must be in \(0, length/2\] = "
                           r"\(0, 5\] m for length 10 m"),
    ({"resolution": float("nan")}, "'resolution' = nan is not a finite number"),
    ({"length": float("inf")}, "'length' = inf is not a finite number"),
    ({"run_in": -1.0}, r"'run_in' = -1 m is out of range: valid range is \[0, 10000\] m"),
    ({"seed": -3}, r"'seed' = -3 is out of range: valid range is \[0, 2\.?14748"),
    ({"surface": 4, "obstacle.angle": math.pi / 2},
     r"obstacle angle 1.5707.* rad is out of range: must be 0 \(surface default\) or in "
     r"\(0, 1.5708\) rad"),
    ({"surface": 5, "length": 0.3}, "obstacle base length 0.5575 m exceeds the profile length"),
]


@pytest.mark.parametrize("parameters, message", BAD, ids=[str(p) for p, _ in BAD])
def test_built_fmu_bad_parameter_gives_fmi2error_with_message(instance, parameters, message):
    inst = instance()
    with pytest.raises(FMICallException) as info:
        inst.initialize(parameters)
    assert info.value.status == 3  # fmi2Error, not a crash or fmi2Fatal
    errors = [text for status, text in inst.messages if status == 3]
    assert errors, inst.messages
    assert re.search(message, errors[-1]), errors[-1]
