"""load_ssp refuses what it cannot read, what is unsafe and what it does not support, by name."""
import io
import secrets
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from orchestrator.core.errors import ParameterError, SspError
from orchestrator.core.ssp import load_ssp
from orchestrator.core.xmlsafe import ArchiveLimits

from support.ssp_builders import (REFERENCE_FILES, binding, component, connection,
                                  fmus, reference_ssd, ssd, ssv_file,  # noqa: F401
                                  lie_about_size, write_reference_ssp, write_ssp)

MIB = 1 << 20


def refused(archive, workdir, error=SspError, **kwargs) -> str:
    with pytest.raises(error) as caught:
        load_ssp(archive, workdir, **kwargs)
    return str(caught.value)


def line_of(text: str, fragment: str) -> int:
    """1-based number of the first line of `text` containing `fragment`."""
    return next(number for number, line in enumerate(text.splitlines(), start=1)
                if fragment in line)


# --------------------------------------------------------------------------------------------
# Unreadable input
# --------------------------------------------------------------------------------------------

def test_missing_archive(tmp_path):
    message = refused(tmp_path / "absent.ssp", tmp_path / "work")
    assert str(tmp_path / "absent.ssp") in message and "not found" in message


def test_not_a_zip(tmp_path):
    archive = tmp_path / "text.ssp"
    archive.write_text("this is not a zip archive")
    message = refused(archive, tmp_path / "work")
    assert str(archive) in message and "not a zip" in message


def test_zip_without_ssd_at_its_root(fmus, tmp_path):  # noqa: F811
    archive = write_ssp(tmp_path / "a.ssp", None, fmus.block,
                        {"sub/SystemStructure.ssd": reference_ssd()})
    message = refused(archive, tmp_path / "work")
    assert str(archive) in message and "SystemStructure.ssd" in message and "root" in message


def test_malformed_xml_names_file_and_line(fmus, tmp_path):  # noqa: F811
    text = reference_ssd().replace("</ssd:Elements>", "</ssd:Elementz>")
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block, text)
    message = refused(archive, tmp_path / "work")
    assert f"{archive}/SystemStructure.ssd" in message
    assert f"line {line_of(text, '</ssd:Elementz>')}" in message and "Elementz" in message


def test_schema_violation_names_file_element_line_and_value(fmus, tmp_path):  # noqa: F811
    text = reference_ssd().replace('name="u" kind="input"', 'name="u" kind="sideways"')
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block, text)
    message = refused(archive, tmp_path / "work")
    line = line_of(text, 'kind="sideways"')
    assert f"{archive}/SystemStructure.ssd" in message and "schema" in message
    assert f'ssd:Connector name="u" in ssd:Component name="sink" (line {line})' in message
    assert "'sideways'" in message and f"line {line}:" in message


@pytest.mark.parametrize("type_name, text", [("Real", "abc"), ("Integer", "1.5"),
                                             ("Boolean", "yes")])
def test_ssv_value_that_does_not_convert(fmus, tmp_path, type_name, text):  # noqa: F811
    files = {"resources/sink_b.ssv": ssv_file("B", [("gain", type_name, text)])}
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block, extra_files=files)
    message = refused(archive, tmp_path / "work")
    assert f"{archive}/resources/sink_b.ssv" in message
    assert 'ssv:Parameter name="gain"' in message and repr(text) in message


def test_inline_parameter_set_is_validated_too(fmus, tmp_path):  # noqa: F811
    text = reference_ssd().replace('<ssv:Real value="4.0"/>', '<ssv:Real value="four"/>')
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block, text)
    message = refused(archive, tmp_path / "work")
    assert f"{archive}/SystemStructure.ssd" in message and "'four'" in message
    assert f"line {line_of(text, 'four')}" in message


# --------------------------------------------------------------------------------------------
# DTDs and entities
# --------------------------------------------------------------------------------------------

@pytest.fixture
def secret(tmp_path):
    path = tmp_path / "secret.txt"
    text = "SECRET-" + secrets.token_hex(8)
    path.write_text(text)
    return path, text


def with_doctype(xml: str, doctype: str, body_reference: str = "") -> str:
    declaration, rest = xml.split("\n", 1)
    rest = rest.replace("<ssd:Elements>", f"<ssd:Elements>{body_reference}", 1)
    return f"{declaration}\n{doctype}\n{rest}"


