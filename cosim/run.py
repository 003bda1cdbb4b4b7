"""Run the lunar rover co-simulation: ``python cosim/run.py --surface rough_mare``.

Drives the planar half-rover over one surface at one speed with the three FMUs coupled
by the master (see docs/architecture.md) and writes, into the output folder:
timeseries.csv, summary.json and the PNG plots acceleration, spectrum, profile, forces
(``--outputs data``: no plots; ``--outputs summary``: summary.json only). The plots are
drawn by a second process (a forked copy of this one where the platform forks, else a new
Python), started first so that it imports matplotlib while this one imports the master
and runs (cosim.plot_process).

The output folder is ``--out DIR``, or by default
``results/<surface>-<speed>mh-seed<seed>-<key>``, the key being the first 12 hex digits
of the SHA-256 of the whole case and backend (the name a sweep gives the same run, see
cosim.experiment.spec). It is written whole or not at all (cosim.staging): it
holds one run's files, and summary.json says what ran (run_record).

Exit codes: 0 done; 1 an FMU failed during the run (its time series up to then and a
summary saying so are saved), the environment failed (no C compiler to build the
FMUs, a full disk) or the plots could not be drawn; 2 bad command line or output folder; 130 interrupted (Ctrl-C or
SIGTERM: nothing of the run is written, the output folder is as it was).
"""
import gc
import hashlib
import shlex
import subprocess
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cosim import cli  # noqa: E402  (standard library only)

cli.single_threaded_blas()  # before numpy's import here and in the plot process
if __name__ == "__main__":  # Ctrl-C and SIGTERM while the modules import: one line, 130
    cli.quiet_interrupts(lambda: globals().get("EARLY_PLOTTER") is not None
                         and EARLY_PLOTTER.cancel())

from cosim.plot_process import PlotProcess, started_early  # noqa: E402  (standard library only)

#: The plots' process of ``python cosim/run.py``, started before the imports below, so
#: that it imports matplotlib while this one imports the master and runs (take_plotter).
EARLY_PLOTTER = started_early(sys.argv[1:]) if __name__ == "__main__" else None

from cosim import master, results  # noqa: E402
from cosim.experiment.spec import RESERVED  # noqa: E402
from cosim.outputs.record import TIMESERIES, StreamedRecord, check_space, check_timeseries  # noqa: E402
from cosim.ssp.rover import load_case, simulate_case  # noqa: E402
from cosim.staging import staged  # noqa: E402

DEFAULT_OUT = Path("results")


def parse_setting(text):
    """``INSTANCE.VARIABLE=VALUE`` -> (instance, variable, number)."""
    target, sep, value = text.partition("=")
    instance, dot, variable = target.partition(".")
    if not sep or not dot or not instance or not variable:
        raise ValueError(f"--set {text!r}: expected INSTANCE.VARIABLE=VALUE, e.g. "
                         "rover.step.internal=0.0005")
    try:
        number = float(value)
    except ValueError:
        raise ValueError(f"--set {text!r}: value {value!r} is not a number") from None
    return instance, variable, number


