"""Test setup: the source tree is importable without installation; the processes the
tests start keep their temporary files in the session's folder."""
import os
import sys
from pathlib import Path

import pytest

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


@pytest.fixture(scope="session", autouse=True)
def _temporary_folder_of_the_session(tmp_path_factory):
    """TMPDIR of the processes the tests start: a folder of the session's basetemp,
    which pytest removes with its old basetemps. Ecos (ecospy and its ecos program)
    unpacks each SSP it opens into TMPDIR/ecos_ssp_<uuid> and never removes it: 1.9 MB
    an archive, some 60 MB a run of the suite left in /tmp."""
    folder = tmp_path_factory.mktemp("tmpdir")
    saved = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = str(folder)
    yield folder
    if saved is None:
        del os.environ["TMPDIR"]
    else:
        os.environ["TMPDIR"] = saved
