"""Wheel-soil interaction laws held against single-wheel tests: slip sinkage and the
short shear displacement of the wheel-soil interface.

Two laws change the rigid-wheel chain of :mod:`wheel_soil.contact` where the single-wheel
tests of Ding et al. 2011 [1]_ show it wrong (docs/validation.md has the comparison,
before and after):

1. **Slip sinkage** (Ding et al.'s sinkage exponent [1]_ [2]_): a driven wheel sinks
   deeper the more it slips, because its rim and lugs carry soil backwards from under
   it. Ding et al. express that as a Bekker exponent that grows with slip,
   N = n0 + n1 s, used in place of the plate exponent n in the pressure-sinkage law and
   so in the normal force and in the compaction resistance. Here
   n_s = n + dn0 + (n1 + n1_lug h/R) s_f: the plate exponent n of the soil, shifted by
   dn0 at zero slip, growing with slip by n1 for a smooth rim plus n1_lug per unit lug
   height ratio h/R (Ding et al. measured more slip sinkage with higher lugs [1]_; the
   lug ratio is the simplest dimensionless measure of it and the one our data can fix,
   two wheels of 0 and 10 mm lugs). s_f is the slip the soil under the wheel was worked
   at: min(|s|, FITTED_SLIP) at steady state (the data end at s = 0.6, and past the
   edges of the data the law is held, not extrapolated: FITTED_SLIP, FITTED_LUG_RATIO),
   relaxing towards it over a contact length of rim travel when the slip changes
   (:func:`relaxed_slip`): a state of the FMU.
2. **Interface shear** mobilised over its own displacement: the friction of the wheel
   surface on the soil (the paper's vane-bottom friction mu_m N, a smooth rim's only
   frictional thrust) is a soil-metal interface shear, which reaches its strength over a
   sliding displacement of the order of a millimetre, far shorter than soil-on-soil
   shear needs (interface shear tests on sands: Potyondy 1961 [3]_, Uesugi and Kishida
   1986 [4]_; K_i is fitted here, not taken from them), while the soil-on-soil shear
   through the lug tips, the rest of the maximum
   thrust, mobilises over the soil's Janosi-Hanamoto modulus K, measured with a
   grousered shear plate, which is the same mechanism [5]_. The thrust is therefore
   T = F_m J(|s| l / K_i) + (F_max - F_m) J(|s| l / K), F_m = mu_m N, J the Janosi
   mobilisation over the contact (mobilisation.janosi_mobilisation). The issue's other
   candidate, the lug passive thrust mobilised over a short displacement as well, was
   tried and fits worse (docs/validation.md).

With dn0 = n1 = n1_lug = 0 and K_i = K (:func:`before`) the chain is the former one:
the Bekker exponent of the plate, one Janosi mobilisation of the whole maximum thrust.

Fitted values (:data:`DING_2011`): dn0, n1, n1_lug and K_i are least-squares fits on the
Ding et al. 2011 series only (lugged and smooth wheel, drawbar pull, sinkage and torque
at slip 0.1 to 0.6, data/validation/ding2011_single_wheel.csv; the fit is
``python -m cosim.validation --fit``), with the soil of their Table 2 and everything else
at its measured or default value. They are applied to every soil and wheel, the
semistep wheel on lunar soil included, which is an extrapolation: a soil of another
exponent, and vanes twice the lug ratio of the data (h/R 0.13 against 0.064).

References
----------
.. [1] L. Ding, H. Gao, Z. Deng, K. Nagatani, K. Yoshida, Experimental study and analysis
   on driving wheels' performance for planetary exploration rovers moving in deformable
   soil, J. Terramechanics 48(1), 2011, 27-45.
.. [2] L. Ding, Z. Deng, H. Gao, K. Nagatani, K. Yoshida, Planetary rovers' wheel-soil
   interaction mechanics: new challenges and applications for wheeled mobile robots,
   Intelligent Service Robotics 4, 2011, 17-38.
.. [3] J. G. Potyondy, Skin friction between various soils and construction materials,
   Geotechnique 11(4), 1961, 339-353.
.. [4] M. Uesugi, H. Kishida, Frictional resistance at yield between dry sand and mild
   steel, Soils and Foundations 26(4), 1986, 139-149.
.. [5] J. Y. Wong, Theory of Ground Vehicles, 4th ed., Wiley, 2008, section 2.4 (shear
   plate with grousers; the thrust of grousered running gear).
"""
import math
from collections import namedtuple

Interaction = namedtuple("Interaction", ("n0_shift", "n1", "n1_lug", "interface_K"))
Interaction.__doc__ = """Parameters of the slip-sinkage and interface-shear laws.

n0_shift : dn0, the shift of the Bekker exponent at zero slip [1]
n1 : growth of the exponent with |slip| for a smooth rim [1]
n1_lug : further growth per unit lug (vane) height ratio h/R [1]
interface_K : K_i, shear displacement modulus of the wheel-soil interface [m], > 0
"""

#: The fit on Ding et al. 2011 (module docstring; ``python -m cosim.validation --fit``
#: reproduces it): the WheelSoil FMU's defaults.
DING_2011 = Interaction(n0_shift=-0.2582, n1=0.8152, n1_lug=4.733, interface_K=0.00115)

