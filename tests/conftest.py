"""Test setup: the source tree is importable without installation."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
for path in (ROOT / "fmus", ROOT):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

# the C sources of the FMU packages and of the master, compiled in place (the in-process
# models and the CSV writer use them)
from cosim.build import build_in_place, build_master, fmu_scripts  # noqa: E402

for _script in fmu_scripts().values():
    build_in_place(_script.parent)
build_master()

