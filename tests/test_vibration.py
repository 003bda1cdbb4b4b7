"""The vibration environment's analysis (cosim.vibration, issue 27) against closed forms:
white noise's PSD, Parseval between the PSD and the time series, a sine's line, the SRS
of a half-sine pulse (its residual spectrum, and an independent integration of the
oscillator), test-level margins and the P95/50 envelope."""
import math

import numpy as np
import pytest
from scipy import signal

from cosim import vibration


def test_white_noise_has_its_flat_psd_and_parseval_holds():
    """PSD of white noise of standard deviation sigma: 2 sigma^2 dt (one-sided) within
    2 %; the PSD's integral is the variance within 1 %; the resolution and degrees of
    freedom as asked and as Welch's method gives them."""
    dt, sigma = 0.0025, 0.1
    x = np.random.default_rng(1).normal(scale=sigma, size=2 ** 18)
    f, psd, info = vibration.welch_psd(x, dt, resolution=0.5)
    inner = (f > 1.0) & (f < 190.0)
    assert np.mean(psd[inner]) == pytest.approx(2 * sigma ** 2 * dt, rel=0.02)
    assert vibration.grms(f, psd) == pytest.approx(np.std(x), rel=0.01)
    assert info["resolution_hz"] == pytest.approx(0.5)
    assert info["segments"] == (2 ** 18 - 800) // 400 + 1
    assert info["dof"] == pytest.approx(2 * info["segments"] / (1 + 2 * 0.167 ** 2), rel=0.01)


def test_a_sines_power_is_its_mean_square():
    dt, amplitude, freq = 0.0025, 0.3, 12.0
    t = np.arange(2 ** 16) * dt
    f, psd, _ = vibration.welch_psd(amplitude * np.sin(2 * np.pi * freq * t), dt, 0.25)
    assert vibration.grms(f, psd, 11.0, 13.0) == pytest.approx(amplitude / math.sqrt(2),
                                                               rel=0.01)
    assert f[np.argmax(psd)] == pytest.approx(freq, abs=0.25)


def half_sine(duration, dt, length=2.0):
    t = np.arange(0.0, length, dt)
    return t, np.where(t <= duration, np.sin(np.pi * t / duration), 0.0)


def test_half_sine_srs_is_its_residual_spectrum_where_it_governs():
    """Undamped (Q = 1000), below f tau = 0.5 the maximax is the residual response:
    4 A f tau |cos(pi f tau)| / |1 - 4 f^2 tau^2| (the pulse's Fourier transform at the
    natural frequency times 2 pi f), within 2 %."""
    tau, dt = 0.011, 1e-4
    _, x = half_sine(tau, dt)
    f = np.array([2.0, 5.0, 10.0, 20.0, 30.0])
    closed = 4 * f * tau * np.abs(np.cos(np.pi * f * tau)) / np.abs(1 - 4 * (f * tau) ** 2)
    np.testing.assert_allclose(vibration.shock_response_spectrum(x, dt, f, q=1000.0), closed,
                               rtol=0.02)


def test_half_sine_srs_at_q10_is_the_oscillators_response():
    """At Q = 10, against scipy.signal.lsim of the base-excited oscillator (absolute
    acceleration) at a tenth of the step: within 0.1 % from 2 Hz to 500 Hz; above the
    pulse's frequencies the SRS tends to the pulse's peak."""
    tau, dt = 0.011, 1e-4
    _, x = half_sine(tau, dt)
    tt, xx = half_sine(tau, dt / 10)
    f = np.array([2.0, 10.0, 45.0, 100.0, 500.0])
    ours = vibration.shock_response_spectrum(x, dt, f, q=10.0)
    for fn, value in zip(f, ours):
        wn, zeta = 2 * np.pi * fn, 0.05
        response = signal.lsim(signal.lti([2 * zeta * wn, wn ** 2], [1, 2 * zeta * wn, wn ** 2]),
                               xx, tt)[1]
        assert value == pytest.approx(np.max(np.abs(response)), rel=1e-3), fn
    assert ours[-1] == pytest.approx(1.0, rel=0.05)


