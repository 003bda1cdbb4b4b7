"""SSP packages of the rover system: write, validate and read them safely; pack one
parameter set into a single container FMU.

``python -m cosim.ssp write --out rover.ssp`` writes the system as an SSP 1.0 archive
(System Structure and Parameterization, Modelica Association):

- ``SystemStructure.ssd``: the five component instances of ``master.INSTANCES`` with
  their connectors, every connection of ``master.connections()``, the units, and a
  ``DefaultExperiment`` (start and stop time; the communication step as the Open
  Simulation Platform's ``osp:FixedStepAlgorithm baseStepSize`` annotation, the only
  place SSP 1.0 tools look for one);
- ``resources/<FMU>.fmu``: the three FMUs;
- ``resources/<set>.ssv``: one parameter set per case, named like ``rough_mare_200``
  (surface, speed in m/h), with hierarchical names (``terrain.surface``).

Parameter sets are written in two forms because the engines read different parts of
SSP 1.0 (docs/interoperability.md):

- the standard form: the ``.ssv`` files; the system's own ``ParameterBinding`` binds
  the default set, so a tool that follows the standard runs the default case;
- the form Ecos and libcosim read: every component carries one inline
  ``ParameterBinding`` per set with the same values under the component's variable
  names; Ecos selects one by name, libcosim applies the first (the default).

Every set names the same variables (a value a case leaves at the FMU's default is
written as that FMU start value), so no reading of the bindings mixes two cases.

Reading (:func:`read_ssp`) treats the archive as untrusted: entry names that are
absolute or climb out of the extraction folder, symbolic links, oversized or corrupt
entries, XML with a DOCTYPE (entities) and anything the SSP 1.0 XSD rejects are refused
with :class:`SspError` before anything is extracted; then every component source,
connector, connection and parameter is checked against the FMUs' model descriptions.
"""
import argparse
import io
import math
import os
import posixpath
import stat
import sys
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

from lxml import etree

from cosim import master

SSP_VERSION = "1.0"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
SSD_NAME = "SystemStructure.ssd"
OSP_ANNOTATION = "com.opensimulationplatform"

#: Surfaces and speeds [m/h] of the standard parameter sets.
STANDARD_SURFACES = ("flat", "smooth_mare", "rough_mare", "rough_upland",
                     "obstacle_two_side", "obstacle_one_side")
STANDARD_SPEEDS = (100.0, 200.0)
DEFAULT_SET = "rough_mare_200"

#: Limits on an archive read from outside.
MAX_ENTRIES = 10_000
MAX_UNCOMPRESSED = 2 * 1024 ** 3   # bytes, all entries together
MAX_XML = 32 * 1024 ** 2           # bytes, one XML file

_SUPPORTED_TYPES = {"Real": float, "Integer": int}


class SspError(ValueError):
    """The SSP is malformed, unsafe or does not describe a runnable system."""


# -- XML: safe parsing and schema validation ------------------------------------------
class _DoctypeFound(Exception):
    pass


class _DoctypeProbe:
    """lxml parser target that stops at a DOCTYPE declaration."""

    def doctype(self, *args):
        raise _DoctypeFound

    def start(self, *args):
        pass

    def end(self, *args):
        pass

    def data(self, *args):
        pass

    def close(self):
        return None


def _parser(**kwargs):
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                           dtd_validation=False, huge_tree=False, **kwargs)


def parse_xml(data, what):
    """Parse untrusted XML bytes; SspError for a syntax error or any DOCTYPE.

    A document that declares a DOCTYPE (the carrier of entity declarations, which SSP
    files never need) is rejected before it is parsed into a tree; the parser never
    resolves entities, loads a DTD or touches the network.
    """
    if len(data) > MAX_XML:
        raise SspError(f"{what} is {len(data)} bytes: larger than the {MAX_XML} byte limit")
    try:
        etree.fromstring(data, _parser(target=_DoctypeProbe()))
    except _DoctypeFound:
        raise SspError(f"{what} declares a DOCTYPE: DTDs and entities are not allowed "
                       "in SSP files") from None
    except etree.XMLSyntaxError:
        pass  # reported by the parse below
    try:
        return etree.fromstring(data, _parser(remove_comments=True))
    except etree.XMLSyntaxError as exc:
        raise SspError(f"{what} is not well-formed XML: {exc}") from None


@lru_cache(maxsize=None)
def _schema(kind):
    """The SSP 1.0 XML schema of ``kind`` ("ssd" or "ssv"), as bundled with fmpy."""
    import fmpy
    folder = Path(fmpy.__file__).parent / "ssp" / "schema"
    name = {"ssd": "SystemStructureDescription.xsd",
            "ssv": "SystemStructureParameterValues.xsd"}[kind]
    return etree.XMLSchema(etree.parse(str(folder / name)))


def validate_xml(root, kind, what):
    """SspError listing the schema violations of ``root`` against the SSP 1.0 XSD."""
    schema = _schema(kind)
    if not schema.validate(root):
        problems = "; ".join(f"line {e.line}: {e.message}" for e in schema.error_log)
        raise SspError(f"{what} does not validate against the SSP 1.0 schema: {problems}")


