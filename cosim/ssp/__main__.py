"""Write, check or pack SSP archives of the rover system: ``python -m cosim.ssp write
--out rover.ssp``, ``check FILE``, ``container --ssp FILE --out X.fmu`` (cosim.ssp).
Exit status 2 for a bad command line, value, archive or file.
"""
import argparse
import sys
from pathlib import Path

from cosim import cli, master
from cosim.ssp.cases import (STANDARD_SPEEDS, STANDARD_SURFACES, check_case,
                             standard_cases, standard_step)
from cosim.ssp.container import write_container
from cosim.ssp.read import read_ssp
from cosim.ssp.rover import check_rover_system, load_case
from cosim.ssp.safe_xml import SSP_VERSION
from cosim.ssp.write import write_ssp


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m cosim.ssp",
        description="Write or check SSP archives of the lunar rover system.")
    sub = parser.add_subparsers(dest="command", required=True)
    write = sub.add_parser("write", help="write the system with the standard parameter sets "
                           f"({', '.join(STANDARD_SURFACES)} at "
                           f"{' and '.join(f'{v:g}' for v in STANDARD_SPEEDS)} m/h)")
    write.add_argument("--out", required=True, help="the .ssp file to write")
    write.add_argument("--length", type=float, default=10.0,
                       help="length of the rough section in m (default 10)")
    write.add_argument("--seed", type=int, default=1, help="terrain seed (default 1)")
    write.add_argument("--step", type=float, default=None,
                       help="communication step in s (default: "
                            f"{standard_step():g}, a quarter of the smallest default step of "
                            "the surfaces: one SSP has one step, and Jacobi engines need a "
                            "shorter one than our master)")
    write.add_argument("--rover", choices=master.ROVERS, default="planar",
                       help="the system: planar (RoverPlanar, the default) or spatial "
                            "(RoverSpatial on two TerrainProfile tracks, six WheelSoil)")
    check = sub.add_parser("check", help="validate an SSP and list its parameter sets")
    check.add_argument("file")
    container = sub.add_parser("container", help="pack a parameter set of an SSP into one "
                               "container FMU (needs fmu-manipulation-toolbox)")
    container.add_argument("--ssp", required=True, help="the .ssp file")
    container.add_argument("--parameter-set", help="the set (default: the one the SSP binds)")
    container.add_argument("--out", required=True, help="the .fmu file to write")
    args = parser.parse_args(argv)
    try:
        if args.command == "write":
            cases = standard_cases(args.length, args.seed, args.step, args.rover)
            for case in cases.values():
                check_case(case)
            out = Path(args.out)
            if out.suffix != ".ssp":
                raise ValueError(f"--out {args.out!r}: the file name must end in .ssp")
            print(write_ssp(out, cases))
        elif args.command == "container":
            name, out = write_container(args.ssp, args.out, args.parameter_set)
            print(f"{out} (parameter set {name})")
        else:
            system = read_ssp(args.file)
            check_rover_system(system)
            for name in system.names:   # every set is a case that can run
                load_case(args.file, name)
            print(f"{args.file}: valid SSP {SSP_VERSION}, {len(system.components)} components, "
                  f"{len(system.connections)} connections; parameter sets: "
                  f"{', '.join(system.names)} (default {system.bound[0] if system.bound else '-'})")
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # writing (a full disk ...): no partial archive is left
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
