"""Geometry of the semistep walking wheel: vane tips on the tip circle, contact radius,
the vanes engaged in the soil and the strips of the loaded contact behind them.

Side view (x forward, z up). The vanes stand on the internal collar rim of radius
``R - h_v`` and reach the tip circle of radius ``R = D/2`` (paper section 2.1: the outer
sections of the vanes are arcs on the cylinder of diameter D). Each vane tip covers the
arc ``vane_thickness`` of that circle. The two rows of the reversed-"eight" pattern are
mirror images, so in side view both rows of one vane group are at the same angle and
their lateral forces cancel; the effective vane width ``b0`` is the width of both rows
together.

Angles: a wheel point is located by its angle from the downward ground normal, positive
towards +x (the front). Rolling forward (``angle`` increasing) moves the vanes from the
front towards the rear; the ground normal of a patch with slope angle ``s`` points
``s`` away from the vertical. Vane k then sits at ``k * pitch - angle - slope``.
"""
import math
from dataclasses import dataclass

from wheel_soil.bekker import contact_length


@dataclass(frozen=True)
class VaneWheel:
    """Semistep walking wheel geometry.

    Attributes
    ----------
    diameter : float
        Diameter D of the vane-tip circle [m] (paper: 300 mm).
    width : float
        Overall wheel width [m] (paper: 140 mm).
    vane_width : float
        Effective vane width b0, both rows together [m] (paper: 122.5 mm).
    vane_height : float
        Radial height h_v of a vane above the collar rim [m].
    vane_count : int
        Number N of vane groups around the wheel [1] (paper: "a dozen").
    vane_rows : int
        Number of vane rows across the wheel [1] (paper: 2, reversed "eight").
    vane_angle : float
        Inclination of the vane face from the wheel radius [rad], positive when the tip
        leads in the forward-rolling sense (forward-bent vanes, paper section 2.1);
        Coulomb's wall angle theta of the vane at the bottom of the wheel.
    vane_thickness : float
        Arc length of a vane tip on the tip circle [m].
    """

    diameter: float
    width: float
    vane_width: float
    vane_height: float
    vane_count: int
    vane_rows: int
    vane_angle: float
    vane_thickness: float

    @property
    def radius(self):
        """Tip-circle radius R = D/2 [m]."""
        return 0.5 * self.diameter

    @property
    def rim_radius(self):
        """Radius of the collar rim R - h_v [m]."""
        return self.radius - self.vane_height

    @property
    def pitch(self):
        """Angular vane pitch 2 pi / N [rad]."""
        return 2.0 * math.pi / self.vane_count

    @property
    def tip_half_angle(self):
        """Half the angle covered by one vane tip, thickness / (2 R) [rad]."""
        return self.vane_thickness / self.diameter


#: FMU parameter name of each VaneWheel field (used in messages and by the FMU).
PARAMETER_NAMES = {"diameter": "wheel.diameter", "width": "wheel.width",
                   "vane_width": "vane.width", "vane_height": "vane.height",
                   "vane_count": "vane.count", "vane_rows": "vane.rows",
                   "vane_angle": "vane.angle", "vane_thickness": "vane.thickness"}


def _out_of_range(wheel, field, unit, valid):
    value = getattr(wheel, field)
    return ValueError(f"{PARAMETER_NAMES[field]} = {value:g}{unit} is out of range: {valid}")


