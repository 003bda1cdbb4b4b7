/*
 * The rovers' wheel load inside a communication step and their wheel motors, compiled:
 * wheel_load.linearized_wheel_load and drive.WheelSpeedPI.step (fmus/common, shared by
 * rover_planar and rover_spatial), operation for operation, for the compiled internal
 * steps of both rovers (rover_planar/rover_substeps.c, rover_spatial/spatial_substeps.c;
 * one file, fmus/common/rover_loads.h, in each package through a symlink). The physics
 * and its sources are documented in the Python; this file adds nothing to them.
 */
#ifndef ROVER_LOADS_H
#define ROVER_LOADS_H

/* the contract's load values per wheel (wheel_load.LOAD_SIZE) */
enum { LOAD_SIZE = 15 };

/* wheel_load.linearized_wheel_load; returns my_omega, writes fx, fz, my */
static double wheel_load(const double* L, double dz, double dvx, double dvz, double domega,
                         const double* soil, double lowest, double* fx, double* fz,
                         double* my) {
    double unload = soil[0], yielding = soil[1], reach = soil[2];
    double spring;
    if (unload > 0.0) {
        double frontier = reach < lowest ? reach : lowest;
        double at_yield = L[1] - unload * reach;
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
    *fx = L[0] + L[5] * dz + L[6] * dvx + L[7] * dvz + L[8] * domega;
    *fz = f;
    *my = L[2] + L[11] * dz + L[12] * dvx + L[13] * dvz + L[14] * domega;
    return L[14];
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

#endif
