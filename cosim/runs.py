"""One run of the system, whoever starts it (cosim/run.py, a sweep's worker, the paper's
cases): its key and folder name, what ran (summary.json's record), the build before it,
the record it streams (cosim.outputs.record) and the files it writes after.

Every run has a key: the SHA-256 of its canonical parameters (numbers as floats, keys
sorted) and backend, so the same run has the same key whatever starts it.
"""
import hashlib
import json
import shlex
import subprocess
from dataclasses import dataclass
from pathlib import Path

from cosim import master
from cosim.outputs import run_plots, run_summary
from cosim.outputs.record import StreamedRecord
from cosim.outputs.time_series import write_table

#: Where cosim/run.py writes a run without --out: ``results/<Run.folder_name>``.
DEFAULT_OUT = Path("results")
WHEEL_INSTANCES = tuple(f"wheel{i}" for i in master.WHEELS)
#: FMU variables that a Case field sets; the spec must use the field.
RESERVED = {("terrain", "surface"): "surface", ("terrain", "seed"): "seed",
            ("terrain", "length"): "length", ("rover", "speed_command"): "speed",
            **{(w, "soil.set"): "soil" for w in WHEEL_INSTANCES + ("wheels",)},
            **{("rover", f"mount[{j}].{axis}"): "mount"
               for j in range(1, master.MOUNT_SLOTS + 1) for axis in ("x", "z")}}


@dataclass(frozen=True)
class Run:
    """One run of an experiment.

    ``parameters`` holds the master.Case fields, with ``settings`` as
    {instance: {variable: value}}.
    """
    parameters: dict
    backend: str
    key: str

    @property
    def folder_name(self):
        """Readable and unique: ``<surface>-<speed>mh-seed<seed>-<key prefix>``, the speed
        with all its digits (number_text)."""
        p = self.parameters
        return f"{p['surface']}-{number_text(p['speed'])}mh-seed{p['seed']}-{self.key[:12]}"


def number_text(value):
    """``value`` as ``%g`` writes it where that is the number itself (200, 0.5), else
    with all the digits it needs (3600.0001, not %g's 3600: issue 25)."""
    short = f"{value:g}"
    return short if float(short) == value else repr(float(value))


def is_number(value):
    """True for an int or float that is not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def canonical(obj):
    """Numbers as floats (so 200 and 200.0 are the same run), recursively. (A dict's
    plain values are converted in place of a call each: run_key runs for every run of a
    sweep, millions in a Monte Carlo plan.)"""
    if not isinstance(obj, dict):
        return float(obj) if is_number(obj) else obj
    return {k: (float(v) if type(v) in (int, float) else canonical(v))
            for k, v in obj.items()}


def run_key(parameters, backend):
    """SHA-256 hex digest of a run's canonical parameters and backend."""
    text = json.dumps({"parameters": canonical(parameters), "backend": backend},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def parse_mount(text):
    """``NAME=X,Z`` -> (name, x [m], z [m]); ``NAME=X,Y,Z`` (the spatial rover's) ->
    (name, x, y, z)."""
    name, sep, position = text.partition("=")
    parts = position.split(",")
    try:
        if not sep or len(parts) not in (2, 3):
            raise ValueError
        coordinates = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--mount {text!r}: expected NAME=X,Z (metres in the chassis frame), "
                         "e.g. payload=0.2,0.3, or NAME=X,Y,Z for --rover spatial") from None
    return (name, *coordinates)


