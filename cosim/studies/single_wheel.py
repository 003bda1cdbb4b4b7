"""Single-wheel testbed: ``python -m cosim.single_wheel``.

The WheelSoil FMU's model (wheel_soil.contact.WheelSoilModel, the code the FMU runs, with
the FMU's parameter defaults) in a single-wheel rig as the published test beds run it
(e.g. Ding et al. 2011, J. Terramechanics 48(1) 27-45): a prescribed vertical load and
slip, the carriage moving at a constant speed over level soil, the wheel free to sink;
the drawbar pull, driving torque and sinkage at steady state, averaged over one whole
vane pitch of rotation angles (:func:`steady_state`).

Any wheel: tip radius, width, number of lugs or vanes (0: a smooth rim), their height,
thickness, rows, sweep, angle and bearing width; ``--wheel semistep`` starts from the
paper's semistep walking wheel (the FMU's default geometry), ``--wheel plain`` (the
default) from straight radial lugs across the full width in one row. Any soil: a named
set (``--soil``), or parameters (``--soil-params``, SI units, phi in degrees; the unit
weight is rho times ``--gravity``), which replace the named set's values.

    python -m cosim.single_wheel --radius 0.15735 --width 0.165 --lugs 30 \\
        --lug-height 0.010 --load 80 --gravity 9.81 \\
        --soil-params c=250,phi=31.9,kc=15600,kphi=2407400,n=1.10,K=0.011,rho=1605 \\
        --slips 0.1,0.2,0.3,0.4,0.6 --json

``--json`` prints a JSON list, one object per slip: ``{"slip", "drawbar_pull_n",
"torque_nm", "sinkage_m"}``. ``--passes N`` runs the same wheel over the same soil N
times, each pass in the rut of the one before (:func:`passes`; the soil's memory,
wheel_soil.soil_memory): one object per slip and pass, with ``"pass"`` (1: virgin soil),
``"rut_floor_m"`` (the rebounded floor of the rut it met) and ``"added_sinkage_m"``
(how far the tip circle sinks below that floor; pass 1: below the virgin surface). Without it a table is printed; with ``--out DIR`` the
command also writes ``DIR/single_wheel.csv`` and ``DIR/single_wheel.png`` (drawbar pull,
sinkage and torque against slip).

Exit codes: 0 done; 1 writing failed (a full disk) or the wheel cannot carry the load;
2 a bad command line or value (one line naming it).
"""
import argparse
import csv
import dataclasses
import json
import math
import sys
from collections import namedtuple
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT / "fmus") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmus"))

import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from cosim import cli  # noqa: E402
from wheel_soil.contact import ContactForces, WheelSoilModel  # noqa: E402
from wheel_soil.geometry import GEOMETRY, PARAMETER_NAMES, VaneWheel  # noqa: E402
from wheel_soil.interaction import DING_2011, FITTED_SLIP, Interaction  # noqa: E402
from wheel_soil.interaction import PARAMETER_NAMES as INTERACTION_NAMES  # noqa: E402
from wheel_soil.soil_memory import DEFAULT as DEFAULT_RELOADING  # noqa: E402
from wheel_soil.soil_memory import PARAMETER_NAMES as RELOADING_NAMES  # noqa: E402
from wheel_soil.soils import (LUNAR_GRAVITY, SMOOTH_METAL_FRICTION_RATIO,  # noqa: E402
                              SOIL_FIELDS, SOIL_SETS, Soil)

#: The FMU's defaults of the parameters that are not geometry or soil.
DAMPING = 5.0
V_MIN = 0.01
#: The rover's load share per wheel: 120 kg on six wheels in lunar gravity [N].
ROVER_LOAD = 120.0 * LUNAR_GRAVITY / 6.0
#: Carriage speed: the paper's 200 m/h [m/h].
SPEED = 200.0

#: --soil-params keys and the Soil field each sets; phi and delta in degrees, rho the
#: density [kg/m3] (the unit weight is rho times --gravity).
SOIL_KEYS = ("c", "phi", "kc", "kphi", "n", "K", "rho", "delta", "mu_m")
#: --reloading keys: the fields of soil_memory.Reloading.
RELOADING_KEYS = ("k0", "Au")

RigState = namedtuple("RigState", (
    "slip", "drawbar_pull", "torque", "sinkage", "normal_force", "thrust", "thrust_max",
    "compaction", "bulldozing", "passive", "shear", "friction", "drawbar_pull_min",
    "drawbar_pull_max", "height", "omega", "speed", "angles", "rut_floor", "rut_depth",
    "rut_pressure", "passage", "circle_depth"))
