"""The summary's vane line (cosim.outputs.run_summary.spectrum_figures, through the summary): the mean rate of the contact
radius' ripple, also when the spin rate wanders and spreads that ripple over a band."""
import numpy as np
import pytest

from cosim import analysis, master
from cosim.outputs import run_summary

DT = 0.02
COUNT = 12          # WheelSoil's default vane.count


def synthetic_result(omega, order=1):
    """A Result whose three wheels spin at ``omega`` (array over time) [rad/s], their
    contact radius rippling ``order`` times per vane pitch."""
    n = omega.size
    angle = np.concatenate([[0.0], np.cumsum(omega[:-1]) * DT])
    columns = ["time", "rover.chassis.vx", "rover.chassis.az"]
    data = [np.arange(n) * DT, np.full(n, 200.0 * master.MPH),
            0.01 * np.sin(2 * np.pi * 2.6 * np.arange(n) * DT)]
    for i in master.WHEELS:
        columns += [f"rover.wheel[{i}].omega", f"wheel{i}.contact_radius",
                    f"wheel{i}.stiffness", f"wheel{i}.unload.stiffness",
                    f"wheel{i}.normal_force"]
        data += [omega, 0.15 - 0.002 * (1.0 - np.cos(order * COUNT * angle)),
                 np.full(n, 5300.0), np.zeros(n), np.full(n, 32.4)]
    record = np.zeros((n, len(master.record_columns())))
    for name, values in zip(columns, data):
        record[:, master.record_columns().index(name)] = values
    record[:, master.record_columns().index("rover.query[1].x")] = 1.0  # all in the window
    return master.Result(master.Case(surface="flat", step=DT), master.record_columns(), record,
                         0.0, 10.0)


def figures(result):
    return run_summary.summary(result)["spectrum"]


def test_a_wandering_spin_rate_gives_the_mean_passing_rate_not_the_tallest_bin():
    # 60 s at a passing rate of 0.92 Hz between two 70 s drifts from 0.78 to 0.86 Hz:
    # the ripple's tallest bin is the steady stretch's 0.92 Hz; the mean rate 0.8528 Hz
    drift = np.linspace(0.78, 0.86, 7000)
    rates = np.concatenate([drift[::2], np.full(3000, 0.92), drift[1::2]])
    omega = rates * 2 * np.pi / COUNT
    result = synthetic_result(omega)
    f, amp = analysis.amplitude_spectrum(result["wheel1.contact_radius"], DT)
    assert analysis.dominant_frequency(f, amp) == pytest.approx(0.92, abs=0.01)
    mean_rate = np.mean(omega) * COUNT / (2 * np.pi)
    assert figures(result)["vane_line_hz"] == pytest.approx(mean_rate, rel=1e-12)
    assert abs(mean_rate - 0.92) > 0.06


def test_rows_half_a_pitch_apart_ripple_at_twice_the_passing_rate():
    omega = np.full(10000, 0.85 * 2 * np.pi / COUNT)
    assert figures(synthetic_result(omega, order=2))["vane_line_hz"] == pytest.approx(1.70)
    assert figures(synthetic_result(omega, order=1))["vane_line_hz"] == pytest.approx(0.85)
