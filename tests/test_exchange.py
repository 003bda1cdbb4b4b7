"""The master's exchanges (cosim.master.EXCHANGES): its own Gauss-Seidel order and those of
the generic hosts (Jacobi, feedthrough), chosen with ``--exchange``, an experiment's
``exchange`` or Case.exchange. That the Jacobi exchange is the engines' own, number for
number, is tests/test_engines_ssp.py's and tests/test_spatial_engines.py's;
OMSimulator's fixed-step master, which gives the feedthrough exchange's numbers, is not
on the package index (docs/interoperability.md)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import master
from cosim.experiment.spec import SpecError, parse
from cosim.runs import default_folder

ROOT = Path(__file__).resolve().parent.parent
SHORT = ("--surface", "rough_mare", "--length", "0.3", "--speed", "800", "--quiet")


def run(*args):
    return subprocess.run([sys.executable, str(ROOT / "cosim" / "run.py")]
                          + [str(a) for a in args], capture_output=True, text=True,
                          timeout=600, cwd=ROOT)


#: A Gauss-Seidel step as _run lists it (before the end test, after it).
GAUSS_SEIDEL = ([("get", "rover", "r"), ("set", "terrain", "q"), ("step", "terrain"),
                 ("get", "terrain", "g"), ("set", "wheel1", "w"), ("step", "wheel1"),
                 ("get", "wheel1", "f")],
                [("set", "rover", "l"), ("step", "rover")])


def test_the_jacobi_exchange_gets_everything_then_sets_then_steps():
    """Every get before the end test, every set and step after it, each kind in its
    Gauss-Seidel order: so a set passes on what was got at t_k, never a value an
    instance stepped in the same communication step produced."""
    got, rest = master.exchange_calls(*GAUSS_SEIDEL, "jacobi")
    assert got == [("get", "rover", "r"), ("get", "terrain", "g"), ("get", "wheel1", "f")]
    assert rest == [("set", "terrain", "q"), ("set", "wheel1", "w"), ("set", "rover", "l"),
                    ("step", "terrain"), ("step", "wheel1"), ("step", "rover")]


def test_the_feedthrough_exchange_passes_every_value_then_steps():
    """The gets and sets in the Gauss-Seidel order (each output got after the inputs it
    depends on are set), then every step."""
    passed, rest = master.exchange_calls(*GAUSS_SEIDEL, "feedthrough")
    assert passed == [("get", "rover", "r"), ("set", "terrain", "q"), ("get", "terrain", "g"),
                      ("set", "wheel1", "w"), ("get", "wheel1", "f")]
    assert rest == [("set", "rover", "l"), ("step", "terrain"), ("step", "wheel1"),
                    ("step", "rover")]
    assert master.exchange_calls(*GAUSS_SEIDEL, "gauss-seidel") == GAUSS_SEIDEL


@pytest.mark.parametrize("exchange", master.EXCHANGES)
def test_each_exchange_gives_the_same_numbers_with_and_without_fmi(exchange):
    """The in-process backend evaluates the outputs at the inputs set before a get, as
    the FMUs do (which the feedthrough exchange relies on): bit for bit."""
    case = master.Case(surface="rough_mare", speed=800.0, length=0.2, exchange=exchange)
    fmi = master.simulate(case)
    direct = master.simulate(case, master.DirectBackend())
    assert fmi.columns == direct.columns
    assert np.array_equal(fmi.data, direct.data)


def rms_on_the_section(exchange, step):
    """RMS of chassis.az [m/s2] while the front wheel is on a 1 m rough-mare section at
    200 m/h."""
    result = master.simulate(master.Case(surface="rough_mare", speed=200.0, length=1.0,
                                         step=step, exchange=exchange))
    on = result["rover.query[1].x"] >= 2.0  # the 2 m run-in behind the front wheel
    return float(np.sqrt(np.mean(result["rover.chassis.az"][on] ** 2)))


def test_the_hosts_exchanges_converge_to_the_masters_as_the_step_shrinks():
    """Each exchange is a consistent coupling: its departure from Gauss-Seidel shrinks
    with the step (measured: Jacobi +5.0 % at 2.5 ms, -0.7 % at 0.3125 ms; feedthrough
    +21.8 % and -0.4 %, its rover rolling over a step on the memory of the step's start,
    docs/interoperability.md). Not step by step: the RMS of this short run moves by a
    few percent with any change (Jacobi +10.5 % at 1.25 ms, +4.4 % at 0.625 ms; Gauss-
    Seidel itself 0.145, 0.145, 0.158 and 0.142 m/s2 at the four steps)."""
    departures = {}
    for step in (0.0025, 0.0003125):
        own = rms_on_the_section("gauss-seidel", step)
        departures[step] = {e: abs(rms_on_the_section(e, step) / own - 1)
                            for e in ("jacobi", "feedthrough")}
    for exchange in ("jacobi", "feedthrough"):
        coarse, fine = departures[0.0025][exchange], departures[0.0003125][exchange]
        assert 0.0 < fine < 0.03 and fine < coarse / 2, departures


def test_an_unknown_exchange_is_named_with_the_valid_ones():
    with pytest.raises(ValueError, match="unknown exchange 'gs': valid exchanges are "
                                         "gauss-seidel, jacobi, feedthrough"):
        master.Case(exchange="gs").check()
    with pytest.raises(SpecError, match="unknown exchange 'gs'"):
        parse('[factors]\nexchange = ["gs"]\n')
    proc = run(*SHORT, "--exchange", "gs")
    assert proc.returncode == 2 and "invalid choice: 'gs'" in proc.stderr


def test_an_experiment_varies_the_exchange_and_keeps_the_gauss_seidel_keys():
    spec = parse('[fixed]\nlength = 1.0\n[factors]\nexchange = ["gauss-seidel", "jacobi"]\n')
    own, jacobi = (r.parameters for r in spec.runs())
    assert "exchange" not in own and jacobi["exchange"] == "jacobi"
    plain = next(parse('[fixed]\nlength = 1.0\n[factors]\nseed = [1]\n').runs())
    assert next(spec.runs()).key == plain.key
    case = master.Case(length=1.0)
    assert default_folder(case, "fmi") != default_folder(
        master.Case(length=1.0, exchange="jacobi"), "fmi")


def test_a_jacobi_run_says_so_and_reruns_bit_for_bit(tmp_path):
    proc = run(*SHORT, "--exchange", "jacobi", "--out", tmp_path / "a")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["exchange"] == "jacobi"
    words = summary["rerun"].split()
    assert words[words.index("--exchange") + 1] == "jacobi"
    again = run(*words[2:], "--quiet", "--out", tmp_path / "b")
    assert again.returncode == 0, again.stderr
    series = (tmp_path / "a" / "timeseries.csv").read_bytes()
    assert series == (tmp_path / "b" / "timeseries.csv").read_bytes()
    own = run(*SHORT, "--out", tmp_path / "c")
    assert own.returncode == 0, own.stderr
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["exchange"] == \
        "gauss-seidel"
    assert (tmp_path / "c" / "timeseries.csv").read_bytes() != series
