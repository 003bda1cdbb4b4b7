"""Reference calculation of the paper's regime: rigid vanes on rigid faceted ground with
Adams' IMPACT contact, ``python -m cosim.rigid_reference --out DIR``.

The paper's ADAMS model is rigid solids in contact. This script puts the project's
planar rover (the RoverPlanar FMU's model, in process, with its defaults: rocker-bogie
linkage, masses, wheel-speed and vehicle-speed controllers) on rigid wheels whose 12
straight vanes are rigid points on the tip circle (R = 0.15 m), and the ground is the
terrain profile's knots joined by straight facets (0.05 m apart: the 50 mm faceted
surface the paper imports into ADAMS). No soil: every vane tip below a facet gets

- a normal force by Adams' IMPACT function in Adams' default units (mm, N, s):
  F = K d^e + STEP(d, 0, 0, d_max, C) d', d the penetration along the facet normal [mm],
  d' its rate [mm/s], K = 1e5 N/mm, e = 2.2, C = 10 N.s/mm (Adams' documented contact
  defaults, "Contact Parameters for Parts with Small Mass", Adams View help), full damping
  at d_max = 0.1 mm (Adams' default penetration depth); STEP is Adams' cubic step
  a + (b - a) s^2 (3 - 2 s). The force is not allowed to pull (clipped at 0);
- a friction force along the facet, Adams' velocity-based contact friction (Adams View
  help, "Contact friction force"): mu = step(v, -v_s, mu_s, v_s, -mu_s) below the
  stiction velocity v_s, -sign(v) step(|v|, v_s, mu_s, v_d, mu_d) up to v_d, -sign(v) mu_d
  above; mu_s = 0.3, mu_d = 0.1, v_s = 100 mm/s, v_d = 1000 mm/s (the values Adams View
  proposes; they were not found in the stored documentation: our reading).

The loads are held over one internal step dt (explicit in the contact), the rover is
advanced by dt, and the chassis vertical velocity is recorded every step. The default
dt = 2.5e-5 s; ``--check`` runs each case again at dt / 2 and reports, per case, the
internal-step peak there and whether it moved by less than 1 % (CHECK_TOLERANCE;
docs/results.md gives the figures). Nothing is tuned to the paper: the contact values are Adams'
defaults, the rover is the project's.

What is reported per case (``DIR/rigid_reference.md``, ``DIR/rigid_reference.json``):
the peak of the chassis vertical acceleration at the internal step, sampled
instantaneously every 1, 10 and 20 ms, and as means over steps of 1, 10 and 20 ms (an
accelerometer averaging over its sample interval: what the co-simulation reports at its
step); the RMS of the 20 ms step means; the dominant frequency of the 10 ms step means
and the vane passing frequency. The window is the time the front wheel spends on the
section.

Simplifications: planar, straight vanes (no chevron), vane tips as points (no tip arc, no
rim contact: the 20 mm vanes keep the rim off the 50 mm facets here), a 0.4 m section
after 0.15 m of flat settling run (7 s on the section, 6 vane passings per wheel; the
paper's 10 m would take 25 times as long, hours per case in Python on the project
machine; the statistics of the surfaces are stationary).

Exit codes: 0 done; 2 bad command line.
"""
import argparse
import json
import math
import sys

import numpy as np

from cosim import analysis, cli
from cosim.outputs.staging import whole_file
from cosim.build import import_sources

import_sources()

from rover_planar.RoverPlanar import RoverPlanar  # noqa: E402
from rover_planar.wheel_load import SOIL_LAW_SIZE  # noqa: E402
from terrain_profile.profile import SURFACES, build_profile  # noqa: E402

#: Adams IMPACT defaults in Adams' units: stiffness [N/mm], exponent [1], damping
#: [N.s/mm], penetration of full damping [mm].
STIFFNESS, EXPONENT, DAMPING, DAMPING_DEPTH = 1.0e5, 2.2, 10.0, 0.1
#: Adams contact friction: static and dynamic coefficient [1], stiction and friction
#: transition velocities [mm/s].
MU_STATIC, MU_DYNAMIC, V_STICTION, V_FRICTION = 0.3, 0.1, 100.0, 1000.0
RADIUS = 0.15          # m, vane tip circle (the paper's D = 300 mm)
VANES = 12             # the paper's "dozen" vane groups
SPEED = 200.0 / 3600.0  # m/s
#: The paper's cases: surfaces at 200 m/h.
CASES = ("flat", "smooth_mare", "rough_mare", "rough_upland")
#: Output steps of the peak study [s].
OUTPUT_STEPS = (0.001, 0.01, 0.02)
#: Largest change of the internal-step peak on halving dt that counts as converged [1].
CHECK_TOLERANCE = 0.01


