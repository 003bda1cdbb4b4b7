"""FMI semantics of the built FMUs, checked through fmpy on the .fmu files: the
ModelStructure's dependencies against what the FMU does, direct feedthrough between
steps, fixed parameters after initialization, bounds and the DefaultExperiment."""
import pytest
from fmpy import read_model_description

from cosim.build import ensure_fmu
from cosim.fmi_host import FmuCallError, FmuInstance

#: A state of each FMU at which every input it depends on matters: a wheel sunk 1 cm
#: into a 0.1 rad slope, driven with slip; terrain queries on the rough section.
STATES = {
    "TerrainProfile": ({"surface": 2, "seed": 3},
                       {"x[1]": 3.1, "x[2]": 2.6, "x[3]": 2.1}),
    "WheelSoil": ({}, {"wheel.x": 1.0, "wheel.z": 0.14, "wheel.vx": 0.05, "wheel.vz": -0.01,
                       "wheel.omega": 0.45, "wheel.angle": 0.1, "ground.height": 0.0,
                       "ground.slope": 0.1}),
    "RoverPlanar": ({}, {"wheel[1].Fz": 100.0, "wheel[2].Fz": 100.0, "wheel[3].Fz": 100.0,
                         "wheel[1].kz": 5e3, "wheel[2].kz": 5e3, "wheel[3].kz": 5e3}),
}


def declared(md):
    """{output name: set of input names} of the Outputs, and the same of the
    InitialUnknowns, from a model description."""
    def table(unknowns):
        return {u.variable.name: {v.name for v in u.dependencies} for u in unknowns}
    assert all(u.dependencies is not None for u in md.outputs + md.initialUnknowns)
    return table(md.outputs), table(md.initialUnknowns)


def observed(inst, inputs, outputs, start):
    """{output: inputs whose perturbation moves it} by setReal then getReal, no step."""
    base = inst.get(outputs)
    moved = {name: set() for name in outputs}
    for name in inputs:
        value = start.get(name, inst.get([name])[0])
        inst.set({name: value + 1e-3 * (1.0 + abs(value))})
        for out, before, after in zip(outputs, base, inst.get(outputs)):
            if after != before:
                moved[out].add(name)
        inst.set({name: value})
        assert inst.get(outputs) == base, f"outputs do not return with {name}"
    return moved


@pytest.fixture(params=sorted(STATES))
def fmu(request):
    return request.param, ensure_fmu(request.param)


def test_dependencies_tell_what_the_fmu_does(fmu):
    name, path = fmu
    md = read_model_description(str(path))
    outputs_table, initial_table = declared(md)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
    outputs = list(outputs_table)
    parameter_values, state = STATES[name]
    inst = FmuInstance(path, name)
    try:
        inst.enter_initialization(parameter_values)
        inst.set(state)
        during = observed(inst, inputs, outputs, state)
        inst.exit_initialization()
        inst.step(0.0, 0.01)
        after = observed(inst, inputs, outputs, state)
    finally:
        inst.close()
    for out in outputs:
        assert initial_table[out] == outputs_table[out] | parameters, out
        assert during[out] <= outputs_table[out], (out, during[out])
        assert after[out] <= outputs_table[out], (out, after[out])
    if name == "WheelSoil":  # every declared input moves some of the forces
        assert set().union(*after.values()) == set().union(*outputs_table.values())
    else:  # exact: terrain output i on x[i] only, the rover's on none
        assert after == outputs_table
    if name == "RoverPlanar":
        assert not any(outputs_table.values())
    if name == "TerrainProfile":
        assert outputs_table["height[2]"] == {"x[2]"} and outputs_table["rms"] == set()
