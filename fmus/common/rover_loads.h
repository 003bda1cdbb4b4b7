/*
 * The rovers' wheel load inside a communication step, their internal steps and their
 * drive, compiled: wheel_load.thrust_law, linearized_wheel_load, stable_internal_step and
 * substep_count, drive.WheelSpeedPI.step and VehicleSpeedPI.rim_speed (fmus/common, shared by
 * rover_planar and rover_spatial), operation for operation, for the compiled internal
 * steps of both rovers (rover_planar/rover_substeps.c, rover_spatial/spatial_substeps.c;
 * one file, fmus/common/rover_loads.h, in each package through a symlink). The physics
 * and its sources are documented in the Python; this file adds nothing to them.
 */
#ifndef ROVER_LOADS_H
#define ROVER_LOADS_H

#include <math.h>
#include <stddef.h>

#include "mobilisation.h"

/* the contract's load values per wheel (wheel_load.LOAD_SIZE), the soil's law after the
 * expansion point (wheel_load.SOIL_LAW_SIZE) and wheel_load.thrust_law's values */
enum { LOAD_SIZE = 15, SOIL_LAW_SIZE = 11, THRUST_LAW_SIZE = 14 };

/* wheel_load.thrust_law: writes law (THRUST_LAW_SIZE values); returns 0 for None */
static int thrust_law(const double* soil, double vx0, double vz0, double omega0,
                      double* law) {
    double friction = soil[3], peak = soil[4], radius = soil[7], slope = soil[8];
    if (friction == 0.0 && peak == 0.0) return 0;
    double rest = peak - friction;
    double cos_s = cos(slope), sin_s = sin(slope);
    double ground = vx0 * cos_s + vz0 * sin_s;
    double rolling = radius * omega0;
    double rate, s, ds_dv, ds_drolling;
    double thrust = mobilised_thrust(friction, rest, soil[5], soil[6], rolling, ground,
                                     soil[9], &rate, &s, &ds_dv, &ds_drolling);
    law[0] = friction; law[1] = rest; law[2] = soil[5]; law[3] = soil[6];
    law[4] = radius; law[5] = cos_s; law[6] = sin_s; law[7] = soil[9];
    law[8] = ground; law[9] = rolling; law[10] = thrust; law[11] = rate;
    law[12] = ds_dv; law[13] = ds_drolling;
    return 1;
}

/* wheel_load.linearized_wheel_load (thrust: thrust_law's values, NULL for None); returns
 * my_omega, writes fx, fz, my */
static double wheel_load(const double* L, double dz, double dvx, double dvz, double domega,
                         const double* soil, double lowest, const double* thrust,
                         double* fx, double* fz, double* my) {
    double unload = soil[0], yielding = soil[1], reach = soil[2];
    double spring;
    if (unload > 0.0) {
        double frontier = reach < lowest ? reach : lowest;
        double at_yield = L[1] + unload * (soil[10] - reach);
        if (dz <= frontier)
            spring = at_yield - yielding * (dz - reach);
        else
            spring = at_yield - yielding * (frontier - reach) - unload * (dz - frontier);
    } else {
        spring = L[1] - L[3] * dz;
    }
    double f = spring - L[4] * dvz + L[9] * dvx + L[10] * domega;
    if (f <= 0.0 && 0.0 <= L[1]) {
        *fx = 0.0; *fz = 0.0; *my = 0.0;
        return 0.0;
    }
    double x = L[0] + L[5] * dz + L[6] * dvx + L[7] * dvz + L[8] * domega;
    double m = L[2] + L[11] * dz + L[12] * dvx + L[13] * dvz + L[14] * domega;
    double slope = L[14];
    if (thrust != NULL) {
        const double* T = thrust;
        double dground = T[5] * dvx + T[6] * dvz;
        double drolling = T[4] * domega;
        double rate, s, ds_dv, ds_drolling;
        double now = mobilised_thrust(T[0], T[1], T[2], T[3], T[9] + drolling,
                                      T[8] + dground, T[7], &rate, &s, &ds_dv,
                                      &ds_drolling);
        double excess = now - T[10] - T[11] * (T[12] * dground + T[13] * drolling);
        x += T[5] * excess;
        f += T[6] * excess;
        m -= T[4] * excess;
        slope -= T[4] * T[4] * (rate * ds_drolling - T[11] * T[13]);
    }
    *fx = x;
    *fz = f;
    *my = m;
    return slope;
}

