"""The PNGs of a run (cosim.results.write_plots) on a synthetic record."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SCRIPT = """
import sys
import numpy as np
from cosim import master, results
columns = master.record_columns()
n = 2000
data = np.random.default_rng(1).normal(size=(n, len(columns)))
data[:, 0] = np.arange(n) * 0.02
for i in master.WHEELS:
    data[:, columns.index(f"rover.query[{i}].x")] = np.linspace(1.0 - 0.4 * i, 12.0, n)
result = master.Result(master.Case(), columns, data, 2.0, 12.0)
figures = results.summary(result)
paths = results.write_plots(result, figures, sys.argv[1])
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