DOCTYPES = {
    "external entity": ('<!DOCTYPE ssd:SystemStructureDescription [<!ENTITY s SYSTEM "{uri}">]>',
                        "&s;"),
    "parameter entity": ('<!DOCTYPE ssd:SystemStructureDescription [<!ENTITY % p SYSTEM "{uri}">'
                         " %p;]>", ""),
    "external DTD": ('<!DOCTYPE ssd:SystemStructureDescription SYSTEM "{uri}">', ""),
    "entity expansion": ('<!DOCTYPE ssd:SystemStructureDescription [<!ENTITY a "aaaaaaaaaa">'
                         '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">'
                         '<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">]>', "&c;"),
}


def assert_secret_never_appears(message: str, workdir: Path, secret_text: str):
    assert secret_text not in message
    for path in workdir.rglob("*"):
        if path.is_file():
            assert secret_text.encode() not in path.read_bytes()


def test_a_permissive_parser_would_leak_the_secret(secret):
    """The attack documents below do read the secret when entities are resolved (test power)."""
    path, text = secret
    doctype, reference = DOCTYPES["external entity"]
    document = with_doctype(reference_ssd(), doctype.format(uri=path.as_uri()), reference)
    permissive = etree.XMLParser(resolve_entities=True, load_dtd=True, no_network=True)
    assert text in etree.tostring(etree.fromstring(document.encode(), permissive)).decode()


@pytest.mark.parametrize("kind", list(DOCTYPES))
def test_doctype_in_ssd_is_refused_without_reading(fmus, tmp_path, secret, kind):  # noqa: F811
    path, text = secret
    doctype, reference = DOCTYPES[kind]
    document = with_doctype(reference_ssd(), doctype.format(uri=path.as_uri()), reference)
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block, document)
    message = refused(archive, tmp_path / "work")
    assert f"{archive}/SystemStructure.ssd" in message and "DOCTYPE" in message
    assert f"line {line_of(document, '<!DOCTYPE')}" in message
    assert_secret_never_appears(message, tmp_path / "work", text)


def test_doctype_in_utf16_ssd_is_refused(fmus, tmp_path, secret):  # noqa: F811
    path, text = secret
    doctype, reference = DOCTYPES["external entity"]
    document = with_doctype(reference_ssd().replace('encoding="UTF-8"', 'encoding="UTF-16"'),
                            doctype.format(uri=path.as_uri()), reference)
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block, document.encode("utf-16"))
    message = refused(archive, tmp_path / "work")
    assert "DOCTYPE" in message
    assert_secret_never_appears(message, tmp_path / "work", text)


def test_entity_in_ssv_is_refused(fmus, tmp_path, secret):  # noqa: F811
    path, text = secret
    declaration, rest = ssv_file("B", [("label", "String", "x")]).split("\n", 1)
    document = (f'{declaration}\n<!DOCTYPE ssv:ParameterSet [<!ENTITY s SYSTEM '
                f'"{path.as_uri()}">]>\n{rest}').replace('value="x"', 'value="&s;"')
    archive = write_reference_ssp(tmp_path / "a.ssp", fmus.block,
                                  extra_files={"resources/sink_b.ssv": document})
    message = refused(archive, tmp_path / "work")
    assert f"{archive}/resources/sink_b.ssv" in message and "DOCTYPE" in message
    assert_secret_never_appears(message, tmp_path / "work", text)


# --------------------------------------------------------------------------------------------
# Unsafe entries and bounds
# --------------------------------------------------------------------------------------------

def zip_with(path: Path, entries) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", reference_ssd())
        for name, data in entries:
            archive.writestr(zipfile.ZipInfo(name) if isinstance(name, str) else name, data)
    return path


@pytest.mark.parametrize("name", ["../evil.txt", "resources/../../evil.txt", "/evil.txt",
                                  "C:/evil.txt", "resources\\..\\..\\evil.txt"])
def test_unsafe_entry_names_are_refused(tmp_path, name):
    archive = zip_with(tmp_path / "a.ssp", [(name, b"evil")])
    workdir = tmp_path / "deep" / "work"
    message = refused(archive, workdir)
    assert str(archive) in message and repr(name) in message and "entry refused" in message
    assert not list(tmp_path.rglob("evil.txt"))
    assert not workdir.exists()  # refused before anything was written


def test_symbolic_link_entry_is_refused(tmp_path):
    link = zipfile.ZipInfo("resources/link.fmu")
    link.external_attr = (0o120777 << 16)  # S_IFLNK
    archive = zip_with(tmp_path / "a.ssp", [(link, "/etc/passwd")])
    message = refused(archive, tmp_path / "work")
    assert "'resources/link.fmu'" in message and "symbolic link" in message


