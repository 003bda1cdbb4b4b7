"""Cost of one FMI call as the master makes it, measured side by side in one run:

- FMI, fast: cosim.master's FMI handle (the built FMUs, loaded with fmpy), with the
  status shim's fast Real access (docs/interoperability.md): fmi2GetReal and fmi2SetReal
  of inputs answered in C from the mirror of the Real variables, fmi2DoStep running the
  model's compiled step on the mirror (TerrainProfile's and WheelSoil's here; the first
  of the batch runs the model's do_step);
- FMI, Python: the same with LUNAR_FMU_FAST_ACCESS=0, every call through pythonfmu's C++
  bridge (building Python lists, calling the model, checking its log buffer) into our
  Python;
- our Python: the FMU class's own set_real / get_real / do_step, the methods pythonfmu's
  bridge calls, with the arguments it passes.

FMI, Python minus our Python is what pythonfmu's layer costs per call. The FMU state's
calls, which error-controlled hosts make at every step (PyFMI's Master saves each
instance's state, steps it once, restores it and steps it twice), are timed the same way:
getFMUstate (each followed by freeFMUstate) and setFMUstate of a state saved after a
step; they are not among the master's calls per step. The calls are those of one
communication step of the default run, with its variable lists: per step the master
makes 15 calls (set, step and get on the terrain, the three wheels and the rover).
RoverPlanar's doStep is left out: its cost is its physics (the compiled internal-step
loop, bench_rover_planar.py), and stepping it without soil loads would measure a free
fall.

    python benchmarks/bench_fmi_calls.py [--calls N] [--rounds K]
"""
import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cosim import master  # noqa: E402
from cosim.build import ensure_all  # noqa: E402

#: (instance, FMU, parameters, inputs it is set, outputs it is asked for, stepped?)
CALLS = (
    ("terrain", "TerrainProfile", {"surface": 2, "seed": 1},
     tuple(f"x[{i}]" for i in master.WHEELS), master.TERRAIN_OUT, True),
    ("wheel1", "WheelSoil", {},
     tuple(f"wheel.{s}" for s in master.WHEEL_STATE) + ("ground.height", "ground.slope"),
     master.WHEEL_RECORD + master.WHEEL_ORIGIN, True),
    ("rover", "RoverPlanar", {}, master.ROVER_INPUTS,
     master.ROVER_RECORD + master.ROVER_QUERY + master.ROVER_WHEEL, False),
)
#: The environment variable that turns the shim's fast Real access off ("0").
FAST_SWITCH = "LUNAR_FMU_FAST_ACCESS"
#: Calls of each kind per communication step of the default run.
PER_STEP = {"terrain": 1, "wheel1": 3, "rover": 1}


def batch(function, count):
    """CPU time of one call of ``function()`` [us], over ``count`` calls."""
    start = time.process_time()
    for _ in range(count):
        function()
    return (time.process_time() - start) / count * 1e6


def calls(backend, name, fmu, parameters, inputs, outputs, stepped):
    """(handle, {call: function}) for one instance of ``fmu``: through FMI (``backend``
    an FmiBackend: the master's closures) or, for a DirectBackend, the FMU class's own
    set_real / get_real / do_step, the methods pythonfmu's bridge calls, with the
    arguments it passes (lists of value references and of Python floats)."""
    handle = backend.instance(name, fmu)
    handle.enter(parameters)
    handle.exit()
    # the inputs' start values (the wheel at its default state); the query abscissae on
    # the rough section
    values = [float(v) for v in handle.getter(inputs)()]
    if name == "terrain":
        values = [3.0, 3.5, 4.0]
    if isinstance(backend, master.FmiBackend):
        set_inputs, get_outputs = handle.setter(inputs), handle.getter(outputs)
        array = np.array(values)
        functions = {"set": lambda: set_inputs(array), "get": get_outputs}
        if stepped:
            step = handle.stepper()
            functions["doStep"] = lambda: step(0.0, 0.02)
            step(0.0, 0.02)
        fmu = handle.inst.fmu
        saved = fmu.getFMUstate()
        functions["getState"] = lambda: fmu.freeFMUstate(fmu.getFMUstate())
        functions["setState"] = lambda: fmu.setFMUstate(saved)
    else:
        model = handle.model
        ref = {n: r for r, n in enumerate(model._names_by_ref)}
        in_refs, out_refs = [ref[n] for n in inputs], [ref[n] for n in outputs]
        functions = {"set": lambda: model.set_real(in_refs, values),
                     "get": lambda: model.get_real(out_refs)}
        if stepped:
            functions["doStep"] = lambda: model.do_step(0.0, 0.02)
            model.do_step(0.0, 0.02)
        saved = model._get_fmu_state()
        functions["getState"] = model._get_fmu_state
        functions["setState"] = lambda: model._set_fmu_state(saved)
    return handle, functions


def fmi_calls(spec, fast):
    """calls() through FMI with the shim's fast Real access on or off (it is chosen
    when the instance leaves initialization mode)."""
    before = os.environ.get(FAST_SWITCH)
    os.environ[FAST_SWITCH] = "1" if fast else "0"
    try:
        return calls(master.FmiBackend(), *spec)
    finally:
        if before is None:
            del os.environ[FAST_SWITCH]
        else:
            os.environ[FAST_SWITCH] = before


def measure(spec, count, rounds):
    """{call: (FMI fast us, FMI Python us, our Python us)}: medians over ``rounds`` of
    batches taken in turn for each call, so that all see the same machine load."""
    handles = [fmi_calls(spec, True), fmi_calls(spec, False),
               calls(master.DirectBackend(), *spec)]
    try:
        times = {call: ([], [], []) for call in handles[0][1]}
        for _ in range(rounds):
            for call, columns in times.items():
                for column, (_, functions) in zip(columns, handles):
                    column.append(batch(functions[call], count))
        return {call: tuple(statistics.median(c) for c in columns)
                for call, columns in times.items()}
    finally:
        for handle, _ in handles:
            handle.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--calls", type=int, default=2000, help="calls per batch (default 2000)")
    parser.add_argument("--rounds", type=int, default=7, help="batches per call (default 7)")
    args = parser.parse_args()
    ensure_all()
    print(f"per-call CPU time [us], median of {args.rounds} batches of {args.calls}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"  {'instance':<8} {'call':<8} {'values':>6} {'FMI fast':>9} {'FMI Python':>10} "
          f"{'our Python':>10} {'pythonfmu':>9}")
    per_step = [0.0, 0.0, 0.0]
    for spec in CALLS:
        name, inputs, outputs = spec[0], spec[3], spec[4]
        for call, figures in measure(spec, args.calls, args.rounds).items():
            fast, slow, python = figures
            size = {"set": len(inputs), "get": len(outputs)}.get(call, "")
            print(f"  {name:<8} {call:<8} {size:>6} {fast:9.2f} {slow:10.2f} {python:10.2f} "
                  f"{slow - python:9.2f}")
            if call in ("set", "get", "doStep"):
                per_step = [total + PER_STEP[name] * f for total, f in zip(per_step, figures)]
    fast, slow, python = per_step
    print(f"one communication step's calls (rover doStep left out): {fast:.0f} us through FMI "
          f"with the fast Real access, {slow:.0f} us without ({python:.0f} us of it our "
          f"Python, {slow - python:.0f} us pythonfmu's layer); the fast access saves "
          f"{(slow - fast) * 10821 / 1e6:.2f} s over the default run's 10821 steps")


if __name__ == "__main__":
    main()
