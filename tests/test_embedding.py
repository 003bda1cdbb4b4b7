"""The FMUs in hosts that are not Python, with nothing set by hand, and clean exits.

A small FMI 2.0 host in C (tests/fmi_host/bare_host.c, compiled here) runs each built
FMU in a bare environment (``env -i PATH=/usr/bin:/bin HOME=...``: no LD_PRELOAD, no
PYTHONPATH, no active environment), as the FMI Compliance Checker does; the shim must
find an interpreter itself (fmus/common/python_embed.c), give the same numbers as fmpy,
and fail with a message that names what it tried and the fix when no interpreter fits.
Plain fmpy scripts must leave with exit status 0 (the module-globals reference that
pythonfmu 0.7.0 drops is given back by the shim: status_shim.c).
"""
import gc
import os
import shutil
import subprocess
import sys
import textwrap
import venv
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

from cosim.build import _fmi_headers, ensure_fmu, fmu_scripts, win64_compiler
from cosim.fmi_host import FmuInstance

HERE = Path(__file__).resolve().parent
BARE = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}
STOP, STEP = 0.1, 0.01
#: Processes per FMU in the exit test (100 by hand: LUNAR_EXIT_RUNS=100).
EXIT_RUNS = int(os.environ.get("LUNAR_EXIT_RUNS", "8"))


@pytest.fixture(scope="module")
def bare_host(tmp_path_factory):
    """The C host, compiled with the system compiler (links against no libpython)."""
    out = tmp_path_factory.mktemp("host") / "bare_host"
    compiler = shutil.which("cc") or shutil.which("gcc")
    subprocess.run([compiler, "-O1", "-Wall", "-Wextra", "-Werror", f"-I{_fmi_headers()}",
                    str(HERE / "fmi_host" / "bare_host.c"), "-o", str(out), "-ldl"],
                   check=True)
    return out


@pytest.fixture(scope="module")
def unzipped():
    """{model: (unzip folder, model description, Real output value references)}."""
    out = {}
    for model in fmu_scripts():
        path = ensure_fmu(model)
        md = read_model_description(str(path))
        refs = [v.valueReference for v in md.modelVariables
                if v.causality == "output" and v.type == "Real"]
        out[model] = (Path(extract(str(path))), md, refs)
    return out


def run_bare(host, unzipped, model, extra_env=None):
    folder, md, refs = unzipped[model]
    cmd = [str(host), str(folder), model, md.guid, repr(STOP), repr(STEP)] + [str(r) for r in refs]
    return subprocess.run(cmd, env={**BARE, **(extra_env or {})}, capture_output=True,
                          text=True, timeout=300)


def read_rows(stdout):
    lines = stdout.strip().splitlines()
    return np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_fmu_runs_in_a_bare_c_host_with_fmpys_numbers(bare_host, unzipped, model):
    proc = run_bare(bare_host, unzipped, model)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "embedded Python 3." in proc.stderr
    assert "(the interpreter the FMU was built with)" in proc.stderr
    rows = read_rows(proc.stdout)
    assert rows.shape == (round(STOP / STEP) + 1, 1 + len(unzipped[model][2]))
    folder, md, refs = unzipped[model]
    names = [v.name for v in md.modelVariables if v.valueReference in refs
             and v.causality == "output" and v.type == "Real"]
    ref = simulate_fmu(str(ensure_fmu(model)), stop_time=STOP, step_size=STEP,
                       output_interval=STEP, output=names)
    np.testing.assert_array_equal(rows[:, 0], ref["time"])
    for j, name in enumerate(names, start=1):
        np.testing.assert_array_equal(rows[:, j], ref[name], err_msg=name)


def test_bare_host_exits_cleanly_five_times_in_a_row(bare_host, unzipped):
    """TerrainProfile crashed at exit in 7 of 10 runs of the Compliance Checker (heap
    corruption in Py_FinalizeEx on pythonfmu's interpreter thread) before the shim owned
    the interpreter, and aborted at exit in every run that found no compiled modules in
    the FMU ("free(): corrupted unsorted chunks": pythonfmu's state object released
    twice) before the shim released it first. Each run here starts cold."""
    codes = []
    for _ in range(5):
        for cache in unzipped["TerrainProfile"][0].rglob("__pycache__"):
            shutil.rmtree(cache)
        codes.append(run_bare(bare_host, unzipped, "TerrainProfile").returncode)
    assert codes == [0] * 5


def test_no_fitting_python_fails_instantiation_naming_what_was_tried_and_the_fix(
        bare_host, unzipped, tmp_path):
    proc = run_bare(bare_host, unzipped, "RoverPlanar",
                    {"LUNAR_FMU_PYTHON": str(tmp_path / "no-python")})
    assert proc.returncode == 1
    log = proc.stderr
    assert "fmi2Instantiate returned NULL" in log
    assert "[error] bare: no usable Python 3." in log and "with pymunk" in log
    assert f"LUNAR_FMU_PYTHON: {tmp_path / 'no-python'} does not exist" in log
    assert "Fix: export LUNAR_FMU_PYTHON=" in log
    assert "-m pip install -r " in log and "/resources/requirements.txt" in log
    assert proc.stdout == ""  # no results at all, not a table of zeros


