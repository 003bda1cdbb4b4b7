"""FMI Cross-Check artifacts of the project's FMUs: ``python -m cosim.crosscheck``.

For every FMU, ``fmus/<package>/reference/`` receives the files the FMI Cross-Check
rules ask of an exported FMU (modelica/fmi-cross-check, FMI-CROSS-CHECK-RULES.md,
version 4.1, section 9.1.4 and appendix B):

- ``<Model>_in.csv``: the input signals (every input of the model description),
- ``<Model>_ref.csv``: the reference result (at most 10 important outputs),
- ``<Model>_ref.opt``: StartTime, StopTime, StepSize, RelTol.

The inputs are those the FMU received in one coupled run of the whole system
(``RECORDED_CASE``; RoverSpatial's, of the spatial system: ``RECORDED_SPATIAL``;
recorded at every doStep by wrapping the master's instances), so each FMU is exercised
with realistic, mutually consistent signals. The reference is
what ``fmpy.simulate_fmu`` computes with those inputs and the FMU's default parameters
(the rules have no parameter file; every input is applied at the start of each
communication step, linearly interpolated between the rows of ``_in.csv``, which are
the communication points). Another importer that follows the rules reproduces it.

The references belong to the FMU sources they were made from: after an intended
change to a model, regenerate them with this command and review the difference.
"""
import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from cosim import master, systems
from cosim.build import ensure_fmu, fmu_scripts

START_TIME = 0.0
STOP_TIME = 1.25   # s: 500 communication points, as many as 5 s at 10 ms made
#: Shorter stop times where the inputs of 1.25 s pass the 1 MB the rules allow a file:
#: RoverSpatial's 211 inputs (1.9 MB at 1.25 s).
STOP_TIMES = {"RoverSpatial": 0.6}
STEP_SIZE = master.DEFAULT_STEP  # s, the master's default communication step
REL_TOL = 1e-4     # of the signal's range, for comparing a replay with the reference

#: The coupled run whose FMU inputs become the _in.csv files: the front wheel starts at
#: the beginning of the rough section (x = run_in = 1 m), so it meets rough ground at once.
RECORDED_CASE = master.Case(surface="rough_mare", speed=200.0, length=1.0, seed=1,
                            step=STEP_SIZE)

#: The spatial system's run whose rover inputs become RoverSpatial_in.csv: the same
#: case with both sides of the rover.
RECORDED_SPATIAL = dataclasses.replace(RECORDED_CASE, rover="spatial")

#: {FMU name: (the case recorded, instance whose inputs are recorded, reference outputs)}.
MODELS = {
    "TerrainProfile": (RECORDED_CASE, "terrain",
                       tuple(f"height[{i}]" for i in master.WHEELS)
                       + tuple(f"slope[{i}]" for i in master.WHEELS) + ("rms",)),
    "WheelSoil": (RECORDED_CASE, "wheel1",
                  ("force.x", "force.z", "torque", "stiffness", "damping", "sinkage", "slip",
                   "normal_force", "thrust", "drawbar_pull")),
    "RoverPlanar": (RECORDED_CASE, "rover",
                    ("chassis.x", "chassis.z", "chassis.vx", "chassis.pitch", "chassis.az",
                     "rocker.angle", "bogie.angle", "wheel[1].z", "wheel[2].z",
                     "wheel[3].z")),
    "RoverSpatial": (RECORDED_SPATIAL, "rover",
                     ("chassis.x", "chassis.y", "chassis.z", "chassis.vx", "chassis.roll",
                      "chassis.pitch", "chassis.yaw", "chassis.az", "rocker.left",
                      "rocker.right")),
}


class _RecordingHandle:
    """A master instance handle that records the inputs in effect at every doStep."""

    def __init__(self, handle):
        self._handle = handle
        self._values = {}
        self.rows = []   # (t, {input: value}) per doStep

    def __getattr__(self, name):
        if name == "compiled_call":
            # the compiled loop (master_loop.c) would make the FMI calls past the
            # recording: without this attribute the master runs its Python loop
            raise AttributeError(name)
        return getattr(self._handle, name)

    def enter(self, parameters):
        self._values.update(parameters or {})
        self._handle.enter(parameters)

    def setter(self, names):
        set_values = self._handle.setter(names)
        names = tuple(names)

        def record(new):
            self._values.update(zip(names, (float(v) for v in new)))
            set_values(new)
        return record

    def stepper(self):
        step = self._handle.stepper()

        def record(t, h):
            self.rows.append((t, dict(self._values)))
            step(t, h)
        return record


