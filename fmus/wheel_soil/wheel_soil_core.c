/*
 * wheel_soil.contact.WheelSoilModel.evaluate, compiled.
 *
 * The same chain as the Python method and its helpers (geometry.engagement,
 * mobilisation.slip, thrust_sign and janosi_mobilisation (mobilisation.h),
 * kinematics.rolling_direction, bekker.normal_force, contact_length,
 * compaction_resistance and bulldozing_resistance, interaction.sinkage_exponent,
 * vane_thrust and coulomb.passive_force_per_width, soil_memory.own_memory, rut_floor,
 * reloaded_load, remaining_compaction and Trace), operation for operation and in the
 * same order, so that the two give bit-identical results (tested:
 * tests/test_wheel_soil_native.py). The equations and their sources are documented
 * there; this file adds nothing to them. Build: cosim/build.py, with -ffp-contract=off
 * (no fused multiply-add: Python rounds every product).
 */
#include <math.h>

#include "mobilisation.h"

/* Mirrors wheel_soil.soil_native.Core (ctypes): the plain-float copies that
 * WheelSoilModel keeps for its per-step code. */
typedef struct {
    double radius, rim_radius, pitch, vane_width, vane_rows, wedge_ratio;
    double damping, v_min, kp, along_ground, cohesive_passive, capacity_ratio;
    double exponent_base, exponent_growth, interface_K;
    double sinkage_slip;     /* the state s_f of the compiled step (WheelSoilModel.advance) */
    double slip_max;         /* interaction.FITTED_SLIP */
    double memory, k0, Au;   /* memory 1: soil_memory's law with Reloading(k0, Au) */
    double own_depth, own_travel;  /* the own memory, state of the compiled step */
    double lead_x, lead_depth, lead_pressure;  /* the wheel ahead's last sample */
    double spacing;          /* Trace: node spacing */
    double kc, kphi, c, K, gamma, mu_m;
    double width;            /* the wheel width (lateral_force) */
    double ground_from_x;    /* 1: the ground moved from ground.x to wheel.x (ground_at) */
    long bulldozing;   /* 1: the six bulldozing terms below are used */
    double tan_phi, cohesive, frictional, l0_ratio, end_gamma, end_c;
    long element_count;      /* geometry.tread: (shift, half-angle, weight) triples */
    const double* elements;
    long nodes;              /* Trace: its ring of nodes (NULL without memory) */
    long* trace_index;
    double* trace_depth;
    double* trace_pressure;
} Core;

enum { OUT_SIZE = 36, STATE_SIZE = 12 };

/* ground_patch.ground_at */
static double ground_at(double height, double slope, double x_taken, double x) {
    return height + tan(slope) * (x - x_taken);
}

/* soil_memory.own_memory */
static double own_memory(double depth, double travel, double radius) {
    double remembered = depth - travel * travel / (2.0 * radius);
    return remembered > 0.0 ? remembered : 0.0;
}

/* soil_memory.rut_floor */
static double rut_floor(const Core* p, double depth, double pressure) {
    if (depth <= 0.0) return 0.0;
    double floor = depth - pressure / (p->k0 + p->Au * depth);
    return floor > 0.0 ? floor : 0.0;
}

/* Trace._node: writes depth and pressure of node j (0, 0 where never written) */
static void trace_node(const Core* p, long j, double* depth, double* pressure) {
    long slot = j % p->nodes;
    if (slot < 0) slot += p->nodes;                         /* Python's j % nodes */
    if (p->trace_index[slot] == j) {
        *depth = p->trace_depth[slot];
        *pressure = p->trace_pressure[slot];
    } else {
        *depth = 0.0;
        *pressure = 0.0;
    }
}

/* Trace.read */
static void trace_read(const Core* p, double x, double* depth, double* pressure) {
    double position = x / p->spacing;
    double fj = floor(position);
    long j = (long)fj;
    double w = position - fj;
    double d0, p0, d1, p1;
    trace_node(p, j, &d0, &p0);
    trace_node(p, j + 1, &d1, &p1);
    *depth = d0 + w * (d1 - d0);
    *pressure = p0 + w * (p1 - p0);
}

