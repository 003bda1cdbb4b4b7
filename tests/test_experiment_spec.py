"""Experiment specs: parsing, the full factorial, run keys, and bad input."""
import time
from pathlib import Path

import pytest

from cosim.experiment.spec import SpecError, check_against_model, load, parse, run_key

ROOT = Path(__file__).resolve().parent.parent
PAPER_SPEC = ROOT / "experiments" / "paper_study.toml"

SMALL = """
[experiment]
name = "small"
[fixed]
length = 1.0
[factors]
surface = ["flat", "smooth_mare"]
speed = [100, 200.0]
seed = { first = 3, last = 5 }
"""


def spec_with(factors, fixed="", head=""):
    return parse(f"[experiment]\n{head}\n[fixed]\n{fixed}\n[factors]\n{factors}\n")


def test_paper_study_is_the_papers_design():
    spec = load(PAPER_SPEC)
    assert spec.name == "paper_study"
    assert spec.n_runs == 48
    runs = list(spec.runs())
    assert len({r.key for r in runs}) == 48
    assert {r.parameters["surface"] for r in runs} == {"smooth_mare", "rough_mare",
                                                       "rough_upland"}
    assert {r.parameters["speed"] for r in runs} == {100.0, 200.0}
    assert {r.parameters["seed"] for r in runs} == set(range(1, 9))
    assert {r.parameters["length"] for r in runs} == {10.0}  # the paper's road models


def test_full_factorial_last_factor_fastest_with_defaults():
    runs = list(parse(SMALL).runs())
    assert len(runs) == 12
    first = [(r.parameters["surface"], r.parameters["speed"], r.parameters["seed"])
             for r in runs[:4]]
    assert first == [("flat", 100.0, 3), ("flat", 100.0, 4), ("flat", 100.0, 5),
                     ("flat", 200.0, 3)]
    p = runs[0].parameters
    assert p["length"] == 1.0 and p["step"] == 0.0025 and p["soil"] is None  # flat: 2.5 ms
    assert p["settings"] == {}
    assert isinstance(p["speed"], float)  # 100 in TOML is normalised
    assert runs[0].folder_name.startswith("flat-100mh-seed3-")


def test_outputs_default_to_all_and_reach_the_runner(tmp_path):
    from cosim.experiment.execute import CaseRunner
    assert parse(SMALL).outputs == "all"
    spec = spec_with('seed = [1]', head='outputs = "summary"')
    assert spec.outputs == "summary"
    runner = CaseRunner(spec.backend, spec.outputs)
    figures = runner({"surface": "flat", "speed": 400.0, "length": 0.5, "seed": 1,
                      "step": None, "soil": None, "settings": {}}, tmp_path)
    assert figures["surface"] == "flat"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_run_key_is_canonical():
    spec = parse(SMALL)
    reordered = parse(SMALL.replace('surface = ["flat", "smooth_mare"]\n', "")
                      .replace("[factors]\n", '[factors]\nsurface = ["smooth_mare", "flat"]\n'))
    assert {r.key for r in spec.runs()} == {r.key for r in reordered.runs()}
    p = dict(next(spec.runs()).parameters)
    assert run_key(p, "fmi") == run_key({**p, "speed": int(p["speed"])}, "fmi")
    assert run_key(p, "fmi") != run_key({**p, "seed": p["seed"] + 1}, "fmi")
    assert run_key(p, "fmi") != run_key(p, "direct")


def test_fmu_parameters_become_settings():
    spec = spec_with('"wheels.soil.c" = [100.0, 170.0]', fixed='"rover.internal_step" = 5e-4')
    runs = list(spec.runs())
    assert [r.parameters["settings"] for r in runs] == [
        {"rover": {"internal_step": 5e-4}, "wheels": {"soil.c": 100.0}},
        {"rover": {"internal_step": 5e-4}, "wheels": {"soil.c": 170.0}}]