class _RecordingBackend:
    """Wraps a master backend; keeps the recording handle of every instance."""

    def __init__(self, backend):
        self._backend = backend
        self.handles = {}

    @property
    def name(self):
        return self._backend.name

    def instance(self, name, fmu_name):
        self.handles[name] = _RecordingHandle(self._backend.instance(name, fmu_name))
        return self.handles[name]


def record_inputs(case=RECORDED_CASE, stop_time=STOP_TIME):
    """{instance: [(t, {input: value})]} of one coupled run of ``case`` (on the system
    of its rover) up to ``stop_time``."""
    backend = _RecordingBackend(master.FmiBackend())
    systems.simulate(case, backend, max_time=stop_time)
    return {name: handle.rows for name, handle in backend.handles.items()}


def input_table(model_description, rows, stop_time):
    """Structured array (time + every input, in model-description order) of recorded
    rows; inputs never set keep their start value, and the last row is held to
    ``stop_time``."""
    inputs = [v for v in model_description.modelVariables if v.causality == "input"]
    rows = [r for r in rows if r[0] < stop_time - 0.5 * STEP_SIZE]
    table = np.zeros(len(rows) + 1, dtype=[("time", float)] + [(v.name, float) for v in inputs])
    for k, (t, values) in enumerate(rows):
        table[k]["time"] = t
        for v in inputs:
            table[k][v.name] = values.get(v.name, float(v.start))
    table[-1] = table[-2]
    table[-1]["time"] = stop_time
    return table


def reference_run(fmu, inputs, outputs, stop_time=STOP_TIME):
    """fmpy.simulate_fmu of ``fmu`` with ``inputs`` and default parameters."""
    from fmpy import simulate_fmu
    return simulate_fmu(str(fmu), start_time=START_TIME, stop_time=stop_time,
                        output_interval=STEP_SIZE, input=inputs, output=list(outputs))


def write_options(path, stop_time=STOP_TIME):
    """The _ref.opt file of the rules (required elements only)."""
    Path(path).write_text(f"StartTime, {START_TIME!r}\nStopTime, {stop_time!r}\n"
                          f"StepSize, {STEP_SIZE!r}\nRelTol, {REL_TOL!r}\n")


def stop_time_of(model):
    """The stop time of a model's artifacts [s]: STOP_TIMES', else STOP_TIME."""
    return STOP_TIMES.get(model, STOP_TIME)


def reference_folder(model):
    """fmus/<package>/reference of an FMU."""
    return fmu_scripts()[model].parent / "reference"


def generate(models=tuple(MODELS)):
    """Write the artifacts of ``models``; returns {model: [paths]}."""
    from fmpy import read_model_description
    from fmpy.util import write_csv

    recorded = {}   # {rover: the recorded run of its case}
    written = {}
    for model in models:
        case, instance, outputs = MODELS[model]
        if case.rover not in recorded:
            recorded[case.rover] = record_inputs(case)
        fmu = ensure_fmu(model)
        stop = stop_time_of(model)
        inputs = input_table(read_model_description(str(fmu)),
                             recorded[case.rover][instance], stop)
        result = reference_run(fmu, inputs, outputs, stop)
        folder = reference_folder(model)
        folder.mkdir(exist_ok=True)
        paths = [folder / f"{model}_{suffix}" for suffix in ("in.csv", "ref.csv", "ref.opt")]
        write_csv(paths[0], inputs)
        write_csv(paths[1], result)
        write_options(paths[2], stop)
        for path in paths[:2]:
            if path.stat().st_size > 1_000_000:
                raise RuntimeError(f"{path} is larger than the 1 MB the cross-check rules allow")
        written[model] = paths
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m cosim.crosscheck",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("models", nargs="*", metavar="MODEL",
                        help=f"FMUs to regenerate: {', '.join(MODELS)} (default: all)")
    args = parser.parse_args(argv)
    try:
        unknown = [m for m in args.models if m not in MODELS]
        if unknown:
            raise ValueError(f"unknown FMU {unknown[0]!r}: valid names are {', '.join(MODELS)}")
        for model, paths in generate(tuple(args.models) or tuple(MODELS)).items():
            print(model, *map(str, paths))
    except (ValueError, RuntimeError, master.SimulationFailed) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