def fmu_versions(backend, system=None, rover="planar"):
    """{FMU name: {"sha256": of the FMU file, "source_sha256": of its sources}} of the
    FMUs a run of ``rover`` (master.ROVERS) uses: the built ones ("fmi";
    cosim.build.source_hash is what decides a rebuild), the source tree ("direct": no
    file), or the SSP's ("ssp": its entries)."""
    from cosim import systems
    from cosim.build import ensure_fmu, file_sha256, fmu_scripts, source_hash
    names = sorted(set(systems.SYSTEMS[rover].instances.values()))
    if backend == "ssp":
        import zipfile
        with zipfile.ZipFile(system.path) as archive:
            entries = {fmu.model: fmu.entry for fmu in system.components.values()}
            return {name: {"entry": entries[name],
                           "sha256": hashlib.sha256(archive.read(entries[name])).hexdigest()}
                    for name in names}
    scripts = fmu_scripts()
    versions = {name: {"source_sha256": source_hash(scripts[name])} for name in names}
    if backend == "fmi":
        for name in names:
            versions[name]["sha256"] = file_sha256(ensure_fmu(name))
    return versions


def rerun_command(case, backend, ssp_file=None, parameter_set=None):
    """The command line that runs ``case`` again (without --out)."""
    exchange = [] if case.exchange == "gauss-seidel" else ["--exchange", case.exchange]
    if backend == "ssp":
        return shlex.join(["python", "cosim/run.py", "--ssp", str(ssp_file),
                           "--parameter-set", parameter_set] + exchange)
    words = ["python", "cosim/run.py", "--surface", case.surface, "--speed", repr(case.speed),
             "--length", repr(float(case.length)), "--seed", str(case.seed),
             "--step", repr(float(case.step))] + exchange
    if case.rover != "planar":
        words += ["--rover", case.rover]
    if case.soil is not None:
        words += ["--soil", case.soil]
    for instance, values in sorted(case.settings.items()):
        words += [w for variable, value in sorted(values.items())
                  for w in ("--set", f"{instance}.{variable}={float(value)!r}")]
    for name, *position in case.mounts:
        words += ["--mount", f"{name}=" + ",".join(repr(float(v)) for v in position)]
    if backend == "direct":
        words.append("--direct")
    return shlex.join(words)


def run_record(case, backend, system=None, parameter_set=None):
    """What ran, for summary.json: enough to run it again.

    Returns a dict: "soil" (the soil set, the FMU's default when the case names none),
    "settings" ({instance: {variable: value}}: the FMU parameters set beyond the case
    fields), "backend" ("fmi", "direct" or "ssp"), "ssp" (the archive's path and SHA-256
    and the parameter set, or None), "fmus" (fmu_versions), "model_version" (the hash of
    the FMUs' sources and the master's modules, as a sweep's index records it) and
    "rerun" (rerun_command).
    """
    from cosim.build import file_sha256, model_version
    soil = case.soil if case.soil is not None else next(iter(master.soil_codes()))
    ssp_record = None
    if system is not None:
        ssp_record = {"file": str(system.path), "sha256": file_sha256(system.path),
                      "parameter_set": parameter_set}
    return {"rover": case.rover, "exchange": case.exchange, "soil": soil,
            **({"mounts": {name: list(position) for name, *position in case.mounts}}
               if case.mounts else {}),
            "settings": {inst: {var: float(v) for var, v in sorted(values.items())}
                         for inst, values in sorted(case.settings.items())},
            "backend": backend, "ssp": ssp_record,
            "fmus": fmu_versions(backend, system, case.rover),
            "model_version": model_version(),
            "rerun": rerun_command(case, backend, system and system.path, parameter_set)}


def with_mounts(parameters, mounts):
    """``parameters`` (a run's, as its key hashes them) with its mount points
    (master.Case.mounts) as "mounts", where it has any: a run without keeps the key it
    had before mounts existed. Returns ``parameters``."""
    if mounts:
        parameters["mounts"] = [list(m) for m in mounts]
    return parameters


def with_rover(parameters, rover):
    """``parameters`` (a run's, as its key hashes them) with its rover (master.Case.rover)
    as "rover" where it is not the planar one: a planar run keeps the key it had before
    the spatial rover existed. Returns ``parameters``."""
    if rover != "planar":
        parameters["rover"] = rover
    return parameters


