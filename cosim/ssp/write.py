"""Writing SSP 1.0 archives: any system of FMI 2.0 co-simulation FMUs
(:func:`write_system`), and the rover system with one parameter set per case
(:func:`write_ssp`).
"""
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from lxml import etree

from cosim import systems
from cosim.outputs.staging import whole_file
from cosim.ssp.cases import DEFAULT_SET, case_parameters, nominal_stop_time
from cosim.ssp.safe_xml import (NS, OMS_ANNOTATION, OSP_ANNOTATION, SSD_NAME, SSP_VERSION, SUPPORTED_TYPES,
                                qname, validate_xml, xml_bytes)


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


def fmu_info(path):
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
    element = etree.Element(qname(prefix, "Units"))
    for name in sorted(units):
        unit = etree.SubElement(element, qname("ssc", "Unit"), name=name)
        etree.SubElement(unit, qname("ssc", "BaseUnit"), **table[name])
    return element


def _parameter_set(set_key, entries, description):
    """(ssv:ParameterSet, units used) of ``entries`` [(name, value, _Var)]."""
    root = etree.Element(qname("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version=SSP_VERSION, name=set_key)
    if description:
        root.set("description", description)
    params = etree.SubElement(root, qname("ssv", "Parameters"))
    units = set()
    for name, value, var in entries:
        p = etree.SubElement(params, qname("ssv", "Parameter"), name=name)
        typed = etree.SubElement(p, qname("ssv", var.kind),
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
        if variables[inst][var].kind not in SUPPORTED_TYPES:
            raise ValueError(f"{inst}.{var} is of type {variables[inst][var].kind}: only Real "
                             "and Integer parameters are supported")
    complete = {}
    for set_key, values in parameter_sets.items():
        full = {}
        for inst, var in names:
            v = variables[inst][var]
            full.setdefault(inst, {})[var] = SUPPORTED_TYPES[v.kind](
                values.get(inst, {}).get(var, v.start))
        complete[set_key] = full
    return complete


def _component(elements, inst, info, connected_inputs, sets, descriptions):
    """Append the ssd:Component of ``inst``; returns the units it uses.

    Connectors: the outputs, and the connected inputs only (fmpy.ssp writes every input
    connector on every step, 0.0 if unconnected, which would override a bound value).
    Bindings: one inline set per entry of ``sets`` (in order) that names the instance.
    """
    comp = etree.SubElement(elements, qname("ssd", "Component"), name=inst,
                            source=f"resources/{info.model}.fmu",
                            type="application/x-fmu-sharedlibrary")
    connectors = etree.SubElement(comp, qname("ssd", "Connectors"))
    units = set()
    for name, var in info.variables.items():
        if var.causality == "output" or (var.causality == "input"
                                         and (inst, name) in connected_inputs):
            c = etree.SubElement(connectors, qname("ssd", "Connector"), name=name,
                                 kind=var.causality)
            typed = etree.SubElement(c, qname("ssc", var.kind))
            if var.kind == "Real" and var.unit:
                typed.set("unit", var.unit)
                units.add(var.unit)
    bindings = etree.SubElement(comp, qname("ssd", "ParameterBindings"))
    for set_key, values in sets.items():
        if values.get(inst):
            entries = [(name, value, info.variables[name]) for name, value in values[inst].items()]
            root, used = _parameter_set(set_key, entries, descriptions.get(set_key))
            units |= used
            binding = etree.SubElement(bindings, qname("ssd", "ParameterBinding"))
            etree.SubElement(binding, qname("ssd", "ParameterValues")).append(root)
    if not len(bindings):
        comp.remove(bindings)
    return units


def _default_experiment(ssd, step, stop_time):
    experiment = etree.SubElement(ssd, qname("ssd", "DefaultExperiment"), startTime="0.0",
                                  stopTime=repr(float(stop_time)))
    notes = etree.SubElement(experiment, qname("ssd", "Annotations"))
    note = etree.SubElement(notes, qname("ssc", "Annotation"), type=OSP_ANNOTATION)
    algorithm = etree.SubElement(note, qname("osp", "Algorithm"))
    etree.SubElement(algorithm, qname("osp", "FixedStepAlgorithm"), baseStepSize=repr(float(step)))


def _system_annotations(system, step):
    """The system's master for OMSimulator (its ``org.openmodelica`` annotation, which it
    reads from the system's first annotation and without which it cannot add the system:
    "Unable to add System"): the fixed-step master oms-ma at the archive's step.
    Measured with OMSimulator v3.0.0.post111 (commit b3cd4589, built from its sources) on
    2026-12-24: the archive runs as written (docs/interoperability.md)."""
    notes = etree.SubElement(system, qname("ssd", "Annotations"))
    note = etree.SubElement(notes, qname("ssc", "Annotation"), type=OMS_ANNOTATION)
    oms = etree.SubElement(note, qname("oms", "Annotations"))
    info = etree.SubElement(oms, qname("oms", "SimulationInformation"))
    etree.SubElement(info, qname("oms", "FixedStepMaster"), description="oms-ma",
                     stepSize=repr(float(step)))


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
        Communication step [s], written as the OSP FixedStepAlgorithm annotation and as
        OMSimulator's fixed-step master (_system_annotations).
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
    by_file = {p: fmu_info(p) for p in set(files.values())}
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

    ssd = etree.Element(qname("ssd", "SystemStructureDescription"), nsmap=NS,
                        version=SSP_VERSION, name=name,
                        generationTool="lunar-rover-cosim (python -m cosim.ssp)")
    system = etree.SubElement(ssd, qname("ssd", "System"), name=name)
    bindings = etree.SubElement(system, qname("ssd", "ParameterBindings"))
    etree.SubElement(bindings, qname("ssd", "ParameterBinding"), source=f"resources/{default}.ssv")
    elements = etree.SubElement(system, qname("ssd", "Elements"))
    connected_inputs = {(b, bv) for _, _, b, bv in connections}
    units = set()
    for inst, info in infos.items():
        units |= _component(elements, inst, info, connected_inputs, sets, descriptions)
    links = etree.SubElement(system, qname("ssd", "Connections"))
    for a, av, b, bv in connections:
        etree.SubElement(links, qname("ssd", "Connection"), startElement=a, startConnector=av,
                         endElement=b, endConnector=bv)
    _system_annotations(system, step)
    if units:
        ssd.append(_units_element("ssd", units, unit_table))
    _default_experiment(ssd, step, stop_time)
    validate_xml(ssd, "ssd", SSD_NAME)

    path = Path(path)
    with whole_file(path) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD_NAME, xml_bytes(ssd))
        for entry, root in ssv_files.items():
            z.writestr(entry, xml_bytes(root))
        for fmu, info in sorted(by_file.items()):
            z.write(fmu, f"resources/{info.model}.fmu")
    return path



#: The SSD system's name of each rover's system.
SYSTEM_NAMES = {"planar": "lunar_rover", "spatial": "lunar_rover_spatial"}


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
    rovers = {c.rover for c in cases.values()}
    if len(rovers) != 1:
        raise ValueError(f"all cases of one SSP need the same rover; got "
                         f"{', '.join(sorted(rovers))}")
    rover = rovers.pop()
    # the system: the planar rover's (cosim.master) or the spatial one's (cosim.spatial)
    system, connections = systems.SYSTEMS[rover].instances, systems.SYSTEMS[rover].connections()
    if default is None:
        default = DEFAULT_SET if DEFAULT_SET in cases else next(iter(cases))
    if fmus is None:
        from cosim.build import ensure_fmu
        fmus = {fmu: ensure_fmu(fmu) for fmu in set(system.values())}
    instances = {inst: fmus[fmu] for inst, fmu in system.items()}
    sets = {key: case_parameters(c) for key, c in cases.items()}
    descriptions = {key: (f"{c.surface} at {c.speed:g} m/h, section {c.length:g} m, seed "
                          f"{c.seed}; stop time {nominal_stop_time(c):.4g} s (covers the analysis window)")
                    for key, c in cases.items()}
    if default not in cases:
        raise ValueError(f"default parameter set {default!r} is not among {', '.join(cases)}")
    return write_system(path, instances, connections, sets, default,
                        steps.pop(), nominal_stop_time(cases[default]), descriptions,
                        name=SYSTEM_NAMES[rover])
