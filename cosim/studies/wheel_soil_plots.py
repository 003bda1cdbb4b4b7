"""What the vanes buy: ``python -m cosim.wheel_soil_plots --out DIR``.

Writes into DIR, for the default semistep walking wheel (the WheelSoil FMU's defaults)
on a named soil set (default lrv_medium) under the rover's load share
(120 kg x 1.62 m/s^2 / 6 = 32.4 N), at the paper's 200 m/h:

- ``drawbar_pull_vs_slip.png``: drawbar pull against slip of the vaned wheel in the
  single-wheel rig (cosim.single_wheel.steady_state: free to sink under the load, mean
  over one vane pitch of rotation angles, with its range as a band) and of a plain rigid
  wheel of the same diameter and width without vanes (Bekker sinkage and resistances,
  Janosi-Hanamoto thrust), with Bekker's bulldozing resistance (solid) and without it
  (dashed);
- ``thrust_breakdown_vs_sinkage.png``: the parts of the vaned wheel's vane mechanism
  (passive earth pressure, side and bottom shear, bottom friction) against sinkage,
  means over a vane pitch in the rig at slip 0.2 under loads from 5 to 200 N, with the
  maximum thrust (the vane mechanism or the soil's capacity shear + N tan(phi), the
  smaller); for reference the maximum thrust b l c + W tan(phi) of the plain rigid
  wheel at the same load;
- ``comparison.md``: the comparison table of docs/wheel_soil.md (also printed).

Exit codes: 0 done; 1 writing failed (a full disk); 2 bad command line or output folder
(the message says which).
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT / "fmus") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmus"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cosim import cli  # noqa: E402
from cosim.studies.single_wheel import ROVER_LOAD as LOAD  # noqa: E402
from cosim.studies.single_wheel import semistep_wheel, steady_state  # noqa: E402
from wheel_soil.performance import (SPEED, rigid_wheel_performance,  # noqa: E402
                                    steady_model)
from wheel_soil.soils import SOIL_SETS  # noqa: E402

#: Slips of the comparison table [1].
TABLE_SLIPS = (0.0, 0.1, 0.2, 0.3, 0.5, 0.8)


def default_wheel():
    """The FMU's default geometry as a VaneWheel."""
    return semistep_wheel()


def vaned_wheel_performance(model, load, slip, samples=32):
    """The vaned wheel in the single-wheel rig at the paper's 200 m/h."""
    return steady_state(model, load, slip, SPEED, samples)


def drawbar_pull_curves(wheel, soil, slips):
    """{label: (mean, low, high)} drawbar pull lists over ``slips`` [N]."""
    curves = {}
    for include in (True, False):
        model = steady_model(wheel, soil, include)
        vaned = [vaned_wheel_performance(model, LOAD, s) for s in slips]
        rigid = [rigid_wheel_performance(LOAD, s, soil, wheel.width, wheel.diameter, include)
                 for s in slips]
        tag = "with bulldozing" if include else "without bulldozing"
        curves[f"vaned, {tag}"] = ([v.drawbar_pull for v in vaned],
                                   [v.drawbar_pull_min for v in vaned],
                                   [v.drawbar_pull_max for v in vaned])
        pulls = [r.drawbar_pull for r in rigid]
        curves[f"rigid, {tag}"] = (pulls, pulls, pulls)
    return curves


