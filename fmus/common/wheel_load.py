"""The wheel load inside a communication step (docs/architecture.md, "Why the soil
force's linearization crosses the interface").

The soil contact is stiff against the wheel mass in the normal direction and, through
the slip, against the wheel's spin inertia and the vehicle in the tangential direction;
a soil force held constant over a communication step of 10 ms makes the explicit
coupling unstable in both. The wheel_soil FMU therefore gives, with its force, the
Jacobian of the soil load (Fx, Fz, My) with respect to the wheel state
q = (z, vx, vz, omega) at the communication point (its Fz row as kz = -dFz/dz and
cz = -dFz/dvz), and inside its internal steps the rover applies the first-order Taylor
expansion

    F(t) = F0 + (dF/dq) (q(t) - q0)      for F = Fx, Fz, My,

where F0 and dF/dq are the soil model's outputs and q0 the wheel state it evaluated them
at, which it gives with them (the rover's inputs wheel[i].z0 ...: the expansion point
travels with the Jacobian, so the expansion is right whether a Gauss-Seidel master
evaluated the soil at the rover's state at the start of the step or a Jacobi engine one
step earlier; docs/architecture.md), and nothing (Fx = Fz = My = 0) once the expanded Fz reaches zero from a
positive Fz0: the wheel has left the ground. This is the linearly-implicit (first-order)
interface treatment of co-simulation practice: Arnold, Clauss, Schierz, "Error analysis
and error estimates for co-simulation in FMI for model exchange and co-simulation V2.0",
Archive of Mechanical Engineering 60 (2013) 75-94; Kübler & Schiehlen, "Two methods of
simulator coupling", Math. Comput. Model. Dyn. Syst. 6 (2000) 93-113.

All four state variables enter every component because the slip, which the thrust
depends on steeply, is a function of the tangential speed vx cos s + vz sin s and of
omega, and the force is turned by the ground slope s into world axes: on a slope the
vertical force depends on vx and omega and the horizontal force and the moment on vz
(at 0.5 rad and 100 N of load, dFz/dvx is about -3.7 kN.s/m).

With Fz0 < 0 (the world-z component of the soil force can be negative on a steep slope
under a large tangential force) there is no lift-off test (the sign of Fz says nothing
about the contact there). The values are true derivatives and may have either sign (on
a steep downhill slope at high slip, kz and cz can be negative); the law accepts any
finite value. With all derivatives zero it is a zero-order hold.

The soil under a wheel is not elastic both ways (docs/architecture.md, "The soil
remembers"): pressed beyond the depth it remembers it yields along the soft Bekker slope,
and above that depth it unloads and reloads along the far stiffer elastic slope of the
soil's memory (about 100 times the Bekker slope). One slope cannot stand for both: a
soft slope held while the wheel rises overstates the support, a stiff one held while it
presses on overstates the resistance, and a 10 ms step turns either into a step-to-step
chatter (seen: peak 0.21 g at 47 Hz on flat ground with the one slope). The soil model
therefore also gives its two-slope law about the evaluation point: the elastic slope
kz_unload, the plastic slope kz_yield and the height change yield_dz <= 0 at which the
wheel reaches the depth the soil remembers (0 where it presses plastically at z0). Inside
the step the rover applies that law with the soil's memory as the wheel moves: the
depth the soil is pressed to is the lowest of yield_dz and every dz the wheel has reached
in the step (the frontier m); below it the force follows the plastic slope, above it the
elastic one from there. With kz_unload = 0 (no memory, no load) it is the one-slope
expansion above.

A wheel that has lifted off the rebounded floor of the soil it remembers has no load at
the evaluation point, and a first-order law there is nothing at all: the wheel would fall
through the whole step onto the floor and meet it a step late, two steps late in a
Jacobi exchange, whose rover expands about a point a step older (docs/architecture.md,
"The soil's law below a wheel that has lifted"). The soil model therefore gives, there,
the law the wheel meets when it comes down: the elastic slope of the reloading line from
the floor, the plastic slope beyond the depth remembered, the height change yield_dz
down to that depth and floor_dz <= 0 down to the floor. The rover applies the same law
with F_y = Fz0 + kz_unload (floor_dz - yield_dz) (floor_dz = 0 where the wheel is loaded
at the evaluation point, the law above); above the floor the force stays 0, and the
forces along the ground and the moment (no load, no thrust at the evaluation point) stay
0 within the step.

The thrust is not linear in the slip either (docs/architecture.md, "The thrust's
mobilisation crosses the interface"): the interface friction mobilises over K_i = 1.15 mm
of shear displacement, so over a contact of some 5 cm the thrust rises from zero to its
saturation within a slip of a few percent, a spin-rate change of a few mrad/s at 100
m/h; a tangent held over a communication step of 5 ms carries the wheel far past that
core (seen: after a wheel relands with slip, the slip alternating between +0.6 and -0.5
from step to step, the thrust between +-20 N, and every Jacobi engine blowing the rover
up on flat ground). The soil model therefore also gives the law of the mobilisation
itself, its two parts and their gains (thrust_max.friction F and thrust_max.total T_max,
mobilisation.friction_gain a_F = l/K_i and rest_gain a_R = l/K, the contact radius r_c,
origin.slope s and mobilisation.v_min), and inside the step the rover adds to the expansion the
mobilisation's departure from its tangent at the expansion point:

    E = T(s(q)) - T(s0) - T'(s0) (ds/dv_t dv_t + ds/d(r_c omega) r_c domega)

(T and s: mobilisation.mobilised_thrust and mobilisation.slip, the soil model's own law;
v_t = vx cos s + vz sin s; the derivatives at the expansion point) to the forces as the
soil model does the thrust: Fx + E cos s, Fz + E sin s, My - r_c E, and the moment's slope
in the spin rate for the motor becomes its local one, dMy/domega - r_c^2 (T'(s) ds/d(r_c
omega) at q minus that at q0). E is of second order in q - q0, so the first-order terms
are the soil model's Jacobian as before; with F = T_max = 0 (no load, or a host that does
not connect them) it is the expansion alone.

The rovers that apply it (rover_planar, rover_spatial) share this module (one file,
fmus/common/wheel_load.py), with the internal steps a communication step is cut into
(:func:`substep_count`) and the stability bound of the explicit velocity terms
(:func:`stable_internal_step`).
"""
import math
from operator import itemgetter

