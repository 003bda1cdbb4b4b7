"""PSD models of terrain_profile.psd against independent values."""
import math

import numpy as np
import pytest

from cosim.terrain import band_variance
from terrain_profile import psd


@pytest.mark.parametrize("curve, expected", [
    # Hand values of the SP-8023-shaped curves at n = 0.01 / 0.1 / 1 cycles/m
    # (shared/reference/lunar-data.md, section 1).
    (lambda n: psd.sp8023_mare_psd(n, "smooth"), (0.48, 5.5e-3, 2.5e-6)),
    (lambda n: psd.sp8023_mare_psd(n, "nominal"), (2.4, 2.8e-2, 1.25e-5)),
    (psd.sp8023_rough_psd, (3.7, 6.2e-2, 3.8e-4)),
])
def test_sp8023_curves_match_hand_values(curve, expected):
    assert curve(np.array([0.01, 0.1, 1.0])) == pytest.approx(expected, rel=0.03)


def test_upland_polynomial_matches_hand_values():
    # log10 G = p1 x^4 + ... + p5 at x = -2, -1, 0, log10 3 (reference notes).
    g = psd.paper_upland_psd(np.array([0.01, 0.1, 1.0, 3.0]))
    assert g == pytest.approx([4.46, 0.0715, 4.95e-4, 2.7e-5], rel=0.01)
    assert psd.paper_upland_psd(1.0) == pytest.approx(10 ** -3.305, rel=1e-12)


def test_upland_fit_agrees_with_independent_sp8023_rough_curve():
    # The paper's upland fit and SP-8023's "rough" curve are independent digitizations
    # of the same kind of curve: within about a third over the common band (the
    # ratio runs from 1.06 to 1.32 between the upland band edge and 2 cycles/m).
    n = np.logspace(np.log10(psd.ROUGH_UPLAND.n_low), np.log10(2.0), 200)
    ratio = psd.paper_upland_psd(n) / psd.sp8023_rough_psd(n)
    assert np.all((ratio > 1.0) & (ratio < 1.35))


def test_upland_band_starts_at_the_polynomial_maximum():
    n_low = psd.upland_band_low()
    assert n_low == pytest.approx(0.01156, rel=1e-3)
    assert psd.paper_upland_log_slope(n_low) == pytest.approx(0.0, abs=1e-9)
    # the polynomial falls on both sides of it: it turns over below the band
    assert psd.paper_upland_psd(0.5 * n_low) < psd.paper_upland_psd(n_low)
    assert psd.paper_upland_psd(2.0 * n_low) < psd.paper_upland_psd(n_low)


@pytest.mark.parametrize("name, pole", [("smooth_mare", 0.0573), ("rough_mare", 0.0750)])
def test_printed_mare_fits_have_a_pole_inside_the_band(name, pole):
    """The paper's printed mare coefficients are garbled: the denominator of the
    rational log-log fit vanishes at x = -1.242 (smooth) / -1.125 (rough), inside the
    band in which the curves are meant to hold: G jumps between 0 and infinity there,
    and above the pole it is absurdly large and grows with n."""
    fit = psd.PAPER_MARE_RATIONAL[name]
    poles = psd.printed_fit_poles(fit["q"])
    inside = [p for p in poles if psd.SP8023_BAND[0] <= p <= psd.SP8023_BAND[1]]
    assert inside == [pytest.approx(pole, rel=1e-3)]
    below = psd.printed_fit_psd(0.99 * pole, fit["p"], fit["q"])
    above = psd.printed_fit_psd(1.01 * pole, fit["p"], fit["q"])
    assert max(below, above) / min(below, above) > 1e20
    # above the pole: more than 1e3 m^3 everywhere up to 10 cycles/m (SP-8023: < 0.03)
    n = np.logspace(np.log10(1.2 * pole), 1.0, 50)
    g = psd.printed_fit_psd(n, fit["p"], fit["q"])
    assert np.all(g > 1e3)
    assert np.all(np.diff(g[n > 0.2]) > 0)


@pytest.mark.parametrize("model", list(psd.MODELS.values()), ids=list(psd.MODELS))
def test_band_extension_plateau_below_and_tangent_power_law_above(model):
    lo, hi = model.n_low, model.n_high
    # inside the band: the formula
    n_in = np.logspace(np.log10(lo), np.log10(hi), 7)
    assert model(n_in) == pytest.approx(model.formula(n_in), rel=1e-12)
    # below: plateau at the edge value
    assert model(np.array([1e-5, 0.5 * lo])) == pytest.approx([model.formula(lo)] * 2, rel=1e-12)
    # above: continuous at the edge, constant log-log slope equal to the edge slope
    n_up = hi * np.array([1.0 + 1e-9, 2.0, 4.0])
    g_up = model(n_up)
    assert g_up[0] == pytest.approx(float(model.formula(hi)), rel=1e-6)
    slope_edge = float(model.log_slope(hi))
    assert math.log(g_up[2] / g_up[1]) / math.log(2.0) == pytest.approx(slope_edge, rel=1e-9)
    # the analytic log slope agrees with a finite difference of the formula
    eps = 1e-5
    fd = (math.log(model.formula(hi * (1 + eps))) - math.log(model.formula(hi * (1 - eps)))) \
        / (math.log(1 + eps) - math.log(1 - eps))
    assert slope_edge == pytest.approx(fd, rel=1e-6)


def test_variance_integral_matches_closed_forms_of_the_extensions():
    model = psd.ROUGH_UPLAND
    g_low = float(model.formula(model.n_low))
    assert band_variance(model, 1e-4, 1e-3) == pytest.approx(g_low * 9e-4, rel=1e-9)
    g_hi, s = float(model.formula(model.n_high)), float(model.log_slope(model.n_high))
    hi = model.n_high
    closed = g_hi * hi / (s + 1.0) * ((10.0 / hi) ** (s + 1.0) - (5.0 / hi) ** (s + 1.0))
    assert band_variance(model, 5.0, 10.0) == pytest.approx(closed, rel=1e-9)
    # across both band edges it is additive
    whole = band_variance(model, 1e-3, 10.0)
    parts = band_variance(model, 1e-3, 0.1) + band_variance(model, 0.1, 10.0)
    assert whole == pytest.approx(parts, rel=1e-9)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_frequency_raises(bad):
    with pytest.raises(ValueError, match="spatial frequency .* cycles/m is out of range"):
        psd.ROUGH_MARE(np.array([0.1, bad]))


def test_bad_band_raises():
    with pytest.raises(ValueError, match=r"frequency band \[1.0, 0.5\]"):
        band_variance(psd.SMOOTH_MARE, 1.0, 0.5)
