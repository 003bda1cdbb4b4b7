"""SSP archives (cosim/ssp/): what the writer produces, what the reader accepts, and
the refusal of malformed, truncated or hostile archives.

These tests use a two-instance system of a small FMU that holds only its model
description (the reader and writer never run an FMU), so they do not wait for the
project's FMUs; the rover system's SSP is tested in test_ssp_rover.py.
"""
import io
import os
import stat
import zipfile

import pytest
import xmlschema
from lxml import etree
from pyssp_standard.standard import ModelicaStandard

from cosim.ssp.read import read_ssp
from cosim.ssp.safe_xml import SSD_NAME, SspError, qname, validate_xml
from cosim.ssp.write import write_system

MODEL_DESCRIPTION = b"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Gain" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
    variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Gain" needsExecutionTool="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="gain" valueReference="0" causality="parameter" variability="fixed">
      <Real start="2" unit="N"/></ScalarVariable>
    <ScalarVariable name="code" valueReference="1" causality="parameter" variability="fixed">
      <Integer start="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous">
      <Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous"
        initial="exact"><Real start="0" unit="N"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="4"/></Outputs></ModelStructure>
</fmiModelDescription>
"""
SETS = {"one": {"a": {"gain": 3.0, "u": 1.0}},
        "two": {"a": {"gain": 5.0, "code": 2}, "b": {"gain": 4.0}}}
#: SETS as every reading sees them: completed with the FMU's start values.
COMPLETE = {"one": {"a": {"gain": 3.0, "code": 1, "u": 1.0}, "b": {"gain": 2.0}},
            "two": {"a": {"gain": 5.0, "code": 2, "u": 0.0}, "b": {"gain": 4.0}}}
XXE = b'<!DOCTYPE x [<!ENTITY secret SYSTEM "file:///etc/hostname">]>\n'


def write_fmu(path, model_description=MODEL_DESCRIPTION):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", model_description)
    return path


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp")
    fmu = write_fmu(folder / "Gain.fmu")
    return write_system(folder / "gain.ssp", {"a": fmu, "b": fmu}, [("a", "y", "b", "u")],
                            SETS, "one", step=0.1, stop_time=0.5,
                            descriptions={"one": "first set"})


def rewrite(src, dst, replace=None, add=None):
    """Copy an archive, replacing (value bytes) or dropping (value None) entries."""
    replace = replace or {}
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w") as b:
        for info in a.infolist():
            if info.filename in replace:
                if replace[info.filename] is not None:
                    b.writestr(info.filename, replace[info.filename])
            else:
                b.writestr(info, a.read(info))
        for name, data in (add or {}).items():
            b.writestr(name, data)
    return dst


def ssd_text(archive):
    with zipfile.ZipFile(archive) as z:
        return z.read(SSD_NAME)


# -- the writer and the reader ---------------------------------------------------------
def test_archive_layout(archive):
    with zipfile.ZipFile(archive) as z:
        assert sorted(z.namelist()) == [SSD_NAME, "resources/Gain.fmu",
                                        "resources/one.ssv", "resources/two.ssv"]


def test_round_trip_of_parameter_sets_structure_and_experiment(archive):
    system = read_ssp(archive)
    assert system.names == ["one", "two"] and system.bound == ["one"]
    assert {name: system.parameters(name) for name in system.names} == COMPLETE
    assert system.component_sets == system.system_sets == COMPLETE
    assert system.connections == [("a", "y", "b", "u")]
    assert {i: f.model for i, f in system.components.items()} == {"a": "Gain", "b": "Gain"}
    assert (system.start_time, system.stop_time, system.step) == (0.0, 0.5, 0.1)
    # the default set is listed first in every component (libcosim applies the first)
    assert system.component_order == {"a": ["one", "two"], "b": ["one", "two"]}


def test_standard_reading_of_the_bindings_gives_the_default_set(archive):
    """SSP 1.0: component bindings accumulate (later wins), the system's binding
    overrides them; the writer's complete sets make that the default set."""
    assert read_ssp(archive).parameters(None) == COMPLETE["one"]