RigState.__doc__ = """The wheel at one load and slip in the rig (:func:`steady_state`):
means over one vane pitch of rotation angles.

slip : prescribed slip [1]
drawbar_pull : mean horizontal soil force [N]; drawbar_pull_min/max: its range [N]
torque : mean driving torque, minus the soil moment [N.m]
sinkage : mean depth of the lowest vane tip below the soil surface [m]
normal_force : mean normal force, the load [N]
thrust, thrust_max, compaction, bulldozing, passive, shear, friction : means of the
    model's breakdown (wheel_soil.contact.ContactForces) [N]
height : axle height above the soil surface [m]
omega : spin rate [rad/s]
speed : carriage speed [m/s]
angles : the rotation angles averaged over [rad]
rut_floor : the rebounded floor of the rut the wheel met [m] (0: virgin soil)
rut_depth, rut_pressure : the rut it leaves: the means over the pitch of the largest depth
    and of the pressure the soil under its bottom has carried [m], [Pa]
passage : the pass over the same soil [1] (1: virgin soil; :func:`passes`)
circle_depth : depth of the tip circle below the virgin surface, R - height [m]: the
    measure of the soil's memory (the rut the tips cut)
"""


def rig_angles(wheel, samples):
    """Rotation angles spread evenly over one vane pitch [rad]; one angle for a smooth
    rim, whose forces do not depend on it.

    Parameters
    ----------
    wheel : wheel_soil.geometry.VaneWheel
    samples : int
        Angles per pitch [1], >= 1.

    Returns
    -------
    list of float
    """
    if wheel.smooth:
        return [0.0]
    return [k * wheel.pitch / samples for k in range(samples)]


def rig_inputs(height, speed, omega, angle, slip):
    """The WheelSoil model's state (z, vx, vz, omega, angle, ground height, slope,
    sinkage_slip) of the rig at one rotation angle: level ground at height 0, no
    vertical motion, the soil worked at the prescribed slip (steady state: the FMU's
    state slip_sinkage.slip has relaxed to it). The first seven are the FMU's inputs."""
    return (height, speed, 0.0, omega, angle, 0.0, 0.0, min(slip, FITTED_SLIP))


def steady_state(model, load, slip, speed, samples=32, rut=(0.0, 0.0), passage=1):
    """The wheel in a single-wheel rig: a constant vertical load and slip, free to sink;
    forces averaged over one whole vane pitch of rotation angles.

    The carriage moves at ``speed`` over level soil, the wheel turns at
    omega = v / (R (1 - s)) (slip with the tip radius R, as the rigs define it), and the
    axle settles where the normal force carries the load. The axle height is held over
    the pitch (the carriage's inertia filters the vane ripple), the soil worked at the
    prescribed slip (the model's state s_f at steady state), and found so that the mean
    normal force over the angles equals ``load``: a root, by Brent's method
    (scipy.optimize.brentq), of the mean normal force against the depth of the tip
    circle, which grows with it. The soil's memory (wheel_soil.soil_memory) runs along:
    the angles are passed in order over two pitches, the wheel's own memory advancing by
    the carriage's travel between them (WheelSoilModel.advance), and the second pitch is
    averaged; ``rut`` is the track a previous pass left, uniform along it. The drawbar
    pull is the mean horizontal soil force, the torque the mean driving torque (minus the
    soil moment), the sinkage the mean depth of the lowest vane tip.

    Parameters
    ----------
    model : wheel_soil.contact.WheelSoilModel
    load : float
        Vertical load W [N], > 0.
    slip : float
        Slip s [1], in [0, 1).
    speed : float
        Carriage speed v [m/s], > 0.
    samples : int
        Rotation angles over one vane pitch [1] (:func:`rig_angles`).
    rut : (float, float)
        The largest depth below the virgin surface [m] and the pressure [Pa] the soil of
        the track has carried (default virgin soil).
    passage : int
        The pass this is, for the result [1].

    Returns
    -------
    RigState

    Raises
    ------
    ValueError
        The wheel cannot carry the load before it sinks to 0.95 of its radius.
    """
    radius = model.wheel.radius
    omega = speed / (radius * (1.0 - slip))
    angles = rig_angles(model.wheel, samples)
    dt = model.wheel.pitch / len(angles) / omega  # time between two angles
    rut = tuple(rut)

    def forces(depth):
        own, states = (0.0, 0.0), []
        for k, angle in enumerate(angles + angles):
            state = rig_inputs(radius - depth, speed, omega, angle, slip) + rut + own
            values = model.values(state)
            own = model.advance(state, values, dt)[1:]
            if k >= len(angles):
                states.append(ContactForces._make(values))
        return states

    def excess(depth):
        return math.fsum(f.force_z for f in forces(depth)) / len(angles) - load

    low, high, deepest = 0.0, 1e-3 * radius, 0.95 * radius
    while excess(high) < 0.0:
        if high == deepest:
            raise ValueError(f"the wheel cannot carry load = {load:g} N at slip {slip:g}: it "
                             f"would sink deeper than {deepest:g} m, outside the model")
        low, high = high, min(2.0 * high, deepest)
    depth = brentq(excess, low, high, xtol=1e-13, rtol=4 * np.finfo(float).eps)
    states = forces(depth)

    def mean(field):
        return math.fsum(getattr(f, field) for f in states) / len(states)

    pulls = [f.force_x for f in states]
    return RigState(
        slip=slip, drawbar_pull=mean("force_x"), torque=-mean("torque"),
        sinkage=mean("sinkage"), normal_force=mean("force_z"), thrust=mean("thrust"),
        thrust_max=mean("thrust_max"), compaction=mean("resistance_compaction"),
        bulldozing=mean("resistance_bulldozing"), passive=mean("thrust_passive"),
        shear=mean("thrust_shear"), friction=mean("thrust_friction"),
        drawbar_pull_min=min(pulls), drawbar_pull_max=max(pulls),
        height=radius - depth, omega=omega, speed=speed, angles=tuple(angles),
        rut_floor=states[0].rut_floor, rut_depth=mean("memory_depth"),
        rut_pressure=mean("memory_pressure"), passage=passage, circle_depth=depth)


