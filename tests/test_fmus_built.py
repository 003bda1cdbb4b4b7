"""Every built FMU validates, all load together in one process, instances are
independent, and each FMU runs in a fresh Python environment without this project."""
import os
import subprocess
import sys
import textwrap
import venv
from pathlib import Path

import pytest
from fmpy.validation import validate_fmu

from cosim import build
from cosim.build import ensure_all, ensure_fmu, fmu_scripts
from cosim.fmi_host import FmuInstance
from cosim.master import INSTANCES


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_fmu_validates(model):
    assert validate_fmu(str(ensure_fmu(model))) == []


def test_fmu_is_reused_while_sources_are_unchanged():
    path = ensure_fmu("TerrainProfile")
    before = path.stat().st_mtime_ns
    assert ensure_fmu("TerrainProfile").stat().st_mtime_ns == before


def test_the_same_sources_build_the_same_bytes():
    """Issue 25, defect 16: every build had another SHA-256 (pythonfmu's time-based
    GUID, the generation time, the zip entries' times, the win64 DLL's link time and
    path-hashed image base), so summary.json's FMU hashes changed without a change of
    model."""
    import hashlib
    from lxml import etree
    # two builds here (the FMU found built may come from another test's conditions,
    # such as one without the cross compiler)
    first = hashlib.sha256(ensure_fmu("TerrainProfile", force=True).read_bytes()).hexdigest()
    path = ensure_fmu("TerrainProfile", force=True)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == first
    import zipfile
    with zipfile.ZipFile(path) as archive:
        root = etree.fromstring(archive.read("modelDescription.xml"))
        assert {info.date_time for info in archive.infolist()} == {build.ENTRY_TIME}
    assert root.get("generationDateAndTime") is None
    assert root.get("guid") == str(build.uuid.uuid5(
        build.GUID_NAMESPACE, f"TerrainProfile {build.source_hash(fmu_scripts()['TerrainProfile'])}"))


def test_a_damaged_fmu_is_rebuilt():
    """Issue 25, defect 2: a truncated or altered build/fmus/*.fmu was never rebuilt (the
    check looked only at the sources' hash): a BadZipFile at the next run."""
    import zipfile
    path = ensure_fmu("WheelSoil")
    good = path.read_bytes()
    middle = len(good) // 2
    for damaged in (good[:middle], good[:middle] + bytes([good[middle] ^ 0xFF]) + good[middle + 1:]):
        path.write_bytes(damaged)
        rebuilt = ensure_fmu("WheelSoil")
        with zipfile.ZipFile(rebuilt) as archive:
            assert archive.testzip() is None
        assert validate_fmu(str(rebuilt)) == []


def test_an_in_place_library_is_rebuilt_when_a_header_it_includes_changes(tmp_path):
    """A package's compiled twin (the direct coupling's, the tests') follows the headers
    its sources include, as rover_loads.h: it had been checked against its .c alone, and
    a changed header left the in-process rover on the old C code (found 2026-12-24)."""
    import ctypes
    (tmp_path / "law.h").write_text("static double law(void) { return 1.0; }\n")
    (tmp_path / "twin.c").write_text('#include "law.h"\ndouble value(void) { return law(); }\n')
    library, = build.build_in_place(tmp_path)
    assert ctypes.CDLL(str(library)).value is not None
    first = library.stat().st_mtime_ns
    (tmp_path / "law.h").write_text("static double law(void) { return 2.0; }\n")
    later = first + 10**9
    os.utime(tmp_path / "law.h", ns=(later, later))
    rebuilt, = build.build_in_place(tmp_path)
    assert rebuilt.stat().st_mtime_ns > first
    value = ctypes.CDLL(str(rebuilt.rename(tmp_path / "twin2.so"))).value
    value.restype = ctypes.c_double
    assert value() == 2.0
    # and not again while nothing changed
    os.replace(tmp_path / "twin2.so", rebuilt)
    os.utime(rebuilt, ns=(later + 10**9, later + 10**9))
    build.build_in_place(tmp_path)
    assert rebuilt.stat().st_mtime_ns == later + 10**9


def test_all_fmus_load_and_step_together():
    instances = [FmuInstance(ensure_fmu(fmu), name) for name, fmu in INSTANCES.items()]
    try:
        for inst in instances:
            inst.initialize()
        for inst in instances:
            inst.step(0.0, 0.01)
    finally:
        for inst in instances:
            inst.close()