def check_wheel(wheel):
    """Raise ValueError naming the first geometry value outside its valid range.

    Parameters
    ----------
    wheel : VaneWheel

    Returns
    -------
    VaneWheel
        The same wheel, for chaining.
    """
    for field, name in PARAMETER_NAMES.items():
        value = getattr(wheel, field)
        if not math.isfinite(value):
            raise ValueError(f"{name} = {value} is not a finite number")
    if not wheel.diameter > 0.0:
        raise _out_of_range(wheel, "diameter", " m", "must be > 0")
    if not wheel.width > 0.0:
        raise _out_of_range(wheel, "width", " m", "must be > 0")
    if not 0.0 < wheel.vane_width <= wheel.width:
        raise _out_of_range(wheel, "vane_width", " m",
                            f"must be in (0, wheel.width = {wheel.width:g}] m")
    if not 0.0 < wheel.vane_height < wheel.radius:
        raise _out_of_range(wheel, "vane_height", " m",
                            f"must be in (0, wheel radius {wheel.radius:g}) m")
    if not wheel.vane_count >= 1:
        raise _out_of_range(wheel, "vane_count", "", "must be >= 1")
    if not wheel.vane_rows >= 1:
        raise _out_of_range(wheel, "vane_rows", "", "must be >= 1")
    if not abs(wheel.vane_angle) < 0.5 * math.pi:
        raise _out_of_range(wheel, "vane_angle", " rad", "must be in (-pi/2, pi/2)")
    if not wheel.vane_thickness > 0.0:
        raise _out_of_range(wheel, "vane_thickness", " m", "must be > 0")
    rim_circumference = 2.0 * math.pi * wheel.rim_radius
    if not wheel.vane_count * wheel.vane_thickness < rim_circumference:
        most = math.ceil(rim_circumference / wheel.vane_thickness) - 1
        raise _out_of_range(
            wheel, "vane_count", "",
            f"{wheel.vane_count} vanes of vane.thickness = {wheel.vane_thickness:g} m do not "
            f"fit on the rim circumference {rim_circumference:.4g} m (at most {most})")
    return wheel


def nearest_vane_offset(angle, slope, pitch):
    """Angle of the vane nearest to the downward ground normal.

    delta_0 = wrap(-angle - slope) into [-pitch/2, pitch/2), from the vane positions
    k * pitch - angle - slope (module docstring).

    Parameters
    ----------
    angle : float
        Wheel rotation angle, positive forward rolling [rad].
    slope : float
        Ground slope angle [rad].
    pitch : float
        Vane pitch [rad].

    Returns
    -------
    float
        delta_0 [rad], positive when the nearest vane is ahead of the normal.
    """
    offset = (-angle - slope) % pitch
    return offset - pitch if offset >= 0.5 * pitch else offset


