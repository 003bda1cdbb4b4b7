"""One-sided displacement PSD models of lunar terrain profiles.

All PSDs here are one-sided spatial displacement power spectral densities
``G(n)`` in m^3 (m^2 per cycle/m) of spatial frequency ``n`` in cycles/m.

Models used by the terrain FMU (see docs/terrain.md for the account):

- rough upland: the paper's 4th-order polynomial fit in log-log coordinates
  (DOI 10.1155/2014/389272, eq. 26), valid between its maximum near
  0.0116 cycles/m and 3 cycles/m;
- smooth mare and rough mare: the SP-8023-shaped rational curves (NASA SP-8023,
  1969, p. 20, as digitized by a third party), valid 0.01..10 cycles/m. The paper's
  own mare fits (eqs. 24, 25) are kept here as data only: as printed, their
  denominators vanish inside the band (:func:`printed_fit_poles`).

Outside its valid band every model is extended by one rule
(:meth:`PsdModel.__call__`): below the band G is held at its value at the lower
band edge (a plateau, as the SP-8023 curves themselves level off at low n); above
the band G continues as the power law tangent to the model in log-log
coordinates at the upper band edge (continuous value and log-log slope).
"""
from dataclasses import dataclass
from functools import partial
from typing import Callable

import numpy as np

# -- The paper's printed fits (DOI 10.1155/2014/389272, section 5.1, eqs. 24-26) --
# x = log10(n [cycles/m]), y = log10(G [m^3]).
#: Rough upland, eq. (26): y = p1 x^4 + p2 x^3 + p3 x^2 + p4 x + p5.
PAPER_UPLAND_POLY = (-0.4521, -1.2, -0.6176, -2.029, -3.305)
#: Mare fits, eqs. (24) and (25), as printed: y = (p1 x^3 + p2 x^2 + p3 x + p4) /
#: (x^2 + q1 x + q2). Garbled in the source: see :func:`printed_fit_poles`.
PAPER_MARE_RATIONAL = {
    "smooth_mare": {"p": (-4.617, -27.3, -53.81, -35.58), "q": (-2.934, -5.185)},
    "rough_mare": {"p": (-6.412, -37.23, -72.11, -46.19), "q": (-2.99, -4.629)},
}
#: Upper edge of the band in which the upland polynomial is plausible [cycles/m].
UPLAND_BAND_HIGH = 3.0
#: Band of the SP-8023 curves as digitized (0.01..10 cycles/m) [cycles/m].
SP8023_BAND = (0.01, 10.0)


def _as_frequency(n):
    """Spatial frequency array [cycles/m]; raises ValueError unless all finite and > 0."""
    n = np.asarray(n, dtype=float)
    if not np.all(np.isfinite(n) & (n > 0.0)):
        bad = n[~(np.isfinite(n) & (n > 0.0))].flat[0]
        raise ValueError(f"spatial frequency {bad} cycles/m is out of range: "
                         "must be finite and > 0")
    return n


def paper_upland_psd(n):
    """Rough-upland PSD, the paper's 4th-order log-log polynomial fit.

    ``log10 G = p1 x^4 + p2 x^3 + p3 x^2 + p4 x + p5`` with ``x = log10 n``
    and the printed coefficients :data:`PAPER_UPLAND_POLY`.

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.

    Returns
    -------
    numpy.ndarray
        One-sided displacement PSD G [m^3]. Plausible only between
        :func:`upland_band_low` and :data:`UPLAND_BAND_HIGH`.

    References
    ----------
    The paper (2014), section 5.1, eq. (26), DOI 10.1155/2014/389272 (authors and
    title not in the extracted text, docs/terrain.md).
    """
    x = np.log10(_as_frequency(n))
    return 10.0 ** np.polyval(PAPER_UPLAND_POLY, x)


def paper_upland_log_slope(n):
    """Log-log slope ``d log G / d log n`` of :func:`paper_upland_psd` [1].

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.

    Returns
    -------
    numpy.ndarray
        Slope of the polynomial of eq. (26) in x = log10 n [1].

    References
    ----------
    The paper (2014), eq. (26), differentiated.
    """
    x = np.log10(_as_frequency(n))
    return np.polyval(np.polyder(PAPER_UPLAND_POLY), x)


def upland_band_low():
    """Lower band edge of the upland polynomial: its maximum [cycles/m].

    Below the real root of ``d log G / d log n`` (x = -1.937, n = 0.0116
    cycles/m) the printed polynomial turns over and falls, unphysically, to
    zero power at long wavelengths.

    Returns
    -------
    float
        Frequency of the polynomial's maximum [cycles/m].

    References
    ----------
    The paper (2014), eq. (26); root of its derivative.
    """
    roots = np.roots(np.polyder(PAPER_UPLAND_POLY))
    real = roots[np.abs(roots.imag) < 1e-12].real
    return float(10.0 ** real.min())


#: SP-8023-shaped mare curves ``G = A / (a n^p + b)``: name -> (A [m^3], a, p, b).
SP8023_MARE = {"smooth": (5.0, 2e6, 3.35, 10.0), "nominal": (2.5, 2e5, 3.35, 1.0)}