@pytest.mark.parametrize("factors, message", [
    ('sped = [100.0]', "unknown name 'sped' (did you mean 'speed'?)"),
    ('"wheel7.x" = [1.0]', "unknown name 'wheel7.x'"),
    ('rover = ["planar", "walker"]', "unknown rover 'walker'"),
    ('wheels.soil.c = [1.0]', "write an FMU parameter as a quoted key"),
    ('"terrain.seed" = [1]', "use 'seed' instead"),
    ('"wheel2.soil.set" = [1]', "use 'soil' instead"),
    ('speed = []', "factor 'speed' has no levels (empty list)"),
    ('seed = { first = 5, last = 4 }', "factor 'seed' has no levels"),
    ('seed = { first = 1, stop = 4 }', "a range is { first = INTEGER, last = INTEGER }"),
    ('seed = [1, 2, 1]', "lists the level 1 twice"),
    ('speed = [200, 200.0]', "lists the level 200.0 twice"),
    ('speed = 200.0', "levels must be a list or a range"),
    ('surface = ["moon"]', "unknown surface 'moon'"),
    ('speed = [-5.0]', "speed -5 m/h is out of range: must be in (0, 3600] m/h"),
    ('speed = [3601.0]', "speed 3601 m/h is out of range: must be in (0, 3600] m/h"),
    ('speed = [true]', "is not a number"),
    ('step = [0.5]', "communication step 0.5 s is out of range"),
    ('seed = [1.5]', "seed 1.5 is out of range: must be an integer"),
    ('seed = { first = -1, last = 3 }', "seed -1 is out of range"),
    ('"rover.internal_step" = ["fast"]', "is not a finite number"),
])
def test_bad_factors_are_named(factors, message):
    with pytest.raises(SpecError) as info:
        spec_with(factors)
    assert message in str(info.value)


@pytest.mark.parametrize("text, message", [
    ("[factors\n", "not valid TOML"),
    ("[factor]\nspeed = [1.0]\n", "unknown table 'factor'"),
    ("[experiment]\nworkers = 2\n", "unknown [experiment] key 'workers'"),
    ('[experiment]\nbackend = "ssp"\n', "backend 'ssp' is unknown"),
    ('[experiment]\noutputs = "plots"\n', "outputs 'plots' is unknown: valid are all, data, summary"),
    ("[experiment]\nmax_runs = 0\n", "max_runs 0 is out of range"),
    ("[fixed]\nspeed = 100.0\n[factors]\nspeed = [200.0]\n", "both in [fixed] and in [factors]"),
    ("[fixed]\nlength = -1.0\n", "[fixed] 'length': length -1.0 m is out of range"),
    ('[factors]\n"wheels.soil.c" = [1.0]\n"wheel3.soil.c" = [2.0]\n',
     "'wheels.soil.c' and 'wheel3.soil.c' both set"),
])
def test_bad_spec_structure(text, message):
    with pytest.raises(SpecError) as info:
        parse(text)
    assert message in str(info.value)


def test_maximum_number_of_runs():
    text = SMALL.replace("last = 5", "last = 102")  # 2 x 2 x 100 runs
    with pytest.raises(SpecError) as info:
        parse(text.replace('name = "small"', 'name = "small"\nmax_runs = 399'))
    assert "400 runs (2 surface x 2 speed x 100 seed), more than the maximum of 399" \
        in str(info.value)
    assert parse(text, max_runs=400).n_runs == 400  # the command line's override
    with pytest.raises(SpecError, match="more than the maximum of 10000"):  # the default
        parse(text.replace("last = 102", "last = 5000"))
    start = time.perf_counter()  # a huge range is refused without being enumerated
    with pytest.raises(SpecError, match="8000000000 runs"):
        parse(SMALL.replace("last = 5", "last = 2000000002"))
    assert time.perf_counter() - start < 1.0


