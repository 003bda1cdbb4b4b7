"""The system's SSP in co-simulation engines we did not write, compared with our master:
in the engines' own (Jacobi) exchange they give its numbers, and that exchange is within
the master's own step spread of its Gauss-Seidel one.

Engines: Ecos (ecospy, and its ``ecos`` command-line program: a host that is not
Python), the Open Simulation Platform's libcosim (libcosimpy), and fmpy's SSP support.
docs/interoperability.md explains the schemes, the differences and the tolerances.

Every engine runs in its own Python process (``python tests/test_engines_ssp.py run
ENGINE SSP SET STEP OUT``): the FMUs import their Python modules into the host process,
which must not leak into the test process, and libcosim aborts its process when an FMU
fails. ``python tests/test_engines_ssp.py compare STEP [FMU_FOLDER]`` prints the
comparison for another communication step (the figures of docs/interoperability.md),
optionally with the FMUs of another build; ``python tests/test_engines_ssp.py archive
FOLDER`` the comparison on the whole default case of the standard archive.
"""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
for _path in (ROOT / "fmus", ROOT):
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))

import pytest  # noqa: E402

from cosim import master  # noqa: E402
from cosim.ssp.cases import DEFAULT_SET, standard_cases, standard_step  # noqa: E402
from cosim.ssp.rover import simulate_ssp  # noqa: E402
from cosim.ssp.write import write_ssp  # noqa: E402

#: Communication step of the comparison [s]: the one the archive declares
#: (docs/interoperability.md); the master runs the same step.
STEP = standard_step()
STOP = 30.0                # s of simulated time
#: The analysis window of the compared case: from 1.5 s after the front wheel's arrival
#: on the rough section (its 2 m run-in, as the archive's default case) to STOP. Before
#: it: the start-up, in which the wheels spin up and the rover settles, a history each
#: engine's first steps shape differently (fmpy's simulate_ssp starts every connector at
#: 0.0), and since the soil remembers (issue 24) that history stays in the ruts the
#: wheels behind roll in: in the run-in the middle and rear wheels pass the start craters
#: of the wheels ahead, the rear wheels the front wheels' from 18.0 to 19.1 s (the 1 m
#: wheelbase at 200 m/h), where since the wheel's own memory is the tip circle's depth
#: the spatial rear wheels lose their load for 20 ms (our master's peak 1.11 m/s2 at
#: 18.03 s, libcosim's 0.72; from 19.5 s both read 0.56 to 0.58 m/s2).
WINDOW = (19.5, STOP)      # s
COMPARED = "rough_mare_200"
OTHER = "flat_100"
NAMES = ("chassis.z", "chassis.az", "chassis.vx")
#: What the Jacobi exchange (the engines', cosim.master) costs over WINDOW against the
#: master's own Gauss-Seidel exchange, held to the order of the master's own spread over
#: that window, where halving its step moves the RMS by -8.3 % (0.144 to 0.132 m/s2 at
#: 0.625 / 0.3125 ms) and the peak by -21.9 % (0.959 to 0.749 m/s2; docs/interoperability.md).
#: Measured at the archive's step since the wheels take the terrain's plane to their own
#: abscissa (WheelSoil's ground.from_x; docs/architecture.md, "The hosts' exchanges"):
#: +8.6 % and -14.9 % (before: +7.0 % and -8.7 %); at 0.3125 ms +5.5 % and +2.2 %.
RMS_TOLERANCE = 0.10       # relative, RMS of chassis.az
PEAK_TOLERANCE = 0.22      # relative, largest |chassis.az|
#: m, largest difference of chassis.z: 0.20 mm between the exchanges, the ruts' depths
#: differing (issue 24).
Z_TOLERANCE = 0.5e-3
#: The factors fmpy's simulate_ssp gets on those tolerances against the master's Jacobi
#: exchange: it starts without an initialization exchange, every connector at 0.0, and
#: so presses other start craters (measured: -1.0 % in RMS, +2.3 % in peak, 0.46 mm).
FMPY_FACTOR = {"rms": 1.0, "peak": 1.0, "dz": 2.0}
ENGINES = ("ecos", "libcosim", "fmpy")