from .mobilisation import mobilised_thrust

#: Load values per wheel before the expansion point (the contract's 15, see
#: :func:`linearized_wheel_load`); then z0, vx0, vz0, omega0 and the soil's law
#: (SOIL_LAW_SIZE values: the two-slope law, then the mobilisation's, :func:`thrust_law`).
LOAD_SIZE = 15
#: The soil's law per wheel after the expansion point: kz_unload, kz_yield, yield_dz,
#: T_friction, T_max, a_friction, a_rest, r_c, slope0, v_min, floor_dz.
SOIL_LAW_SIZE = 11
#: Smallest internal step the stability bound may ask for [s] (stable_internal_step).
MIN_INTERNAL_STEP = 1e-5
#: (cz, dFx_dvx, dFx_dvz, dFz_dvx) of a wheel's load values (stable_internal_step).
_VELOCITY_JACOBIAN = itemgetter(4, 6, 7, 9)


def substep_count(h, dt_max):
    """Number of equal internal steps of at most ``dt_max`` that make up ``h``.

    A ratio within 1e-9 of an integer counts as that integer, so that h = 0.01 s with
    dt_max = 0.001 s gives 10, not 11.

    Parameters
    ----------
    h : float
        Communication step [s], > 0.
    dt_max : float
        Largest internal step [s], > 0.

    Returns
    -------
    int
        n >= 1.
    """
    ratio = h / dt_max
    nearest = round(ratio)
    if nearest >= 1 and abs(ratio - nearest) <= 1e-9 * nearest:
        return int(nearest)
    return max(1, math.ceil(ratio))


