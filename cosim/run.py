"""Run the lunar rover co-simulation: ``python cosim/run.py --surface rough_mare``.

Drives the planar half-rover over one surface at one speed with the three FMUs coupled
by the master (see docs/architecture.md) and writes, into the output folder:
timeseries.csv, summary.json and the PNG plots acceleration, spectrum, profile, forces
(``--outputs data``: no plots; ``--outputs summary``: summary.json only). The plots are
drawn by a second process (a forked copy of this one where the platform forks, else a new
Python), started first so that it imports matplotlib while this one imports the master
and runs (cosim.outputs.plot_process).

The output folder is ``--out DIR``, or by default
``results/<surface>-<speed>mh-seed<seed>-<key>``, the key being the first 12 hex digits
of the SHA-256 of the whole case and backend (the name a sweep gives the same run, see
cosim.experiment.spec). It is written whole or not at all (cosim.outputs.staging): it
holds one run's files, and summary.json says what ran (run_record).

Exit codes: 0 done; 1 an FMU failed during the run (its time series up to then and a
summary saying so are saved), the environment failed (no C compiler to build the
FMUs, a full disk) or the plots could not be drawn; 2 bad command line or output folder; 130 interrupted (Ctrl-C or
SIGTERM: nothing of the run is written, the output folder is as it was).
"""
import gc
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cosim import cli  # noqa: E402  (standard library only)

cli.single_threaded_blas()  # before numpy's import here and in the plot process
if __name__ == "__main__":  # Ctrl-C and SIGTERM while the modules import: one line, 130
    cli.quiet_interrupts(lambda: globals().get("EARLY_PLOTTER") is not None
                         and EARLY_PLOTTER.cancel())

from cosim.outputs.plot_process import PlotProcess, started_early  # noqa: E402  (standard library only)

#: The plots' process of ``python cosim/run.py``, started before the imports below, so
#: that it imports matplotlib while this one imports the master and runs (take_plotter).
EARLY_PLOTTER = started_early(sys.argv[1:]) if __name__ == "__main__" else None

from cosim import master, systems  # noqa: E402
from cosim.outputs import run_summary  # noqa: E402
from cosim.outputs.staging import staged  # noqa: E402
from cosim.outputs.time_series import TIMESERIES, check_space, check_timeseries  # noqa: E402
from cosim.runs import (DEFAULT_OUT, RESERVED, default_folder, parse_mount,  # noqa: E402
                        prepare, run_record, save, save_failure, streamed_record,
                        timeseries_of)
from cosim.ssp.rover import load_case, simulate_case  # noqa: E402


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
    parser.add_argument("--rover", choices=master.ROVERS, default="planar",
                        help="planar: one side of the rocker-bogie in the x-z plane "
                             "(RoverPlanar, the default); spatial: the six-wheel rover in 3D "
                             "on a left and a right track (RoverSpatial: roll, yaw, tip-over "
                             "margin; cosim/spatial.py)")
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
    parser.add_argument("--exchange", choices=master.EXCHANGES, default="gauss-seidel",
                        help="how the master passes values between the FMUs at each "
                             "communication point: gauss-seidel (the default: rover, then "
                             "terrain, then each wheel, each stepped on the freshest "
                             "values), jacobi (every FMU steps on the others' outputs at "
                             "the step's start: libcosim, Ecos, PyFMI's Master) or "
                             "feedthrough (the values passed along the direct feedthrough, "
                             "then every FMU stepped: OMSimulator's fixed-step master); the "
                             "last two give those hosts' numbers (docs/interoperability.md); "
                             "also with --ssp")
    parser.add_argument("--soil", default=None,
                        help="soil set of the wheel_soil FMUs (default: the FMU's, lrv_medium)")
    parser.add_argument("--set", dest="settings", action="append", default=[],
                        metavar="INSTANCE.VARIABLE=VALUE",
                        help="set any FMU parameter; instances: terrain, wheel1, wheel2, wheel3, "
                             "wheels (all of them), rover; with --rover spatial also wheel4 to "
                             "wheel6 (the right side) and terrain_right (terrain: both "
                             "tracks); repeatable")
    parser.add_argument("--out", type=cli.folder, default=None,
                        help=f"output folder, replaced whole by the run (default "
                             f"./{DEFAULT_OUT}/<surface>-<speed>mh-seed<seed>-<key>)")
    parser.add_argument("--direct", action="store_true",
                        help="couple the models in-process without FMI (for comparison)")
    parser.add_argument("--outputs", choices=run_summary.OUTPUTS, default="all",
                        help="what to write: " + "; ".join(
                            f"{k}: {v}" for k, v in run_summary.OUTPUTS.items())
                        + " (default all)")
    parser.add_argument("--mount", dest="mounts", action="append", default=[],
                        metavar="NAME=X,Z",
                        help=f"a mount point on the chassis (x forward, z up, metres from "
                             f"its centre of mass; NAME=X,Y,Z with --rover spatial, y to the "
                             f"left; at most {master.USER_MOUNTS}, repeatable): "
                             "writes its vibration environment, with the centroid's "
                             "(mounts.csv, psd.csv, srs.csv, psd.png, srs.png, "
                             "summary.json's environment)")
    parser.add_argument("--test-level", metavar="FILE", type=Path, default=None,
                        help="a test level to compare the mount points' PSDs with: CSV of "
                             "frequency [Hz], level [g2/Hz] (log-log between its points, as "
                             "a GEVS curve); the margins per octave band go into the summary "
                             "and the PSD plot shows it")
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
                "direct": "--direct", "mounts": "--mount", "rover": "--rover"}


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
    mounts = tuple(parse_mount(text) for text in args.mounts)
    return master.Case(**case, step=args.step, soil=args.soil, settings=settings,
                       mounts=master.check_mounts(mounts, args.rover), rover=args.rover,
                       exchange=args.exchange)