def test_load_names_the_file(tmp_path):
    with pytest.raises(SpecError, match="cannot read spec"):
        load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[factors]\nsped = [1.0]\n")
    with pytest.raises(SpecError, match=f"{bad}: \\[factors\\]: unknown name 'sped'"):
        load(bad)
    good = tmp_path / "my_study.toml"
    good.write_text(SMALL.replace('name = "small"', ""))
    assert load(good).name == "my_study"  # the default name is the file's


MODEL = {"TerrainProfile": {"resolution": "Real", "surface": "Integer"},
         "WheelSoil": {"soil.c": "Real", "vanes.count": "Integer"},
         "RoverPlanar": {"internal_step": "Real"}}


@pytest.mark.parametrize("factors, message", [
    ('"wheels.soil.cohesion" = [1.0]', "WheelSoil has no parameter 'soil.cohesion'"),
    ('"rover.internal_stp" = [1e-3]', "(did you mean 'internal_step'?)"),
    ('"wheel1.vanes.count" = [12, 12.5]', "WheelSoil.vanes.count is an Integer; got 12.5"),
    # issue 25, defect 3: passed on as a C int these would wrap modulo 2^32 (to 20, and
    # to 1661992960) and run as other numbers
    ('"wheel1.vanes.count" = [4294967316]', "WheelSoil.vanes.count = 4294967316 is out of "
                                            "range for an FMI Integer"),
    ('"wheel1.vanes.count" = [1e20]', "WheelSoil.vanes.count = 1e+20 is out of range"),
    ('soil = ["lrv_medium", "cheese"]', "soil 'cheese': unknown soil set"),
])
def test_checked_against_the_model(factors, message):
    spec = spec_with(factors)
    with pytest.raises(SpecError) as info:
        check_against_model(spec, MODEL, ["lrv_medium", "lrv_dense"])
    assert message in str(info.value)


def test_a_spatial_instance_needs_the_spatial_rover():
    """wheel4 .. wheel6 and terrain_right are the spatial system's (cosim.spatial): a
    planar spec that sets one is refused, a spatial one checks it against its FMU."""
    model = {**MODEL, "RoverSpatial": {"heading.kp": "Real"}}
    with pytest.raises(SpecError, match="the planar rover's system has no instance 'wheel5'"):
        check_against_model(spec_with('"wheel5.vanes.count" = [10, 12]'), model, ["lrv_medium"])
    spatial = spec_with('"wheel5.vanes.count" = [10, 12]', fixed='rover = "spatial"\n'
                        '"rover.heading.kp" = 0.5')
    check_against_model(spatial, model, ["lrv_medium"])  # no error
    with pytest.raises(SpecError, match="RoverSpatial has no parameter 'internal_step'"):
        check_against_model(spec_with('rover = ["planar", "spatial"]',
                                      fixed='"rover.internal_step" = 1e-3'), model,
                            ["lrv_medium"])


def test_a_planar_run_keeps_its_key_and_a_spatial_one_has_its_own():
    planar = list(parse(SMALL).runs())
    stated = list(parse(SMALL.replace("[fixed]", '[fixed]\nrover = "planar"')).runs())
    spatial = list(parse(SMALL.replace("[fixed]", '[fixed]\nrover = "spatial"')).runs())
    assert [r.key for r in stated] == [r.key for r in planar]
    assert "rover" not in planar[0].parameters and spatial[0].parameters["rover"] == "spatial"
    assert not {r.key for r in spatial} & {r.key for r in planar}


def test_valid_against_the_model():
    spec = spec_with('"wheels.vanes.count" = [10, 12]\nsoil = ["lrv_dense"]',
                     fixed='"terrain.resolution" = 0.05')
    check_against_model(spec, MODEL, ["lrv_medium", "lrv_dense"])  # no error


def test_a_run_without_a_step_gets_its_surface_default():
    """Recorded with the step it runs at: 10 ms, 5 ms on the one-sided obstacle."""
    runs = parse(SMALL.replace('surface = ["flat", "smooth_mare"]',
                               'surface = ["flat", "obstacle_one_side"]')).runs()
    steps = {r.parameters["surface"]: r.parameters["step"] for r in runs}
    assert steps == {"flat": 0.0025, "obstacle_one_side": 0.0025}


