"""The spectrum table of cosim.paper_cases: identified lines and the terrain band per run."""
from cosim.paper_cases import lines_table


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