@pytest.fixture(scope="module")
def venvs(tmp_path_factory):
    """Two virtual environments of this Python: one that sees its packages
    (--system-site-packages) and one that has none."""
    root = tmp_path_factory.mktemp("venvs")
    venv.EnvBuilder(system_site_packages=True).create(root / "full")
    venv.EnvBuilder().create(root / "empty")
    return root / "full", root / "empty"


def test_an_active_virtual_environment_is_chosen(bare_host, unzipped, venvs):
    full, _ = venvs
    proc = run_bare(bare_host, unzipped, "RoverPlanar", {"VIRTUAL_ENV": str(full)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"{full}/bin/python (VIRTUAL_ENV)" in proc.stderr


def test_an_environment_without_the_requirements_is_passed_over(bare_host, unzipped, venvs):
    _, empty = venvs
    proc = run_bare(bare_host, unzipped, "RoverPlanar", {"VIRTUAL_ENV": str(empty)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "(the interpreter the FMU was built with)" in proc.stderr
    proc = run_bare(bare_host, unzipped, "RoverPlanar",
                    {"LUNAR_FMU_PYTHON": str(empty / "bin" / "python")})
    assert proc.returncode == 1
    assert f"LUNAR_FMU_PYTHON: {empty}/bin/python cannot import pymunk" in proc.stderr


def test_a_launcher_script_may_name_the_interpreter(bare_host, unzipped, tmp_path):
    """LUNAR_FMU_PYTHON may name a launcher (a pyenv shim, a wrapper script) of a
    Python that fits: the probe runs through it, and libpython is the interpreter's."""
    launcher = tmp_path / "python-launcher"
    launcher.write_text(f"#!/bin/sh\nexec {sys.executable} \"$@\"\n")
    launcher.chmod(0o755)
    proc = run_bare(bare_host, unzipped, "WheelSoil", {"LUNAR_FMU_PYTHON": str(launcher)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"{launcher} (LUNAR_FMU_PYTHON)" in proc.stderr


def test_a_preloaded_libpython_is_used_and_finalisation_is_left_out(bare_host, unzipped):
    """The old recipe (LD_PRELOAD of libpython) still works: the shim initialises the
    preloaded library itself, so it is never finalised on pythonfmu's thread."""
    import sysconfig
    lib = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    if not lib.is_file():
        pytest.skip("this Python has no shared libpython")
    codes = []
    for _ in range(3):
        proc = run_bare(bare_host, unzipped, "TerrainProfile", {"LD_PRELOAD": str(lib)})
        codes.append(proc.returncode)
        assert "libpython preloaded by the host" in proc.stderr, proc.stderr[-2000:]
    assert codes == [0] * 3


def referrer_deficit(module):
    """Reference count of a module's globals minus the references the garbage collector
    can see: constant while nobody drops a reference that is not theirs."""
    gc.collect()
    d = sys.modules[module].__dict__
    return len(gc.get_referrers(d)) - (sys.getrefcount(d) - 1)


def test_instantiation_keeps_the_model_modules_globals_references():
    """pythonfmu 0.7.0 drops one reference to the model module's globals per
    fmi2Instantiate (a Py_DECREF of a borrowed reference), which frees them while in use;
    the shim gives it back."""
    path = ensure_fmu("WheelSoil")
    instances = [FmuInstance(path, "balance0")]
    try:
        first = referrer_deficit("WheelSoil")
        instances += [FmuInstance(path, f"balance{k}") for k in range(1, 5)]
        assert referrer_deficit("WheelSoil") == first
    finally:
        for inst in instances:
            inst.close()


PLAIN_SCRIPT = textwrap.dedent("""
    import sys
    from fmpy import simulate_fmu
    simulate_fmu(sys.argv[1], stop_time=0.1, step_size=0.01)
""")


LEFT_TO_THE_EXIT = textwrap.dedent("""
    import atexit, gc, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def check():  # registered before the FMU loads: runs after its exit handlers
        rovers = [o for o in gc.get_objects() if type(o).__name__ == "PlanarRover"]
        print("left in the spaces:",
              [(len(r.space.bodies), len(r.space.constraints)) for r in rovers])

    atexit.register(check)
    md = read_model_description(sys.argv[1])
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1]),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="rover")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(4):
        fmu.doStep(k * 0.0025, 0.0025)
""")


def test_a_rover_left_to_the_exit_has_its_space_emptied_first(tmp_path):
    """A host that never frees the instance (PyFMI frees its models only as the
    interpreter clears its modules): the rover's joints and bodies leave its pymunk
    space at the interpreter's exit, before the last garbage collection, whose arbitrary
    order of pymunk's finalizers segfaulted a PyFMI script (docs/interoperability.md,
    "The crashes at exit"; without the exit handler: 6 bodies and 6 joints left)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", LEFT_TO_THE_EXIT,
                           str(ensure_fmu("RoverPlanar"))], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "left in the spaces: [(0, 0)]" in proc.stdout, proc.stdout


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_plain_fmpy_scripts_exit_cleanly(model, tmp_path):
    """A user's script, with the interpreter's whole teardown: status 0 every time."""
    path = str(ensure_fmu(model))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(_):
        return subprocess.run([sys.executable, "-c", PLAIN_SCRIPT, path], cwd=tmp_path,
                              env=env, capture_output=True, text=True, timeout=300)

    with ThreadPoolExecutor(2) as pool:
        procs = list(pool.map(run, range(EXIT_RUNS)))
    failures = [(p.returncode, p.stderr[-500:]) for p in procs if p.returncode != 0]
    assert failures == []


def dll_exports_and_imports(objdump, dll):
    """({exported fmi2 names}, {imported DLL names, lower case}) of a win64 DLL."""
    dump = subprocess.run([str(objdump), "-p", str(dll)], capture_output=True, text=True,
                          check=True).stdout
    exported = {line.split()[-1] for line in dump.splitlines()
                if line.strip().startswith("[") and line.split()[-1].startswith("fmi2")}
    imported = {line.split()[-1].lower() for line in dump.splitlines() if "DLL Name:" in line}
    return exported, imported


@pytest.mark.skipif(win64_compiler() is None, reason="no win64 cross compiler")
def test_win64_binary_is_the_status_shim_with_every_fmi_function(tmp_path):
    """The win64 binary is our shim (cross-compiled) in front of pythonfmu's DLL: it
    exports the FMI 2.0 co-simulation functions pythonfmu's own DLL exports (34) and
    loads nothing beyond the Windows kernel and C runtime (Python comes in with
    pythonfmu's DLL, which imports python3.dll)."""
    import zipfile
    objdump = Path(win64_compiler()).with_name("x86_64-w64-mingw32-objdump")
    with zipfile.ZipFile(ensure_fmu("WheelSoil")) as fmu:
        for name in ("WheelSoil.dll", "pythonfmu-export.dll"):
            (tmp_path / name).write_bytes(fmu.read(f"binaries/win64/{name}"))
    ours, our_imports = dll_exports_and_imports(objdump, tmp_path / "WheelSoil.dll")
    theirs, their_imports = dll_exports_and_imports(objdump, tmp_path / "pythonfmu-export.dll")
    assert len(theirs) == 34 and ours == theirs
    assert our_imports <= {"kernel32.dll", "msvcrt.dll"}, our_imports
    assert "python3.dll" in their_imports


#: A host's own step sequence (issue 26): 5 ms steps, one of 1e-6 s, one of 1.24e-10 s
#: (the last step of a host that sums its time, 0.005 x 43200 = 215.99999999987605), one
#: of 1 ms, the time the running sum of the steps.
ODD_STEPS = [0.005] * 60 + [1e-6] + [0.005] * 20 + [1.24e-10] + [1e-3] + [0.005] * 20


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_a_c_host_with_its_own_step_sequence_gets_ok_and_fmpys_numbers(bare_host, unzipped,
                                                                       model, tmp_path):
    """Every step of the sequence, 1e-6 s and 1.24e-10 s included, returns fmi2OK in the
    C host (no warning, no discard), with the numbers fmpy's FMU2Slave gets for the same
    calls in this process."""
    from fmpy.fmi2 import FMU2Slave
    folder, md, refs = unzipped[model]
    steps = tmp_path / "steps.txt"
    steps.write_text("".join(f"{h!r}\n" for h in ODD_STEPS))
    stop = sum(ODD_STEPS)
    cmd = [str(bare_host), str(folder), model, md.guid, repr(stop), f"@{steps}"] + \
        [str(r) for r in refs]
    proc = subprocess.run(cmd, env=BARE, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert not [line for line in proc.stderr.splitlines()
                if line.startswith(("[warning]", "[discard]", "[error]"))], proc.stderr[-3000:]
    rows = read_rows(proc.stdout)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(folder), instanceName="bare",
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0, stopTime=stop)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        t, expected = 0.0, [[0.0] + fmu.getReal(refs)]
        for h in ODD_STEPS:
            fmu.doStep(t, h)
            t += h
            expected.append([t] + fmu.getReal(refs))
        fmu.terminate()
    finally:
        fmu.freeInstance()
    np.testing.assert_array_equal(rows, np.array(expected))