def _q(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


# -- the system's parameter sets --------------------------------------------------------
def set_name(case):
    """Name of a case's parameter set: ``<surface>_<speed in m/h>``, e.g. rough_mare_200."""
    return f"{case.surface}_{case.speed:g}"


def standard_step():
    """Communication step of the standard sets [s]: one SSP has one step, and the
    engines that run it are mostly Jacobi (libcosim, Ecos, fmpy.ssp), whose load
    expansion spans two steps where our Gauss-Seidel master's spans one
    (docs/architecture.md, "The expansion point travels with the Jacobian"): half the
    smallest default step of STANDARD_SURFACES (master.default_step)."""
    return 0.5 * min(master.default_step(surface) for surface in STANDARD_SURFACES)


def standard_cases(length=10.0, seed=1, step=None):
    """{set name: Case} of the standard sets: STANDARD_SURFACES x STANDARD_SPEEDS, at
    ``step`` [s] (default: standard_step())."""
    step = standard_step() if step is None else step
    cases = [master.Case(surface=s, speed=v, length=length, seed=seed, step=step)
             for s in STANDARD_SURFACES for v in STANDARD_SPEEDS]
    return {set_name(c): c for c in cases}


def case_parameters(case):
    """{instance: {variable: value}} that the master applies for ``case``."""
    params = case.parameters(master.soil_codes())
    params["rover"].setdefault("speed_command", case.speed * master.MPH)
    return params


def case_from_parameters(values, step):
    """The Case whose parameters (:func:`case_parameters`) are ``values``.

    Parameters
    ----------
    values : dict
        {instance: {variable: value}} of one parameter set.
    step : float
        Communication step [s].
    """
    values = {name: dict(v) for name, v in values.items()}
    terrain = values.get("terrain", {})
    rover = values.get("rover", {})
    surfaces = {code: name for name, code in master.SURFACES.items()}
    missing = [f"{inst}.{var}" for inst, var in (("terrain", "surface"), ("terrain", "seed"),
                                                 ("terrain", "length"), ("rover", "speed_command"))
               if var not in values.get(inst, {})]
    if missing:
        raise SspError(f"parameter set lacks {', '.join(missing)}: a case needs the surface, "
                       "seed and length of the terrain and the rover's speed command")
    code = int(terrain.pop("surface"))
    if code not in surfaces:
        raise SspError(f"terrain.surface = {code} is not a surface code: valid codes are "
                       f"{', '.join(f'{c} {n}' for c, n in surfaces.items())}")
    command = float(rover.pop("speed_command"))
    speed = float(f"{command / master.MPH:.12g}")
    if speed * master.MPH != command:  # keep the exact command of the set
        rover["speed_command"] = command
    case = master.Case(surface=surfaces[code], speed=speed, length=float(terrain.pop("length")),
                       seed=int(terrain.pop("seed")), step=float(step))
    soils = {values.get(f"wheel{i}", {}).get("soil.set") for i in master.WHEELS}
    names = {code: name for name, code in master.soil_codes().items()}
    if len(soils) == 1 and None not in soils and int(next(iter(soils))) in names:
        case.soil = names[int(soils.pop())]
        for i in master.WHEELS:
            del values[f"wheel{i}"]["soil.set"]
    case.settings = {name: v for name, v in values.items() if v}
    return case


# -- writing ----------------------------------------------------------------------------
class _Var(NamedTuple):
    causality: str
    kind: str        # FMI type: "Real", "Integer", ...
    unit: str | None
    start: str | None


@dataclass
class _FmuInfo:
    """What the writer needs from one built FMU (trusted: our own build)."""
    model: str
    variables: dict  # name -> _Var
    units: dict      # unit name -> {BaseUnit attribute: value}


_BASE_EXPONENTS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _fmu_info(path):
    from fmpy import read_model_description
    md = read_model_description(str(path))
    variables = {v.name: _Var(v.causality, v.type, v.unit, v.start) for v in md.modelVariables}
    units = {}
    for unit in md.unitDefinitions:
        base = unit.baseUnit
        attrs = {k: str(int(getattr(base, k))) for k in _BASE_EXPONENTS if base and getattr(base, k)}
        if base and base.factor != 1.0:
            attrs["factor"] = repr(float(base.factor))
        if base and base.offset != 0.0:
            attrs["offset"] = repr(float(base.offset))
        units[unit.name] = attrs
    return _FmuInfo(md.coSimulation.modelIdentifier, variables, units)


def _units_element(prefix, units, table):
    """``<prefix>:Units`` defining ``units`` from ``table`` {name: BaseUnit attributes}."""
    element = etree.Element(_q(prefix, "Units"))
    for name in sorted(units):
        unit = etree.SubElement(element, _q("ssc", "Unit"), name=name)
        etree.SubElement(unit, _q("ssc", "BaseUnit"), **table[name])
    return element


def _parameter_set(set_key, entries, description):
    """(ssv:ParameterSet, units used) of ``entries`` [(name, value, _Var)]."""
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version=SSP_VERSION, name=set_key)
    if description:
        root.set("description", description)
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    units = set()
    for name, value, var in entries:
        p = etree.SubElement(params, _q("ssv", "Parameter"), name=name)
        typed = etree.SubElement(p, _q("ssv", var.kind),
                                 value=repr(float(value)) if var.kind == "Real" else str(int(value)))
        if var.kind == "Real" and var.unit:
            typed.set("unit", var.unit)
            units.add(var.unit)
    return root, units


def _complete_sets(parameter_sets, variables):
    """Every set with the union of all sets' variables, a variable a set leaves out at
    its FMU start value; ValueError for a name that is no parameter or input.

    ``variables`` is {instance: {name: _Var}}.
    """
    names = sorted({(inst, var) for values in parameter_sets.values()
                    for inst, vs in values.items() for var in vs})
    for inst, var in names:
        if inst not in variables:
            raise ValueError(f"parameter set names instance {inst!r}: valid instances are "
                             f"{', '.join(variables)}")
        if var not in variables[inst] or variables[inst][var].causality not in ("parameter",
                                                                                "input"):
            raise ValueError(f"{inst} has no parameter or input {var!r}")
        if variables[inst][var].kind not in _SUPPORTED_TYPES:
            raise ValueError(f"{inst}.{var} is of type {variables[inst][var].kind}: only Real "
                             "and Integer parameters are supported")
    complete = {}
    for set_key, values in parameter_sets.items():
        full = {}
        for inst, var in names:
            v = variables[inst][var]
            full.setdefault(inst, {})[var] = _SUPPORTED_TYPES[v.kind](
                values.get(inst, {}).get(var, v.start))
        complete[set_key] = full
    return complete


