/* The rows of the run's CSV (cosim.outputs.time_series.TableWriter) formatted in one call.

   Each value is written as Python's '%.10g' % value writes it, which is what
   numpy.savetxt(fmt="%.10g") does row by row: CPython formats a float for '%' with
   PyOS_double_to_string(value, 'g', 10, 0, NULL) (Objects/unicodeobject.c, formatfloat):
   David Gay's dtoa in mode 2, the value correctly rounded to 10 significant digits (ties
   to even), trailing zeros dropped, the exponent form where the decimal exponent after
   rounding is below -4 or at least 10.

   Most values take an exact integer path (format_exact): |x| * 10^s as a quotient of
   128-bit integers, rounded to the nearest integer, ties to even, which is the correctly
   rounded result dtoa gives, laid out as format_float_short lays it out. The others
   (decimal exponents below -18 or above 36, subnormals, nan, inf) go to
   PyOS_double_to_string itself.
   So the bytes are the same as numpy's; only the per-row Python and most of dtoa's
   cost are gone (tests/test_results_csv.py compares the two).

   Called through ctypes.PyDLL: PyOS_double_to_string allocates with PyMem_Malloc, which
   needs the GIL, and its failure (MemoryError) is raised in the caller. */
#include <Python.h>
#include <stdint.h>
#include <string.h>

typedef unsigned __int128 u128;

/* Significant digits of '%.10g', and the integers 10^9 and 10^10 that bound them. */
#define DIGITS 10
#define LOW 1000000000ULL
#define HIGH 10000000000ULL
/* Largest power of 5 used: 5^27 is the largest below 2^64. */
#define MAX_POWER 27

/* Bits of n (its bit length). */
static int bit_length(u128 n)
{
    int bits = 0;
    for (; n >> 64; n >>= 64)
        bits += 64;
    return bits + (n ? 64 - __builtin_clzll((uint64_t)n) : 0);
}

/* |x| 10^s = N / D for |x| = m 2^e and Q = floor(N / D): for s >= 0, N = m 5^s and
   D = 2^-(e + s) (a shift, no division); for s < 0, N = m 2^j and D = 5^-s 2^i. 0 where
   |s| > 27 or N or D would not fit in 127 bits. */
static int scaled(uint64_t m, int e, int s, u128 *numerator, u128 *denominator, u128 *quotient)
{
    static uint64_t pow5[MAX_POWER + 1];
    if (pow5[0] == 0) {
        pow5[0] = 1;
        for (int i = 1; i <= MAX_POWER; i++)
            pow5[i] = pow5[i - 1] * 5;
    }
    if (s > MAX_POWER || s < -MAX_POWER)
        return 0;
    int k = e + s;                       /* 10^s = 5^s 2^s */
    u128 n = m, d;
    if (s >= 0) {
        n *= pow5[s];
        if (k >= 0 || -k > 127)          /* k < 0 for every normal x in range */
            return 0;
        d = (u128)1 << -k;
        *quotient = n >> -k;
    } else {
        d = pow5[-s];
        if ((k >= 0 ? bit_length(n) + k : bit_length(d) - k) > 127)
            return 0;
        if (k >= 0)
            n <<= k;
        else
            d <<= -k;
        *quotient = n / d;
    }
    *numerator = n;
    *denominator = d;
    return 1;
}

/* The five decimal digits of v < 100000 at out (in short independent steps). */
static void five_digits(uint32_t v, char *out)
{
    uint32_t high = v / 10000, low = v % 10000;
    uint32_t left = low / 100, right = low % 100;
    out[0] = (char)('0' + high);
    out[1] = (char)('0' + left / 10);
    out[2] = (char)('0' + left % 10);
    out[3] = (char)('0' + right / 10);
    out[4] = (char)('0' + right % 10);
}

/* The '%.10g' text of x written at out, with its length; 0 where it is not computed here
   (out of the exact path's range). */