def adams_step(x, x0, h0, x1, h1):
    """Adams' STEP function: h0 below x0, h1 above x1, the cubic
    h0 + (h1 - h0) s^2 (3 - 2 s), s = (x - x0)/(x1 - x0), between (Adams Solver help)."""
    if x <= x0:
        return h0
    if x >= x1:
        return h1
    s = (x - x0) / (x1 - x0)
    return h0 + (h1 - h0) * s * s * (3.0 - 2.0 * s)


def impact_force(depth_mm, rate_mm_s):
    """Adams IMPACT normal force [N] at penetration ``depth_mm`` [mm], > 0, growing at
    ``rate_mm_s`` [mm/s]: K d^e + STEP(d, 0, 0, d_max, C) d', not below 0."""
    force = (STIFFNESS * depth_mm ** EXPONENT
             + adams_step(depth_mm, 0.0, 0.0, DAMPING_DEPTH, DAMPING) * rate_mm_s)
    return force if force > 0.0 else 0.0


def friction_coefficient(slip_mm_s):
    """Adams contact friction coefficient at slip velocity ``slip_mm_s`` [mm/s], signed
    to oppose the slip."""
    v = slip_mm_s
    if abs(v) < V_STICTION:
        return adams_step(v, -V_STICTION, MU_STATIC, V_STICTION, -MU_STATIC)
    return -math.copysign(adams_step(abs(v), V_STICTION, MU_STATIC, V_FRICTION, MU_DYNAMIC), v)