def test_a_spec_file_with_a_byte_order_mark_loads(tmp_path):
    """Issue 25: a spec saved with a UTF-8 byte-order mark was "Invalid statement (line 1,
    column 1)"."""
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + SMALL.encode())
    assert load(path).n_runs == parse(SMALL).n_runs
    path.write_bytes(b"\xff\xfe" + SMALL.encode())
    with pytest.raises(SpecError, match="is not UTF-8 text"):
        load(path)


def test_a_speed_just_out_of_range_is_named_with_its_digits():
    """Issue 25: 3600.0001 m/h was reported as "3600", inside the range it names."""
    with pytest.raises(SpecError, match=r"speed 3600.0001 m/h is out of range"):
        parse(SMALL.replace("speed = [100, 200.0]", "speed = [3600.0001]"))


def test_a_run_folder_names_the_speed_with_all_its_digits():
    """Issue 25: 3600.0001 m/h was named 3600 (%g) in the folder and so in the messages
    that name it (an interrupted run's)."""
    from cosim.runs import Run, number_text
    assert [number_text(v) for v in (200.0, 0.5, 3600.0001, 1e-05, 123.4567891)] == \
        ["200", "0.5", "3600.0001", "1e-05", "123.4567891"]
    run = Run({"surface": "flat", "speed": 3600.0001, "seed": 1}, "fmi", "ab" * 32)
    assert run.folder_name == "flat-3600.0001mh-seed1-abababababab"


def test_keys_and_case_combinations_without_the_whole_factorial():
    """Issue 25, defect 8: `plan` of a 3-million-run spec took 80 s and 1.9 GB (a Run for
    every run, twice). The keys come without Run objects, the same as the runs'; the
    cases' checks see each combination of the case fields once, not every seed."""
    from cosim.experiment.sweep import count_pending, pending_runs
    spec = parse(SMALL)
    runs = list(spec.runs())
    assert list(spec.keys()) == [r.key for r in runs]
    recorded = {runs[0].key: "done", runs[5].key: "failed"}
    assert count_pending(spec, recorded) == len(pending_runs(spec, recorded)) == 10
    combos = list(spec.case_combinations())
    assert len(combos) == len({(r.parameters["surface"], r.parameters["speed"]) for r in runs})
    assert all(c["seed"] == runs[0].parameters["seed"] for c in combos)


def test_a_runs_key_is_what_it_was():
    """The key names a run's folder and its index row: the same case keeps its key
    (issue 25 made canonical faster, not different)."""
    parameters = {"surface": "rough_mare", "speed": 200, "length": 10.0, "seed": 1,
                  "step": 0.0025, "soil": None, "settings": {"wheels": {"soil.c": 170},
                                                             "rover": {"flag": True}}}
    assert run_key(parameters, "fmi") == \
        "2b6b9ccecc8f6ff1ba4905917922ccdcbdced247cd5675ab2ffc0b1940550f61"


def test_a_mount_points_parameter_is_set_by_the_specs_mounts():
    with pytest.raises(SpecError, match=r"set by \[experiment\] mounts"):
        parse('[experiment]\nname = "m"\n[fixed]\n"rover.mount[1].x" = 0.2\n'
              '[factors]\nseed = [1]\n')
    spec = parse('[experiment]\nname = "m"\nmounts = ["p=0.2,0.3"]\n[factors]\nseed = [1]\n')
    assert spec.mounts == (("p", 0.2, 0.3),)
    assert next(spec.runs()).parameters["mounts"] == [["p", 0.2, 0.3]]
    with pytest.raises(SpecError, match="mount name 'centroid'"):
        parse('[experiment]\nname = "m"\nmounts = ["centroid=0,0"]\n[factors]\nseed = [1]\n')
