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
