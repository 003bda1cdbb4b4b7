"""Bekker-Wong terramechanics of a rigid wheel: pressure-sinkage, compaction and
bulldozing resistance, Terzaghi bearing capacity factors, and the plain rigid wheel used
for comparison (the Janosi-Hanamoto shear mobilisation: wheel_soil.mobilisation).

All functions take and return plain floats (they run in the per-step hot path).

References
----------
.. [1] M. G. Bekker, Introduction to Terrain-Vehicle Systems, University of Michigan
   Press, 1969.
.. [2] J. Y. Wong, Theory of Ground Vehicles, 4th ed., Wiley, 2008, chapter 2.
.. [3] Z. Q. Li, L. K. Bingham, NASA White Paper: Terramechanics for LTV Modeling and
   Simulation, 2022, NTRS 20220010732.
.. [4] K. Terzaghi, Theoretical Soil Mechanics, Wiley, 1943; D. P. Coduto, Foundation
   Design, 2nd ed., Prentice Hall, 2001 (closed-form fit of Terzaghi's N_gamma).
"""
import math
from collections import namedtuple


def pressure_modulus(soil, width):
    """Width-scaled Bekker modulus k = kc + b kphi, so that b p = k z^n.

    Bekker's pressure-sinkage law p = (kc / b + kphi) z^n [1]_ times the width b.

    Parameters
    ----------
    soil : wheel_soil.soils.Soil
        Uses n, kc [N/m^(n+1)], kphi [N/m^(n+2)].
    width : float
        Width b of the loaded area [m].

    Returns
    -------
    float
        kc + b kphi [N/m^(n+1)].
    """
    return soil.kc + width * soil.kphi


def normal_force(sinkage, soil, width, diameter, n=None):
    """Normal load carried by a rigid wheel at sinkage z (Bekker's rigid-wheel formula).

    W = (3 - n)/3 (kc + b kphi) sqrt(D) z^((2n+1)/2), the inverse of Bekker's sinkage
    formula z0 = [3 W / ((3 - n)(kc + b kphi) sqrt(D))]^(2/(2n+1)) [1]_ [2]_; it
    integrates the pressure over the front contact arc with the contact length
    approximated by sqrt(D z) (valid for z << D).

    Parameters
    ----------
    sinkage : float
        Sinkage z [m], >= 0.
    soil : wheel_soil.soils.Soil
        Uses n, kc, kphi.
    width : float
        Wheel width b [m].
    diameter : float
        Wheel diameter D [m].
    n : float or None
        Sinkage exponent [1] in place of soil.n (the slip-sinkage exponent,
        interaction.sinkage_exponent); None: soil.n.

    Returns
    -------
    float
        Normal force W [N].
    """
    n = soil.n if n is None else n
    return ((3.0 - n) / 3.0 * pressure_modulus(soil, width) * math.sqrt(diameter)
            * sinkage ** (n + 0.5))


def static_sinkage(load, soil, width, diameter):
    """Static sinkage of a rigid wheel under a normal load (Bekker).

    z0 = [3 W / ((3 - n)(kc + b kphi) sqrt(D))]^(2/(2n+1)) [1]_ [2]_ [3]_.

    Parameters
    ----------
    load : float
        Normal load W [N], >= 0.
    soil : wheel_soil.soils.Soil
        Uses n, kc, kphi.
    width : float
        Wheel width b [m].
    diameter : float
        Wheel diameter D [m].

    Returns
    -------
    float
        Sinkage z0 [m].
    """
    n = soil.n
    base = 3.0 * load / ((3.0 - n) * pressure_modulus(soil, width) * math.sqrt(diameter))
    return base ** (2.0 / (2.0 * n + 1.0))


