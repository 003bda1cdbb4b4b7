"""The slip of a wheel and the thrust its contact mobilises at that slip: one law for
the soil model (wheel_soil) and for the rovers, which apply it inside their internal steps
(wheel_load.linearized_wheel_load; docs/architecture.md, "The thrust's mobilisation
crosses the interface"). One file, fmus/common/mobilisation.py, in each package through a
symlink; its compiled twin is fmus/common/mobilisation.h.

All functions take and return plain floats (they run in the per-step hot path).

References
----------
.. [1] J. Y. Wong, Theory of Ground Vehicles, 4th ed., Wiley, 2008 (slip
   i = 1 - v / (r omega) when driving, skid i_s = r omega / v - 1 when braking;
   chapter 2, the shear displacement along the contact).
.. [2] H. B. Pacejka, Tire and Vehicle Dynamics, 3rd ed., Butterworth-Heinemann, 2012
   (low-speed regularisation of slip with a minimum reference velocity).
.. [3] Z. Janosi, B. Hanamoto, The analytical determination of drawbar pull as a
   function of slip for tracked vehicles in deformable soils, 1st ISTVS conference, 1961.
"""
import math


def slip(rolling_speed, ground_speed, v_min):
    """Longitudinal slip s = (r omega - v) / v_ref and its derivatives with respect to
    v and r omega.

    v_ref is whichever of r omega and v has the larger magnitude (with its sign), so
    that s = 1 - v / (r omega) when driving (|r omega| >= |v|: 0 <= s <= 1 forward, the
    contract's definition) and s = r omega / v - 1 when braking (|v| > |r omega|:
    -1 <= s < 0, Wong's skid [1]_; a locked wheel sliding forward has s = -1). When both
    speeds are below ``v_min`` in magnitude, v_ref = v_min [2]_: s is then proportional
    to the slip velocity r omega - v, continuous through rest, and no division by zero
    occurs (a wheel at rest under a horizontal load creeps until the mobilised thrust
    holds it, a static-friction-like behaviour).

    The sign of the thrust is that of r omega - v in all cases (the rim moves backwards
    relative to the ground when r omega > v), see :func:`thrust_sign`.

    Parameters
    ----------
    rolling_speed : float
        r omega: rolling radius times spin rate, positive forward rolling [m/s].
    ground_speed : float
        v: speed of the wheel centre along the ground tangent [m/s].
    v_min : float
        Reference speed below which the slip is regularised [m/s], > 0.

    Returns
    -------
    slip : float
        s [1], in [-2, 2] (|s| > 1 only when the wheel spins against its motion).
    rate : float
        ds/dv at fixed r omega [s/m].
    rolling_rate : float
        ds/d(r omega) at fixed v [s/m].
    """
    difference = rolling_speed - ground_speed
    if abs(rolling_speed) >= abs(ground_speed):
        if abs(rolling_speed) < v_min:
            return difference / v_min, -1.0 / v_min, 1.0 / v_min
        return (difference / rolling_speed, -1.0 / rolling_speed,
                ground_speed / (rolling_speed * rolling_speed))
    if abs(ground_speed) < v_min:
        return difference / v_min, -1.0 / v_min, 1.0 / v_min
    return (difference / ground_speed, -rolling_speed / (ground_speed * ground_speed),
            1.0 / ground_speed)


def thrust_sign(rolling_speed, ground_speed):
    """Sign of the thrust: +1 when the rim slips backwards over the ground
    (r omega > v), -1 when it slides forwards (braking, r omega < v).

    Parameters
    ----------
    rolling_speed, ground_speed : float
        r omega and v [m/s].

    Returns
    -------
    float
        +1.0 or -1.0 [1].
    """
    return math.copysign(1.0, rolling_speed - ground_speed)


def janosi_mobilisation(shear_ratio):
    """Fraction of the maximum thrust mobilised over a contact of length l at slip s.

    J = F / F_max = 1 - K/(s l) (1 - exp(-s l / K)), the Janosi-Hanamoto shear law
    tau = tau_max (1 - exp(-j/K)) integrated over a contact whose shear displacement
    grows linearly to j = s l at its rear [3]_ [1]_. Below x = s l / K = 1e-3 the
    series J = x/2 - x^2/6 + x^3/24 is used (the closed form loses digits there).

    Parameters
    ----------
    shear_ratio : float
        x = s l / K [1], >= 0 (use |s| for braking; the sign is applied by the caller).

    Returns
    -------
    fraction : float
        J in [0, 1), increasing in x, tending to 1 for x -> infinity [1].
    rate : float
        dJ/dx = (1 - e^-x (1 + x)) / x^2 [1].
    """
    x = shear_ratio
    if x < 1e-3:
        return x * (0.5 - x * (1.0 / 6.0 - x / 24.0)), 0.5 - x * (1.0 / 3.0 - x / 8.0)
    decay = math.expm1(-x)  # e^-x - 1
    return 1.0 + decay / x, -(x * (decay + 1.0) + decay) / (x * x)


def mobilised_thrust(friction, rest, friction_gain, rest_gain, rolling_speed, ground_speed,
                     v_min):
    """Vane thrust mobilised at the slip of the rolling and ground speeds, with its slope
    in the slip.

    Equation: T = sgn(r omega - v) (F J(|s| a_F) + R J(|s| a_R)), the interface friction
    F = mu_m N mobilising over K_i and the rest R = T_max - F of the maximum thrust over
    the soil's K (wheel_soil.contact, readme "Interface shear"), with J the
    Janosi-Hanamoto mobilisation over the contact (:func:`janosi_mobilisation`, [3]_),
    a_F = l / K_i and a_R = l / K the gains of the contact length l, and s the slip
    (:func:`slip`), its sign :func:`thrust_sign`; dT/ds = F a_F J'(|s| a_F) + R a_R
    J'(|s| a_R).

    Parameters
    ----------
    friction : float
        F, the interface friction part of the maximum thrust [N].
    rest : float
        R, the rest of the maximum thrust [N] (T_max - F; either sign).
    friction_gain, rest_gain : float
        a_F = l / K_i and a_R = l / K [1], >= 0.
    rolling_speed : float
        r omega, the rolling radius times the spin rate, positive forward rolling [m/s].
    ground_speed : float
        v, the speed of the wheel centre along the ground tangent [m/s].
    v_min : float
        Slip regularisation speed [m/s], > 0.

    Returns
    -------
    thrust : float
        T [N], along the ground tangent.
    rate : float
        dT/ds [N].
    slip : float
        s [1].
    ds_dv, ds_drolling : float
        ds/dv at fixed r omega and ds/d(r omega) at fixed v [s/m] (:func:`slip`).
    """
    s, ds_dv, ds_drolling = slip(rolling_speed, ground_speed, v_min)
    size = abs(s)
    fast, dfast_dx = janosi_mobilisation(size * friction_gain)
    slow, dslow_dx = janosi_mobilisation(size * rest_gain)
    sign = thrust_sign(rolling_speed, ground_speed)
    return (sign * (friction * fast + rest * slow),
            friction * friction_gain * dfast_dx + rest * rest_gain * dslow_dx,
            s, ds_dv, ds_drolling)
