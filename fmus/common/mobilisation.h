/*
 * The slip and the thrust its contact mobilises, compiled: mobilisation.slip,
 * thrust_sign, janosi_mobilisation and mobilised_thrust (fmus/common/mobilisation.py,
 * shared by wheel_soil and the rovers), operation for operation, for the soil model's
 * compiled twin (wheel_soil/wheel_soil_core.c) and the rovers' compiled internal steps
 * (through rover_loads.h). One file, fmus/common/mobilisation.h, in each package through
 * a symlink. The physics and its sources are documented in the Python; this file adds
 * nothing to them.
 */
#ifndef MOBILISATION_H
#define MOBILISATION_H

#include <math.h>

/* mobilisation.slip: returns s, writes ds/dv_ground and ds/drolling */
static inline double slip(double rolling, double ground, double v_min, double* ds_dvt,
                          double* ds_drolling) {
    double difference = rolling - ground;
    if (fabs(rolling) >= fabs(ground)) {
        if (fabs(rolling) < v_min) {
            *ds_dvt = -1.0 / v_min;
            *ds_drolling = 1.0 / v_min;
            return difference / v_min;
        }
        *ds_dvt = -1.0 / rolling;
        *ds_drolling = ground / (rolling * rolling);
        return difference / rolling;
    }
    if (fabs(ground) < v_min) {
        *ds_dvt = -1.0 / v_min;
        *ds_drolling = 1.0 / v_min;
        return difference / v_min;
    }
    *ds_dvt = -rolling / (ground * ground);
    *ds_drolling = 1.0 / ground;
    return difference / ground;
}

/* mobilisation.thrust_sign */
static inline double thrust_sign(double rolling, double ground) {
    return copysign(1.0, rolling - ground);
}

/* mobilisation.janosi_mobilisation: returns j, writes dj/dx */
static inline double janosi(double x, double* dj_dx) {
    if (x < 0.001) {
        *dj_dx = 0.5 - x * (1.0 / 3.0 - x / 8.0);
        return x * (0.5 - x * (1.0 / 6.0 - x / 24.0));
    }
    double decay = expm1(-x);
    *dj_dx = -(x * (decay + 1.0) + decay) / (x * x);
    return 1.0 + decay / x;
}

/* mobilisation.mobilised_thrust: returns T, writes dT/ds, s, ds/dv and ds/drolling */
static inline double mobilised_thrust(double friction, double rest, double friction_gain,
                                      double rest_gain, double rolling, double ground,
                                      double v_min, double* rate, double* s, double* ds_dv,
                                      double* ds_drolling) {
    *s = slip(rolling, ground, v_min, ds_dv, ds_drolling);
    double size = fabs(*s);
    double dfast_dx, dslow_dx;
    double fast = janosi(size * friction_gain, &dfast_dx);
    double slow = janosi(size * rest_gain, &dslow_dx);
    double sign = thrust_sign(rolling, ground);
    *rate = friction * friction_gain * dfast_dx + rest * rest_gain * dslow_dx;
    return sign * (friction * fast + rest * slow);
}

#endif
