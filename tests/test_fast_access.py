"""Fast Real access (fmus/common/status_shim.c, "Fast Real access"; fmi_support.LunarSlave):
in stepping mode the FMU's binary answers fmi2GetReal and fmi2SetReal of inputs from a
mirror of the Real variables, without calling the Python model, and the numbers, the
errors and the states are those of the Python path (LUNAR_FMU_FAST_ACCESS=0)."""
import gc

import pytest

from cosim.build import ensure_fmu
from cosim.fmi_host import FmuCallError, FmuInstance
from test_fmi_semantics import STATES

#: Per FMU: parameters, and inputs of a state where every input matters.
CASES = STATES
H = 0.02


def moved(inputs, k):
    """The inputs of step k: each one moved a little, differently per step."""
    return {n: v + 1e-3 * (k + 1) * (1 + i) for i, (n, v) in enumerate(inputs.items())}


class Counted:
    """Counts the calls pythonfmu's binary makes into the Python model's get_real,
    set_real and do_step (the attributes it looks up on the instance; the shim's own
    fmi2DoStep calls the class's do_step)."""

    def __init__(self, slave):
        self.calls = {"get_real": 0, "set_real": 0, "do_step": 0}
        for name in self.calls:
            setattr(slave, name, self._counting(name, getattr(slave, name)))

    def _counting(self, name, method):
        def call(*args):
            self.calls[name] += 1
            return method(*args)
        return call


def python_model(instance_name):
    """The Python model object of the FMU instance ``instance_name`` in this process."""
    gc.collect()  # a model a reset replaced
    found = [o for o in gc.get_objects()
             if type(o).__name__ in CASES and o.instance_name == instance_name]
    assert len(found) == 1, found
    return found[0]


def started(fmu, name, fast, monkeypatch):
    """An initialized instance, with the fast access on or off."""
    monkeypatch.setenv("LUNAR_FMU_FAST_ACCESS", "1" if fast else "0")
    parameters, inputs = CASES[fmu]
    inst = FmuInstance(ensure_fmu(fmu), name)
    inst.enter_initialization(parameters)
    inst.set(inputs)
    inst.exit_initialization()
    return inst


def outputs(inst):
    return [v.name for v in inst.model_description.modelVariables if v.causality == "output"]


def run(inst, steps=5):
    """steps x (set the inputs, doStep, get every output); the outputs of each step."""
    inputs = CASES[inst.model_description.modelName][1]
    names = outputs(inst)
    record = []
    for k in range(steps):
        inst.set(moved(inputs, k))
        inst.step(k * H, H)
        record.append(inst.get(names))
    return record


@pytest.fixture(params=sorted(CASES))
def fmu(request):
    return request.param


def test_stepping_does_not_call_python_for_sets_and_gets_and_gives_the_same_numbers(
        fmu, monkeypatch):
    fast = started(fmu, f"fast-{fmu}", True, monkeypatch)
    slow = started(fmu, f"slow-{fmu}", False, monkeypatch)
    try:
        fast_model, slow_model = python_model(f"fast-{fmu}"), python_model(f"slow-{fmu}")
        assert fast_model._mirror is not None and slow_model._mirror is None
        fast_calls, slow_calls = Counted(fast_model).calls, Counted(slow_model).calls
        assert run(fast) == run(slow)
        assert fast_calls == {"get_real": 0, "set_real": 0, "do_step": 0}
        assert slow_calls == {"get_real": 5, "set_real": 5, "do_step": 5}
    finally:
        fast.close()
        slow.close()


def test_the_mirror_holds_every_real_value_of_the_model(fmu, monkeypatch):
    inst = started(fmu, f"mirror-{fmu}", True, monkeypatch)
    try:
        run(inst, steps=3)
        model = python_model(f"mirror-{fmu}")
        model._pull()
        reals = [v for v in inst.model_description.modelVariables if v.type == "Real"]
        assert inst.get_real([v.valueReference for v in reals]) == \
            [model[v.name] for v in reals]
    finally:
        inst.close()


def test_a_set_input_reaches_the_outputs_that_depend_on_it_without_a_step(monkeypatch):
    """TerrainProfile's height[i] follows x[i] at the next get (direct feedthrough): the
    get after a fast set goes to the model, which recomputes; the next get does not."""
    fast = started("TerrainProfile", "feed-fast", True, monkeypatch)
    slow = started("TerrainProfile", "feed-slow", False, monkeypatch)
    try:
        calls = Counted(python_model("feed-fast")).calls
        fast.step(0.0, H)
        slow.step(0.0, H)
        before = fast.get(["height[1]"])
        for inst in (fast, slow):
            inst.set({"x[1]": 3.4})
        assert fast.get(["height[1]", "slope[1]"]) == slow.get(["height[1]", "slope[1]"])
        assert fast.get(["height[1]"]) != before
        assert calls["get_real"] == 1
    finally:
        fast.close()
        slow.close()


