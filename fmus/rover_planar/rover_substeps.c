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

#include "rover_loads.h"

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
    MotorGains gains;                     /* the wheel motors' WheelSpeedPI */
    /* the pin joints: body a, body b, anchor on a (x, z), anchor on b (x, z) */
    long joint_body[5][2];
    double joint_anchor[5][4];
} Core;

/* per wheel: the 15 load values, then the expansion point z0, vx0, vz0, omega0, then
 * the soil's law (SOIL_LAW_SIZE: the two-slope law kz_unload, kz_yield, yield_dz, then
 * the mobilisation's) */
enum { STATION_SIZE = LOAD_SIZE + 4 + SOIL_LAW_SIZE };
enum { MOUNTS = 4 }; /* rover_planar.mounts.MOUNTS */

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
 * n internal steps of dt under the 3 x STATION_SIZE load values (wheel order front,
 * middle, rear): the 15 load values, the expansion point (z0, vx0, vz0, omega0) and the
 * soil's law of each wheel.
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
    double lowest[3] = {0.0, 0.0, 0.0};  /* per wheel, the lowest dz reached in the step */
    double law[3][THRUST_LAW_SIZE];      /* per wheel, thrust_law's values */
    const double* thrust[3];
    for (int i = 0; i < 3; ++i) {
        const double* origin = loads + STATION_SIZE * i + LOAD_SIZE;
        z0[i] = origin[0];
        vx0[i] = origin[1];
        vz0[i] = origin[2];
        spin0[i] = -origin[3];
        thrust[i] = thrust_law(origin + 4, origin[1], origin[2], origin[3], law[i])
                    ? law[i] : NULL;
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
            double dz = c->get_position(w).y + v.y * dt - z0[i];
            double slope = wheel_load(loads + STATION_SIZE * i, dz,
                                      v.x - vx0[i], v.y - vz0[i], spin0[i] - spin,
                                      loads + STATION_SIZE * i + LOAD_SIZE + 4,
                                      lowest[i], thrust[i], &fx, &fz, &my);
            if (dz < lowest[i]) lowest[i] = dz;
            tau[i] = motor(&c->gains, &integral[i], omega_ref, link_spin[slot[i]] - spin, &my,
                           slope, dt);
            Vect force = {fx, fz};
            c->set_force(w, force);
            c->set_torque(w, -(my + tau[i]));
        }
        c->set_torque(carrier[0], tau[0]);
        c->set_torque(carrier[1], tau[1] + tau[2]);
        for (int i = 0; i < 3; ++i) sum[i] += tau[i];
        c->space_step(c->space, dt);
        peak = internal_peak(&vc, c->get_velocity(chassis).y, peak, dt);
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

/*
 * RoverPlanar's compiled step (fmus/common/status_shim.c, "Compiled step"): one
 * communication step of RoverPlanar.step, operation for operation as
 * rover_planar.multibody.PlanarRover.advance does it (stable_step, substep_count, the
 * vehicle speed loop VehicleSpeedPI.rim_speed, the internal steps above, the summary),
 * then RoverPlanar._publish's outputs. The rover's state between steps (the motors' and
 * the speed loop's integrals, the bodies' state after the last step) lives in RoverStep,
 * which the Python model reads before it next runs and writes after each step it runs
 * itself (PlanarRover.pull_compiled, push_compiled).
 *
 * Declined (1, nothing changed), for the Python step to do it and report: a step longer
 * than h_max, and a step whose state leaves the bounds of PlanarRover._check_bounds (the
 * same tests; a blow-up): the Chipmunk state is then put back as it was before the step
 * (bodies as PlanarRover.set_state sets them, the joints' accumulated impulses and the
 * space's last step), so that the Python step starts from the same state and finds the
 * same blow-up, with its message.
 */
