/* The oscillators of a shock response spectrum over a piece of signal, in one call
   (cosim.vibration.StreamedSrs): for each natural frequency, the second-order filter
   y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x carried on from its state, and
   the largest |y|.

   The arithmetic is scipy.signal.lfilter's (its direct form II transposed, in the order
   of scipy/signal/_lfilter.c: y = Z0 + b0 x; Z0 = Z1 + b1 x - a1 y; Z1 = b2 x - a2 y), so
   the results are lfilter's bit for bit (tests/test_vibration.py), without importing
   scipy.signal into a run (0.6 to 0.8 s here). Compiled without fused multiply-add
   (cosim.build). */
#include <math.h>

/* coef: per frequency b0, b1, b2, a1, a2; state: per frequency Z0, Z1 (updated);
   peak: per frequency the largest |y| so far (updated); x: n samples. */
void srs_maximax(const double* coef, double* state, double* peak, const double* x, long n,
                 long frequencies)
{
    for (long f = 0; f < frequencies; ++f) {
        const double* c = coef + 5 * f;
        double b0 = c[0], b1 = c[1], b2 = c[2], a1 = c[3], a2 = c[4];
        double z0 = state[2 * f], z1 = state[2 * f + 1], largest = peak[f];
        for (long i = 0; i < n; ++i) {
            double xi = x[i];
            double y = z0 + b0 * xi;
            z0 = z1 + b1 * xi - a1 * y;
            z1 = b2 * xi - a2 * y;
            double magnitude = fabs(y);
            if (magnitude > largest) largest = magnitude;
        }
        state[2 * f] = z0;
        state[2 * f + 1] = z1;
        peak[f] = largest;
    }
}