def build_parser():
    parser = cli.ArgumentParser(
        prog="python cosim/run.py",
        description="Co-simulate the lunar rover with semistep walking wheels over a lunar "
                    "surface and write the centroid acceleration, its spectrum and plots.")
    parser.add_argument("--surface", default=None,
                        help=f"terrain: {', '.join(master.SURFACES)} (default rough_mare)")
    parser.add_argument("--speed", type=cli.speed, default=None,
                        help=f"commanded speed in m/h, at most {cli.MAX_SPEED:g} (default 200, "
                             "as in the paper)")
    parser.add_argument("--length", type=float, default=None,
                        help="length of the rough section in m (default 10, as in the paper)")
    parser.add_argument("--seed", type=cli.seed, default=None,
                        help=f"terrain seed, 0 to {cli.MAX_SEED} (default 1)")
    steps = "".join(f", {v:g} s on {k}" for k, v in master.SURFACE_STEPS.items())
    parser.add_argument("--step", type=float, default=None,
                        help=f"communication step in s (default {master.DEFAULT_STEP:g} s"
                             f"{steps}: see docs/results.md)")
    parser.add_argument("--soil", default=None,
                        help="soil set of the wheel_soil FMUs (default: the FMU's, lrv_medium)")
    parser.add_argument("--set", dest="settings", action="append", default=[],
                        metavar="INSTANCE.VARIABLE=VALUE",
                        help="set any FMU parameter; instances: terrain, wheel1, wheel2, wheel3, "
                             "wheels (all three), rover; repeatable")
    parser.add_argument("--out", type=cli.folder, default=None,
                        help=f"output folder, replaced whole by the run (default "
                             f"./{DEFAULT_OUT}/<surface>-<speed>mh-seed<seed>-<key>)")
    parser.add_argument("--direct", action="store_true",
                        help="couple the models in-process without FMI (for comparison)")
    parser.add_argument("--outputs", choices=results.OUTPUTS, default="all",
                        help="what to write: " + "; ".join(
                            f"{k}: {v}" for k, v in results.OUTPUTS.items())
                        + " (default all)")
    parser.add_argument("--timeseries", choices=TIMESERIES, default=None,
                        help="the time series file: csv (timeseries.csv, the default), parquet "
                             "(timeseries.parquet: columnar, compressed, for long runs; needs "
                             "pyarrow, the parquet extra) or both; written as the run goes")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    # -- SSP archives (cosim/ssp/) --
    parser.add_argument("--ssp", metavar="FILE",
                        help="run a parameter set of an SSP archive of the system (written by "
                             "python -m cosim.ssp write) with the FMUs it contains; the set "
                             "gives the whole case")
    parser.add_argument("--parameter-set", metavar="NAME",
                        help="parameter set of --ssp, e.g. rough_mare_200 (default: the set "
                             "the SSP's system binds)")
    return parser


#: The case options' defaults (the parser's are None, so that an option given with
#: --ssp is seen even where its value is the default: issue 25).
CASE_DEFAULTS = {"surface": "rough_mare", "speed": 200.0, "length": 10.0, "seed": 1}

#: Options that --ssp replaces with its parameter set: {argparse dest: option}.
SSP_REPLACES = {"surface": "--surface", "speed": "--speed", "length": "--length",
                "seed": "--seed", "step": "--step", "soil": "--soil", "settings": "--set",
                "direct": "--direct"}


def ssp_case(parser, args):
    """(SspSystem, set name, Case) of ``--ssp FILE [--parameter-set NAME]``."""
    given = [option for dest, option in SSP_REPLACES.items()
             if getattr(args, dest) != parser.get_default(dest)]
    if given:
        raise ValueError(f"--ssp takes the case from its parameter set: do not combine it "
                         f"with {', '.join(given)}")
    return load_case(args.ssp, args.parameter_set)


def case_from_args(args):
    settings = {}
    for text in args.settings:
        instance, variable, value = parse_setting(text)
        field = RESERVED.get((instance, variable))
        if field is not None:  # the run would be labelled with the option's value
            raise ValueError(f"--set {text!r}: {instance}.{variable} is set by --{field}: "
                             f"use --{field} instead")
        settings.setdefault(instance, {})[variable] = value
    given = {name: getattr(args, name) for name in CASE_DEFAULTS}
    case = {name: default if given[name] is None else given[name]
            for name, default in CASE_DEFAULTS.items()}
    return master.Case(**case, step=args.step, soil=args.soil, settings=settings)


# -- what ran --------------------------------------------------------------------------
def fmu_versions(backend, system=None):
    """{FMU name: {"sha256": of the FMU file, "source_sha256": of its sources}} of the
    FMUs a run uses: the built ones ("fmi"; cosim.build.source_hash is what decides a
    rebuild), the source tree ("direct": no file), or the SSP's ("ssp": its entries)."""
    from cosim.build import ensure_fmu, file_sha256, fmu_scripts, source_hash
    names = sorted(set(master.INSTANCES.values()))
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
    if backend == "ssp":
        return shlex.join(["python", "cosim/run.py", "--ssp", str(ssp_file),
                           "--parameter-set", parameter_set])
    words = ["python", "cosim/run.py", "--surface", case.surface, "--speed", repr(case.speed),
             "--length", repr(float(case.length)), "--seed", str(case.seed),
             "--step", repr(float(case.step))]
    if case.soil is not None:
        words += ["--soil", case.soil]
    for instance, values in sorted(case.settings.items()):
        words += [w for variable, value in sorted(values.items())
                  for w in ("--set", f"{instance}.{variable}={float(value)!r}")]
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
    return {"soil": soil,
            "settings": {inst: {var: float(v) for var, v in sorted(values.items())}
                         for inst, values in sorted(case.settings.items())},
            "backend": backend, "ssp": ssp_record,
            "fmus": fmu_versions(backend, system),
            "model_version": model_version(),
            "rerun": rerun_command(case, backend, system and system.path, parameter_set)}