typedef struct {
    const Core* core;
    void (*set_angle)(cpBody*, double);
    void (*set_position)(cpBody*, Vect);
    void (*set_velocity)(cpBody*, Vect);
    void (*set_spin)(cpBody*, double);
    double* pin_impulse[5]; /* cpPivotJoint.jAcc (2 doubles each) */
    double* gear_impulse;   /* cpGearJoint.jAcc */
    double* space_dt;       /* cpSpace.curr_dt */
    double h_max, dt_max, min_step, wheel_mass, radius;
    double speed_limit, accel_limit, gap_limit;
    long speed_loop;        /* 1: the vehicle speed loop runs (speed_control.mode 1) */
    double loop_kp, loop_ki, loop_slip_max;
    double loop_integral;   /* the state: the speed loop's integral, */
    double integral[3];     /* the motors' integrals, */
    double state[36];       /* the bodies' (x, z, vx, vz, angle, spin) after the last step */
    double mount[2 * MOUNTS]; /* the mount points (x, z) in the chassis frame [m] */
    int* space_iterations;  /* cpSpace.iterations */
    double short_step;      /* multibody.SHORT_STEP */
    long iterations, short_iterations; /* solver.iterations, multibody.SHORT_STEP_ITERATIONS */
} RoverStep;

enum { ROVER_OUTPUTS = 32 + 2 * MOUNTS };

/* rover_planar.mounts.point_velocity: world (vx, vz) of the point (xb, zb) of a body */
static void point_velocity(const double* body, double xb, double zb, double* vx, double* vz) {
    double c = cos(body[4]), s = sin(body[4]);
    double rx = xb * c - zb * s;
    double rz = xb * s + zb * c;
    *vx = body[2] - body[5] * rz;
    *vz = body[3] + body[5] * rx;
}

/* What a step changes in Chipmunk: the bodies, the joints' impulses, the space's step. */
typedef struct {
    double body[6][6]; /* x, z, vx, vz, angle, spin */
    double pin[5][2], gear, dt;
} Snapshot;

static void take(const RoverStep* r, Snapshot* s) {
    const Core* c = r->core;
    for (int k = 0; k < 6; ++k) {
        Vect p = c->get_position(c->body[k]), v = c->get_velocity(c->body[k]);
        double* b = s->body[k];
        b[0] = p.x; b[1] = p.y; b[2] = v.x; b[3] = v.y;
        b[4] = c->get_angle(c->body[k]);
        b[5] = c->get_spin(c->body[k]);
    }
    for (int j = 0; j < 5; ++j) {
        s->pin[j][0] = r->pin_impulse[j][0];
        s->pin[j][1] = r->pin_impulse[j][1];
    }
    s->gear = *r->gear_impulse;
    s->dt = *r->space_dt;
}

/* Back to the snapshot, in the order of PlanarRover.set_state. */
static void put_back(const RoverStep* r, const Snapshot* s) {
    const Core* c = r->core;
    for (int k = 0; k < 6; ++k) {
        const double* b = s->body[k];
        Vect p = {b[0], b[1]}, v = {b[2], b[3]};
        r->set_angle(c->body[k], b[4]);
        r->set_position(c->body[k], p);
        r->set_velocity(c->body[k], v);
        r->set_spin(c->body[k], b[5]);
    }
    for (int j = 0; j < 5; ++j) {
        r->pin_impulse[j][0] = s->pin[j][0];
        r->pin_impulse[j][1] = s->pin[j][1];
    }
    *r->gear_impulse = s->gear;
    *r->space_dt = s->dt;
}

/* rover_planar.multibody.PlanarRover._check_bounds' tests: 1 when they all pass (the
 * state's sum as Python's sum of floats, in order) */
static int within_bounds(const RoverStep* r, const double* sub, double az_mean) {
    double total = 0.0;
    for (int k = 0; k < 36; ++k) total += sub[6 + k];
    double spin_limit = r->speed_limit / r->radius;
    return isfinite(total) && sub[42] <= r->speed_limit && sub[43] <= spin_limit &&
           fabs(sub[2]) <= r->accel_limit && isfinite(az_mean) && sub[44] <= r->gap_limit;
}

