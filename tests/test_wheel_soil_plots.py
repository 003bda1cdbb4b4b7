"""The "for people" command writes its PNGs and the comparison table, and the steady
state it uses is the FMU model's in the single-wheel rig at the rover's load."""
import dataclasses
import math

import pytest

from cosim.studies import wheel_soil_plots as plots
from wheel_soil.bekker import static_sinkage
from wheel_soil.interaction import DING_2011
from wheel_soil.performance import rigid_wheel_performance, steady_model
from wheel_soil.soils import SOIL_SETS


def test_command_writes_the_figures_and_the_table(tmp_path, capsys):
    assert plots.main(["--out", str(tmp_path)]) == 0
    for name in ("drawbar_pull_vs_slip.png", "thrust_breakdown_vs_sinkage.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    table = (tmp_path / "comparison.md").read_text()
    assert table in capsys.readouterr().out
    assert "| sinkage [mm] | 8.05 | 8.35 |" in table


def test_bad_soil_name_is_a_command_line_error(tmp_path):
    with pytest.raises(SystemExit) as exit_info:
        plots.main(["--out", str(tmp_path), "--soil", "cheese"])
    assert exit_info.value.code == 2


def test_steady_states_carry_the_load_at_the_bekker_sinkage():
    """At zero slip the vaned wheel carries the load at Bekker's sinkage with the
    zero-slip exponent n + dn0 (a vane-centred angle has it exactly; the mean over the
    pitch is within the vane ripple)."""
    soil = SOIL_SETS["lrv_medium"]
    wheel = plots.default_wheel()
    vaned = plots.vaned_wheel_performance(steady_model(wheel, soil, False), plots.LOAD, 0.0)
    assert plots.LOAD == pytest.approx(32.4)
    assert vaned.normal_force == pytest.approx(32.4, rel=1e-9)
    at_rest = dataclasses.replace(soil, n=soil.n + DING_2011.n0_shift)
    assert vaned.sinkage == pytest.approx(static_sinkage(32.4, at_rest, 0.1225, 0.30), rel=0.05)
    # without bulldozing the drawbar pull is the thrust less the compaction resistance;
    # at zero slip with the tip radius, the thrust is the braking where the contact
    # radius is shorter, small
    assert vaned.drawbar_pull == pytest.approx(vaned.thrust - vaned.compaction, rel=1e-12)
    assert abs(vaned.thrust) < 0.1 * vaned.compaction
    rigid = rigid_wheel_performance(plots.LOAD, 0.2, soil, 0.14, 0.30)
    length = 0.15 * math.acos(1 - rigid.sinkage / 0.15)
    assert rigid.thrust_max == pytest.approx(0.14 * length * 170.0 + 32.4 * math.tan(soil.phi))
    assert rigid.drawbar_pull == pytest.approx(rigid.thrust - rigid.compaction - rigid.bulldozing)