def default_folder(case, backend, system=None):
    """``results/<surface>-<speed>mh-seed<seed>-<key>``: the folder a sweep gives the
    same run (key: SHA-256 of the case and backend; an SSP's backend is its hash)."""
    from cosim.build import file_sha256
    from cosim.experiment.spec import Run, run_key
    parameters = {"surface": case.surface, "speed": case.speed, "length": case.length,
                  "seed": case.seed, "step": case.step, "soil": case.soil,
                  "settings": case.settings}
    if system is not None:
        backend = f"ssp:{file_sha256(system.path)}"
    return DEFAULT_OUT / Run(parameters, backend, run_key(parameters, backend)).folder_name


# -- checks before any work ------------------------------------------------------------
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


# -- the run ---------------------------------------------------------------------------
def _progress_bar(quiet):
    if quiet or not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=0, unit="step", desc="co-simulation", leave=False)

    def update(k, n):
        if bar.total != n:
            bar.total = n
        if k % 50 == 0:
            bar.n = k
            bar.refresh()
    return update, bar


def timeseries_of(outputs, timeseries=None):
    """The time series format a run with ``outputs`` (a key of results.OUTPUTS) writes:
    ``timeseries`` (a key of TIMESERIES; default csv), None for a summary-only run."""
    return None if outputs == "summary" else timeseries or "csv"


def streamed_record(folder, case, outputs="all", timeseries=None):
    """The record of a run writing into ``folder`` (cosim.outputs.record.StreamedRecord):
    the time series files of ``outputs`` and ``timeseries`` (timeseries_of) as the run
    goes, and the figures' statistics."""
    return StreamedRecord(folder, case, timeseries_of(outputs, timeseries))


def save(result, folder, record=None, outputs="all", plotter=None):
    """Write the summary (with ``record``, what ran) and plots (``outputs``: a key of
    results.OUTPUTS) of a run whose time series went into ``folder`` as it ran
    (streamed_record); returns the summary. With ``plotter`` (a
    cosim.plot_process.PlotProcess) the plots are drawn there."""
    figures = results.summary(result, record)
    if outputs == "all" and plotter is not None:
        plotter.send(result, figures, folder)
    results.write_summary(figures, folder / "summary.json")
    if outputs == "all":
        if plotter is None:
            results.write_plots(result, figures, folder)
        else:
            plotter.wait()
    return figures


def save_failure(result, folder, record, error):
    """Write a summary saying that the run failed (its time series up to the failure
    went into ``folder`` as it ran)."""
    results.write_summary(results.failure_summary(result, record, str(error)),
                          folder / "summary.json")


def print_summary(figures, folder):
    print(f"surface {figures['surface']}, {figures['speed_command_m_per_h']:g} m/h, "
          f"seed {figures['seed']}, step {figures['communication_step_s']:g} s: "
          f"peak {figures['peak_az_g']:.3g} g "
          f"({figures['peak_az_m_s2']:.3g} m/s2), RMS {figures['rms_az_g']:.3g} g, "
          f"dominant {figures['dominant_frequency_hz']:.3g} Hz, "
          f"mean speed {figures['mean_speed_m_per_h']:.4g} m/h, "
          f"max sinkage {figures['max_sinkage_m'] * 1e3:.3g} mm, "
          f"mean slip {figures['mean_slip']:.3g}")
    if figures["sinkage_past_vanes_s"] > 0.0:
        print(f"note: for {figures['sinkage_past_vanes_s']:.3g} s of the window a wheel sank "
              "deeper than its vanes, where the collar rim would bear: outside the wheel-soil "
              "model's range (fmus/wheel_soil/readme.md)")
    print(f"results in {folder}")


def error(message, code):
    print(f"error: {message}", file=sys.stderr)
    return code


def main(argv=None):
    try:
        return _main(argv)
    finally:
        take_plotter("summary")  # ends the early plots' process if the run did not take it