/*
 * in: speed_command, then the 3 x STATION_SIZE load values (the FMU's inputs in their order);
 * out: the 32 + 2 MOUNTS outputs in the order of RoverPlanar._published (per wheel query
 * x, x, z, vx, vz, omega, angle, motor torque; then chassis x, z, vx, pitch, az, az_peak,
 * rocker and bogie angles; then each mount point's ax, az).
 */
int rover_step(RoverStep* r, const double* in, double* out, double h) {
    const double tiny_step = 1e-9;  /* multibody.TINY_STEP: the Python step keeps all */
    if (h > r->h_max || !(h >= tiny_step)) return 1;
    const double* loads = in + 1;
    double stable = stable_internal_step(loads, 3, STATION_SIZE, r->wheel_mass, r->min_step);
    double dt_max = stable < r->dt_max ? stable : r->dt_max; /* Python's min(dt_max, stable) */
    if (!isfinite(h / dt_max)) return 1;
    long n = substep_count(h, dt_max);
    double dt = h / (double)n;
    Snapshot before;
    take(r, &before);
    /* multibody.solver_iterations */
    *r->space_iterations = (int)(h >= r->short_step || r->iterations >= r->short_iterations
                                 ? r->iterations : r->short_iterations);
    /* the step's start: the state, or after PlanarRover._settle_joints the bodies then */
    double start[36];
    for (int k = 0; k < 36; ++k) start[k] = r->state[k];
    if (h < r->short_step) {
        const double settle_step = 1e-12;  /* multibody.SETTLE_STEP */
        Snapshot settled;
        r->core->space_step(r->core->space, settle_step);
        take(r, &settled);
        for (int k = 0; k < 6; ++k)
            for (int j = 0; j < 6; ++j) start[6 * k + j] = settled.body[k][j];
    }
    if (*r->space_dt < dt) *r->space_dt = dt;   /* PlanarRover._hold_warm_start */
    double loop_integral = r->loop_integral;
    double omega_ref = r->speed_loop
        ? rim_speed(r->loop_kp, r->loop_ki, r->loop_slip_max, &loop_integral, in[0],
                    start[2], h) / r->radius
        : in[0] / r->radius;
    double integral[3] = {r->integral[0], r->integral[1], r->integral[2]};
    double sub[45];
    rover_substeps(r->core, loads, integral, omega_ref, dt, n, sub);
    double az_mean = (sub[1] - sub[0]) / h;
    if (!within_bounds(r, sub, az_mean)) {
        put_back(r, &before);
        return 1;
    }
    const double* s = sub + 6;
    /* rover_planar.mounts.mount_accelerations: from the chassis before and after */
    for (int j = 0; j < MOUNTS; ++j) {
        double vx0, vz0, vx1, vz1;
        point_velocity(start, r->mount[2 * j], r->mount[2 * j + 1], &vx0, &vz0);
        point_velocity(s, r->mount[2 * j], r->mount[2 * j + 1], &vx1, &vz1);
        out[32 + 2 * j] = (vx1 - vx0) / h;
        out[33 + 2 * j] = (vz1 - vz0) / h;
    }
    for (int k = 0; k < 36; ++k) r->state[k] = s[k];
    for (int i = 0; i < 3; ++i) r->integral[i] = integral[i];
    r->loop_integral = loop_integral;
    for (int i = 0; i < 3; ++i) {
        const double* w = s + 6 * (3 + i);
        double* o = out + 8 * i;
        o[0] = w[0]; o[1] = w[0]; o[2] = w[1]; o[3] = w[2]; o[4] = w[3];
        o[5] = -w[5]; o[6] = -w[4];
        o[7] = sub[3 + i] / (double)n;
    }
    double* chassis = out + 24;
    chassis[0] = s[0]; chassis[1] = s[1]; chassis[2] = s[2]; chassis[3] = s[4];
    chassis[4] = az_mean; chassis[5] = sub[2];
    chassis[6] = s[10] - s[4];
    chassis[7] = s[16] - s[10];
    return 0;
}
