"""Geometry of the planar rocker-bogie and mass properties of its parts.

Reference configuration: the rover stands level (chassis pitch, rocker and bogie
angles all zero) with the three axles on one horizontal line. Horizontal distances are
measured along x (forward), heights along z (up), all in metres::

            chassis CoM
                 +   (cg_x, cg_height above the rocker pivot)
      rocker pivot P
        /  \\
       /    \\______ bogie pivot B (pivot_height above the axles)
   A1 o       /  \\
  front      o    o
           A2 mid  A3 rear

  A1.x = P.x + rocker_front      B.x  = P.x - rocker_rear
  A2.x = B.x + bogie_front       A3.x = B.x - bogie_rear

Links are modelled as straight uniform bars from their pivot to each of their two
ends (the rocker: P to A1 and P to B; the bogie: B to A2 and B to A3).
"""
import math
from dataclasses import dataclass


def _check_positive(name, value, unit):
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} {value} {unit} is out of range: must be > 0")


@dataclass(frozen=True)
class Linkage:
    """Rocker-bogie geometry of one side of the rover (reference configuration).

    Attributes
    ----------
    wheel_radius : float
        Wheel radius [m].
    rocker_front : float
        Horizontal distance from the rocker pivot forward to the front axle [m].
    rocker_rear : float
        Horizontal distance from the rocker pivot back to the bogie pivot [m].
    rocker_pivot_height : float
        Height of the rocker pivot above the axle line [m].
    bogie_front : float
        Horizontal distance from the bogie pivot forward to the middle axle [m].
    bogie_rear : float
        Horizontal distance from the bogie pivot back to the rear axle [m].
    bogie_pivot_height : float
        Height of the bogie pivot above the axle line [m].
    """
    wheel_radius: float
    rocker_front: float
    rocker_rear: float
    rocker_pivot_height: float
    bogie_front: float
    bogie_rear: float
    bogie_pivot_height: float

    def __post_init__(self):
        for name in ("wheel_radius", "rocker_front", "rocker_rear", "rocker_pivot_height",
                     "bogie_front", "bogie_rear", "bogie_pivot_height"):
            _check_positive(name.replace("_", " "), getattr(self, name), "m")
        if self.bogie_front >= self.rocker_rear + self.rocker_front:
            raise ValueError(
                f"bogie front {self.bogie_front} m is out of range: the middle axle must lie "
                f"behind the front axle, i.e. bogie front < rocker rear + rocker front = "
                f"{self.rocker_rear + self.rocker_front} m")
        for gap_name, gap in (("front-middle", self.front_middle_spacing),
                              ("middle-rear", self.bogie_front + self.bogie_rear)):
            if gap < 2.0 * self.wheel_radius:
                raise ValueError(
                    f"{gap_name} axle spacing {gap:.4g} m is out of range: must be at least "
                    f"the wheel diameter {2.0 * self.wheel_radius:.4g} m (wheels would overlap)")

    @property
    def front_middle_spacing(self):
        """Horizontal distance between the front and the middle axle [m]."""
        return self.rocker_front + self.rocker_rear - self.bogie_front

    @property
    def wheelbase(self):
        """Horizontal distance between the front and the rear axle [m]."""
        return self.rocker_front + self.rocker_rear + self.bogie_rear

    def reference_points(self, x_rear, z_axle):
        """World positions of the joints in the reference configuration.

        Parameters
        ----------
        x_rear : float
            x of the rear axle [m].
        z_axle : float
            Height of the axle line [m].

        Returns
        -------
        dict
            ``{"rocker_pivot", "bogie_pivot", "axle1", "axle2", "axle3": (x, z)}`` [m];
            axle 1 = front, 2 = middle, 3 = rear.
        """
        x_bogie = x_rear + self.bogie_rear
        x_rocker = x_bogie + self.rocker_rear
        return {
            "rocker_pivot": (x_rocker, z_axle + self.rocker_pivot_height),
            "bogie_pivot": (x_bogie, z_axle + self.bogie_pivot_height),
            "axle1": (x_rocker + self.rocker_front, z_axle),
            "axle2": (x_bogie + self.bogie_front, z_axle),
            "axle3": (x_rear, z_axle),
        }


def link_bars(hub, end_a, end_b):
    """The two bars of a link from ``hub`` to ``end_a`` and to ``end_b`` ((x, z) [m]):
    [(length [m], (x, z) of its centre [m])] each; ValueError for a bar of no length."""
    bars = []
    for end in (end_a, end_b):
        length = math.hypot(end[0] - hub[0], end[1] - hub[1])
        _check_positive("link bar length", length, "m")
        bars.append((length, (0.5 * (hub[0] + end[0]), 0.5 * (hub[1] + end[1]))))
    return bars


def two_bar_link(hub, end_a, end_b, mass):
    """Centre of mass and pitch inertia of a link made of two uniform bars.

    The link is two straight bars of equal linear density from ``hub`` to ``end_a``
    and from ``hub`` to ``end_b``; each bar's mass is proportional to its length.
    Slender rod about its centre: I = m l^2 / 12; parallel-axis theorem for the offset
    of each bar's centre from the link's centre of mass (e.g. Meriam & Kraige,
    Engineering Mechanics: Dynamics, Appendix B).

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
    inertia : float
        Moment of inertia about the centre of mass, axis normal to the plane [kg.m2].
    """
    _check_positive("link mass", mass, "kg")
    bars = link_bars(hub, end_a, end_b)
    total = bars[0][0] + bars[1][0]
    com_x = sum(length * mid[0] for length, mid in bars) / total
    com_z = sum(length * mid[1] for length, mid in bars) / total
    inertia = 0.0
    for length, mid in bars:
        m = mass * length / total
        inertia += m * (length * length / 12.0
                        + (mid[0] - com_x) ** 2 + (mid[1] - com_z) ** 2)
    return (com_x, com_z), inertia


def box_pitch_inertia(mass, length, height):
    """Pitch moment of inertia of a uniform rectangular box about its centre.

    I = m (L^2 + H^2) / 12 (uniform cuboid about an axis through its centre, normal to
    the L-H face; e.g. Meriam & Kraige, Appendix B). The box's width does not enter.

    Parameters
    ----------
    mass : float
        Mass [kg], > 0.
    length : float
        Length along x [m], > 0.
    height : float
        Height along z [m], > 0.

    Returns
    -------
    float
        Moment of inertia [kg.m2].
    """
    _check_positive("chassis mass", mass, "kg")
    _check_positive("chassis length", length, "m")
    _check_positive("chassis height", height, "m")
    return mass * (length * length + height * height) / 12.0
