"""FMI semantics of the built FMUs, checked through fmpy on the .fmu files: the
ModelStructure's dependencies against what the FMU does, direct feedthrough between
steps, fixed parameters after initialization, bounds and the DefaultExperiment."""
import pytest
from fmpy import read_model_description

from cosim.ssp.cases import DEFAULT_SET, nominal_stop_time, standard_cases, standard_step
from cosim.build import ensure_fmu
from cosim.fmi_host import FmuCallError, FmuInstance

#: A state of each FMU at which every input it depends on matters: a wheel sunk 1 cm
#: into a 0.1 rad slope, driven with slip; terrain queries on the rough section.
STATES = {
    "TerrainProfile": ({"surface": 2, "seed": 3},
                       {"x[1]": 3.1, "x[2]": 2.6, "x[3]": 2.1}),
    "WheelSoil": ({"ground.from_x": 1},
                  {"wheel.x": 1.0, "wheel.z": 0.14, "wheel.vx": 0.05, "wheel.vz": -0.01,
                   "wheel.omega": 0.45, "wheel.angle": 0.1, "ground.height": 0.0,
                   "ground.slope": 0.1, "ground.x": 0.999, "wheel.vy": 0.004}),
    "RoverPlanar": ({}, {"wheel[1].Fz": 100.0, "wheel[2].Fz": 100.0, "wheel[3].Fz": 100.0,
                         "wheel[1].kz": 5e3, "wheel[2].kz": 5e3, "wheel[3].kz": 5e3}),
    "RoverSpatial": ({"mount[2].x": 0.3, "mount[2].y": -0.2, "mount[2].z": 0.25},
                     {**{f"wheel[{i}].Fz": 50.0 for i in range(1, 7)},
                          **{f"wheel[{i}].kz": 5e3 for i in range(1, 7)},
                          "wheel[1].Fy": 2.0, "wheel[4].dFy_dvy": -50.0,
                          "wheel[2].Fx": 3.0, "wheel[5].My": -0.5}),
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
    if name in ("RoverPlanar", "RoverSpatial"):
        assert not any(outputs_table.values())
    if name == "TerrainProfile":
        assert outputs_table["height[2]"] == {"x[2]"} and outputs_table["rms"] == set()


FIXED = {"TerrainProfile": ("seed", 7), "WheelSoil": ("soil.n", 1.1),
         "RoverPlanar": ("gravity", 3.0), "RoverSpatial": ("track", 1.2)}


def test_a_fixed_parameter_set_after_initialization_is_an_error_that_sets_nothing(fmu):
    name, path = fmu
    parameter, value = FIXED[name]
    inst = FmuInstance(path, name)
    try:
        inst.initialize()
        before = inst.get([parameter])
        with pytest.raises(FmuCallError) as error:
            inst.set({parameter: value})
        assert error.value.status == 3  # fmi2Error
        assert any(f"fixed parameter '{parameter}' cannot be set after initialization" in m
                   for m in error.value.messages), error.value.messages
        assert inst.get([parameter]) == before
        inst.step(0.0, 0.01)  # the instance is still usable
    finally:
        inst.close()


BOUNDS = {"TerrainProfile": {"length": (0.0, 1e5), "resolution": (0.0, 5e4)},
          "WheelSoil": {"wheel.diameter": (0.0, None), "vane.angle": (-1.5707963267948966,
                                                                      1.5707963267948966),
                        "vane.count": (0, None), "slip_v_min": (0.0, None),
                        "soil.n": (0.0, 3.0), "soil.phi": (0.0, 1.5707963267948966)},
          "RoverPlanar": {"wheels.radius": (0.05, 1.0)},
          "RoverSpatial": {"track": (0.1, 10.0), "heading.kp": (0.0, 100.0)}}


def test_documented_ranges_default_experiment_and_unambiguous_names(fmu):
    name, path = fmu
    md = read_model_description(str(path))
    variables = {v.name: v for v in md.modelVariables}
    for var, (lo, hi) in BOUNDS[name].items():
        v = variables[var]
        assert (None if v.min is None else float(v.min),
                None if v.max is None else float(v.max)) == (lo, hi), var
    experiment = md.defaultExperiment
    assert experiment is not None and float(experiment.startTime) == 0.0
    # the system's default case at the archive's step
    default = standard_cases()[DEFAULT_SET]
    assert float(experiment.stopTime) == pytest.approx(nominal_stop_time(default))
    assert float(experiment.stepSize) == standard_step()
    # structured naming: no variable is also the parent of another ("a" beside "a.b"
    # or "a[1]"), and no parent is both a record and an array ("a.b" beside "a[1].c")
    parents = {}
    for var in variables:
        parts = var.replace("[", ".[").split(".")
        for k in range(1, len(parts)):
            parent, child = ".".join(parts[:k]), parts[k]
            parents.setdefault(parent.replace(".[", "["), set()).add(child.startswith("["))
    assert not set(parents) & set(variables), set(parents) & set(variables)
    assert all(len(kinds) == 1 for kinds in parents.values()), \
        {p: k for p, k in parents.items() if len(k) > 1}


#: Parameters other than the defaults, so that a state restored into a fresh instance
#: (built with the defaults) must carry its model along.
STATE_PARAMETERS = {"TerrainProfile": {"surface": 2, "seed": 5, "length": 6.0},
                    "WheelSoil": {"soil.set": 1, "vane.count": 10},
                    "RoverPlanar": {"gravity": 3.0, "motors.kp": 20.0, "initial.z": 0.149},
                    "RoverSpatial": {"gravity": 3.0, "motors.kp": 20.0, "track": 1.1}}


def state_run(inst, name, k0, steps):
    """Outputs after each of ``steps`` steps of 10 ms from t = k0 * 10 ms, with inputs
    that change every step (rover: a soil-like load at its wheel heights)."""
    md = inst.model_description
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    rows = []
    for k in range(k0, k0 + steps):
        if name == "TerrainProfile":
            inst.set({f"x[{i}]": 2.0 + 0.013 * k + 0.5 * i for i in (1, 2, 3)})
        elif name == "WheelSoil":
            # a wheel ahead 5 mm on, whose trace it rolls into (the soil's memory)
            inst.set({"wheel.z": 0.145 - 1e-4 * k + 3e-5 * (k % 2),
                      "wheel.omega": 0.4 + 0.01 * k, "wheel.vx": 0.05, "wheel.angle": 0.04 * k,
                      "wheel.x": 5e-4 * k, "lead.x": 5e-3 + 5e-4 * k,
                      "lead.sinkage": 6e-3 + 1e-4 * (k % 3), "lead.pressure": 1.2e4})
        else:
            wheels = (1, 2, 3) if name == "RoverPlanar" else (1, 2, 3, 4, 5, 6)
            z = inst.get([f"wheel[{i}].z" for i in wheels])
            inst.set({**{f"wheel[{i}].Fz": 100.0 + 5e3 * (0.15 - z[i - 1]) for i in wheels},
                      **{f"wheel[{i}].kz": 5e3 for i in wheels},
                      **{f"wheel[{i}].Fx": 2.0 + 0.1 * i for i in wheels}})
        inst.step(0.01 * k, 0.01)
        rows.append(inst.get(outputs))
    return rows


def test_fmu_state_round_trip_is_bit_exact_also_in_a_fresh_instance(fmu):
    name, path = fmu
    md = read_model_description(str(path))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    first, fresh = FmuInstance(path, name), FmuInstance(path, name + "_fresh")
    try:
        first.initialize(STATE_PARAMETERS[name])
        state_run(first, name, 0, 20)
        state = first.fmu.getFMUstate()
        serialized = first.fmu.serializeFMUstate(state)
        reference = state_run(first, name, 20, 30)
        first.fmu.setFMUstate(state)
        assert state_run(first, name, 20, 30) == reference
        fresh.initialize()
        fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(serialized))
        assert state_run(fresh, name, 20, 30) == reference
        first.fmu.freeFMUstate(state)
    finally:
        first.close()
        fresh.close()


