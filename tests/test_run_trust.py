"""Results a user can trust (issue 15): every run says what it ran, never mixes with
another, fails cleanly."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUN = [sys.executable, str(ROOT / "cosim" / "run.py")]


def run(*args, cwd=None, **kwargs):
    return subprocess.run(RUN + [str(a) for a in args], capture_output=True, text=True,
                          cwd=cwd, timeout=600, **kwargs)


def alone(proc):
    """True where no process is left of the run ``proc`` (started with
    start_new_session=True: its session's processes, the plots' included)."""
    import os
    try:
        os.killpg(proc.pid, 0)
    except ProcessLookupError:
        return True
    return False


def one_line_error(proc, code=2):
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    return proc.stderr


# -- 1. a --set never relabels a run -----------------------------------------------------
@pytest.mark.parametrize("setting, option", [
    ("terrain.surface=3", "--surface"), ("terrain.seed=2", "--seed"),
    ("rover.speed_command=0.1", "--speed"), ("terrain.length=2", "--length"),
    ("wheels.soil.set=1", "--soil"), ("wheel2.soil.set=1", "--soil"),
])
def test_set_of_a_case_variable_is_refused(setting, option, tmp_path):
    proc = run("--length", "0.5", "--quiet", "--set", setting, "--out", tmp_path / "out")
    err = one_line_error(proc)
    assert f"is set by {option}: use {option} instead" in err
    assert not (tmp_path / "out").exists()


# -- 2. seeds are taken only in the FMI Integer range -------------------------------------
COMMANDS = {"run": RUN, "paper_cases": [sys.executable, "-m", "cosim.paper_cases"],
            "terrain": [sys.executable, "-m", "cosim.terrain", "--surface", "rough_mare"],
            "lunar_terrain": [sys.executable, "-m", "cosim.lunar_terrain"]}


def command(name, *args, **kwargs):
    return subprocess.run(COMMANDS[name] + [str(a) for a in args], capture_output=True,
                          text=True, cwd=ROOT, timeout=600, **kwargs)


@pytest.mark.parametrize("name", list(COMMANDS))
@pytest.mark.parametrize("seed", ["4294967297", "2147483648", "-1"])
def test_seed_out_of_the_fmi_integer_range_is_refused(name, seed, tmp_path):
    proc = command(name, "--seed", seed, "--out", tmp_path / "out")
    err = one_line_error(proc)
    assert f"seed {seed} is out of range: must be an integer in [0, 2147483647]" in err
    assert not (tmp_path / "out").exists()


# -- 3. a run's folder holds that run's files only ----------------------------------------
SHORT = ("--surface", "flat", "--length", "0.3", "--speed", "800", "--quiet")
#: A soil so soft that the wheels sink to the axle at once: WheelSoil discards the step.
SINKS = ("--set", "wheels.soil.kphi=2000", "--set", "wheels.soil.kc=0")


def summary_of(folder):
    return json.loads((Path(folder) / "summary.json").read_text())


def leftovers(parent):
    """Temporary folders left beside the output folders."""
    return [p.name for p in Path(parent).iterdir() if ".partial-" in p.name or ".old-" in p.name]


def test_default_folders_are_named_by_the_case(tmp_path):
    for seed in ("1", "2"):
        proc = run(*SHORT, "--direct", "--seed", seed, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    folders = sorted(p.name for p in (tmp_path / "results").iterdir())
    assert [f.rsplit("-", 1)[0] for f in folders] == ["flat-800mh-seed1", "flat-800mh-seed2"]
    assert [summary_of(tmp_path / "results" / f)["seed"] for f in folders] == [1, 2]
    # the same case goes to the same folder, another length to another
    assert run(*SHORT, "--direct", "--seed", "1", cwd=tmp_path).returncode == 0
    assert run(*SHORT, "--direct", "--seed", "1", "--length", "0.4", cwd=tmp_path).returncode == 0
    assert len(list((tmp_path / "results").iterdir())) == 3


def test_failed_run_replaces_the_earlier_run_whole(tmp_path):
    out = tmp_path / "out"
    assert run(*SHORT, "--direct", "--out", out).returncode == 0
    assert (out / "acceleration.png").exists() and summary_of(out)["status"] == "done"
    proc = subprocess.Popen(RUN + [*SHORT, "--direct", *SINKS, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    stderr = proc.communicate(timeout=600)[1]
    assert proc.returncode == 1, stderr
    assert alone(proc)  # its plots' process ended with it
    assert summary_of(out)["status"] == "failed" and not summary_of(out)["complete"]
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]
    assert leftovers(tmp_path) == []


def test_folder_with_files_that_are_not_a_runs_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    proc = run(*SHORT, "--direct", "--out", tmp_path)
    err = one_line_error(proc)
    assert "holds files that are not a run's (notes.txt)" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_full_disk_leaves_the_earlier_run_and_exits_1(tmp_path, monkeypatch, capsys):
    import errno

    from cosim import run as run_module
    from cosim.outputs import time_series
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": true}')

    def full(*args, **kwargs):  # (the CSV as it streams: the plots are drawn elsewhere)
        raise OSError(errno.ENOSPC, "No space left on device", "timeseries.csv")
    monkeypatch.setattr(time_series.TableWriter, "write", full)
    assert run_module.main([*SHORT, "--direct", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: No space left on device: timeseries.csv") and \
        err.count("\n") == 1
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert summary_of(out) == {"earlier": True}
    assert leftovers(tmp_path) == []


# -- 4. summary.json says what ran --------------------------------------------------------
def test_summary_says_what_ran_and_reruns_bit_for_bit(tmp_path):
    import hashlib

    from cosim.build import BUILD_DIR, fmu_scripts, source_hash
    proc = run("--surface", "rough_mare", "--length", "0.3", "--speed", "800", "--seed", "5",
               "--soil", "lrv_medium", "--set", "wheels.soil.c=150", "--quiet",
               "--out", tmp_path / "a")
    assert proc.returncode == 0, proc.stderr
    summary = summary_of(tmp_path / "a")
    assert (summary["surface"], summary["seed"], summary["soil"]) == ("rough_mare", 5, "lrv_medium")
    assert summary["settings"] == {"wheels": {"soil.c": 150.0}}
    assert summary["backend"] == "fmi" and summary["ssp"] is None
    assert summary["communication_step_s"] == 0.0025 and summary["length_m"] == 0.3
    assert summary["rover"] == "planar" and set(summary["fmus"]) == {
        "TerrainProfile", "WheelSoil", "RoverPlanar"}  # the FMUs the planar run used
    for name, script in fmu_scripts().items():
        if name not in summary["fmus"]:
            continue
        built = (BUILD_DIR / f"{name}.fmu").read_bytes()
        assert summary["fmus"][name] == {"sha256": hashlib.sha256(built).hexdigest(),
                                         "source_sha256": source_hash(script)}
    assert len(summary["model_version"]) == 64
    words = summary["rerun"].split()
    assert words[:2] == ["python", "cosim/run.py"]
    again = run(*words[2:], "--quiet", "--out", tmp_path / "b")
    assert again.returncode == 0, again.stderr
    assert ((tmp_path / "a" / "timeseries.csv").read_bytes()
            == (tmp_path / "b" / "timeseries.csv").read_bytes())
    assert summary_of(tmp_path / "b") == summary


def test_summary_names_the_default_soil(tmp_path):
    """WheelSoil's soil.set starts at code 0: the first soil set."""
    from fmpy import read_model_description

    from cosim import master
    from cosim.build import ensure_fmu
    md = read_model_description(str(ensure_fmu("WheelSoil")))
    start = next(v.start for v in md.modelVariables if v.name == "soil.set")
    assert run(*SHORT, "--direct", "--out", tmp_path).returncode == 0
    assert master.soil_codes()[summary_of(tmp_path)["soil"]] == int(start)


