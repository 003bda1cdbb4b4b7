/*
 * The internal steps of one RoverSpatial communication step, compiled.
 *
 * The same loop as rover_spatial.spatial_multibody.SpatialRover._python_substeps,
 * operation for operation and in the same order, so that the two give bit-identical
 * results (tested: tests/test_rover_spatial.py). The physics and its sources are
 * documented there, in wheel_load.linearized_wheel_load and drive.WheelSpeedPI.step
 * (rover_loads.h); this file adds nothing to them. Build: cosim/build.py, with
 * -ffp-contract=off so that no multiply-add is fused (Python rounds every product).
 *
 * MuJoCo is called through function pointers of the libmujoco the mujoco package loaded
 * (ctypes), and mjData's arrays are reached through pointers to them (the numpy views of
 * the Python bindings), so this library links against nothing and needs no MuJoCo
 * header: it runs the very MuJoCo build and model the Python runs.
 */
#include <math.h>

#include "rover_loads.h"

enum { WHEELS = 6, PLANAR_VALUES = LOAD_SIZE + 4 + SOIL_LAW_SIZE,
       LOAD_VALUES = PLANAR_VALUES + 6, MOUNTS = 4 };

/* Mirrors rover_spatial.spatial_multibody.NativeCore (ctypes). */
typedef struct {
    void (*step1)(const void* model, void* data);
    void (*step2)(const void* model, void* data);
    void (*object_velocity)(const void* model, const void* data, int type, int id,
                            double* res, int local);
    const void* model;
    void* data;
    int body_type;          /* mjOBJ_BODY */
    const double* xpos;     /* mjData.xpos, 3 per body */
    const double* xmat;     /* mjData.xmat, 9 per body */
    const double* qvel;     /* mjData.qvel */
    double* xfrc;           /* mjData.xfrc_applied, 6 per body */
    double* qfrc;           /* mjData.qfrc_applied */
    long wheel[WHEELS];     /* the wheels' body ids */
    long dof[WHEELS];       /* their hinges' dof addresses */
    MotorGains gains;
} NativeCore;

/* mujoco.mj_getState / mj_setState, mj_kinematics, mj_comPos, mj_comVel */
typedef void (*state_fn)(const void* model, void* data, double* state, int spec);
typedef void (*stage_fn)(const void* model, void* data);

/* Mirrors rover_spatial.spatial_native.StepContext (ctypes): what the whole compiled step
 * needs beyond the internal steps' NativeCore. */
typedef struct {
    const NativeCore* core;
    state_fn get_state, set_state;
    stage_fn kinematics, com_pos, com_vel;
    int state_spec;          /* mjSTATE_INTEGRATION */
    double* snapshot;        /* mj_stateSize(mjSTATE_INTEGRATION) doubles */
    double* timestep;        /* &mjModel.opt.timestep */
    const double* qpos;      /* mjData.qpos */
    const double* subtree_com;
    long nq, nv;
    long chassis;            /* the chassis' body id */
    long carrier[WHEELS];    /* each wheel's carrier body id */
    long wheel_qpos[WHEELS]; /* its hinge's qpos address */
    long rocker_qpos[2];     /* the rockers' (left, right) */
    double h_max, dt_max, min_step, wheel_mass, radius, speed_limit;
    double heading_gain, track;
    double mount[3 * MOUNTS];  /* the mount points, (x, y, z) in the chassis frame */
    long speed_loop;         /* 1: the speed loop sets the rim speed */
    double loop_kp, loop_ki, loop_slip_max;
    double loop_integral;    /* the state of the compiled step: the loops' integrals */
    double integral[WHEELS];
} StepContext;

/* spatial_multibody.wheel_frame of wheel body w: its axle a (the body's y axis in world
 * axes), forward f = a x z / |a x z| and lateral l = z x f (their x and y; both
 * horizontal) */
static void wheel_frame(const NativeCore* c, long w, double* a, double* f, double* l) {
    a[0] = c->xmat[9 * w + 1];
    a[1] = c->xmat[9 * w + 4];
    a[2] = c->xmat[9 * w + 7];
    double norm = sqrt(a[0] * a[0] + a[1] * a[1]);
    f[0] = a[1] / norm;
    f[1] = -a[0] / norm;
    l[0] = -f[1];
    l[1] = f[0];
}

