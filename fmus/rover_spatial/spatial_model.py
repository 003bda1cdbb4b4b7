"""The six-wheel rocker-bogie rover in MuJoCo's model format (MJCF).

Both sides are rover_planar's side (linkage.Linkage, the same reference geometry,
masses and wheels), in the planes y = +track/2 (left) and y = -track/2 (right), joined
to one chassis. Axes: x forward, y left, z up (MuJoCo's world), rotations right-handed:
a positive rotation about +y lowers the nose (pitch, as reported, is positive nose up:
minus that rotation) and rolls a wheel forward.

Bodies and joints (tree, generalized coordinates, so the pins are exact)::

    chassis (free joint)
      rocker_left   (hinge, y, at the left rocker pivot)
        wheel_front_left                (hinge, y, at its axle)
        bogie_left  (hinge, y, at the bogie pivot)
          wheel_middle_left, wheel_rear_left
      rocker_right  ... the same on the right

Differential: the rover's differential keeps the chassis pitch at the mean of the two
rockers' pitch, i.e. the two rocker angles relative to the chassis are opposite
(q_left = -q_right), a joint equality of MuJoCo. MuJoCo's equalities are soft
constraints: :data:`DIFFERENTIAL_SOLREF` sets its time constant, 5 ms (MuJoCo's default
is 20 ms), twice the rover's largest internal step as MuJoCo requires for stability
(its solref documentation); the differential's gears and bars are otherwise rigid.

No geometry collides (no geoms at all: the inertias are given): the ground acts only
through the wheel loads of the co-simulation interface, as in rover_planar.

Mass properties:

* chassis: the rover's mass less six wheels, two rockers and two bogies, a uniform box
  of chassis.length x chassis.width x chassis.height (rover_planar gives the box's
  length and height for its pitch inertia; the width is this model's);
* rockers and bogies: rover_planar's two uniform bars in the side's plane
  (:func:`planar_link_inertia`, whose pitch inertia is linkage.two_bar_link's);
* wheels: rover_planar's mass and spin inertia J about the axle, and J / 2 about the
  two other axes (a thin disk: our choice, the paper gives no wheel inertia).

The track, chassis.width, is our choice: the paper gives none (the CE-3 rover in ADAMS,
a 120 kg rover on 300 mm wheels); DEFAULT_TRACK = 1.0 m.
"""
import math
import xml.etree.ElementTree as ET

from rover_spatial.linkage import link_bars, two_bar_link

#: Wheels, in the order of the interface: left side front, middle, rear, then right.
WHEEL_NAMES = ("front_left", "middle_left", "rear_left",
               "front_right", "middle_right", "rear_right")
#: Sides and the sign of their lateral position y.
SIDES = (("left", 1.0), ("right", -1.0))
#: Lateral distance between the two wheel planes [m]: our choice (module docstring).
DEFAULT_TRACK = 1.0
#: Width of the chassis box [m] (its roll and yaw inertia): our choice.
DEFAULT_CHASSIS_WIDTH = 0.8
#: MuJoCo solref (time constant [s], damping ratio) of the differential's equality.
DIFFERENTIAL_SOLREF = (0.005, 1.0)


def planar_link_inertia(hub, end_a, end_b, mass):
    """Centre of mass and inertia tensor of a link of two uniform slender bars in the
    x-z plane.

    For a slender bar of mass m and length l along the unit vector (u_x, u_z) about its
    centre: I_xx = m l^2 u_z^2 / 12, I_zz = m l^2 u_x^2 / 12, I_xz = -m l^2 u_x u_z / 12
    (the products of inertia I_ij = -integral x_i x_j dm), I_yy = I_xx + I_zz (the
    perpendicular-axis theorem of a plane body); the parallel-axis theorem moves each
    bar to the link's centre of mass (Meriam & Kraige, Engineering Mechanics:
    Dynamics, Appendix B). I_yy is linkage.two_bar_link's pitch inertia.

    Parameters
    ----------
    hub, end_a, end_b : tuple of float
        (x, z) of the pivot and of the two bar ends [m].
    mass : float
        Link mass [kg], > 0.

    Returns
    -------
    com : tuple of float
        (x, z) of the centre of mass [m].
    inertia : tuple of float
        (I_xx, I_yy, I_zz, I_xy, I_xz, I_yz) about the centre of mass [kg.m2], MJCF's
        fullinertia order.
    """
    com, _ = two_bar_link(hub, end_a, end_b, mass)
    bars = link_bars(hub, end_a, end_b)
    total = bars[0][0] + bars[1][0]
    ixx = izz = ixz = 0.0
    for (length, mid), end in zip(bars, (end_a, end_b)):
        m = mass * length / total
        ux, uz = (end[0] - hub[0]) / length, (end[1] - hub[1]) / length
        dx, dz = mid[0] - com[0], mid[1] - com[1]
        ixx += m * (length * length * uz * uz / 12.0 + dz * dz)
        izz += m * (length * length * ux * ux / 12.0 + dx * dx)
        ixz -= m * (length * length * ux * uz / 12.0 + dx * dz)
    return com, (ixx, ixx + izz, izz, 0.0, ixz, 0.0)


def box_inertia(mass, length, width, height):
    """Principal inertias of a uniform box about its centre: m (W^2 + H^2) / 12,
    m (L^2 + H^2) / 12, m (L^2 + W^2) / 12 (Meriam & Kraige, Appendix B).

    Parameters
    ----------
    mass : float
        [kg], > 0.
    length, width, height : float
        Along x, y, z [m], > 0.

    Returns
    -------
    tuple of float
        (I_xx, I_yy, I_zz) [kg.m2].
    """
    return (mass * (width ** 2 + height ** 2) / 12.0,
            mass * (length ** 2 + height ** 2) / 12.0,
            mass * (length ** 2 + width ** 2) / 12.0)