/* Trace.lost */
static int trace_lost(const Core* p, double x) {
    long j = (long)floor(x / p->spacing);
    long slot = j % p->nodes;
    if (slot < 0) slot += p->nodes;
    return p->trace_index[slot] > j;
}

/* Trace.write */
static void trace_write(Core* p, double x0, double x1, double depth0, double depth1,
                        double pressure0, double pressure1) {
    if (!(x1 > x0)) return;
    double spacing = p->spacing;
    long first = (long)floor(x0 / spacing) + 1;
    long last = (long)floor(x1 / spacing);
    double span = x1 - x0;
    for (long j = first; j <= last; ++j) {
        double w = ((double)j * spacing - x0) / span;
        double depth = depth0 + w * (depth1 - depth0);
        long slot = j % p->nodes;
        if (slot < 0) slot += p->nodes;
        if (p->trace_index[slot] != j || depth > p->trace_depth[slot]) {
            p->trace_index[slot] = j;
            p->trace_depth[slot] = depth;
            p->trace_pressure[slot] = pressure0 + w * (pressure1 - pressure0);
        }
    }
}

/* Python's float modulo (the result takes the sign of the divisor) */
static double py_mod(double x, double y) {
    double mod = fmod(x, y);
    if (mod != 0.0) {
        if ((y < 0.0) != (mod < 0.0)) mod += y;
    } else {
        mod = copysign(0.0, y);
    }
    return mod;
}

/* bekker.contact_length: returns l, writes dl/dz */
static double contact_length(double sinkage, double radius, double* dl_dz) {
    *dl_dz = radius / sqrt(sinkage * (2.0 * radius - sinkage));
    return 2.0 * radius * asin(sqrt(0.5 * sinkage / radius));
}

/* geometry.nearest_vane_offset */
static double nearest_vane_offset(double angle, double slope, double pitch) {
    double offset = py_mod(-angle - slope, pitch);
    return offset >= 0.5 * pitch ? offset - pitch : offset;
}

/* geometry.engagement: writes reach, rate, sum_h, sum_h2, max_h, sum_hq, dsum_h, dsum_h2,
 * dmax_h, dsum_hq */
static void engagement(const Core* p, double angle, double slope, double clearance,
                       double* e) {
    double radius = p->radius, rim_radius = p->rim_radius, pitch = p->pitch;
    double wedge_ratio = p->wedge_ratio;
    const double* elements = p->elements;
    long count = p->element_count;
    double reach = rim_radius, rate = 0.0;
    for (long i = 0; i < count; ++i) {                           /* element_reach */
        double first = nearest_vane_offset(angle + elements[3 * i], slope, pitch);
        double excess = fabs(first) - elements[3 * i + 1];
        double element, element_rate;
        if (excess > 0.0) {
            element = radius * cos(excess);
            element_rate = copysign(radius * sin(excess), first);
        } else {
            element = radius;
            element_rate = 0.0;
        }
        if (element > reach) {
            reach = element;
            rate = element_rate;
        }
    }
    double sum_h = 0.0, sum_h2 = 0.0, max_h = 0.0, sum_hq = 0.0;
    double dsum_h = 0.0, dsum_h2 = 0.0, dmax_h = 0.0, dsum_hq = 0.0;
    if (clearance < radius && reach > clearance) {
        double ratio = clearance / radius;
        double wet = ratio > -1.0 ? acos(ratio) : M_PI;
        int rim_wet = rim_radius > clearance;
        double dl_dz;
        double length = contact_length(reach - clearance, radius, &dl_dz);
        double loaded = length / radius;
        for (long i = 0; i < count; ++i) {
            double half_angle = elements[3 * i + 1], weight = elements[3 * i + 2];
            double first = nearest_vane_offset(angle + elements[3 * i], slope, pitch);
            double limit = wet + half_angle;
            long k_first = (long)ceil((-limit - first) / pitch);
            long k_last = (long)floor((limit - first) / pitch);
            for (long k = k_first; k <= k_last; ++k) {
                double offset = first + (double)k * pitch;
                double arc = fabs(offset) - half_angle;
                double tip_depth = (arc > 0.0 ? radius * cos(arc) : radius) - clearance;
                if (tip_depth <= 0.0) continue;
                double root_depth = rim_wet ? rim_radius * cos(offset) - clearance : -1.0;
                double height, growth;
                if (root_depth > 0.0) {
                    height = tip_depth - root_depth;
                    growth = 0.0;
                } else {
                    height = tip_depth;
                    growth = 1.0;
                }
                sum_h += weight * height;
                sum_h2 += weight * (height * height);
                dsum_h += weight * growth;
                dsum_h2 += weight * (2.0 * height * growth);
                if (height > max_h) {
                    max_h = height;
                    dmax_h = growth;
                }
                double behind = offset - pitch;
                double strip = radius * ((offset < loaded ? offset : loaded)
                                         - (behind > 0.0 ? behind : 0.0));
                if (strip > 0.0) {
                    if (strip < wedge_ratio * height) {
                        sum_hq += weight * (strip / wedge_ratio);
                        if (offset >= loaded) dsum_hq += weight * (dl_dz / wedge_ratio);
                    } else {
                        sum_hq += weight * height;
                        dsum_hq += weight * growth;
                    }
                }
            }
        }
    }
    e[0] = reach; e[1] = rate; e[2] = sum_h; e[3] = sum_h2; e[4] = max_h; e[5] = sum_hq;
    e[6] = dsum_h; e[7] = dsum_h2; e[8] = dmax_h; e[9] = dsum_hq;
}

