"""Untrusted XML (SSD, SSV, modelDescription) parsed safely, and the bounds on what reading an
archive may cost.

Every XML file is refused outright when it contains a DOCTYPE or ENTITY declaration (looked for
in the raw bytes in every encoding XML allows without a declaration, and again on the parsed
tree), so no entity is ever expanded and no external file or URL is read. It is then parsed by
lxml with resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False. A DTD
declaration is refused even inside a comment (the byte scan cannot tell), which no SSP or FMI
file needs.
"""
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from .errors import SspError

GIB = 1 << 30
MIB = 1 << 20


@dataclass(frozen=True)
class ArchiveLimits:
    """Bounds on what extracting one archive may cost."""

    max_entries: int = 10_000
    max_entry_bytes: int = 1 * GIB
    max_total_bytes: int = 2 * GIB
    max_xml_bytes: int = 64 * MIB  # an SSD or SSV larger than this is not a parameter file


DEFAULT_LIMITS = ArchiveLimits()


_FORBIDDEN_DECLARATIONS = ("<!DOCTYPE", "<!ENTITY")
# "ascii" covers UTF-8 and every ASCII-compatible encoding; the others are the encodings an XML
# parser detects from a document's first bytes (XML 1.0, appendix F).
_SCAN_ENCODINGS = ("ascii", "utf-16-le", "utf-16-be", "utf-32-le", "utf-32-be")
_FORBIDDEN_PATTERNS = tuple(
    (text, text.encode(encoding).lower(), "\n".encode(encoding))
    for text in _FORBIDDEN_DECLARATIONS for encoding in _SCAN_ENCODINGS)


def _hardened_parser() -> etree.XMLParser:
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                           dtd_validation=False, huge_tree=False, remove_blank_text=False)


def parse_xml_bytes(data: bytes, file: str):
    """Parse untrusted XML; refuse DOCTYPE/ENTITY declarations; report malformed XML by line."""
    lowered = data.lower()
    for text, pattern, newline in _FORBIDDEN_PATTERNS:
        at = lowered.find(pattern)
        if at >= 0:
            line = data.count(newline, 0, at) + 1
            raise SspError(f"{text} declaration refused: DTDs and entities are not allowed in "
                           f"SSP files", file=file, element=f"line {line}")
    try:
        root = etree.fromstring(data, _hardened_parser())
    except etree.XMLSyntaxError as error:
        raise SspError(f"not well-formed XML: {error.msg}", file=file,
                       element=f"line {error.lineno}") from None
    docinfo = root.getroottree().docinfo
    if docinfo.doctype or docinfo.internalDTD is not None or docinfo.externalDTD is not None:
        raise SspError("DOCTYPE declaration refused: DTDs and entities are not allowed in SSP "
                       "files", file=file, element="<!DOCTYPE")
    if any(isinstance(node, etree._Entity) for node in root.iter()):
        raise SspError("entity reference refused", file=file, element="&entity;")
    return root


def read_xml_file(path: Path, file: str, limits: ArchiveLimits):
    """Read and parse one XML file from the (extracted) archive, bounded in size."""
    with open(path, "rb") as stream:
        data = stream.read(limits.max_xml_bytes + 1)
    if len(data) > limits.max_xml_bytes:
        raise SspError(f"XML file larger than the limit of {limits.max_xml_bytes} bytes",
                       file=file, element="size", value=len(data))
    return parse_xml_bytes(data, file)
