"""Build the project's FMUs: ``python -m cosim.build [--force] [NAME ...]``.

Each folder ``fmus/<package>/`` holding an FMU script ``<ClassName>.py`` becomes
``build/fmus/<ClassName>.fmu``:

1. pythonfmu packs the script and the package (its physics modules and its copy of
   ``fmi_support``) into ``resources/``.
2. modelDescription.xml is completed from the variables' metadata: an SI unit with a
   UnitDefinition for every Real, min/max where the model bounds them, and the outputs
   and InitialUnknowns with their dependencies.
3. The FMU's readme, rendered from Markdown, becomes ``documentation/index.html``;
   ``resources/requirements.txt`` lists the third-party imports for ``pythonfmu deploy``
   and ``resources/embedded_python.txt`` the Python version, the building interpreter
   and those imports, for the shim's choice of interpreter.
4. The linux64 binary is replaced by our shim (``fmus/common/status_shim.c`` and
   ``python_embed.c``, compiled here with the system C compiler) in front of pythonfmu's
   binary: in a host that is not Python it finds, loads and initialises a fitting Python
   itself, and it returns logged errors as fmi2Error (see the shim's header). The win64
   binary is the same status shim cross-compiled with mingw-w64 (where
   ``x86_64-w64-mingw32-gcc`` is installed; without it the FMU has no win64 binary,
   rather than pythonfmu's own, which reports errors as fmi2Fatal).
5. The C sources of a package (``fmus/<package>/*.c``: rover_planar's compiled
   internal-step loop, wheel_soil's evaluation, terrain_profile's rim envelope) are compiled for linux64 into ``resources/<package>/<name>.so``,
   next to the module that loads them; elsewhere that module falls back to its Python
   twin (see rover_planar/rover_native.py). For in-process use they are compiled in
   place in the source tree (``build_in_place``, git-ignored).
6. The master's own C sources, ``cosim/outputs/csv_rows.c`` (the row formatter of
   ``cosim.outputs.time_series.TableWriter``) and ``cosim/master_loop.c`` (the FMI calls of one
   communication step of ``cosim.master``), are compiled in place too (``build_master``,
   by ``ensure_all`` and ``python -m cosim.build``); where they are missing the CSV is
   written by numpy.savetxt, with the same bytes, and the steps by the Python loop.
7. The bytecode of the project's own modules (``cosim`` and the packages of ``fmus/``)
   is written into their ``__pycache__`` where it is missing or stale
   (``compile_sources``, by ``ensure_all`` and the runs), also where Python itself
   writes none (PYTHONDONTWRITEBYTECODE).

An FMU is rebuilt only when the SHA-256 of its sources (package files, fmus/common,
this file, pythonfmu's version, the building interpreter, whether a win64 cross compiler
is there) differs from the one recorded next to it; ``ensure_fmu``
is what every user of the FMUs calls, so no separate build step is ever needed.
"""
import argparse
import fcntl
import functools
import hashlib
import html
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from contextlib import contextmanager
from pathlib import Path

from lxml import etree

ROOT = Path(__file__).resolve().parent.parent
FMU_SOURCES = ROOT / "fmus"
COMMON = FMU_SOURCES / "common"
#: The master's C sources (cosim/*.c), compiled in place (build_master).
#: The folders of the master's C sources (build_master): master_loop.c, outputs/csv_rows.c.
MASTER_SOURCES = (ROOT / "cosim", ROOT / "cosim" / "outputs")
BUILD_DIR = ROOT / "build" / "fmus"
#: The folders of the project's Python modules (compile_sources).
PYTHON_SOURCES = (ROOT / "cosim", FMU_SOURCES)

#: Third-party modules an FMU may import at run time, with their lower bounds.
REQUIREMENTS = {"numpy": "numpy>=1.24", "scipy": "scipy>=1.10", "pymunk": "pymunk>=7.4"}

# SI base units of FMI 2.0 BaseUnit attributes, and derived symbols in those terms.
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
_SYMBOLS = {
    "kg": {"kg": 1}, "g": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1}, "J": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
}
_FACTOR = re.compile(r"^(kg|rad|Pa|Hz|N|J|W|m|s)(-?\d+)?$")


