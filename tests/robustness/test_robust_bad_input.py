"""Bad input through the command line: a clear message naming the file, the element and the
value, a non-zero exit code, no traceback, and nothing written outside the output folder.

Each case runs `python -m orchestrator simulate ...` under observation
(observed/sitecustomize.py records every path written, in every process) in a subprocess whose working directory and TMPDIR are the test's own
folder. A write anywhere outside the output folder and that TMPDIR fails the case; so does
a file created, changed or removed in the test folder (but the output folder), an entry
created or removed at the top of the repository, and anything left in that TMPDIR
(tests/support/robust.py).
"""
import re
import secrets
import zipfile
from pathlib import Path

import pytest

from support.robust import (archive_members, changes, corrupt_member,
                            edit_connector, leftover_temporary_folders, line_of, replace_once,
                            rewrite_fmu, run_cli, snapshot, variant, write_archive)
from support.ssp_builders import lie_about_size

SSD = "SystemStructure.ssd"
DEFAULT_SET = "resources/guidance_colos.ssv"   # the guidance's first set: the default
MIB = 1 << 20


class Cli:
    """Runs the command line in `folder` and checks that it wrote nothing else."""

    def __init__(self, folder: Path, circle: Path):
        self.folder = folder
        self.circle = circle
        self.output = folder / "out"

    def archive(self, name: str, **edits) -> str:
        """A variant of the circle archive under `ssp/` (see support.robust.variant); returns
        the path relative to the working directory, as a user would type it."""
        variant(self.circle, self.folder / "ssp" / name, **edits)
        return f"ssp/{name}"

    def simulate(self, ssp: str, *options, output: Path | None = None):
        output = self.output if output is None else output
        args = ["simulate", ssp, "-o", output, "--no-plots", "--stop-time", "0.05", *options]
        return checked_run(args, self.folder, output)


def checked_run(args, folder: Path, output: Path):
    """Run the command line; check it wrote nothing outside `output` and left no trace."""
    before = snapshot(folder, output)
    run = run_cli(args, folder)
    after = snapshot(folder, output)
    assert run.writes_outside(output, folder / "tmp") == [], run.text
    assert changes(before, after) == [], run.text
    assert leftover_temporary_folders(folder) == []
    assert "Traceback" not in run.text, run.text
    return run


@pytest.fixture
def cli(tmp_path, circle) -> Cli:
    return Cli(tmp_path, circle)