def engine_cases(step=STEP):
    """The two parameter sets of the engines' SSP: the compared case (the default, so
    that libcosim, which applies the first binding, runs it) and one to check that Ecos
    selects sets by name. The rough case has the archive's 2 m flat run-in."""
    rough = master.Case(surface="rough_mare", speed=200.0, length=1.0, seed=1, step=step)
    flat = master.Case(surface="flat", speed=100.0, length=1.0, seed=1, step=step,
                       settings={"terrain": {"run_in": 0.0}})
    return {COMPARED: rough, OTHER: flat}


# -- the engines (each called in its own process by __main__) -----------------------------
def run_ours(path, set_name, step, exchange="gauss-seidel"):
    """The master on the SSP's FMUs: rows at t_k = k h."""
    _, result = simulate_ssp(path, set_name, max_time=STOP, exchange=exchange)
    assert result.case.step == step
    return result["time"], np.column_stack([result[f"rover.{n}"] for n in NAMES])


def run_jacobi(path, set_name, step):
    """The master on the SSP's FMUs in the Jacobi exchange (cosim.master), the engines'."""
    return run_ours(path, set_name, step, "jacobi")


def run_ecos(path, set_name, step):
    """ecospy: values read before each step are those at t_k."""
    from ecospy import EcosSimulation
    sim = EcosSimulation(step, ssp_path=str(path))
    try:
        sim.init(parameter_set=set_name)
        t, rows = [], []
        for _ in range(int(round(STOP / step)) + 1):
            t.append(sim.get_time())
            rows.append([sim.get_real(f"rover::{n}") for n in NAMES])
            sim.step()
        sim.terminate()
    finally:
        sim.free()
    return np.array(t), np.array(rows)


def run_ecos_sets(path, set_name, step):
    """Terrain surface code and speed command [m/h] after Ecos's init with ``set_name``."""
    from ecospy import EcosSimulation
    sim = EcosSimulation(step, ssp_path=str(path))
    try:
        sim.init(parameter_set=set_name)
        values = [sim.get_integer("terrain::surface"),
                  sim.get_real("rover::speed_command") / master.MPH]
        sim.terminate()
    finally:
        sim.free()
    return np.zeros(1), np.array([values])


def run_libcosim(path, set_name, step):
    """libcosimpy: the SSD's first parameter binding of every component is applied
    (``set_name`` must be that set); the last values after a step are those at t_k+1."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    execution = CosimExecution.from_ssp_file(str(path), step_size=int(round(step * 1e9)))
    rover = execution.slave_index_from_instance_name("rover")
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(rover)}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    t, rows = [], []
    for _ in range(int(round(STOP / step))):
        if not execution.step():
            raise RuntimeError(f"libcosim: the step from t = {execution.status().current_time * 1e-9:g} s "
                               f"failed: {get_last_error_message()}")
        t.append(execution.status().current_time * 1e-9)
        rows.append(observer.last_real_values(rover, [refs[n] for n in NAMES]))
    return np.array(t), np.array(rows)


def run_fmpy(path, set_name, step):
    """fmpy.ssp.simulate_ssp as it is: no initialization exchange, every connector
    starts at 0.0 (the wheels cope with that first step, docs/interoperability.md); a row
    labelled t holds the values at t + h."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv
    result = simulate_ssp(str(path), stop_time=STOP, step_size=step,
                          parameter_set=read_ssv(str(path), resource=f"resources/{set_name}.ssv"))
    return result["time"] + step, np.column_stack([result[f"rover.{n}"] for n in NAMES])


# -- running them -----------------------------------------------------------------------
def tbb_library_dir():
    """Folder of ``libtbb.so.12`` as the ``tbb`` wheel installs it (the runtime of the
    Ecos engine; a test dependency, so that no system package is needed), or None."""
    from importlib import metadata
    try:
        files = metadata.files("tbb") or []
    except metadata.PackageNotFoundError:
        return None
    found = [Path(f.locate()).resolve() for f in files if f.name == "libtbb.so.12"]
    return found[0].parent if found else None


def ecospy_binaries():
    """The ecospy wheel's binaries folder, found without importing ecospy (its import
    loads libecosc.so, which needs libtbb.so.12 on the loader's path: engine_env)."""
    from importlib.util import find_spec
    return Path(find_spec("ecospy").origin).parent / "binaries"


def engine_env():
    """The environment of an engine's process: the tbb wheel's library folder first on
    LD_LIBRARY_PATH (ecospy's binaries link libtbb.so.12 and have no search path of
    their own)."""
    env = dict(os.environ)
    folder = tbb_library_dir()
    if folder is not None:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(
            p for p in (str(folder), env.get("LD_LIBRARY_PATH")) if p)
    return env