def unit_exponents(unit):
    """SI base-unit exponents of a unit string such as ``"N.s/m"`` or ``"kg.m2"``.

    The grammar is products of symbols joined by ``.``, each with an optional integer
    exponent suffix, and at most one ``/`` whose right side divides. ``"1"`` and ``""``
    are dimensionless. Raises ValueError for anything else.
    """
    exps = {}
    if unit in ("", "1"):
        return exps
    num, _, den = unit.partition("/")
    for side, sign in ((num, 1), (den, -1)):
        if not side:
            continue
        for factor in side.split("."):
            match = _FACTOR.match(factor)
            if not match and factor != "1":
                raise ValueError(f"unit {unit!r}: unknown factor {factor!r}")
            if factor == "1":
                continue
            power = int(match.group(2) or 1) * sign
            for base, e in _SYMBOLS[match.group(1)].items():
                exps[base] = exps.get(base, 0) + e * power
    return {b: e for b, e in exps.items() if e}


def fmu_scripts():
    """Map of FMU name (model identifier) to its script path, one per package folder."""
    scripts = {}
    for folder in sorted(p for p in FMU_SOURCES.iterdir() if p.is_dir() and p != COMMON):
        for script in folder.glob("[A-Z]*.py"):
            scripts[script.stem] = script
    return scripts


#: Folders of an FMU package that are not part of the FMU (cross-check references).
EXCLUDED = ("__pycache__", "reference")
#: Suffix of the libraries compiled from a package's C sources (build products: the
#: FMU gets freshly compiled ones, see build_fmu).
LIBRARY_SUFFIX = ".so"


def _excluded(relative):
    """True for a package file that is not packed into the FMU as it is."""
    relative = Path(relative)
    return relative.suffix == LIBRARY_SUFFIX or any(part in EXCLUDED for part in relative.parts)


#: Compiles the modules of a manifest into checked hash-based pycs (_hash_pycs).
_PYC_COMPILER = """
import json, py_compile, sys
for source, cfile, dfile in json.load(open(sys.argv[1])):
    py_compile.compile(source, cfile=cfile, dfile=dfile, doraise=True,
                       invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH)
"""


def _hash_pycs(modules, tmp):
    """[(its path in the FMU, its bytes)] of the bytecode of each module of ``modules``
    ({path in the FMU: source bytes}), for the building interpreter: checked hash-based
    pycs (PEP 552), which the import uses wherever the FMU is unzipped (an unzipped
    file's time stamp is the unzipping's, which would fail a time-based pyc) as long as
    the source is unchanged. The FMU's modules are then not compiled at every
    instantiation in a new folder, or where no bytecode is written (PYTHONDONTWRITEBYTECODE,
    a read-only folder): 0.1 to 0.2 s of each start. A Python of another version looks
    for its own cache tag and compiles, as without it.

    Compiled in a fresh isolated interpreter with PYTHONHASHSEED=0: marshal writes a
    string as interned or not as the compiling process happens to hold it, and the order
    of a frozenset constant follows the string hashes, so bytecode compiled in a process
    that had run other code, or under another hash seed, differs in bytes (issue 25:
    reproducible builds; a clone of the sources built other FMU bytes)."""
    manifest = []
    folder = tmp / "pycs"
    folder.mkdir()
    for k, (name, source) in enumerate(sorted(modules.items())):
        source_file = folder / f"{k}.py"
        source_file.write_bytes(source)
        manifest.append((str(source_file), str(folder / f"{k}.pyc"), name))
    (folder / "manifest.json").write_text(json.dumps(manifest))
    subprocess.run([sys.executable, "-I", "-c", _PYC_COMPILER, str(folder / "manifest.json")],
                   check=True, env={"PYTHONHASHSEED": "0", "PATH": os.environ.get("PATH", "")})
    return [(importlib.util.cache_from_source(name), Path(cfile).read_bytes())
            for _, cfile, name in manifest]


#: source_hash's digests: {script: (the files' signature, digest)}.
_SOURCE_HASHES = {}