def test_srs_frequencies_are_a_twelfth_of_an_octave_apart():
    f = vibration.srs_frequencies(1.0, 200.0)
    assert f[0] == 1.0 and f[-1] <= 200.0 < f[-1] * 2 ** (1 / 12)
    np.testing.assert_allclose(f[1:] / f[:-1], 2 ** (1 / 12))


def test_octave_margins_of_a_level_over_a_psd():
    """A level 3 dB above a flat PSD gives +3.0 dB in every octave it covers wholly."""
    f = np.linspace(0.0, 200.0, 801)
    psd = np.full(f.size, 1e-4)
    rows = vibration.octave_margins(f, psd, [1.0, 150.0], [2e-4, 2e-4])
    assert [r["centre_hz"] for r in rows] == [2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
    assert all(r["margin_db"] == pytest.approx(10 * math.log10(2)) for r in rows)
    level = vibration.loglog_interpolate([10.0, 40.0], [10.0, 100.0], [1e-3, 1e-2])
    assert level[1] == pytest.approx(1e-3 * 4.0)   # +1 decade per decade: 40 Hz is 4x


def test_p95_50_is_the_mean_plus_1645_sigma_of_the_logarithms():
    rng = np.random.default_rng(2)
    logs = rng.normal(loc=-3.0, scale=0.2, size=(400, 5))
    envelope = vibration.p95_50(10.0 ** logs)
    np.testing.assert_allclose(np.log10(envelope), logs.mean(axis=0)
                               + 1.6449 * logs.std(axis=0, ddof=1))
    # about 95 % of the runs lie below it
    assert np.mean(10.0 ** logs < envelope) == pytest.approx(0.95, abs=0.03)
    with pytest.raises(ValueError, match="at least 2 runs"):
        vibration.p95_50([[1.0, 2.0]])


def test_welch_and_srs_in_pieces_are_those_of_the_whole_signal():
    """The streamed forms (cosim.vibration.WelchPsd, StreamedSrs) over a signal cut at
    random places: the PSD of welch_psd to rounding, the same degrees of freedom, the
    SRS maximax bit for bit."""
    rng = np.random.default_rng(3)
    dt = 0.0025
    x = rng.normal(scale=0.05, size=50_001) + 0.2 * np.sin(2 * np.pi * 3.1 * np.arange(50_001) * dt)
    pieces = np.split(x, np.sort(rng.integers(0, x.size, size=17)))
    psd = vibration.WelchPsd(dt, 0.5)
    f_srs = vibration.srs_frequencies(1.0, 40.0)
    srs = vibration.StreamedSrs(dt, f_srs)
    for piece in pieces:
        psd.add(piece)
        srs.add(piece)
    f, ours, info = psd.result()
    f0, theirs, info0 = vibration.welch_psd(x, dt, 0.5)
    np.testing.assert_array_equal(f, f0)
    np.testing.assert_allclose(ours, theirs, rtol=1e-10)
    assert info == info0
    lfilter = [np.max(np.abs(signal.lfilter(*vibration._srs_filter(dt, fn, 10.0), x)))
               for fn in f_srs]
    assert np.array_equal(srs.peak, lfilter)


def test_the_compiled_oscillators_are_lfilters_bit_for_bit(monkeypatch):
    """srs_filter.c (scipy.signal.lfilter's arithmetic) against lfilter itself, the
    fallback where the library is not built."""
    assert vibration._compiled_srs() is not None
    x = np.random.default_rng(4).normal(size=20_000)
    f = vibration.srs_frequencies(1.0, 100.0)
    compiled = vibration.shock_response_spectrum(x, 0.001, f)
    monkeypatch.setattr(vibration, "SRS_LIBRARY", vibration.SRS_LIBRARY.with_name("none.so"))
    assert vibration._compiled_srs() is None
    assert np.array_equal(compiled, vibration.shock_response_spectrum(x, 0.001, f))
