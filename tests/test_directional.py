"""fmi2GetDirectionalDerivative of the built FMUs (issue 26), through fmpy: the outputs'
directional derivatives with respect to the inputs against central differences of
fmi2SetReal / fmi2GetReal at the same point, the model left as it was, zero where an
output does not depend on the inputs, and an fmi2Error naming a bad request."""
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from cosim.build import ensure_fmu
from cosim.fmi_host import FmuInstance

#: A wheel loaded in the soil (the state of tests/test_wheel_soil_fmu.py).
WHEEL_STATE = {"wheel.z": 0.142, "wheel.vx": 0.05, "wheel.vz": -0.01, "wheel.omega": 0.42,
               "wheel.angle": 0.11, "ground.height": 0.001, "ground.slope": 0.08}


class Slave:
    """An FMU in fmpy's FMU2Slave (of cosim.fmi_host.FmuInstance, which keeps its log
    in ``instance.messages``), by variable names."""

    def __init__(self, model, start=None):
        self.instance = FmuInstance(ensure_fmu(model), model)
        self.md = self.instance.model_description
        self.refs = {v.name: v.valueReference for v in self.md.modelVariables}
        self.causality = {v.name: v.causality for v in self.md.modelVariables}
        self.fmu = self.instance.fmu   # fmpy's FMU2Slave
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if start:
            self.set(start)

    def names(self, causality):
        return [n for n, c in self.causality.items() if c == causality
                and self.md.modelVariables[[v.name for v in self.md.modelVariables].index(n)]
                .type == "Real"]

    def set(self, values):
        self.fmu.setReal([self.refs[n] for n in values], list(values.values()))

    def get(self, names):
        return np.array(self.fmu.getReal([self.refs[n] for n in names]))

    def derivative(self, unknowns, knowns, seed):
        return np.array(self.fmu.getDirectionalDerivative(
            [self.refs[n] for n in unknowns], [self.refs[n] for n in knowns], list(seed)))

    def difference(self, unknowns, known, h):
        """Central difference of the unknowns along the input ``known`` by fmi2SetReal."""
        (u,) = self.get([known])
        self.set({known: u + h})
        plus = self.get(unknowns)
        self.set({known: u - h})
        minus = self.get(unknowns)
        self.set({known: u})
        return (plus - minus) / (2.0 * h)

    def close(self):
        self.fmu.terminate()
        self.instance.close()


#: After the first step the soil remembers the depth the wheel pressed it to, and the
#: wheel stands at that frontier, where the load's slope in wheel.z changes from the
#: elastic to the plastic one (a central difference would straddle it): the derivatives
#: are checked 20 um below it (pressing the soil further, the plastic branch) and 20 um
#: above it (on the elastic reloading line, within the soil's rebound of about 50 um).
BRANCHES = {"plastic": -2e-5, "elastic": 2e-5}


@pytest.fixture(params=sorted(BRANCHES))
def wheel(request):
    slave = Slave("WheelSoil", WHEEL_STATE)
    slave.fmu.exitInitializationMode()
    slave.fmu.doStep(0.0, 0.01)
    slave.set({"wheel.z": WHEEL_STATE["wheel.z"] + BRANCHES[request.param]})
    yield slave
    slave.close()


def test_wheel_soil_derivatives_are_the_differences_of_its_outputs(wheel):
    """Every feedthrough output against every wheel state and ground input: the model's
    own Jacobian (force.x, force.z, torque w.r.t. z, vx, vz, omega) and the differences
    of the rest agree with differences taken through fmi2SetReal / fmi2GetReal."""
    outputs = ["force.x", "force.z", "torque", "stiffness", "sinkage", "normal_force",
               "thrust", "drawbar_pull", "contact_radius", "slip"]
    inputs = list(WHEEL_STATE)
    checked = 0
    for j, known in enumerate(inputs):
        seed = np.zeros(len(inputs))
        seed[j] = 1.0
        ours = wheel.derivative(outputs, inputs, seed)
        h = 1e-6 * (1.0 + abs(WHEEL_STATE[known]))
        theirs = wheel.difference(outputs, known, h)
        np.testing.assert_allclose(ours, theirs, rtol=1e-4, atol=1e-6 * np.abs(theirs).max(),
                                   err_msg=known)
        # the forces alone: the model's Jacobian for the wheel state, differences else
        forces = wheel.derivative(outputs[:3], inputs, seed)
        np.testing.assert_allclose(forces, theirs[:3], rtol=1e-4, err_msg=known)
        checked += np.count_nonzero(theirs)
    assert checked > 30        # the wheel is loaded: most entries are not zero