def interpreter():
    """The building interpreter as the FMUs record it (embedded_python.txt): its
    ``python<major>.<minor>`` in the folder of sys.executable where that exists, so that
    the spellings of one interpreter (``python``, ``python3``, ``python3.11`` of one
    environment) are one interpreter; sys.executable elsewhere."""
    version = f"python{sys.version_info[0]}.{sys.version_info[1]}"
    canonical = Path(sys.executable).with_name(version)
    return str(canonical) if canonical.exists() else sys.executable


def build_key(script):
    """SHA-256 of what decides whether ``script``'s FMU must be built again: its sources
    (source_hash), pythonfmu's version, the building interpreter (interpreter(), its
    version: embedded_python.txt and Python.h) and whether a win64 cross compiler is
    there. The build cache's key, not the model's identity (model_version)."""
    import pythonfmu

    header = f"{pythonfmu.__version__} {interpreter()} {sys.version} {win64_compiler()}"
    return hashlib.sha256(f"{header} {source_hash(script)}".encode()).hexdigest()


def source_hash(script):
    """SHA-256 over the sources an FMU is built from: this file, the package's files and
    fmus/common, with their paths relative to the source tree. Not the interpreter or
    the compilers (build_key): the same sources are the same model for every Python and
    machine that runs them, so a sweep's workers on other interpreters agree on the
    model version.

    The files are read and hashed again only where one was added or removed or changed
    its size or modification time since the last call in this process: a run asks for
    the hashes a dozen times (the build check, the run's record, the model version), which
    took 50 ms of each run's start and end."""
    header = "lunar FMU sources"
    files = {Path(__file__).resolve()}
    for folder in (script.parent, COMMON):
        files.update(p for p in folder.rglob("*")
                     if p.is_file() and not _excluded(p.relative_to(folder)))
    files = sorted(files)
    signature = (header, *((str(path), stat.st_size, stat.st_mtime_ns)
                           for path, stat in ((path, path.stat()) for path in files)))
    known = _SOURCE_HASHES.get(script)
    if known is not None and known[0] == signature:
        return known[1]
    digest = hashlib.sha256(header.encode())
    for path in files:
        digest.update(str(path.relative_to(ROOT)).encode())
        digest.update(path.read_bytes())
    _SOURCE_HASHES[script] = signature, digest.hexdigest()
    return digest.hexdigest()


#: Sources of the master and the figures, hashed into the model version with the FMUs'.
MODEL_MODULES = ("master.py", "fmi_host.py", "analysis.py", "outputs/stats.py",
                 "outputs/run_summary.py")


def model_version():
    """SHA-256 over the FMUs' source hashes and the master's modules (MODEL_MODULES):
    the model version that a sweep's index and a run's summary.json record."""
    digest = hashlib.sha256()
    for name, script in sorted(fmu_scripts().items()):
        digest.update(f"{name}:{source_hash(script)}".encode())
    for module in MODEL_MODULES:
        digest.update((ROOT / "cosim" / module).read_bytes())
    return digest.hexdigest()


def import_sources():
    """Make the FMU packages and cosim importable from the source tree."""
    for path in (str(FMU_SOURCES), str(ROOT)):
        if path not in sys.path:
            sys.path.insert(0, path)


def fmu_module_names():
    """The top-level module names an FMU carries: its script's and its package's (its
    folder in fmus/)."""
    return {name for script in fmu_scripts().values()
            for name in (script.stem, script.parent.name)}


@contextmanager
def borrowed_sources():
    """A block that may import FMU scripts and packages from the source tree without the
    process keeping them: the modules of fmu_module_names that the block imported are
    taken out of sys.modules at its end (values the block took from them stay valid).

    Python imports a name once per process: an FMU imports its package by the same name
    as the source tree's (``wheel_soil``), so a master that had imported the source
    tree's copy first would have its FMUs run that copy instead of the modules they
    carry (an SSP archive's older FMUs the newer sources, for instance). The build
    (build_fmu and pythonfmu's builder import the script and its package) and the
    master's checks before a run (source_attribute) import the sources in such a block.
    """
    names = fmu_module_names()
    before = set(sys.modules)
    try:
        yield
    finally:
        for added in set(sys.modules) - before:
            if added.partition(".")[0] in names:
                del sys.modules[added]