def test_the_ecos_engine_finds_libtbb_of_the_tbb_wheel():
    """On a machine without the system's libtbb12 the engine's binaries still load: the
    dynamic loader resolves libtbb.so.12 to the wheel's copy."""
    folder = tbb_library_dir()
    assert folder is not None, "the tbb wheel is not installed (pip install -e '.[test]')"
    binaries = ecospy_binaries()
    for binary in ("libecosc.so", "ecos"):
        proc = subprocess.run(["ldd", str(binaries / binary)], env=engine_env(),
                              capture_output=True, text=True, timeout=60)
        line = next(x for x in proc.stdout.splitlines() if "libtbb.so.12" in x)
        assert f"=> {folder}/libtbb.so.12 " in line, line


@pytest.fixture(scope="module")
def engine_ssp(tmp_path_factory):
    return write_ssp(tmp_path_factory.mktemp("engines") / "engines.ssp", engine_cases(),
                         default=COMPARED)


def start(engine, path, set_name, out, step=STEP):
    return subprocess.Popen([sys.executable, __file__, "run", engine, str(path), set_name,
                             repr(step), str(out)], env=engine_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(proc, out, timeout=600):
    log, _ = proc.communicate(timeout=timeout)
    return proc.returncode, log, (np.load(out) if proc.returncode == 0 else None)


def run_all(path, folder, step=STEP, engines=ENGINES):
    """{engine: (returncode, log, npz)} of our master in its two exchanges ("ours",
    "jacobi") and the engines, run concurrently."""
    procs = {e: start(e, path, COMPARED, folder / f"{e}.npz", step)
             for e in ("ours", "jacobi") + engines}
    return {e: finish(p, folder / f"{e}.npz") for e, p in procs.items()}


@pytest.fixture(scope="module")
def runs(engine_ssp, tmp_path_factory):
    return run_all(engine_ssp, tmp_path_factory.mktemp("runs"))


def window_metrics(t, y, t_ref, y_ref):
    """RMS and peak of chassis.az of both, and the largest chassis.z difference [m],
    over WINDOW, the reference interpolated to the engine's sample times."""
    mask = (t >= WINDOW[0] - 1e-9) & (t <= WINDOW[1] + 1e-9)
    if mask.sum() < 2:
        raise ValueError(f"the run ended at t = {t[-1]:g} s, before the window {WINDOW} s")
    ref = np.column_stack([np.interp(t[mask], t_ref, y_ref[:, j]) for j in range(len(NAMES))])
    az, az_ref = y[mask, 1], ref[:, 1]
    return {"rms": float(np.sqrt(np.mean(az ** 2))), "rms_ref": float(np.sqrt(np.mean(az_ref ** 2))),
            "peak": float(np.max(np.abs(az))), "peak_ref": float(np.max(np.abs(az_ref))),
            "dz": float(np.max(np.abs(y[mask, 0] - ref[:, 0])))}


def rover_outputs_during_and_after_initialization():
    """Three rover outputs read in initialization mode and after it."""
    from cosim.build import ensure_fmu
    from cosim.fmi_host import FmuInstance
    rover = FmuInstance(ensure_fmu("RoverPlanar"), "rover")
    names = ["wheel[1].z", "chassis.z", "query[1].x"]
    try:
        rover.enter_initialization()
        during = rover.get(names)
        rover.exit_initialization()
        return during, rover.get(names)
    finally:
        rover.close()


def test_fmus_compute_their_outputs_in_initialization_mode():
    """The engines' initialization reads outputs in initialization mode and passes them
    on (Ecos and libcosim iterate this before exitInitializationMode); the model
    descriptions list every output as an InitialUnknown. A rover that answers 0.0 there
    puts the wheels' centres at z = 0, sunk to the axle, and the wheels reject it."""
    during, after = rover_outputs_during_and_after_initialization()
    assert during == after, (f"outputs in initialization mode {during} differ from those after "
                             f"it {after}")


def compared(runs, engine, reference):
    """window_metrics of run ``engine`` against run ``reference`` (of run_all), after
    checking that both ran."""
    for name in (reference, engine):
        code, log, _ = runs[name]
        assert code == 0, f"{name} failed:\n{log[-3000:]}"
    res, ref = runs[engine][2], runs[reference][2]
    assert np.all(np.isfinite(res["y"]))
    m = window_metrics(res["t"], res["y"], ref["t"], ref["y"])
    assert m["rms_ref"] > 0
    return m


def assert_within(m, rms, peak, dz):
    """The relative RMS and peak differences of window_metrics ``m`` within ``rms`` and
    ``peak``, its largest chassis.z difference within ``dz`` [m]."""
    assert abs(m["rms"] / m["rms_ref"] - 1) <= rms, m
    assert abs(m["peak"] / m["peak_ref"] - 1) <= peak, m
    assert m["dz"] <= dz, m


#: Ecos and libcosim against our master in the Jacobi exchange, their own: the same calls
#: in the same order on the same FMUs, so the same numbers up to the rounding of the
#: time each engine passes (libcosim counts integer nanoseconds). Measured over WINDOW:
#: at the archive's step 7e-9 (Ecos) and 3e-12 (libcosim) relative in RMS, 8e-9 and
#: 3e-12 in peak, 1.4e-13 and 3e-15 m in chassis.z; at 2.5 ms 1e-10 and 2e-11 in RMS.
SAME_EXCHANGE = {"rms": 1e-6, "peak": 1e-6, "dz": 1e-9}


@pytest.mark.parametrize("engine", ("ecos", "libcosim"))
def test_an_engine_gives_the_masters_numbers_in_its_exchange(runs, engine):
    assert_within(compared(runs, engine, "jacobi"), **SAME_EXCHANGE)


def test_fmpy_agrees_with_the_master_in_its_exchange(runs):
    """Within FMPY_FACTOR of the tolerances: its own start (FMPY_FACTOR)."""
    assert_within(compared(runs, "fmpy", "jacobi"),
                  **{k: FMPY_FACTOR[k] * v for k, v in
                     (("rms", RMS_TOLERANCE), ("peak", PEAK_TOLERANCE), ("dz", Z_TOLERANCE))})


def test_the_masters_two_exchanges_agree_within_its_step_spread(runs):
    """What the Jacobi exchange costs at the archive's step (measured: +8.6 % in RMS,
    -14.9 % in peak, 0.20 mm in chassis.z from the Gauss-Seidel exchange), of the order
    of the master's own spread when its step is halved (RMS_TOLERANCE)."""
    assert_within(compared(runs, "jacobi", "ours"), RMS_TOLERANCE, PEAK_TOLERANCE, Z_TOLERANCE)


#: The master's default step, at which the Jacobi exchange once drifted far from the
#: Gauss-Seidel one: since the soil's law reaches below a wheel that has lifted
#: (docs/architecture.md) it reads +5.7 % in RMS over WINDOW (+58 % without the law: the
#: wheel that had lifted met the soil two steps late), +7.4 % since the wheels take the
#: terrain's plane to their own abscissa.
MASTER_STEP = 0.0025


def test_a_jacobi_engine_at_the_masters_step(tmp_path):
    """libcosim gives the master's numbers in its exchange at the master's step too, and
    that exchange is within 10 % of the master's own in RMS."""
    path = write_ssp(tmp_path / "engines.ssp", engine_cases(MASTER_STEP), default=COMPARED)
    runs = run_all(path, tmp_path, MASTER_STEP, ("libcosim",))
    assert_within(compared(runs, "libcosim", "jacobi"), **SAME_EXCHANGE)
    m = compared(runs, "jacobi", "ours")
    assert abs(m["rms"] / m["rms_ref"] - 1) <= 0.1, m


def test_ecos_selects_parameter_sets_by_name(engine_ssp, tmp_path):
    for name, case in engine_cases().items():
        code, log, res = finish(start("ecos_sets", engine_ssp, name, tmp_path / f"{name}.npz"),
                                tmp_path / f"{name}.npz")
        assert code == 0, log[-3000:]
        surface, speed = res["y"][0]
        assert (int(surface), speed) == (master.SURFACES[case.surface], pytest.approx(case.speed))


# -- the ecos command-line engine (the README example) -----------------------------------
#: What the README's recipe runs the ecos program with: no LD_PRELOAD, no PYTHONPATH, no
#: active environment (the FMUs find their Python themselves: fmus/common/python_embed.c);
#: only LD_LIBRARY_PATH names the tbb wheel's libtbb.so.12, which ecos links.
BARE_ENV = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}