def passes(model, load, slip, speed, count, samples=32):
    """The same wheel over the same soil ``count`` times (a multipass test): pass 1 on
    virgin soil, each further pass in the rut the one before left (its rut_depth and
    rut_pressure, uniform along the track: the vane ripple of the rut is averaged).

    Parameters
    ----------
    model, load, slip, speed, samples
        As :func:`steady_state`.
    count : int
        Passes [1], >= 1.

    Returns
    -------
    list of RigState
        One per pass, in order.
    """
    states, rut = [], (0.0, 0.0)
    for passage in range(1, count + 1):
        state = steady_state(model, load, slip, speed, samples, rut, passage)
        states.append(state)
        rut = (state.rut_depth, state.rut_pressure)
    return states


def semistep_wheel():
    """The paper's semistep walking wheel: the WheelSoil FMU's default geometry."""
    return VaneWheel(**{field: start for field, start, *_ in GEOMETRY})


def plain_wheel():
    """Straight radial lugs across the full width in one row, otherwise the semistep
    wheel's size, lug count, height and thickness (the base of ``--wheel plain``)."""
    base = semistep_wheel()
    return dataclasses.replace(base, vane_width=base.width, vane_rows=1, vane_angle=0.0,
                               vane_sweep=0.0, row_phase=0.0)


def make_soil(base, values, gravity):
    """A Soil from a named set and --soil-params values.

    Parameters
    ----------
    base : wheel_soil.soils.Soil
        The named set whose values are not given.
    values : dict
        {key of SOIL_KEYS: value} in the command's units (phi, delta in deg; rho in
        kg/m3).
    gravity : float
        [m/s2], for the unit weight rho g.

    Returns
    -------
    wheel_soil.soils.Soil
        Where phi is given and delta is not, delta = SMOOTH_METAL_FRICTION_RATIO phi and,
        unless given, mu_m = tan(delta), as in the named sets.
    """
    fields = {f: getattr(base, f) for f in SOIL_FIELDS}
    for key, value in values.items():
        if key in ("phi", "delta"):
            fields[key] = math.radians(value)
        elif key == "rho":
            fields["gamma"] = value * gravity
        else:
            fields[key] = value
    if "phi" in values and "delta" not in values:
        fields["delta"] = SMOOTH_METAL_FRICTION_RATIO * fields["phi"]
    if ("phi" in values or "delta" in values) and "mu_m" not in values:
        fields["mu_m"] = math.tan(fields["delta"])
    return Soil(**fields)