# -- 5. user and environment errors: one line, before any work ---------------------------
def test_no_c_compiler_is_one_line_and_exit_1(tmp_path, monkeypatch, capsys):
    from cosim import build, master, run as run_module

    def no_compiler(*args, **kwargs):
        raise RuntimeError("building the FMUs needs a C compiler (cc or gcc) for "
                           "status_shim.c; install gcc")
    monkeypatch.setattr(build, "ensure_fmu", no_compiler)
    monkeypatch.setattr(master, "ensure_fmu", no_compiler)
    assert run_module.main([*SHORT, "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err == ("error: building the FMUs needs a C compiler (cc or gcc) for "
                   "status_shim.c; install gcc\n")
    assert not (tmp_path / "out").exists() and leftovers(tmp_path) == []


@pytest.mark.parametrize("args, message", [
    (["paper_cases", "--length", "0"], "error: length 0.0 m is out of range: must be > 0"),
    (["paper_cases", "--step", "1"], "error: communication step 1.0 s is out of range"),
    (["terrain", "--out", "FILE"], "is not writable: it is a file, not a folder"),
    (["wheel_soil_plots", "--out", "FILE"], "is not writable: it is a file, not a folder"),
    (["lunar_terrain", "--size", "100000", "--resolution", "0.01", "--out", "OUT"],
     "error: a grid of 10000001 x 10000001 points needs about"),
    # issue 25, defect 8: these were tracebacks
    (["lunar_terrain", "--size", "1e308", "--out", "OUT"],
     "error: landing-area extent 1e+308 m at grid resolution 0.05 m is inf cells across"),
    (["lunar_terrain", "--size", "5", "--sigma", "1e200", "--out", "OUT"],
     "error: fBm sigma 1e+200 m is out of range: must be in [0, 1000] m"),
])
def test_user_errors_of_the_other_commands_are_one_line(args, message, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    name, *rest = args
    rest = [str(blocker) if a == "FILE" else str(tmp_path / "out") if a == "OUT" else a
            for a in rest]
    if "--out" not in rest:
        rest += ["--out", str(tmp_path / "out")]
    commands = {**COMMANDS, "wheel_soil_plots": [sys.executable, "-m", "cosim.wheel_soil_plots"]}
    proc = subprocess.run(commands[name] + rest, capture_output=True, text=True, cwd=ROOT,
                          timeout=120)
    assert message in one_line_error(proc)
    assert blocker.read_text() == "" and not (tmp_path / "out").exists()


@pytest.mark.parametrize("module, owner, writer, args", [
    ("terrain", "cosim.terrain", "write_csv", ["--surface", "flat"]),
    ("lunar_terrain", "numpy", "save", ["--size", "4", "--resolution", "0.2"]),
    ("lunar_terrain", "cosim.lunar_terrain", "write_table", ["--size", "4", "--resolution", "0.2"]),
])
def test_a_full_disk_leaves_no_truncated_file(module, owner, writer, args, tmp_path,
                                              monkeypatch, capsys):
    """Issue 25, defect 11: a full disk left a truncated CSV or .npy (and lunar_terrain
    exited 2): the writer fills part of its file, then the disk is full."""
    import errno
    import importlib
    command = importlib.import_module(f"cosim.{module}")

    def full(path, *a, **kw):
        with open(path, "w") as f:
            f.write("part of a fil")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))
    monkeypatch.setattr(importlib.import_module(owner), writer, full)
    assert command.main([*args, "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: No space left on device") and err.count("\n") == 1
    left = [p.name for p in (tmp_path / "out").iterdir()]
    assert not any(p.startswith(".") for p in left)   # no partial file
    for name in left:                                  # what is there is whole
        assert (tmp_path / "out" / name).read_bytes() != b"part of a fil"


def test_a_full_disk_leaves_no_partial_archive(tmp_path, monkeypatch, capsys):
    """Issue 25, defect 11: ssp write left rover.ssp.partial and exited 2."""
    import errno
    import zipfile

    from cosim.ssp import __main__ as ssp_command

    def full(self, *a, **kw):
        raise OSError(errno.ENOSPC, "No space left on device", "rover.ssp")
    monkeypatch.setattr(zipfile.ZipFile, "writestr", full)
    assert ssp_command.main(["write", "--out", str(tmp_path / "rover.ssp")]) == 1
    assert capsys.readouterr().err == "error: No space left on device: rover.ssp\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("module, writer, args", [
    ("terrain", "write_csv", ["--surface", "flat"]),
    ("studies.wheel_soil_plots", "plot_drawbar_pull", []),
])
def test_full_disk_is_one_line_and_exit_1(module, writer, args, tmp_path, monkeypatch, capsys):
    import errno
    import importlib
    command = importlib.import_module(f"cosim.{module}")

    def full(*a, **kw):
        raise OSError(errno.ENOSPC, "No space left on device", "out/x")
    monkeypatch.setattr(command, writer, full)
    assert command.main([*args, "--out", str(tmp_path)]) == 1
    assert capsys.readouterr().err == "error: No space left on device: out/x\n"


