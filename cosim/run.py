"""Run the lunar rover co-simulation: ``python cosim/run.py --surface rough_mare``.

Drives the planar half-rover over one surface at one speed with the three FMUs coupled
by the master (see docs/architecture.md) and writes, into the output folder:
timeseries.csv, summary.json and the PNG plots acceleration, spectrum, profile, forces.

Exit codes: 0 done; 1 an FMU failed during the run (results up to then are saved);
2 bad command line or output folder.
"""
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cosim import cli, master, results, ssp  # noqa: E402
from cosim.experiment_spec import RESERVED  # noqa: E402
from cosim.fmi_host import exit_without_teardown  # noqa: E402

DEFAULT_OUT = "results"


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
    parser.add_argument("--surface", default="rough_mare",
                        help=f"terrain: {', '.join(master.SURFACES)} (default rough_mare)")
    parser.add_argument("--speed", type=float, default=200.0,
                        help="commanded speed in m/h (default 200, as in the paper)")
    parser.add_argument("--length", type=float, default=10.0,
                        help="length of the rough section in m (default 10, as in the paper)")
    parser.add_argument("--seed", type=cli.seed, default=1,
                        help=f"terrain seed, 0 to {cli.MAX_SEED} (default 1)")
    steps = ", ".join(f"{v:g} s on {k}" for k, v in master.SURFACE_STEPS.items())
    parser.add_argument("--step", type=float, default=None,
                        help=f"communication step in s (default {master.DEFAULT_STEP:g} s; "
                             f"{steps}: see docs/results.md)")
    parser.add_argument("--soil", default=None,
                        help="soil set of the wheel_soil FMUs (default: the FMU's, lrv_medium)")
    parser.add_argument("--set", dest="settings", action="append", default=[],
                        metavar="INSTANCE.VARIABLE=VALUE",
                        help="set any FMU parameter; instances: terrain, wheel1, wheel2, wheel3, "
                             "wheels (all three), rover; repeatable")
    parser.add_argument("--out", default=DEFAULT_OUT,
                        help=f"output folder (default ./{DEFAULT_OUT}/<surface>)")
    parser.add_argument("--direct", action="store_true",
                        help="couple the models in-process without FMI (for comparison)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    # -- SSP archives (cosim/ssp.py) --
    parser.add_argument("--ssp", metavar="FILE",
                        help="run a parameter set of an SSP archive of the system (written by "
                             "python -m cosim.ssp write) with the FMUs it contains; the set "
                             "gives the whole case")
    parser.add_argument("--parameter-set", metavar="NAME",
                        help="parameter set of --ssp, e.g. rough_mare_200 (default: the set "
                             "the SSP's system binds)")
    return parser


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
    return ssp.load_case(args.ssp, args.parameter_set)


def case_from_args(args):
    settings = {}
    for text in args.settings:
        instance, variable, value = parse_setting(text)
        field = RESERVED.get((instance, variable))
        if field is not None:  # the run would be labelled with the option's value
            raise ValueError(f"--set {text!r}: {instance}.{variable} is set by --{field}: "
                             f"use --{field} instead")
        settings.setdefault(instance, {})[variable] = value
    return master.Case(surface=args.surface, speed=args.speed, length=args.length,
                       seed=args.seed, step=args.step, soil=args.soil, settings=settings)


def output_folder(args, name):
    folder = Path(args.out)
    if args.out == DEFAULT_OUT:
        folder = folder / name
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"output folder {str(folder)!r} is not writable: "
                         f"{exc.strerror or exc}") from None
    return folder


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


def save(result, folder):
    """Write CSV, summary and plots; returns the summary."""
    results.write_csv(result, folder / "timeseries.csv")
    figures = results.summary(result)
    results.write_summary(figures, folder / "summary.json")
    results.write_plots(result, figures, folder)
    return figures


def print_summary(figures, folder):
    print(f"surface {figures['surface']}, {figures['speed_command_m_per_h']:g} m/h, "
          f"seed {figures['seed']}, step {figures['communication_step_s']:g} s: "
          f"peak {figures['peak_az_g']:.3g} g "
          f"({figures['peak_az_m_s2']:.3g} m/s2), RMS {figures['rms_az_g']:.3g} g, "
          f"dominant {figures['dominant_frequency_hz']:.3g} Hz, "
          f"mean speed {figures['mean_speed_m_per_h']:.4g} m/h, "
          f"max sinkage {figures['max_sinkage_m'] * 1e3:.3g} mm, "
          f"mean slip {figures['mean_slip']:.3g}")
    print(f"results in {folder}")


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.ssp:  # -- SSP archives (cosim/ssp.py) --
            system, name, case = ssp_case(parser, args)
        elif args.parameter_set:
            raise ValueError("--parameter-set needs --ssp FILE")
        else:
            case, name = case_from_args(args), args.surface
        case.parameters(master.soil_codes())  # validates before any FMU is loaded
        folder = output_folder(args, name)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    backend = master.DirectBackend() if args.direct else master.FmiBackend()
    update, bar = _progress_bar(args.quiet)
    try:
        if args.ssp:  # -- SSP archives (cosim/ssp.py) --
            result = ssp.simulate_case(system, case, folder, progress=update)
        else:
            result = master.simulate(case, backend, progress=update)
    except ValueError as exc:  # a --set naming an unknown variable, a bad value
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except master.SimulationFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        partial = exc.result
        results.write_csv(partial, folder / "timeseries.csv")
        print(f"the time series up to the failure is in {folder / 'timeseries.csv'}",
              file=sys.stderr)
        return 1
    finally:
        if bar is not None:
            bar.close()
    figures = save(result, folder)
    if not args.quiet:
        print_summary(figures, folder)
    return 0


if __name__ == "__main__":
    exit_without_teardown(main())  # (the FMUs' teardown, see cosim.fmi_host)