def source_attribute(module, name):
    """The attribute ``name`` of the module ``module`` of an FMU package (e.g.
    ``source_attribute("wheel_soil.soils", "SOIL_SETS")``), from the source tree where
    the process has not imported that package yet (borrowed_sources), else from the
    copy it has imported (once an FMU has loaded its package: that FMU's)."""
    import_sources()
    with borrowed_sources():
        return getattr(importlib.import_module(module), name)


def load_model_class(script):
    """Import an FMU script from the source tree (its C sources compiled in place first)
    and return its model class."""
    import_sources()
    build_in_place(script.parent)
    spec = importlib.util.spec_from_file_location(f"_fmu_script_{script.stem}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, script.stem)


def _compile(source, out, *flags):
    """Compile the C file ``source`` (or a list of them) into the shared library ``out``;
    returns ``out``.

    -ffp-contract=off: no fused multiply-add, so that compiled arithmetic rounds like
    Python's (rover_planar's compiled loop is bit-identical to its Python twin).
    """
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if compiler is None:
        raise RuntimeError(f"building the FMUs needs a C compiler (cc or gcc) for {source}; "
                           "install gcc")
    sources = [str(p) for p in (source if isinstance(source, list) else [source])]
    subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-ffp-contract=off", "-Wall",
                    "-Wextra", "-Werror", *sources, *flags, "-o", str(out)], check=True)
    return Path(out)


#: The cross compiler of the win64 shim (Debian: gcc-mingw-w64-x86-64).
WIN64_CC = "x86_64-w64-mingw32-gcc"


def _fmi_headers():
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def _python_headers():
    """The compiler flag for the building interpreter's Python.h."""
    import sysconfig

    return f"-I{sysconfig.get_paths()['include']}"


def _shim_library(workdir):
    """Compile the linux64 shim (status shim and Python embedding, fmus/common/*.c)
    into ``workdir`` and return its path.

    Python.h is that of the building interpreter: python_embed.c fills in a PyConfig,
    whose layout is the FMU's Python version's (embedded_python.txt records it)."""
    sources = [COMMON / "status_shim.c", COMMON / "python_embed.c"]
    return _compile(sources, Path(workdir) / "shim.so", f"-I{_fmi_headers()}",
                    _python_headers(), "-ldl", "-lpthread")


def win64_compiler():
    """Path of the win64 cross compiler, or None where it is not installed."""
    return shutil.which(WIN64_CC)


def _win64_shim(workdir):
    """Cross-compile the status shim for win64 into ``workdir``; None without a cross
    compiler (the FMU then has no win64 binary: pythonfmu's own would report errors as
    fmi2OK or fmi2Fatal)."""
    compiler = win64_compiler()
    if compiler is None:
        return None
    out = Path(workdir) / "shim.dll"
    subprocess.run([compiler, "-shared", "-O2", "-Wall", "-Wextra", "-Werror",
                    f"-I{_fmi_headers()}", str(COMMON / "status_shim.c"), "-o", str(out),
                    "-static-libgcc",
                    # the same bytes from every build: no link time in the PE header, and
                    # no image base hashed from the (temporary) output path
                    "-Wl,--no-insert-timestamp", "-Wl,--disable-auto-image-base"], check=True)
    return out


def embedded_python_record(modules):
    """Text of ``resources/embedded_python.txt``: the Python version the FMU needs, the
    interpreter it was built with and the third-party ``modules`` it imports (read by
    fmus/common/python_embed.c to choose an interpreter in a host that is not Python)."""
    return (f"version={sys.version_info[0]}.{sys.version_info[1]}\n"
            f"executable={interpreter()}\nmodules={' '.join(modules)}\n")


def native_sources(package_dir):
    """The C sources of an FMU package (compiled next to its modules, linux64)."""
    return sorted(Path(package_dir).glob("*.c"))