/* lateral.lateral_force: out = F_y, dF_y/dz, dF_y/dvx, dF_y/dvz, dF_y/dv_y */
static void lateral_force(const Core* p, double v_lateral, double v_tangent, double slope,
                          double normal, double sinkage, double stiffness, double* out) {
    if (normal <= 0.0 || sinkage <= 0.0) {
        for (int i = 0; i < 5; ++i) out[i] = 0.0;
        return;
    }
    double dlength;
    double length = contact_length(sinkage, p->radius, &dlength);
    double speed = fabs(v_tangent);
    int faster = speed > p->v_min;
    if (!faster) speed = p->v_min;
    double ratio = length / (p->K * speed);
    double x = fabs(v_lateral) * ratio;
    double rate;
    double fraction = janosi(x, &rate);
    double strength = p->c * p->width * length + normal * p->capacity_ratio;
    double sign = v_lateral > 0.0 ? 1.0 : (v_lateral < 0.0 ? -1.0 : 0.0);
    double force = -sign * strength * fraction;
    double dforce_dvy = -strength * rate * ratio;
    double dforce_dvt = 0.0;
    if (faster) {
        double direction = v_tangent > 0.0 ? 1.0 : -1.0;
        dforce_dvt = sign * strength * rate * x / speed * direction;
    }
    double cos_s = cos(slope);
    double dlength_dz = -dlength * cos_s;
    double dnormal_dz = -stiffness / cos_s;
    out[0] = force;
    out[1] = -sign * (fraction * (p->c * p->width * dlength_dz + p->capacity_ratio * dnormal_dz)
                      + strength * rate * x / length * dlength_dz);
    out[2] = dforce_dvt * cos_s;
    out[3] = dforce_dvt * sin(slope);
    out[4] = dforce_dvy;
}

/* WheelSoilModel._approach: the two-slope law below a wheel above the rebounded floor
 * (out[30..32] and out[35], floor_offset) */
static void approach(const Core* p, double at_depth, double remembered, double depth,
                     double circle, double floor_, double exponent, double rate,
                     double cos_s, double* out) {
    double factor = 1.0 + p->damping * rate;
    if (!(factor > 0.0)) return;
    double unload = at_depth / (depth - floor_) * factor;
    double yielding = (exponent + 0.5) * at_depth / remembered * factor;
    out[30] = cos_s * (cos_s * unload);
    out[31] = cos_s * (cos_s * yielding);
    out[32] = -(depth - circle) / cos_s;
    out[35] = -(floor_ - circle) / cos_s;
}