def test_entry_declaring_more_than_the_entry_limit(tmp_path):
    archive = zip_with(tmp_path / "a.ssp", [("resources/bomb.bin", bytes(5 * MIB))])
    limits = ArchiveLimits(max_entry_bytes=1 * MIB, max_total_bytes=4 * MIB)
    message = refused(archive, tmp_path / "work", limits=limits)
    assert str(archive) in message and "'resources/bomb.bin'" in message
    assert str(5 * MIB) in message
    assert not (tmp_path / "work" / "resources" / "bomb.bin").exists()


def test_entries_declaring_more_than_the_total_limit(tmp_path):
    entries = [(f"resources/part{index}.bin", bytes(MIB)) for index in range(5)]
    archive = zip_with(tmp_path / "a.ssp", entries)
    limits = ArchiveLimits(max_entry_bytes=2 * MIB, max_total_bytes=4 * MIB)
    message = refused(archive, tmp_path / "work", limits=limits)
    assert str(archive) in message and "total" in message
    assert not (tmp_path / "work").exists()


def test_too_many_entries(tmp_path):
    archive = zip_with(tmp_path / "a.ssp", [(f"resources/{i}.txt", b"x") for i in range(5)])
    message = refused(archive, tmp_path / "work", limits=ArchiveLimits(max_entries=3))
    assert str(archive) in message and "too many entries" in message and "(value: 6)" in message


def ssd_using(source: str) -> str:
    """An SSD (enough for the extraction to know what it uses) with one component `source`."""
    return ('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/'
            'SystemStructureDescription" version="1.0" name="s"><ssd:System name="s">'
            f'<ssd:Elements><ssd:Component name="c" source="{source}"/></ssd:Elements>'
            '</ssd:System></ssd:SystemStructureDescription>')


def test_entry_whose_header_lies_about_its_size(tmp_path):
    archive = tmp_path / "a.ssp"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_using("resources/bomb.bin"))
        zf.writestr("resources/bomb.bin", bytes(5 * MIB))
    lie_about_size(archive, "resources/bomb.bin", 100)
    assert zipfile.ZipFile(archive).getinfo("resources/bomb.bin").file_size == 100
    message = refused(archive, tmp_path / "work", limits=ArchiveLimits(max_entry_bytes=MIB))
    assert str(archive) in message and "'resources/bomb.bin'" in message
    assert not (tmp_path / "work" / "resources" / "bomb.bin").exists()


def test_bytes_are_counted_while_extracting(tmp_path, monkeypatch):
    """A reader trusting a lying header would deliver more than declared: stopped at the limit."""
    archive = tmp_path / "a.ssp"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_using("resources/small.bin"))
        zf.writestr("resources/small.bin", b"0123456789")
    real_open = zipfile.ZipFile.open

    def open_delivering_more(self, name, *args, **kwargs):
        if getattr(name, "filename", name) == "resources/small.bin":
            return io.BytesIO(bytes(3 * MIB))
        return real_open(self, name, *args, **kwargs)

    monkeypatch.setattr(zipfile.ZipFile, "open", open_delivering_more)
    message = refused(archive, tmp_path / "work",
                      limits=ArchiveLimits(max_entry_bytes=MIB, max_total_bytes=2 * MIB))
    assert "'resources/small.bin'" in message and "per-entry limit" in message
    assert not (tmp_path / "work" / "resources" / "small.bin").exists()


def test_an_entry_the_ssd_does_not_use_is_never_unpacked(tmp_path):
    """A member no component or binding refers to (here 5 MiB of zeros under a 1 MiB limit)
    is checked but not written: it costs neither time nor disk."""
    archive = tmp_path / "a.ssp"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_using("resources/used.bin"))
        zf.writestr("resources/used.bin", b"used")
        zf.writestr("resources/unused.bin", bytes(5 * MIB))
    system = load_ssp(archive, tmp_path / "work", limits=ArchiveLimits(max_entry_bytes=8 * MIB))
    assert system.components["c"].source == "resources/used.bin"
    assert (tmp_path / "work" / "resources" / "used.bin").read_bytes() == b"used"
    assert not (tmp_path / "work" / "resources" / "unused.bin").exists()


def test_duplicate_entries_are_refused(tmp_path):
    archive = tmp_path / "a.ssp"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("SystemStructure.ssd", reference_ssd())
        with pytest.warns(UserWarning):
            zf.writestr("SystemStructure.ssd", "<other/>")
    message = refused(archive, tmp_path / "work")
    assert "duplicate entry" in message and "'SystemStructure.ssd'" in message