def contact_length(sinkage, radius):
    """Length of the front contact arc, l = R arccos(1 - z/R) [2]_, and dl/dz.

    Evaluated as l = 2 R arcsin(sqrt(z / (2R))), the same angle without the cancellation
    of 1 - z/R at small z (so l > 0 for every z > 0); dl/dz = R / sqrt(z (2R - z)).

    Parameters
    ----------
    sinkage : float
        Sinkage z [m], in (0, R].
    radius : float
        Wheel radius R [m].

    Returns
    -------
    length : float
        Arc length from the entry point to the bottom of the wheel [m].
    rate : float
        dl/dz [1].
    """
    return (2.0 * radius * math.asin(math.sqrt(0.5 * sinkage / radius)),
            radius / math.sqrt(sinkage * (2.0 * radius - sinkage)))


def compaction_resistance(sinkage, soil, width, n=None):
    """Bekker compaction resistance Rc = (kc + b kphi) z^(n+1) / (n+1) [1]_ [2]_.

    The work of pressing a rut of width b and depth z, per unit length travelled.

    Parameters
    ----------
    sinkage : float
        Sinkage z [m], >= 0.
    soil : wheel_soil.soils.Soil
        Uses n, kc, kphi.
    width : float
        Wheel width b [m].
    n : float or None
        Sinkage exponent [1] in place of soil.n (as :func:`normal_force`).

    Returns
    -------
    float
        Rc [N].
    """
    n = soil.n if n is None else n
    return pressure_modulus(soil, width) * sinkage ** (n + 1.0) / (n + 1.0)


def terzaghi_factors(phi):
    """Terzaghi bearing capacity factors Nq, Nc and N_gamma.

    Nq = exp((3 pi/2 - phi) tan phi) / (2 cos^2(pi/4 + phi/2)) and
    Nc = (Nq - 1) cot phi (Terzaghi [4]_). N_gamma has no closed form in Terzaghi's
    work; this uses Coduto's fit of Terzaghi's values [4]_,
    N_gamma = 2 (Nq + 1) tan phi / (1 + 0.4 sin 4 phi), the variant behind the lunar
    values of the NASA LTV white paper [3]_ (phi = 33 deg: Nq 32.23, Nc 48.09,
    N_gamma 33.27).

    Parameters
    ----------
    phi : float
        Angle of internal friction [rad], in (0, pi/2).

    Returns
    -------
    nq, nc, ngamma : float
        Bearing capacity factors [1].
    """
    tan_phi = math.tan(phi)
    nq = (math.exp((1.5 * math.pi - phi) * tan_phi)
          / (2.0 * math.cos(0.25 * math.pi + 0.5 * phi) ** 2))
    nc = (nq - 1.0) / tan_phi
    ngamma = 2.0 * (nq + 1.0) * tan_phi / (1.0 + 0.4 * math.sin(4.0 * phi))
    return nq, nc, ngamma


def bulldozing_moduli(phi):
    """Bekker's bulldozing moduli Kc = (Nc - tan phi) cos^2 phi and
    K_gamma = (2 N_gamma / tan phi + 1) cos^2 phi [1]_ [3]_.

    Parameters
    ----------
    phi : float
        Angle of internal friction [rad], in (0, pi/2).

    Returns
    -------
    kc, kgamma : float
        Cohesive and density moduli of soil deformation [1].
    """
    _, nc, ngamma = terzaghi_factors(phi)
    cos2 = math.cos(phi) ** 2
    tan_phi = math.tan(phi)
    return (nc - tan_phi) * cos2, (2.0 * ngamma / tan_phi + 1.0) * cos2


BulldozingTerms = namedtuple("BulldozingTerms", (
    "tan_phi", "cohesive", "frictional", "l0_ratio", "end_gamma", "end_c"))
BulldozingTerms.__doc__ = """Soil factors of Bekker's bulldozing formula (bulldozing_terms).

tan_phi : tan(phi) [1]
cohesive : 2 c Kc [Pa]
frictional : gamma K_gamma [N/m^3]
l0_ratio : l0 / z = tan^2(pi/4 - phi/2) [1]
end_gamma : gamma (pi/2 - phi) / 3 [N/m^3]
end_c : c (1 + tan(pi/4 + phi/2)) [Pa]
"""


