"""Coulomb passive earth pressure on a vane face (paper section 2.3.1, eqs. 1 to 8).

The paper derives the passive force on the front of a vane sunk to depth H from
Coulomb's sliding-wedge construction; the equations did not survive the text
extraction, so the standard closed form of that construction is used here and checked
against a direct minimisation over the wedge angle and against Rankine (tests).

Conventions: wall angle ``theta`` from the vertical, positive when the top of the face
leans away from the soil it pushes (the soil then rests partly on the face; for the vane
at the bottom of the wheel this is a forward-bent vane, tip leading); wall friction
angle ``delta``; level backfill (the ground patch is locally plane and the forces are
computed in its axes). The passive force acts at ``delta`` to the face normal, so its
component along the ground is P cos(theta - delta).

References
----------
.. [1] NAVFAC Design Manual 7.02, Foundations and Earth Structures, 1986, chapter 3
   (Coulomb coefficients; plane-wedge passive values exceed log-spiral ones when
   delta > phi/3).
.. [2] B. M. Das, Principles of Geotechnical Engineering, chapter on lateral earth
   pressure (Coulomb and Rankine passive pressure, the cohesion term).
.. [3] X. Zeng et al., AIAA 2007-1474 (lunar excavation forces, as cited in
   ../shared/reference/lunar-data.md): P = w (gamma H^2 Kp / 2 + 2 c H sqrt(Kp) + q H Kp).
"""
import math


def passive_coefficient(phi, delta, theta):
    """Coulomb passive earth pressure coefficient, level backfill [1]_ [2]_.

    Kp = cos^2(phi + theta) / { cos^2(theta) cos(theta - delta)
         [1 - sqrt(sin(phi + delta) sin(phi) / (cos(theta - delta) cos(theta)))]^2 }.
    theta = delta = 0 gives Rankine's (1 + sin phi)/(1 - sin phi).

    Parameters
    ----------
    phi : float
        Soil friction angle [rad], in (0, pi/2).
    delta : float
        Wall friction angle [rad], in [0, phi].
    theta : float
        Wall angle from the vertical [rad] (module docstring for the sign).

    Returns
    -------
    float
        Kp [1]; multiplies gamma H^2 / 2 to give the passive force per width, inclined
        at delta to the face normal.

    Raises
    ------
    ValueError
        When the plane-wedge solution does not exist for these angles (the square root
        reaches 1, or phi + theta >= pi/2): no finite passive force.
    """
    ratio = (math.sin(phi + delta) * math.sin(phi)
             / (math.cos(theta - delta) * math.cos(theta)))
    if not (0.0 <= ratio < 1.0 and phi + theta < 0.5 * math.pi):
        raise ValueError(
            f"Coulomb passive pressure has no solution for soil.phi = {phi:g} rad, "
            f"soil.delta = {delta:g} rad and vane.angle = {theta:g} rad: needs "
            "sin(phi+delta) sin(phi) < cos(theta-delta) cos(theta) and phi + theta < pi/2")
    return (math.cos(phi + theta) ** 2
            / (math.cos(theta) ** 2 * math.cos(theta - delta) * (1.0 - math.sqrt(ratio)) ** 2))


def passive_force_per_width(sum_h, sum_h2, sum_hq, gamma, c, surcharge, kp):
    """Passive force per unit width on walls of heights H_k with cohesion and surcharge.

    One wall: P / w = gamma H^2 Kp / 2 + 2 c H sqrt(Kp) + q h_q Kp [2]_ [3]_. The surcharge q
    is the paper's h0 = q0 / gamma added to the depth of the vane (eq. 7): integrating
    gamma (z + h0) Kp over the wall from 0 to H gives the first and last terms with
    h_q = H, the wall with its whole wedge loaded; a wedge loaded over a fraction
    h_q / H of its surface gets that fraction of the surcharge force (h_q from
    geometry.engagement). Several walls (the engaged vanes): the sum over k, which
    needs only sum H_k, sum H_k^2 and sum h_q,k.

    Parameters
    ----------
    sum_h : float
        Sum of the wall heights H_k below the surface [m] (H for one wall).
    sum_h2 : float
        Sum of H_k^2 [m^2] (H^2 for one wall).
    sum_hq : float
        Sum of the surcharged heights h_q,k <= H_k [m].
    gamma : float
        Unit weight of the soil [N/m^3].
    c : float
        Cohesion [Pa].
    surcharge : float
        Uniform surcharge q0 on the loaded soil surface [Pa].
    kp : float
        Passive coefficient [1].

    Returns
    -------
    float
        Passive force per unit width [N/m], inclined at delta to the face normal.
    """
    return (0.5 * gamma * kp * sum_h2 + 2.0 * c * math.sqrt(kp) * sum_h
            + surcharge * kp * sum_hq)


def along_ground_factor(theta, delta):
    """Fraction of the passive force acting along the ground, cos(theta - delta).

    The force is inclined at delta to the normal of a face that is itself inclined at
    theta from the vertical [2]_ (for the active case the factor is cos(theta + delta)).

    Parameters
    ----------
    theta : float
        Wall angle from the vertical [rad].
    delta : float
        Wall friction angle [rad].

    Returns
    -------
    float
        cos(theta - delta) [1].
    """
    return math.cos(theta - delta)