def plot_drawbar_pull(wheel, soil, soil_name, path):
    slips = [k / 100 for k in range(96)]
    curves = drawbar_pull_curves(wheel, soil, slips)
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    for label, (mean, low, high) in curves.items():
        color = "tab:blue" if label.startswith("vaned") else "tab:orange"
        style = "-" if "with bulldozing" in label else "--"
        ax.plot(slips, mean, style, color=color, label=label)
        if low != high:
            ax.fill_between(slips, low, high, color=color, alpha=0.12, linewidth=0)
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.set_xlabel("slip s [1]")
    ax.set_ylabel("drawbar pull [N]")
    ax.set_title(f"{soil_name}, load {LOAD:.1f} N, D {wheel.diameter * 1e3:.0f} mm "
                 f"(band: range over one vane pitch)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_thrust_breakdown(wheel, soil, soil_name, path):
    model = steady_model(wheel, soil)
    parts = {"passive earth pressure": [], "side and bottom shear": [], "bottom friction": []}
    rigid, limited, sinkages = [], [], []
    for load in [5.0 * 1.1 ** k for k in range(39)]:
        mean = vaned_wheel_performance(model, load, 0.2, samples=32)
        sinkages.append(mean.sinkage)
        parts["passive earth pressure"].append(mean.passive)
        parts["side and bottom shear"].append(mean.shear)
        parts["bottom friction"].append(mean.friction)
        limited.append(mean.thrust_max)
        rigid.append(rigid_wheel_performance(load, 0.0, soil, wheel.width,
                                             wheel.diameter).thrust_max)
    millimetres = [1e3 * z for z in sinkages]
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    ax.stackplot(millimetres, *parts.values(), labels=list(parts), alpha=0.8)
    ax.plot(millimetres, limited, "k-", lw=2,
            label="maximum thrust: shear + min(passive + friction, N tan(phi))")
    ax.plot(millimetres, rigid, "k--",
            label="plain rigid wheel at the same load: b l c + W tan(phi)")
    ax.set_xlabel("sinkage [mm]")
    ax.set_ylabel("maximum thrust [N]")
    ax.set_title(f"{soil_name}: parts of the vaned wheel's vane mechanism, means over a "
                 "vane pitch", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def comparison_table(wheel, soil, soil_name):
    """Markdown tables: static quantities and drawbar pull against slip."""
    rows = [f"Soil {soil_name}, load {LOAD:.1f} N, diameter {wheel.diameter:.3f} m, "
            f"200 m/h; vaned wheel: means over one vane pitch.", "",
            "| quantity | vaned wheel | rigid wheel |", "|---|---|---|"]
    vaned = vaned_wheel_performance(steady_model(wheel, soil), LOAD, 0.2)
    rigid = rigid_wheel_performance(LOAD, 0.2, soil, wheel.width, wheel.diameter)
    rows += [
        f"| bearing width [mm] | {1e3 * wheel.vane_width:.1f} (vanes) | {1e3 * wheel.width:.1f} |",
        f"| sinkage [mm] | {1e3 * vaned.sinkage:.2f} | {1e3 * rigid.sinkage:.2f} |",
        f"| maximum thrust [N] | {vaned.thrust_max:.2f} (vane mechanism: passive "
        f"{vaned.passive:.2f}, shear {vaned.shear:.2f}, friction {vaned.friction:.2f}) | "
        f"{rigid.thrust_max:.2f} |",
        f"| compaction resistance [N] | {vaned.compaction:.2f} | {rigid.compaction:.2f} |",
        f"| bulldozing resistance [N] | {vaned.bulldozing:.2f} | {rigid.bulldozing:.2f} |",
        "", "| slip | vaned DP [N] | rigid DP [N] | vaned DP, no bulldozing [N] | "
        "rigid DP, no bulldozing [N] |", "|---|---|---|---|---|"]
    curves = drawbar_pull_curves(wheel, soil, TABLE_SLIPS)
    for i, s in enumerate(TABLE_SLIPS):
        cells = [f"{curves[label][0][i]:.2f}" for label in (
            "vaned, with bulldozing", "rigid, with bulldozing", "vaned, without bulldozing",
            "rigid, without bulldozing")]
        low, high = curves["vaned, with bulldozing"][1][i], curves["vaned, with bulldozing"][2][i]
        cells[0] += f" ({low:.2f} .. {high:.2f})"
        low, high = (curves["vaned, without bulldozing"][1][i],
                     curves["vaned, without bulldozing"][2][i])
        cells[2] += f" ({low:.2f} .. {high:.2f})"
        rows.append(f"| {s:.1f} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"


def build_parser():
    parser = cli.ArgumentParser(prog="python -m cosim.wheel_soil_plots",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, type=cli.folder, help="output folder")
    parser.add_argument("--soil", default="lrv_medium", choices=list(SOIL_SETS),
                        help="named soil set (default lrv_medium)")
    return parser


def main(argv=None):
    args = cli.parse_with_output_folder(build_parser(), argv)
    wheel, soil = default_wheel(), SOIL_SETS[args.soil]
    try:
        plot_drawbar_pull(wheel, soil, args.soil, args.out / "drawbar_pull_vs_slip.png")
        plot_thrust_breakdown(wheel, soil, args.soil,
                              args.out / "thrust_breakdown_vs_sinkage.png")
        table = comparison_table(wheel, soil, args.soil)
        (args.out / "comparison.md").write_text(table)
    except OSError as exc:  # a full disk ...
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    print(table)
    for name in ("drawbar_pull_vs_slip.png", "thrust_breakdown_vs_sinkage.png", "comparison.md"):
        print(f"wrote {args.out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
