"""The wheel-soil model against published single-wheel tests:
``python -m cosim.validation --out DIR [--fit]``.

Runs the single-wheel testbed (cosim.single_wheel, the WheelSoil FMU's model) on the
wheels and soil of each measured series in ``data/validation/`` (today Ding et al. 2011:
a lugged and a smooth wheel, drawbar pull, sinkage and torque against slip) and compares:

- ``DIR/validation.md``: per series and quantity the RMSE of the model before the
  calibrated laws (wheel_soil.interaction.before: Bekker's plate exponent, one Janosi
  mobilisation), with the slip-sinkage law only, with both (issue 23, a soil without
  memory) and with the soil's memory too (the FMU's defaults, issue 24), over the slips
  0.1 to 0.6, the testbed's multipass test on each series' wheel (three passes in the
  same rut), and the load the lug tips alone would carry at the measured sinkage
  (:func:`tip_bearing`); the tables of docs/validation.md (also printed);
- ``DIR/validation_ding2011.png``: measured points (with the reading uncertainty) and
  the model curves, drawbar pull, sinkage and torque against slip.

``--fit`` fits the four interaction parameters (wheel_soil.interaction.DING_2011) on
the Ding 2011 series by least squares (scipy.optimize.least_squares), each residual
divided by the reading uncertainty of its value, and prints them: the values the FMU's
defaults were set to (fitted on the soil without memory, as issue 23 did; issue 24 did
not refit them). Exit codes: 0 done; 1 writing failed; 2 bad command line or folder.
"""
import csv
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT / "fmus") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmus"))

import numpy as np  # noqa: E402
from scipy.optimize import brentq, least_squares  # noqa: E402

from cosim import cli  # noqa: E402
from cosim.studies import single_wheel  # noqa: E402
from cosim.studies.single_wheel import DAMPING, V_MIN, make_soil, steady_state  # noqa: E402
from wheel_soil.contact import WheelSoilModel  # noqa: E402
from wheel_soil.interaction import DING_2011, Interaction, before  # noqa: E402
from wheel_soil.soil_memory import DEFAULT as DEFAULT_RELOADING  # noqa: E402
from wheel_soil.soils import SOIL_SETS  # noqa: E402

#: The measured series.
DATA = ROOT / "data" / "validation" / "ding2011_single_wheel.csv"
#: Ding et al. 2011, Table 2: the planetary soil simulant (SI units, phi in deg, rho in
#: kg/m3), tested on Earth.
DING_SOIL = {"c": 250.0, "phi": 31.9, "kc": 15600.0, "kphi": 2407400.0, "n": 1.10,
             "K": 0.011, "rho": 1605.0}
EARTH_GRAVITY = 9.81
#: Carriage speed of the comparison [m/s]; it enters only through the vane-strike
#: damping term and the slip regularisation (below 0.01 m/s), neither of which matters
#: at steady state here.
SPEED = 0.01
#: The slips over which the RMSE is taken (the issue's series; the slip-0 rows carry
#: no torque reading).
RMSE_SLIPS = (0.1, 0.2, 0.3, 0.4, 0.6)
#: Quantities compared: (column, RigState field, scale to the unit shown, unit).
QUANTITIES = (("drawbar_pull_n", "drawbar_pull", 1.0, "N"),
              ("sinkage_m", "sinkage", 1e3, "mm"),
              ("torque_nm", "torque", 1.0, "N m"))


def load_series(path=DATA):
    """{series: [row dict of floats]} from a validation CSV (``#`` lines are its header)."""
    with open(path) as handle:
        rows = list(csv.DictReader(line for line in handle if not line.startswith("#")))
    series = {}
    for row in rows:
        series.setdefault(row.pop("series"), []).append(
            {k: (v if k == "status" else float(v)) for k, v in row.items()})
    return series


def series_soil():
    """The Ding 2011 soil as a Soil (Earth gravity)."""
    return make_soil(SOIL_SETS["lrv_medium"], DING_SOIL, EARTH_GRAVITY)


