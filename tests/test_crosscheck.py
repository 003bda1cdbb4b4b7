"""FMI Cross-Check artifacts (cosim/studies/crosscheck.py): they follow the rules, every FMU
replays its reference in fmpy, and the standalone replays reproduce the coupled run
the inputs were recorded from."""
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, read_ref_opt_file

from cosim import master
from cosim.studies import crosscheck
from cosim.build import ensure_fmu

REGENERATE = ("if the change of the model is intended, regenerate the references with "
              "python -m cosim.crosscheck and review the difference")


def artifacts(model):
    folder = crosscheck.reference_folder(model)
    return {kind: folder / f"{model}_{kind}" for kind in ("in.csv", "ref.csv", "ref.opt")}


@pytest.fixture(scope="module")
def replays():
    """{model: (reference, replay, options)}: every FMU run by fmpy with its _in.csv."""
    out = {}
    for model in crosscheck.MODELS:
        files = artifacts(model)
        reference = read_csv(files["ref.csv"])
        opts = read_ref_opt_file(files["ref.opt"])
        result = simulate_fmu(str(ensure_fmu(model)), start_time=opts["StartTime"],
                              stop_time=opts["StopTime"], output_interval=opts["StepSize"],
                              input=read_csv(files["in.csv"]),
                              output=list(reference.dtype.names[1:]))
        out[model] = (reference, result, opts)
    return out


@pytest.mark.parametrize("model", crosscheck.MODELS)
def test_artifacts_follow_the_cross_check_rules(model):
    files = artifacts(model)
    md = read_model_description(str(ensure_fmu(model)))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    opts = read_ref_opt_file(files["ref.opt"])
    assert (opts["StartTime"], opts["StopTime"], opts["StepSize"]) == (
        crosscheck.START_TIME, crosscheck.stop_time_of(model), crosscheck.STEP_SIZE)
    assert opts["RelTol"] == crosscheck.REL_TOL
    for kind in ("in.csv", "ref.csv"):
        text = files[kind].read_text()
        header = text.splitlines()[0].split(",")
        assert files[kind].stat().st_size <= 1_000_000
        assert all(h.startswith('"') and h.endswith('"') for h in header) and header[0] == '"time"'
        data = read_csv(files[kind])
        assert np.all(np.diff(data["time"]) > 0)
        assert data["time"][0] == opts["StartTime"] and data["time"][-1] == opts["StopTime"]
        assert all(np.all(np.isfinite(data[n])) for n in data.dtype.names)
    assert list(read_csv(files["in.csv"]).dtype.names[1:]) == inputs
    names = read_csv(files["ref.csv"]).dtype.names[1:]
    assert set(names) == set(crosscheck.MODELS[model][2]) <= outputs and len(names) <= 10


def test_every_fmu_has_its_artifacts():
    """Each FMU's folder holds its reference results (as the Modelica Reference-FMUs)."""
    from cosim.build import fmu_scripts
    assert set(crosscheck.MODELS) == set(fmu_scripts())
    for model in crosscheck.MODELS:
        assert all(path.is_file() for path in artifacts(model).values()), model


@pytest.mark.parametrize("model", crosscheck.MODELS)
def test_fmu_replays_its_reference(replays, model):
    """Every signal within RelTol of its range at every communication point. (fmpy's
    tube test, fmpy.util.validate_result, is not used: it rejects a signal that
    alternates from one step to the next even when compared with itself.)"""
    reference, result, opts = replays[model]
    assert np.array_equal(result["time"], reference["time"])
    for name in reference.dtype.names[1:]:
        ref = reference[name]
        band = opts["RelTol"] * max(np.ptp(ref), np.max(np.abs(ref))) + 1e-12
        assert np.max(np.abs(result[name] - ref)) <= band, f"{model}.{name}: {REGENERATE}"


def test_the_replays_reproduce_the_coupled_run(replays):
    """The inputs were recorded from RECORDED_CASE with the FMUs' default parameters for
    the rover and the wheels, so their standalone replays give the coupled run's
    outputs: the rover's at the same communication points, the wheel's (algebraic:
    its outputs after a step answer the inputs of that step) one step later."""
    run = master.simulate(crosscheck.RECORDED_CASE, max_time=crosscheck.STOP_TIME)
    rover, _, _ = replays["RoverPlanar"]
    n = len(rover)
    for name in rover.dtype.names[1:]:
        coupled = run[f"rover.{name}"][:n]
        # atol: chassis.az is a velocity change over the step, and fmpy's inputs are
        # interpolated at its own sum of steps, not at exactly k h: a last-bit difference
        # of a velocity is some 1e-13 m/s2 of chassis.az at h = 2.5 ms (6.5e-12 seen)
        assert np.allclose(rover[name][:len(coupled)], coupled, rtol=1e-9, atol=1e-10), name
    wheel, _, _ = replays["WheelSoil"]
    for name in wheel.dtype.names[1:]:
        coupled = run[f"wheel1.{name}"]
        steps = min(len(coupled), len(wheel) - 1)
        assert np.allclose(wheel[name][1:steps + 1], coupled[:steps], rtol=1e-9, atol=1e-12), name


def test_the_spatial_replay_reproduces_the_coupled_spatial_run(replays):
    """RoverSpatial's inputs were recorded from RECORDED_SPATIAL on the spatial system
    (cosim.spatial): its standalone replay gives the coupled run's rover outputs."""
    from cosim import systems
    run = systems.simulate(crosscheck.RECORDED_SPATIAL,
                           max_time=crosscheck.stop_time_of("RoverSpatial"))
    rover, _, _ = replays["RoverSpatial"]
    for name in rover.dtype.names[1:]:
        coupled = run[f"rover.{name}"][:len(rover)]
        assert np.allclose(rover[name][:len(coupled)], coupled, rtol=1e-9, atol=1e-10), name