def key_values(text, keys, what):
    """argparse helper: ``k=v,k=v`` into {k: float}, keys from ``keys``."""
    values = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in keys:
            raise argparse.ArgumentTypeError(
                f"{what} item {item!r} is not KEY=VALUE with KEY one of {', '.join(keys)}")
        try:
            number = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} {key} = {value.strip()!r} is not a "
                                             "number") from None
        if not math.isfinite(number):
            raise argparse.ArgumentTypeError(f"{what} {key} = {number} is not a finite number")
        values[key] = number
    return values


def slip_list(text):
    """argparse type: comma-separated slips, each in [0, 1)."""
    try:
        slips = [float(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"slips {text!r} are not comma-separated "
                                         "numbers") from None
    bad = [s for s in slips if not 0.0 <= s < 1.0]
    if not slips or bad:
        raise argparse.ArgumentTypeError(
            f"slip {bad[0] if bad else text!r} is out of range: slips must be in [0, 1)")
    return slips


def positive(unit):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and value > 0.0):
            raise argparse.ArgumentTypeError(f"{value:g} {unit} is out of range: must be > 0")
        return value
    return parse


def build_parser():
    parser = cli.ArgumentParser(prog="python -m cosim.single_wheel",
                                description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="\n".join(__doc__.split("\n")[2:]))
    wheel = parser.add_argument_group("wheel (defaults: --wheel)")
    wheel.add_argument("--wheel", choices=("plain", "semistep"), default="plain",
                       help="base geometry: plain straight lugs across the width (default) "
                            "or the paper's semistep walking wheel (the FMU's defaults)")
    wheel.add_argument("--radius", type=positive("m"), help="tip radius R [m] (0.15)")
    wheel.add_argument("--width", type=positive("m"),
                       help="wheel width [m] (0.14); the bearing width of a plain wheel")
    wheel.add_argument("--vane-width", type=positive("m"),
                       help="bearing (vane) width b0 of all rows [m] (plain: the width; "
                            "semistep 0.1225)")
    wheel.add_argument("--lugs", type=int, help="number of lugs or vane groups, 0: a smooth "
                                                "rim (12)")
    wheel.add_argument("--lug-height", type=positive("m"), help="lug height [m] (0.02)")
    wheel.add_argument("--lug-thickness", type=positive("m"),
                       help="lug tip thickness along the rim [m] (0.004)")
    wheel.add_argument("--rows", type=int, help="lug rows across the width (plain 1, "
                                                "semistep 2)")
    wheel.add_argument("--sweep", type=float, help="chevron sweep [deg] (plain 0, semistep 30)")
    wheel.add_argument("--lug-angle", type=float,
                       help="lug inclination from the radius, tip leading [deg] "
                            "(plain 0, semistep 15)")
    wheel.add_argument("--row-phase", type=float, help="rotation of each further row [deg] (0)")
    test = parser.add_argument_group("test")
    test.add_argument("--load", type=positive("N"), default=ROVER_LOAD,
                      help=f"vertical load [N] (default {ROVER_LOAD:.1f}: the rover's share)")
    test.add_argument("--gravity", type=positive("m/s2"), default=LUNAR_GRAVITY,
                      help=f"gravity for the unit weight rho g of --soil-params [m/s2] "
                           f"(default {LUNAR_GRAVITY}, the Moon)")
    test.add_argument("--slips", type=slip_list, default=[0.0, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8],
                      help="comma-separated slips in [0, 1) (default 0,0.1,0.2,0.3,0.4,0.6,0.8)")
    test.add_argument("--speed", type=cli.speed, default=SPEED,
                      help=f"carriage speed [m/h] (default {SPEED:g})")
    test.add_argument("--samples", type=int, default=32,
                      help="rotation angles averaged over one pitch (default 32)")
    test.add_argument("--passes", type=int,
                      help="run the same wheel over the same soil N times, each pass in the "
                           "rut of the one before (a multipass test): one result per slip "
                           "and pass, with its pass (1: virgin soil), the rut floor it met "
                           "and its added sinkage")
    soil = parser.add_argument_group("soil")
    soil.add_argument("--soil", choices=list(SOIL_SETS), default="lrv_medium",
                      help="named soil set (default lrv_medium); --soil-params replace its values")
    soil.add_argument("--soil-params", type=lambda t: key_values(t, SOIL_KEYS, "--soil-params"),
                      default={}, help="KEY=VALUE,... with KEY in " + ", ".join(SOIL_KEYS)
                      + " (SI units: c Pa, kc N/m^(n+1), kphi N/m^(n+2), K m, rho kg/m3; "
                        "phi, delta deg)")
    model = parser.add_argument_group("model (the WheelSoil FMU's parameters)")
    model.add_argument("--interaction",
                       type=lambda t: key_values(t, Interaction._fields, "--interaction"),
                       default={}, help="KEY=VALUE,... replacing the slip-sinkage and "
                       "interface-shear values (" + ", ".join(
                           f"{k}={v:g}" for k, v in DING_2011._asdict().items()) + ")")
    model.add_argument("--damping", type=float, default=DAMPING,
                       help=f"contact.damping [s/m] (default {DAMPING:g})")
    model.add_argument("--bulldozing", action="store_true", help="include Bekker bulldozing")
    model.add_argument("--reloading", type=lambda t: key_values(t, RELOADING_KEYS, "--reloading"),
                       default={}, help="KEY=VALUE,... replacing the soil memory's reloading "
                       "modulus (" + ", ".join(f"{k}={getattr(DEFAULT_RELOADING, k):g}"
                                               for k in RELOADING_KEYS) + "; Pa/m, Pa/m2)")
    model.add_argument("--no-memory", action="store_true",
                       help="the soil without memory (memory.enabled = 0: the former model)")
    out = parser.add_argument_group("output")
    out.add_argument("--json", action="store_true", help="print a JSON list, one object per slip")
    out.add_argument("--out", type=cli.folder, help="also write single_wheel.csv and "
                                                     "single_wheel.png into this folder")
    return parser