/* The gains of drive.WheelSpeedPI. */
typedef struct { double kp, ki, torque_max, inertia; } MotorGains;

/* drive.WheelSpeedPI.step; returns the torque, updates *integral and *moment */
static double motor(const MotorGains* c, double* integral_state, double omega_ref,
                    double omega, double* moment, double slope, double dt) {
    double error = omega_ref - omega;
    double limit = c->torque_max;
    double integral = *integral_state + c->ki * error * dt;
    if (integral > limit) integral = limit;
    else if (integral < -limit) integral = -limit;
    double damped = slope < 0.0 ? slope * dt : 0.0;
    double inertia = c->inertia - damped;
    double a = c->kp * dt / inertia;
    double u = (c->kp * error - a * *moment + integral) / (1.0 + a);
    if (u > limit) {
        if (error > 0.0) integral = *integral_state;
        u = limit;
    } else if (u < -limit) {
        if (error < 0.0) integral = *integral_state;
        u = -limit;
    }
    *integral_state = integral;
    *moment = *moment + damped * (u + *moment) / inertia;
    return u;
}

/* wheel_load.stable_internal_step over ``wheels`` wheels of ``stride`` load values */
static double stable_internal_step(const double* loads, int wheels, int stride,
                                   double wheel_mass, double min_step) {
    double largest = 0.0;
    for (int i = 0; i < wheels; ++i) {
        const double* L = loads + stride * i;
        double cz = L[4], fx_vx = L[6], fx_vz = L[7], fz_vx = L[9];
        double norm = sqrt(fx_vx * fx_vx + fx_vz * fx_vz + fz_vx * fz_vx + cz * cz);
        if (norm > largest) largest = norm;
    }
    if (largest == 0.0) return INFINITY;
    double step = wheel_mass / largest;
    return step > min_step ? step : min_step;
}

/* wheel_load.substep_count (Python's round: half to even, as nearbyint) */
static long substep_count(double h, double dt_max) {
    double ratio = h / dt_max;
    double nearest = nearbyint(ratio);
    if (nearest >= 1.0 && fabs(ratio - nearest) <= 1e-9 * nearest) return (long)nearest;
    double up = ceil(ratio);
    return up < 1.0 ? 1 : (long)up;
}

/* drive.VehicleSpeedPI.rim_speed; updates *integral_state */
static double rim_speed(double kp, double ki, double slip_max, double* integral_state,
                        double v_cmd, double v, double dt) {
    double error = v_cmd - v;
    double reach = v_cmd / (1.0 - slip_max);
    double low = reach >= 0.0 ? 0.0 : reach, high = reach >= 0.0 ? reach : 0.0;
    double integral = *integral_state + ki * error * dt;
    double u = v_cmd + kp * error + integral;
    if (u > high) {
        if (error > 0.0) integral = *integral_state;
        u = high;
    } else if (u < low) {
        if (error < 0.0) integral = *integral_state;
        u = low;
    }
    *integral_state = integral;
    return u;
}

/* The centroid's acceleration over an internal step, from its vertical velocity before
 * (*vc, then updated) and after (vc_new), into the signed peak of largest magnitude
 * (the Python loops' "if not abs(accel) <= abs(peak): peak = accel"); returns the peak. */
static double internal_peak(double* vc, double vc_new, double peak, double dt) {
    double accel = (vc_new - *vc) / dt;
    *vc = vc_new;
    return !(fabs(accel) <= fabs(peak)) ? accel : peak;
}

#endif
