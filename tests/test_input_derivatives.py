"""fmi2SetRealInputDerivatives of the built FMUs (canInterpolateInputs, issue 26), through
fmpy: a step with input derivatives ends with the outputs of the inputs at the step's
end (value + derivative x step), bit for bit those of a step without derivatives whose
inputs are set to those values after it; the derivatives hold for one step; the state
advances from the inputs at the step's start; a bad request is an fmi2Error naming it."""
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from test_directional import WHEEL_STATE, Slave

#: Outputs of the wheel compared (its load, the expansion point, the soil's law).
WHEEL_OUT = ["force.x", "force.z", "torque", "stiffness", "origin.z", "origin.vx",
             "unload.stiffness", "yield.dz", "sinkage", "slip_sinkage.slip"]
#: Time derivatives of the wheel's inputs over the step [unit/s].
SLOPES = {"wheel.z": -0.02, "wheel.vx": 0.3, "wheel.x": 0.05, "wheel.angle": 0.4,
          "ground.height": 0.01}
H = 0.01


def wheel():
    slave = Slave("WheelSoil", WHEEL_STATE)
    slave.fmu.exitInitializationMode()
    slave.fmu.doStep(0.0, H)
    return slave


def ends(slave):
    """The inputs of SLOPES at the end of a step of H."""
    start = dict(zip(SLOPES, slave.get(list(SLOPES))))
    return {name: start[name] + SLOPES[name] * H for name in SLOPES}


def test_the_outputs_after_the_step_are_those_of_the_inputs_at_its_end():
    interpolated, reference = wheel(), wheel()
    try:
        end = ends(interpolated)
        interpolated.fmu.setRealInputDerivatives([interpolated.refs[n] for n in SLOPES],
                                                 [1] * len(SLOPES), list(SLOPES.values()))
        interpolated.fmu.doStep(H, H)
        reference.fmu.doStep(H, H)     # the state advances from the inputs at the start
        reference.set(end)
        assert np.array_equal(interpolated.get(WHEEL_OUT), reference.get(WHEEL_OUT))
        assert np.array_equal(interpolated.get(list(end)), list(end.values()))
        assert interpolated.get(["origin.z"])[0] == end["wheel.z"] != WHEEL_STATE["wheel.z"]
        # the derivatives were for that step: the next one holds the inputs
        interpolated.fmu.doStep(2 * H, H)
        reference.fmu.doStep(2 * H, H)
        assert np.array_equal(interpolated.get(WHEEL_OUT), reference.get(WHEEL_OUT))
        assert np.array_equal(interpolated.get(list(end)), list(end.values()))
    finally:
        interpolated.close()
        reference.close()


def test_the_terrain_answers_the_query_where_it_ends():
    terrain = Slave("TerrainProfile", {"x[1]": 1.0})
    reference = Slave("TerrainProfile", {"x[1]": 1.0})
    try:
        for slave in (terrain, reference):
            slave.set({"x[1]": 3.0})
            slave.fmu.exitInitializationMode()
        terrain.fmu.setRealInputDerivatives([terrain.refs["x[1]"]], [1], [0.5])
        terrain.fmu.doStep(0.0, 0.2)
        reference.fmu.doStep(0.0, 0.2)
        reference.set({"x[1]": 3.1})
        outputs = ["height[1]", "slope[1]"]
        assert np.array_equal(terrain.get(outputs), reference.get(outputs))
    finally:
        terrain.close()
        reference.close()


@pytest.mark.parametrize("name, order, value, message", [
    ("lead.sinkage", 1, 1.0, "is not a continuous input"),        # a sampled input
    ("soil.c", 1, 1.0, "is not a continuous input"),              # a parameter
    ("force.z", 1, 1.0, "is not a continuous input"),             # an output
    ("wheel.z", 2, 1.0, "has an order other than 1"),
    ("wheel.z", 1, float("nan"), "has a derivative that is not finite"),
])
def test_a_bad_input_derivative_is_an_error_naming_it(name, order, value, message):
    slave = wheel()
    try:
        with pytest.raises(FMICallException):
            slave.fmu.setRealInputDerivatives([slave.refs[name]], [order], [value])
        text = " ".join(slave.instance.messages)
        assert f"value reference {slave.refs[name]} {message}" in text, text
        # nothing of the call was kept: the next step holds its inputs
        reference = wheel()
        try:
            slave.fmu.doStep(H, H)
            reference.fmu.doStep(H, H)
            assert np.array_equal(slave.get(WHEEL_OUT), reference.get(WHEEL_OUT))
        finally:
            reference.close()
    finally:
        slave.close()


def test_input_derivatives_before_step_mode_are_an_error():
    slave = Slave("WheelSoil", WHEEL_STATE)
    try:
        with pytest.raises(FMICallException):
            slave.fmu.setRealInputDerivatives([slave.refs["wheel.z"]], [1], [0.1])
        assert any("available in step mode" in m for m in slave.instance.messages)
        slave.fmu.exitInitializationMode()
    finally:
        slave.close()