def rover_mass(masses):
    """The whole rover's mass [kg]: both sides of rover_planar's MassModel."""
    return 2.0 * masses.side_mass


def chassis_mass(masses):
    """The chassis' mass [kg]: the rover less six wheels, two rockers, two bogies."""
    return 2.0 * masses.chassis_mass


def _text(values):
    return " ".join(repr(float(v)) for v in values)


def _inertial(parent, pos, mass, full=None, diagonal=None):
    attrs = {"pos": _text(pos), "mass": repr(float(mass))}
    if full is not None:
        attrs["fullinertia"] = _text(full)
    else:
        attrs["diaginertia"] = _text(diagonal)
    ET.SubElement(parent, "inertial", attrs)


def model_xml(linkage, masses, gravity, x_rear, z_axle, track=DEFAULT_TRACK,
              chassis_width=DEFAULT_CHASSIS_WIDTH, dt=0.002):
    """The MJCF text of the rover standing level at rest (module docstring).

    Parameters
    ----------
    linkage : linkage.Linkage
        Each side's geometry (rover_planar's).
    masses : MassModel-like
        rover_planar's MassModel (side_mass is half the rover).
    gravity : float
        Gravitational acceleration [m/s2], > 0.
    x_rear, z_axle : float
        Rear axles' x and the axle height in the reference configuration [m].
    track : float
        Lateral distance between the wheel planes [m], > 0.
    chassis_width : float
        Chassis box width [m], > 0.
    dt : float
        MuJoCo's time step [s] (the rover sets it before every internal step).

    Returns
    -------
    str
    """
    for name, value in (("gravity", gravity), ("track", track),
                        ("chassis width", chassis_width), ("time step", dt)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} {value} is out of range: must be > 0")
    pts = linkage.reference_points(x_rear, z_axle)
    pivot, bogie_pivot = pts["rocker_pivot"], pts["bogie_pivot"]
    axles = [pts["axle1"], pts["axle2"], pts["axle3"]]
    rocker_com, rocker_inertia = planar_link_inertia(pivot, axles[0], bogie_pivot,
                                                     masses.rocker_mass)
    bogie_com, bogie_inertia = planar_link_inertia(bogie_pivot, axles[1], axles[2],
                                                   masses.bogie_mass)
    chassis_com = (pivot[0] + masses.chassis_cg_x, pivot[1] + masses.chassis_cg_height)
    m_chassis = chassis_mass(masses)
    spin = masses.wheel_inertia
    wheel_inertia = (0.5 * spin, spin, 0.5 * spin)

    root = ET.Element("mujoco", {"model": "rover_spatial"})
    ET.SubElement(root, "compiler", {"angle": "radian"})
    ET.SubElement(root, "option", {"timestep": repr(float(dt)),
                                   "gravity": _text((0.0, 0.0, -gravity)),
                                   "integrator": "Euler"})
    world = ET.SubElement(root, "worldbody")
    chassis = ET.SubElement(world, "body", {"name": "chassis",
                                            "pos": _text((chassis_com[0], 0.0,
                                                          chassis_com[1]))})
    ET.SubElement(chassis, "freejoint", {"name": "chassis"})
    _inertial(chassis, (0.0, 0.0, 0.0), m_chassis,
              diagonal=box_inertia(m_chassis, masses.chassis_length, chassis_width,
                                   masses.chassis_height))

    def relative(point, origin):
        return (point[0] - origin[0], 0.0, point[1] - origin[1])

    def wheel(parent, name, axle, origin):
        body = ET.SubElement(parent, "body", {"name": f"wheel_{name}",
                                              "pos": _text(relative(axle, origin))})
        ET.SubElement(body, "joint", {"name": f"wheel_{name}", "type": "hinge",
                                      "axis": "0 1 0"})
        _inertial(body, (0.0, 0.0, 0.0), masses.wheel_mass, diagonal=wheel_inertia)

    for side, sign in SIDES:
        y = sign * 0.5 * track
        rocker = ET.SubElement(chassis, "body", {
            "name": f"rocker_{side}",
            "pos": _text((pivot[0] - chassis_com[0], y, pivot[1] - chassis_com[1]))})
        ET.SubElement(rocker, "joint", {"name": f"rocker_{side}", "type": "hinge",
                                        "axis": "0 1 0"})
        _inertial(rocker, relative(rocker_com, pivot), masses.rocker_mass,
                  full=rocker_inertia)
        wheel(rocker, f"front_{side}", axles[0], pivot)
        bogie = ET.SubElement(rocker, "body", {"name": f"bogie_{side}",
                                               "pos": _text(relative(bogie_pivot, pivot))})
        ET.SubElement(bogie, "joint", {"name": f"bogie_{side}", "type": "hinge",
                                       "axis": "0 1 0"})
        _inertial(bogie, relative(bogie_com, bogie_pivot), masses.bogie_mass,
                  full=bogie_inertia)
        wheel(bogie, f"middle_{side}", axles[1], bogie_pivot)
        wheel(bogie, f"rear_{side}", axles[2], bogie_pivot)
    equality = ET.SubElement(root, "equality")
    ET.SubElement(equality, "joint", {"name": "differential", "joint1": "rocker_left",
                                      "joint2": "rocker_right",
                                      "polycoef": "0 -1 0 0 0",
                                      "solref": _text(DIFFERENTIAL_SOLREF)})
    return ET.tostring(root, encoding="unicode")