def bulldozing_terms(soil):
    """The soil-only factors of :func:`bulldozing_resistance`, computed once per soil.

    Parameters
    ----------
    soil : wheel_soil.soils.Soil
        Uses c [Pa], phi [rad], gamma [N/m^3].

    Returns
    -------
    BulldozingTerms
    """
    phi = soil.phi
    kc_mod, kgamma_mod = bulldozing_moduli(phi)
    return BulldozingTerms(
        tan_phi=math.tan(phi), cohesive=2.0 * soil.c * kc_mod,
        frictional=soil.gamma * kgamma_mod,
        l0_ratio=math.tan(0.25 * math.pi - 0.5 * phi) ** 2,
        end_gamma=soil.gamma * (0.5 * math.pi - phi) / 3.0,
        end_c=soil.c * (1.0 + math.tan(0.25 * math.pi + 0.5 * phi)))


def bulldozing_resistance(sinkage, width, diameter, terms):
    """Bekker bulldozing resistance of a wheel pushing the soil ahead of it [1]_ [3]_.

    Rb = b sin(a + phi) / (2 sin a cos phi) (2 z c Kc + gamma z^2 K_gamma)
         + l0^3 gamma / 3 (pi/2 - phi) + c l0^2 (1 + tan(pi/4 + phi/2)),
    a = arccos(1 - 2 z / D), l0 = z tan^2(pi/4 - phi/2).

    The denominator is 2 sin(a) cos(phi); some published code writes sin(a) cos(a)
    there, or mixes degrees and radians in the last two terms (lunar-data.md, section 3).
    Evaluated without inverse trigonometry: sin(a + phi) / (2 sin a cos phi)
    = (1 + tan(phi) cot(a)) / 2 with cos a = 1 - 2u, sin a = 2 sqrt(u (1 - u)), u = z/D,
    so that d cot(a) / dz = -1 / (4 D (u (1 - u))^(3/2)).

    Parameters
    ----------
    sinkage : float
        Sinkage z [m], in (0, D).
    width : float
        Wheel width b [m].
    diameter : float
        Wheel diameter D [m].
    terms : BulldozingTerms
        From :func:`bulldozing_terms`.

    Returns
    -------
    value : float
        Rb [N].
    rate : float
        dRb/dz [N/m].
    """
    u = sinkage / diameter
    root = math.sqrt(u * (1.0 - u))
    cot_a = (1.0 - 2.0 * u) / (2.0 * root)
    dcot_a = -1.0 / (4.0 * diameter * root ** 3)  # d cot(a) / dz
    face = 0.5 * width * (1.0 + terms.tan_phi * cot_a)
    soil = sinkage * (terms.cohesive + terms.frictional * sinkage)
    dsoil = terms.cohesive + 2.0 * terms.frictional * sinkage
    l0 = terms.l0_ratio * sinkage
    value = face * soil + l0 * l0 * (terms.end_gamma * l0 + terms.end_c)
    rate = (0.5 * width * terms.tan_phi * dcot_a * soil + face * dsoil
            + terms.l0_ratio * l0 * (3.0 * terms.end_gamma * l0 + 2.0 * terms.end_c))
    return value, rate




def rigid_wheel_thrust_max(load, soil, width, length):
    """Maximum thrust of a plain rigid wheel: Coulomb shear strength of the contact,
    F_max = A c + W tan phi with A = b l [1]_ [2]_.

    Parameters
    ----------
    load : float
        Normal load W [N].
    soil : wheel_soil.soils.Soil
        Uses c [Pa], phi [rad].
    width : float
        Wheel width b [m].
    length : float
        Contact length l [m].

    Returns
    -------
    float
        F_max [N].
    """
    return width * length * soil.c + load * math.tan(soil.phi)
