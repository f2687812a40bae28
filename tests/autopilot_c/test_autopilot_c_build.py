"""autopilot_c.fmu and autopilot_c_fmi3.fmu as built by `orchestrator build`: valid for two
third-party checkers, exactly the contract of autopilot.fmu (its pythonfmu-built description is
the reference), the C header generated from the Python autopilot's table, so that a default
changed there reaches the C FMU with no edit of the C code."""
import shutil
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from orchestrator.builder import build, cbuild

from support.fmi_driver import Instance, fmutool_check

ROOT = Path(__file__).resolve().parents[2]
ATTRIBUTES = ("name", "valueReference", "type", "causality", "variability", "initial", "start",
              "unit", "min", "max", "description")


def test_the_build_makes_both_from_the_c_block_folder(project):
    targets = build.fmu_targets(project)
    folder = ROOT / "fmus" / "autopilot_c"
    assert targets["autopilot_c.fmu"] == targets["autopilot_c_fmi3.fmu"] == folder
    assert build.builder(folder) is cbuild
    sources = cbuild.source_files(folder)
    for path in ("fmus/autopilot_c/autopilot_c.c", "fmus/autopilot/auh_autopilot_interface.py",
                 "fmus/autopilot/auh_autopilot_model.py", "fmus/c_common/fmu_instance.c",
                 "fmus/c_common/fmi2_glue.c", "orchestrator/builder/cbuild.py"):
        assert ROOT / path in sources, path


@pytest.mark.parametrize("name, version", [("autopilot_c.fmu", "2.0"),
                                           ("autopilot_c_fmi3.fmu", "3.0")])
def test_fmpy_validation_and_fmutool_find_no_problem(built, name, version):
    fmu = built["fmus"][name]
    assert validate_fmu(str(fmu)) == []
    fmutool_check(fmu, version)


def test_same_contract_as_the_python_autopilot(built):
    c_autopilot = read_model_description(str(built["fmus"]["autopilot_c.fmu"]))
    python_autopilot = read_model_description(str(built["fmus"]["autopilot.fmu"]))

    def variables(md):
        return [tuple(getattr(v, key) for key in ATTRIBUTES) for v in md.modelVariables]

    assert variables(c_autopilot) == variables(python_autopilot)
    assert {v.type for v in c_autopilot.modelVariables} == {"Real", "Boolean"}
    for kind in ("outputs", "initialUnknowns"):
        assert [(u.variable.name, [d.name for d in u.dependencies])
                for u in getattr(c_autopilot, kind)] == \
               [(u.variable.name, [d.name for d in u.dependencies])
                for u in getattr(python_autopilot, kind)], kind
    assert c_autopilot.coSimulation.modelIdentifier == "autopilot_c"


def test_the_header_carries_every_variable_of_the_table(built):
    import auh_autopilot_interface as table

    with zipfile.ZipFile(built["fmus"]["autopilot_c.fmu"]) as archive:
        header = archive.read("sources/fmu_interface.h").decode()
    assert "from fmus/autopilot/auh_autopilot_interface.py" in header
    for vr, row in enumerate(table.VARIABLES):
        assert f"    VR_{row.name} = {vr}," in header
        assert f'{{"{row.name}", FMU_TYPE_{row.type.upper()}, ' in header


def test_a_default_changed_in_the_python_table_reaches_the_c_fmu(tmp_path):
    """A copy of the blocks with Kp_u's default changed from 501.4 to 250.7 in the Python table
    only: the rebuilt C FMU starts with it and computes with it, tau_X_demand(0) =
    (X_u + X_uu |U_d|) U_d + Kp_u (U_d - u) (auh_autopilot_model._evaluate, integral 0)."""
    fmus = tmp_path / "fmus"
    for name in ("autopilot", "autopilot_c", "c_common"):
        shutil.copytree(ROOT / "fmus" / name, fmus / name)
    shutil.copy(ROOT / "fmus" / "table_slave.py", fmus / "table_slave.py")
    table = fmus / "autopilot" / "auh_autopilot_interface.py"
    original = 'Variable("Kp_u", "Real", "parameter", "tunable", 501.4,'
    assert original in table.read_text()
    table.write_text(table.read_text().replace(original, original.replace("501.4", "250.7")))
    rebuilt = cbuild.build_fmu(fmus / "autopilot_c", tmp_path / "autopilot_c.fmu")
    starts = {v.name: v.start for v in read_model_description(str(rebuilt)).modelVariables}
    assert starts["Kp_u"] == "250.7"
    instance = Instance(rebuilt, "a")
    instance.start({}, {"U_d": 0.5, "u": 0.3})
    (demand,) = instance.get(["tau_X_demand"])
    instance.free()
    assert demand == (20.0 + 590.4 * 0.5) * 0.5 + 250.7 * (0.5 - 0.3)