def ecos_command(tmp_path):
    """A runnable copy of the ecos program shipped in the ecospy wheel."""
    exe = tmp_path / "ecos"
    shutil.copy(ecospy_binaries() / "ecos", exe)
    exe.chmod(0o755)
    return exe


def run_ecos_cli(exe, ssp_path, cwd, extra_env=None):
    cmd = [str(exe), "simulate", "--path", str(ssp_path), "--stepSize", repr(STEP),
           "--stopTime", repr(STOP), "--parameterSet", COMPARED, "--logLevel", "debug"]
    # TMPDIR: where ecos unpacks the archive (and leaves it), the test's folder
    env = {**BARE_ENV, "TMPDIR": str(cwd), **(extra_env or {})}
    folder = tbb_library_dir()  # the engine's own runtime, not Python's
    if folder is not None:
        env["LD_LIBRARY_PATH"] = str(folder)
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def read_ecos_csv(path):
    """{column: values} of an Ecos CSV ("iterations, time, instance::name[TYPE], ...")."""
    with open(path) as f:
        header = [h.strip() for h in f.readline().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {h.split("[")[0]: data[:, j] for j, h in enumerate(header)}


def test_ecos_command_line_engine_in_a_bare_environment(engine_ssp, runs, tmp_path):
    """The README's example: the ecos program is a host that is not Python, started with
    a bare environment. It exits 0, and its results equal ecospy's (the same engine) to
    the CSV's 6 decimals."""
    exe = ecos_command(tmp_path)
    proc = run_ecos_cli(exe, engine_ssp, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:] + proc.stdout[-3000:]
    log = proc.stdout + proc.stderr
    assert "Wrote CSV data" in log and "fmi2Fatal" not in log and "fmi2Error" not in log
    csv = read_ecos_csv(tmp_path / f"{engine_ssp.stem}.csv")
    assert np.all(csv["rover::chassis.z"] != 0.0)
    code, out, ecos = runs["ecos"]
    assert code == 0, out[-3000:]
    # the CSV's time has 6 significant digits (10.0013 for 10.00125 s): its rows are
    # matched to ecospy's by their step number
    rows = np.searchsorted(np.rint(ecos["t"] / STEP), np.rint(csv["time"] / STEP))
    for j, name in enumerate(NAMES):
        expected = ecos["y"][rows, j]
        assert np.max(np.abs(csv[f"rover::{name}"] - expected)) <= 1.5e-6, name


def test_ecos_command_line_engine_without_a_fitting_python_says_why(engine_ssp, tmp_path):
    """When no interpreter fits, every FMU fails fmi2Instantiate with what it tried and
    the fix. Ecos 0.7.2 shows FMU messages only at debug level and exits 0 regardless, so
    the shim also writes the message to stderr, where the user sees it."""
    exe = ecos_command(tmp_path)
    proc = run_ecos_cli(exe, engine_ssp, tmp_path, {"LUNAR_FMU_PYTHON": "/no/python3"})
    for model in ("TerrainProfile", "WheelSoil", "RoverPlanar"):
        assert re.search(rf"FMU \S*{model}\S*/resources: no usable Python 3\.\d+",
                         proc.stderr), (model, proc.stderr[-3000:])
    assert "LUNAR_FMU_PYTHON: /no/python3 does not exist" in proc.stderr
    assert "Fix: export LUNAR_FMU_PYTHON=" in proc.stderr


def compare(step, fmu_folder=None):
    """Print the agreement of every engine with the master in the Jacobi exchange (the
    engines') and in its own (Gauss-Seidel) at communication step ``step`` [s], with the
    FMUs ``<fmu_folder>/<name>.fmu`` (default: the project's)."""
    import tempfile
    fmus = fmu_folder and {n: Path(fmu_folder) / f"{n}.fmu" for n in set(master.INSTANCES.values())}
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        path = write_ssp(folder / "engines.ssp", engine_cases(step), default=COMPARED,
                             fmus=fmus)
        results = run_all(path, folder, step)
    for reference in ("jacobi", "ours"):
        code, log, ref = results[reference]
        if code != 0:
            print(f"h = {step:g} s: the master ({reference}) failed: "
                  f"{log.strip().splitlines()[-1]}")
            return
    for engine in ("jacobi",) + ENGINES:
        code, log, res = results[engine]
        if code != 0:
            lines = log.strip().splitlines()
            why = next((line for line in reversed(lines) if "Error" in line), lines[-1])
            print(f"h = {step:g} s {engine}: failed: {why[:300]}")
            continue
        references = ("ours",) if engine == "jacobi" else ("jacobi", "ours")
        for reference in references:
            ref = results[reference][2]
            try:
                m = window_metrics(res["t"], res["y"], ref["t"], ref["y"])
            except ValueError as exc:
                print(f"h = {step:g} s {engine}: {exc}")
                break
            print(f"h = {step:g} s {engine} against the master's {EXCHANGE_NAMES[reference]}: "
                  f"az RMS {m['rms']:.4g} m/s2 ({m['rms'] / m['rms_ref'] - 1:+.2e} relative, "
                  f"against {m['rms_ref']:.4g}), peak {m['peak']:.4g} m/s2 "
                  f"({m['peak'] / m['peak_ref'] - 1:+.2e} against {m['peak_ref']:.4g}), "
                  f"largest chassis.z difference {m['dz']:.3g} m")


#: The master's runs by the exchange they name.
EXCHANGE_NAMES = {"jacobi": "Jacobi exchange", "ours": "Gauss-Seidel exchange"}


def compare_archive(folder):
    """Print, for the archive ``python -m cosim.ssp write`` writes (into ``folder``), run
    at the step it declares, set rough_mare_200, our master's peak and RMS of chassis.az
    over its analysis window in each of its exchanges, and every engine's against our
    master in the engine's exchange (Jacobi) and in its own (Gauss-Seidel)."""
    from cosim.outputs import run_summary
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = write_ssp(folder / "rover.ssp", standard_cases())
    reference = {}
    for exchange in master.EXCHANGES:
        _, ours = simulate_ssp(path, DEFAULT_SET, exchange=exchange)
        figures = run_summary.summary(ours)
        if exchange == "gauss-seidel":
            t0, t1 = figures["window_s"]
        window = (ours["time"] >= t0 - 1e-9) & (ours["time"] <= t1 + 1e-9)
        az = ours["rover.chassis.az"][window]
        reference[exchange] = np.max(np.abs(az)), np.sqrt(np.mean(az ** 2))
        print(f"archive step {ours.case.step:g} s, window {t0:.4g} to {t1:.4g} s: ours "
              f"({exchange}) peak {reference[exchange][0]:.4g} m/s2, RMS "
              f"{reference[exchange][1]:.4g} m/s2", flush=True)
    for engine in ENGINES:
        out = folder / f"{engine}.npz"
        code, log, res = finish(subprocess.Popen(
            [sys.executable, __file__, "run", engine, str(path), DEFAULT_SET,
             repr(ours.case.step), str(out), repr(t1 + 0.1)], env=engine_env(),
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True), out, timeout=7200)
        if code != 0:
            print(f"{engine}: failed: {log.strip().splitlines()[-1][:300]}")
            continue
        mask = (res["t"] >= t0 - 1e-9) & (res["t"] <= t1 + 1e-9)
        az = res["y"][mask, 1]
        peak, rms = np.max(np.abs(az)), np.sqrt(np.mean(az ** 2))
        print(f"{engine}: peak {peak:.4g} m/s2, RMS {rms:.4g} m/s2; against ours "
              + ", ".join(f"({e}) {peak / p - 1:+.2e} and {rms / r - 1:+.2e}"
                          for e, (p, r) in reference.items() if e != "feedthrough"),
              flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "compare":
        compare(float(sys.argv[2]), *sys.argv[3:])
    elif sys.argv[1] == "archive":
        compare_archive(sys.argv[2])
    else:
        engine, path, set_name, step, out = sys.argv[2:7]
        if len(sys.argv) > 7:  # the stop time [s], for a run longer than the tests'
            STOP = float(sys.argv[7])
        t, y = globals()[f"run_{engine}"](Path(path), set_name, float(step))
        np.savez(out, t=t, y=y)
        print(json.dumps({"engine": engine, "rows": len(t)}), flush=True)
        # The engine has run and freed its FMUs and the results are written: end without
        # the interpreter's finalization, in which an engine's own threads and libraries
        # are torn down in an order we do not control (once in 27 runs of Ecos on the
        # spatial archive, a segmentation fault after this line; not reproduced since).
        os._exit(0)
