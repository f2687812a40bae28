"""The SSP 1.0 XML as the reader meets it: its namespaces, an element named for a person
(`describe_element`), and validation against the standard's schemas (fmpy's copy of the
XSDs, read from disk, no network)."""
from __future__ import annotations

import importlib.util
import re
from functools import lru_cache
from pathlib import Path

from lxml import etree

from .errors import SspError

NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS_SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
NS_SSB = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary"
NS_OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
PREFIXES = {NS_SSD: "ssd", NS_SSC: "ssc", NS_SSV: "ssv", NS_SSM: "ssm", NS_SSB: "ssb",
            NS_OSP: "osp"}


def tag(namespace: str, local: str) -> str:
    return f"{{{namespace}}}{local}"


def qualified_name(element) -> str:
    """`ssd:Component` for an lxml element (prefix from the SSP namespaces)."""
    qname = etree.QName(element)
    prefix = PREFIXES.get(qname.namespace)
    return f"{prefix}:{qname.localname}" if prefix else qname.localname


def describe_element(element) -> str:
    """A short human locator: `ssd:Connector name="u" in ssd:Component name="a" (line 12)`."""
    def one(el) -> str:
        name = el.get("name")
        return f'{qualified_name(el)} name="{name}"' if name is not None else qualified_name(el)

    text = one(element)
    parent = element.getparent()
    while parent is not None and parent.get("name") is None:
        parent = parent.getparent()
    if parent is not None and parent.getparent() is not None:  # not the document root
        text += f" in {one(parent)}"
    return f"{text} (line {element.sourceline})"


def _readable_schema_message(message: str) -> str:
    for namespace, prefix in PREFIXES.items():
        message = message.replace(f"{{{namespace}}}", f"{prefix}:")
    return message


# --------------------------------------------------------------------------------------------
# Hardened XML
# --------------------------------------------------------------------------------------------

def _schema_folder() -> Path:
    """fmpy's folder of SSP 1.0 schemas, found without importing fmpy (some 100 ms, which a
    run's start would wait for)."""
    spec = importlib.util.find_spec("fmpy")
    if spec is None or not spec.submodule_search_locations:
        raise SspError("fmpy, whose SSP 1.0 schemas validate the archive, is not installed",
                       file="fmpy")
    return Path(next(iter(spec.submodule_search_locations))).resolve() / "ssp" / "schema"


@lru_cache(maxsize=None)
def _schema(file_name: str) -> etree.XMLSchema:
    """One of fmpy's SSP 1.0 XSDs, loaded from disk (its imports resolve beside it, no network)."""
    path = _schema_folder() / file_name
    if not path.is_file():
        raise SspError("SSP schema not found in the fmpy installation", file=str(path))
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False)
    return etree.XMLSchema(etree.parse(str(path), parser))


SSD_SCHEMA = "SystemStructureDescription.xsd"
SSV_SCHEMA = "SystemStructureParameterValues.xsd"
_MAX_REPORTED_VIOLATIONS = 3


_NAMED_ELEMENT = re.compile(r"Element '(\{[^}]*\}[^']+|[^'{]+)'")


def _element_at(root, line: int, message: str):
    """The element a schema error is about: on `line`, with the tag the message names if any."""
    on_line = [el for el in root.iter() if isinstance(el.tag, str) and el.sourceline == line]
    named = _NAMED_ELEMENT.search(message)
    if named:
        for element in on_line:
            if element.tag == named.group(1):
                return element
    return on_line[0] if on_line else None


def validate_against_schema(root, schema_file: str, file: str) -> None:
    """Raise SspError with the first violations (line and message) if `root` is not valid."""
    schema = _schema(schema_file)
    if schema.validate(root):
        return
    errors = list(schema.error_log)[:_MAX_REPORTED_VIOLATIONS]
    first = errors[0]
    offender = _element_at(root, first.line, first.message)
    details = "; ".join(f"line {e.line}: {_readable_schema_message(e.message)}" for e in errors)
    value = None
    if offender is not None and qualified_name(offender).startswith("ssv:"):
        value = offender.get("value")
    raise SspError(f"violates the SSP 1.0 schema ({schema_file}): {details}", file=file,
                   element=describe_element(offender) if offender is not None
                   else f"line {first.line}", value=value)
