/* The compiled twin of terrain_profile.rim_envelope.rim_contact: the contact plane of a
 * rigid rim over the piecewise cubic profile, operation for operation as the numpy code
 * does it (the build compiles with -ffp-contract=off, so that no multiply-add is fused
 * and every result rounds as in Python; tests/test_terrain_rim_native.py holds the two
 * equal bit for bit). The equations and their sources are in rim_envelope.py.
 */
#include <math.h>

/* The profile: h = ((a t + b) t + c) t + d on interval k, t = x - (x0 + k dx), flat at
 * the end knots' heights outside [0, x_end] (terrain_profile.profile.Profile.evaluate). */
typedef struct {
    double x0, dx, x_end, first_height, last_height;
    long intervals;
    const double *a, *b, *c, *d;
} Cubic;

/* The rim: grid angles theta (odd count, uniform, spacing step) with R sin theta and
 * R cos theta (rim_envelope._rim_grid). */
typedef struct {
    double radius, step, theta_max;
    long count;
    const double *theta, *r_sin, *r_cos;
} Rim;

static double height_at(const Cubic *p, double x)
{
    if (x < 0.0)
        return p->first_height;
    if (x > p->x_end)
        return p->last_height;
    long i = (long)((x - p->x0) / p->dx);
    if (i > p->intervals - 1)
        i = p->intervals - 1;
    double t = x - (p->x0 + (double)i * p->dx);
    return ((p->a[i] * t + p->b[i]) * t + p->c[i]) * t + p->d[i];
}

static double clip(double v, double low, double high)
{
    return v < low ? low : (v > high ? high : v);
}

/* For each of the n abscissae x[q] (finite, checked by the caller): out[3 q] the plane's
 * height at x[q] [m], out[3 q + 1] its slope angle [rad], out[3 q + 2] the contact
 * abscissa [m]. */
void rim_contact(const Cubic *profile, const Rim *rim, const double *x, long n, double *out)
{
    long last = rim->count - 1;
    for (long q = 0; q < n; q++) {
        double xc = x[q];
        /* the first greatest grid value, as numpy's argmax */
        long best = 0;
        double top = height_at(profile, xc + rim->r_sin[0]) + rim->r_cos[0];
        for (long j = 1; j <= last; j++) {
            double value = height_at(profile, xc + rim->r_sin[j]) + rim->r_cos[j];
            if (value > top) {
                top = value;
                best = j;
            }
        }
        if (best < 1)
            best = 1;
        if (best > last - 1)
            best = last - 1;
        double lower = height_at(profile, xc + rim->r_sin[best - 1]) + rim->r_cos[best - 1];
        double centre = height_at(profile, xc + rim->r_sin[best]) + rim->r_cos[best];
        double upper = height_at(profile, xc + rim->r_sin[best + 1]) + rim->r_cos[best + 1];
        /* vertex of the parabola through the three grid values around the best one */
        double curvature = lower - 2.0 * centre + upper;
        double shift = curvature < 0.0 ? 0.5 * (lower - upper) / curvature : 0.0;
        double angle = clip(rim->theta[best] + clip(shift, -1.0, 1.0) * rim->step,
                            -rim->theta_max, rim->theta_max);
        double contact = xc + rim->radius * sin(angle);
        double ground = height_at(profile, contact);
        out[3 * q] = ground - rim->radius * sin(angle) * tan(angle);
        out[3 * q + 1] = angle;
        out[3 * q + 2] = contact;
    }
}

/* TerrainProfile's compiled step (fmus/common/status_shim.c, "Compiled step"): the planes
 * of rim_contact under the count rim centres x. quiet[2 q] and quiet[2 q + 1] are set once
 * the FMU has reported that query q left the profile before its start or beyond its end;
 * until then such a query is declined (returns 1), so that the Python step reports it. */
typedef struct {
    const Cubic *profile;
    const Rim *rim;
    long count;
    const int *quiet;
} RimStep;

int rim_step(const RimStep *s, const double *x, double *out, double h)
{
    (void)h; /* the planes depend on the query abscissae only */
    for (long q = 0; q < s->count; q++)
        if ((x[q] < 0.0 && !s->quiet[2 * q]) || (x[q] > s->profile->x_end && !s->quiet[2 * q + 1]))
            return 1;
    rim_contact(s->profile, s->rim, x, s->count, out);
    return 0;
}
