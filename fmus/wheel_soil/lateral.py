"""Lateral soil force on a wheel that slips sideways (issue 28: the spatial rover).

Law: the lateral shear of the contact patch of Ishigami, Miwa, Nagatani and Yoshida
[1]_ in the closed form of this model's longitudinal shear. Their lateral shear stress
tau_y = (c + sigma tan phi) (1 - exp(-j_y / K_y)) grows with the lateral shear
displacement j_y, which rises from the entry of the patch to j_y = l tan(beta) at its
rear (their eq. 19 with the wheel's travel over the patch l, beta the slip angle,
tan(beta) = v_y / v_t); integrated over a patch of length l and width b, as
mobilisation.janosi_mobilisation integrates the longitudinal shear [2]_:

    F_y = -sign(v_y) (c b l + N tan phi) J(l |v_y| / (K max(|v_t|, v_min)))

with J the Janosi-Hanamoto mobilisation over the patch, N the normal force, c and phi
the soil's cohesion and friction angle, K its shear deformation modulus (K_y = K_x = K,
as Ishigami et al. take it), l the contact length (bekker.contact_length of the
sinkage), b the wheel width, v_y the wheel centre's lateral velocity (along its axle),
v_t its speed along the ground tangent, v_min the slip's regularisation
(mobilisation.slip). J(x) is x/2 near 0, so the force is a lateral damping
(c b l + N tan phi) l / (2 K v_t) through v_y = 0 and saturates at the shear strength
of the patch.

Left out, and said so:

* the side-wall bulldozing Ishigami et al. add [1]_ (their eqs. 22-23): the
  longitudinal bulldozing is left out by default too (WheelSoil's bulldozing.enabled,
  after Apostolopoulos for sinkage / diameter < 0.06; readme, "Bulldozing");
* the slip angle's effect on the vane thrust, the compaction and the sinkage (Ishigami
  et al.'s normal stress does not depend on beta either);
* the vanes: the lateral shear acts over the patch of the whole wheel width.

The Jacobian (force.y's row for the rover's load expansion): analytic in v_y and in the
ground-tangent speed (world vx and vz through v_t = vx cos s + vz sin s); in the height
through the contact length (the sinkage measured along the ground normal: d sinkage /
dz = -cos s) and through the normal force, whose slope is taken as -stiffness / cos s
(exact on level ground; on a slope the drawbar pull's part of dFz/dz is neglected
there).

References
----------
.. [1] G. Ishigami, A. Miwa, K. Nagatani, K. Yoshida, Terramechanics-based model for
   steering maneuver of planetary exploration rovers on loose soil, Journal of Field
   Robotics 24 (2007) 233-250, section 3 (eqs. 13-23).
.. [2] Z. Janosi, B. Hanamoto, The analytical determination of drawbar pull as a function
   of slip for tracked vehicles in deformable soils, 1st ISTVS conference, Turin, 1961.
"""
import math

from wheel_soil.bekker import contact_length
from wheel_soil.mobilisation import janosi_mobilisation

#: Names of lateral_force's results, as WheelSoil's outputs.
OUTPUTS = ("force.y", "dFy_dz", "dFy_dvx", "dFy_dvz", "dFy_dvy")
#: The results without load.
NO_LATERAL = (0.0,) * len(OUTPUTS)


def lateral_force(v_lateral, v_tangent, slope, normal, sinkage, stiffness, cohesion,
                  tan_phi, width, radius, modulus, v_min):
    """Lateral soil force on the wheel and its partial derivatives (module docstring).

    Parameters
    ----------
    v_lateral : float
        v_y, wheel centre velocity along the wheel's axle, positive to the wheel's left
        [m/s].
    v_tangent : float
        v_t, wheel centre velocity along the ground tangent [m/s].
    slope : float
        Ground slope s [rad].
    normal : float
        N, normal force of the contact [N].
    sinkage : float
        Sinkage of the lowest vane tip along the ground normal [m].
    stiffness : float
        -dFz/dz of the contact [N/m].
    cohesion : float
        c [Pa].
    tan_phi : float
        tan(phi) [1].
    width : float
        b, the wheel width [m].
    radius : float
        Wheel radius [m].
    modulus : float
        K, the shear deformation modulus [m], > 0.
    v_min : float
        Speed below which the slip is regularised [m/s], > 0.

    Returns
    -------
    tuple of 5 floats
        F_y [N] (positive to the wheel's left), dF_y/dz [N/m], dF_y/dvx, dF_y/dvz,
        dF_y/dv_y [N.s/m]; all 0 without load.
    """
    if normal <= 0.0 or sinkage <= 0.0:
        return NO_LATERAL
    length, dlength = contact_length(sinkage, radius)
    speed = abs(v_tangent)
    faster = speed > v_min
    if not faster:
        speed = v_min
    ratio = length / (modulus * speed)
    x = abs(v_lateral) * ratio
    fraction, rate = janosi_mobilisation(x)
    strength = cohesion * width * length + normal * tan_phi
    sign = 1.0 if v_lateral > 0.0 else (-1.0 if v_lateral < 0.0 else 0.0)
    force = -sign * strength * fraction
    dforce_dvy = -strength * rate * ratio
    dforce_dvt = 0.0
    if faster:
        direction = 1.0 if v_tangent > 0.0 else -1.0
        dforce_dvt = sign * strength * rate * x / speed * direction
    cos_s = math.cos(slope)
    dlength_dz = -dlength * cos_s
    dnormal_dz = -stiffness / cos_s
    dforce_dz = -sign * (fraction * (cohesion * width * dlength_dz + tan_phi * dnormal_dz)
                         + strength * rate * x / length * dlength_dz)
    return (force, dforce_dz, dforce_dvt * cos_s, dforce_dvt * math.sin(slope),
            dforce_dvy)
