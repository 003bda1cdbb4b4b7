"""Climbable grade against slip of a wheel in the single-wheel rig:
``python -m cosim.climb --out DIR``.

A rover whose wheels share its weight W equally climbs a slope theta at steady speed
when each wheel's drawbar pull carries its share of the weight's downhill component:
DP(s; W cos theta) = W sin theta, i.e. DP / N = tan(theta) with the normal load
N = W cos theta (Wong, Theory of Ground Vehicles, 2008, chapter 2: the grade a vehicle
can climb from its drawbar-pull coefficient; load transfer between the axles and the
slope's effect on the soil's failure are left out). The climbable grade at slip s is the
fixed point theta = atan(DP(s; W cos theta) / (W cos theta)), DP from the rig on level
soil (cosim.single_wheel.steady_state); a negative grade means the wheel needs a downhill
to run at that slip.

Writes ``DIR/climb_grade.png`` (grade against slip, the default semistep wheel with the
FMU's default model and without its calibrated laws, with the LRV's design slopes for
scale) and ``DIR/climb_grade.csv``, and prints the table. Exit codes: 0 done; 1 writing
failed; 2 bad command line or folder.
"""
import csv
import math
import sys

from cosim import cli
from cosim.studies.single_wheel import (DAMPING, ROVER_LOAD, SPEED, V_MIN, semistep_wheel,
                                steady_state)
from wheel_soil.contact import WheelSoilModel
from wheel_soil.interaction import DING_2011, before
from wheel_soil.soils import SOIL_SETS

#: Slips of the curve [1].
SLIPS = tuple(k / 20 for k in range(1, 19))


def climbable_grade(model, weight, slip, speed, tolerance=1e-10):
    """The steepest slope [rad] a wheel carrying ``weight`` on level ground climbs at
    ``slip`` (module docstring): theta = atan(DP(W cos theta) / (W cos theta)) by
    fixed-point iteration from theta = 0 (it contracts: DP/N changes little with the load).

    Parameters
    ----------
    model : wheel_soil.contact.WheelSoilModel
    weight : float
        The wheel's share of the rover's weight W [N].
    slip : float
        [1], in [0, 1).
    speed : float
        Carriage speed [m/s].
    tolerance : float
        On theta [rad].

    Returns
    -------
    float
        theta [rad], in (-pi/2, pi/2).
    """
    theta = 0.0
    for _ in range(100):
        normal = weight * math.cos(theta)
        state = steady_state(model, normal, slip, speed)
        updated = math.atan(state.drawbar_pull / normal)
        if abs(updated - theta) < tolerance:
            return updated
        theta = updated
    raise ArithmeticError(f"the climbable grade at slip {slip:g} did not converge")


def grade_curves(soil, slips=SLIPS):
    """{label: [grade in degrees per slip]} of the default wheel, the FMU's default model
    and the model without the calibrated laws."""
    wheel = semistep_wheel()
    speed = SPEED / 3600.0
    curves = {}
    for label, interaction in (("the FMU's model (fitted on Ding et al. 2011)", DING_2011),
                               ("without slip sinkage and interface shear", before(soil))):
        model = WheelSoilModel(wheel, soil, DAMPING, V_MIN, interaction=interaction)
        curves[label] = [math.degrees(climbable_grade(model, ROVER_LOAD, s, speed))
                         for s in slips]
    return curves


def plot(curves, slips, soil_name, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    for (label, grades), style in zip(curves.items(), ("-", "--")):
        ax.plot(slips, grades, style, marker="o", ms=3, label=label)
    for grade, text in ((20.0, "LRV design slope, favourable (20 deg)"),
                        (25.0, "LRV design maximum (25 deg)")):
        ax.axhline(grade, color="grey", lw=0.8, ls=":")
        ax.text(slips[0], grade + 0.4, text, fontsize=7, color="grey")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xlabel("slip [1]")
    ax.set_ylabel("climbable grade [deg]")
    ax.set_title(f"default semistep wheel, {soil_name}, {ROVER_LOAD:.1f} N per wheel, "
                 "200 m/h: DP/N = tan(grade)", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def build_parser():
    parser = cli.ArgumentParser(prog="python -m cosim.climb", description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, type=cli.folder, help="output folder")
    parser.add_argument("--soil", default="lrv_medium", choices=list(SOIL_SETS),
                        help="named soil set (default lrv_medium)")
    return parser


def main(argv=None):
    args = cli.parse_with_output_folder(build_parser(), argv)
    curves = grade_curves(SOIL_SETS[args.soil])
    labels = list(curves)
    lines = ["| slip | " + " | ".join(f"grade [deg], {label}" for label in labels) + " |",
             "|---|" + "---|" * len(labels)]
    for i, s in enumerate(SLIPS):
        lines.append(f"| {s:.2f} | " + " | ".join(f"{curves[k][i]:.1f}" for k in labels) + " |")
    try:
        with open(args.out / "climb_grade.csv", "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["slip"] + [f"grade_deg: {label}" for label in labels])
            writer.writerows([s] + [curves[k][i] for k in labels] for i, s in enumerate(SLIPS))
        plot(curves, SLIPS, args.soil, args.out / "climb_grade.png")
    except OSError as exc:
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    print("\n".join(lines))
    print(f"wrote {args.out / 'climb_grade.png'} and {args.out / 'climb_grade.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
