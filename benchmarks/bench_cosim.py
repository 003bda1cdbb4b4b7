"""Wall time of the default co-simulation (rough mare, 10 m at 200 m/h), through the FMUs
and with the direct in-process coupling, measured side by side in one run, interleaved so
that both see the same machine load:

- in process: ``master.simulate`` alone (FMU start, initialization, the coupled steps);
- whole command: ``python cosim/run.py --surface S --quiet`` in a new process (Python
  start-up and imports, FMU start, co-simulation, CSV, JSON and the four PNGs), with and
  without ``--direct``; also with ``--outputs summary`` (what a sweep of summaries pays),
  with ``--mount payload=0.2,0.3`` (the vibration environment's files and PNGs) and with
  ``--rover spatial`` (the six-wheel rover in MuJoCo on two tracks).

    python benchmarks/bench_cosim.py [--repeat N] [--surface S]

Medians and minima of N rounds (after one warm-up round) and the machine's load average are
printed: on a shared machine the load decides the figures, and the minimum is the run that
was disturbed least. Targets (issue 16): whole command at or
below 2.5 s, co-simulation / direct coupling at or below 1.25; issue 27: the whole command
with a mount point's environment at most 1.3 times its time without; issue 28: the
spatial rover's whole command at most 3 times the planar one's.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cosim import master  # noqa: E402
from cosim.build import ensure_all  # noqa: E402

TARGET_COMMAND = 2.5  # s
TARGET_RATIO = 1.25
TARGET_ENVIRONMENT = 1.3  # issue 27
TARGET_SPATIAL = 3.0  # issue 28


def timed(case, backend):
    """(wall time of master.simulate [s], result)."""
    start = time.perf_counter()
    result = master.simulate(case, backend)
    return time.perf_counter() - start, result


def command_seconds(surface, *options):
    """Wall time of ``python cosim/run.py --surface S --quiet [options]`` in a new
    process [s]."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, str(ROOT / "cosim" / "run.py"), "--surface", surface,
                        "--quiet", "--out", out, *options], check=True)
        return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="rounds (default 5)")
    parser.add_argument("--surface", default="rough_mare")
    args = parser.parse_args()
    ensure_all()
    case = master.Case(surface=args.surface)
    commands = {"FMI": (), "direct (--direct)": ("--direct",),
                "FMI, --outputs summary": ("--outputs", "summary"),
                "FMI, --mount (issue 27)": ("--mount", "payload=0.2,0.3"),
                "FMI, --rover spatial (issue 28)": ("--rover", "spatial")}
    times = {"fmi": [], "direct": [], **{name: [] for name in commands}}
    loads = []
    for round_ in range(args.repeat + 1):  # round 0 warms the caches and is not counted
        measured = {"fmi": timed(case, master.FmiBackend()),
                    "direct": timed(case, master.DirectBackend())}
        steps = len(measured["fmi"][1].data)
        measured.update({name: (command_seconds(args.surface, *options), None)
                         for name, options in commands.items()})
        if round_:
            for name, (seconds, _) in measured.items():
                times[name].append(seconds)
            loads.append(os.getloadavg()[0])
    med = {name: statistics.median(values) for name, values in times.items()}
    low = {name: min(values) for name, values in times.items()}
    print(f"default run ({args.surface}, {case.length:g} m at {case.speed:g} m/h, step "
          f"{case.step:g} s, {steps} communication steps), median of {args.repeat} rounds, "
          f"load average {min(loads):.1f} to {max(loads):.1f} on {os.cpu_count()} cores")
    print("in process (master.simulate):")
    for name, label in (("fmi", "FMI co-simulation"), ("direct", "direct coupling")):
        print(f"  {label:<18}: {med[name]:.3f} s  ({med[name] / steps * 1e6:.0f} us/step), "
              f"minimum {low[name]:.3f} s")
    ratio = statistics.median(f / d for f, d in zip(times["fmi"], times["direct"]))
    print(f"  ratio FMI/direct  : {ratio:.3f} (median of the rounds' ratios; target "
          f"<= {TARGET_RATIO}: {'met' if ratio <= TARGET_RATIO else 'MISSED'}), "
          f"{low['fmi'] / low['direct']:.3f} of the minima")
    print(f"whole command (python cosim/run.py --surface {args.surface} --quiet):")
    for name in commands:
        print(f"  {name:<22}: {med[name]:.3f} s, minimum {low[name]:.3f} s")
    whole = statistics.median(f / d for f, d in zip(times["FMI"], times["direct (--direct)"]))
    print(f"  ratio FMI/direct      : {whole:.3f}, {low['FMI'] / low['direct (--direct)']:.3f} "
          "of the minima")
    print(f"  target: FMI whole command <= {TARGET_COMMAND} s: "
          f"{'met' if med['FMI'] <= TARGET_COMMAND else 'MISSED'}")
    environment = statistics.median(m / f for m, f in zip(times["FMI, --mount (issue 27)"],
                                                          times["FMI"]))
    print(f"  ratio with the environment (--mount payload=0.2,0.3, its PSD, SRS, files and "
          f"PNGs) / without: {environment:.3f} (median of the rounds' ratios; target <= "
          f"{TARGET_ENVIRONMENT}: {'met' if environment <= TARGET_ENVIRONMENT else 'MISSED'})")
    spatial = statistics.median(s / f for s, f in zip(times["FMI, --rover spatial (issue 28)"],
                                                      times["FMI"]))
    print(f"  ratio of the spatial rover (--rover spatial) / the planar one: {spatial:.3f} "
          f"(median of the rounds' ratios; target <= {TARGET_SPATIAL}: "
          f"{'met' if spatial <= TARGET_SPATIAL else 'MISSED'})")


if __name__ == "__main__":
    main()
