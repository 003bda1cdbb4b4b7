"""Maximum (non-slip) thrust of the semistep walking wheel (paper sections 2.3.1, 2.3.2).

The paper's total thrust (end of its section 2.3.2) is the sum of
1. the horizontal component of the Coulomb passive earth pressure on the vane front,
   with the rim load as a surcharge h0 = q0 / gamma (eqs. 1 to 8),
2. the shear of the soil on the two sides and the bottom of the vane (garbled in the
   text: it names cohesion and a depth-dependent factor psi only), and
3. the friction of the vane bottom, mu_m times the vertical load,
bounded by the shear capacity of the soil along the surface through the vane tips
(:func:`vane_mechanism_limit`; the paper does not state the bound).
The paper analyses one vane group; here every vane group whose tip is below the surface
contributes its passive part (the paper calls the one-group analysis a shortcoming),
and the rim load is counted once over them: each vane's passive wedge carries the
surcharge of the strip of the loaded contact arc behind it only (geometry.engagement).

Choices where the paper is garbled or silent (readme.md, "Equations"):
- q0 is the mean contact pressure N / (b0 l) over the front contact arc; it loads a
  vane's wedge only where the wedge lies under that arc and in front of the next vane
  behind, so the surcharge loads of all the wedges add up to at most N (the paper's
  q0 on every vane, with a fully loaded wedge, counts the load once per engaged vane).
- The wedge's length on the surface is Rankine's, lambda H with
  lambda = tan(pi/4 + phi/2) (:func:`wedge_ratio`).
- The shear part is the cohesive shear c A of the sheared soil block (Bekker's
  grouser-thrust form [1]_: bottom b0 l plus two sides per row of height H and
  length l); the frictional shear of the bottom is the paper's mu_m N.
- The horizontal passive component uses the vane angle at the bottom of the wheel for
  every engaged vane (the rotation of a vane through the contact arc is neglected).

References
----------
.. [1] M. G. Bekker, Introduction to Terrain-Vehicle Systems, 1969 (thrust of a
   grousered running gear: H = A c (1 + 2 h / b) + W tan phi (...)).
.. [2] The project's seed paper on the semistep walking wheel, DOI 10.1155/2014/389272,
   section 2.3.
.. [3] B. M. Das, Principles of Geotechnical Engineering, chapter on lateral earth
   pressure (Rankine passive state: failure planes at 45 deg - phi/2 to the horizontal).
"""
import math

from wheel_soil.coulomb import passive_force_per_width


def wedge_ratio(phi):
    """Surface length of the passive wedge per unit wall height, lambda = tan(pi/4 + phi/2).

    Rankine's passive failure plane rises at pi/4 - phi/2 from the horizontal [3]_, so the
    wedge behind a wall of height H reaches H cot(pi/4 - phi/2) = H tan(pi/4 + phi/2)
    along the surface (Coulomb's critical plane with wall friction is flatter, which
    would lengthen the wedge; Rankine's is used as the simpler, shorter estimate).

    Parameters
    ----------
    phi : float
        Soil friction angle [rad], in (0, pi/2).

    Returns
    -------
    float
        lambda [1] (1.92 at phi = 35 deg).
    """
    return math.tan(0.25 * math.pi + 0.5 * phi)


def surcharge_pressure(normal, vane_width, length):
    """Mean rim pressure q0 = N / (b0 l), the paper's uniform load behind the vane.

    Parameters
    ----------
    normal : float
        Normal force on the wheel [N].
    vane_width : float
        Effective vane width b0 [m].
    length : float
        Contact length l [m], > 0.

    Returns
    -------
    float
        q0 [Pa].
    """
    return normal / (vane_width * length)


def passive_thrust(sum_h, sum_h2, sum_hq, vane_width, soil, surcharge, kp, along_ground):
    """Along-ground passive earth pressure on the fronts of the engaged vanes [2]_.

    F_p = b0 cos(theta - delta) sum_k (gamma H_k^2 Kp / 2 + 2 c H_k sqrt(Kp) + q0 h_q,k Kp)
    (coulomb.passive_force_per_width over the engaged vanes, times the width and the
    along-ground factor; h_q,k the surcharged height, geometry.engagement).

    Parameters
    ----------
    sum_h, sum_h2, sum_hq : float
        Sum of the face heights H_k of the engaged vanes [m], of H_k^2 [m^2] and of the
        surcharged heights h_q,k [m].
    vane_width : float
        Effective vane width b0 [m].
    soil : wheel_soil.soils.Soil
        Uses gamma [N/m^3] and c [Pa].
    surcharge : float
        q0 [Pa].
    kp : float
        Coulomb passive coefficient at the vane angle [1].
    along_ground : float
        cos(theta - delta) [1].

    Returns
    -------
    float
        F_p [N].
    """
    return vane_width * along_ground * passive_force_per_width(
        sum_h, sum_h2, sum_hq, soil.gamma, soil.c, surcharge, kp)


def shear_thrust(c, vane_width, rows, depth, length):
    """Cohesive shear on the bottom and the sides of the soil block moved by the vanes.

    F_tau = c (b0 l + 2 n_rows H l) (Bekker's grouser form [1]_: the block between
    the vane tips has its bottom b0 l and two sides of height H per row).

    Parameters
    ----------
    c : float
        Cohesion [Pa].
    vane_width : float
        Effective vane width b0 [m].
    rows : int
        Number of vane rows [1].
    depth : float
        Height H of the sheared block: the deepest vane face [m].
    length : float
        Contact length l [m].

    Returns
    -------
    float
        F_tau [N].
    """
    return c * length * (vane_width + 2.0 * rows * depth)


def friction_thrust(mu_m, normal):
    """Friction of the vane bottoms, F_m = mu_m N (paper section 2.3.2) [2]_.

    Parameters
    ----------
    mu_m : float
        Friction coefficient between soil and vane bottom [1].
    normal : float
        Vertical load on the vanes (the normal force) [N].

    Returns
    -------
    float
        F_m [N].
    """
    return mu_m * normal


def vane_mechanism_limit(passive, friction, shear, normal, tan_phi):
    """Maximum thrust: the smaller of the vane mechanism and the soil's shear capacity.

    F_max = F_tau + min(F_p + F_m, N tan phi). The vane mechanism (passive fronts plus
    bottom friction, the paper's section 2.3.2) competes with the soil shearing along
    the surface through the vane tips, the soil between the vanes moving with the wheel:
    that surface carries the whole normal load, so its capacity is A c + N tan phi
    (Bekker's grouser thrust [1]_; Wong, Theory of Ground Vehicles, 2008, section 2.4),
    the cohesive part A c being the shear term F_tau (bottom and sides). The soil fails by
    the mechanism that needs less force (upper-bound theorem of plasticity), so the
    thrust can never exceed the soil's capacity.

    Parameters
    ----------
    passive, friction, shear : float
        F_p, F_m and F_tau [N].
    normal : float
        Normal load N [N].
    tan_phi : float
        tan of the soil friction angle [1].

    Returns
    -------
    peak : float
        F_max [N].
    capped : bool
        True when the soil's capacity governs.
    """
    frictional = normal * tan_phi
    if passive + friction < frictional:
        return shear + (passive + friction), False
    return shear + frictional, True