# -- 6. Ctrl-C ----------------------------------------------------------------------------
def test_ctrl_c_says_interrupted_keeps_the_earlier_run_and_exits_130(tmp_path):
    import signal
    import time
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": true}')
    proc = subprocess.Popen(RUN + ["--length", "80", "--speed", "100", "--quiet", "--out",
                                   str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    time.sleep(6.0)  # the FMUs are loaded and stepping (the run takes 9 s or more)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert alone(proc)  # its plots' process ended with it
    assert stderr.startswith("interrupted: ") and stderr.count("\n") == 1, stderr
    assert "Traceback" not in stderr and "fatal" not in stderr
    assert summary_of(out) == {"earlier": True} and leftovers(tmp_path) == []


def test_paper_cases_interrupted_keeps_the_cases_run(tmp_path):
    from cosim import cli, master
    from cosim.studies import paper_cases
    cases = [master.Case(surface="flat", speed=800.0, length=0.3) for _ in range(2)]
    flag = cli.InterruptFlag()

    def echo(line):  # after the first case: Ctrl-C
        flag.caught = True
    with pytest.raises(cli.Interrupted) as info:
        paper_cases.run_cases(tmp_path, cases, echo=echo, flag=flag)
    assert [(s, v) for s, v, _ in info.value.rows] == [("flat", 800.0)]
    assert summary_of(tmp_path / "flat_800")["status"] == "done"
    assert leftovers(tmp_path) == []


def test_paper_cases_failed_case_replaces_its_folder_whole(tmp_path):
    from cosim import master
    from cosim.studies import paper_cases
    folder = tmp_path / "flat_800"
    folder.mkdir()
    (folder / "summary.json").write_text('{"earlier": true}')
    (folder / "forces.png").write_bytes(b"earlier")
    sinks = master.Case(surface="flat", speed=800.0, length=0.3,
                        settings={"wheels": {"soil.kphi": 2000.0, "soil.kc": 0.0}})
    rows = paper_cases.run_cases(tmp_path, [sinks], echo=lambda line: None)
    assert isinstance(rows[0][2], str) and "failed at t = " in rows[0][2]
    assert summary_of(folder)["status"] == "failed"
    assert sorted(p.name for p in folder.iterdir()) == ["summary.json", "timeseries.csv"]


# -- 9. where the files go ----------------------------------------------------------------
def test_out_is_the_folder_however_it_is_written(tmp_path):
    for out in ("results", "./results"):
        proc = run(*SHORT, "--direct", "--out", out, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout == ""
        assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
        assert summary_of(tmp_path / "results")["status"] == "done"


@pytest.mark.parametrize("name", ["run", "paper_cases", "terrain", "lunar_terrain",
                                  "wheel_soil_plots", "experiment"])
def test_empty_out_is_refused(name, tmp_path):
    commands = {**COMMANDS, "wheel_soil_plots": [sys.executable, "-m", "cosim.wheel_soil_plots"],
                "experiment": [sys.executable, "-m", "cosim.experiment", "run",
                               str(ROOT / "experiments" / "paper_study.toml")]}
    proc = subprocess.run(commands[name] + ["--out", ""], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert "output folder '' is empty" in one_line_error(proc)
    assert list(tmp_path.iterdir()) == []


# -- 7. loading the FMUs leaves nothing in the temporary folder --------------------------
LOAD_FMUS = """
from cosim.build import ensure_fmu
from cosim.fmi_host import FmuInstance, unpacked
for name in ("TerrainProfile", "WheelSoil", "RoverPlanar"):
    FmuInstance(ensure_fmu(name), name).close()
    print(unpacked(ensure_fmu(name))[1])
"""


def test_loading_the_fmus_leaves_the_temporary_folder_empty(tmp_path):
    import hashlib
    import os

    from cosim.build import BUILD_DIR
    from cosim.fmi_host import UNPACKED
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp), "PYTHONPATH": f"{ROOT / 'fmus'}:{ROOT}"}
    folders = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", LOAD_FMUS], capture_output=True,
                              text=True, env=env, timeout=300)
        assert proc.returncode == 0, proc.stderr
        folders.append(proc.stdout.split())
        assert list(tmp.iterdir()) == []
    assert folders[0] == folders[1]  # extracted once, found the second time
    for name, folder in zip(("TerrainProfile", "WheelSoil", "RoverPlanar"), folders[0]):
        digest = hashlib.sha256((BUILD_DIR / f"{name}.fmu").read_bytes()).hexdigest()[:32]
        assert Path(folder) == UNPACKED / digest
        assert (Path(folder) / "modelDescription.xml").is_file()


# -- 8. the workers of a sweep end with it -------------------------------------------------
LONG_SPEC = """
[experiment]
name = "long"
backend = "direct"
[fixed]
length = 30.0
speed = 100.0
surface = "flat"
[factors]
seed = { first = 1, last = 4 }
"""


def children(pid):
    """Pids of the live processes whose parent is ``pid``."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_kill_9_of_a_sweep_ends_its_workers(tmp_path):
    import signal
    import time
    spec = tmp_path / "long.toml"
    spec.write_text(LONG_SPEC)
    sweep = subprocess.Popen([sys.executable, "-m", "cosim.experiment", "run", str(spec),
                              "--workers", "2", "--out", str(tmp_path / "out"), "--quiet"],
                             cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # the two workers and the resource tracker
            workers = children(sweep.pid)
            if len(workers) >= 3 and list((tmp_path / "out" / "runs").glob("*.partial-*")):
                break
            time.sleep(0.5)
        else:
            pytest.fail("the sweep did not start its workers")
        time.sleep(2.0)  # inside the runs
        sweep.send_signal(signal.SIGKILL)
        sweep.wait(timeout=30)
        deadline = time.monotonic() + 10
        while any(alive(p) for p in workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(alive(p) for p in workers)
    finally:
        import os
        try:
            os.killpg(sweep.pid, signal.SIGKILL)  # what is left of the test's own processes
        except ProcessLookupError:
            pass


# -- 9. units in the CSV header ----------------------------------------------------------
def test_csv_header_gives_every_unit(tmp_path):
    import re

    from cosim import master
    assert run(*SHORT, "--direct", "--out", tmp_path).returncode == 0
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    names = [re.fullmatch(r'"(.+) \[(.+)\]"', h).groups() for h in header]
    assert [n for n, _ in names] == master.record_columns()
    units = dict(names)
    assert (units["time"], units["rover.chassis.az"], units["wheel2.force.z"],
            units["wheel3.slip"], units["terrain.slope[1]"]) == ("s", "m/s2", "N", "1", "rad")


@pytest.mark.parametrize("command", [
    ["cosim/run.py", "--surface", "flat", "--length", "0.3"],
    # a long section, so that 0.3 s falls in the imports or the work, not the exit
    ["-m", "cosim.terrain", "--surface", "rough_mare", "--length", "2000"],
    ["-m", "cosim.lunar_terrain", "--size", "20", "--resolution", "0.02"],
], ids=["run", "terrain", "lunar_terrain"])
@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_a_signal_while_the_command_starts_is_one_line_and_130(command, signum, tmp_path):
    """Issue 25, defect 9: SIGINT in the first 0.3 s (the modules importing) gave a
    traceback, SIGTERM status 143; cosim.terrain and cosim.lunar_terrain handled neither."""
    import signal
    import time
    proc = subprocess.Popen([sys.executable, *command, "--out", str(tmp_path / "out")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)  # while the modules import (earlier, Python itself may not be up)
    proc.send_signal(getattr(signal, signum))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("interrupted")
    assert not [p for p in tmp_path.rglob("*") if ".partial" in p.name]


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_a_caught_interrupt_leaves_the_exit_status_to_the_command(signum, tmp_path):
    """CI of issue 25: a SIGTERM reached `python -m cosim.terrain` while a compiled
    module ran Python code through PyRun_String (scipy importing); the command caught the
    KeyboardInterrupt, said "interrupted" and returned 130, and CPython still ended the
    process by SIGINT (-2), as it does after an unhandled KeyboardInterrupt. The same
    path, made deterministic: the signal arrives inside PyRun_SimpleString."""
    (tmp_path / "interrupted_inside_c.py").write_text(
        "import ctypes, sys\n"
        "from cosim import cli\n"
        "cli.quiet_interrupts()\n"
        "cli.interrupts_raise()\n"
        "ctypes.pythonapi.PyRun_SimpleString(\n"
        f"    b'import os, signal; os.kill(os.getpid(), signal.{signum})')\n"
        "sys.exit(cli.files_interrupted())\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    proc = subprocess.run([sys.executable, "-m", "interrupted_inside_c"], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 130, proc.stderr
    assert "interrupted" in proc.stderr.splitlines()[-1]


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_an_interrupt_inside_an_import_waits_for_the_import(signum, tmp_path):
    """A fresh clone's suite: SIGTERM reached `python -m cosim.terrain` while matplotlib's
    ft2font (a compiled module) initialized; the interrupt raised there left it half
    made, and CPython aborted at exit (status -6, "Fatal Python error"). The interrupt
    is now raised once the import is done: here a module that signals its own process
    while it imports is imported whole, and the command still ends with 130."""
    (tmp_path / "signals_while_imported.py").write_text(
        "import os, signal, time\n"
        f"os.kill(os.getpid(), signal.{signum})\n"
        "time.sleep(0.3)\n"
        "done = True\n")
    (tmp_path / "imports_it.py").write_text(
        "import sys, time\n"
        "from cosim import cli\n"
        "cli.quiet_interrupts()\n"
        "cli.interrupts_raise()\n"
        "try:\n"
        "    import signals_while_imported\n"
        "    time.sleep(10)\n"
        "except KeyboardInterrupt:\n"
        "    whole = getattr(sys.modules.get('signals_while_imported'), 'done', False)\n"
        "    print('imported whole:', whole, file=sys.stderr)\n"
        "    sys.exit(cli.files_interrupted())\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    proc = subprocess.run([sys.executable, "-m", "imports_it"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 130, proc.stderr
    assert "imported whole: True" in proc.stderr


def test_rigid_reference_names_an_output_folder_it_cannot_write(tmp_path):
    """Issue 25, defect 8: `--out` a file was a traceback after the first case."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = subprocess.run([sys.executable, "-m", "cosim.rigid_reference", "--out", str(blocker)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2
    assert "is not writable: it is a file, not a folder" in one_line_error(proc)