/*
 * One evaluation: state = z, vx, vz, omega, angle, ground height, slope, sinkage_slip
 * (the state s_f), rut depth, rut pressure, own depth, own travel (STATE_SIZE, the
 * arguments of WheelSoilModel.evaluate). out: the OUT_SIZE fields of ContactForces in
 * their order. Returns 0, or 1 when the sinkage reaches the wheel radius (out[15] holds
 * the sinkage; the caller raises SinkageOutOfRange).
 */
int wheel_soil_evaluate(const Core* p, const double* state, double* out) {
    double z = state[0], vx = state[1], vz = state[2], omega = state[3], angle = state[4];
    double ground_height = state[5], slope = state[6];
    double radius = p->radius, b0 = p->vane_width, rows = p->vane_rows;
    double cos_s = cos(slope), sin_s = sin(slope);
    double clearance = (z - ground_height) * cos_s;
    double v_normal = vz * cos_s - vx * sin_s;
    double v_tangent = vx * cos_s + vz * sin_s;
    double e[10];
    engagement(p, angle, slope, clearance, e);
    double contact = e[0], contact_rate = e[1], sum_h = e[2], sum_h2 = e[3], max_h = e[4];
    double sum_hq = e[5], dsum_h = e[6], dsum_h2 = e[7], dmax_h = e[8], dsum_hq = e[9];
    double rolling = contact * omega;
    double ds_dvt, ds_drolling;
    double s = slip(rolling, v_tangent, p->v_min, &ds_dvt, &ds_drolling);
    double sinkage = contact - clearance;
    double circle = sinkage + (radius - contact);    /* the depth of the tip circle */
    double exponent = p->exponent_base + p->exponent_growth * state[7];  /* sinkage_exponent */
    double modulus = p->kc + b0 * p->kphi;                                /* pressure_modulus */
    double rut_depth = state[8], depth, pressure, floor_;
    if (!p->memory) {
        rut_depth = depth = pressure = floor_ = 0.0;
    } else {
        double own = own_memory(state[10], state[11], radius);
        if (own > rut_depth) {
            double tip = own - (radius - contact);
            depth = own;
            pressure = modulus / b0 * pow(tip > 0.0 ? tip : 0.0, exponent);
        } else {
            depth = rut_depth;
            pressure = state[9];
        }
        floor_ = rut_floor(p, rut_depth, state[9]);
    }
    for (int i = 0; i < OUT_SIZE; ++i) out[i] = 0.0;
    out[15] = sinkage;
    out[16] = s;
    out[26] = contact;
    out[27] = depth;
    out[28] = pressure;
    out[29] = floor_;
    if (sinkage <= 0.0) return 0;
    if (sinkage >= radius) return 1;
    double diameter = 2.0 * radius;
    double stat, dstatic_dz;
    double unload = 0.0, yielding = 0.0, reach = 0.0;  /* the two-slope law here */
    if (circle >= depth) {
        stat = (3.0 - exponent) / 3.0 * modulus * sqrt(diameter)
               * pow(sinkage, exponent + 0.5);                            /* normal_force */
        dstatic_dz = (exponent + 0.5) * stat / sinkage;
        out[27] = circle;
        out[28] = modulus / b0 * pow(sinkage, exponent);
        if (p->memory) {
            unload = stat / (circle - rut_floor(p, circle, out[28]));
            yielding = dstatic_dz;
        }
    } else {                                                              /* reloaded_load */
        double remembered = sinkage + (depth - circle);
        double at_depth = (3.0 - exponent) / 3.0 * modulus * sqrt(diameter)
                          * pow(remembered, exponent + 0.5);
        double reload_floor = rut_floor(p, depth, pressure);
        if (circle <= reload_floor) {  /* above the rebounded floor: no load, the law below */
            approach(p, at_depth, remembered, depth, circle, reload_floor, exponent,
                     contact_rate * omega - v_normal, cos_s, out);
            return 0;
        }
        dstatic_dz = at_depth / (depth - reload_floor);
        stat = dstatic_dz * (circle - reload_floor);
        unload = dstatic_dz;
        yielding = (exponent + 0.5) * at_depth / remembered;
        reach = depth - circle;
    }
    double factor = 1.0 + p->damping * (contact_rate * omega - v_normal);
    double normal, dn_dz, dn_dvn, dn_dw;
    if (factor > 0.0) {
        normal = stat * factor;
        dn_dz = dstatic_dz * factor;
        dn_dvn = -p->damping * stat;
        dn_dw = p->damping * stat * contact_rate;
        unload *= factor;
        yielding *= factor;
        reach = -reach / cos_s;
    } else {
        normal = dn_dz = dn_dvn = dn_dw = unload = yielding = reach = 0.0;
    }
    double dl_dz;
    double length = contact_length(sinkage, radius, &dl_dz);
    double surcharge = normal / (b0 * length);
    double dq_dz = (dn_dz / b0 - surcharge * dl_dz) / length;
    double kp = p->kp, along = p->along_ground;
    double passive = b0 * along * (0.5 * p->gamma * kp * sum_h2 + 2.0 * p->c * sqrt(kp) * sum_h
                                   + surcharge * kp * sum_hq);
    double dpassive_dz = b0 * along * (0.5 * p->gamma * kp * dsum_h2
                                       + p->cohesive_passive * dsum_h
                                       + surcharge * kp * dsum_hq + kp * sum_hq * dq_dz);
    double shear = p->c * length * (b0 + 2.0 * rows * max_h);
    double dshear_dz = p->c * (dl_dz * (b0 + 2.0 * rows * max_h) + 2.0 * rows * length * dmax_h);
    double friction = p->mu_m * normal;
    double frictional = normal * p->capacity_ratio;                       /* vane_mechanism_limit */
    double peak, dpeak_dz, dpeak_dn;
    if (passive + friction < frictional) {
        peak = shear + (passive + friction);
        dpeak_dz = dshear_dz + (dpassive_dz + p->mu_m * dn_dz);
        dpeak_dn = along * kp * sum_hq / length + p->mu_m;
    } else {
        peak = shear + frictional;
        dpeak_dz = dshear_dz + p->capacity_ratio * dn_dz;
        dpeak_dn = p->capacity_ratio;
    }
    double sign = thrust_sign(rolling, v_tangent);
    double interface_k = p->interface_K;
    double rest = peak - friction;
    double displacement = fabs(s) * length;
    double dfast_dx, dslow_dx;
    double fast = janosi(displacement / interface_k, &dfast_dx);
    double slow = janosi(displacement / p->K, &dslow_dx);
    double thrust = sign * (friction * fast + rest * slow);
    double rate = friction * dfast_dx / interface_k + rest * dslow_dx / p->K;
    double dfriction_dz = p->mu_m * dn_dz;
    double dthrust_dz = sign * (dfriction_dz * fast + (dpeak_dz - dfriction_dz) * slow
                                + rate * fabs(s) * dl_dz);
    double dthrust_dn = sign * (p->mu_m * fast + (dpeak_dn - p->mu_m) * slow);
    double dthrust_ds = sign * rate * copysign(length, s);
    double dthrust_dvt = dthrust_ds * ds_dvt;
    double dthrust_dvn = dthrust_dn * dn_dvn;
    double dthrust_dw = dthrust_dn * dn_dw + dthrust_ds * ds_drolling * contact;
    double ratio = v_tangent / p->v_min;                                  /* rolling_direction */
    double direction, ddir_dvt;
    if (ratio > 1.0) {
        direction = 1.0;
        ddir_dvt = 0.0;
    } else if (ratio < -1.0) {
        direction = -1.0;
        ddir_dvt = 0.0;
    } else {
        direction = ratio;
        ddir_dvt = 1.0 / p->v_min;
    }
    double compaction = 0.0, dcompaction_dz = 0.0;                       /* remaining_compaction */
    double rut_tip = rut_depth - (radius - contact);  /* in the lowest tip's measure */
    if (!(rut_tip > 0.0)) rut_tip = 0.0;
    if (sinkage > rut_tip) {
        double power = pow(sinkage, exponent);
        compaction = modulus * (power * sinkage - pow(rut_tip, exponent + 1.0))
                     / (exponent + 1.0);
        dcompaction_dz = modulus * power;
    }
    double bulldozing = 0.0, dbulldozing_dz = 0.0;
    if (p->bulldozing) {                                                  /* bulldozing_resistance */
        double u = sinkage / diameter;
        double root = sqrt(u * (1.0 - u));
        double cot_a = (1.0 - 2.0 * u) / (2.0 * root);
        double dcot_a = -1.0 / (4.0 * diameter * pow(root, 3.0));
        double face = 0.5 * b0 * (1.0 + p->tan_phi * cot_a);
        double soil = sinkage * (p->cohesive + p->frictional * sinkage);
        double dsoil = p->cohesive + 2.0 * p->frictional * sinkage;
        double l0 = p->l0_ratio * sinkage;
        bulldozing = face * soil + l0 * l0 * (p->end_gamma * l0 + p->end_c);
        dbulldozing_dz = 0.5 * b0 * p->tan_phi * dcot_a * soil + face * dsoil
                         + p->l0_ratio * l0 * (3.0 * p->end_gamma * l0 + 2.0 * p->end_c);
    }
    double dresist_dz = direction * (dcompaction_dz + dbulldozing_dz);
    double pull = thrust - direction * (compaction + bulldozing);
    double dpull_dvt = dthrust_dvt - ddir_dvt * (compaction + bulldozing);
    double dpull_dz = dthrust_dz - dresist_dz;
    double dpull_dvx = cos_s * dpull_dvt - sin_s * dthrust_dvn;
    double dpull_dvz = sin_s * dpull_dvt + cos_s * dthrust_dvn;
    out[0] = pull * cos_s - normal * sin_s;
    out[1] = pull * sin_s + normal * cos_s;
    out[2] = -thrust * contact;
    out[3] = cos_s * (sin_s * dpull_dz + cos_s * dn_dz);                 /* stiffness */
    out[4] = -(sin_s * dpull_dvz + cos_s * cos_s * dn_dvn);              /* damping */
    out[5] = -cos_s * (cos_s * dpull_dz - sin_s * dn_dz);                /* dfx_dz */
    out[6] = cos_s * dpull_dvx + sin_s * sin_s * dn_dvn;
    out[7] = cos_s * dpull_dvz - sin_s * cos_s * dn_dvn;
    out[8] = cos_s * dthrust_dw - sin_s * dn_dw;
    out[9] = sin_s * dpull_dvx - cos_s * sin_s * dn_dvn;                 /* dfz_dvx */
    out[10] = sin_s * dthrust_dw + cos_s * dn_dw;
    out[11] = contact * cos_s * dthrust_dz;                              /* dmy_dz */
    out[12] = -contact * (cos_s * dthrust_dvt - sin_s * dthrust_dvn);
    out[13] = -contact * (sin_s * dthrust_dvt + cos_s * dthrust_dvn);
    out[14] = -contact * dthrust_dw;
    out[17] = normal;
    out[18] = thrust;
    out[19] = passive;
    out[20] = shear;
    out[21] = friction;
    out[22] = peak;
    out[23] = direction * compaction;
    out[24] = direction * bulldozing;
    out[25] = pull;
    if (unload > 0.0) {     /* in world z, either branch's dN/dz with this branch's pull term */
        unload = cos_s * (sin_s * dpull_dz + cos_s * unload);
        yielding = cos_s * (sin_s * dpull_dz + cos_s * yielding);
    }
    out[30] = unload;
    out[31] = yielding;
    out[32] = reach;
    out[33] = length / interface_k;
    out[34] = length / p->K;
    return 0;
}