def stable_internal_step(loads, wheel_mass):
    """Largest internal step for which the explicit velocity terms of the wheel loads
    are stable [s].

    The wheel loads are explicit in the wheel-centre velocity (the spin rate is
    implicit). Explicit Euler on m dv/dt = D v is stable while dt |D| / m < 2 for every
    mode; the effective mass of any mode that moves a wheel centre is at least the wheel
    mass (the joints only add mass), so dt = m_wheel / |D|, with |D| the Frobenius norm
    (a bound on the spectral radius) of the wheel's translational velocity Jacobian
    [[dFx/dvx, dFx/dvz], [dFz/dvx, dFz/dvz]], is stable with a factor of 2 to spare
    (which also covers two wheels acting in one mode, as on the bogie). Never below
    MIN_INTERNAL_STEP.

    Parameters
    ----------
    loads : sequence of tuples
        Per wheel, its load values (the contract's order, :func:`linearized_wheel_load`).
    wheel_mass : float
        Mass of one wheel [kg], > 0.

    Returns
    -------
    float
        dt [s] (inf without any velocity term).
    """
    largest = 0.0
    for cz, fx_vx, fx_vz, fz_vx in map(_VELOCITY_JACOBIAN, loads):
        norm = math.sqrt(fx_vx * fx_vx + fx_vz * fx_vz + fz_vx * fz_vx + cz * cz)
        if norm > largest:
            largest = norm
    if largest == 0.0:
        return math.inf
    return max(MIN_INTERNAL_STEP, wheel_mass / largest)


def thrust_law(soil, vx0, vz0, omega0):
    """The mobilisation's law at the expansion point, for :func:`linearized_wheel_load`
    inside the step (module docstring): its values and the thrust, its slope in the slip
    and the slip's derivatives there (mobilisation.mobilised_thrust), once per
    communication step.

    Parameters
    ----------
    soil : sequence of SOIL_LAW_SIZE floats
        The soil's law (SOIL_LAW_SIZE); its fourth to tenth: T_friction, T_max [N],
        a_friction, a_rest [1], r_c [m], slope0 [rad], v_min [m/s] (> 0 where T_friction
        or T_max is not 0).
    vx0, vz0 : float
        Wheel centre velocity at the expansion point [m/s].
    omega0 : float
        Spin rate there, forward rolling [rad/s].

    Returns
    -------
    tuple or None
        (F, R, a_F, a_R, r_c, cos s, sin s, v_min, v_t0, r_c omega0, T0 [N], dT/ds [N],
        ds/dv_t, ds/d(r_c omega) [s/m]), R = T_max - F; None where F and T_max are 0
        (no load, or not connected: the expansion alone).
    """
    friction, peak, friction_gain, rest_gain, radius, slope, v_min = soil[3:10]
    if friction == 0.0 and peak == 0.0:
        return None
    rest = peak - friction
    cos_s, sin_s = math.cos(slope), math.sin(slope)
    ground = vx0 * cos_s + vz0 * sin_s
    rolling = radius * omega0
    thrust, rate, _, ds_dv, ds_drolling = mobilised_thrust(
        friction, rest, friction_gain, rest_gain, rolling, ground, v_min)
    return (friction, rest, friction_gain, rest_gain, radius, cos_s, sin_s, v_min, ground,
            rolling, thrust, rate, ds_dv, ds_drolling)