/*
 * n internal steps of dt: loads (WHEELS x LOAD_VALUES: the contract's 15, z0, vx0, vz0,
 * omega0, the soil's law, then Fy, dFy/dz, dFy/dvx, dFy/dvz, dFy/dvy, vy0),
 * omega_ref (per wheel), integral (per wheel, updated). out: chassis vz at the start and
 * the end, the signed peak internal-step acceleration, the sums of the six drive torques.
 */
void spatial_substeps(const NativeCore* c, const double* loads, const double* omega_ref,
                      double* integral, double dt, long n, double* out) {
    double lowest[WHEELS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double sums[WHEELS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double velocity[6];
    double law[WHEELS][THRUST_LAW_SIZE];  /* per wheel, thrust_law's values */
    const double* thrust[WHEELS];
    for (int k = 0; k < WHEELS; ++k) {
        const double* origin = loads + LOAD_VALUES * k + LOAD_SIZE;
        thrust[k] = thrust_law(origin + 4, origin[1], origin[2], origin[3], law[k])
                    ? law[k] : NULL;
    }
    double vc_start = c->qvel[2], vc = vc_start, peak = 0.0;
    for (long step = 0; step < n; ++step) {
        c->step1(c->model, c->data);
        for (int k = 0; k < WHEELS; ++k) {
            const double* load = loads + LOAD_VALUES * k;
            const double* origin = load + LOAD_SIZE;
            const double* soil = origin + 4;
            const double* lateral = load + PLANAR_VALUES;
            long w = c->wheel[k];
            c->object_velocity(c->model, c->data, c->body_type, (int)w, velocity, 0);
            double a[3], f[2], l[2];
            wheel_frame(c, w, a, f, l);
            double spin = velocity[0] * a[0] + velocity[1] * a[1] + velocity[2] * a[2];
            double vx = velocity[3] * f[0] + velocity[4] * f[1];
            double vy = velocity[3] * l[0] + velocity[4] * l[1];
            double vz = velocity[5];
            double dz = c->xpos[3 * w + 2] - origin[0];
            double fx, fz, my;
            double slope = wheel_load(load, dz, vx - origin[1], vz - origin[2],
                                      spin - origin[3], soil, lowest[k], thrust[k], &fx,
                                      &fz, &my);
            double fy = 0.0;
            if (!(fx == 0.0 && fz == 0.0 && my == 0.0 && slope == 0.0))
                fy = lateral[0] + lateral[1] * dz + lateral[2] * (vx - origin[1])
                     + lateral[3] * (vz - origin[2]) + lateral[4] * (vy - lateral[5]);
            if (dz < lowest[k]) lowest[k] = dz;
            double tau = motor(&c->gains, &integral[k], omega_ref[k], c->qvel[c->dof[k]], &my,
                               slope, dt);
            double* xfrc = c->xfrc + 6 * w;
            xfrc[0] = fx * f[0] + fy * l[0];
            xfrc[1] = fx * f[1] + fy * l[1];
            xfrc[2] = fz;
            xfrc[3] = my * a[0];
            xfrc[4] = my * a[1];
            xfrc[5] = my * a[2];
            c->qfrc[c->dof[k]] = tau;
            sums[k] += tau;
        }
        c->step2(c->model, c->data);
        peak = internal_peak(&vc, c->qvel[2], peak, dt);
    }
    out[0] = vc_start;
    out[1] = vc;
    out[2] = peak;
    for (int k = 0; k < WHEELS; ++k) out[3 + k] = sums[k];
}

/* spatial_multibody.point_velocity: the world velocity of the chassis point p (body
 * frame) from the free joint's qvel and the chassis' xmat R */
static void point_velocity(const double* qvel, const double* R, const double* p, double* v) {
    double ox = R[0] * qvel[3] + R[1] * qvel[4] + R[2] * qvel[5];
    double oy = R[3] * qvel[3] + R[4] * qvel[4] + R[5] * qvel[5];
    double oz = R[6] * qvel[3] + R[7] * qvel[4] + R[8] * qvel[5];
    double rx = R[0] * p[0] + R[1] * p[1] + R[2] * p[2];
    double ry = R[3] * p[0] + R[4] * p[1] + R[5] * p[2];
    double rz = R[6] * p[0] + R[7] * p[1] + R[8] * p[2];
    v[0] = qvel[0] + (oy * rz - oz * ry);
    v[1] = qvel[1] + (oz * rx - ox * rz);
    v[2] = qvel[2] + (ox * ry - oy * rx);
}

/* SpatialRover._kinematics: the bodies' positions and velocities of qpos and qvel */
static void kinematics(const StepContext* r) {
    r->kinematics(r->core->model, r->core->data);
    r->com_pos(r->core->model, r->core->data);
    r->com_vel(r->core->model, r->core->data);
}

/* spatial_multibody.euler_angles: roll, pitch (nose up), yaw of the quaternion q */
static void euler_angles(const double* q, double* roll, double* pitch, double* yaw) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    *roll = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    double sine = 2.0 * (w * y - z * x);
    sine = -1.0 > (sine < 1.0 ? sine : 1.0) ? -1.0 : (sine < 1.0 ? sine : 1.0);
    *yaw = atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    *pitch = -asin(sine);
}

/* spatial_multibody.tipover_margin */
static double tipover_margin(const double* com, const double* front, const double* rear,
                             const double* inside) {
    double ax = front[0], ay = front[1], az = front[2];
    double ex = rear[0] - ax, ey = rear[1] - ay, ez = rear[2] - az;
    double norm = sqrt(ex * ex + ey * ey + ez * ez);
    ex = ex / norm; ey = ey / norm; ez = ez / norm;
    double ux = -ez * ex, uy = -ez * ey, uz = 1.0 - ez * ez;
    norm = sqrt(ux * ux + uy * uy + uz * uz);
    ux = ux / norm; uy = uy / norm; uz = uz / norm;
    double wx = ey * uz - ez * uy, wy = ez * ux - ex * uz, wz = ex * uy - ey * ux;
    double ix = inside[0] - ax, iy = inside[1] - ay, iz = inside[2] - az;
    if (ix * wx + iy * wy + iz * wz < 0.0) { wx = -wx; wy = -wy; wz = -wz; }
    double dx = com[0] - ax, dy = com[1] - ay, dz = com[2] - az;
    return atan2(dx * wx + dy * wy + dz * wz, dx * ux + dy * uy + dz * uz);
}

/*
 * RoverSpatial's compiled step (fmus/common/status_shim.c, "Compiled step"), as
 * RoverSpatial.step: in = speed_command, then the WHEELS x LOAD_VALUES load inputs; out =
 * RoverSpatial's outputs in the order of its OUTPUTS (per wheel query x, x, z, vx, vz,
 * omega, angle, vy, motor torque; then chassis x, y, z, vx, vy, roll, pitch, yaw, az,
 * az_peak, rocker left and right, tip-over margin, ax, ay; then each mount point's ax,
 * ay, az). Declines (returns 1, the state put
 * back: the Python step reports it) a step longer than h_max and a blow-up.
 */
int spatial_step(StepContext* r, const double* in, double* out, double h) {
    const NativeCore* c = r->core;
    if (h > r->h_max) return 1;
    const double* loads = in + 1;
    double stable = stable_internal_step(loads, WHEELS, LOAD_VALUES, r->wheel_mass,
                                         r->min_step);
    double dt_max = stable < r->dt_max ? stable : r->dt_max; /* Python's min(dt_max, stable) */
    if (!isfinite(h / dt_max)) return 1;
    long n = substep_count(h, dt_max);
    double dt = h / (double)n;
    r->get_state(c->model, c->data, r->snapshot, r->state_spec);
    *r->timestep = dt;
    double roll, pitch, yaw;
    euler_angles(r->qpos + 3, &roll, &pitch, &yaw);
    double loop_integral = r->loop_integral;
    double rim = in[0];
    if (r->speed_loop) {
        double forward = c->qvel[0] * cos(yaw) + c->qvel[1] * sin(yaw);
        rim = rim_speed(r->loop_kp, r->loop_ki, r->loop_slip_max, &loop_integral, in[0],
                        forward, h);
    }
    double turn = r->heading_gain * yaw * 0.5 * r->track;
    double vx_start = c->qvel[0], vy_start = c->qvel[1];
    double before[MOUNTS][3];
    for (int j = 0; j < MOUNTS; ++j)
        point_velocity(c->qvel, c->xmat + 9 * r->chassis, r->mount + 3 * j, before[j]);
    double omega_ref[WHEELS], integral[WHEELS], sub[3 + WHEELS];
    for (int k = 0; k < WHEELS; ++k) {
        omega_ref[k] = (rim + (k < 3 ? 1.0 : -1.0) * turn) / r->radius;
        integral[k] = r->integral[k];
    }
    spatial_substeps(c, loads, omega_ref, integral, dt, n, sub);
    kinematics(r);
    /* SpatialRover._check_bounds */
    int finite = 1;
    for (long k = 0; k < r->nq; ++k) finite = finite && isfinite(r->qpos[k]);
    for (long k = 0; k < r->nv; ++k) finite = finite && isfinite(c->qvel[k]);
    double chassis = sqrt(c->qvel[0] * c->qvel[0] + c->qvel[1] * c->qvel[1]
                          + c->qvel[2] * c->qvel[2]);
    double rim_max = 0.0;
    for (int k = 0; k < WHEELS; ++k) {
        double spin = fabs(c->qvel[c->dof[k]]);
        if (spin > rim_max) rim_max = spin;
    }
    if (!finite || chassis > r->speed_limit || rim_max * r->radius > r->speed_limit) {
        r->set_state(c->model, c->data, r->snapshot, r->state_spec);
        kinematics(r);
        return 1;
    }
    r->loop_integral = loop_integral;
    for (int k = 0; k < WHEELS; ++k) r->integral[k] = integral[k];
    /* RoverSpatial._publish */
    double velocity[6], bottom[WHEELS][3];
    for (int k = 0; k < WHEELS; ++k) {
        long w = c->wheel[k];
        c->object_velocity(c->model, c->data, c->body_type, (int)w, velocity, 0);
        double a[3], f[2], l[2];
        wheel_frame(c, w, a, f, l);
        const double* carrier = c->xmat + 9 * r->carrier[k];
        double* o = out + 9 * k;
        o[0] = o[1] = c->xpos[3 * w];
        o[2] = c->xpos[3 * w + 2];
        o[3] = velocity[3] * f[0] + velocity[4] * f[1];
        o[4] = velocity[5];
        o[5] = velocity[0] * a[0] + velocity[1] * a[1] + velocity[2] * a[2];
        o[6] = r->qpos[r->wheel_qpos[k]] + atan2(carrier[2], carrier[8]);
        o[7] = velocity[3] * l[0] + velocity[4] * l[1];
        o[8] = sub[3 + k] / (double)n;
        bottom[k][0] = c->xpos[3 * w];
        bottom[k][1] = c->xpos[3 * w + 1];
        bottom[k][2] = c->xpos[3 * w + 2] - r->radius;
    }
    euler_angles(r->qpos + 3, &roll, &pitch, &yaw);
    double* ch = out + 9 * WHEELS;
    ch[0] = r->qpos[0]; ch[1] = r->qpos[1]; ch[2] = r->qpos[2];
    ch[3] = c->qvel[0] * cos(yaw) + c->qvel[1] * sin(yaw);
    ch[4] = c->qvel[1];
    ch[5] = roll; ch[6] = pitch; ch[7] = yaw;
    ch[8] = (sub[1] - sub[0]) / h;
    ch[9] = sub[2];
    ch[10] = -r->qpos[r->rocker_qpos[0]];
    ch[11] = -r->qpos[r->rocker_qpos[1]];
    const double* com = r->subtree_com + 3 * r->chassis;
    double left = tipover_margin(com, bottom[0], bottom[2], bottom[3]);
    double right = tipover_margin(com, bottom[3], bottom[5], bottom[0]);
    ch[12] = right < left ? right : left;
    ch[13] = (c->qvel[0] - vx_start) / h;
    ch[14] = (c->qvel[1] - vy_start) / h;
    for (int j = 0; j < MOUNTS; ++j) {
        double after[3];
        point_velocity(c->qvel, c->xmat + 9 * r->chassis, r->mount + 3 * j, after);
        for (int a = 0; a < 3; ++a) ch[15 + 3 * j + a] = (after[a] - before[j][a]) / h;
    }
    return 0;
}
