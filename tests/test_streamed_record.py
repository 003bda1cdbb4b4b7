"""The record streamed out as the run goes (issue 25): cosim.outputs.stats gathers what
the summary and plots need in pieces, with the figures of the whole record; the time
series files (CSV and Parquet) are those of the kept record; the memory does not grow
with the run's length."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from cosim import analysis, master
from cosim.outputs import run_plots, run_summary, time_series
from cosim.outputs import stats
from cosim.outputs.record import StreamedRecord

ROOT = Path(__file__).resolve().parent.parent
RUN = [sys.executable, str(ROOT / "cosim" / "run.py")]


def pieces(x, rng, most=5000):
    """``x`` cut at random places."""
    cuts = np.sort(rng.integers(0, len(x), size=max(1, len(x) // most * 3)))
    return np.split(x, cuts)


# -- the pieces ------------------------------------------------------------------------
def test_spectrum_of_a_short_signal_is_the_whole_records_bit_for_bit():
    rng = np.random.default_rng(3)
    x = rng.normal(size=40_001)
    spectrum = stats.Spectrum(0.0025, segment=2 ** 16)
    for part in pieces(x, rng):
        spectrum.add(part)
    f, amp = spectrum.amplitude()
    f0, amp0 = analysis.amplitude_spectrum(x, 0.0025)
    assert spectrum.whole and np.array_equal(f, f0) and np.array_equal(amp, amp0)
    assert spectrum.band_rms(1.0, 50.0) == analysis.band_rms(x, 0.0025, 1.0, 50.0)


def test_spectrum_beyond_its_segment_is_welchs_average():
    """Beyond the segment: scipy.signal.welch's average (Hann, half overlap, each segment
    less its mean) in amplitude (A^2 = 2 Pxx), a sine still its amplitude, the band RMS
    of white noise its standard deviation."""
    rng = np.random.default_rng(4)
    dt, segment, n = 0.01, 4096, 4096 * 9 + 1000
    t = np.arange(n) * dt
    sine = 0.3 * np.sin(2 * np.pi * (100 / (segment * dt)) * t)   # on a bin
    x = sine + rng.normal(scale=0.05, size=n)
    spectrum = stats.Spectrum(dt, segment=segment)
    for part in pieces(x, rng):
        spectrum.add(part)
    f, amp = spectrum.amplitude()
    fw, pxx = signal.welch(x, fs=1 / dt, window="hann", nperseg=segment,
                           noverlap=segment // 2, detrend="constant", scaling="spectrum")
    assert not spectrum.whole and spectrum.segments == (n - segment) // (segment // 2) + 1
    assert np.array_equal(f, fw)
    assert np.allclose(amp[1:-1] ** 2, 2 * pxx[1:-1], rtol=1e-9)
    assert amp[100] == pytest.approx(0.3, rel=0.02)
    noise = stats.Spectrum(dt, segment=segment)
    noise.add(rng.normal(scale=2.0, size=200_000))
    assert noise.band_rms(0.0, np.inf) == pytest.approx(2.0, rel=0.02)


def test_window_means_in_pieces_give_the_whole_records_peak():
    rng = np.random.default_rng(5)
    t = np.arange(3, 20_003) * 0.0025
    x = rng.normal(size=t.size)
    keep = np.ones(t.size, dtype=bool)
    keep[:1001] = False
    keep[9000:9013] = False   # a gap, as a mask that drops rows
    expected = analysis.peak(analysis.window_means(t[keep], x[keep], 0.0025, 0.02)[1])
    means = stats.WindowMeans(0.0025, 0.02)
    for tp, xp, kp in zip(*(pieces(a, np.random.default_rng(6)) for a in (t, x, keep))):
        means.add(tp[kp], xp[kp])
    assert means.peak == expected


def test_traces_of_a_long_run_keep_every_bins_extremes():
    rng = np.random.default_rng(7)
    n = 10_000
    columns = {"time": np.arange(n) * 0.1}
    names = stats.traces_of((1, 2, 3))
    for x, y in names.values():
        columns.setdefault(x, np.sort(rng.normal(size=n)))
        columns.setdefault(y, rng.normal(size=n))
    short = stats.Traces(n, names, bins=n)     # every row
    long = stats.Traces(n, names, bins=64)     # 157 rows a bin
    for start in range(0, n, 999):
        part = {c: v[start:start + 999].copy() for c, v in columns.items()}
        short.add(part)
        long.add(part)
    long.finish()
    short.finish()
    x, y = short.trace("az")
    assert np.array_equal(x, columns["time"]) and np.array_equal(y, columns["rover.chassis.az"])
    x, y = long.trace("az")
    b = long.bin_rows
    assert b == 157 and len(y) == 2 * (-(-n // b))
    az = columns["rover.chassis.az"]
    for k in range(0, n, b):
        assert {az[k:k + b].min(), az[k:k + b].max()} == set(y[2 * (k // b):2 * (k // b) + 2])
    assert np.all(np.diff(x) >= 0)             # in time order


# -- the run ---------------------------------------------------------------------------
CASE = master.Case(surface="rough_mare", length=1.0, speed=200.0)


@pytest.fixture(scope="module")
def kept_and_streamed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("streamed")
    kept = master.simulate(CASE, master.FmiBackend())
    streamed = master.simulate(CASE, master.FmiBackend(),
                               record=StreamedRecord(folder, CASE, "both"))
    return kept, streamed, folder


def test_streamed_run_gives_the_kept_runs_figures_and_files(kept_and_streamed, tmp_path):
    import pyarrow.parquet as pq

    kept, streamed, folder = kept_and_streamed
    assert streamed.data is None and len(kept.data) > 2 * stats.RECORD_CHUNK
    assert run_summary.summary(streamed) == run_summary.summary(kept)
    time_series.write_table(tmp_path / "kept.csv", time_series.csv_header(kept.columns), kept.data)
    assert (folder / "timeseries.csv").read_bytes() == (tmp_path / "kept.csv").read_bytes()
    table = pq.read_table(folder / "timeseries.parquet")
    assert table.column_names == kept.columns
    assert np.array_equal(np.column_stack([c.to_numpy() for c in table.columns]), kept.data)
    assert table.schema.field("rover.chassis.az").metadata == {b"unit": b"m/s2"}
    with pytest.raises(ValueError, match="streamed out"):
        streamed["time"]


def test_streamed_run_draws_the_kept_runs_plots(kept_and_streamed, tmp_path):
    kept, streamed, _ = kept_and_streamed
    figures = run_summary.summary(kept)
    for name, result in (("kept", kept), ("streamed", streamed)):
        run_plots.write_plots(result, figures, tmp_path / name if
                            (tmp_path / name).mkdir() is None else None)
    for png in run_plots.PLOTS:
        assert (tmp_path / "kept" / png).read_bytes() == (tmp_path / "streamed" / png).read_bytes()


def run(*args, **kwargs):
    return subprocess.run([*RUN, *map(str, args)], capture_output=True, text=True, cwd=ROOT,
                          **kwargs)


def test_run_writes_the_time_series_format_asked_for(tmp_path):
    proc = run("--surface", "flat", "--length", "0.3", "--speed", "800", "--quiet",
               "--outputs", "data", "--timeseries", "parquet", "--out", tmp_path / "p")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == ["summary.json",
                                                                  "timeseries.parquet"]
    proc = run("--surface", "flat", "--outputs", "summary", "--timeseries", "csv",
               "--out", tmp_path / "s")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "--outputs summary does not write" in proc.stderr and not (tmp_path / "s").exists()


def test_run_refuses_a_time_series_larger_than_the_free_disk(tmp_path, monkeypatch, capsys):
    import shutil
    from collections import namedtuple

    from cosim import run as run_module
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**9, 10**9 - 10**6, 10**6))
    assert run_module.main(["--surface", "flat", "--length", "0.3", "--direct",
                            "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: the run's time series (timeseries.csv) needs about")
    assert "0.000931 GiB free" in err and not (tmp_path / "out").exists()
    assert "(--timeseries parquet, or --outputs summary)" in err
    # asked for the Parquet file already, the advice is what is left
    assert run_module.main(["--surface", "flat", "--length", "0.3", "--direct",
                            "--timeseries", "parquet", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: the run's time series (timeseries.parquet) needs about")
    assert "write less (--outputs summary) or raise --step" in err


def test_run_names_the_missing_parquet_library(tmp_path):
    code = ("import sys; sys.modules['pyarrow'] = None; sys.argv = sys.argv[1:]\n"
            "import runpy; runpy.run_path(sys.argv[0], run_name='__main__')")
    proc = subprocess.run([sys.executable, "-c", code, str(ROOT / "cosim" / "run.py"),
                           "--surface", "flat", "--timeseries", "parquet",
                           "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2, proc.stderr
    assert 'needs pyarrow: pip install -e ".[parquet]"' in proc.stderr


def test_failed_run_says_where_its_streamed_record_is(tmp_path):
    """The soil of tests/test_run_cli.py's failing run: the record up to the failure went
    into both files as the run went; without a time series file nothing is promised."""
    soft = ("--surface", "flat", "--length", "0.5", "--set", "wheels.soil.kphi=2000",
            "--set", "wheels.soil.kc=0", "--quiet")
    proc = run(*soft, "--outputs", "data", "--timeseries", "both", "--out", tmp_path / "f")
    assert proc.returncode == 1
    assert proc.stderr.splitlines()[1] == (
        f"the time series up to the failure is in {tmp_path / 'f' / 'timeseries.csv'} and "
        f"{tmp_path / 'f' / 'timeseries.parquet'}")
    assert json.loads((tmp_path / "f" / "summary.json").read_text())["status"] == "failed"
    proc = run(*soft, "--outputs", "summary", "--out", tmp_path / "s")
    assert proc.returncode == 1 and proc.stderr.count("\n") == 1
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["summary.json"]


@pytest.mark.parametrize("plots", [True, False])
def test_the_statistics_memory_does_not_grow_with_the_run(monkeypatch, plots):
    """RunStats over 4 times the rows, past its whole spectrum and its every-row traces
    (shrunk here to 2^13 samples and 2^12 bins): the same peak of allocated memory
    within 15 % (tracemalloc); without plots, no traces at all."""
    import tracemalloc
    monkeypatch.setattr(stats, "SPECTRUM_SEGMENT", 2 ** 13)
    monkeypatch.setattr(stats, "PLOT_BINS", 2 ** 12)
    columns = master.record_columns()
    chunk = np.random.default_rng(8).normal(size=(stats.RECORD_CHUNK, len(columns)))
    chunk[:, columns.index("rover.query[1].x")] = 5.0      # in the window

    def peak(chunks):
        tracemalloc.start()
        gathered = stats.RunStats(columns, 0.0025, 2.0, [0.02] * 3, chunks * len(chunk), 0.02,
                                  traces=plots)
        for k in range(chunks):
            chunk[:, 0] = (np.arange(len(chunk)) + k * len(chunk)) * 0.0025
            gathered.add(chunk)
        gathered.finish()
        used = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert (gathered.traces is None) is not plots
        assert not gathered.spectra["rover.chassis.az"].whole
        return used

    short, long = peak(16), peak(64)
    assert long <= 1.15 * short, (short, long)