# --------------------------------------------------------------------------------------------
# Sources
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("source, reason", [
    ("resources/missing.fmu", "not found"),
    ("../outside.fmu", "leaves the archive"),
    ("resources/../../outside.fmu", "leaves the archive"),
    ("/etc/hostname", "relative path"),
    ("file:///etc/hostname", "relative reference"),
    ("http://example.org/block.fmu", "relative reference"),
])
def test_component_source_outside_or_missing(fmus, tmp_path, source, reason):  # noqa: F811
    (tmp_path / "outside.fmu").write_bytes(fmus.block.read_bytes())
    text = ssd([component("plant", source)])
    archive = write_ssp(tmp_path / "a.ssp", text, fmus.block)
    message = refused(archive, tmp_path / "work")
    assert f"{archive}/SystemStructure.ssd" in message and reason in message
    assert 'ssd:Component name="plant"' in message and repr(source) in message


def test_component_source_is_percent_decoded(fmus, tmp_path):  # noqa: F811
    text = ssd([component("plant", "resources/my%20block.fmu")])
    archive = write_ssp(tmp_path / "a.ssp", text, None,
                        {"resources/my block.fmu": fmus.block.read_bytes()})
    system = load_ssp(archive, tmp_path / "work")
    assert system.components["plant"].fmu_path.name == "my block.fmu"


def test_parameter_source_outside_the_archive(fmus, tmp_path):  # noqa: F811
    (tmp_path / "outside.ssv").write_text(REFERENCE_FILES["resources/sink_b.ssv"])
    text = ssd([component("a", "resources/block.fmu", bindings=[binding("../outside.ssv")])])
    message = refused(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work")
    assert "leaves the archive" in message and "'../outside.ssv'" in message
    assert "ssd:ParameterBinding" in message


# --------------------------------------------------------------------------------------------
# Unsupported structure and bad experiment settings
# --------------------------------------------------------------------------------------------

def test_connection_to_the_system_connectors_is_refused(fmus, tmp_path):  # noqa: F811
    text = reference_ssd().replace('startElement="source" startConnector="y"',
                                   'startConnector="y"')
    message = refused(write_reference_ssp(tmp_path / "a.ssp", fmus.block, text), tmp_path / "w")
    assert "only flat component-to-component systems are supported" in message
    assert "startElement" in message and "ssd:Connection" in message and "'y'" in message


def test_nested_system_is_refused(fmus, tmp_path):  # noqa: F811
    nested = '      <ssd:System name="inner"/>'
    text = ssd([component("a", "resources/block.fmu"), nested])
    message = refused(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work")
    assert "only flat component-to-component systems are supported" in message
    assert 'ssd:System name="inner"' in message and "'inner'" in message


def test_connection_to_an_undeclared_connector(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(connections=(connection("source.y", "sink.u_time"),))
    message = refused(write_reference_ssp(tmp_path / "a.ssp", fmus.block, text), tmp_path / "w")
    assert "not declared" in message and "'sink.u_time'" in message


def test_untyped_connector(fmus, tmp_path):  # noqa: F811
    bare = '        <ssd:Connector name="u" kind="input"/>'
    text = ssd([component("a", "resources/block.fmu", [bare])])
    message = refused(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work")
    assert "no type" in message and 'ssd:Connector name="u"' in message and "'u'" in message


def test_duplicate_component_names(fmus, tmp_path):  # noqa: F811
    text = ssd([component("a", "resources/block.fmu"), component("a", "resources/block.fmu")])
    message = refused(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work")
    assert "duplicate component name" in message and "'a'" in message


@pytest.mark.parametrize("start, stop, step, error, fragment", [
    ("10.0", "5.0", "0.02", ParameterError, "stopTime must be > startTime"),
    ("0.0", "5.0", "0", ParameterError, "baseStepSize must be > 0"),
    ("0.0", "5.0", "fast", SspError, "baseStepSize is not a number"),
    ("0.0", "INF", "0.02", ParameterError, "stopTime must be finite"),
])
def test_bad_experiment_settings(fmus, tmp_path, start, stop, step, error, fragment):  # noqa: F811
    text = ssd([component("a", "resources/block.fmu")], start=start, stop=stop, step=step)
    message = refused(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work", error)
    assert f"{tmp_path / 'a.ssp'}/SystemStructure.ssd" in message and fragment in message
    assert "ssd:DefaultExperiment" in message or "osp:FixedStepAlgorithm" in message