def _component(elements, inst, info, connected_inputs, sets, descriptions):
    """Append the ssd:Component of ``inst``; returns the units it uses.

    Connectors: the outputs, and the connected inputs only (fmpy.ssp writes every input
    connector on every step, 0.0 if unconnected, which would override a bound value).
    Bindings: one inline set per entry of ``sets`` (in order) that names the instance.
    """
    comp = etree.SubElement(elements, _q("ssd", "Component"), name=inst,
                            source=f"resources/{info.model}.fmu",
                            type="application/x-fmu-sharedlibrary")
    connectors = etree.SubElement(comp, _q("ssd", "Connectors"))
    units = set()
    for name, var in info.variables.items():
        if var.causality == "output" or (var.causality == "input"
                                         and (inst, name) in connected_inputs):
            c = etree.SubElement(connectors, _q("ssd", "Connector"), name=name,
                                 kind=var.causality)
            typed = etree.SubElement(c, _q("ssc", var.kind))
            if var.kind == "Real" and var.unit:
                typed.set("unit", var.unit)
                units.add(var.unit)
    bindings = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
    for set_key, values in sets.items():
        if values.get(inst):
            entries = [(name, value, info.variables[name]) for name, value in values[inst].items()]
            root, used = _parameter_set(set_key, entries, descriptions.get(set_key))
            units |= used
            binding = etree.SubElement(bindings, _q("ssd", "ParameterBinding"))
            etree.SubElement(binding, _q("ssd", "ParameterValues")).append(root)
    if not len(bindings):
        comp.remove(bindings)
    return units


def _default_experiment(ssd, step, stop_time):
    experiment = etree.SubElement(ssd, _q("ssd", "DefaultExperiment"), startTime="0.0",
                                  stopTime=repr(float(stop_time)))
    notes = etree.SubElement(experiment, _q("ssd", "Annotations"))
    note = etree.SubElement(notes, _q("ssc", "Annotation"), type=OSP_ANNOTATION)
    algorithm = etree.SubElement(note, _q("osp", "Algorithm"))
    etree.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), baseStepSize=repr(float(step)))


def write_system(path, instances, connections, parameter_sets, default, step, stop_time,
                 descriptions=None, name="system"):
    """Write an SSP archive of any system of FMI 2.0 co-simulation FMUs.

    Parameters
    ----------
    path : path-like
        The .ssp file (replaced atomically).
    instances : dict
        {instance name: path of its .fmu}.
    connections : list
        (from instance, output, to instance, input) tuples.
    parameter_sets : dict
        {set name: {instance: {variable: value}}}.
    default : str
        The set bound by the system (and listed first in every component).
    step : float
        Communication step [s], written as the OSP FixedStepAlgorithm annotation.
    stop_time : float
        DefaultExperiment stop time [s].
    descriptions : dict, optional
        {set name: description}.
    name : str
        Name of the SSD and its system.
    """
    if default not in parameter_sets:
        raise ValueError(f"default parameter set {default!r} is not among "
                         f"{', '.join(parameter_sets)}")
    files = {inst: Path(p) for inst, p in instances.items()}
    by_file = {p: _fmu_info(p) for p in set(files.values())}
    if len({info.model for info in by_file.values()}) != len(by_file):
        raise ValueError("two different FMU files share one model identifier")
    infos = {inst: by_file[p] for inst, p in files.items()}
    unit_table = {u: attrs for info in by_file.values() for u, attrs in info.units.items()}
    complete = _complete_sets(parameter_sets, {i: info.variables for i, info in infos.items()})
    sets = {key: complete[key] for key in [default] + [k for k in complete if k != default]}
    descriptions = descriptions or {}

    ssv_files = {}
    for set_key, values in sets.items():
        entries = [(f"{inst}.{var}", value, infos[inst].variables[var])
                   for inst, vs in values.items() for var, value in vs.items()]
        root, used = _parameter_set(set_key, entries, descriptions.get(set_key))
        if used:
            root.append(_units_element("ssv", used, unit_table))
        validate_xml(root, "ssv", f"parameter set {set_key}")
        ssv_files[f"resources/{set_key}.ssv"] = root

    ssd = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=NS,
                        version=SSP_VERSION, name=name,
                        generationTool="lunar-rover-cosim (cosim/ssp.py)")
    system = etree.SubElement(ssd, _q("ssd", "System"), name=name)
    bindings = etree.SubElement(system, _q("ssd", "ParameterBindings"))
    etree.SubElement(bindings, _q("ssd", "ParameterBinding"), source=f"resources/{default}.ssv")
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    connected_inputs = {(b, bv) for _, _, b, bv in connections}
    units = set()
    for inst, info in infos.items():
        units |= _component(elements, inst, info, connected_inputs, sets, descriptions)
    links = etree.SubElement(system, _q("ssd", "Connections"))
    for a, av, b, bv in connections:
        etree.SubElement(links, _q("ssd", "Connection"), startElement=a, startConnector=av,
                         endElement=b, endConnector=bv)
    if units:
        ssd.append(_units_element("ssd", units, unit_table))
    _default_experiment(ssd, step, stop_time)
    validate_xml(ssd, "ssd", SSD_NAME)

    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD_NAME, _xml_bytes(ssd))
        for entry, root in ssv_files.items():
            z.writestr(entry, _xml_bytes(root))
        for fmu, info in sorted(by_file.items()):
            z.write(fmu, f"resources/{info.model}.fmu")
    os.replace(partial, path)
    return path


