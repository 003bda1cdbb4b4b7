/*
 * The internal steps of one RoverPlanar communication step, compiled.
 *
 * The same loop as rover_planar.multibody.PlanarRover._python_substeps, operation for
 * operation and in the same order, so that the two give bit-identical results (tested:
 * tests/test_rover_planar_native.py). The physics and its sources are documented there
 * and in rover_planar.wheel_load.linearized_wheel_load (the contract's first-order
 * expansion of the wheel load) and rover_planar.drive.WheelSpeedPI.step (the PI motor
 * integrated implicitly with the wheel's spin under the soil moment); this file adds
 * nothing to them. Build: cosim/build.py, with -ffp-contract=off so that no multiply-add
 * is fused (Python rounds every product).
 *
 * Chipmunk is called through the function pointers pymunk's cffi module exports
 * (ffi.addressof(lib, name)), so this library links against nothing: it runs the very
 * Chipmunk build pymunk loaded.
 */
#include <math.h>

typedef struct { double x, y; } Vect;
typedef struct cpSpace cpSpace;
typedef struct cpBody cpBody;

/* Mirrors rover_planar.rover_native.Core (ctypes). Bodies: chassis, rocker, bogie,
 * wheel 1, wheel 2, wheel 3. */
typedef struct {
    void (*space_step)(cpSpace*, double);
    Vect (*get_position)(cpBody*);
    Vect (*get_velocity)(cpBody*);
    double (*get_angle)(cpBody*);
    double (*get_spin)(cpBody*);
    void (*set_force)(cpBody*, Vect);
    void (*set_torque)(cpBody*, double);
    cpSpace* space;
    cpBody* body[6];
    double kp, ki, torque_max, inertia;   /* the wheel motors' WheelSpeedPI */
    /* the pin joints: body a, body b, anchor on a (x, z), anchor on b (x, z) */
    long joint_body[5][2];
    double joint_anchor[5][4];
} Core;

/* per wheel: the 15 load values, then the expansion point z0, vx0, vz0, omega0 */
enum { LOAD_SIZE = 15, STATION_SIZE = 19 };

/* rover_planar.wheel_load.linearized_wheel_load; returns my_omega, writes fx, fz, my */
static double wheel_load(const double* L, double dz, double dvx, double dvz, double domega,
                         double* fx, double* fz, double* my) {
    double f = L[1] - L[3] * dz - L[4] * dvz + L[9] * dvx + L[10] * domega;
    if (f <= 0.0 && 0.0 <= L[1]) {
        *fx = 0.0; *fz = 0.0; *my = 0.0;
        return 0.0;
    }
    *fx = L[0] + L[5] * dz + L[6] * dvx + L[7] * dvz + L[8] * domega;
    *fz = f;
    *my = L[2] + L[11] * dz + L[12] * dvx + L[13] * dvz + L[14] * domega;
    return L[14];
}

/* rover_planar.drive.WheelSpeedPI.step; returns the torque, updates *integral and *moment */
static double motor(const Core* c, double* integral_state, double omega_ref, double omega,
                    double* moment, double slope, double dt) {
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

/* rover_planar.multibody.PlanarRover.bound_figures: the largest body speed, the largest
 * spin rate and the largest pin-joint gap of the state s (6 values per body) */
static void bound_figures(const Core* c, const double* s, double* figures) {
    double speed = 0.0, spin = 0.0, gap = 0.0;
    for (int k = 0; k < 6; ++k) {
        double v = hypot(s[6 * k + 2], s[6 * k + 3]), w = fabs(s[6 * k + 5]);
        if (v > speed) speed = v;
        if (w > spin) spin = w;
    }
    for (int j = 0; j < 5; ++j) {
        const double* pa = s + 6 * c->joint_body[j][0];
        const double* pb = s + 6 * c->joint_body[j][1];
        const double* q = c->joint_anchor[j];
        double ca = cos(pa[4]), sa = sin(pa[4]), cb = cos(pb[4]), sb = sin(pb[4]);
        double d = hypot(pa[0] + ca * q[0] - sa * q[1] - pb[0] - cb * q[2] + sb * q[3],
                         pa[1] + sa * q[0] + ca * q[1] - pb[1] - sb * q[2] - cb * q[3]);
        if (d > gap) gap = d;
    }
    figures[0] = speed;
    figures[1] = spin;
    figures[2] = gap;
}

/*
 * n internal steps of dt under the 3 x 19 load values (wheel order front, middle, rear):
 * the 15 load values and the expansion point (z0, vx0, vz0, omega0) of each wheel.
 * integral[3]: the motors' integrals, updated. out[0..5]: chassis vz at the start and at
 * the end, the signed internal-step acceleration of largest magnitude, and the sums of
 * the three drive torques; out[6 + 6 k ...]: x, y, vx, vy, angle, spin of body k after
 * the step (pymunk axes and signs); out[42..44]: bound_figures of that state.
 */
void rover_substeps(const Core* c, const double* loads, double* integral, double omega_ref,
                    double dt, long n, double* out) {
    cpBody* chassis = c->body[0];
    cpBody* carrier[2] = {c->body[1], c->body[2]};
    static const int slot[3] = {0, 1, 1};
    double z0[3], vx0[3], vz0[3], spin0[3];
    for (int i = 0; i < 3; ++i) {
        const double* origin = loads + STATION_SIZE * i + LOAD_SIZE;
        z0[i] = origin[0];
        vx0[i] = origin[1];
        vz0[i] = origin[2];
        spin0[i] = -origin[3];
    }
    double vc_start = c->get_velocity(chassis).y, vc = vc_start;
    double peak = 0.0, sum[3] = {0.0, 0.0, 0.0};
    for (long step = 0; step < n; ++step) {
        double link_spin[2] = {c->get_spin(carrier[0]), c->get_spin(carrier[1])};
        double tau[3];
        for (int i = 0; i < 3; ++i) {
            cpBody* w = c->body[3 + i];
            Vect v = c->get_velocity(w);
            double spin = c->get_spin(w);
            double fx, fz, my;
            double slope = wheel_load(loads + STATION_SIZE * i,
                                      c->get_position(w).y + v.y * dt - z0[i],
                                      v.x - vx0[i], v.y - vz0[i], spin0[i] - spin,
                                      &fx, &fz, &my);
            tau[i] = motor(c, &integral[i], omega_ref, link_spin[slot[i]] - spin, &my,
                           slope, dt);
            Vect force = {fx, fz};
            c->set_force(w, force);
            c->set_torque(w, -(my + tau[i]));
        }
        c->set_torque(carrier[0], tau[0]);
        c->set_torque(carrier[1], tau[1] + tau[2]);
        for (int i = 0; i < 3; ++i) sum[i] += tau[i];
        c->space_step(c->space, dt);
        double vc_new = c->get_velocity(chassis).y;
        double accel = (vc_new - vc) / dt;
        if (!(fabs(accel) <= fabs(peak))) peak = accel;
        vc = vc_new;
    }
    out[0] = vc_start;
    out[1] = vc;
    out[2] = peak;
    for (int i = 0; i < 3; ++i) out[3 + i] = sum[i];
    for (int k = 0; k < 6; ++k) {
        Vect p = c->get_position(c->body[k]), v = c->get_velocity(c->body[k]);
        double* s = out + 6 + 6 * k;
        s[0] = p.x; s[1] = p.y; s[2] = v.x; s[3] = v.y;
        s[4] = c->get_angle(c->body[k]);
        s[5] = c->get_spin(c->body[k]);
    }
    bound_figures(c, out + 6, out + 42);
}