def assert_refused(run, *fragments, codes=(2,)):
    """Exit code in `codes`, one `error:` line on stderr holding every fragment."""
    assert run.returncode in codes, run.text
    errors = [line for line in run.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, run.stderr
    for fragment in fragments:
        assert fragment in run.stderr, (fragment, run.stderr)


def default_set_text(circle: Path) -> str:
    """The circle's parameter file of the guidance's default set (the recommended IELOS)."""
    return archive_members(circle)[DEFAULT_SET].decode()


def variant_text(cli, name: str) -> str:
    """The SSD text of an archive made by `cli.archive`."""
    return archive_members(cli.folder / "ssp" / name)[SSD].decode()


# --------------------------------------------------------------------------------------------
# The archive itself
# --------------------------------------------------------------------------------------------

def test_a_missing_file(cli):
    run = cli.simulate("ssp/nosuch.ssp")
    assert_refused(run, "ssp/nosuch.ssp", "no such file")
    assert not cli.output.exists()


def test_not_a_zip(cli):
    (cli.folder / "ssp").mkdir()
    (cli.folder / "ssp" / "text.ssp").write_text("<ssd:SystemStructureDescription/>")
    assert_refused(cli.simulate("ssp/text.ssp"), "ssp/text.ssp", "not a zip")


def test_a_zip_without_system_structure(cli):
    ssp = cli.archive("nossd.ssp", drop=[SSD])
    assert_refused(cli.simulate(ssp), "ssp/nossd.ssp", SSD, "root of the archive")


def test_xml_that_is_not_well_formed(cli):
    ssp = cli.archive("bad.ssp", edit=lambda t: replace_once(t, "</ssd:Connections>",
                                                            "</ssd:Connectionz>"))
    text = variant_text(cli, "bad.ssp")
    assert_refused(cli.simulate(ssp), f"{ssp}/{SSD}", "not well-formed",
                   f"line {line_of(text, '</ssd:Connectionz>')}", "Connectionz")


def test_an_ssd_that_violates_the_schema(cli):
    def sideways(text):
        return edit_connector(text, "guidance", "psi_d",
                              lambda c: c.replace('kind="output"', 'kind="sideways"'))
    ssp = cli.archive("schema.ssp", edit=sideways)
    line = line_of(variant_text(cli, "schema.ssp"), 'kind="sideways"')
    assert_refused(cli.simulate(ssp), f"{ssp}/{SSD}", "schema",
                   f'ssd:Connector name="psi_d" in ssd:Component name="guidance" (line {line})',
                   "'sideways'")


# --------------------------------------------------------------------------------------------
# XML entity tricks: refused before anything is resolved
# --------------------------------------------------------------------------------------------

def with_doctype(text: str, doctype: str, reference: str = "") -> str:
    declaration, rest = text.split("\n", 1)
    rest = replace_once(rest, "<ssd:Elements>", f"<ssd:Elements>{reference}")
    return f"{declaration}\n{doctype}\n{rest}"


@pytest.mark.parametrize("kind", ["external entity", "parameter entity", "external DTD"])
def test_external_entities_are_refused_and_nothing_is_read(cli, kind):
    secret = "SECRET-" + secrets.token_hex(8)
    (cli.folder / "secret.txt").write_text(secret)
    uri = (cli.folder / "secret.txt").as_uri()
    doctype, reference = {
        "external entity": (f'<!DOCTYPE s [<!ENTITY leak SYSTEM "{uri}">]>', "&leak;"),
        "parameter entity": (f'<!DOCTYPE s [<!ENTITY % leak SYSTEM "{uri}"> %leak;]>', ""),
        "external DTD": (f'<!DOCTYPE s SYSTEM "{uri}">', ""),
    }[kind]
    ssp = cli.archive("xxe.ssp", edit=lambda t: with_doctype(t, doctype, reference))
    run = cli.simulate(ssp)
    assert_refused(run, f"{ssp}/{SSD}", "DOCTYPE declaration refused",
                   f"line {line_of(variant_text(cli, 'xxe.ssp'), '<!DOCTYPE')}")
    assert secret not in run.text
    assert not cli.output.exists()


def test_entity_in_a_parameter_file_is_refused(cli, circle):
    declaration, rest = default_set_text(circle).split("\n", 1)
    text = f'{declaration}\n<!DOCTYPE p [<!ENTITY three "3.0">]>\n{rest}'
    text = replace_once(text, '<ssv:Real value="3.0"/></ssv:Parameter>\n    <ssv:Parameter '
                              'name="kappa">', '<ssv:Real value="&three;"/></ssv:Parameter>\n'
                              '    <ssv:Parameter name="kappa">')
    ssp = cli.archive("ssvxxe.ssp", files={DEFAULT_SET: text})
    assert_refused(cli.simulate(ssp), f"{ssp}/{DEFAULT_SET}", "DOCTYPE declaration refused", "line 2")


def test_entity_expansion_is_refused_in_bounded_memory(cli):
    """A billion laughs: expanded, the reference below is 10^10 characters (10 GB)."""
    levels = ['<!ENTITY e0 "aaaaaaaaaa">'] + [
        f'<!ENTITY e{i} "{("&e" + str(i - 1) + ";") * 10}">' for i in range(1, 10)]
    doctype = f"<!DOCTYPE s [{''.join(levels)}]>"
    ssp = cli.archive("laughs.ssp", edit=lambda t: with_doctype(t, doctype, "&e9;"))
    run = cli.simulate(ssp)
    assert_refused(run, f"{ssp}/{SSD}", "DOCTYPE declaration refused")
    assert run.max_rss_kib < 300 * 1024  # an expansion would need 10 GB
    assert run.seconds < 60


# --------------------------------------------------------------------------------------------
# Unsafe or oversized archive entries
# --------------------------------------------------------------------------------------------

def test_entry_with_an_absolute_path_is_refused(cli, circle):
    target = cli.folder / f"absolute-{secrets.token_hex(4)}.txt"
    members = archive_members(circle)
    members[str(target)] = "written outside"
    write_archive(cli.folder / "ssp" / "abs.ssp", members)
    run = cli.simulate("ssp/abs.ssp")
    assert_refused(run, "ssp/abs.ssp", repr(str(target)), "absolute entry path")
    assert not target.exists()


@pytest.mark.parametrize("name", ["../evil.txt", "resources/../../../evil.txt"])
def test_entry_that_climbs_out_is_refused(cli, name):
    ssp = cli.archive("climb.ssp", files={name: "written outside"})
    run = cli.simulate(ssp)
    assert_refused(run, ssp, repr(name), "'..' component")
    assert not list(cli.folder.parent.rglob("evil.txt"))


def test_entry_declaring_far_more_than_the_archive_holds(cli):
    """A parameter file of about 1 kB whose headers claim 3.75 GiB, in an archive of 0.7 MB."""
    ssp = cli.archive("liar.ssp")
    archive = cli.folder / ssp
    declared = 0xF0000000
    lie_about_size(archive, "resources/guidance_case1.ssv", declared)
    assert declared > 100 * archive.stat().st_size
    run = cli.simulate(ssp)
    assert_refused(run, ssp, "'resources/guidance_case1.ssv'", f"declares {declared} bytes",
                   "per-entry limit")
    assert run.max_rss_kib < 300 * 1024


# --------------------------------------------------------------------------------------------
# Components against their FMUs
# --------------------------------------------------------------------------------------------

def test_a_component_whose_fmu_is_missing(cli):
    ssp = cli.archive("nofmu.ssp", drop=["resources/vehicle.fmu"])
    assert_refused(cli.simulate(ssp), f"{ssp}/{SSD}", 'ssd:Component name="vehicle"',
                   "source not found", "'resources/vehicle.fmu'")


def test_a_component_whose_fmu_is_not_an_fmu(cli):
    ssp = cli.archive("notfmu.ssp", files={"resources/vehicle.fmu": b"not a zip"})
    assert_refused(cli.simulate(ssp), f"{ssp}/resources/vehicle.fmu", "modelDescription.xml")


@pytest.mark.parametrize("component, connector, edit, fragments", [
    ("vehicle", "x0", lambda c: c.replace('name="x0"', 'name="x_start"'),
     ['ssd:Connector name="x_start" in ssd:Component name="vehicle"', "not found among the "
      "variables", "resources/vehicle.fmu", "'x_start'"]),
    ("guidance", "psi_d", lambda c: c.replace('kind="output"', 'kind="input"'),
     ['ssd:Connector name="psi_d" in ssd:Component name="guidance"', "causality 'output'",
      "(value: 'input')"]),
    ("guidance", "law", lambda c: c.replace("<ssc:Integer/>", "<ssc:Real/>"),
     ['ssd:Connector name="law" in ssd:Component name="guidance"', "type 'Integer'",
      "(value: 'Real')"]),
], ids=["unknown connector", "wrong causality", "wrong type"])
def test_a_connector_that_does_not_match_the_fmu(cli, component, connector, edit, fragments):
    ssp = cli.archive("mismatch.ssp",
                      edit=lambda t: edit_connector(t, component, connector, edit))
    assert_refused(cli.simulate(ssp), f"{ssp}/{SSD}", *fragments)


def test_a_connector_unit_the_fmu_does_not_give_is_warned_naming_both_and_runs(cli):
    """No unit conversion is done: the run goes on with the FMU's values, and the warning,
    printed once, says both units."""
    ssp = cli.archive("unit.ssp", edit=lambda t: edit_connector(
        t, "vehicle", "x", lambda c: c.replace('unit="m"', 'unit="km"')))
    run = cli.simulate(ssp)
    assert run.returncode == 0, run.text
    warning = "warning: unit of connector vehicle.x: SSD 'km', FMU 'm': values pass unconverted"
    assert run.stderr.splitlines().count(warning) == 1, run.stderr


VEHICLE_FMU = "resources/vehicle.fmu"


def broken_vehicle(cli, circle, name: str, edit) -> str:
    """The circle with its vehicle.fmu's members passed through `edit` (rewrite_fmu)."""
    fmu = rewrite_fmu(archive_members(circle)[VEHICLE_FMU], edit)
    return cli.archive(name, files={VEHICLE_FMU: fmu})


def test_an_fmu_with_a_corrupt_member(cli, circle):
    fmu = corrupt_member(archive_members(circle)[VEHICLE_FMU], "binaries/linux64/Vehicle.so")
    ssp = cli.archive("crc.ssp", files={VEHICLE_FMU: fmu})
    assert_refused(cli.simulate(ssp), f"{ssp}/{VEHICLE_FMU}", "corrupt FMU archive",
                   "'binaries/linux64/Vehicle.so'")


@pytest.mark.parametrize("declared, refusal", [
    (None, "FMU unpacks to more than"),      # an honest header: the bytes counted stop it
    (100, "corrupt FMU archive"),            # a header that lies: zipfile's CRC check stops it
], ids=["honest header", "lying header"])
def test_an_fmu_that_is_a_zip_bomb_is_refused_before_it_is_unpacked(tmp_path, declared,
                                                                     refusal):
    """8 MiB of zeros against a per-member limit scaled down to 1 MiB (the real 1 GiB would
    make a slow test)."""
    from orchestrator.core.errors import SspError
    from orchestrator.core.modeldescription import _check_fmu_archive
    from orchestrator.core.xmlsafe import ArchiveLimits
    bomb = tmp_path / "bomb.fmu"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as fmu:
        fmu.writestr("binaries/linux64/Bomb.so", bytes(8 * MIB))
    if declared is not None:
        lie_about_size(bomb, "binaries/linux64/Bomb.so", declared)
    label = "ssp/x.ssp/resources/bomb.fmu"
    with pytest.raises(SspError) as caught:
        _check_fmu_archive(bomb, label, ArchiveLimits(max_entry_bytes=MIB))
    message = str(caught.value)
    assert label in message and "'binaries/linux64/Bomb.so'" in message and refusal in message


@pytest.mark.parametrize("missing", ["resources/slavemodule.txt", "resources/auh_vehicle_fmu.py"])
def test_a_pythonfmu_fmu_without_its_script_is_refused_not_a_crash(cli, circle, missing):
    """Without them pythonfmu's binary dies of a segmentation fault in fmi2Instantiate."""
    ssp = broken_vehicle(cli, circle, "noscript.ssp", lambda n, d: None if n == missing else d)
    assert_refused(cli.simulate(ssp), f"{ssp}/{VEHICLE_FMU}", f"lacks {missing}",
                   "PythonFMU")


def test_an_fmu_without_a_binary_for_this_platform(cli, circle):
    ssp = broken_vehicle(cli, circle, "nobinary.ssp",
                         lambda n, d: None if n.startswith("binaries/linux64/") else d)
    assert_refused(cli.simulate(ssp), f"{ssp}: {VEHICLE_FMU}", "vehicle",
                   "cannot load the FMU's binary", "Vehicle.so", codes=(2, 3))


def test_an_fmu_whose_script_does_not_import(cli, circle):
    ssp = broken_vehicle(cli, circle, "syntax.ssp", lambda n, d: d + b"\n)(\n"
                         if n == "resources/auh_vehicle_fmu.py" else d)
    assert_refused(cli.simulate(ssp), f"{ssp}: {VEHICLE_FMU}", "vehicle",
                   "fmi2Instantiate failed", "SyntaxError", codes=(2, 3))


def test_an_fmu_with_a_cosmetic_schema_defect(cli, circle):
    """An attribute FMI 2.0 does not define: the checks accept the FMU (compliance is
    `orchestrator validate`'s job), and so must the master (it once read the description
    again with fmpy's schema validation and died with a traceback)."""
    ssp = broken_vehicle(cli, circle, "cosmetic.ssp", lambda n, d: d.replace(
        b'name="x"', b'name="x" vendorHint="1"', 1) if n == "modelDescription.xml" else d)
    run = cli.simulate(ssp)
    assert run.returncode == 0, run.text
    assert (cli.output / "results.csv").exists()


# --------------------------------------------------------------------------------------------
# Parameter sets and values
# --------------------------------------------------------------------------------------------

def test_an_unknown_parameter_set(cli):
    run = cli.simulate(cli.archive("c.ssp"), "-p", "case9")
    assert_refused(run, "ssp/c.ssp", "unknown parameter set", "'case9'", "'case1'")


@pytest.mark.slow
@pytest.mark.parametrize("override, fragments", [
    ("guidance.nosuch=1", ["--set", "guidance.nosuch", "no such variable", "'1'"]),
    ("guidnace.Delta=1", ["--set", "guidnace.Delta", "unknown component", "guidance"]),
    ("guidance.Delta", ["--set", "guidance.Delta", "no '='"]),
    ("guidance.x_e=1", ["--set", "guidance.x_e", "not settable", "'output'"]),
    ("guidance.law=1.5", ["--set", "guidance.law", "does not convert to Integer", "'1.5'"]),
    ("guidance.Delta=fast", ["--set", "guidance.Delta", "does not convert to Real", "'fast'"]),
    ("guidance.law=7", ["--set", "guidance.law", "above the FMU's max = 5", "'7'"]),
    ("guidance.Delta=-1", ["--set", "guidance.Delta", "below the FMU's min = 0", "'-1'"]),
    ("guidance.Delta=nan", ["--set", "guidance.Delta", "must be finite", "'nan'"]),
    ("guidance.Delta=inf", ["--set", "guidance.Delta", "must be finite", "'inf'"]),
    ("guidance.kappa=1e400", ["--set", "guidance.kappa", "must be finite", "'1e400'"]),
    ("autopilot.anti_windup=yes", ["--set", "autopilot.anti_windup",
                                   "does not convert to Boolean", "'yes'"]),
])
def test_an_override_that_is_refused_before_the_run(cli, override, fragments):
    run = cli.simulate(cli.archive("c.ssp"), "--set", override)
    assert_refused(run, *fragments)
    assert not cli.output.exists()


@pytest.mark.parametrize("old, new, fragments", [
    ('<ssv:Parameter name="Delta">', '<ssv:Parameter name="Deltaa">',
     ['ssv:Parameter name="Deltaa"', "guidance.Deltaa", "no such variable"]),
    ('name="law"><ssv:Integer value="5"/>', 'name="law"><ssv:Real value="5.0"/>',
     ['ssv:Parameter name="law"', "guidance.law", "Real value cannot set the Integer variable"]),
    ('name="Delta"><ssv:Real value="3.0"/>', 'name="Delta"><ssv:Real value="-1.0"/>',
     ['ssv:Parameter name="Delta"', "guidance.Delta", "below the FMU's min = 0", "-1.0"]),
    ('name="Delta"><ssv:Real value="3.0"/>', 'name="Delta"><ssv:Real value="INF"/>',
     ['ssv:Parameter name="Delta"', "guidance.Delta", "must be finite", "inf"]),
    ('name="Delta"><ssv:Real value="3.0"/>', 'name="Delta"><ssv:Real value="two"/>',
     ['ssv:Parameter name="Delta"', "schema", "'two'"]),
], ids=["unknown parameter", "wrong type", "out of range", "not finite", "not a number"])
def test_a_hand_edited_parameter_file_that_is_refused(cli, circle, old, new, fragments):
    text = replace_once(default_set_text(circle), old, new)
    ssp = cli.archive("ssv.ssp", files={DEFAULT_SET: text})
    line = line_of(text, new.split(">")[0])
    assert_refused(cli.simulate(ssp), f"{ssp}/{DEFAULT_SET}", f"(line {line})", *fragments)


# Values only the FMU can judge: it refuses to initialise, naming parameter and value. Bad
# input, exit code 2; the output folder holds an empty results.incomplete.csv and a summary.
@pytest.mark.slow
@pytest.mark.parametrize("override, fragments", [
    ("guidance.Delta=0", ["parameter Delta = 0.0", "must be > 0"]),
    ("guidance.k_eso=500", ["parameter k_eso = 500.0", "dt_internal"]),
    ("guidance.path=circle(R=", ["parameter path = 'circle(R='"]),
    ("guidance.path=ellipse(a=1)", ["parameter path = 'ellipse(a=1)'"]),
    ("vehicle.dt_max=0", ["parameter dt_max = 0.0", "must be > 0"]),
])
def test_a_value_the_fmu_refuses(cli, override, fragments):
    run = cli.simulate(cli.archive("c.ssp"), "--set", override)
    component = override.split(".")[0]
    assert_refused(run, f"resources/{component}.fmu", f"{component}: cannot initialise",
                   "fmi2ExitInitializationMode", "refused at initialization", *fragments,
                   codes=(2,))
    error_line = next(l for l in run.stderr.splitlines() if l.startswith("error: "))
    assert all(f in error_line for f in fragments), run.stderr  # the FMU's log on that line


def test_a_zero_lookahead_in_a_parameter_file(cli, circle):
    text = replace_once(default_set_text(circle), 'name="Delta"><ssv:Real value="3.0"/>',
                        'name="Delta"><ssv:Real value="0.0"/>')
    run = cli.simulate(cli.archive("zero.ssp", files={DEFAULT_SET: text}))
    assert_refused(run, "resources/guidance.fmu", "parameter Delta = 0.0", "must be > 0",
                   codes=(2,))


# --------------------------------------------------------------------------------------------
# Experiment settings
# --------------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("options, fragments", [
    (["--stop-time", "0"], ["stop_time", "after the start time", "(value: 0.0)"]),
    (["--stop-time", "-1"], ["stop_time", "after the start time", "(value: -1.0)"]),
    (["--stop-time", "nan"], ["stop_time", "finite", "nan"]),
    (["--step-size", "0"], ["step_size", "> 0", "(value: 0.0)"]),
    (["--step-size", "-0.01"], ["step_size", "> 0", "(value: -0.01)"]),
    (["--step-size", "nan"], ["step_size", "finite", "nan"]),
    (["--step-size", "inf"], ["step_size", "finite", "inf"]),
    (["--stop-time", "ten"], ["--stop-time", "invalid float value", "'ten'"]),
])
def test_experiment_options_out_of_range(cli, options, fragments):
    run = cli.simulate(cli.archive("c.ssp"), *options)
    assert run.returncode == 2 and "Traceback" not in run.text
    for fragment in fragments:
        assert fragment in run.stderr, (fragment, run.stderr)