@pytest.mark.parametrize("fmu, names, message", [
    ("TerrainProfile", ["x[1]", "length"], "fixed parameter 'length' cannot be set"),
    # FMI 2.0: outputs are calculated (no initial="exact"): an error, also with an input
    ("WheelSoil", ["wheel.vx", "force.z"], "output 'force.z' cannot be set")])
def test_a_set_of_a_fixed_parameter_or_an_output_in_stepping_mode_is_an_error_from_the_model(
        fmu, names, message, monkeypatch):
    inst = started(fmu, "errors", True, monkeypatch)
    try:
        inst.step(0.0, H)
        before = inst.get(names)
        with pytest.raises(FmuCallError) as caught:
            inst.set_real(inst.refs(names), [0.3, 1.5])
        assert message in " ".join(caught.value.messages)
        assert inst.get(names) == before  # nothing was set
    finally:
        inst.close()


def test_an_unknown_value_reference_is_an_error_from_the_model(monkeypatch):
    inst = started("WheelSoil", "unknown-ref", True, monkeypatch)
    try:
        with pytest.raises(FmuCallError) as caught:
            inst.get_real([10 ** 6])
        assert "not Real variables" in " ".join(caught.value.messages)
        with pytest.raises(FmuCallError):
            inst.set_real([10 ** 6], [1.0])
    finally:
        inst.close()


def test_a_state_holds_the_inputs_set_fast_and_restores_them(fmu, monkeypatch):
    inputs = CASES[fmu][1]
    inst = started(fmu, f"state-{fmu}", True, monkeypatch)
    reference = started(fmu, f"state-ref-{fmu}", False, monkeypatch)
    try:
        inst.set(moved(inputs, 1))
        state = inst.fmu.getFMUstate()
        inst.set(moved(inputs, 7))
        inst.fmu.setFMUstate(state)
        inst.fmu.freeFMUstate(state)
        inst.step(0.0, H)
        reference.set(moved(inputs, 1))
        reference.step(0.0, H)
        assert inst.get(outputs(inst)) == reference.get(outputs(reference))
    finally:
        inst.close()
        reference.close()


def test_after_a_reset_the_new_model_attaches_again(monkeypatch):
    fmu = "WheelSoil"
    inst = started(fmu, "reset", True, monkeypatch)
    try:
        first = run(inst, steps=2)
        inst.fmu.reset()
        parameters, inputs = CASES[fmu]
        inst.enter_initialization(parameters)
        inst.set(inputs)
        inst.exit_initialization()
        calls = Counted(python_model("reset")).calls
        assert run(inst, steps=2) == first
        assert calls == {"get_real": 0, "set_real": 0, "do_step": 0}
    finally:
        inst.close()


def test_a_state_of_initialization_mode_restored_runs_through_python_until_initialized(
        monkeypatch):
    """A state saved in initialization mode takes the model back there: every call goes
    to Python (a get rebuilds the model), and after exitInitializationMode the fast
    access is on again, with the same numbers."""
    fmu = "WheelSoil"
    monkeypatch.setenv("LUNAR_FMU_FAST_ACCESS", "1")
    parameters, inputs = CASES[fmu]
    inst = FmuInstance(ensure_fmu(fmu), "init-state")
    try:
        inst.enter_initialization(parameters)
        inst.set(inputs)
        state = inst.fmu.getFMUstate()
        inst.exit_initialization()
        first = run(inst, steps=2)
        inst.fmu.setFMUstate(state)
        inst.fmu.freeFMUstate(state)
        model = python_model("init-state")
        calls = Counted(model).calls
        inst.set(inputs)
        inst.get(outputs(inst))
        assert calls == {"get_real": 1, "set_real": 1, "do_step": 0}
        inst.exit_initialization()
        assert run(inst, steps=2) == first
        assert calls == {"get_real": 1, "set_real": 1, "do_step": 0}
    finally:
        inst.close()


def stepped_until_discard(inst, h=0.01):
    """Steps of a rover kicked far beyond any soil force until the step it discards:
    [(status of each doStep, its messages, the last successful time after it)]."""
    from fmpy.fmi2 import fmi2LastSuccessfulTime
    settled = {f"wheel[{i}].{k}": v for i in (1, 2, 3)
               for k, v in (("Fx", 0.0), ("Fz", 32.4), ("My", 0.0), ("kz", 1e5), ("cz", 1e3))}
    inst.set(settled)
    record = []
    for k in range(100):
        if k == 2:  # two steps at rest, then the kick
            inst.set({"wheel[1].Fz": 1e7})
        try:
            inst.step(k * h, h)
            status, messages = 0, []
        except FmuCallError as exc:
            status, messages = exc.status, exc.messages
        record.append((status, messages, inst.fmu.getRealStatus(fmi2LastSuccessfulTime)))
        if status:
            return record
    raise AssertionError("no step was discarded")


