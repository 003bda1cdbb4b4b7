"""Wall time of the default co-simulation (rough mare, 10 m at 200 m/h) and the ratio
FMI co-simulation / direct in-process coupling, measured side by side in one run; and,
for reference, the whole command ``python cosim/run.py --surface S`` in a new process
(Python start-up and imports, FMU start, co-simulation, CSV, JSON and the four PNGs).

    python benchmarks/bench_cosim.py [--repeat N] [--surface S]

Targets on a 2-core machine: default run (master.simulate through the FMUs) under 3 s;
ratio under 1.5.
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cosim import master  # noqa: E402
from cosim.build import ensure_all  # noqa: E402


def timed(case, backend):
    start = time.perf_counter()
    result = master.simulate(case, backend)
    return time.perf_counter() - start, result


def command_seconds(surface):
    """Wall time of ``python cosim/run.py --surface S --quiet`` in a new process [s]."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, str(ROOT / "cosim" / "run.py"), "--surface", surface,
                        "--quiet", "--out", out], check=True)
        return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--surface", default="rough_mare")
    args = parser.parse_args()
    ensure_all()
    case = master.Case(surface=args.surface)
    fmi, direct, command = [], [], []
    for _ in range(args.repeat):  # interleaved, so all see the same machine load
        t, result = timed(case, master.FmiBackend())
        fmi.append(t)
        t, _ = timed(case, master.DirectBackend())
        direct.append(t)
        command.append(command_seconds(args.surface))
    steps = len(result.data)
    print(f"default run ({args.surface}, {case.length:g} m at {case.speed:g} m/h, "
          f"step {case.step:g} s, {steps} communication steps)")
    print(f"  FMI co-simulation : best {min(fmi):.3f} s  ({min(fmi) / steps * 1e6:.1f} us/step)")
    print(f"  direct coupling   : best {min(direct):.3f} s  ({min(direct) / steps * 1e6:.1f} us/step)")
    print(f"  ratio FMI/direct  : {min(fmi) / min(direct):.3f}")
    print(f"  whole command     : best {min(command):.3f} s  (python cosim/run.py --surface "
          f"{args.surface}: start-up, FMU start, co-simulation, CSV, JSON, 4 PNGs)")


if __name__ == "__main__":
    main()