#: The edges of the data the laws were fitted on: the largest slip (0.6) and the largest
#: lug height over tip radius (10 mm lugs on 157.35 mm) of Ding et al. 2011. Beyond them
#: the fitted slip-sinkage law is not extrapolated but held at its value there
#: (:func:`slip_growth`, :func:`relaxed_slip`): extrapolated, the default semistep wheel
#: (h/R = 0.133) spinning at slip 1 would sink 100 mm under 32.4 N, two thirds of its
#: radius, which the coupled rover did on rough upland. A choice, not a measurement:
#: nothing says how slip sinkage grows beyond these edges.
FITTED_SLIP = 0.6
FITTED_LUG_RATIO = 0.010 / 0.15735

#: FMU parameter names of the Interaction fields.
PARAMETER_NAMES = {"n0_shift": "slip_sinkage.n0_shift", "n1": "slip_sinkage.n1",
                   "n1_lug": "slip_sinkage.n1_lug", "interface_K": "interface.K"}


def before(soil):
    """The laws switched off: the plate exponent at every slip, and the interface shear
    mobilised over the soil's K (the model before this calibration).

    Parameters
    ----------
    soil : wheel_soil.soils.Soil

    Returns
    -------
    Interaction
    """
    return Interaction(0.0, 0.0, 0.0, soil.K)


def slip_growth(interaction, lug_ratio):
    """Growth of the sinkage exponent per unit worked slip,
    n1 + n1_lug min(h/R, FITTED_LUG_RATIO) [1].

    Parameters
    ----------
    interaction : Interaction
    lug_ratio : float
        Lug (vane) height over the tip radius h/R [1]; 0 for a smooth rim.

    Returns
    -------
    float
    """
    return interaction.n1 + interaction.n1_lug * min(lug_ratio, FITTED_LUG_RATIO)


def check_interaction(interaction, n, lug_ratio):
    """Raise ValueError naming the first parameter that puts the sinkage exponent
    n_s = n + dn0 + (n1 + n1_lug h/R) s_f outside (0, 3) for some s_f in
    [0, FITTED_SLIP], or a non-positive K_i.

    Parameters
    ----------
    interaction : Interaction
    n : float
        The soil's plate exponent [1].
    lug_ratio : float
        h/R [1].

    Returns
    -------
    Interaction
        The same, for chaining.
    """
    for field, name in PARAMETER_NAMES.items():
        value = getattr(interaction, field)
        if not math.isfinite(value):
            raise ValueError(f"{name} = {value} is not a finite number")
    if not interaction.interface_K > 0.0:
        raise ValueError(f"interface.K = {interaction.interface_K:g} m is out of range: "
                         "must be > 0")
    low = n + interaction.n0_shift
    if not 0.0 < low < 3.0:
        raise ValueError(f"slip_sinkage.n0_shift = {interaction.n0_shift:g} is out of range: "
                         f"soil.n + slip_sinkage.n0_shift = {low:g} must be in (0, 3)")
    growth = slip_growth(interaction, lug_ratio)
    high = low + growth * FITTED_SLIP
    if not 0.0 < high < 3.0:
        raise ValueError(
            f"slip_sinkage.n1 = {interaction.n1:g} with slip_sinkage.n1_lug = "
            f"{interaction.n1_lug:g} is out of range: at slip {FITTED_SLIP:g} the sinkage "
            f"exponent soil.n + n0_shift + (n1 + n1_lug h/R) {FITTED_SLIP:g} = {high:g} "
            "must be in (0, 3)")
    return interaction


def sinkage_exponent(base, growth, sinkage_slip):
    """Slip-sinkage exponent n_s = base + growth s_f (Ding et al. 2011 [1]_, module
    docstring), s_f the slip the soil under the wheel was worked at (:func:`relaxed_slip`).

    Parameters
    ----------
    base : float
        n + dn0 [1].
    growth : float
        n1 + n1_lug h/R [1] (:func:`slip_growth`).
    sinkage_slip : float
        s_f [1], in [0, FITTED_SLIP].

    Returns
    -------
    float
        n_s [1].
    """
    return base + growth * sinkage_slip


def relaxed_slip(previous, slip, travel, length):
    """The slip the soil under the wheel was worked at, s_f, after the rim travelled
    ``travel`` over it at slip ``slip``: first-order relaxation towards
    t = min(|s|, FITTED_SLIP) over the contact length, s_f' = t + (s_f - t) exp(-travel / l).

    Slip sinkage is the soil the rim and lugs carry backwards from under the wheel: it
    builds up as the rim travels over the soil, not at once. The soil under the contact
    is renewed over one contact length of travel, so the sinkage exponent follows the
    slip with that relaxation length (as a tyre's slip forces follow the slip over their
    relaxation length: Pacejka, Tire and Vehicle Dynamics, 3rd ed., 2012, chapter 7). An
    exponent that followed the slip at once would make the normal force jump with the
    spin rate at fixed sinkage (by a factor of about 1000 between slip 0 and 1 at 9 mm
    on lrv_medium), which no soil does and which the co-simulation's coupling did not
    survive (the rover blew up in its first steps). At steady state s_f = |s|. The
    relaxation length is our choice (no source measured it); the single-wheel tests are
    steady and do not see it.

    Parameters
    ----------
    previous : float
        s_f before [1], in [0, FITTED_SLIP].
    slip : float
        Slip s over the travel [1].
    travel : float
        Distance the rim travelled over the soil: max(|r_c omega|, |v|) times the time
        [m], >= 0.
    length : float
        Contact length l [m], > 0.

    Returns
    -------
    float
        s_f after [1], in [0, FITTED_SLIP].
    """
    target = min(abs(slip), FITTED_SLIP)
    return target + (previous - target) * math.exp(-travel / length)
