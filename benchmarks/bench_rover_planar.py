"""Cost of one RoverPlanar communication step (20 ms, the master's default, 2 ms
internal step by default).

Prints microseconds per communication step for
  1. the multibody model alone (PlanarRover.advance), with the internal steps run by the
     compiled loop (rover_substeps.c) and by its Python twin, side by side, and their
     ratio;
  2. the FMU class in-process (do_step: input checks + advance + outputs);
  3. the built FMU through fmpy (setReal of the 46 inputs, doStep, getReal of the
     outputs the master reads).
The loads are those of static equilibrium on a stiff ground (kz = 1e5 N/m,
cz = 1e3 N.s/m) with the tangential slopes of the LRV-medium soil at the rover's
working point (dFx/dvx = -1000 N.s/m, dFx/domega = 134 N.s/rad, dMy/dvx = 145 N.s,
dMy/domega = -20 N.m.s/rad), the speed command is 200 m/h; the code path does not
depend on the load values (with these, the stability bound of the internal step stays
above 1 ms: a 2 ms internal step becomes 1.25 ms, as on soft soil at the working
point). Target (fmus/rover_planar/readme.md): under 150 us for item 1 at 10 ms.

Usage: python benchmarks/bench_rover_planar.py [--steps N] [--h H] [--internal DT]
"""
import argparse
import sys
import time
from ctypes import c_double, c_uint
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
for path in (ROOT / "fmus", ROOT):
    sys.path.insert(0, str(path))

from cosim.build import build_in_place, ensure_fmu, fmu_scripts  # noqa: E402
from cosim.fmi_host import FmuInstance  # noqa: E402
from rover_planar import rover_native  # noqa: E402
from rover_planar.RoverPlanar import LOAD_INPUTS, RoverPlanar  # noqa: E402

WHEEL_IDS = (1, 2, 3)
#: The wheel-load inputs other than Fz, at the working point (see the docstring).
LOADS = {"kz": 1.0e5, "cz": 1.0e3, "dFx_dvx": -1000.0, "dFx_domega": 134.0,
         "dMy_dvx": 145.0, "dMy_domega": -20.0}


def static_inputs(model):
    """Inputs of a rover on a stiff ground, each wheel carrying a third of the side's
    weight (the linearization settles the small imbalance)."""
    weight = model["side.mass"] * model["gravity"]
    inputs = {"speed_command": 200.0 / 3600.0}
    for i in WHEEL_IDS:
        for key, *_ in LOAD_INPUTS:
            inputs[f"wheel[{i}].{key}"] = LOADS.get(key, 0.0)
        inputs[f"wheel[{i}].Fz"] = weight / 3.0
        inputs[f"wheel[{i}].z0"] = model[f"wheel[{i}].z"]  # the ground's spring about it
    return inputs


def per_step_us(run, steps, repeats=5):
    """Best of ``repeats`` timings [us per step] (the least disturbed by other load)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run(steps)
        best = min(best, time.perf_counter() - start)
    return best / steps * 1e6


def initialized_model(internal, compiled):
    """An initialized RoverPlanar under static loads; ``compiled`` False: its internal
    steps run in Python (as where the compiled loop cannot be loaded)."""
    saved = rover_native.LIBRARY
    if not compiled:
        rover_native.LIBRARY = saved.with_name("not-loaded.so")
    try:
        model = RoverPlanar(instance_name="bench")
        model["step.internal"] = internal
        model.exit_initialization_mode()
    finally:
        rover_native.LIBRARY = saved
    assert model.rover.native is compiled
    inputs = static_inputs(model)
    for key, value in inputs.items():
        model[key] = value
    return model, inputs


def bench_in_process(steps, h, internal, compiled):
    """(advance, do_step) [us per communication step]."""
    model, inputs = initialized_model(internal, compiled)
    loads = [tuple(inputs[f"wheel[{i}].{key}"] for key, *_ in LOAD_INPUTS)
             for i in WHEEL_IDS]
    rover = model.rover

    def advance(n):
        for _ in range(n):
            rover.advance(h, loads, inputs["speed_command"])

    clock = iter(range(10**9))

    def do_step(n):
        for _ in range(n):
            model.do_step(next(clock) * h, h)

    return per_step_us(advance, steps), per_step_us(do_step, steps)


def bench_fmu(steps, h, internal):
    inst = FmuInstance(ensure_fmu("RoverPlanar"), "bench")
    try:
        inst.initialize({"step.internal": internal})
        probe = RoverPlanar(instance_name="probe")
        inputs = static_inputs(probe)
        names = list(inputs)
        outputs = [v.name for v in inst.model_description.modelVariables
                   if v.causality == "output"]
        fmu = inst.fmu
        vr_in = (c_uint * len(names))(*inst.refs(names))
        val_in = (c_double * len(names))(*inputs.values())
        vr_out = (c_uint * len(outputs))(*inst.refs(outputs))
        val_out = (c_double * len(outputs))()

        clock = iter(range(10**9))

        def run(n):
            for _ in range(n):
                fmu.fmi2SetReal(fmu.component, vr_in, len(names), val_in)
                fmu.fmi2DoStep(fmu.component, next(clock) * h, h, 1)
                fmu.fmi2GetReal(fmu.component, vr_out, len(outputs), val_out)

        return per_step_us(run, steps)
    finally:
        inst.close()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=1000,
                        help="communication steps per timing (best of 5 timings)")
    parser.add_argument("--h", type=float, default=0.02, help="communication step [s]")
    parser.add_argument("--internal", type=float, default=2e-3,
                        help="largest internal step [s] (step.internal)")
    args = parser.parse_args(argv)
    build_in_place(fmu_scripts()["RoverPlanar"].parent)
    advance, do_step = bench_in_process(args.steps, args.h, args.internal, compiled=True)
    advance_python, _ = bench_in_process(args.steps, args.h, args.internal, compiled=False)
    fmu = bench_fmu(args.steps, args.h, args.internal)
    print(f"RoverPlanar, h = {args.h * 1e3:g} ms, step.internal {args.internal * 1e3:g} ms, "
          f"best of 5 x {args.steps} steps")
    print(f"  multibody advance      {advance:8.1f} us per communication step "
          "(internal steps compiled)")
    print(f"  the same, Python loop  {advance_python:8.1f} us per communication step "
          f"(compiled / Python: {advance / advance_python:.2f})")
    print(f"  FMU class do_step      {do_step:8.1f} us per communication step")
    print(f"  built FMU via fmpy     {fmu:8.1f} us per communication step "
          f"(setReal {len(static_inputs(RoverPlanar(instance_name='n')))} + doStep + "
          "getReal outputs)")


if __name__ == "__main__":
    main()