def series_model(rows, interaction, reloading):
    """The WheelSoil model of a series' wheel, as ``python -m cosim.single_wheel`` builds
    it from --radius, --width, --lugs and --lug-height (single_wheel.wheel_from_args), on
    the Ding soil, with the soil's memory ``reloading`` (None: none)."""
    first = rows[0]
    argv = ["--radius", repr(first["radius_m"]), "--width", repr(first["width_m"]),
            "--lugs", str(int(first["lug_count"]))]
    if first["lug_height_m"] > 0.0:
        argv += ["--lug-height", repr(first["lug_height_m"])]
    wheel = single_wheel.wheel_from_args(single_wheel.build_parser().parse_args(argv))
    return WheelSoilModel(wheel, series_soil(), DAMPING, V_MIN, interaction=interaction,
                          reloading=reloading)


def rig_states(rows, variant, slips):
    """The rig at ``slips`` for a variant (interaction, reloading)."""
    model = series_model(rows, *variant)
    return [steady_state(model, rows[0]["load_n"], s, SPEED) for s in slips]


def measured(rows, column):
    return {row["slip"]: row[column] for row in rows}


def rmse(rows, states, column, field, scale):
    """RMSE over RMSE_SLIPS of the model against the measured column [unit shown]."""
    data = measured(rows, column)
    errors = [scale * (getattr(s, field) - data[s.slip]) for s in states if s.slip in RMSE_SLIPS]
    return math.sqrt(math.fsum(e * e for e in errors) / len(errors))


def variants(soil):
    """The models compared, (interaction, reloading): before the calibrated laws, the
    slip-sinkage law alone (its fitted values, the interface over K), both (issue 23, no
    memory) and with the soil's memory (the FMU's defaults)."""
    return {"before": (before(soil), None),
            "slip sinkage only": (DING_2011._replace(interface_K=soil.K), None),
            "both laws, no memory (issue 23)": (DING_2011, None),
            "after (the FMU's defaults, with memory)": (DING_2011, DEFAULT_RELOADING)}


def comparison(series):
    """{variant: {series: {column: rmse}}} and the states at the data slips."""
    soil = series_soil()
    table, states = {}, {}
    for name, variant in variants(soil).items():
        for key, rows in series.items():
            slips = [row["slip"] for row in rows]
            result = rig_states(rows, variant, slips)
            states[name, key] = result
            table.setdefault(name, {})[key] = {
                column: rmse(rows, result, column, field, scale)
                for column, field, scale, _ in QUANTITIES}
    return table, states