def linearized_wheel_load(load, dz, dvx, dvz, domega, soil=(0.0,) * SOIL_LAW_SIZE,
                          lowest=0.0, thrust=None):
    """Soil load on a wheel at an instant inside the communication step.

    Equation: the contract's first-order expansion of the wheel load (module docstring);
    with the soil's two-slope law (kz_unload > 0), its height term fz0 - kz dz is
    F_y - kz_yield (dz - y) at or below the frontier m = min(y, lowest) and
    F_y - kz_yield (m - y) - kz_unload (dz - m) above it, F_y = fz0 + kz_unload (f - y)
    (y = yield_dz, f = floor_dz: 0 where the wheel is loaded at z0, and where it has
    lifted off above the rebounded floor, Fz0 = 0, the height change down to it, from
    which the elastic line rises: module docstring); with the mobilisation's law
    (``thrust``), its departure E from its tangent added (module docstring: Fx + E cos s,
    Fz + E sin s, My - r_c E).

    Parameters
    ----------
    load : sequence of 15 floats
        At the communication point: Fx0, Fz0 [N], My0 [N.m] (positive forward rolling),
        kz = -dFz/dz [N/m], cz = -dFz/dvz [N.s/m], dFx/dz [N/m], dFx/dvx, dFx/dvz
        [N.s/m], dFx/domega [N.s/rad], dFz/dvx [N.s/m], dFz/domega [N.s/rad], dMy/dz [N],
        dMy/dvx, dMy/dvz [N.s], dMy/domega [N.m.s/rad] (the contract's order).
    dz : float
        Wheel centre height now minus at the expansion point q0 [m].
    dvx, dvz : float
        Wheel centre velocity now minus at the expansion point [m/s].
    domega : float
        Wheel spin rate (forward rolling) now minus at the expansion point [rad/s].
    soil : sequence of SOIL_LAW_SIZE floats
        kz_unload [N/m], kz_yield [N/m], yield_dz [m] (<= 0): the soil's two-slope law
        (kz_unload 0: kz both ways); of the further values only the eleventh is read
        here, floor_dz [m] (<= 0).
    lowest : float
        The lowest dz the wheel has reached in the step so far [m], <= 0 (the caller
        keeps it: min(0, every dz before)).
    thrust : tuple or None
        The mobilisation's law at the expansion point (:func:`thrust_law`; None: the
        expansion alone).

    Returns
    -------
    fx : float
        Force x to apply now [N].
    fz : float
        Force z to apply now [N].
    my : float
        Moment to apply now [N.m], positive forward rolling.
    my_omega : float
        Slope of that moment in the spin rate [N.m.s/rad]: dMy/domega (with ``thrust``
        its local value), or 0 after lift-off.
    """
    (fx0, fz0, my0, kz, cz, fx_z, fx_vx, fx_vz, fx_w, fz_vx, fz_w,
     my_z, my_vx, my_vz, my_w) = load
    unload, yielding, reach = soil[0], soil[1], soil[2]
    if unload > 0.0:
        frontier = reach if reach < lowest else lowest
        at_yield = fz0 + unload * (soil[10] - reach)
        if dz <= frontier:
            spring = at_yield - yielding * (dz - reach)
        else:
            spring = at_yield - yielding * (frontier - reach) - unload * (dz - frontier)
    else:
        spring = fz0 - kz * dz
    fz = spring - cz * dvz + fz_vx * dvx + fz_w * domega
    if fz <= 0.0 <= fz0:
        return 0.0, 0.0, 0.0, 0.0
    fx = fx0 + fx_z * dz + fx_vx * dvx + fx_vz * dvz + fx_w * domega
    my = my0 + my_z * dz + my_vx * dvx + my_vz * dvz + my_w * domega
    if thrust is not None:
        (friction, rest, friction_gain, rest_gain, radius, cos_s, sin_s, v_min, ground,
         rolling, thrust0, rate0, ds_dv0, ds_drolling0) = thrust
        dground = cos_s * dvx + sin_s * dvz
        drolling = radius * domega
        now, rate, _, _, ds_drolling = mobilised_thrust(
            friction, rest, friction_gain, rest_gain, rolling + drolling, ground + dground,
            v_min)
        excess = now - thrust0 - rate0 * (ds_dv0 * dground + ds_drolling0 * drolling)
        fx += cos_s * excess
        fz += sin_s * excess
        my -= radius * excess
        my_w -= radius * radius * (rate * ds_drolling - rate0 * ds_drolling0)
    return fx, fz, my, my_w