static int format_exact(double x, char *out)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    int biased = (int)((bits >> 52) & 0x7ff);
    if (x == 0.0) {                          /* "0" or "-0" */
        int length = 0;
        if (bits >> 63)
            out[length++] = '-';
        out[length++] = '0';
        return length;
    }
    if (biased == 0 || biased == 0x7ff)      /* subnormal, inf, nan */
        return 0;
    uint64_t m = (bits & ((1ULL << 52) - 1)) | (1ULL << 52);
    int e = biased - 1075;                   /* |x| = m 2^e */
    /* decimal exponent X of |x|: floor(log10 2^(e+52)) (78913 / 2^18 ~ log10 2), or one more */
    int exponent = ((e + 52) * 78913) >> 18;
    u128 n, d, q = 0;
    int tries;
    for (tries = 0; tries < 3; tries++) {
        if (!scaled(m, e, DIGITS - 1 - exponent, &n, &d, &q))
            return 0;                        /* q = floor(|x| 10^s), s = 9 - X */
        if (q < LOW)
            exponent--;
        else if (q >= HIGH)
            exponent++;
        else
            break;
    }
    if (tries == 3)
        return 0;
    u128 twice = (n - q * d) << 1;           /* the remainder, doubled (< 2^128) */
    if (twice > d || (twice == d && (q & 1)))
        q++;                                 /* to nearest, ties to even */
    if (q == HIGH) {
        q = LOW;
        exponent++;
    }
    char digits[DIGITS];
    uint64_t v = (uint64_t)q;
    five_digits((uint32_t)(v / 100000), digits);
    five_digits((uint32_t)(v % 100000), digits + 5);
    int count = DIGITS;
    while (digits[count - 1] == '0')
        count--;
    char *at = out;
    if (x < 0)
        *at++ = '-';
    int point = exponent + 1;                /* dtoa's decpt */
    if (point <= -4 || point > DIGITS) {     /* d[.ddd]e+XX */
        *at++ = digits[0];
        if (count > 1) {
            *at++ = '.';
            memcpy(at, digits + 1, count - 1);
            at += count - 1;
        }
        *at++ = 'e';                         /* sign and two digits: |X| < 100 here */
        *at++ = exponent < 0 ? '-' : '+';
        int magnitude = exponent < 0 ? -exponent : exponent;
        *at++ = (char)('0' + magnitude / 10);
        *at++ = (char)('0' + magnitude % 10);
    } else if (point <= 0) {                 /* 0.000ddd */
        *at++ = '0';
        *at++ = '.';
        memset(at, '0', -point);
        at += -point;
        memcpy(at, digits, count);
        at += count;
    } else if (point < count) {              /* dd.ddd */
        memcpy(at, digits, point);
        at += point;
        *at++ = '.';
        memcpy(at, digits + point, count - point);
        at += count - point;
    } else {                                 /* ddd000 */
        memcpy(at, digits, count);
        at += count;
        memset(at, '0', point - count);
        at += point - count;
    }
    return (int)(at - out);
}

/* Write rows [0, rows) of the C-contiguous array data[rows][cols] into out: the values
   of a row joined by ',', each row ended by '\n'. out holds at least
   rows * (cols * 18 + 1) bytes (the longest value, "-1.234567891e-308", is 17
   characters, then its separator). Returns the bytes written, -1 on error (a Python
   exception set). */
Py_ssize_t csv_rows(const double *data, Py_ssize_t rows, Py_ssize_t cols, char *out)
{
    char *at = out;
    for (Py_ssize_t i = 0; i < rows; i++) {
        for (Py_ssize_t j = 0; j < cols; j++) {
            if (j > 0)
                *at++ = ',';
            double x = data[i * cols + j];
            int length = format_exact(x, at);
            if (length == 0) {
                char *text = PyOS_double_to_string(x, 'g', DIGITS, 0, NULL);
                if (text == NULL)
                    return -1;
                length = (int)strlen(text);
                memcpy(at, text, length);
                PyMem_Free(text);
            }
            at += length;
        }
        *at++ = '\n';
    }
    return at - out;
}
