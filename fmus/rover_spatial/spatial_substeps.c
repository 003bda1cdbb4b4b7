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

enum { WHEELS = 6, PLANAR_VALUES = 22, LOAD_VALUES = 28 };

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

/*
 * n internal steps of dt: loads (WHEELS x LOAD_VALUES: the contract's 15, z0, vx0, vz0,
 * omega0, the two-slope law, then Fy, dFy/dz, dFy/dvx, dFy/dvz, dFy/dvy, vy0),
 * omega_ref (per wheel), integral (per wheel, updated). out: chassis vz at the start and
 * the end, the signed peak internal-step acceleration, the sums of the six drive torques.
 */
void spatial_substeps(const NativeCore* c, const double* loads, const double* omega_ref,
                      double* integral, double dt, long n, double* out) {
    double lowest[WHEELS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double sums[WHEELS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double velocity[6];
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
            double ax = c->xmat[9 * w + 1], ay = c->xmat[9 * w + 4], az = c->xmat[9 * w + 7];
            /* wheel_frame */
            double norm = sqrt(ax * ax + ay * ay);
            double fx_ = ay / norm, fy_ = -ax / norm;
            double lx_ = -fy_, ly_ = fx_;
            double spin = velocity[0] * ax + velocity[1] * ay + velocity[2] * az;
            double vx = velocity[3] * fx_ + velocity[4] * fy_;
            double vy = velocity[3] * lx_ + velocity[4] * ly_;
            double vz = velocity[5];
            double dz = c->xpos[3 * w + 2] - origin[0];
            double fx, fz, my;
            double slope = wheel_load(load, dz, vx - origin[1], vz - origin[2],
                                      spin - origin[3], soil, lowest[k], &fx, &fz, &my);
            double fy = 0.0;
            if (!(fx == 0.0 && fz == 0.0 && my == 0.0 && slope == 0.0))
                fy = lateral[0] + lateral[1] * dz + lateral[2] * (vx - origin[1])
                     + lateral[3] * (vz - origin[2]) + lateral[4] * (vy - lateral[5]);
            if (dz < lowest[k]) lowest[k] = dz;
            double tau = motor(&c->gains, &integral[k], omega_ref[k], c->qvel[c->dof[k]], &my,
                               slope, dt);
            double* xfrc = c->xfrc + 6 * w;
            xfrc[0] = fx * fx_ + fy * lx_;
            xfrc[1] = fx * fy_ + fy * ly_;
            xfrc[2] = fz;
            xfrc[3] = my * ax;
            xfrc[4] = my * ay;
            xfrc[5] = my * az;
            c->qfrc[c->dof[k]] = tau;
            sums[k] += tau;
        }
        c->step2(c->model, c->data);
        double vc_new = c->qvel[2];
        double accel = (vc_new - vc) / dt;
        if (!(fabs(accel) <= fabs(peak))) peak = accel;
        vc = vc_new;
    }
    out[0] = vc_start;
    out[1] = vc;
    out[2] = peak;
    for (int k = 0; k < WHEELS; ++k) out[3 + k] = sums[k];
}
