"""The SSP 1.0 format as this package writes and reads it: namespaces, file names, the
parameter types supported, and safe parsing and schema validation of its XML.

XML read from an archive is untrusted: :func:`parse_xml` refuses any DOCTYPE (the
carrier of entity declarations, which SSP files never need) before building a tree,
never resolves entities, loads a DTD or touches the network, and refuses files larger
than MAX_XML; :func:`validate_xml` checks a tree against the SSP 1.0 XSD bundled with
fmpy.
"""
from functools import lru_cache
from pathlib import Path

from lxml import etree

SSP_VERSION = "1.0"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
SSD_NAME = "SystemStructure.ssd"
OSP_ANNOTATION = "com.opensimulationplatform"
#: OMSimulator's annotation type: it opens an SSD only with its system's master in it.
OMS_ANNOTATION = "org.openmodelica"
#: Largest XML file read from an archive [bytes].
MAX_XML = 32 * 1024 ** 2
#: Parameter types of the parameter sets, and their Python types.
SUPPORTED_TYPES = {"Real": float, "Integer": int}


class SspError(ValueError):
    """The SSP is malformed, unsafe or does not describe a runnable system."""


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


def qname(prefix, tag):
    return f"{{{NS[prefix]}}}{tag}"


def xml_bytes(root):
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