def terrain_heights(seed, *others):
    """Heights at fixed abscissae from a TerrainProfile with ``seed`` while ``others``
    instances with other seeds live and step in the same process."""
    fmu = ensure_fmu("TerrainProfile")
    insts = [FmuInstance(fmu, f"t{s}") for s in (seed,) + others]
    try:
        for inst, s in zip(insts, (seed,) + others):
            inst.initialize({"surface": 2, "seed": s})
            inst.set({"x[1]": 3.0, "x[2]": 4.0, "x[3]": 5.5})
            inst.step(0.0, 0.01)
        return [tuple(i.get(["height[1]", "height[2]", "height[3]"])) for i in insts]
    finally:
        for inst in insts:
            inst.close()


def test_two_instances_with_different_parameters_are_independent():
    alone_1 = terrain_heights(1)[0]
    alone_2 = terrain_heights(2)[0]
    together = terrain_heights(1, 2)
    assert alone_1 != alone_2
    assert together == [alone_1, alone_2]


@pytest.fixture(scope="module")
def fresh_python(tmp_path_factory):
    """A new virtual environment with the FMUs' third-party packages (numpy, scipy,
    pymunk, mujoco) and fmpy only."""
    env_dir = tmp_path_factory.mktemp("venv")
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "numpy", "scipy", "pymunk",
                    "mujoco", "fmpy"], check=True, timeout=600)
    return python