def test_a_discarded_step_its_message_and_the_last_successful_time_are_pythonfmus(
        monkeypatch):
    """The shim's fmi2DoStep: the model's discard is fmi2Discard with its message, and
    fmi2LastSuccessfulTime follows pythonfmu's rule (t + h after a step that was done, t
    after the discarded one), as through pythonfmu's bridge."""
    fast = started("RoverPlanar", "discard-fast", True, monkeypatch)
    slow = started("RoverPlanar", "discard-slow", False, monkeypatch)
    try:
        model = python_model("discard-fast")
        calls, steps = Counted(model).calls, counted_steps(model)
        record = stepped_until_discard(fast)
        assert record == stepped_until_discard(slow)
        assert calls["do_step"] == 0
        # the compiled step declined the blow-up and put Chipmunk back: the Python step
        # started from the same state and found the same blow-up, and the state after it
        # is the Python path's
        assert steps["step"] == 1
        assert fast.get(outputs(fast)) == slow.get(outputs(slow))
        fast_state, slow_state = fast.fmu.getFMUstate(), slow.fmu.getFMUstate()
        assert (fast.fmu.serializeFMUstate(fast_state)
                == slow.fmu.serializeFMUstate(slow_state))
        status, messages, last = record[-1]
        k = len(record) - 1
        assert status == 2 and any("blow-up" in m for m in messages), messages
        assert last == k * 0.01 and record[-2][2] == k * 0.01
    finally:
        fast.close()
        slow.close()


# -- the compiled step (status_shim.c, "Compiled step") --------------------------------
def counted_steps(model):
    """{"step": n}: the calls of the Python model's own step (what a compiled step
    replaces; _advance looks it up on the instance)."""
    calls = {"step": 0}
    step = model.step

    def counting(*args):
        calls["step"] += 1
        return step(*args)
    model.step = counting
    return calls


@pytest.mark.parametrize("fmu, python_steps", [("WheelSoil", 1), ("TerrainProfile", 0),
                                               ("RoverPlanar", 0), ("RoverSpatial", 0)])
def test_the_compiled_step_stands_for_the_python_step_with_the_same_numbers(
        fmu, python_steps, monkeypatch):
    """WheelSoil's first step (which may need the all-inputs-zero rule) runs in Python;
    the other steps are the compiled ones."""
    fast = started(fmu, f"compiled-{fmu}", True, monkeypatch)
    slow = started(fmu, f"python-{fmu}", False, monkeypatch)
    try:
        fast_steps = counted_steps(python_model(f"compiled-{fmu}"))
        slow_steps = counted_steps(python_model(f"python-{fmu}"))
        assert run(fast) == run(slow)
        assert fast_steps["step"] == python_steps and slow_steps["step"] == 5
    finally:
        fast.close()
        slow.close()


def step_outcomes(inst, inputs_per_step, h=H):
    """[(status, messages logged, outputs)] of doStep after setting each {name: value} in
    turn (status 0: fmi2OK or fmi2Warning)."""
    names = outputs(inst)
    record = []
    for k, inputs in enumerate(inputs_per_step):
        inst.set(inputs)
        first = len(inst.messages)
        try:
            inst.step(k * h, h)
            status = 0
        except FmuCallError as exc:
            status = exc.status
        record.append((status, inst.messages[first:], inst.get(names)))
    return record


def both_ways(fmu, inputs_per_step, monkeypatch, parameters=None, h=H):
    """step_outcomes of an instance with the fast access on and of one with it off, and
    how many of the steps the first ran in Python: (on, off, Python steps)."""
    records, python_steps = [], None
    for fast in (True, False):
        monkeypatch.setenv("LUNAR_FMU_FAST_ACCESS", "1" if fast else "0")
        name = f"both-{fmu}-{fast}"
        inst = FmuInstance(ensure_fmu(fmu), name)
        try:
            inst.enter_initialization(CASES[fmu][0] if parameters is None else parameters)
            inst.set(inputs_per_step[0])
            inst.exit_initialization()
            steps = counted_steps(python_model(name))
            records.append(step_outcomes(inst, inputs_per_step, h))
            python_steps = steps["step"] if fast else python_steps
        finally:
            inst.close()
    return records[0], records[1], python_steps


