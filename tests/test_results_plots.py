"""The PNGs of a run (cosim.outputs.run_plots.write_plots and its PlotProcess) on a synthetic record."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import master
from cosim.outputs import run_plots, run_summary
from cosim.outputs.plot_process import PLOT_GROUPS, PlotProcess, started_early

ROOT = Path(__file__).resolve().parent.parent

SCRIPT = """
import sys
sys.path.insert(0, "tests")
from test_results_plots import synthetic_result
from cosim.outputs import run_plots, run_summary
result = synthetic_result()
paths = run_plots.write_plots(result, run_summary.summary(result), sys.argv[1])
print(sorted(p.name for p in paths), "matplotlib.pyplot" in sys.modules)
"""


def test_four_pngs_without_pyplot(tmp_path):
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], capture_output=True,
                         text=True, check=True, cwd=ROOT)
    assert out.stdout.split("]")[-1].strip() == "False"  # no pyplot, no GUI backend lookup
    for name in ("acceleration", "spectrum", "profile", "forces"):
        png = (tmp_path / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
        width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
        assert (width, height) == (990, 660 if name == "forces" else 440)


def synthetic_result():
    columns = master.record_columns()
    n = 2000
    data = np.random.default_rng(1).normal(size=(n, len(columns)))
    data[:, 0] = np.arange(n) * 0.02
    for i in master.WHEELS:
        data[:, columns.index(f"rover.query[{i}].x")] = np.linspace(1.0 - 0.4 * i, 12.0, n)
        data[:, columns.index(f"wheel{i}.stiffness")] = -1.0   # no spring to bounce on
        data[:, columns.index(f"wheel{i}.unload.stiffness")] = 0.0
    return master.Result(master.Case(), columns, data, 2.0, 12.0)


class LightPlotProcess(PlotProcess):
    """A PlotProcess whose processes fail if they import cosim.master or fmpy."""
    CHILD = ("import sys\n"
             "sys.modules.update(dict.fromkeys(('cosim.master', 'fmpy'), None))\n"
             + PlotProcess.CHILD)


@pytest.fixture(params=[True, False], ids=["fork", "a process per group"])
def plot_process(request, monkeypatch):
    """LightPlotProcess with the groups drawn in forked copies of one process (where the
    platform can fork) or in a process per group."""
    if request.param and not hasattr(os, "fork"):
        pytest.skip("the platform cannot fork")
    monkeypatch.setattr(PlotProcess, "FORK", request.param)
    return request.param


def test_plot_process_draws_the_same_pngs_without_cosim_master(tmp_path, plot_process):
    result = synthetic_result()
    figures = run_summary.summary(result)
    plotter = LightPlotProcess()
    assert len(plotter._processes) == (1 if plot_process else len(PLOT_GROUPS))
    (tmp_path / "child").mkdir()
    (tmp_path / "here").mkdir()
    plotter.send(result, figures, tmp_path / "child")
    run_plots.write_plots(result, figures, tmp_path / "here")
    plotter.wait()
    for name in ("acceleration", "spectrum", "profile", "forces"):
        assert (tmp_path / "child" / f"{name}.png").read_bytes() == \
            (tmp_path / "here" / f"{name}.png").read_bytes()


def test_plot_process_failure_is_reported_and_an_unused_one_ends(tmp_path, plot_process):
    result = synthetic_result()
    plotter = LightPlotProcess()
    plotter.send(result, run_summary.summary(result), tmp_path / "missing")
    with pytest.raises(RuntimeError, match="the plots could not be drawn: .*missing"):
        plotter.wait()
    unused = LightPlotProcess()
    for process in unused._processes:
        process.stdin.close()
        assert process.wait(timeout=120) == 0


def test_a_failure_of_the_second_group_is_reported(tmp_path, plot_process):
    """The second group fails alone (in the forked copy where the platform can fork):
    its error is reported, the first group is drawn."""
    result = synthetic_result()
    (tmp_path / "spectrum.png").mkdir()
    plotter = LightPlotProcess()
    plotter.send(result, run_summary.summary(result), tmp_path)
    with pytest.raises(RuntimeError, match="the plots could not be drawn: "
                                           "IsADirectoryError.*spectrum.png"):
        plotter.wait()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "acceleration.png", "forces.png", "spectrum.png"]


def test_plots_can_be_drawn_by_name_and_an_unknown_name_is_refused(tmp_path):
    result = synthetic_result()
    figures = run_summary.summary(result)
    paths = run_plots.write_plots(result, figures, tmp_path, names=("spectrum.png",))
    assert [p.name for p in paths] == ["spectrum.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spectrum.png"]
    with pytest.raises(ValueError, match="unknown plots \\['speed.png'\\]"):
        run_plots.write_plots(result, figures, tmp_path, names=("speed.png",))


def test_figures_made_in_advance_give_the_same_pngs(tmp_path):
    """blank_figure with its ticks made before the data (what PlotProcess's process does
    while the co-simulation runs) draws the PNGs byte for byte as a figure made with
    the data."""
    result = synthetic_result()
    figures = run_summary.summary(result)
    (tmp_path / "plain").mkdir()
    (tmp_path / "blank").mkdir()
    plain = run_plots.write_plots(result, figures, tmp_path / "plain")
    blanks = run_plots.blank_figures(run_plots.PLOTS)
    assert len(blanks["spectrum.png"][0].axes[0].xaxis.minorTicks) == 40
    made = run_plots.write_plots(result, figures, tmp_path / "blank", blanks=blanks)
    assert blanks == {}  # every blank figure was used
    for a, b in zip(plain, made):
        assert a.name == b.name and a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("argv, early", [
    (["--surface", "rough_mare"], True),  # the default outputs: all, with the plots
    (["--outputs", "data"], False), (["--outputs=summary"], False), (["-h"], False)])
def test_the_plots_process_is_started_early_only_for_the_default_outputs(argv, early):
    plotter = started_early(argv)
    assert (plotter is not None) == early
    if plotter is not None:
        plotter.cancel()
        assert all(p.returncode is not None for p in plotter._processes)


def test_a_run_without_plots_cancels_the_early_process(monkeypatch):
    from cosim import run
    early = PlotProcess()
    monkeypatch.setattr(run, "EARLY_PLOTTER", early)
    assert run.take_plotter("data") is None
    assert run.EARLY_PLOTTER is None
    assert all(p.returncode is not None for p in early._processes)  # ended, not left running
    monkeypatch.setattr(run, "EARLY_PLOTTER", early)
    assert run.take_plotter("all") is early


def test_blank_figures_stop_when_the_run_has_come():
    asked = []

    def ready():
        asked.append(1)
        return len(asked) > 2
    blanks = run_plots.blank_figures(run_plots.PLOTS, ready=ready)
    assert list(blanks) == list(run_plots.PLOTS[:2])


def test_summary_json_is_strict_json_with_undefined_figures_as_null(tmp_path):
    """The synthetic record has no bounce mode (its mean stiffness is not positive) and
    spectral lines with no bin near them: their figures are nan in the summary, null in
    summary.json, which a strict parser reads; no RuntimeWarning on the way."""
    import json
    import math
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures = run_summary.summary(synthetic_result())
    assert math.isnan(figures["spectrum"]["bounce_mode_hz"])
    run_summary.write_summary(figures, tmp_path / "summary.json")

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")
    written = json.loads((tmp_path / "summary.json").read_text(), parse_constant=refuse)
    assert written["spectrum"]["bounce_mode_hz"] is None
    assert written["peak_az_g"] == figures["peak_az_g"]


#: Draws the synthetic run's PNGs into argv[1] with a LightPlotProcess made in a process
#: where argv[2] other threads run; prints the kind of its process and the PNGs.
IN_A_PROCESS_WITH_THREADS = """
import sys, threading
sys.path.insert(0, "tests")
from test_results_plots import LightPlotProcess, synthetic_result
from cosim.outputs import run_plots, run_summary
release = threading.Event()
waiting = [threading.Thread(target=release.wait) for _ in range(int(sys.argv[2]))]
for thread in waiting:
    thread.start()
