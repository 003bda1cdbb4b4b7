"""The rover system's SSP: ``python -m cosim.ssp write`` and ``python cosim/run.py --ssp``."""
import dataclasses
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cosim import master
from cosim.ssp.cases import DEFAULT_SET, standard_cases, standard_step
from cosim.ssp.read import read_ssp
from cosim.ssp.rover import check_rover_system, load_case
from cosim.ssp.write import write_ssp

ROOT = Path(__file__).resolve().parent.parent
RUN = [sys.executable, str(ROOT / "cosim" / "run.py")]
SSP_CLI = [sys.executable, "-m", "cosim.ssp"]


def run(cmd, *args):
    return subprocess.run(list(cmd) + [str(a) for a in args], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def standard_ssp(tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "rover.ssp"
    proc = run(SSP_CLI, "write", "--out", path)
    assert proc.returncode == 0, proc.stderr
    return path


def test_standard_sets_round_trip_to_their_cases(standard_ssp):
    system = read_ssp(standard_ssp)
    expected = standard_cases()
    assert sorted(system.names) == sorted(expected) and len(expected) == 12
    assert "rough_upland_100" in expected and "obstacle_one_side_200" in expected
    assert system.bound == [DEFAULT_SET]
    for name, case in expected.items():
        assert load_case(standard_ssp, name)[1:] == (name, case)
    assert load_case(standard_ssp)[1:] == (DEFAULT_SET, expected[DEFAULT_SET])


def test_standard_ssp_describes_the_masters_system(standard_ssp):
    system = read_ssp(standard_ssp)
    check_rover_system(system)
    assert sorted(system.connections) == sorted(master.connections())
    assert {i: f.model for i, f in system.components.items()} == master.INSTANCES
    assert system.step == standard_step() == 0.000625  # a quarter of the master's smallest default
    # the default set's stop time: 2 m run-in + 10 m section at 98 % of 200 m/h, rounded
    # up (216 s at the commanded speed; the analysis window ends at 216.02 s)
    assert system.stop_time == 221.0
    with zipfile.ZipFile(standard_ssp) as z:
        names = z.namelist()
    assert {f"resources/{m}.fmu" for m in master.INSTANCES.values()} <= set(names)
    assert sum(n.endswith(".ssv") for n in names) == 12


def test_check_command_lists_the_sets(standard_ssp):
    proc = run(SSP_CLI, "check", standard_ssp)
    assert proc.returncode == 0, proc.stderr
    assert f"5 components, {len(master.connections())} connections" in proc.stdout
    assert "(default rough_mare_200)" in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["--seed", "-1"], "seed -1 is out of range"),
    (["--length", "1e6"], "the run of up to"),
])
def test_write_refuses_cases_that_cannot_run(tmp_path, args, message):
    """Issue 25, defect 13: such archives were written, and `check` called them valid."""
    proc = run(SSP_CLI, "write", "--out", tmp_path / "rover.ssp", *args)
    assert proc.returncode == 2 and message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_check_refuses_a_set_that_cannot_run(tmp_path):
    """A parameter set whose speed is 1e9 m/s (written past the command's checks)."""
    fast = {**standard_cases(length=1.0)}
    fast["rough_mare_200"] = master.Case(surface="rough_mare", speed=3.6e12, length=1.0,
                                         step=standard_step())
    path = write_ssp(tmp_path / "fast.ssp", fast)
    proc = run(SSP_CLI, "check", path)
    assert proc.returncode == 2
    assert "parameter set 'rough_mare_200': speed 3600000000000 m/h is out of range" in proc.stderr


