"""Wheel drive: a PI spin-rate controller with a torque limit, one per wheel, and the
outer PI loop on the vehicle speed that sets their reference (cascade control).

Each wheel has its own motor, mounted on the link that carries the wheel (rocker for
the front wheel, bogie for the middle and rear wheels); the motor torque acts on the
wheel and its reaction on that link.

Cascade control (K. J. Astrom, T. Hagglund, Advanced PID Control, ISA, 2006, the
section on cascade control): the inner loops hold each wheel's spin rate at a
reference; the outer loop (:class:`VehicleSpeedPI`) sets that reference from the error of the chassis forward
speed, so that the vehicle, not the rim, runs at the commanded speed whatever the slip.
The inner loops (about 100 rad/s) are much faster than the outer one (about 0.4 rad/s
with the default gains), the condition for tuning the two separately.

The speed loop of a geared lunar-rover drive is stiff compared with the wheel's spin
dynamics, and so is the soil moment, which depends steeply on the spin rate through
the slip. Integrated explicitly, either is unstable unless its rate times dt / J < 2
for the wheel's spin inertia J; both are therefore integrated implicitly (backward
Euler on the spin rate at the end of the step, :class:`WheelSpeedPI`), with the exact
spin equation of a wheel pinned at its centre of mass, J domega/dt = tau + M (the pin
transmits no moment).
"""
import math


def _check(name, value, unit, allow_zero):
    ok = math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} {value} {unit} is out of range: must be {bound}")


class WheelSpeedPI:
    """PI control of one wheel's spin rate with a symmetric torque limit, integrated
    together with the wheel's spin under the soil moment.

    Continuous law (Astrom & Murray, Feedback Systems, 2nd ed., ch. 11)::

        tau = clip(kp (omega_ref - omega) + I, -tau_max, tau_max),  dI/dt = ki (omega_ref - omega)

    The wheel hangs on a pin at its centre of mass, so its spin obeys exactly
    J domega/dt = tau + M(omega), M the soil moment. Over a step dt, M is linear in the
    spin rate with the slope D = dM/domega from the interface (the slip makes it steep:
    about -20 N.m.s/rad at the working point, -250 on an obstacle ramp, against
    J = 0.02 kg.m2). Backward Euler on the spin rate in both the proportional term and,
    for D < 0, the soil moment's slope, with M_n the moment at the start of the step::

        e     = omega_ref - omega_n
        I'    = I + ki e dt                                          (forward Euler)
        J'    = J - D dt  (J when D >= 0: a positive slope is applied explicitly; the
                            soil model gives one only through its small vane-strike term)
        tau   = (kp e - (kp dt / J') M_n + I') / (1 + kp dt / J'),  then clipped
        M     = M_n + D dt (tau + M_n) / J'                          (moment to apply)

    which is the spin equation (J - D dt)(omega_n+1 - omega_n)/dt = tau + M_n with
    tau = kp (omega_ref - omega_n+1) + I' (the "stable PD control" of Tan, Liu and Turk,
    IEEE CG&A 31(4), 2011, 34-44, extended by the load slope): unconditionally stable
    in kp and D, whereas explicitly it needs kp dt / J < 2 and |D| dt / J < 2 (a
    saturated motor loses the proportional term's stabilisation). Anti-windup by
    conditional integration: while the output saturates and the error drives it further
    into saturation, the integral keeps its value (Astrom & Murray, section 11.5). The
    integral stays inside [-tau_max, tau_max].

    Parameters
    ----------
    kp : float
        Proportional gain [N.m.s/rad], >= 0.
    ki : float
        Integral gain [N.m/rad], >= 0.
    torque_max : float
        Torque limit [N.m], > 0.
    inertia : float
        Spin inertia of the wheel [kg.m2], > 0.
    """

    __slots__ = ("kp", "ki", "torque_max", "inertia", "integral")

    def __init__(self, kp, ki, torque_max, inertia):
        _check("proportional gain", kp, "N.m.s/rad", allow_zero=True)
        _check("integral gain", ki, "N.m/rad", allow_zero=True)
        _check("motor torque limit", torque_max, "N.m", allow_zero=False)
        _check("wheel inertia", inertia, "kg.m2", allow_zero=False)
        self.kp = kp
        self.ki = ki
        self.torque_max = torque_max
        self.inertia = inertia
        self.integral = 0.0

    def step(self, omega_ref, omega, moment, slope, dt):
        """Drive torque and soil moment for the next step; updates the integral.

        Parameters
        ----------
        omega_ref : float
            Commanded spin rate [rad/s], positive forward rolling.
        omega : float
            Spin rate at the start of the step [rad/s], positive forward rolling.
        moment : float
            Soil moment on the wheel at the start of the step, M_n [N.m], positive
            forward rolling.
        slope : float
            Its slope in the spin rate, D = dM/domega [N.m.s/rad] (0: held).
        dt : float
            Step [s], > 0.

        Returns
        -------
        torque : float
            Drive torque on the wheel [N.m], positive forward rolling, |tau| <= tau_max.
        moment : float
            Soil moment to apply over the step [N.m] (M_n unless D < 0).
        """
        error = omega_ref - omega
        limit = self.torque_max
        integral = self.integral + self.ki * error * dt
        if integral > limit:
            integral = limit
        elif integral < -limit:
            integral = -limit
        damped = slope * dt if slope < 0.0 else 0.0
        inertia = self.inertia - damped
        a = self.kp * dt / inertia
        u = (self.kp * error - a * moment + integral) / (1.0 + a)
        if u > limit:
            if error > 0.0:
                integral = self.integral
            u = limit
        elif u < -limit:
            if error < 0.0:
                integral = self.integral
            u = -limit
        self.integral = integral
        return u, moment + damped * (u + moment) / inertia


