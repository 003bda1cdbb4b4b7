"""The spectrum table of cosim.paper_cases: identified lines and the terrain band per run."""
from cosim.studies.paper_cases import lines_table


def test_lines_table_reports_lines_and_band_apart():
    spectrum = {"dominant_frequency_is": "vane x2", "vane_line_hz": 0.91,
                "bounce_mode_hz": 2.6, "terrain_band_hz": [0.0056, 0.556],
                "terrain_band_rms_g": 1.3e-4, "above_band_rms_g": 5.4e-3,
                "lines": [{"name": n, "expected_hz": f, "hz": f, "amplitude_g": a}
                          for n, f, a in (("vane", 0.91, 5e-4), ("vane x2", 1.82, 1.4e-3),
                                          ("vane x3", 2.73, 1.3e-3), ("bounce", 2.6, 1.2e-3))]}
    rows = [("rough_mare", 200.0, {"dominant_frequency_hz": 1.81, "spectrum": spectrum}),
            ("flat", 200.0, "blew up")]
    table = lines_table(rows).splitlines()
    assert table[2] == ("| rough_mare | 200 | 1.81: vane x2 | 0.91: 0.50 | 1.40 / 1.30 | "
                        "2.6: 1.20 | 0.0056 .. 0.556 | 0.130 | 5.40 |")
    assert table[3].startswith("| flat | 200 | failed")


def test_case_table_gives_the_20_ms_window_peak_beside_the_step_means():
    from cosim.studies.paper_cases import table
    figures = {"peak_az_g": 0.0744, "peak_az_20ms_g": 0.0707, "rms_az_g": 0.0077,
               "dominant_frequency_hz": 2.54, "mean_speed_m_per_h": 200.3,
               "max_sinkage_m": 0.0137, "mean_slip": 0.171, "complete": True}
    rows = [("obstacle_one_side", 200.0, figures),
            ("rough_upland", 200.0, {**figures, "peak_az_20ms_g": None, "complete": False}),
            ("smooth_mare", 200.0, "blew up")]
    lines = table(rows).splitlines()
    assert lines[0].startswith("| surface | speed [m/h] | peak az [g] | "
                               "peak az, 20 ms means [g] | paper peak [g] |")
    assert lines[2] == ("| obstacle_one_side | 200 | 0.074 | 0.071 | – | 0.0077 | 2.54 | – | "
                        "200.3 | 13.7 | 0.171 | yes |")
    assert lines[3].startswith("| rough_upland | 200 | 0.074 | – | 1.8 |")
    assert lines[3].endswith("| no |")
    assert lines[4] == "| smooth_mare | 200 | failed: blew up | | 0.5 | | | 0.5 | | | | no |"