def take_plotter(outputs):
    """The plots' process of a run with ``outputs`` (a key of results.OUTPUTS): the one
    started early (EARLY_PLOTTER), else a new one; None, the early one cancelled, for a
    run without plots."""
    global EARLY_PLOTTER
    early, EARLY_PLOTTER = EARLY_PLOTTER, None
    if outputs != "all":
        if early is not None:
            early.cancel()
        return None
    return early if early is not None else PlotProcess()


def _main(argv):
    parser = build_parser()
    args = parser.parse_args(argv)
    system = parameter_set = None
    try:
        if args.ssp:  # -- SSP archives (cosim/ssp/) --
            system, parameter_set, case = ssp_case(parser, args)
            backend = "ssp"
        elif args.parameter_set:
            raise ValueError("--parameter-set needs --ssp FILE")
        else:
            case = case_from_args(args)
            backend = "direct" if args.direct else "fmi"
        case.parameters(master.soil_codes())  # validates before any FMU is loaded
        master.check_run_size(case)
        if args.timeseries is not None and args.outputs == "summary":
            raise ValueError("--timeseries names the time series file, which --outputs "
                             "summary does not write")
        timeseries = timeseries_of(args.outputs, args.timeseries)
        if timeseries is not None:
            check_timeseries(timeseries)
        folder = args.out if args.out is not None else default_folder(case, backend, system)
        results.check_run_folder(folder)
        cli.writable_folder(folder.parent)
        check_space(folder.parent, master.nominal_rows(case), timeseries)
    except ValueError as exc:
        return error(exc, 2)
    flag = cli.InterruptFlag()
    with flag.installed():
        try:
            return _run(args, case, backend, system, parameter_set, folder, flag)
        except cli.Interrupted:
            print(f"interrupted: the run was stopped and nothing of it is written "
                  f"({folder} is as it was)", file=sys.stderr)
            return cli.EXIT_INTERRUPTED
        except ValueError as exc:  # a --set naming an unknown variable, a bad value
            return error(exc, 2)
        except RuntimeError as exc:  # building the FMUs (no C compiler ...), the plots
            return error(exc, 1)
        except OSError as exc:  # writing (a full disk ...): the staged folder is removed
            return error(f"{cli.describe_os_error(exc)} (the output folder {folder} is as "
                         "it was)", 1)


def _run(args, case, backend, system, parameter_set, folder, flag):
    prepare(backend)
    # the plots' process imports matplotlib while the co-simulation runs
    plotter = take_plotter(args.outputs)
    try:
        return _run_with(plotter, args, case, backend, system, parameter_set, folder, flag)
    finally:  # a run that failed or was stopped leaves no plots' process behind
        if plotter is not None:
            plotter.cancel()


def _run_with(plotter, args, case, backend, system, parameter_set, folder, flag):
    update, bar = _progress_bar(args.quiet)

    def progress(k, n):
        flag.check()
        if update is not None:
            update(k, n)
    with staged(folder) as staging:
        record = streamed_record(staging, case, args.outputs, args.timeseries)
        try:
            with flag.deferred():
                if system is not None:  # -- SSP archives (cosim/ssp/) --
                    result = simulate_case(system, case, staging, progress=progress,
                                           record=record)
                else:
                    engine = master.DirectBackend() if backend == "direct" else master.FmiBackend()
                    result = master.simulate(case, engine, progress=progress, record=record)
        except master.SimulationFailed as exc:
            failure = exc
        else:
            failure = None
        finally:
            if bar is not None:
                bar.close()
        what_ran = run_record(case, backend, system, parameter_set)
        if failure is not None:
            save_failure(failure.result, staging, what_ran, failure)
        else:
            try:
                figures = save(result, staging, what_ran, args.outputs, plotter)
            except results.NoAnalysisWindow as exc:  # the run's outcome: kept, exit 1
                save_failure(result, staging, what_ran, exc)
                failure = exc
    if failure is not None:
        print(f"error: {failure}", file=sys.stderr)
        if record.files:
            print(f"the time series up to the failure is in "
                  f"{' and '.join(str(folder / name) for name in record.files)}",
                  file=sys.stderr)
        return 1
    if not args.quiet:
        print_summary(figures, folder)
    return 0


if __name__ == "__main__":
    status = main()
    # the interpreter's teardown without the garbage collector's passes over the run's
    # objects (0.1 to 0.4 s; everything written is closed by now)
    gc.freeze()
    sys.exit(status)
