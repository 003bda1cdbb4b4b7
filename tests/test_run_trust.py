"""Results a user can trust (issue 15): every run says what it ran, never mixes with
another, fails cleanly."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUN = [sys.executable, str(ROOT / "cosim" / "run.py")]


def run(*args, cwd=None, **kwargs):
    return subprocess.run(RUN + [str(a) for a in args], capture_output=True, text=True,
                          cwd=cwd, timeout=600, **kwargs)


def one_line_error(proc, code=2):
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    return proc.stderr


# -- 1. a --set never relabels a run -----------------------------------------------------
@pytest.mark.parametrize("setting, option", [
    ("terrain.surface=3", "--surface"), ("terrain.seed=2", "--seed"),
    ("rover.speed_command=0.1", "--speed"), ("terrain.length=2", "--length"),
    ("wheels.soil.set=1", "--soil"), ("wheel2.soil.set=1", "--soil"),
])
def test_set_of_a_case_variable_is_refused(setting, option, tmp_path):
    proc = run("--length", "0.5", "--quiet", "--set", setting, "--out", tmp_path / "out")
    err = one_line_error(proc)
    assert f"is set by {option}: use {option} instead" in err
    assert not (tmp_path / "out").exists()


# -- 2. seeds are taken only in the FMI Integer range -------------------------------------
COMMANDS = {"run": RUN, "paper_cases": [sys.executable, "-m", "cosim.paper_cases"],
            "terrain": [sys.executable, "-m", "cosim.terrain", "--surface", "rough_mare"],
            "lunar_terrain": [sys.executable, "-m", "cosim.lunar_terrain"]}


def command(name, *args, **kwargs):
    return subprocess.run(COMMANDS[name] + [str(a) for a in args], capture_output=True,
                          text=True, cwd=ROOT, timeout=600, **kwargs)


@pytest.mark.parametrize("name", list(COMMANDS))
@pytest.mark.parametrize("seed", ["4294967297", "2147483648", "-1"])
def test_seed_out_of_the_fmi_integer_range_is_refused(name, seed, tmp_path):
    proc = command(name, "--seed", seed, "--out", tmp_path / "out")
    err = one_line_error(proc)
    assert f"seed {seed} is out of range: must be an integer in [0, 2147483647]" in err
    assert not (tmp_path / "out").exists()