/* WheelSoilModel.advance: next = s_f, own depth, own travel after a step of h */
static void advance(const Core* p, const double* state, const double* out, double h,
                    double* next) {
    double sinkage = out[15];
    double slope = state[6];
    double v_tangent = state[1] * cos(slope) + state[2] * sin(slope);
    double travel = fabs(v_tangent) * h;
    if (sinkage > 0.0 && out[27] == sinkage + (p->radius - out[26])) {
        next[1] = out[27];   /* the tip circle's depth, the memory's measure */
        next[2] = travel;
    } else {
        next[1] = state[10];
        next[2] = state[11] + travel;
    }
    if (out[17] <= 0.0) {   /* no load: the soil under the wheel is not worked */
        next[0] = state[7];
        return;
    }
    double rolling = out[26] * state[3];
    double rim = (fabs(rolling) > fabs(v_tangent) ? fabs(rolling) : fabs(v_tangent)) * h;
    double dl_dz;
    double length = contact_length(sinkage, p->radius, &dl_dz);
    double target = fabs(out[16]) < p->slip_max ? fabs(out[16]) : p->slip_max;
    next[0] = target + (state[7] - target) * exp(-rim / length);
}

/*
 * WheelSoil's compiled step (fmus/common/status_shim.c, "Compiled step"), as
 * WheelSoil._update(h): in = z, vx, vz, omega, angle, ground height, slope (the FMU's
 * MODEL_INPUTS), then wheel.x, lead.x, lead.sinkage, lead.pressure, wheel.vy, ground.x
 * (STEP_INPUTS); with ground_from_x the ground height is the plane's at wheel.x
 * (ground_at, from ground.x, in[12]). The
 * state held in the context (s_f, the own memory) advances over the step from the
 * results at the inputs, the wheel ahead's move since its last sample is written into
 * the trace, then out: the OUT_SIZE results of wheel_soil_evaluate at the inputs, the
 * new state and the trace read at wheel.x, followed by s_f, the own depth and travel
 * and the trace's depth and pressure at wheel.x (out[OUT_SIZE..OUT_SIZE + 4]), then the
 * lateral force and its Jacobian at wheel.vy, in[11] (lateral.lateral_force, after the
 * results: out[OUT_SIZE + 5..OUT_SIZE + 9]). Declines (returns 1,
 * for the Python step to report, nothing changed) a slope outside (-pi/2, pi/2), as
 * WheelSoil._update rejects it, a sinkage that reaches the radius, and a trace lost
 * at wheel.x (the wheel ahead more than the window ahead: Python warns).
 */