def test_steps_the_compiled_step_declines_are_reported_by_python_as_before(monkeypatch):
    """A sinkage that reaches the radius (fmi2Discard), then a good step again, a slope
    outside (-pi/2, pi/2) and a non-finite input (fmi2Error), then the error state: the
    same statuses, messages and outputs as the Python path, each declined step run in
    Python and the good ones compiled."""
    good = CASES["WheelSoil"][1]
    sequence = [good, {**good, "wheel.z": -0.5}, good, good, {**good, "ground.slope": 2.0},
                good, {"wheel.vx": float("nan")}]
    fast_record, python_record, python_steps = both_ways("WheelSoil", sequence, monkeypatch)
    assert fast_record == python_record
    # the first step, the discarded one, the slope error (the first step after a discard is
    # compiled: the model is ready again); then the error state keeps every step in Python
    assert python_steps == 3
    statuses = [status for status, _, _ in fast_record]
    assert statuses == [0, 2, 0, 0, 3, 3, 3]
    assert "reaches the wheel radius" in " ".join(fast_record[1][1])
    assert "'ground.slope' = 2 rad is out of range" in " ".join(fast_record[4][1])
    assert "error state" in " ".join(fast_record[5][1])


def test_a_query_outside_the_profile_is_reported_once_by_python_then_compiled(monkeypatch):
    inside = CASES["TerrainProfile"][1]
    before = {**inside, "x[2]": -0.4}
    sequence = [inside, before, {**before, "x[2]": -0.5}, inside, before]
    fast_record, python_record, python_steps = both_ways("TerrainProfile", sequence,
                                                         monkeypatch)
    assert fast_record == python_record
    assert python_steps == 1  # the step that reported it
    # the report is an fmi2OK message (the flat continuation is defined ground), which a
    # host that instantiated without logging does not get; the statuses stay fmi2OK
    assert [status for status, _, _ in fast_record] == [0] * 5
    assert [len(m) for _, m, _ in fast_record] == [0] * 5


@pytest.mark.parametrize("fmu", ["WheelSoil", "TerrainProfile", "RoverPlanar"])
def test_a_state_saved_after_compiled_steps_holds_their_outputs(fmu, monkeypatch):
    inst = started(fmu, f"compiled-state-{fmu}", True, monkeypatch)
    try:
        after_three = run(inst, steps=3)[-1]
        state = inst.fmu.getFMUstate()
        run(inst, steps=2)
        inst.fmu.setFMUstate(state)
        inst.fmu.freeFMUstate(state)
        assert inst.get(outputs(inst)) == after_three
    finally:
        inst.close()


@pytest.mark.parametrize("parameters, h", [
    ({"speed_control.mode": 0}, H),  # the wheels' speed only, no vehicle speed loop
    ({}, 0.013),  # a step that is no multiple of step.internal
    ({"step.internal": 0.02}, H)])  # the loads' stability bound sets the internal step
def test_the_rover_compiled_step_in_its_modes_gives_the_python_numbers(
        parameters, h, monkeypatch):
    inputs = {**CASES["RoverPlanar"][1], **{f"wheel[{i}].cz": 2e3 for i in (1, 2, 3)}}
    sequence = [moved(inputs, k) for k in range(20)]
    fast_record, python_record, python_steps = both_ways("RoverPlanar", sequence,
                                                         monkeypatch, parameters, h)
    assert fast_record == python_record
    assert python_steps == 0


@pytest.mark.parametrize("fmu", sorted(CASES))
def test_a_restored_state_steps_compiled_after_an_error_and_in_another_build(
        fmu, monkeypatch):
    """fmi2SetFMUstate keeps the compiled step registered for the build it belongs to
    (fmi_support.LunarSlave._enable): a state restored into the same instance after an
    error, and one restored into an instance built from other parameters, step compiled
    again (no Python step) with the numbers of the run that saved it."""
    inst = started(fmu, f"restore-{fmu}", True, monkeypatch)
    other = FmuInstance(ensure_fmu(fmu), f"restore-other-{fmu}")
    try:
        run(inst, steps=3)
        state = inst.fmu.getFMUstate()
        serialized = inst.fmu.serializeFMUstate(state)
        reference = run(inst, steps=2)
        first_input = next(iter(CASES[fmu][1]))
        inst.set({first_input: float("nan")})
        with pytest.raises(FmuCallError) as error:
            inst.step(0.0, H)
        assert error.value.status == 3  # fmi2Error: the instance is in the error state
        inst.fmu.setFMUstate(state)
        inst.fmu.freeFMUstate(state)
        steps = counted_steps(python_model(f"restore-{fmu}"))
        assert run(inst, steps=2) == reference
        assert steps["step"] == 0
        other.initialize()  # the default parameters: the state's rebuilds the model
        other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(serialized))
        steps = counted_steps(python_model(f"restore-other-{fmu}"))
        assert run(other, steps=2) == reference
        assert steps["step"] == 0
    finally:
        inst.close()
        other.close()