def test_unknown_parameter_set_names_the_valid_ones(archive):
    with pytest.raises(SspError, match="no parameter set 'three': its sets are one, two"):
        read_ssp(archive).parameters("three")


def test_only_connected_inputs_are_connectors(archive):
    """fmpy.ssp writes every input connector on every step; an unconnected input
    (a.u) must not be one, or its bound value would be overwritten with 0."""
    root = etree.fromstring(ssd_text(archive))
    names = {c.getparent().getparent().get("name"): [] for c in root.iter(qname("ssd", "Connector"))}
    for c in root.iter(qname("ssd", "Connector")):
        names[c.getparent().getparent().get("name")].append((c.get("name"), c.get("kind")))
    assert names == {"a": [("y", "output")], "b": [("u", "input"), ("y", "output")]}


def test_validates_against_fmpy_and_pyssp_standard_schemas(archive):
    """lxml with fmpy's SSP 1.0 XSD (the reader), and independently xmlschema with
    pyssp-standard's SSP 1.0, SSP 2.0 and XSD 1.1 schemas; the 1.1 schema also checks
    the inline ssv:ParameterSets."""
    schemas = ModelicaStandard.schemas
    with zipfile.ZipFile(archive) as z:
        ssd = z.read(SSD_NAME)
        ssvs = [z.read(n) for n in z.namelist() if n.endswith(".ssv")]
    validate_xml(etree.fromstring(ssd), "ssd", "ssd")
    for key in ("ssd", "ssd2", "ssd11"):
        cls = xmlschema.XMLSchema11 if "11" in key else xmlschema.XMLSchema10
        cls(str(schemas[key])).validate(io.BytesIO(ssd))
    for data in ssvs:
        validate_xml(etree.fromstring(data), "ssv", "ssv")
        for key in ("ssv", "ssv2"):
            xmlschema.XMLSchema10(str(schemas[key])).validate(io.BytesIO(data))


def test_ssv_values_are_exact_and_typed(archive):
    with zipfile.ZipFile(archive) as z:
        root = etree.fromstring(z.read("resources/two.ssv"))
    values = {p.get("name"): (etree.QName(p[0]).localname, p[0].get("value"), p[0].get("unit"))
              for p in root.iter(qname("ssv", "Parameter"))}
    assert values == {"a.gain": ("Real", "5.0", "N"), "a.code": ("Integer", "2", None),
                      "a.u": ("Real", "0.0", "m"), "b.gain": ("Real", "4.0", "N")}


@pytest.mark.parametrize("sets, default, message", [
    ({"one": {"c": {"gain": 1.0}}}, "one", "instance 'c'"),
    ({"one": {"a": {"y": 1.0}}}, "one", "a has no parameter or input 'y'"),
    ({"one": {"a": {"gain": 1.0}}}, "two", "default parameter set 'two'"),
])
def test_writer_rejects_bad_sets(tmp_path, sets, default, message):
    fmu = write_fmu(tmp_path / "Gain.fmu")
    with pytest.raises(ValueError, match=message):
        write_system(tmp_path / "x.ssp", {"a": fmu, "b": fmu}, [("a", "y", "b", "u")],
                         sets, default, 0.1, 1.0)
    assert not (tmp_path / "x.ssp").exists()


# -- bad input: the archive ------------------------------------------------------------
def assert_refused(path, *fragments):
    with pytest.raises(SspError) as err:
        read_ssp(path)
    message = str(err.value)
    for fragment in fragments:
        assert fragment in message, message
    assert "\n" not in message
    return message


def test_not_a_zip(tmp_path):
    path = tmp_path / "x.ssp"
    path.write_bytes(b"<ssd:SystemStructureDescription/>")
    assert_refused(path, "is not a readable zip archive")


def test_missing_file(tmp_path):
    assert_refused(tmp_path / "none.ssp", "does not exist")