class VehicleSpeedPI:
    """Outer loop of the cascade: PI on the chassis forward speed that sets the rim
    speed r omega_ref the wheel loops follow.

    Continuous law (Astrom & Murray, Feedback Systems, 2nd ed., ch. 11), with the
    command as feedforward::

        e = v_cmd - v,   u = clip(v_cmd + kp e + I, u_lo, u_hi),   dI/dt = ki e

    u is the commanded rim speed [m/s]; each wheel loop's reference is u / r. Without
    slip the feedforward alone gives the commanded speed; the integral supplies the
    extra rim speed the slip takes, u = v / (1 - s). Bounds (the anti-windup
    limit): u between 0 and v_cmd / (1 - s_max), i.e. the outer loop never reverses
    the wheels against the command and never asks for more than the slip s_max; for
    v_cmd = 0 it holds the wheels. While u is at a bound and the error drives it
    further, the integral keeps its value (conditional integration, Astrom & Murray
    section 11.5). Forward Euler on the integral; the loop is slow against the step.

    Parameters
    ----------
    kp : float
        Proportional gain [1] (rim speed per speed error), >= 0.
    ki : float
        Integral gain [1/s], >= 0.
    slip_max : float
        Largest slip the loop may command [1], in [0, 1).
    """

    __slots__ = ("kp", "ki", "slip_max", "integral")

    def __init__(self, kp, ki, slip_max):
        _check("speed loop proportional gain", kp, "", allow_zero=True)
        _check("speed loop integral gain", ki, "1/s", allow_zero=True)
        if not (math.isfinite(slip_max) and 0.0 <= slip_max < 1.0):
            raise ValueError(f"speed loop slip limit {slip_max} is out of range: "
                             "must be in [0, 1)")
        self.kp = kp
        self.ki = ki
        self.slip_max = slip_max
        self.integral = 0.0

    def rim_speed(self, v_cmd, v, dt):
        """Commanded rim speed for the next step; updates the integral.

        Parameters
        ----------
        v_cmd : float
            Commanded vehicle speed [m/s].
        v : float
            Measured vehicle (chassis) forward speed [m/s].
        dt : float
            Step [s], > 0.

        Returns
        -------
        float
            Rim speed reference r omega_ref [m/s], between 0 and v_cmd / (1 - slip_max).
        """
        error = v_cmd - v
        reach = v_cmd / (1.0 - self.slip_max)
        low, high = (0.0, reach) if reach >= 0.0 else (reach, 0.0)
        integral = self.integral + self.ki * error * dt
        u = v_cmd + self.kp * error + integral
        if u > high:
            if error > 0.0:
                integral = self.integral
            u = high
        elif u < low:
            if error < 0.0:
                integral = self.integral
            u = low
        self.integral = integral
        return u