def test_a_directional_derivative_is_the_jacobian_times_the_seed(wheel):
    knowns = ["wheel.z", "wheel.vx", "wheel.omega", "ground.slope"]
    unknowns = ["force.x", "force.z", "torque"]
    columns = [wheel.derivative(unknowns, knowns, np.eye(4)[j]) for j in range(4)]
    seed = np.array([0.3, -2.0, 0.7, 1.5])
    np.testing.assert_allclose(wheel.derivative(unknowns, knowns, seed),
                               np.column_stack(columns) @ seed, rtol=1e-6)
    # force.z against wheel.z is the model's -stiffness
    (dfz,) = wheel.derivative(["force.z"], ["wheel.z"], [1.0])
    assert dfz == -wheel.get(["stiffness"])[0]


def test_asking_for_derivatives_leaves_the_run_as_it_was():
    """Steps with a directional derivative asked between them give the same outputs bit
    for bit as steps without."""
    runs = []
    for ask in (False, True):
        slave = Slave("WheelSoil", WHEEL_STATE)
        slave.fmu.exitInitializationMode()
        outputs = slave.names("output")
        rows = []
        for k in range(20):
            slave.set({"wheel.z": 0.142 - 1e-5 * k, "wheel.angle": 0.11 + 0.004 * k})
            if ask:
                slave.derivative(["force.z", "sinkage"], list(WHEEL_STATE), np.ones(7))
            slave.fmu.doStep(0.01 * k, 0.01)
            rows.append(slave.get(outputs))
        slave.close()
        runs.append(np.array(rows))
    assert np.array_equal(*runs)


def test_outputs_without_feedthrough_have_zero_derivatives():
    """RoverPlanar's outputs are the state at the end of its last step: no input moves
    them before the next step (their differences are zero too)."""
    rover = Slave("RoverPlanar")
    try:
        rover.fmu.exitInitializationMode()
        outputs = ["chassis.az", "wheel[1].z", "wheel[2].vx", "query[3].x"]
        inputs = rover.names("input")[:6]
        assert np.all(rover.derivative(outputs, inputs, [1.0] * len(inputs)) == 0.0)
        assert np.all(rover.difference(outputs, inputs[0], 1.0) == 0.0)
    finally:
        rover.close()


def test_terrain_derivatives_are_the_differences_of_its_outputs():
    terrain = Slave("TerrainProfile")
    try:
        terrain.fmu.exitInitializationMode()
        terrain.set({"x[1]": 3.7, "x[2]": 3.2, "x[3]": 2.8})
        outputs = ["height[1]", "slope[1]", "height[2]"]
        ours = terrain.derivative(outputs, ["x[1]"], [1.0])
        theirs = terrain.difference(outputs, "x[1]", 1e-6 * 4.7)
        np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-12)
        assert ours[2] == 0.0      # height[2] does not depend on x[1]
    finally:
        terrain.close()


@pytest.mark.parametrize("unknowns, knowns, message", [
    (["wheel.z"], ["wheel.z"], "unknowns ['wheel.z'] are not outputs"),
    (["force.z"], ["soil.c"], "knowns ['soil.c'] are not inputs"),
])
def test_a_bad_request_is_an_error_naming_it(wheel, unknowns, knowns, message):
    with pytest.raises(FMICallException, match="status 3"):
        wheel.derivative(unknowns, knowns, [1.0])
    assert any(f"fmi2GetDirectionalDerivative: {message}" in m
               for m in wheel.instance.messages), wheel.instance.messages
    wheel.fmu.doStep(0.01, 0.01)   # the instance goes on


def test_in_initialization_mode_the_derivatives_are_those_of_the_initial_outputs():
    """A host computes its coupling's Jacobian in initialization mode (PyFMI's Master
    does: "Failed to get the directional derivatives while computing the global D
    matrix" when they were only available after it): there they are the differences of
    the outputs the setup gives for the inputs set; before enterInitializationMode the
    call is an error that says so."""
    before = FmuInstance(ensure_fmu("WheelSoil"), "before")
    try:
        refs = before.refs(["force.z", "wheel.z"])
        with pytest.raises(FMICallException, match="status 3"):
            before.fmu.getDirectionalDerivative(refs[:1], refs[1:], [1.0])
        assert any("available from fmi2EnterInitializationMode" in m for m in before.messages)
    finally:
        before.close()
    slave = Slave("WheelSoil", WHEEL_STATE)       # in initialization mode
    try:
        outputs = ["force.x", "force.z", "torque", "sinkage"]
        for known in ("wheel.z", "ground.slope"):
            ours = slave.derivative(outputs, [known], [1.0])
            theirs = slave.difference(outputs, known, 1e-6 * (1.0 + abs(WHEEL_STATE[known])))
            np.testing.assert_allclose(ours, theirs, rtol=1e-4, atol=1e-9, err_msg=known)
        assert np.abs(ours).max() > 0.0
        slave.fmu.exitInitializationMode()
    finally:
        slave.close()
