"""Piecewise cubic interpolants of the terrain profile, on numpy alone.

Each interval [x_k, x_k+1] of width h_k carries the cubic Hermite polynomial with the
heights y_k, y_k+1 and slopes d_k, d_k+1 at its ends. Two rules give the slopes:

- :func:`pchip_slopes`, the shape-preserving PCHIP of Fritsch and Carlson (the rule and
  the arithmetic of ``scipy.interpolate.PchipInterpolator``, so the coefficients are
  the same to the last bit);
- :func:`clamped_spline_slopes`, the cubic spline (C2) with zero end slopes on a uniform
  grid: the tridiagonal system of ``scipy.interpolate.CubicSpline(bc_type="clamped")``
  solved by the Thomas algorithm with its two sweeps as vectorized linear recurrences
  (:func:`linear_recurrence`). It agrees with scipy's banded LAPACK solve to round-off
  (tests/test_terrain_cubic.py), not bit for bit.

Why not scipy: importing scipy.interpolate costs about 0.7 s at every FMU start, more
than building the profile.
"""
import numpy as np


def hermite_coefficients(x, y, slopes):
    """Coefficients of the cubic Hermite polynomial on every interval.

    h(x) = ((a t + b) t + c) t + d with t = x - x_k on [x_k, x_k+1]:
    a = (d_k + d_k+1 - 2 s_k) / h_k^2, b = (3 s_k - 2 d_k - d_k+1) / h_k, c = d_k,
    d = y_k, where s_k = (y_k+1 - y_k) / h_k (the arithmetic of
    scipy.interpolate.CubicHermiteSpline).

    Parameters
    ----------
    x : numpy.ndarray
        Increasing knot abscissae x_0 .. x_N [m].
    y : numpy.ndarray
        Heights at the knots [m].
    slopes : numpy.ndarray
        Slopes dh/dx at the knots [1].

    Returns
    -------
    numpy.ndarray
        Shape (4, N): rows a [m^-2], b [m^-1], c [1], d [m] of every interval.

    References
    ----------
    Fritsch and Carlson, SIAM J. Numer. Anal. 17:238 (1980), eq. (2).
    """
    h = np.diff(x)
    secant = np.diff(y) / h
    t = (slopes[:-1] + slopes[1:] - 2.0 * secant) / h
    return np.stack((t / h, (secant - slopes[:-1]) / h - t, slopes[:-1], y[:-1]))


def _edge_slope(h0, h1, m0, m1):
    """One-sided three-point end slope, kept shape-preserving (Moler, pchiptx)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


def pchip_slopes(x, y):
    """Knot slopes of the monotone piecewise cubic (PCHIP).

    d_k = 0 where the secants s_k-1, s_k differ in sign or one is zero, else the
    weighted harmonic mean 1/d_k = (w1/s_k-1 + w2/s_k)/(w1 + w2), w1 = 2 h_k + h_k-1,
    w2 = h_k + 2 h_k-1; at the ends the shape-preserving one-sided three-point estimate.

    Parameters
    ----------
    x : numpy.ndarray
        Increasing knot abscissae, at least 3 [m].
    y : numpy.ndarray
        Heights at the knots [m].

    Returns
    -------
    numpy.ndarray
        Slopes dh/dx at the knots [1].

    References
    ----------
    Fritsch and Carlson, SIAM J. Numer. Anal. 17:238 (1980); Fritsch and Butland,
    SIAM J. Sci. Stat. Comput. 5:300 (1984) (the weights); Moler, Numerical Computing
    with MATLAB (2004), section 3.6 (the ends).
    """
    h = np.diff(x)
    m = np.diff(y) / h
    sign = np.sign(m)
    flat = (sign[1:] != sign[:-1]) | (m[1:] == 0.0) | (m[:-1] == 0.0)
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    slopes = np.zeros_like(y, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
    slopes[1:-1][~flat] = 1.0 / mean[~flat]
    slopes[0] = _edge_slope(h[0], h[1], m[0], m[1])
    slopes[-1] = _edge_slope(h[-1], h[-2], m[-1], m[-2])
    return slopes


def linear_recurrence(a, b):
    """z_0 = b_0, z_i = a_i z_i-1 + b_i, by a parallel prefix (Hillis-Steele) scan.

    The affine maps z -> a_i z + b_i are composed pairwise over doubling distances, in
    log2(n) vector operations (a plain loop costs about 1 us per element in Python).

    Parameters
    ----------
    a, b : numpy.ndarray
        Coefficients of equal length n >= 1 (a_0 is not used) [1].

    Returns
    -------
    numpy.ndarray
        z_0 .. z_n-1 [unit of b].

    References
    ----------
    Hillis and Steele, Commun. ACM 29:1170 (1986); Blelloch, "Prefix sums and their
    applications", CMU-CS-90-190 (1990), section 1.4 (first-order recurrences).
    """
    a = np.asarray(a, dtype=float).copy()
    z = np.asarray(b, dtype=float).copy()
    a[0] = 0.0
    shift = 1
    while shift < z.size:
        z[shift:] = z[shift:] + a[shift:] * z[:-shift]
        a[shift:] = a[shift:] * a[:-shift]
        shift *= 2
    return z


def _tridiagonal_pivots(n):
    """Pivots u_0 = 4, u_i = 4 - 1/u_i-1 of the LU factors of tridiag(1, 4, 1) of size n
    (the recurrence reaches its fixed point 2 + sqrt(3) after about 15 terms)."""
    pivots = [4.0]
    while len(pivots) < n:
        following = 4.0 - 1.0 / pivots[-1]
        if following == pivots[-1]:
            break
        pivots.append(following)
    return np.concatenate((pivots, np.full(n - len(pivots), pivots[-1])))


def clamped_spline_slopes(y, h):
    """Knot slopes of the cubic spline with zero end slopes on a uniform grid.

    Continuity of the second derivative at the interior knots gives
    d_k-1 + 4 d_k + d_k+1 = 3 (s_k-1 + s_k), s_k = (y_k+1 - y_k)/h, with d_0 = d_N = 0;
    the system is solved by the Thomas algorithm (LU without pivoting; the matrix is
    strictly diagonally dominant).

    Parameters
    ----------
    y : numpy.ndarray
        Heights at N + 1 >= 2 equally spaced knots [m].
    h : float
        Knot spacing [m], > 0.

    Returns
    -------
    numpy.ndarray
        Slopes dh/dx at the knots [1], 0 at both ends.

    References
    ----------
    de Boor, A Practical Guide to Splines (1978), chapter IV (complete cubic spline);
    Conte and de Boor, Elementary Numerical Analysis (1980), section 3.3 (Thomas).
    """
    secant = np.diff(y) / h
    rhs = 3.0 * (secant[:-1] + secant[1:])
    slopes = np.zeros(len(y))
    if rhs.size:
        pivots = _tridiagonal_pivots(rhs.size)
        forward = linear_recurrence(np.concatenate(([0.0], -1.0 / pivots[:-1])), rhs)
        backward = linear_recurrence(-1.0 / pivots[::-1], (forward / pivots)[::-1])
        slopes[1:-1] = backward[::-1]
    return slopes