plotter = LightPlotProcess()
(started,) = plotter._processes
result = synthetic_result()
plotter.send(result, run_summary.summary(result), sys.argv[1])
plotter.wait()
release.set()
import pathlib
print(type(started).__name__, sorted(p.name for p in pathlib.Path(sys.argv[1]).glob("*.png")))
"""


@pytest.mark.parametrize("threads, kind", [(0, "_Copy"), (1, "Popen")])
def test_the_plot_process_is_a_copy_of_a_process_without_other_threads(tmp_path, threads,
                                                                        kind):
    """Where the platform forks, the plot process is a forked copy of the run's process
    (no new interpreter to start), and a new Python where other threads run (the copy
    would hold their locks); both draw the run."""
    if not PlotProcess.FORK:
        pytest.skip("the platform does not fork")
    out = subprocess.run([sys.executable, "-c", IN_A_PROCESS_WITH_THREADS, str(tmp_path),
                          str(threads)], capture_output=True, text=True, check=True,
                         cwd=ROOT, timeout=300)
    assert out.stdout.strip().splitlines()[-1] == f"{kind} {sorted(run_plots.PLOTS)}"


def test_a_copy_that_is_never_sent_a_run_ends_and_one_killed_reports_its_signal():
    from cosim.outputs import plot_process
    if not PlotProcess.FORK:
        pytest.skip("the platform does not fork")
    code = "import sys\nsys.stdin.buffer.read()\nprint('x', file=sys.stderr)\n"
    copy = plot_process._Copy(code)
    with pytest.raises(subprocess.TimeoutExpired):
        copy.wait(timeout=0.2)
    copy.stdin.close()
    assert copy.wait(timeout=60) == 0
    assert copy.stderr.read() == b"x\n"
    killed = plot_process._Copy(code)
    killed.kill()
    assert killed.wait(timeout=60) == -9