def wheel_from_args(args):
    """The VaneWheel of the command line (ValueError naming a bad value)."""
    base = semistep_wheel() if args.wheel == "semistep" else plain_wheel()
    given = {"diameter": None if args.radius is None else 2.0 * args.radius,
             "width": args.width, "vane_count": args.lugs, "vane_height": args.lug_height,
             "vane_thickness": args.lug_thickness, "vane_rows": args.rows,
             "vane_sweep": None if args.sweep is None else math.radians(args.sweep),
             "vane_angle": None if args.lug_angle is None else math.radians(args.lug_angle),
             "row_phase": None if args.row_phase is None else math.radians(args.row_phase)}
    fields = {k: v for k, v in given.items() if v is not None}
    if args.vane_width is not None:
        fields["vane_width"] = args.vane_width
    elif args.wheel == "plain":  # the bearing width is the wheel's
        fields["vane_width"] = fields.get("width", base.width)
    return dataclasses.replace(base, **fields)


def rig_from_args(args):
    """(model, load, speed [m/s]) of the command line; ValueError naming a bad value."""
    soil = make_soil(SOIL_SETS[args.soil], args.soil_params, args.gravity)
    interaction = DING_2011._replace(**args.interaction)
    if args.samples < 1:
        raise ValueError(f"--samples {args.samples} is out of range: must be >= 1")
    if args.passes is not None and not 1 <= args.passes <= MAX_PASSES:
        raise ValueError(f"--passes {args.passes} is out of range: must be in [1, {MAX_PASSES}]")
    reloading = None if args.no_memory else dataclasses.replace(DEFAULT_RELOADING,
                                                                 **args.reloading)
    model = WheelSoilModel(wheel_from_args(args), soil, args.damping, V_MIN,
                           include_bulldozing=args.bulldozing, interaction=interaction,
                           reloading=reloading)
    return model, args.load, args.speed / 3600.0


def fmu_parameters(model):
    """The WheelSoil FMU's parameter values that make it the model ``model`` (for a host
    to run the same wheel and soil): geometry, soil.*, the interaction, damping,
    bulldozing, slip_v_min and the soil's memory."""
    values = {PARAMETER_NAMES[f]: getattr(model.wheel, f) for f in PARAMETER_NAMES}
    values.update({f"soil.{f}": getattr(model.soil, f) for f in SOIL_FIELDS})
    values.update({INTERACTION_NAMES[f]: getattr(model.interaction, f)
                   for f in INTERACTION_NAMES})
    values.update({"contact.damping": model.damping, "slip_v_min": model.v_min,
                   "bulldozing.enabled": int(model.bulldozing is not None),
                   "memory.enabled": int(model.reloading is not None)})
    if model.reloading is not None:
        values.update({RELOADING_NAMES[f]: getattr(model.reloading, f)
                       for f in RELOADING_NAMES})
    return values