def test_truncated_archive(archive, tmp_path):
    path = tmp_path / "cut.ssp"
    path.write_bytes(archive.read_bytes()[: archive.stat().st_size // 2])
    assert_refused(path, "is not a readable zip archive")


@pytest.mark.parametrize("compression", [zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED])
def test_corrupt_entry(archive, tmp_path, compression):
    """A flipped byte: a CRC failure (stored entry) or a broken deflate stream."""
    path = tmp_path / "crc.ssp"
    with zipfile.ZipFile(archive) as a, zipfile.ZipFile(path, "w", compression) as b:
        for name in a.namelist():
            b.writestr(name, a.read(name))
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("resources/Gain.fmu")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + info.compress_size // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    assert_refused(path, "entry 'resources/Gain.fmu' cannot be read", "corrupt or truncated")


@pytest.mark.parametrize("name", ["../escape.txt", "resources/../../escape.txt",
                                  "/tmp/escape.txt", "C:/escape.txt", "resources\\..\\x.txt"])
def test_entry_escaping_the_extraction_folder(archive, tmp_path, name):
    path = rewrite(archive, tmp_path / "slip.ssp", add={name: b"owned"})
    assert_refused(path, repr(name))
    assert not (tmp_path.parent / "escape.txt").exists()


def test_symbolic_link_entry(archive, tmp_path):
    path = rewrite(archive, tmp_path / "link.ssp")
    with zipfile.ZipFile(path, "a") as z:
        info = zipfile.ZipInfo("resources/link")
        info.external_attr = (stat.S_IFLNK | 0o777) << 16
        z.writestr(info, "/etc/passwd")
    assert_refused(path, "'resources/link' is a symbolic link")


def test_no_ssd(archive, tmp_path):
    path = rewrite(archive, tmp_path / "nossd.ssp", replace={SSD_NAME: None})
    assert_refused(path, f"has no {SSD_NAME}")


# -- bad input: the XML ----------------------------------------------------------------
def test_malformed_ssd(archive, tmp_path):
    text = ssd_text(archive)
    path = rewrite(archive, tmp_path / "bad.ssp", replace={SSD_NAME: text[: len(text) // 2]})
    assert_refused(path, "SystemStructure.ssd is not well-formed XML")


def test_ssd_violating_the_schema(archive, tmp_path):
    text = ssd_text(archive).replace(b' version="1.0" name="system"', b' name="system"', 1)
    path = rewrite(archive, tmp_path / "xsd.ssp", replace={SSD_NAME: text})
    assert_refused(path, "does not validate against the SSP 1.0 schema", "version")


def test_external_entity_in_ssd(archive, tmp_path):
    text = ssd_text(archive).replace(b"?>\n", b"?>\n" + XXE, 1).replace(
        b'name="system" generationTool', b'name="&secret;" generationTool', 1)
    path = rewrite(archive, tmp_path / "xxe.ssp", replace={SSD_NAME: text})
    message = assert_refused(path, "declares a DOCTYPE")
    assert open("/etc/hostname").read().strip() not in message


def test_entity_expansion_bomb_in_ssv(archive, tmp_path):
    bomb = (b'<?xml version="1.0"?>\n<!DOCTYPE x [<!ENTITY a "aaaaaaaaaa">'
            b'<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;">]>'
            b'<x>&c;</x>')
    path = rewrite(archive, tmp_path / "bomb.ssp", replace={"resources/two.ssv": bomb})
    assert_refused(path, "resources/two.ssv declares a DOCTYPE")


def test_external_entity_in_the_fmu_model_description(archive, tmp_path):
    md = MODEL_DESCRIPTION.replace(b"?>\n", b"?>\n" + XXE, 1)
    fmu = io.BytesIO()
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", md)
    path = rewrite(archive, tmp_path / "fmuxxe.ssp", replace={"resources/Gain.fmu": fmu.getvalue()})
    assert_refused(path, "resources/Gain.fmu/modelDescription.xml declares a DOCTYPE")


def test_fmu_with_escaping_entry(archive, tmp_path):
    fmu = io.BytesIO()
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", MODEL_DESCRIPTION)
        z.writestr("../../escape.so", b"x")
    path = rewrite(archive, tmp_path / "fmuslip.ssp", replace={"resources/Gain.fmu": fmu.getvalue()})
    assert_refused(path, "resources/Gain.fmu", "'../../escape.so' climbs out")


# -- bad input: references -------------------------------------------------------------
def test_missing_fmu(archive, tmp_path):
    path = rewrite(archive, tmp_path / "nofmu.ssp", replace={"resources/Gain.fmu": None})
    assert_refused(path, "component 'a' references 'resources/Gain.fmu', which is not in "
                         "the archive")


def test_component_source_outside_the_archive(archive, tmp_path):
    text = ssd_text(archive).replace(b'source="resources/Gain.fmu"', b'source="../Gain.fmu"', 1)
    path = rewrite(archive, tmp_path / "out.ssp", replace={SSD_NAME: text})
    assert_refused(path, "'../Gain.fmu' points outside the archive")


def test_connection_to_a_missing_connector(archive, tmp_path):
    text = ssd_text(archive).replace(b'endConnector="u"', b'endConnector="v"')
    path = rewrite(archive, tmp_path / "conn.ssp", replace={SSD_NAME: text})
    assert_refused(path, "connection a.y -> b.v: component 'b' has no connector 'v'")


def test_connection_to_a_missing_component(archive, tmp_path):
    text = ssd_text(archive).replace(b'endElement="b"', b'endElement="c"')
    path = rewrite(archive, tmp_path / "comp.ssp", replace={SSD_NAME: text})
    assert_refused(path, "names component 'c', which the system does not have")


def test_connector_the_fmu_does_not_have(archive, tmp_path):
    text = ssd_text(archive).replace(b'Connector name="y"', b'Connector name="z"', 1)
    path = rewrite(archive, tmp_path / "noconn.ssp", replace={SSD_NAME: text})
    assert_refused(path, "declares connector 'z', which resources/Gain.fmu does not have")


def test_parameter_the_fmu_does_not_have(archive, tmp_path):
    with zipfile.ZipFile(archive) as z:
        text = z.read("resources/two.ssv").replace(b'"a.code"', b'"a.codes"')
    path = rewrite(archive, tmp_path / "param.ssp", replace={"resources/two.ssv": text})
    assert_refused(path, "names a.codes, which is not a parameter or input")


def test_sets_disagreeing_between_ssv_and_component_bindings(archive, tmp_path):
    with zipfile.ZipFile(archive) as z:
        text = z.read("resources/two.ssv").replace(b'value="4.0"', b'value="4.5"')
    path = rewrite(archive, tmp_path / "diff.ssp", replace={"resources/two.ssv": text})
    assert_refused(path, "parameter set 'two' differs between its .ssv file and the component "
                         "bindings (first difference at b.gain)")


def test_extraction_stays_in_its_folder(archive, tmp_path):
    paths = read_ssp(archive).extract_fmus(tmp_path / "x")
    assert set(paths) == {"a", "b"} and paths["a"] == paths["b"]
    assert paths["a"].read_bytes() == zipfile.ZipFile(archive).read("resources/Gain.fmu")
    assert sorted(os.listdir(tmp_path)) == ["x"]


def test_the_system_names_omsimulators_master_first(archive):
    """OMSimulator adds a system only with its org.openmodelica annotation, which it
    reads from the system's first annotation (issue 26: "Unable to add System" on the
    archive as written before): the fixed-step master oms-ma at the archive's step."""
    ssd = etree.fromstring(ssd_text(archive))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
    first = ssd.find("ssd:System/ssd:Annotations/ssc:Annotation", ns)
    assert first.get("type") == "org.openmodelica"
    master = first.find("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", ns)
    assert master.get("description") == "oms-ma"
    assert float(master.get("stepSize")) == read_ssp(archive).step
    assert ssd.nsmap["oms"] == ns["oms"]