@pytest.mark.parametrize("old, new, fragments", [
    ('stopTime="150.0"', 'stopTime="0.0"', ["ssd:DefaultExperiment", "stopTime must be > "
                                            "startTime", "'0.0'"]),
    ('baseStepSize="0.01"', 'baseStepSize="0"', ["osp:FixedStepAlgorithm",
                                                 "baseStepSize must be > 0", "'0'"]),
    ('baseStepSize="0.01"', 'baseStepSize="-0.01"', ["osp:FixedStepAlgorithm",
                                                     "baseStepSize must be > 0", "'-0.01'"]),
    ('baseStepSize="0.01"', 'baseStepSize="NaN"', ["osp:FixedStepAlgorithm",
                                                   "baseStepSize must be finite", "'NaN'"]),
])
def test_default_experiment_out_of_range(cli, old, new, fragments):
    ssp = cli.archive("exp.ssp", edit=lambda t: replace_once(t, old, new))
    # no --stop-time override here: the SSD's own values are under test
    run = checked_run(["simulate", ssp, "-o", cli.output, "--no-plots"], cli.folder, cli.output)
    assert_refused(run, f"{ssp}/{SSD}", *fragments)


# --------------------------------------------------------------------------------------------
# The output folder; unconnected inputs
# --------------------------------------------------------------------------------------------

def test_an_output_folder_that_is_a_file(cli):
    occupied = cli.folder / "occupied"
    occupied.write_text("a file, not a folder")
    run = cli.simulate(cli.archive("c.ssp"), output=occupied)
    assert_refused(run, "occupied", "output folder", "cannot create")
    assert occupied.read_text() == "a file, not a folder"


def test_unconnected_inputs_are_a_warning_naming_them(cli):
    def unplug(text):
        for connector in ("x", "y"):
            text = re.sub(rf'\s*<ssd:Connection startElement="vehicle" startConnector='
                          rf'"{connector}" endElement="guidance" endConnector="{connector}"/>',
                          "", text)
        return text
    run = cli.simulate(cli.archive("unplugged.ssp", edit=unplug))
    assert run.returncode == 0, run.text
    warnings = [line for line in run.stderr.splitlines() if line.startswith("warning: ")]
    assert {line.split()[2] for line in warnings} == {"guidance.x", "guidance.y"}, warnings
    assert all("not connected" in line for line in warnings)
    assert (cli.output / "results.csv").exists()