def sp8023_mare_psd(n, curve):
    """SP-8023-shaped mare PSD ``G = A / (a n^p + b)``.

    ``curve`` "smooth" (smooth mare): ``G = 5 / (2e6 n^3.35 + 10)``; "nominal"
    (rough mare): ``G = 2.5 / (2e5 n^3.35 + 1)``.

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    curve : str
        "smooth" or "nominal".

    Returns
    -------
    numpy.ndarray
        One-sided displacement PSD G [m^3].

    References
    ----------
    NASA SP-8023, "Lunar Surface Models" (1969), p. 20, "smooth" and "nominal" curves,
    as digitized in mbiselx/moon_gen (src/moon_gen/lib/distributions.py).
    """
    amplitude, a, p, b = SP8023_MARE[curve]
    n = _as_frequency(n)
    return amplitude / (a * n ** p + b)


def sp8023_mare_log_slope(n, curve):
    """Log-log slope of :func:`sp8023_mare_psd` [1].

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    curve : str
        "smooth" or "nominal".

    Returns
    -------
    numpy.ndarray
        ``d ln G / d ln n = -p a n^p / (a n^p + b)`` [1].

    References
    ----------
    NASA SP-8023 (1969), p. 20; derivative of the curve above.
    """
    _, a, p, b = SP8023_MARE[curve]
    n = _as_frequency(n)
    u = a * n ** p
    return -p * u / (u + b)


def sp8023_rough_psd(n):
    """SP-8023-shaped "rough" curve: ``G = 4/(8e4 n^3 + 1) + 1/(3e3 n^2 + 50)``.

    Not used for synthesis (the paper's upland fit is); kept as the independent
    curve the upland fit is checked against.

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.

    Returns
    -------
    numpy.ndarray
        One-sided displacement PSD G [m^3].

    References
    ----------
    NASA SP-8023 (1969), p. 20, "rough" curve, as digitized in mbiselx/moon_gen.
    """
    n = _as_frequency(n)
    return 4.0 / (8e4 * n ** 3 + 1.0) + 1.0 / (3e3 * n ** 2 + 50.0)


def printed_fit_psd(n, p, q):
    """The paper's printed rational mare fit, evaluated as printed.

    ``log10 G = (p1 x^3 + p2 x^2 + p3 x + p4) / (x^2 + q1 x + q2)``, x = log10 n.
    Garbled in the source (poles inside the band); data for the record only.

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    p : sequence of 4 float
        Numerator coefficients p1..p4 [1].
    q : sequence of 2 float
        Denominator coefficients q1, q2 [1].

    Returns
    -------
    numpy.ndarray
        G [m^3] as the printed formula gives it (inf/0 near a pole).

    References
    ----------
    The paper (2014), eqs. (24) and (25).
    """
    x = np.log10(_as_frequency(n))
    with np.errstate(over="ignore", divide="ignore"):
        return 10.0 ** (np.polyval(p, x) / np.polyval((1.0, *q), x))


def printed_fit_poles(q):
    """Frequencies where the printed rational fit's denominator vanishes [cycles/m].

    Parameters
    ----------
    q : sequence of 2 float
        Denominator coefficients q1, q2 of ``x^2 + q1 x + q2`` [1].

    Returns
    -------
    list of float
        ``10**x`` for every real root x of the denominator, ascending [cycles/m].

    References
    ----------
    The paper (2014), eqs. (24) and (25).
    """
    roots = np.roots((1.0, *q))
    return sorted(float(10.0 ** r.real) for r in roots if abs(r.imag) < 1e-12)


@dataclass(frozen=True)
class PsdModel:
    """A PSD model: a formula valid in [n_low, n_high], extended outside.

    Attributes
    ----------
    name : str
        Surface name.
    formula : callable
        G(n) [m^3] of n [cycles/m], trusted inside the band.
    log_slope : callable
        d ln G / d ln n of the formula [1].
    n_low, n_high : float
        Valid band [cycles/m].
    source : str
        Where the formula comes from.
    """

    name: str
    formula: Callable
    log_slope: Callable
    n_low: float
    n_high: float
    source: str

    def __call__(self, n):
        """Band-extended one-sided PSD.

        Inside [n_low, n_high] the formula; below n_low the plateau
        G(n_low); above n_high the tangent power law
        ``G(n_high) (n / n_high)**s`` with s the formula's log-log slope at n_high.

        Parameters
        ----------
        n : array_like
            Spatial frequency [cycles/m], > 0.

        Returns
        -------
        numpy.ndarray
            One-sided displacement PSD G [m^3].

        References
        ----------
        See :attr:`source`; extension rule: this project (docs/terrain.md).
        """
        n = _as_frequency(n)
        inside = np.clip(n, self.n_low, self.n_high)
        g = self.formula(inside)
        above = n > self.n_high
        if np.any(above):
            slope = float(self.log_slope(self.n_high))
            g = np.where(above, g * (n / self.n_high) ** slope, g)
        return g


SMOOTH_MARE = PsdModel("smooth_mare", partial(sp8023_mare_psd, curve="smooth"),
                       partial(sp8023_mare_log_slope, curve="smooth"),
                       *SP8023_BAND, "NASA SP-8023 (1969) p. 20 'smooth' curve")
ROUGH_MARE = PsdModel("rough_mare", partial(sp8023_mare_psd, curve="nominal"),
                      partial(sp8023_mare_log_slope, curve="nominal"),
                      *SP8023_BAND, "NASA SP-8023 (1969) p. 20 'nominal' curve")
ROUGH_UPLAND = PsdModel("rough_upland", paper_upland_psd, paper_upland_log_slope,
                        upland_band_low(), UPLAND_BAND_HIGH,
                        "the paper (2014) eq. (26), 4th-order log-log polynomial")

#: PSD model of each PSD surface, by surface name.
MODELS = {m.name: m for m in (SMOOTH_MARE, ROUGH_MARE, ROUGH_UPLAND)}