def _xml_bytes(root):
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def nominal_stop_time(case):
    """Time [s] to drive the flat run-in and the section at the commanded speed.

    The rear wheel starts behind x = 0 and leaves the section later; the master runs
    until it has (see master.simulate), which a fixed stop time cannot express.
    """
    from terrain_profile.profile import DEFAULT_RUN_IN
    run_in = case.settings.get("terrain", {}).get("run_in", DEFAULT_RUN_IN)
    return (run_in + case.length) / (case.speed * master.MPH)


def write_ssp(path, cases, default=None, fmus=None):
    """Write the rover system with one parameter set per case.

    Parameters
    ----------
    path : path-like
        The .ssp file.
    cases : dict
        {set name: master.Case}; all cases need the same communication step.
    default : str, optional
        The default set (DEFAULT_SET if present, else the first).
    fmus : dict, optional
        {FMU name: .fmu path} (default: the project's, built on demand).
    """
    if not cases:
        raise ValueError("write_ssp needs at least one case")
    steps = {c.step for c in cases.values()}
    if len(steps) != 1:
        raise ValueError(f"all cases of one SSP need the same communication step; got "
                         f"{', '.join(f'{s:g}' for s in sorted(steps))} s")
    if default is None:
        default = DEFAULT_SET if DEFAULT_SET in cases else next(iter(cases))
    if fmus is None:
        from cosim.build import ensure_fmu
        fmus = {name: ensure_fmu(name) for name in set(master.INSTANCES.values())}
    instances = {inst: fmus[name] for inst, name in master.INSTANCES.items()}
    sets = {key: case_parameters(c) for key, c in cases.items()}
    descriptions = {key: (f"{c.surface} at {c.speed:g} m/h, section {c.length:g} m, seed "
                          f"{c.seed}; nominal drive time {nominal_stop_time(c):.4g} s")
                    for key, c in cases.items()}
    if default not in cases:
        raise ValueError(f"default parameter set {default!r} is not among {', '.join(cases)}")
    return write_system(path, instances, master.connections(), sets, default,
                        steps.pop(), nominal_stop_time(cases[default]), descriptions,
                        name="lunar_rover")


# -- reading ----------------------------------------------------------------------------
def check_entry_name(name, archive):
    """SspError if a zip entry name is absolute, climbs out of its folder or is not
    a plain relative POSIX path."""
    if "\\" in name or "\x00" in name:
        raise SspError(f"{archive}: entry {name!r} has a backslash or NUL in its name")
    parts = name.split("/")
    if name.startswith("/") or (parts and ":" in parts[0]):
        raise SspError(f"{archive}: entry {name!r} is an absolute path: it would be "
                       "written outside the extraction folder")
    if ".." in parts:
        raise SspError(f"{archive}: entry {name!r} climbs out of the extraction folder "
                       "('..' in its path)")


def _check_archive(zf, archive):
    """Check every entry of an open zip before anything is read from it."""
    infos = zf.infolist()
    if len(infos) > MAX_ENTRIES:
        raise SspError(f"{archive} has {len(infos)} entries: more than {MAX_ENTRIES}")
    total = 0
    seen = set()
    for info in infos:
        check_entry_name(info.filename, archive)
        if stat.S_ISLNK(info.external_attr >> 16):
            raise SspError(f"{archive}: entry {info.filename!r} is a symbolic link")
        if info.filename in seen:
            raise SspError(f"{archive}: entry {info.filename!r} appears twice")
        seen.add(info.filename)
        total += info.file_size
    if total > MAX_UNCOMPRESSED:
        raise SspError(f"{archive} unpacks to {total} bytes: more than {MAX_UNCOMPRESSED}")


#: What reading a damaged zip entry raises.
_CORRUPT = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError)


def _read_entry(zf, name, archive):
    try:
        return zf.read(name)
    except KeyError:
        raise SspError(f"{archive} has no entry {name!r}") from None
    except _CORRUPT as exc:
        raise SspError(f"{archive}: entry {name!r} cannot be read ({exc}): the archive "
                       "is corrupt or truncated") from None


def _open_zip(source, archive):
    try:
        zf = zipfile.ZipFile(source)
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise SspError(f"{archive} is not a readable zip archive ({exc}); an SSP is a zip "
                       f"file with {SSD_NAME} at its root") from None
    try:
        _check_archive(zf, archive)
    except SspError:
        zf.close()
        raise
    return zf


def _resolve_source(source, what, entries):
    """Archive entry of an SSD-relative URI; SspError if it leaves the archive or is missing."""
    if not source or "://" in source or source.startswith("/"):
        raise SspError(f"{what} source {source!r} is not a path inside the archive")
    entry = posixpath.normpath(source)
    if entry.startswith("../") or entry == "..":
        raise SspError(f"{what} source {source!r} points outside the archive")
    if entry not in entries:
        raise SspError(f"{what} references {source!r}, which is not in the archive")
    return entry


@dataclass
class _Fmu:
    """An FMU inside the SSP, described by its (safely parsed) model description."""
    entry: str
    model: str
    variables: dict  # name -> (causality, type)


