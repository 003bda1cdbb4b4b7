"""The model against the published single-wheel tests (python -m cosim.validation) and
the climbable grade (python -m cosim.climb): the data file as carried over, the tables
of docs/validation.md as the command makes them, the fit reproducing the FMU's defaults,
and the grade meeting DP/N = tan(theta)."""
import math
from pathlib import Path

import pytest

from cosim.studies import climb, validation
from cosim.studies.single_wheel import ROVER_LOAD, semistep_wheel, steady_state
from wheel_soil.contact import WheelSoilModel
from wheel_soil.interaction import DING_2011
from wheel_soil.soils import SOIL_SETS

DOCS = Path(__file__).resolve().parent.parent / "docs" / "validation.md"


def test_the_data_file_carries_the_ding_series_with_their_source():
    series = validation.load_series()
    assert set(series) == {"ding2011_lugged", "ding2011_smooth"}
    lugged = {r["slip"]: r for r in series["ding2011_lugged"]}
    assert [lugged[s]["drawbar_pull_n"] for s in (0.1, 0.2, 0.3, 0.4, 0.6)] == [
        14.0, 20.0, 22.0, 23.0, 24.5]
    assert lugged[0.6]["sinkage_m"] == 0.027 and lugged[0.4]["torque_nm"] == 6.3
    assert all(r["status"] == "digitised_approx" for rows in series.values() for r in rows)
    header = validation.DATA.read_text().splitlines()[:3]
    assert "roverdevkit" in header[1] and "APPROXIMATE" in header[1]


def test_docs_tables_are_what_the_command_makes(tmp_path):
    assert validation.main(["--out", str(tmp_path)]) == 0
    text = (tmp_path / "validation.md").read_text()
    assert text in DOCS.read_text()
    assert (tmp_path / "validation_ding2011.png").read_bytes()[:4] == b"\x89PNG"
    # before the calibrated laws the drawbar pull missed by more than 0.1 W on each series
    table, _ = validation.comparison(validation.load_series())
    for key in ("ding2011_lugged", "ding2011_smooth"):
        assert table["before"][key]["drawbar_pull_n"] > 0.1 * 80.0
        after = table["after (the FMU's defaults, with memory)"][key]
        assert after["drawbar_pull_n"] <= 0.05 * 80.0 and after["sinkage_m"] <= 3.0


def test_the_fit_reproduces_the_fmus_defaults():
    fitted = validation.fit(validation.load_series())
    for field in DING_2011._fields:
        assert getattr(fitted, field) == pytest.approx(getattr(DING_2011, field), rel=2e-3)


def test_the_climbable_grade_meets_the_slope_requirement():
    model = WheelSoilModel(semistep_wheel(), SOIL_SETS["lrv_medium"], 5.0, 0.01)
    speed = 200.0 / 3600.0
    theta = climb.climbable_grade(model, ROVER_LOAD, 0.3, speed)
    normal = ROVER_LOAD * math.cos(theta)
    state = steady_state(model, normal, 0.3, speed)
    assert state.drawbar_pull / normal == pytest.approx(math.tan(theta), rel=1e-8)
    assert math.radians(10.0) < theta < math.radians(30.0)
    assert climb.climbable_grade(model, ROVER_LOAD, 0.6, speed) > theta


def test_climb_command_writes_the_plot_and_the_table(tmp_path, capsys):
    assert climb.main(["--out", str(tmp_path)]) == 0
    assert (tmp_path / "climb_grade.png").read_bytes()[:4] == b"\x89PNG"
    rows = (tmp_path / "climb_grade.csv").read_text().splitlines()
    assert len(rows) == 1 + len(climb.SLIPS)
    assert "| 0.30 |" in capsys.readouterr().out


def test_the_lug_tips_alone_cannot_carry_the_measured_wheel():
    """The issue's premise, one or two tips carry the load, held against Ding's lugged
    wheel (one or two lugs in its contact): on its tips alone (Bekker's plate law on
    each tip's footprint) it would sink 12.3 mm, past its 10 mm lugs, where 4.5 to 7.5 mm
    were measured with the rim out of the soil; the model's rim at the tip circle is
    within 2.6 mm of those."""
    series = validation.load_series()
    rows = series["ding2011_lugged"]
    bearing = validation.tip_bearing(rows)
    assert [b[0] for b in bearing] == [0.0, 0.1, 0.2]          # the rim out of the soil
    for slip, measured, load, carrying in bearing:
        assert load < 0.5 * 80.0                                  # the tips carry < half
        assert carrying > 1.6 * measured and carrying > 0.010     # past the lugs
    table, states = validation.comparison(series)
    after = states["after (the FMU's defaults, with memory)", "ding2011_lugged"]
    for state, row in zip(after, rows[:3]):
        assert abs(state.sinkage - row["sinkage_m"]) < 2.6e-3


def test_tip_load_is_the_issues_hand_calculation():
    """One 4 mm x 122.5 mm tip of the semistep wheel at 9 mm on lrv_medium: (kc / t +
    kphi) z^n t b = (1400 / 0.004 + 820000) 0.009 0.004 0.1225 = 5.2 N, the issue's
    "about 5 N"; averaged over the vane phase, with the tip's neighbours out of the
    soil and the tip at the bottom only part of the time, 4.5 N."""
    from cosim.studies.single_wheel import semistep_wheel
    from wheel_soil.soils import SOIL_SETS
    soil = SOIL_SETS["lrv_medium"]
    single = (soil.kc / 0.004 + soil.kphi) * 0.009 * 0.004 * 0.1225
    assert single == pytest.approx(5.16, abs=0.01)
    assert 4.0 < validation.tip_load(semistep_wheel(), soil, 0.009) < single