def with_exchange(parameters, exchange):
    """``parameters`` (a run's, as its key hashes them) with its exchange
    (master.Case.exchange) as "exchange" where it is not Gauss-Seidel: such a run keeps the
    key it had before the Jacobi exchange existed. Returns ``parameters``."""
    if exchange != "gauss-seidel":
        parameters["exchange"] = exchange
    return parameters


def default_folder(case, backend, system=None):
    """``results/<surface>-<speed>mh-seed<seed>-<key>``: the folder a sweep gives the
    same run (key: SHA-256 of the case and backend; an SSP's backend is its hash)."""
    from cosim.build import file_sha256
    parameters = {"surface": case.surface, "speed": case.speed, "length": case.length,
                  "seed": case.seed, "step": case.step, "soil": case.soil,
                  "settings": case.settings}
    with_mounts(parameters, case.mounts)
    with_rover(parameters, case.rover)
    with_exchange(parameters, case.exchange)
    if system is not None:
        backend = f"ssp:{file_sha256(system.path)}"
    return DEFAULT_OUT / Run(parameters, backend, run_key(parameters, backend)).folder_name


def prepare(backend):
    """Build what the run needs before it starts (the FMUs, or the compiled parts of the
    in-process models, the master's libraries and the modules' bytecode: cosim.build);
    RuntimeError naming the problem (an environment error)."""
    from cosim import build
    try:
        if backend == "fmi":
            build.ensure_all()  # the master's library with the FMUs
        else:
            build.build_master()
            build.compile_sources()
            if backend == "direct":
                for script in build.fmu_scripts().values():
                    build.build_in_place(script.parent)
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"building the FMUs failed: {shlex.join(exc.cmd)} exited with "
                           f"status {exc.returncode}") from None


def timeseries_of(outputs, timeseries=None):
    """The time series format a run with ``outputs`` (a key of run_summary.OUTPUTS) writes:
    ``timeseries`` (a key of cosim.outputs.time_series.TIMESERIES; default csv), None for a summary-only run."""
    return None if outputs == "summary" else timeseries or "csv"


def streamed_record(folder, case, outputs="all", timeseries=None):
    """The record of a run writing into ``folder`` (cosim.outputs.record.StreamedRecord):
    the time series files of ``outputs`` and ``timeseries`` (timeseries_of) as the run
    goes, and the figures' statistics (with the plotted traces where ``outputs`` is
    "all")."""
    return StreamedRecord(folder, case, timeseries_of(outputs, timeseries), outputs == "all")


def save(result, folder, record=None, outputs="all", plotter=None, test_level=None):
    """Write the summary (with ``record``, what ran) and plots (``outputs``: a key of
    run_summary.OUTPUTS) of a run whose time series went into ``folder`` as it ran
    (streamed_record); with mount points also psd.csv and srs.csv (not for a summary
    only) and the environment's margins below ``test_level`` (run_summary.summary);
    returns the summary. With ``plotter`` (a cosim.outputs.plot_process.PlotProcess) the
    plots are drawn there."""
    figures = run_summary.summary(result, record, test_level)
    environment = run_summary.run_stats(result).environment
    if outputs != "summary" and environment is not None and environment.ready:
        psd, psd_header, srs, srs_header = run_summary.environment_tables(environment)
        write_table(folder / "psd.csv", psd_header, psd)
        write_table(folder / "srs.csv", srs_header, srs)
    if outputs == "all" and plotter is not None:
        plotter.send(result, figures, folder)
    run_summary.write_summary(figures, folder / "summary.json")
    if outputs == "all":
        if plotter is None:
            run_plots.write_plots(result, figures, folder)
        else:
            plotter.wait()
    return figures


def save_failure(result, folder, record, error):
    """Write a summary saying that the run failed (its time series up to the failure
    went into ``folder`` as it ran)."""
    run_summary.write_summary(run_summary.failure_summary(result, record, str(error)),
                              folder / "summary.json")