def _read_fmu(zf, entry, archive):
    data = _read_entry(zf, entry, archive)
    what = f"{archive}:{entry}"
    with _open_zip(io.BytesIO(data), what) as fmu:
        md = parse_xml(_read_entry(fmu, "modelDescription.xml", what),
                       f"{what}/modelDescription.xml")
    if md.tag != "fmiModelDescription" or md.get("fmiVersion") != "2.0":
        raise SspError(f"{what} is not an FMI 2.0 FMU")
    cs = md.find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        raise SspError(f"{what} is not a co-simulation FMU")
    variables = {}
    for var in md.iterfind("ModelVariables/ScalarVariable"):
        typed = next((child.tag for child in var if child.tag in
                      ("Real", "Integer", "Boolean", "String", "Enumeration")), None)
        variables[var.get("name")] = (var.get("causality", "local"), typed)
    return _Fmu(entry, cs.get("modelIdentifier"), variables)


def _parameter_values(pset, what):
    """{name: value} of an ssv:ParameterSet element."""
    values = {}
    for p in pset.iterfind("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        typed = p[0] if len(p) else None
        kind = etree.QName(typed).localname if typed is not None else None
        if kind not in _SUPPORTED_TYPES:
            raise SspError(f"{what}: parameter {name!r} is of type {kind}: only Real and "
                           "Integer parameters are supported")
        try:
            value = _SUPPORTED_TYPES[kind](typed.get("value"))
        except (TypeError, ValueError):
            raise SspError(f"{what}: parameter {name!r} has value {typed.get('value')!r}, "
                           f"not a {kind}") from None
        if kind == "Real" and not math.isfinite(value):
            raise SspError(f"{what}: parameter {name!r} = {value} is not finite")
        if name in values:
            raise SspError(f"{what}: parameter {name!r} is given twice")
        values[name] = value
    return values


@dataclass
class SspSystem:
    """A validated SSP archive.

    Attributes
    ----------
    path : Path
        The .ssp file.
    components : dict
        {instance: _Fmu} (its archive entry, model identifier and variables).
    connections : list
        (from instance, output, to instance, input) tuples.
    system_sets : dict
        {set name: {instance: {variable: value}}} of the .ssv files.
    component_sets : dict
        {set name: {instance: {variable: value}}} of the components' inline bindings.
    bound : list
        Set names bound by the system's own ParameterBindings, in order.
    component_order : dict
        {instance: [set names of its bindings, in order]}.
    start_time, stop_time : float or None
        DefaultExperiment [s].
    step : float or None
        OSP FixedStepAlgorithm baseStepSize [s].
    names : list
        All set names: those of the .ssv files, then those only the components bind.
    """
    path: Path
    components: dict
    connections: list
    system_sets: dict
    component_sets: dict
    bound: list
    component_order: dict
    start_time: float = 0.0
    stop_time: float | None = None
    step: float | None = None
    names: list = field(default_factory=list)

    def parameters(self, name=None):
        """{instance: {variable: value}} of parameter set ``name``.

        ``name`` None: the SSD's own bindings as SSP 1.0 defines them (component
        bindings in order, later ones taking priority, then the system's bindings, which
        take priority over the components'). A name: exactly that set.
        """
        if name is None:
            values = {}
            for inst, order in self.component_order.items():
                for set_key in order:
                    values.setdefault(inst, {}).update(self.component_sets[set_key][inst])
            for set_key in self.bound:
                for inst, vs in self.system_sets[set_key].items():
                    values.setdefault(inst, {}).update(vs)
            return values
        if name not in self.names:
            raise SspError(f"{self.path.name} has no parameter set {name!r}: its sets are "
                           f"{', '.join(self.names) or 'none'}")
        return {inst: dict(vs) for inst, vs in
                (self.system_sets.get(name) or self.component_sets[name]).items()}

    def extract_fmus(self, folder):
        """Extract the components' FMUs into ``folder``; returns {instance: path}."""
        folder = Path(folder).resolve()
        paths = {}
        with _open_zip(self.path, self.path.name) as zf:
            for inst, fmu in self.components.items():
                target = (folder / fmu.entry).resolve()
                if not target.is_relative_to(folder):
                    raise SspError(f"{fmu.entry!r} would be written outside {folder}")
                if not target.exists():
                    target.parent.mkdir(parents=True, exist_ok=True)
                    target.write_bytes(_read_entry(zf, fmu.entry, self.path.name))
                paths[inst] = target
        return paths


def read_ssp(path):
    """Read and check an SSP archive; returns an SspSystem, SspError on any problem."""
    path = Path(path)
    archive = path.name
    if not path.is_file():
        raise SspError(f"SSP file {str(path)!r} does not exist")
    with _open_zip(path, archive) as zf:
        entries = set(zf.namelist())
        for name in sorted(entries):
            _read_entry(zf, name, archive)  # decompresses and checks the CRC of every entry
        if SSD_NAME not in entries:
            raise SspError(f"{archive} has no {SSD_NAME} at its root")
        ssd = parse_xml(_read_entry(zf, SSD_NAME, archive), f"{archive}:{SSD_NAME}")
        validate_xml(ssd, "ssd", f"{archive}:{SSD_NAME}")
        if ssd.get("version") != SSP_VERSION:
            raise SspError(f"{archive}: SSD version {ssd.get('version')!r} is not supported: "
                           f"this reader reads SSP {SSP_VERSION}")
        system = ssd.find("ssd:System", NS)
        if system.find("ssd:Elements/ssd:System", NS) is not None:
            raise SspError(f"{archive}: nested systems are not supported")
        components, declared = _read_components(zf, system, entries, archive)
        connections = _read_connections(system, components, declared, archive)
        system_sets, set_of_entry = _read_ssv_files(zf, entries, components, archive)
        bound = []
        for b in system.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            if b.get("source") is None:
                raise SspError(f"{archive}: inline system-level parameter values are not "
                               "supported; bind a .ssv file")
            entry = _resolve_source(b.get("source"), "the system's parameter binding", entries)
            bound.append(set_of_entry.get(entry))
        component_sets, order = _read_component_sets(system, components, archive)
    _check_consistent(system_sets, component_sets, archive)
    experiment = ssd.find("ssd:DefaultExperiment", NS)
    start, stop, step = 0.0, None, None
    if experiment is not None:
        start = float(experiment.get("startTime", 0.0))
        stop = float(experiment.get("stopTime")) if experiment.get("stopTime") else None
        fixed = experiment.find(f"ssd:Annotations/ssc:Annotation[@type='{OSP_ANNOTATION}']"
                                "/osp:Algorithm/osp:FixedStepAlgorithm", NS)
        if fixed is not None:
            step = float(fixed.get("baseStepSize"))
    names = list(system_sets) + [n for n in component_sets if n not in system_sets]
    return SspSystem(path, components, connections, system_sets, component_sets, bound,
                     order, start, stop, step, names)


def _read_components(zf, system, entries, archive):
    components, declared = {}, {}
    fmus = {}
    for comp in system.iterfind("ssd:Elements/ssd:Component", NS):
        name = comp.get("name")
        if name in components:
            raise SspError(f"{archive}: component name {name!r} is used twice")
        kind = comp.get("type", "application/x-fmu-sharedlibrary")
        if kind != "application/x-fmu-sharedlibrary":
            raise SspError(f"{archive}: component {name!r} is of type {kind}: only FMUs "
                           "are supported")
        entry = _resolve_source(comp.get("source"), f"component {name!r}", entries)
        if entry not in fmus:
            fmus[entry] = _read_fmu(zf, entry, archive)
        fmu = fmus[entry]
        components[name] = fmu
        declared[name] = {}
        for c in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            cname, ckind = c.get("name"), c.get("kind")
            if cname not in fmu.variables:
                raise SspError(f"{archive}: component {name!r} declares connector {cname!r}, "
                               f"which {fmu.entry} does not have")
            causality, typed = fmu.variables[cname]
            if ckind in ("input", "output", "parameter") and ckind != causality:
                raise SspError(f"{archive}: connector {name}.{cname} is declared {ckind}, "
                               f"but is an {causality} of {fmu.entry}")
            declared[name][cname] = causality
    if not components:
        raise SspError(f"{archive}: the system has no components")
    return components, declared


def _read_connections(system, components, declared, archive):
    links = []
    for c in system.iterfind("ssd:Connections/ssd:Connection", NS):
        a, av = c.get("startElement"), c.get("startConnector")
        b, bv = c.get("endElement"), c.get("endConnector")
        what = f"{archive}: connection {a}.{av} -> {b}.{bv}"
        for inst, var, role in ((a, av, "output"), (b, bv, "input")):
            if inst is None or inst not in components:
                raise SspError(f"{what} names component {inst!r}, which the system does not "
                               f"have (components: {', '.join(components)})")
            if var not in declared[inst]:
                raise SspError(f"{what}: component {inst!r} has no connector {var!r}")
            if declared[inst][var] != role:
                raise SspError(f"{what}: {inst}.{var} is an {declared[inst][var]}, "
                               f"not an {role}")
        if c.find("ssc:LinearTransformation", NS) is not None or len(c):
            raise SspError(f"{what} has a transformation: not supported")
        links.append((a, av, b, bv))
    return links


def _check_parameter(components, inst, var, what):
    if inst not in components:
        raise SspError(f"{what} names component {inst!r}, which the system does not have")
    causality, _ = components[inst].variables.get(var, (None, None))
    if causality not in ("parameter", "input"):
        raise SspError(f"{what} names {inst}.{var}, which is not a parameter or input of "
                       f"{components[inst].entry}")


def _read_ssv_files(zf, entries, components, archive):
    """({set name: {instance: {variable: value}}}, {entry: set name}) of the .ssv files."""
    sets, set_of_entry = {}, {}
    for entry in sorted(e for e in entries if e.endswith(".ssv")):
        what = f"{archive}:{entry}"
        root = parse_xml(_read_entry(zf, entry, archive), what)
        validate_xml(root, "ssv", what)
        name = root.get("name")
        if name in sets:
            raise SspError(f"{what}: parameter set name {name!r} is used by another .ssv")
        values = {}
        for full, value in _parameter_values(root, what).items():
            inst, dot, var = full.partition(".")
            if not dot:
                raise SspError(f"{what}: parameter {full!r} is not a hierarchical name "
                               "<component>.<variable>")
            _check_parameter(components, inst, var, what)
            values.setdefault(inst, {})[var] = value
        sets[name] = values
        set_of_entry[entry] = name
    return sets, set_of_entry


def _read_component_sets(system, components, archive):
    sets, order = {}, {}
    for comp in system.iterfind("ssd:Elements/ssd:Component", NS):
        inst = comp.get("name")
        for b in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            if b.get("source") is not None:
                raise SspError(f"{archive}: component {inst!r} binds {b.get('source')!r}: "
                               "component bindings must be inline")
            pset = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            if pset is None:
                raise SspError(f"{archive}: a parameter binding of {inst!r} has no "
                               "ssv:ParameterSet")
            what = f"{archive}: parameter set {pset.get('name')!r} of component {inst!r}"
            validate_xml(pset, "ssv", what)
            values = _parameter_values(pset, what)
            for var in values:
                _check_parameter(components, inst, var, what)
            name = pset.get("name")
            if inst in sets.setdefault(name, {}):
                raise SspError(f"{what} is bound twice")
            sets[name][inst] = values
            order.setdefault(inst, []).append(name)
    return sets, order


def _check_consistent(system_sets, component_sets, archive):
    """A set in both forms must give the same values."""
    for name in set(system_sets) & set(component_sets):
        a = {(i, v): x for i, vs in system_sets[name].items() for v, x in vs.items()}
        b = {(i, v): x for i, vs in component_sets[name].items() for v, x in vs.items()}
        if a != b:
            diff = sorted(set(a.items()) ^ set(b.items()))[0]
            raise SspError(f"{archive}: parameter set {name!r} differs between its .ssv file "
                           f"and the component bindings (first difference at "
                           f"{diff[0][0]}.{diff[0][1]})")


# -- the rover system -------------------------------------------------------------------
def check_rover_system(system):
    """SspError unless the SSP is the rover system the master runs."""
    models = {inst: fmu.model for inst, fmu in system.components.items()}
    if models != master.INSTANCES:
        raise SspError(f"{system.path.name} is not the rover system: its components are "
                       f"{models}, the master needs {master.INSTANCES}")
    missing = set(master.connections()) - set(system.connections)
    extra = set(system.connections) - set(master.connections())
    if missing or extra:
        first = sorted(missing or extra)[0]
        raise SspError(f"{system.path.name} is not the rover system: connection "
                       f"{first[0]}.{first[1]} -> {first[2]}.{first[3]} is "
                       f"{'missing' if missing else 'not part of it'}")


def load_case(path, parameter_set=None):
    """(SspSystem, set name, master.Case) of parameter set ``parameter_set`` of an SSP.

    ``parameter_set`` None: the set the system binds (the default case).
    """
    system = read_ssp(path)
    check_rover_system(system)
    name = parameter_set
    if name is None:
        if len(system.bound) != 1 or system.bound[0] is None:
            raise SspError(f"{system.path.name} binds no single parameter set at the system "
                           f"level: choose one of {', '.join(system.names)}")
        name = system.bound[0]
    if system.step is None:
        raise SspError(f"{system.path.name} gives no communication step (DefaultExperiment "
                       "annotation osp:FixedStepAlgorithm baseStepSize)")
    case = case_from_parameters(system.parameters(name), system.step)
    try:
        case.parameters(master.soil_codes())
    except ValueError as exc:
        raise SspError(f"parameter set {name!r}: {exc}") from None
    return system, name, case


def simulate_case(system, case, workdir=None, progress=None, max_time=None):
    """Run ``case`` with the master on the FMUs of ``system`` (an SspSystem of the rover
    system); returns a master.Result. The FMUs are extracted into a temporary folder
    inside ``workdir`` (default: the system's temporary folder), removed afterwards;
    ``progress`` and ``max_time`` [s] are those of master.simulate."""
    with tempfile.TemporaryDirectory(prefix="ssp_", dir=workdir) as folder:
        backend = master.FmiBackend(system.extract_fmus(folder))
        return master.simulate(case, backend, progress=progress, max_time=max_time)


def simulate_ssp(path, parameter_set=None, workdir=None, progress=None, max_time=None):
    """Run parameter set ``parameter_set`` of an SSP (:func:`load_case`) with the master
    (:func:`simulate_case`); returns (set name, master.Result)."""
    system, name, case = load_case(path, parameter_set)
    return name, simulate_case(system, case, workdir, progress, max_time)


# -- one container FMU of the system (fmu-manipulation-toolbox) -------------------------
#: Order of the container's embedded FMUs: in its sequential mode every FMU steps with
#: the freshest outputs of those before it, so rover -> terrain -> wheels is the master's
#: Gauss-Seidel scheme (the forces of step k come from the rover's state at t_k).
CONTAINER_ORDER = ("rover", "terrain", "wheel1", "wheel2", "wheel3")


def container_ports(system):
    """(inputs, outputs) the container exposes, each [(instance, variable)] from the
    components' model descriptions: every input no connection feeds and every output no
    connection reads. (The connected outputs the container shows as local variables,
    under the same name ``<instance>.<variable>``.)"""
    fed = {(b, bv) for _, _, b, bv in system.connections}
    read = {(a, av) for a, av, _, _ in system.connections}
    ports = {"input": [], "output": []}
    for inst in CONTAINER_ORDER:
        for var, (causality, _) in system.components[inst].variables.items():
            if causality in ports and (inst, var) not in (fed if causality == "input" else read):
                ports[causality].append((inst, var))
    return ports["input"], ports["output"]


def _complete_container_description(fmu_path, fmus, stop_time):
    """Give the container's Reals the units of the embedded FMUs' variables (with their
    UnitDefinitions; ``time`` in s) and its DefaultExperiment the case's stop time.
    fmu-manipulation-toolbox 2.0 writes neither; the container's runtime reads its own
    configuration (resources/container.txt), not these attributes."""
    infos = {inst: _fmu_info(path) for inst, path in fmus.items()}
    table = {u: a for info in infos.values() for u, a in info.units.items()}
    table.setdefault("s", {"s": "1"})
    with zipfile.ZipFile(fmu_path) as z:
        entries = [(item, z.read(item)) for item in z.infolist()]
    md = next(data for item, data in entries if item.filename == "modelDescription.xml")
    root = etree.fromstring(md)
    used = set()
    for var in root.iterfind("ModelVariables/ScalarVariable"):
        real = var.find("Real")
        inst, _, name = var.get("name").partition(".")
        unit = "s" if var.get("causality") == "independent" else (
            infos[inst].variables[name].unit if inst in infos and name in infos[inst].variables
            else None)
        if real is not None and unit:
            real.set("unit", unit)
            used.add(unit)
    definitions = etree.Element("UnitDefinitions")
    for unit in sorted(used):
        etree.SubElement(etree.SubElement(definitions, "Unit", name=unit), "BaseUnit",
                         **table[unit])
    root.find("CoSimulation").addnext(definitions)
    root.find("DefaultExperiment").set("stopTime", repr(float(stop_time)))
    partial = fmu_path.with_name(fmu_path.name + ".partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as out:
        for item, data in entries:
            out.writestr(item, _xml_bytes(root) if item.filename == "modelDescription.xml"
                         else data)
    os.replace(partial, fmu_path)


class _MessageFilter:
    """logging filter that drops the records whose message starts with ``prefix``."""

    def __init__(self, prefix):
        self.prefix = prefix

    def filter(self, record):
        return not record.getMessage().startswith(self.prefix)


def write_container(ssp_path, out, parameter_set=None):
    """One FMI 2.0 co-simulation FMU of the whole system, made with fmu-manipulation-
    toolbox's FMU Container from the FMUs of an SSP, parameter set ``parameter_set``
    baked in as start values, the communication step of the SSP, the set's nominal drive
    time as stop time, and the master's scheme (CONTAINER_ORDER). Every variable it
    exposes is named ``<instance>.<variable>`` and has its embedded variable's unit."""
    import json
    import logging
    import shutil
    from fmu_manipulation_toolbox.assembly import Assembly, AssemblyError

    system, name, case = load_case(ssp_path, parameter_set)
    out = Path(out)
    if out.suffix != ".fmu":
        raise ValueError(f"container {str(out)!r}: the file name must end in .fmu")
    inputs, outputs = container_ports(system)
    with tempfile.TemporaryDirectory(prefix="container_") as folder:
        folder = Path(folder)
        fmus = system.extract_fmus(folder)
        files = {inst: f"{inst}.fmu" for inst in CONTAINER_ORDER}
        description = {
            "name": out.name, "step_size": case.step, "sequential": True,
            # every port is listed below, by its <instance>.<variable> name
            "auto_input": False, "auto_output": False,
            "fmu": [files[inst] for inst in CONTAINER_ORDER],
            "path": {files[inst]: str(fmus[inst].relative_to(folder)) for inst in CONTAINER_ORDER},
            "link": [[files[a], av, files[b], bv] for a, av, b, bv in system.connections],
            "input": [[f"{inst}.{var}", files[inst], var] for inst, var in inputs],
            "output": [[files[inst], var, f"{inst}.{var}"] for inst, var in outputs],
            "start": [[files[inst], var, value]
                      for inst, values in case_parameters(case).items()
                      for var, value in values.items()],
        }
        (folder / "container.json").write_text(json.dumps(description, indent=1))
        # the toolbox (2.0: its initialization order ignores the ModelStructure) reports
        # the loop rover -> terrain -> wheels -> rover, which the rover breaks: its
        # outputs depend on no input, and CONTAINER_ORDER initializes it first
        toolbox_log = logging.getLogger("fmu_manipulation_toolbox")
        rover_loop = _MessageFilter(f"Loop of links through the embedded FMU '{files['rover']}'")
        toolbox_log.addFilter(rover_loop)
        try:
            Assembly("container.json", fmu_directory=folder).make_fmu()
        except AssemblyError as exc:
            raise SspError(f"fmu-manipulation-toolbox refused the container: {exc}") from None
        finally:
            toolbox_log.removeFilter(rover_loop)
        _complete_container_description(folder / out.name, fmus, nominal_stop_time(case))
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(folder / out.name, out)
    return name, out


# -- command line -----------------------------------------------------------------------
def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m cosim.ssp",
        description="Write or check SSP archives of the lunar rover system.")
    sub = parser.add_subparsers(dest="command", required=True)
    write = sub.add_parser("write", help="write the system with the standard parameter sets "
                           f"({', '.join(STANDARD_SURFACES)} at "
                           f"{' and '.join(f'{v:g}' for v in STANDARD_SPEEDS)} m/h)")
    write.add_argument("--out", required=True, help="the .ssp file to write")
    write.add_argument("--length", type=float, default=10.0,
                       help="length of the rough section in m (default 10)")
    write.add_argument("--seed", type=int, default=1, help="terrain seed (default 1)")
    write.add_argument("--step", type=float, default=None,
                       help="communication step in s (default: "
                            f"{standard_step():g}, half the smallest default step of the "
                            "surfaces: one SSP has one step, and Jacobi engines need half "
                            "the step of our master)")
    check = sub.add_parser("check", help="validate an SSP and list its parameter sets")
    check.add_argument("file")
    container = sub.add_parser("container", help="pack a parameter set of an SSP into one "
                               "container FMU (needs fmu-manipulation-toolbox)")
    container.add_argument("--ssp", required=True, help="the .ssp file")
    container.add_argument("--parameter-set", help="the set (default: the one the SSP binds)")
    container.add_argument("--out", required=True, help="the .fmu file to write")
    args = parser.parse_args(argv)
    try:
        if args.command == "write":
            cases = standard_cases(args.length, args.seed, args.step)
            for case in cases.values():
                case.parameters(master.soil_codes())
            out = Path(args.out)
            if out.suffix != ".ssp":
                raise ValueError(f"--out {args.out!r}: the file name must end in .ssp")
            print(write_ssp(out, cases))
        elif args.command == "container":
            name, out = write_container(args.ssp, args.out, args.parameter_set)
            print(f"{out} (parameter set {name})")
        else:
            system = read_ssp(args.file)
            check_rover_system(system)
            print(f"{args.file}: valid SSP {SSP_VERSION}, {len(system.components)} components, "
                  f"{len(system.connections)} connections; parameter sets: "
                  f"{', '.join(system.names)} (default {system.bound[0] if system.bound else '-'})")
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