def read_test_level(path):
    """(frequencies [Hz], levels [g2/Hz]) of a --test-level CSV (a header line allowed);
    ValueError naming what is wrong."""
    import numpy as np

    try:
        rows = [line.split(",") for line in path.read_text().splitlines() if line.strip()]
    except OSError as exc:
        raise ValueError(f"--test-level {path}: {cli.describe_os_error(exc)}") from None
    if rows:
        try:
            float(rows[0][0])
        except ValueError:  # a header line
            rows = rows[1:]
    try:
        table = np.array([[float(a), float(b)] for a, b in rows])
    except ValueError:
        raise ValueError(f"--test-level {path}: each line must be frequency [Hz], level "
                         "[g2/Hz]") from None
    if len(table) < 2 or not np.all(np.isfinite(table)) or np.any(table <= 0.0) or \
            np.any(np.diff(table[:, 0]) <= 0.0):
        raise ValueError(f"--test-level {path}: needs at least 2 points of increasing "
                         "frequency > 0 Hz and levels > 0 g2/Hz")
    return table[:, 0], table[:, 1]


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


def print_summary(figures, folder):
    print(f"surface {figures['surface']}, {figures['speed_command_m_per_h']:g} m/h, "
          f"seed {figures['seed']}, step {figures['communication_step_s']:g} s: "
          f"peak {figures['peak_az_g']:.3g} g "
          f"({figures['peak_az_m_s2']:.3g} m/s2), RMS {figures['rms_az_g']:.3g} g, "
          f"dominant {figures['dominant_frequency_hz']:.3g} Hz, "
          f"mean speed {figures['mean_speed_m_per_h']:.4g} m/h, "
          f"max sinkage {figures['max_sinkage_m'] * 1e3:.3g} mm, "
          f"mean slip {figures['mean_slip']:.3g}")
    if "peak_roll_deg" in figures:
        print(f"spatial rover: peak roll {figures['peak_roll_deg']:.3g} deg, peak pitch "
              f"{figures['peak_pitch_deg']:.3g} deg, smallest tip-over margin "
              f"{figures['min_tipover_margin_deg']:.3g} deg")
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
    """The plots' process of a run with ``outputs`` (a key of run_summary.OUTPUTS): the one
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
            case.exchange = args.exchange  # the master's choice, not the archive's case
            backend = "ssp"
        elif args.parameter_set:
            raise ValueError("--parameter-set needs --ssp FILE")
        else:
            case = case_from_args(args)
            backend = "direct" if args.direct else "fmi"
        systems.parameters(case, master.soil_codes())  # validates before any FMU is loaded
        master.check_run_size(case)
        if args.timeseries is not None and args.outputs == "summary":
            raise ValueError("--timeseries names the time series file, which --outputs "
                             "summary does not write")
        timeseries = timeseries_of(args.outputs, args.timeseries)
        if timeseries is not None:
            check_timeseries(timeseries)
        test_level = None
        if args.test_level is not None:
            if not case.mounts:
                raise ValueError("--test-level compares the mount points' PSDs: give "
                                 "--mount NAME=X,Z")
            test_level = read_test_level(args.test_level)
        folder = args.out if args.out is not None else default_folder(case, backend, system)
        run_summary.check_run_folder(folder)
        cli.writable_folder(folder.parent, of=folder)
        check_space(folder.parent, master.nominal_rows(case), timeseries)
    except ValueError as exc:
        return error(exc, 2)
    flag = cli.InterruptFlag()
    with flag.installed():
        try:
            return _run(args, case, backend, system, parameter_set, folder, flag, test_level)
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


def _run(args, case, backend, system, parameter_set, folder, flag, test_level=None):
    prepare(backend)
    # the plots' process imports matplotlib while the co-simulation runs
    plotter = take_plotter(args.outputs)
    try:
        return _run_with(plotter, args, case, backend, system, parameter_set, folder, flag,
                         test_level)
    finally:  # a run that failed or was stopped leaves no plots' process behind
        if plotter is not None:
            plotter.cancel()


def _run_with(plotter, args, case, backend, system, parameter_set, folder, flag,
              test_level=None):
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
                    result = systems.simulate(case, engine, progress=progress, record=record)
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
                figures = save(result, staging, what_ran, args.outputs, plotter, test_level)
            except run_summary.NoAnalysisWindow as exc:  # the run's outcome: kept, exit 1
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