def markdown(series, table, states):
    load = {key: rows[0]["load_n"] for key, rows in series.items()}
    lines = ["| model | series | DP RMSE [N] | DP RMSE / W | sinkage RMSE [mm] | "
             "torque RMSE [N m] |", "|---|---|---|---|---|---|"]
    for name, per_series in table.items():
        for key, values in per_series.items():
            dp = values["drawbar_pull_n"]
            lines.append(f"| {name} | {key} | {dp:.2f} | {dp / load[key]:.3f} | "
                         f"{values['sinkage_m']:.2f} | {values['torque_nm']:.2f} |")
    lines += ["", "| series | slip | DP measured / before / after [N] | sinkage measured / "
              "before / after [mm] | torque measured / before / after [N m] |",
              "|---|---|---|---|---|"]
    names = list(table)
    for key, rows in series.items():
        for i, row in enumerate(rows):
            cells = []
            for column, field, scale, _ in QUANTITIES:
                model = [scale * getattr(states[name, key][i], field)
                         for name in (names[0], names[-1])]
                cells.append(f"{scale * row[column]:.1f} / {model[0]:.1f} / {model[1]:.1f}")
            lines.append(f"| {key} | {row['slip']:.1f} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: The slips and number of passes of the multipass comparison.
MULTIPASS_SLIPS = (0.1, 0.3, 0.6)
MULTIPASS_COUNT = 3


def multipass(series):
    """Markdown table of the testbed's multipass test (single_wheel.passes) on each
    series' wheel, load and soil with the FMU's defaults: per slip and pass the sinkage,
    the floor of the rut met, the added sinkage and the drawbar pull. No multipass data
    of these wheels was found: the published direction (Tanaka et al., ISTVS 2024: a
    grouser wheel over FJS-1 five times) is what it is held against."""
    lines = [f"The multipass test, {MULTIPASS_COUNT} passes over the same track (the soil's "
             "memory; docs/validation.md, \"Multipass\"):", "",
             "| series | slip | pass | sinkage [mm] | rut floor [mm] | added sinkage [mm] | "
             "DP [N] | torque [N m] |", "|---|---|---|---|---|---|---|---|"]
    for key, rows in series.items():
        model = series_model(rows, DING_2011, DEFAULT_RELOADING)
        for slip in MULTIPASS_SLIPS:
            for state in single_wheel.passes(model, rows[0]["load_n"], slip, SPEED,
                                             MULTIPASS_COUNT):
                lines.append(f"| {key} | {slip:.1f} | {state.passage} | "
                             f"{1e3 * state.sinkage:.2f} | {1e3 * state.rut_floor:.2f} | "
                             f"{1e3 * single_wheel.field_of(state, 'added_sinkage'):.2f} | "
                             f"{state.drawbar_pull:.1f} | {state.torque:.2f} |")
    return "\n".join(lines) + "\n"


#: Rotation angles over one lug pitch the tip-only bearing is averaged over.
TIP_PHASES = 64


def tip_load(wheel, soil, depth):
    """The load the lug tips alone carry with the tip circle ``depth`` [m] deep [N]: each
    tip a Bekker plate of its own footprint, p = (kc / t + kphi) z^n over t x b (t the
    tip's thickness along the rim, the plate's smaller dimension as Bekker's law asks;
    b the bearing width; n the soil's plate exponent), z its depth below the surface;
    the vertical components of the tips in the soil summed and averaged over the lug's
    rotation angle (Bekker's plate-sinkage law, wheel_soil.bekker, on the tips alone: the
    issue's premise that one or two tips carry a vaned wheel's load)."""
    radius, pitch, t = wheel.radius, wheel.pitch, wheel.vane_thickness
    modulus = (soil.kc / t + soil.kphi) * t * wheel.vane_width  # N per m^n of depth
    load = 0.0
    for phase in np.arange(TIP_PHASES) * pitch / TIP_PHASES:
        angles = phase + pitch * np.arange(-3, 4)
        tips = radius * np.cos(angles) - (radius - depth)
        engaged = tips > 0.0
        load += float(np.sum(modulus * tips[engaged] ** soil.n * np.cos(angles[engaged])))
    return load / TIP_PHASES


def tip_bearing(rows):
    """For each row of a lugged series measured at a sinkage below the lug height (the
    rim out of the soil, so that only the tips bear): (slip [1], measured sinkage [m],
    the load the tips alone carry there [N], and the sinkage at which they would carry
    the wheel's load [m], a root by Brent's method)."""
    wheel = series_model(rows, DING_2011, None).wheel
    soil = series_soil()
    load = rows[0]["load_n"]
    carrying = brentq(lambda z: tip_load(wheel, soil, z) - load, 1e-4, 0.5 * wheel.radius,
                      xtol=1e-7)
    return [(row["slip"], row["sinkage_m"], tip_load(wheel, soil, row["sinkage_m"]),
             carrying) for row in rows if row["sinkage_m"] < wheel.vane_height]


def tip_table(series):
    """Markdown lines of :func:`tip_bearing` for the lugged series."""
    lines = ["The lug tips alone, where the measured sinkage is below the lug height "
             "(Bekker's plate law on each tip's footprint; docs/validation.md, \"The vane "
             "tips\"):", "",
             "| series | slip | measured sinkage [mm] | load on the tips alone there [N] | "
             "sinkage at which they carry the wheel's load [mm] | wheel load [N] |",
             "|---|---|---|---|---|---|"]
    for key, rows in series.items():
        if rows[0]["lug_count"] == 0:
            continue
        for slip, depth, load, carrying in tip_bearing(rows):
            lines.append(f"| {key} | {slip:.1f} | {1e3 * depth:.1f} | {load:.1f} | "
                         f"{1e3 * carrying:.1f} | {rows[0]['load_n']:g} |")
    return "\n".join(lines) + "\n"


def plot(series, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    soil = series_soil()
    curves = np.linspace(0.0, 0.7, 36)
    fig, axes = plt.subplots(len(series), 3, figsize=(12.0, 3.6 * len(series)), squeeze=False)
    for row_axes, (key, rows) in zip(axes, series.items()):
        modelled = {name: rig_states(rows, variant, curves)
                    for name, variant in variants(soil).items()}
        for ax, (column, field, scale, unit) in zip(row_axes, QUANTITIES):
            uncertainty = {"drawbar_pull_n": "drawbar_pull_uncertainty_n",
                           "sinkage_m": "sinkage_uncertainty_m",
                           "torque_nm": "torque_uncertainty_nm"}[column]
            ax.errorbar([r["slip"] for r in rows], [scale * r[column] for r in rows],
                        yerr=[scale * r[uncertainty] for r in rows], fmt="ko", ms=4,
                        capsize=3, label="measured (Ding et al. 2011, read off Fig. 9)")
            for (name, states), style in zip(modelled.items(), (":", "--", "-.", "-")):
                ax.plot(curves, [scale * getattr(s, field) for s in states], style, label=name)
            ax.set_xlabel("slip [1]")
            ax.set_ylabel(f"{field.replace('_', ' ')} [{unit}]")
            ax.set_title(key, fontsize=9)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def fit(series):
    """Least-squares fit of the Interaction on the series: residuals divided by the
    reading uncertainties, over RMSE_SLIPS. Returns the fitted Interaction."""
    soil = series_soil()

    def residuals(x):
        interaction = Interaction(*x)
        out = []
        for rows in series.values():
            used = [r for r in rows if r["slip"] in RMSE_SLIPS]
            for state, row in zip(rig_states(rows, (interaction, None),
                                             [r["slip"] for r in used]), used):
                out += [(state.drawbar_pull - row["drawbar_pull_n"])
                        / row["drawbar_pull_uncertainty_n"],
                        (state.sinkage - row["sinkage_m"]) / row["sinkage_uncertainty_m"],
                        (state.torque - row["torque_nm"]) / row["torque_uncertainty_nm"]]
        return out

    start = [DING_2011.n0_shift, DING_2011.n1, DING_2011.n1_lug, DING_2011.interface_K]
    result = least_squares(residuals, start, bounds=([-0.9, 0.0, 0.0, 1e-5],
                                                     [0.9, 1.5, 20.0, soil.K]),
                           x_scale=[0.1, 0.1, 1.0, 1e-3])
    return Interaction(*result.x)


def build_parser():
    parser = cli.ArgumentParser(prog="python -m cosim.validation",
                                description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, type=cli.folder, help="output folder")
    parser.add_argument("--fit", action="store_true",
                        help="also fit the interaction parameters on the Ding 2011 series "
                             "and print them")
    return parser


def main(argv=None):
    args = cli.parse_with_output_folder(build_parser(), argv)
    series = load_series()
    if args.fit:
        fitted = fit(series)
        print("fitted on " + ", ".join(series) + ": " + ", ".join(
            f"{k} = {v:.4g}" for k, v in fitted._asdict().items()))
    table, states = comparison(series)
    text = (markdown(series, table, states) + "\n" + multipass(series) + "\n"
            + tip_table(series))
    try:
        (args.out / "validation.md").write_text(text)
        plot(series, args.out / "validation_ding2011.png")
    except OSError as exc:
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    print(text)
    print(f"wrote {args.out / 'validation.md'} and {args.out / 'validation_ding2011.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