def engagement(angle, slope, clearance, radius, rim_radius, pitch, tip_half_angle,
               wedge_ratio):
    """Contact radius, the vane faces engaged in the soil and the share of the rim load
    each one's passive wedge carries, in one pass over the vanes.

    Contact radius: r_c = max(R cos(max(0, |delta_0| - tau/2)), R - h_v), the farthest
    reach of the wheel along the ground normal: the vane tip nearest to the normal (its
    tip is the arc [delta - tau/2, delta + tau/2] of the circle R) or the collar rim.
    It is periodic in ``angle`` with the vane pitch, between R cos(pitch/2 - tau/2) (two
    vanes straddling the normal) and R (a vane tip on the normal): the "semistep"
    character of the wheel (paper section 2.1: its edge is discontinuous).

    Engaged vanes: a vane at angle delta from the normal has its tip at depth
    R cos(max(0, |delta| - tau/2)) - d and its root (on the rim) at depth
    (R - h_v) cos(delta) - d below the surface, so its tip is below the surface for
    |delta| < arccos(d / R) + tau/2. The face that pushes the soil is the part between
    the surface (or the root, once the rim is below the surface) and the tip,
    H = tip depth - max(0, root depth), along the ground normal.

    Surcharged heights (the rim load counted once, readme.md "Equations"): the rim load
    rests on the front contact arc, the angles [0, theta_f] ahead of the normal,
    theta_f = l / R with l = R arccos(1 - z/R) (bekker.contact_length). A driven vane
    pushes the soil behind it; its passive wedge reaches back lambda H along the surface
    (``wedge_ratio`` lambda) and is loaded only by the strip of the loaded arc between
    it and the vane one pitch behind, of length s = R (min(delta, theta_f) -
    max(delta - pitch, 0)) (zero behind the normal). The strips do not overlap, so the
    loads on all wedges add up to at most the rim load. The surcharge q0 then acts on
    vane k over the height h_q = min(H, s / lambda) (q0 H Kp over the part of the wedge
    that is loaded: q0 b0 min(lambda H, s) times Kp H / (lambda H)).

    With the sinkage z = r_c - d, a face whose root is above the surface deepens with z
    (dH/dz = 1); one whose root is below does not (dH/dz = 0); a strip that ends at the
    edge of the loaded arc grows with it (ds/dz = dl/dz). The derivatives returned are
    those, for the linearization of the contact force.

    Parameters
    ----------
    angle : float
        Wheel rotation angle, positive forward rolling [rad].
    slope : float
        Ground slope angle [rad].
    clearance : float
        Distance d from the wheel centre to the undisturbed ground surface along the
        ground normal [m].
    radius : float
        Tip-circle radius R [m].
    rim_radius : float
        Collar rim radius R - h_v [m].
    pitch : float
        Vane pitch 2 pi / N [rad].
    tip_half_angle : float
        Half the angle tau of a vane tip arc [rad].
    wedge_ratio : float
        Surface length of a passive wedge per unit face height lambda [1], > 0
        (vane_thrust.wedge_ratio).

    Returns
    -------
    contact_radius : float
        r_c [m].
    radius_rate : float
        d r_c / d angle [m/rad] (0 while the rim or a tip arc is on the normal).
    sum_h : float
        Sum of the engaged face heights H_k [m].
    sum_h2 : float
        Sum of H_k^2 [m^2].
    max_h : float
        Largest H_k [m] (0 when no vane is engaged).
    sum_hq : float
        Sum of the surcharged heights h_q,k [m].
    dsum_h, dsum_h2, dmax_h, dsum_hq : float
        Their derivatives with respect to the sinkage at fixed angle and slope
        [1, m, 1, 1].
    """
    first = nearest_vane_offset(angle, slope, pitch)
    excess = abs(first) - tip_half_angle
    if excess > 0.0:
        reach = radius * math.cos(excess)
        # d/dangle of R cos(|delta_0| - tau/2) with d delta_0 / d angle = -1
        rate = math.copysign(radius * math.sin(excess), first)
    else:
        reach, rate = radius, 0.0
    if reach <= rim_radius:
        reach, rate = rim_radius, 0.0
    sum_h = sum_h2 = max_h = sum_hq = dsum_h = dsum_h2 = dmax_h = dsum_hq = 0.0
    if clearance >= radius or reach <= clearance:
        return reach, rate, sum_h, sum_h2, max_h, sum_hq, dsum_h, dsum_h2, dmax_h, dsum_hq
    # (conditional expressions instead of max(), and no trials of dry vanes: this runs
    # every communication step)
    ratio = clearance / radius
    limit = (math.acos(ratio) if ratio > -1.0 else math.pi) + tip_half_angle
    rim_wet = rim_radius > clearance
    length, dl_dz = contact_length(reach - clearance, radius)
    loaded = length / radius
    for k in range(math.ceil((-limit - first) / pitch), math.floor((limit - first) / pitch) + 1):
        offset = first + k * pitch
        arc = abs(offset) - tip_half_angle
        tip_depth = (radius * math.cos(arc) if arc > 0.0 else radius) - clearance
        if tip_depth <= 0.0:
            continue
        root_depth = rim_radius * math.cos(offset) - clearance if rim_wet else -1.0
        if root_depth > 0.0:
            height, growth = tip_depth - root_depth, 0.0
        else:
            height, growth = tip_depth, 1.0
        sum_h += height
        sum_h2 += height * height
        dsum_h += growth
        dsum_h2 += 2.0 * height * growth
        if height > max_h:
            max_h, dmax_h = height, growth
        behind = offset - pitch
        strip = radius * ((offset if offset < loaded else loaded)
                          - (behind if behind > 0.0 else 0.0))
        if strip > 0.0:
            if strip < wedge_ratio * height:
                sum_hq += strip / wedge_ratio
                if offset >= loaded:
                    dsum_hq += dl_dz / wedge_ratio
            else:
                sum_hq += height
                dsum_hq += growth
    return reach, rate, sum_h, sum_h2, max_h, sum_hq, dsum_h, dsum_h2, dmax_h, dsum_hq


def contact_radius(wheel, angle, slope):
    """Rolling contact radius r_c(angle) of ``wheel`` and its rate (see :func:`engagement`).

    Parameters
    ----------
    wheel : VaneWheel
    angle : float
        Wheel rotation angle, positive forward rolling [rad].
    slope : float
        Ground slope angle [rad].

    Returns
    -------
    radius : float
        r_c [m].
    rate : float
        d r_c / d angle [m/rad].
    """
    # with the clearance equal to the tip radius no vane is below the surface (and the
    # wedge ratio does not enter)
    return engagement(angle, slope, wheel.radius, wheel.radius, wheel.rim_radius,
                      wheel.pitch, wheel.tip_half_angle, 1.0)[:2]