int wheel_soil_step(Core* p, const double* in, double* out, double h) {
    const double half_pi = 0.5 * 3.141592653589793; /* Python's 0.5 * math.pi */
    if (!(fabs(in[6]) < half_pi)) return 1;
    if (p->memory && trace_lost(p, in[7])) return 1;
    double state[STATE_SIZE];
    for (int i = 0; i < 7; ++i) state[i] = in[i];
    if (p->ground_from_x) state[5] = ground_at(in[5], in[6], in[12], in[7]);
    state[7] = p->sinkage_slip;
    state[8] = state[9] = 0.0;
    if (p->memory) trace_read(p, in[7], &state[8], &state[9]);
    state[10] = p->own_depth;
    state[11] = p->own_travel;
    if (wheel_soil_evaluate(p, state, out)) return 1;
    double next[3];
    advance(p, state, out, h, next);
    if (p->memory) {
        trace_write(p, p->lead_x, in[8], p->lead_depth, in[9], p->lead_pressure, in[10]);
        p->lead_x = in[8];
        p->lead_depth = in[9];
        p->lead_pressure = in[10];
        if (trace_lost(p, in[7]))       /* WheelSoil._rut: read as virgin soil */
            state[8] = state[9] = 0.0;
        else
            trace_read(p, in[7], &state[8], &state[9]);
    }
    state[7] = next[0];
    state[10] = next[1];
    state[11] = next[2];
    wheel_soil_evaluate(p, state, out);
    p->sinkage_slip = next[0];
    p->own_depth = next[1];
    p->own_travel = next[2];
    out[OUT_SIZE] = next[0];
    out[OUT_SIZE + 1] = next[1];
    out[OUT_SIZE + 2] = next[2];
    out[OUT_SIZE + 3] = state[8];
    out[OUT_SIZE + 4] = state[9];
    lateral_force(p, in[11], in[1] * cos(in[6]) + in[2] * sin(in[6]), in[6], out[17],
                  out[15], out[3], &out[OUT_SIZE + 5]);
    return 0;
}