def test_fmus_are_self_contained(fresh_python, tmp_path):
    paths = ensure_all()
    script = textwrap.dedent("""
        import sys
        from fmpy import simulate_fmu
        try:
            import cosim  # noqa: F401
        except ImportError:
            pass
        else:
            sys.exit("the project is importable in the fresh environment")
        for path in sys.argv[1:]:
            # TerrainProfile a second time, on the landing area (its sub-package): the
            # second simulate_fmu finds terrain_profile imported from the extraction that
            # fmpy removed after the first
            runs = [{}, {"surface": 6, "length": 5.0}] if "TerrainProfile" in path else [{}]
            for values in runs:
                simulate_fmu(path, stop_time=0.05, step_size=0.01, start_values=values)
                print("ran", path)
    """)
    run = subprocess.run([str(fresh_python), "-c", script] + [str(p) for p in paths.values()],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300,
                         env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.count("ran ") == len(paths) + 1


def _shipped_modules(fmu_path):
    """Dotted names of the Python modules an FMU ships in resources/ (put on sys.path)."""
    import zipfile
    with zipfile.ZipFile(fmu_path) as fmu:
        files = [n.removeprefix("resources/") for n in fmu.namelist()
                 if n.startswith("resources/") and n.endswith(".py")]
    return {f.removesuffix(".py").removesuffix("/__init__").replace("/", ".") for f in files}


def test_module_names_are_unique_across_fmus():
    """Module names are global in one process: two FMUs shipping the same module name
    would import one's copy for both (pythonfmu puts resources/ on sys.path; its issue
    228). Only pythonfmu itself, the same package in each, may repeat."""
    shipped = {name: _shipped_modules(path) for name, path in ensure_all().items()}
    assert "terrain_profile.landing_area.craters" in shipped["TerrainProfile"]
    seen = {}
    for name, modules in sorted(shipped.items()):
        for module in modules:
            if module.split(".")[0] != "pythonfmu":
                assert module not in seen, f"{module} is in {seen.get(module)} and {name}"
                seen[module] = name


def test_fmu_packages_import_their_modules_when_loaded():
    """No import inside a function of an FMU's Python: a host that loads an FMU again in
    one process after deleting the first extraction (fmpy's simulate_fmu) finds the
    package's modules only in sys.modules, so a module first imported on demand, after
    the first run, is not found (the landing area was)."""
    import ast

    late = []
    for script in fmu_scripts().values():
        for source in sorted(script.parent.rglob("*.py")):
            for node in ast.walk(ast.parse(source.read_text(), str(source))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    late += [f"{source}:{inner.lineno}" for inner in ast.walk(node)
                             if isinstance(inner, (ast.Import, ast.ImportFrom))]
    assert not late, f"imports inside functions: {late}"


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_documentation_is_the_readme_as_html_with_no_link_out_of_the_fmu(model):
    """documentation/index.html renders the readme (headings, tables, code), and every
    relative link or image in it points at a file inside the FMU."""
    import posixpath
    import zipfile

    from lxml import etree

    with zipfile.ZipFile(ensure_fmu(model)) as fmu:
        names = set(fmu.namelist())
        page = etree.fromstring(fmu.read("documentation/index.html"), etree.HTMLParser())
    readme = fmu_scripts()[model].parent / "readme.md"
    first_heading = next(line for line in readme.read_text().splitlines()
                         if line.startswith("#")).lstrip("# ").strip()
    assert page.findtext(".//title") == model
    assert "".join(page.find(".//h1").itertext()).strip() == first_heading
    assert page.find(".//table") is not None  # every readme has its variables' tables
    assert "| ---" not in etree.tostring(page, encoding="unicode")  # no raw Markdown table
    for element, attribute in (("a", "href"), ("img", "src"), ("link", "href")):
        for node in page.iter(element):
            target = node.get(attribute, "")
            if target and not target.startswith(("http:", "https:", "mailto:", "#")):
                assert posixpath.normpath(f"documentation/{target}") in names, target


COMPILES = textwrap.dedent("""
    import sys, importlib._bootstrap_external as bootstrap
    compiled = []
    source_to_code = bootstrap.SourceLoader.source_to_code
    def counting(self, data, path, *args, **kwargs):
        compiled.append(path)
        return source_to_code(self, data, path, *args, **kwargs)
    bootstrap.SourceLoader.source_to_code = counting
    from fmpy import simulate_fmu
    simulate_fmu(sys.argv[1], stop_time=0.01, output_interval=0.005)
    print([p for p in compiled if "resources" in p])
""")


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_an_fmu_unzipped_anew_loads_its_modules_without_compiling_them(model):
    """The FMU carries checked hash-based pycs of its modules (cosim.build._hash_pyc):
    fmpy's simulate_fmu unzips it into a new folder, where no bytecode is written
    (PYTHONDONTWRITEBYTECODE), and its modules are still not compiled."""
    out = subprocess.run([sys.executable, "-c", COMPILES, str(ensure_fmu(model))],
                         capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert out.stdout.strip().splitlines()[-1] == "[]"


#: Imports the modules named in argv[2:] with argv[1] first on sys.path and prints the
#: files under argv[1] that were compiled from source (COMPILES' counting).
IMPORTS_COMPILING = COMPILES.split("from fmpy")[0] + textwrap.dedent("""
    sys.path.insert(0, sys.argv[1])
    import importlib
    for name in sys.argv[2:]:
        importlib.import_module(name)
    print([p for p in compiled if p.startswith(sys.argv[1])])
""")


def _compiled_at_import(folder, *modules):
    out = subprocess.run([sys.executable, "-c", IMPORTS_COMPILING, str(folder), *modules],
                         capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    return eval(out.stdout.strip().splitlines()[-1])


def test_compile_sources_writes_the_bytecode_python_then_uses(tmp_path, monkeypatch):
    """Where no bytecode is written (PYTHONDONTWRITEBYTECODE), the modules that
    compile_sources compiled are imported without compiling; one changed after it is
    compiled at import (its pyc is stale) until compile_sources runs again."""
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "mod.py").write_text("VALUE = 1\n")
    assert len(_compiled_at_import(tmp_path, "pkg.mod")) == 2  # no pycs yet
    monkeypatch.setattr(build, "PYTHON_SOURCES", (package,))
    build.compile_sources()
    assert _compiled_at_import(tmp_path, "pkg.mod") == []
    (package / "mod.py").write_text("VALUE = 22\n")  # edited a second later: stale
    later = (package / "mod.py").stat().st_mtime + 1
    os.utime(package / "mod.py", (later, later))
    assert _compiled_at_import(tmp_path, "pkg.mod") == [str(package / "mod.py")]
    build.compile_sources()
    assert _compiled_at_import(tmp_path, "pkg.mod") == []


def test_after_ensure_all_the_run_modules_are_not_compiled_at_import():
    ensure_all()
    assert _compiled_at_import(build.ROOT, "cosim.master", "cosim.outputs.run_summary", "cosim.runs") == []


def test_source_hash_follows_every_change_of_the_sources(tmp_path, monkeypatch):
    """source_hash reads the files again where one changed its size or modification
    time, or was added: an edit of the same size, a new file."""
    monkeypatch.setattr(build, "ROOT", Path("/"))
    monkeypatch.setattr(build, "COMMON", tmp_path / "common")
    (tmp_path / "common").mkdir()
    (tmp_path / "common" / "shared.py").write_text("A = 1\n")
    (tmp_path / "pkg").mkdir()
    script = tmp_path / "pkg" / "Model.py"
    script.write_text("B = 1\n")
    first = build.source_hash(script)
    assert build.source_hash(script) == first
    (tmp_path / "common" / "shared.py").write_text("A = 2\n")  # same size
    later = script.stat().st_mtime + 1
    os.utime(tmp_path / "common" / "shared.py", (later, later))
    second = build.source_hash(script)
    assert second != first
    (tmp_path / "pkg" / "extra.py").write_text("")
    assert build.source_hash(script) not in (first, second)
    (tmp_path / "pkg" / "extra.py").unlink()
    assert build.source_hash(script) == second


#: Imports the wheel_soil package from argv[2] (a copy of the source tree's, at the front
#: of sys.path), then runs the WheelSoil FMU argv[1] and prints its log.
FOREIGN_PACKAGE = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[2])
    import wheel_soil.bekker
    import wheel_soil.WheelSoil  # the script as a module of the package: not the FMU's
    from cosim.fmi_host import FmuInstance
    fmu = FmuInstance(sys.argv[1], "wheel")
    fmu.initialize()
    print(fmu.messages)
""")


@pytest.mark.parametrize("edited", [False, True])
def test_an_fmu_warns_where_the_process_runs_other_modules_of_its_name(tmp_path, edited):
    """A process that imported a wheel_soil package before the WheelSoil FMU has the FMU
    run that package's modules: the FMU warns where they differ from its own copy (an
    edited bekker.py), and says nothing where they are the same (the source tree it was
    built from) or are none it carries (wheel_soil.WheelSoil: the FMU carries its script
    as WheelSoil)."""
    import shutil
    copy = tmp_path / "elsewhere"
    shutil.copytree(build.FMU_SOURCES / "wheel_soil", copy / "wheel_soil", symlinks=False,
                    ignore=shutil.ignore_patterns("__pycache__", "*.so", "reference"))
    if edited:
        with open(copy / "wheel_soil" / "bekker.py", "a") as source:
            source.write("# edited\n")
    out = subprocess.run([sys.executable, "-c", FOREIGN_PACKAGE, str(ensure_fmu("WheelSoil")),
                          str(copy)], capture_output=True, text=True, check=True,
                         cwd=build.ROOT)
    log = out.stdout.strip().splitlines()[-1]
    if edited:
        assert "[warning] this process imported wheel_soil/bekker.py before this FMU" in log
        assert "wheel_soil/contact.py" not in log  # the same as the FMU's, not imported
    else:
        assert "before this FMU" not in log, log


def test_the_model_version_is_the_sources_whatever_interpreter_computes_it(tmp_path):
    """Issue 25: the model version hashed sys.executable, so one environment gave three
    versions (python, python3, python3.11) and a Dask worker started under another
    spelling or on another machine's path was refused ("has other model sources"). The
    spellings of one interpreter, and another environment of the same Python, agree."""
    import venv
    code = ("import sys; sys.path.insert(0, sys.argv[1]); "
            "from cosim.build import model_version, interpreter; "
            "print(model_version(), interpreter())")
    bin_dir = Path(sys.executable).parent
    pythons = [p for p in (bin_dir / "python", bin_dir / "python3",
                           bin_dir / f"python{sys.version_info[0]}.{sys.version_info[1]}")
               if p.exists()]
    venv.EnvBuilder(system_site_packages=True).create(tmp_path / "other")
    pythons.append(tmp_path / "other" / "bin" / "python")
    answers = [subprocess.run([str(p), "-c", code, str(build.ROOT)], capture_output=True,
                              text=True, check=True).stdout.split() for p in pythons]
    assert len({version for version, _ in answers}) == 1
    assert answers[0][0] == build.model_version()
    # the spellings in one folder are one interpreter (the build cache's key)
    assert len({where for (_, where), p in zip(answers, pythons) if p.parent == bin_dir}) == 1


#: Simulates the FMU argv[1] twice with fmpy.simulate_fmu, which extracts it into a new
#: temporary folder each time and deletes that folder after the run, and prints the
#: messages the FMU logged in the second run.
TWICE = textwrap.dedent("""
    import sys
    import fmpy
    for run in range(2):
        messages = []
        fmpy.simulate_fmu(sys.argv[1], stop_time=0.01, output_interval=0.005,
                          logger=lambda *args: messages.append(args[-1]))
    print([m.decode() if isinstance(m, bytes) else m for m in messages])
""")


def test_a_second_load_after_the_host_deleted_the_first_extraction_does_not_warn():
    """Issue 26: fmpy's simulate_fmu and PyFMI delete an FMU's extraction after the run:
    its modules, imported once per process, are then of a folder that is gone, and the
    next load of the same FMU warned that they were "unlike the FMU's own copy". They
    are known by what they were when their folder was loaded (LOADED_SOURCES)."""
    out = subprocess.run([sys.executable, "-c", TWICE, str(ensure_fmu("WheelSoil"))],
                         capture_output=True, text=True, check=True, cwd=build.ROOT)
    log = out.stdout.strip().splitlines()[-1]
    assert "before this FMU" not in log, log
