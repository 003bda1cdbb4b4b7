"""The spatial system as an SSP archive (issue 28) in engines we did not write: libcosim
(libcosimpy) and Ecos (ecospy) run it at its declared step and give our master's
numbers in their (Jacobi) exchange, which is within 10 % in peak and 5 % in RMS of the
centroid's vertical acceleration of the master's own over the analysis window; `python -m cosim.ssp check` and `python cosim/run.py --ssp` take it.
Each engine runs in its own process (tests/test_engines_ssp.py's runners)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import master
from cosim.ssp.cases import standard_step
from cosim.ssp.rover import simulate_ssp
from cosim.ssp.write import write_ssp
from test_engines_ssp import STOP, WINDOW, engine_env

ROOT = Path(__file__).resolve().parent.parent
SET = "rough_mare_200"
PEAK_TOLERANCE, RMS_TOLERANCE = 0.10, 0.05


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    case = master.Case(surface="rough_mare", speed=200.0, length=1.0, seed=1,
                       step=standard_step(), rover="spatial")
    return write_ssp(tmp_path_factory.mktemp("spatial") / "spatial.ssp", {SET: case})


def window_figures(t, az):
    inside = (t >= WINDOW[0] - 1e-9) & (t <= WINDOW[1] + 1e-9)  # the times as summed
    return float(np.sqrt(np.mean(az[inside] ** 2))), float(np.max(np.abs(az[inside])))


@pytest.fixture(scope="module")
def ours(archive):
    """{exchange: (RMS, peak) of chassis.az over WINDOW} of our master in its own
    exchange and in the engines' (cosim.master.EXCHANGES)."""
    figures = {}
    for exchange in ("gauss-seidel", "jacobi"):
        _, result = simulate_ssp(archive, SET, max_time=STOP, exchange=exchange)
        assert result.case.rover == "spatial" and result.case.step == standard_step()
        figures[exchange] = window_figures(result["time"], result["rover.chassis.az"])
    return figures


#: Relative: the engines against our master in their (Jacobi) exchange, the same calls in
#: the same order (tests/test_engines_ssp.py's SAME_EXCHANGE).
SAME_EXCHANGE = 1e-6


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_an_engine_runs_the_spatial_archive_as_our_master_does(archive, ours, engine, tmp_path):
    out = tmp_path / f"{engine}.npz"
    proc = subprocess.run([sys.executable, str(ROOT / "tests" / "test_engines_ssp.py"), "run",
                           engine, str(archive), SET, repr(standard_step()), str(out)],
                          env=engine_env(), capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    data = np.load(out)
    rms, peak = window_figures(data["t"], data["y"][:, 1])  # chassis.az
    assert rms == pytest.approx(ours["jacobi"][0], rel=SAME_EXCHANGE)
    assert peak == pytest.approx(ours["jacobi"][1], rel=SAME_EXCHANGE)


def test_the_spatial_masters_two_exchanges_agree(ours):
    jacobi, own = ours["jacobi"], ours["gauss-seidel"]
    assert jacobi[0] == pytest.approx(own[0], rel=RMS_TOLERANCE)
    assert jacobi[1] == pytest.approx(own[1], rel=PEAK_TOLERANCE)


def test_the_spatial_archive_is_checked_and_runs_from_the_command_line(archive, tmp_path):
    check = subprocess.run([sys.executable, "-m", "cosim.ssp", "check", str(archive)],
                           cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, check.stderr
    assert "9 components, 294 connections" in check.stdout
    run = subprocess.run([sys.executable, "cosim/run.py", "--ssp", str(archive),
                          "--outputs", "summary", "--out", str(tmp_path / "run")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    figures = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert figures["rover"] == "spatial" and figures["backend"] == "ssp"
    assert "peak_roll_deg" in figures