def test_wheel_copes_with_a_first_step_that_no_exchange_prepared():
    """fmpy.ssp.simulate_ssp sets every input to 0.0 for the first step (the wheel's
    centre at the ground, outside the model): the wheel keeps the outputs of its initial
    state, which origin.* names, with a warning; later such inputs are a discard."""
    path = ensure_fmu("WheelSoil")
    inst = FmuInstance(path, "wheel_first")
    names = ["force.z", "stiffness", "origin.z", "origin.vx"]
    zeros = {n: 0.0 for n in ("wheel.x", "wheel.z", "wheel.vx", "wheel.vz", "wheel.omega",
                              "wheel.angle", "ground.height", "ground.slope")}
    try:
        inst.initialize()
        initial = inst.get(names)
        assert initial[2] == 0.15
        inst.set(zeros)
        inst.step(0.0, 0.005)
        assert inst.get(names) == initial
        assert any("first step with every input 0.0, the wheel outside the model" in m
                   for m in inst.messages), inst.messages
        inst.set({"wheel.z": 0.14})
        inst.step(0.005, 0.005)
        assert inst.get(["origin.z"]) == [0.14] and inst.get(["force.z"])[0] > 0.0
        inst.set({"wheel.z": 0.0})
        with pytest.raises(FmuCallError) as error:
            inst.step(0.01, 0.005)
        assert error.value.status == 2  # fmi2Discard
    finally:
        inst.close()


@pytest.mark.parametrize("name", ["TerrainProfile", "WheelSoil", "RoverPlanar"])
def test_no_execution_tool_is_needed(name):
    """The model runs inside the FMU's own process: needsExecutionTool is false (PyFMI
    refuses an FMU that says true; issue 26)."""
    md = read_model_description(str(ensure_fmu(name)))
    assert md.coSimulation.needsExecutionTool is False


def test_a_state_got_again_into_the_same_pointer_is_the_new_state_and_leaks_nothing(fmu):
    """FMI 2.0's fmi2GetFMUstate with *state not NULL (a state it returned before, as
    PyFMI's error-controlled master passes it in every step): the call gives the state
    now, and the one before is freed. pythonfmu made a new one each time and never freed
    the old: WheelSoil's process grew by 122 MB per 1000 calls (issue 26)."""
    import ctypes

    name, path = fmu
    inst = FmuInstance(path, name)
    state = ctypes.c_void_p()
    try:
        inst.initialize(STATE_PARAMETERS[name])
        state_run(inst, name, 0, 5)
        inst.fmu.fmi2GetFMUstate(inst.fmu.component, ctypes.byref(state))
        state_run(inst, name, 5, 10)
        inst.fmu.fmi2GetFMUstate(inst.fmu.component, ctypes.byref(state))   # reused
        reference = state_run(inst, name, 15, 10)
        inst.fmu.setFMUstate(state)
        assert state_run(inst, name, 15, 10) == reference

        def resident():
            return int(open("/proc/self/statm").read().split()[1]) * 4096
        before = resident()
        for _ in range(300):
            inst.fmu.fmi2GetFMUstate(inst.fmu.component, ctypes.byref(state))
        assert resident() - before < 8e6     # 300 leaked WheelSoil states: 37 MB
        inst.fmu.fmi2FreeFMUstate(inst.fmu.component, ctypes.byref(state))
    finally:
        inst.close()