COLUMNS = (("slip", "slip", 1.0), ("drawbar_pull_n", "drawbar_pull", 1.0),
           ("torque_nm", "torque", 1.0), ("sinkage_m", "sinkage", 1.0))
#: The further columns of a multipass test (--passes).
PASS_COLUMNS = (("pass", "passage", 1.0), ("rut_floor_m", "rut_floor", 1.0),
                ("added_sinkage_m", "added_sinkage", 1.0))
#: Most passes over one track.
MAX_PASSES = 100
CSV_COLUMNS = COLUMNS + (("normal_force_n", "normal_force", 1.0), ("thrust_n", "thrust", 1.0),
                         ("compaction_n", "compaction", 1.0),
                         ("bulldozing_n", "bulldozing", 1.0),
                         ("drawbar_pull_min_n", "drawbar_pull_min", 1.0),
                         ("drawbar_pull_max_n", "drawbar_pull_max", 1.0))


def field_of(state, field):
    """A RigState's field, or its added sinkage: how far the tip circle sinks below the
    floor of the rut it met, circle_depth - rut_floor [m] (pass 1: below the virgin
    surface)."""
    if field == "added_sinkage":
        return state.circle_depth - state.rut_floor
    return getattr(state, field)


def records(states, columns=COLUMNS):
    """[{column: value}] of the rig states."""
    return [{name: field_of(state, field) for name, field, _ in columns} for state in states]


def table(states, load, multipass=False):
    head = f"{'slip':>6} {'DP [N]':>9} {'DP/W':>7} {'torque [N m]':>13} {'sinkage [mm]':>13}"
    lines = [head + (f" {'pass':>5} {'rut floor [mm]':>15} {'added [mm]':>11}"
                     if multipass else "")]
    for s in states:
        line = (f"{s.slip:6.3f} {s.drawbar_pull:9.3f} {s.drawbar_pull / load:7.3f} "
                f"{s.torque:13.4f} {1e3 * s.sinkage:13.3f}")
        if multipass:
            line += (f" {s.passage:5d} {1e3 * s.rut_floor:15.3f} "
                     f"{1e3 * field_of(s, 'added_sinkage'):11.3f}")
        lines.append(line)
    return "\n".join(lines)


def write_outputs(folder, states, title, multipass=False):
    """single_wheel.csv and single_wheel.png in ``folder`` (one line and curve per pass
    of a multipass test)."""
    columns = CSV_COLUMNS + (PASS_COLUMNS if multipass else ())
    with open(folder / "single_wheel.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, [name for name, *_ in columns])
        writer.writeheader()
        writer.writerows(records(states, columns))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.8))
    sinkage = ("added_sinkage", 1e3, "added sinkage [mm]") if multipass else \
        ("sinkage", 1e3, "sinkage [mm]")
    for ax, (field, scale, label) in zip(axes, (("drawbar_pull", 1.0, "drawbar pull [N]"),
                                                sinkage,
                                                ("torque", 1.0, "driving torque [N m]"))):
        for passage in sorted({s.passage for s in states}):
            chosen = [s for s in states if s.passage == passage]
            ax.plot([s.slip for s in chosen], [scale * field_of(s, field) for s in chosen],
                    "o-", label=f"pass {passage}")
        ax.set_xlabel("slip [1]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if multipass:
        axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(folder / "single_wheel.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        model, load, speed = rig_from_args(args)
        if args.out is not None:
            cli.writable_folder(args.out)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    multipass = args.passes is not None
    try:
        if multipass:
            states = [state for s in args.slips
                      for state in passes(model, load, s, speed, args.passes, args.samples)]
        else:
            states = [steady_state(model, load, s, speed, args.samples) for s in args.slips]
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(records(states, COLUMNS + (PASS_COLUMNS if multipass else ()))))
    else:
        print(table(states, load, multipass))
    if args.out is not None:
        wheel = model.wheel
        title = (f"R {wheel.radius * 1e3:.1f} mm, b0 {wheel.vane_width * 1e3:.1f} mm, "
                 f"{wheel.vane_count} lugs of {wheel.vane_height * 1e3:.1f} mm, load {load:g} N")
        try:
            write_outputs(args.out, states, title, multipass)
        except OSError as exc:
            print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
            return 1
        if not args.json:
            print(f"wrote {args.out / 'single_wheel.csv'} and {args.out / 'single_wheel.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