def test_run_with_ssp_names_a_folder_given_for_the_archive(tmp_path):
    proc = run(RUN, "--ssp", tmp_path, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert "is a folder, not an SSP archive" in proc.stderr


def test_write_refuses_a_bad_output_name(tmp_path):
    proc = run(SSP_CLI, "write", "--out", tmp_path / "rover.zip")
    assert proc.returncode == 2 and proc.stderr.startswith("error: --out")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("exchange", master.EXCHANGES)
def test_run_with_ssp_equals_the_command_line_case(tmp_path, exchange):
    """The same case through --ssp/--parameter-set (the SSP's copies of the FMUs) and
    through the ordinary options gives the same time series, bit for bit, and the same
    outcome (a run an FMU stops, exit 1, must stop at the same step), in either of the
    master's exchanges (the master's choice, which --ssp takes)."""
    # one SSP has one step: that of the standard sets (obstacle_one_side's 10 ms)
    case = master.Case(surface="rough_mare", speed=400.0, length=0.2, seed=3,
                       step=standard_step())
    path = write_ssp(tmp_path / "short.ssp", {"short": case, **standard_cases()})
    by_ssp = run(RUN, "--ssp", path, "--parameter-set", "short", "--out", tmp_path / "a",
                 "--quiet", "--exchange", exchange)
    by_options = run(RUN, "--surface", "rough_mare", "--speed", "400", "--length", "0.2",
                     "--seed", "3", "--step", repr(standard_step()), "--out", tmp_path / "b",
                     "--quiet", "--exchange", exchange)
    assert by_ssp.returncode == by_options.returncode
    assert by_ssp.returncode in (0, 1), by_ssp.stderr
    assert by_ssp.stderr.replace(str(tmp_path / "a"), "") == \
        by_options.stderr.replace(str(tmp_path / "b"), "")
    a, b = tmp_path / "a", tmp_path / "b"
    assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    summary_a = json.loads((a / "summary.json").read_text())
    summary_b = json.loads((b / "summary.json").read_text())
    # the same case and figures; the record says where the FMUs came from (the SSP
    # packs the built FMUs: the same files)
    how = ("backend", "ssp", "fmus", "rerun")
    assert ({k: v for k, v in summary_a.items() if k not in how}
            == {k: v for k, v in summary_b.items() if k not in how})
    assert (summary_a["backend"], summary_b["backend"]) == ("ssp", "fmi")
    assert summary_a["ssp"]["parameter_set"] == "short"
    assert summary_a["rerun"].endswith("--parameter-set short" if exchange == "gauss-seidel"
                                       else f"--parameter-set short --exchange {exchange}")
    assert summary_a["exchange"] == exchange
    for name, fmu in summary_a["fmus"].items():
        assert fmu["sha256"] == summary_b["fmus"][name]["sha256"]
    # the FMUs were extracted into the output folder and removed again
    assert sorted(p.name for p in a.iterdir()) == sorted(p.name for p in b.iterdir())


@pytest.mark.parametrize("args, message", [
    (["--surface", "flat"], "error: --ssp takes the case from its parameter set: do not "
                            "combine it with --surface"),
    (["--set", "rover.gravity=1.0"], "with --set"),
    (["--parameter-set", "mars_200"], "has no parameter set 'mars_200'"),
    # issue 25, defect 13: an option at its default value was silently ignored
    (["--speed", "200"], "do not combine it with --speed"),
    (["--seed", "1"], "do not combine it with --seed"),
])
def test_run_with_ssp_bad_options(standard_ssp, tmp_path, args, message):
    proc = run(RUN, "--ssp", standard_ssp, "--out", tmp_path / "out", *args)
    assert proc.returncode == 2 and message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_parameter_set_needs_ssp(tmp_path):
    proc = run(RUN, "--parameter-set", "flat_100", "--out", tmp_path)
    assert proc.returncode == 2 and proc.stderr == "error: --parameter-set needs --ssp FILE\n"


def test_run_refuses_an_escaping_entry_and_writes_nothing_outside(standard_ssp, tmp_path):
    evil = tmp_path / "evil.ssp"
    evil.write_bytes(standard_ssp.read_bytes())
    with zipfile.ZipFile(evil, "a") as z:
        z.writestr("resources/../../escaped.txt", "owned")
    out = tmp_path / "work" / "out"
    proc = run(RUN, "--ssp", evil, "--out", out)
    assert proc.returncode == 2
    assert proc.stderr == ("error: evil.ssp: entry 'resources/../../escaped.txt' climbs out of the "
                           "extraction folder ('..' in its path)\n")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["evil.ssp"]


#: Runs ``python cosim/run.py`` with the arguments argv[1:] in this process and prints
#: the files of the FMU packages' modules it holds after the run that are the source
#: tree's (fmus/).
SOURCE_MODULES_AFTER_RUN = """
import runpy, sys
from pathlib import Path
root = Path.cwd()
sys.argv = ["cosim/run.py", *sys.argv[1:]]
try:
    runpy.run_path(str(root / "cosim" / "run.py"), run_name="__main__")
except SystemExit as exc:
    assert not exc.code, exc.code
packages = {"wheel_soil", "terrain_profile", "rover_planar", "WheelSoil", "TerrainProfile",
            "RoverPlanar"}
files = [getattr(module, "__file__", None) or "" for name, module in sys.modules.items()
         if name.partition(".")[0] in packages]
print(len(files), sorted(f for f in files if f.startswith(str(root / "fmus"))))
"""


@pytest.mark.parametrize("how", ["options", "ssp"])
def test_the_fmus_of_a_run_run_the_modules_they_carry(tmp_path, how):
    """Every module of the FMU packages in the process after a run (its FMUs', its
    summary's) is one an FMU carries, none the source tree's: the master's checks before
    the run read the sources without keeping their packages (source_attribute), so each
    FMU imports its own (by the SSP, an archive's FMUs run their own code)."""
    case = master.Case(surface="rough_mare", speed=400.0, length=0.2, step=standard_step())
    if how == "ssp":
        args = ["--ssp", str(write_ssp(tmp_path / "short.ssp", {"short": case})),
                "--parameter-set", "short"]
    else:
        args = ["--surface", "rough_mare", "--speed", "400", "--length", "0.2"]
    out = subprocess.run([sys.executable, "-c", SOURCE_MODULES_AFTER_RUN, *args, "--quiet",
                          "--outputs", "data", "--out", str(tmp_path / "run")],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr
    count, source = out.stdout.strip().splitlines()[-1].split(" ", 1)
    assert int(count) > 20 and source == "[]"


def test_the_stop_time_covers_the_analysis_window():
    """The default case's stop time ends after the master's analysis window (the rear
    wheel leaving the section), at the archive's step (issue 26: 216 s ended before the
    window's 216.02 s)."""
    from cosim.outputs import run_summary
    from cosim.ssp.cases import DEFAULT_SET, nominal_stop_time, standard_cases
    case = standard_cases()[DEFAULT_SET]
    run = master.simulate(dataclasses.replace(case, step=master.DEFAULT_STEP))
    assert run_summary.summary(run)["window_s"][1] < nominal_stop_time(case) == 221.0
