"""The rigid-contact reference (cosim/studies/rigid_reference.py): Adams' STEP, IMPACT and
contact friction, the facets, and the forces on a vaned wheel on flat ground."""
import math

import numpy as np
import pytest

from cosim.studies import rigid_reference as ref
from terrain_profile.profile import build_profile


def test_adams_step_is_the_cubic_between_its_ends():
    assert ref.adams_step(-1.0, 0.0, 2.0, 1.0, 5.0) == 2.0
    assert ref.adams_step(3.0, 0.0, 2.0, 1.0, 5.0) == 5.0
    assert ref.adams_step(0.5, 0.0, 2.0, 1.0, 5.0) == pytest.approx(3.5)
    assert ref.adams_step(0.25, 0.0, 0.0, 1.0, 1.0) == pytest.approx(0.15625)


def test_impact_force_at_adams_defaults():
    # 0.026 mm at rest: 1e5 * 0.026^2.2 N, about one wheel's lunar load share
    assert ref.impact_force(0.026, 0.0) == pytest.approx(1e5 * 0.026 ** 2.2)
    assert 30.0 < ref.impact_force(0.026, 0.0) < 35.0
    # damping ramps in over 0.1 mm: full 10 N.s/mm beyond it
    assert ref.impact_force(0.2, 5.0) == pytest.approx(1e5 * 0.2 ** 2.2 + 50.0)
    assert ref.impact_force(0.05, 5.0) == pytest.approx(1e5 * 0.05 ** 2.2 + 0.5 * 10.0 * 5.0)
    # leaving fast: never a pull
    assert ref.impact_force(0.05, -1e4) == 0.0


def test_friction_opposes_the_slip_with_adams_transitions():
    assert ref.friction_coefficient(0.0) == 0.0
    assert ref.friction_coefficient(100.0) == pytest.approx(-0.3)
    assert ref.friction_coefficient(-100.0) == pytest.approx(0.3)
    assert ref.friction_coefficient(5000.0) == pytest.approx(-0.1)
    assert ref.friction_coefficient(550.0) == pytest.approx(-0.2)


def test_facets_join_the_knots_with_straight_lines():
    profile = build_profile(3, seed=2)
    facets = ref.Facets(profile)
    x = profile.x0 + 40.5 * profile.dx
    h0, h1 = profile.heights[40], profile.heights[41]
    height, slope = facets.at(x)
    assert height == pytest.approx(0.5 * (h0 + h1))
    assert slope == pytest.approx(math.atan((h1 - h0) / profile.dx))
    assert facets.at(-1.0) == (float(profile.heights[0]), 0.0)


def test_a_wheel_pressed_on_flat_ground_stands_on_one_vane():
    facets = ref.Facets(build_profile(0))
    depth = 1e-5                       # 0.01 mm
    fx, fz, moment = ref.wheel_contact(facets, 1.0, ref.RADIUS - depth, 0.0, 0.0, 0.0, 0.0)
    assert fz == pytest.approx(1e5 * 0.01 ** 2.2)
    assert fx == pytest.approx(0.0, abs=1e-12) and moment == pytest.approx(0.0, abs=1e-12)
    # half a pitch on: the two vanes beside the bottom are off the ground
    assert ref.wheel_contact(facets, 1.0, ref.RADIUS - depth, 0.0, 0.0, 0.0,
                             math.pi / 12) == (0.0, 0.0, 0.0)
    # a driven wheel slipping on its vane: friction forward, a negative soil moment
    fx, fz, moment = ref.wheel_contact(facets, 1.0, ref.RADIUS - depth, 0.0, 0.0, 10.0, 0.0)
    assert fx > 0.0 and moment < 0.0
    assert fx == pytest.approx(0.1 * fz) and moment == pytest.approx(-ref.RADIUS * fx)


def test_peak_study_reads_step_means_and_samples():
    dt = 1e-4
    t = np.arange(0, 2.0 + dt / 2, dt)
    vz = 0.01 * np.sin(2 * np.pi * 2.0 * t)        # a = 0.04 pi cos(...): 0.126 m/s2
    figures = ref.peak_study(dt, vz, np.ones_like(t, dtype=bool))
    amplitude = 0.01 * 2 * np.pi * 2.0 / 9.80665
    assert figures["peak_internal_g"] == pytest.approx(amplitude, rel=1e-3)
    assert figures["peak_mean_1ms_g"] == pytest.approx(amplitude, rel=1e-3)
    assert figures["peak_mean_20ms_g"] < figures["peak_mean_1ms_g"]
    assert figures["dominant_hz"] == pytest.approx(2.0, abs=0.5)


def test_the_halving_check_runs_and_is_reported_per_case(tmp_path, capsys):
    """A short case (0.1 m of rough mare after 0.02 m of flat run, dt = 2e-4 s) through
    the command line with --check: each case is run again at dt/2 and its line, table
    row and JSON say by how much the internal-step peak moved and whether within 1 %."""
    import json

    code = ref.main(["--surface", "rough_mare", "--length", "0.1", "--settle", "0.02",
                     "--dt", "2e-4", "--check", "--out", str(tmp_path)])
    assert code == 0
    row, = json.loads((tmp_path / "rigid_reference.json").read_text())
    change = row["halved_step_peak_internal_g"] / row["peak_internal_g"] - 1.0
    assert row["halved_step_peak_change"] == pytest.approx(change, rel=1e-12)
    assert row["halved_step_within_tolerance"] == (abs(change) < 0.01)
    assert row["peak_internal_g"] > 0.05          # the vane strikes are there (g)
    out = capsys.readouterr().out
    assert f"{100 * change:+.2f} %" in out.splitlines()[0]
    assert out.splitlines()[0].startswith("rough_mare: peak ")
    table = (tmp_path / "rigid_reference.md").read_text().splitlines()
    assert table[2].startswith("| rough_mare |") and table[2].endswith(f"{100 * change:+.2f} % |")


def test_bad_section_length_is_a_command_line_error(tmp_path):
    with pytest.raises(SystemExit) as exc:
        ref.main(["--length", "0.05", "--out", str(tmp_path)])
    assert exc.value.code == 2