class Facets:
    """The terrain profile's knots joined by straight facets."""

    def __init__(self, profile):
        self.x0, self.dx = profile.x0, profile.dx
        self.h = [float(v) for v in profile.heights]
        self.last = len(self.h) - 2

    def at(self, x):
        """(height [m], slope angle [rad]) of the facet under x (flat beyond the ends)."""
        i = int((x - self.x0) // self.dx)
        if i < 0:
            return self.h[0], 0.0
        if i > self.last:
            return self.h[-1], 0.0
        h0, h1 = self.h[i], self.h[i + 1]
        t = (x - self.x0 - i * self.dx) / self.dx
        return h0 + t * (h1 - h0), math.atan((h1 - h0) / self.dx)


def wheel_contact(facets, x, z, vx, vz, omega, angle):
    """Force (x, z) [N] and moment [N.m, positive forward rolling] of the ground on a
    rigid vaned wheel: IMPACT and friction at every vane tip below its facet.

    Vane k's tip is at angle delta = k 2 pi / N - angle from the downward vertical
    (positive ahead): position (x + R sin delta, z - R cos delta), velocity
    (vx, vz) - omega R (cos delta, sin delta).
    """
    fx = fz = moment = 0.0
    pitch = 2.0 * math.pi / VANES
    first = math.ceil((angle - 0.5 * math.pi) / pitch)
    for k in range(first, first + VANES // 2 + 1):
        delta = k * pitch - angle
        s, c = math.sin(delta), math.cos(delta)
        tx, tz = x + RADIUS * s, z - RADIUS * c
        height, slope = facets.at(tx)
        if tz >= height:
            continue
        ns, nc = math.sin(slope), math.cos(slope)
        depth = (height - tz) * nc                     # along the facet normal (-ns, nc)
        ux, uz = vx - omega * RADIUS * c, vz - omega * RADIUS * s
        normal_speed = -ux * (-ns) - uz * nc           # penetration rate
        tangent_speed = ux * nc + uz * ns
        fn = impact_force(1e3 * depth, 1e3 * normal_speed)
        ft = friction_coefficient(1e3 * tangent_speed) * fn
        px, pz = -ns * fn + nc * ft, nc * fn + ns * ft
        fx += px
        fz += pz
        # moment about the axle of the force at r = R (sin d, -cos d), forward rolling
        # positive (clockwise in x-z with z up): -(r_x p_z - r_z p_x)
        moment -= RADIUS * (s * pz + c * px)
    return fx, fz, moment


#: The rover's load inputs after force and moment: stiffness, damping and the 10 entries of
#: the load's Jacobian, all zero (the contact is evaluated every internal step and held
#: over it).
NO_JACOBIAN = (0.0,) * 12
#: The soil's law (rover_planar.wheel_load.SOIL_LAW_SIZE), all zero: the one-slope
#: expansion, without the mobilisation's law.
NO_SOIL_LAW = (0.0,) * SOIL_LAW_SIZE


def rover_load(facets, state):
    """The load values of one wheel as RoverPlanar's ``advance`` takes them: the
    contact force and moment (:func:`wheel_contact`), a zero Jacobian, the wheel state
    (z, vx, vz, omega) as the expansion point (immaterial with a zero Jacobian) and no
    soil law (the rigid ground has no memory, and its contact is evaluated every
    internal step). ``state`` is the rover's wheel
    state (x, z, vx, vz, omega, angle)."""
    return wheel_contact(facets, *state) + NO_JACOBIAN + tuple(state[1:5]) + NO_SOIL_LAW


def simulate(surface, seed=1, length=0.4, settle=0.15, dt=2.5e-5):
    """Chassis vertical velocity every dt over the run; returns (dt, vz, in_window,
    mean wheel spin rate over the window)."""
    profile = build_profile(list(SURFACES.values()).index(surface), seed=seed,
                            length=length, run_in=1.0 + settle)
    facets = Facets(profile)
    model = RoverPlanar(instance_name="rigid")
    # the wheels start touching the rigid ground (the default set-down depth is for soil)
    model["initial.z"] = model["wheels.radius"]
    model.exit_initialization_mode()
    rover = model.rover
    steps = int(round((settle + length) / SPEED / dt))
    vz = np.empty(steps + 1)
    front = np.empty(steps + 1)
    omega_sum = 0.0
    chassis, wheel, advance = rover.chassis_state, rover.wheel_state, rover.advance
    vz[0] = chassis()[3]
    for n in range(steps):
        states = [wheel(k) for k in range(3)]
        front[n] = states[0][0]
        omega_sum += states[0][4]
        advance(dt, [rover_load(facets, state) for state in states], SPEED)
        vz[n + 1] = chassis()[3]
    front[steps] = wheel(0)[0]
    window = front >= profile.section_start
    return dt, vz, window, omega_sum / steps


def peak_study(dt, vz, window):
    """Peaks [g] of the chassis vertical acceleration: at the internal step, sampled
    instantaneously every OUTPUT_STEPS, and as step means over OUTPUT_STEPS; RMS of the
    20 ms step means [g]; dominant frequency of the 10 ms step means [Hz]."""
    index = np.flatnonzero(window)
    first, last = index[0], index[-1]
    accel = np.diff(vz) / dt                     # over each internal step
    figures = {"peak_internal_g": float(np.max(np.abs(accel[first:last]))) / analysis.G0}
    for h in OUTPUT_STEPS:
        every = int(round(h / dt))
        points = np.arange(first, last - every, every)
        mean = (vz[points + every] - vz[points]) / h
        figures[f"peak_sample_{h * 1e3:g}ms_g"] = float(np.max(np.abs(accel[points]))) / analysis.G0
        figures[f"peak_mean_{h * 1e3:g}ms_g"] = float(np.max(np.abs(mean))) / analysis.G0
        if h == 0.02:
            figures["rms_mean_20ms_g"] = analysis.rms(mean) / analysis.G0
        if h == 0.01:
            figures["dominant_hz"] = analysis.dominant_frequency(
                *analysis.amplitude_spectrum(mean, h))
    return figures


def run_case(surface, dt, check, length=0.4, settle=0.15):
    """The figures of one case (peak_study, the vane line); with ``check``, the case again
    at dt / 2: the internal-step peak there, its relative change and whether that is
    within CHECK_TOLERANCE."""
    dt_used, vz, window, omega = simulate(surface, length=length, settle=settle, dt=dt)
    figures = peak_study(dt_used, vz, window)
    figures.update(surface=surface, internal_step_s=dt_used, section_length_m=length,
                   vane_line_hz=omega * VANES / (2.0 * math.pi))
    if check:
        half = peak_study(*simulate(surface, length=length, settle=settle, dt=0.5 * dt)[:3])
        change = half["peak_internal_g"] / figures["peak_internal_g"] - 1.0
        figures.update(
            halved_step_peak_internal_g=half["peak_internal_g"],
            halved_step_peak_change=change,
            halved_step_within_tolerance=bool(abs(change) < CHECK_TOLERANCE),
            halved_step_peak_mean_10ms_change=(half["peak_mean_10ms_g"]
                                               / figures["peak_mean_10ms_g"] - 1.0))
    return figures


def case_line(figures):
    """One line of progress for a case: its peak, and with the check the peak at dt / 2
    and whether the change is within CHECK_TOLERANCE."""
    line = (f"{figures['surface']}: peak {figures['peak_internal_g']:.4f} g at dt "
            f"{figures['internal_step_s']:g} s")
    if "halved_step_peak_change" in figures:
        verdict = "within" if figures["halved_step_within_tolerance"] else "NOT within"
        line += (f", {figures['halved_step_peak_internal_g']:.4f} g at dt/2: "
                 f"{100 * figures['halved_step_peak_change']:+.2f} %, {verdict} "
                 f"{100 * CHECK_TOLERANCE:g} %")
    return line


def table(rows):
    """Markdown table of the reference runs."""
    head = ("| surface | peak, internal step [g] | peak, samples 1 / 10 / 20 ms [g] | "
            "peak, means over 1 / 10 / 20 ms [g] | RMS, 20 ms means [g] | dominant f [Hz] | "
            "vane line [Hz] | peak change, dt halved |")
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        change = r.get("halved_step_peak_change")
        lines.append(
            f"| {r['surface']} | {r['peak_internal_g']:.3f} | "
            + " / ".join(f"{r[f'peak_sample_{h * 1e3:g}ms_g']:.3f}" for h in OUTPUT_STEPS)
            + " | " + " / ".join(f"{r[f'peak_mean_{h * 1e3:g}ms_g']:.3f}" for h in OUTPUT_STEPS)
            + f" | {r['rms_mean_20ms_g']:.4f} | {r['dominant_hz']:.3g} | "
            f"{r['vane_line_hz']:.3g} | "
            + (f"{100 * change:+.2f} %" if change is not None else "–") + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m cosim.rigid_reference",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/rigid_reference", help="output folder")
    parser.add_argument("--dt", type=float, default=2.5e-5, help="internal step in s")
    parser.add_argument("--surface", action="append", choices=CASES,
                        help="surface (repeatable; default: all the paper's cases)")
    parser.add_argument("--check", action="store_true",
                        help="run each case again at dt/2 and report the peak's change")
    parser.add_argument("--length", type=float, default=0.4,
                        help="section length in m (default 0.4; at least 0.1)")
    parser.add_argument("--settle", type=float, default=0.15,
                        help="flat run before the section in m (default 0.15)")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.dt) and 1e-6 <= args.dt <= 1e-3):
        parser.error(f"--dt {args.dt} s is out of range: must be in [1e-6, 1e-3] s")
    if not (math.isfinite(args.length) and 0.1 <= args.length <= 10.0):
        parser.error(f"--length {args.length} m is out of range: must be in [0.1, 10] m")
    if not (math.isfinite(args.settle) and 0.0 <= args.settle <= 1.0):
        parser.error(f"--settle {args.settle} m is out of range: must be in [0, 1] m")
    try:  # issue 25, defect 8: a file or a read-only folder was a traceback
        out = cli.writable_folder(args.out)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rows = []
    for surface in args.surface or CASES:
        rows.append(run_case(surface, args.dt, args.check, args.length, args.settle))
        print(case_line(rows[-1]), flush=True)
    try:
        with whole_file(out / "rigid_reference.json") as path:
            path.write_text(json.dumps(rows, indent=2) + "\n")
        with whole_file(out / "rigid_reference.md") as path:
            path.write_text(table(rows))
    except OSError as exc:  # a full disk ...
        print(f"error: {cli.describe_os_error(exc)}", file=sys.stderr)
        return 1
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