def build_in_place(package_dir, *flags):
    """Compile a package's C sources next to them in the source tree (with the compiler
    flags ``flags``), where a library is missing or older than its source or than any of
    the package's headers, which the sources include (rover_loads.h, a symlink into
    fmus/common: its target's time counts) (for in-process use:
    cosim.master.DirectBackend, the tests). Returns the libraries' paths."""
    built = []
    headers = [path.stat().st_mtime for path in Path(package_dir).glob("*.h")]
    for source in native_sources(package_dir):
        library = source.with_suffix(LIBRARY_SUFFIX)
        newest = max([source.stat().st_mtime, *headers])
        if not library.exists() or library.stat().st_mtime < newest:
            temporary = library.with_name(f".{library.name}.{os.getpid()}.tmp")
            os.replace(_compile(source, temporary, *flags), library)
        built.append(library)
    return built


def _unit_definitions(units):
    element = etree.Element("UnitDefinitions")
    for unit in sorted(units):
        u = etree.SubElement(element, "Unit", name=unit)
        base = {k: str(v) for k, v in unit_exponents(unit).items()}
        etree.SubElement(u, "BaseUnit", **{k: base[k] for k in _BASE if k in base})
    return element


def complete_model_description(xml_bytes, meta, guid):
    """Add units, bounds and the ModelStructure's dependencies to pythonfmu's
    modelDescription.xml, say needsExecutionTool="false" (the model runs in the FMU's
    process) and providesDirectionalDerivative="true", and make it the same for the same sources: the GUID ``guid``
    (pythonfmu draws a time-based one) and no generationDateAndTime (optional in FMI
    2.0; it was the build's clock).

    Dependencies (FMI 2.0 section 2.2.8): an output lists the inputs it depends on
    directly (``meta[name]["depends"]``, from the FMU class; none for a state or a value
    of the last step), so a host sees no algebraic loop where there is none. Every
    output is an InitialUnknown, computed in initialization mode from the parameters
    and the inputs it depends on: it lists those (every parameter, conservatively)."""
    root = etree.fromstring(xml_bytes, etree.XMLParser(remove_blank_text=True))
    root.set("guid", guid)
    root.attrib.pop("generationDateAndTime", None)
    # the model runs inside the FMU's own process (its Python sources, by the embedded
    # interpreter the shim loads): no execution tool holds it (pythonfmu says true,
    # which PyFMI refuses)
    cs = root.find("CoSimulation")
    cs.set("needsExecutionTool", "false")
    # fmi2GetDirectionalDerivative: the status shim calls the model's own
    # (fmi_support.LunarSlave.directional_derivative; tests/test_directional.py holds it
    # against differences through fmpy)
    cs.set("providesDirectionalDerivative", "true")
    units = set()
    outputs = []
    index_of = {}
    parameters = []
    for index, var in enumerate(root.find("ModelVariables"), start=1):
        name = var.get("name")
        index_of[name] = index
        info = meta[name]
        typed = var[0]
        if typed.tag == "Real":
            unit = info["unit"] or "1"
            typed.set("unit", unit)
            units.add(unit)
        for key in ("min", "max"):
            if info[key] is not None:
                value = info[key]
                typed.set(key, repr(float(value)) if typed.tag == "Real" else str(int(value)))
        if var.get("causality") == "output":
            outputs.append((index, name))
        elif var.get("causality") == "parameter":
            parameters.append(index)
    # FMI 2.0 order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
    root.find("CoSimulation").addnext(_unit_definitions(units))
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    if outputs:
        inputs = {name: sorted(index_of[n] for n in meta[name]["depends"])
                  for _, name in outputs}
        listed = etree.SubElement(structure, "Outputs")
        for index, name in outputs:
            etree.SubElement(listed, "Unknown", index=str(index),
                             dependencies=" ".join(map(str, inputs[name])))
        initial = etree.SubElement(structure, "InitialUnknowns")
        for index, name in outputs:
            etree.SubElement(initial, "Unknown", index=str(index),
                             dependencies=" ".join(map(str, sorted(parameters + inputs[name]))))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _readme_html(readme, title):
    """``documentation/index.html`` of an FMU: its readme rendered from Markdown (tables
    and code blocks included) into a standalone page. A link to a file that is not in
    the FMU (the project's docs) keeps its text and names the file in the project's
    source instead of pointing nowhere; web links stay links."""
    import markdown

    text = readme.read_text(encoding="utf-8") if readme.exists() else f"# {title}\n"
    body = etree.fromstring(
        f"<body>{markdown.markdown(text, extensions=['tables', 'fenced_code'])}</body>",
        etree.HTMLParser()).find("body")
    for link in body.iter("a"):
        href = link.get("href", "")
        if not re.match(r"^(https?:|mailto:|#)", href):
            source = (readme.parent / href).resolve()
            where = source.relative_to(ROOT) if source.is_relative_to(ROOT) else href
            link.tag = "span"
            link.attrib.clear()
            named = "" if (link.text or "").strip() == str(where) else f"{where} "
            link.tail = f" ({named}in the project's source){link.tail or ''}"
    content = "".join(etree.tostring(child, encoding="unicode", method="html")
                      for child in body)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title>\n<style>body{{font-family:sans-serif;"
            "max-width:60em;margin:2em auto;line-height:1.4}}table{{border-collapse:collapse}}"
            "td,th{{border:1px solid #aaa;padding:2px 6px}}code,pre{{background:#f4f4f4}}"
            f"</style></head>\n<body>\n{content}\n</body></html>\n")


def _imported_modules(package_dir):
    """The modules of REQUIREMENTS that a package's sources import."""
    sources = "\n".join(p.read_text(encoding="utf-8") for p in package_dir.rglob("*.py"))
    return [mod for mod in REQUIREMENTS
            if re.search(rf"^\s*(import|from)\s+{mod}\b", sources, re.M)]


def _requirements_text(modules):
    """Text of ``resources/requirements.txt`` (for ``pythonfmu deploy``) for ``modules``."""
    return "".join(f"{REQUIREMENTS[mod]}\n" for mod in modules)


def _requirements(package_dir):
    """Text of ``resources/requirements.txt`` of a package."""
    return _requirements_text(_imported_modules(package_dir))


#: Namespace of the FMUs' GUIDs: uuid5 of the FMU's name and its sources' hash, so that
#: the same sources give the same GUID (and the same bytes: _store).
GUID_NAMESPACE = uuid.UUID("6f1c2a52-8e0b-5b8e-9d6a-0c4e6b9e7a31")
#: The time stamp of every entry of a built FMU (the zip format's earliest).
ENTRY_TIME = (1980, 1, 1, 0, 0, 0)


def _store(archive, name, data):
    """Write ``data`` as the entry ``name`` of ``archive`` with a fixed time stamp and
    mode (rw-r--r--): an FMU built from the same sources has the same bytes (issue 25)."""
    info = zipfile.ZipInfo(name, date_time=ENTRY_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    archive.writestr(info, data)


def build_fmu(name, script, dest):
    """Build one FMU into ``dest`` (a .fmu path), the same bytes from the same sources
    with the same interpreter and compilers."""
    from pythonfmu.builder import FmuBuilder

    model_class = load_model_class(script)
    meta = model_class(instance_name="build").meta
    with tempfile.TemporaryDirectory(prefix="lunar_fmu_") as tmp:
        tmp = Path(tmp)
        raw = FmuBuilder.build_FMU(
            script, dest=tmp / "raw", project_files=[script.parent],
            canGetAndSetFMUstate=model_class.can_handle_state,
            canSerializeFMUstate=model_class.can_handle_state)
        shim = _shim_library(tmp)
        win64 = _win64_shim(tmp)
        modules = _imported_modules(script.parent)
        partial = tmp / f"{name}.fmu"
        guid = str(uuid.uuid5(GUID_NAMESPACE, f"{name} {source_hash(script)}"))
        with zipfile.ZipFile(raw) as src, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as out:
            store = functools.partial(_store, out)
            sources = {}  # the package's modules, compiled together after the loop
            for item in src.infolist():
                data = src.read(item)
                if item.filename == "modelDescription.xml":
                    data = complete_model_description(data, meta, guid)
                elif item.filename == f"binaries/linux64/{name}.so":
                    store("binaries/linux64/pythonfmu-export.so", data)
                    data = shim.read_bytes()
                elif item.filename == f"binaries/win64/{name}.dll":
                    if win64 is None:
                        continue
                    store("binaries/win64/pythonfmu-export.dll", data)
                    data = win64.read_bytes()
                elif item.filename.startswith("documentation/") or \
                        _excluded(item.filename.removeprefix("resources/")):
                    continue
                store(item.filename, data)
                if item.filename.startswith("resources/") and item.filename.endswith(".py"):
                    sources[item.filename] = data
            for entry, pyc in _hash_pycs(sources, tmp):
                store(entry, pyc)
            store("documentation/index.html", _readme_html(script.parent / "readme.md", name))
            store("resources/requirements.txt", _requirements_text(modules))
            store("resources/embedded_python.txt", embedded_python_record(modules))
            for source in native_sources(script.parent):
                library = _compile(source, tmp / source.with_suffix(LIBRARY_SUFFIX).name)
                store(f"resources/{script.parent.name}/{library.name}", library.read_bytes())
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(partial, dest.with_suffix(".fmu.tmp"))
        os.replace(dest.with_suffix(".fmu.tmp"), dest)
    return dest


def file_sha256(path):
    """SHA-256 of a file's bytes (hex)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def ensure_fmu(name, force=False):
    """Path of ``build/fmus/<name>.fmu``, built first if its build key (build_key: the
    sources, the interpreter, the compilers) changed or the file is not the one that was
    built (truncated, altered: its stamp ``<name>.sha256`` holds the build key and the
    built file's SHA-256, 2 ms to check for the three FMUs)."""
    scripts = fmu_scripts()
    if name not in scripts:
        raise ValueError(f"unknown FMU {name!r}: valid names are {', '.join(sorted(scripts))}")
    BUILD_DIR.mkdir(parents=True, exist_ok=True)
    dest = BUILD_DIR / f"{name}.fmu"
    stamp = BUILD_DIR / f"{name}.sha256"
    with open(BUILD_DIR / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        digest = build_key(scripts[name])
        built = stamp.read_text().split() if stamp.exists() else []
        if force or not dest.exists() or built != [digest, file_sha256(dest)]:
            with borrowed_sources():
                build_fmu(name, scripts[name], dest)
            stamp.write_text(f"{digest}\n{file_sha256(dest)}\n")
    return dest


def build_master():
    """Compile the master's C sources in place (MASTER_SOURCES: csv_rows.c, which calls
    the Python C API, so against the building interpreter's Python.h, and master_loop.c)
    where they changed; returns the libraries' paths."""
    headers = _python_headers()
    return [library for folder in MASTER_SOURCES for library in build_in_place(folder, headers)]


def compile_sources():
    """Write the bytecode of the project's modules (PYTHON_SOURCES) into their
    __pycache__ where it is missing or older than the module (compileall, which compares
    the modification times in seconds; time-based pycs, which Python checks against
    their module's time and size at every import, as always). Python
    writes them itself at the first import, except where it is told not to
    (PYTHONDONTWRITEBYTECODE, as in many containers): there every run compiled them
    anew, 0.1 s of the default run's start. Where a folder is not writable they are not
    written (no message: the modules are then compiled at import, as without this).
    About 10 ms where all are up to date."""
    import compileall

    for folder in PYTHON_SOURCES:
        compileall.compile_dir(str(folder), quiet=2)


def ensure_all(force=False):
    """Build (where needed) every FMU and the master's library (build_master), and write
    the modules' bytecode (compile_sources); returns {FMU name: path}."""
    build_master()
    compile_sources()
    return {name: ensure_fmu(name, force) for name in fmu_scripts()}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m cosim.build", description=__doc__.split("\n")[0])
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    args = parser.parse_args(argv)
    names = args.names or list(fmu_scripts())
    try:
        for name in names:
            print(ensure_fmu(name, args.force))
        for library in build_master():
            print(library)
    except (ValueError, RuntimeError, subprocess.CalledProcessError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
