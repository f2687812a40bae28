"""guidance_c.fmu as built by `orchestrator build`: valid for two third-party checkers, exactly
the contract of guidance.fmu (its pythonfmu-built description is the reference), its C header
generated from the Python guidance's table, so that a default changed there reaches the C FMU
with no edit of the C code."""
import math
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


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["guidance_c.fmu"]


def test_the_build_makes_it_from_the_c_block_folder(project):
    assert build.fmu_targets(project)["guidance_c.fmu"] == ROOT / "fmus" / "guidance_c"
    assert build.builder(ROOT / "fmus" / "guidance_c") is cbuild
    sources = cbuild.source_files(ROOT / "fmus" / "guidance_c")
    for path in ("fmus/guidance_c/guidance_c.c", "fmus/guidance_c/guidance_c_paths.c",
                 "fmus/guidance/auh_guidance_interface.py", "fmus/guidance/auh_guidance_laws.py",
                 "fmus/c_common/fmu_instance.c", "fmus/c_common/fmi2_glue.c",
                 "orchestrator/builder/cbuild.py"):
        assert ROOT / path in sources, path


def test_fmpy_validation_and_fmutool_find_no_problem(fmu):
    assert validate_fmu(str(fmu)) == []
    fmutool_check(fmu)


def test_same_contract_as_the_python_guidance(fmu, built):
    c_guidance = read_model_description(str(fmu))
    python_guidance = read_model_description(str(built["fmus"]["guidance.fmu"]))

    def variables(md):
        return [tuple(getattr(v, key) for key in ATTRIBUTES) for v in md.modelVariables]

    assert variables(c_guidance) == variables(python_guidance)
    assert {v.type for v in c_guidance.modelVariables} == {"Real", "Integer", "String"}
    for kind in ("outputs", "initialUnknowns"):
        assert [(u.variable.name, [d.name for d in u.dependencies])
                for u in getattr(c_guidance, kind)] == \
               [(u.variable.name, [d.name for d in u.dependencies])
                for u in getattr(python_guidance, kind)], kind
    assert [u.name for u in c_guidance.unitDefinitions] == \
        [u.name for u in python_guidance.unitDefinitions]
    assert c_guidance.coSimulation.modelIdentifier == "guidance_c"


def test_the_header_carries_every_variable_of_the_table(fmu):
    import auh_guidance_interface as table

    with zipfile.ZipFile(fmu) as archive:
        header = archive.read("sources/fmu_interface.h").decode()
    assert "from fmus/guidance/auh_guidance_interface.py" in header
    for vr, row in enumerate(table.VARIABLES):
        assert f"    VR_{row.name} = {vr}," in header
        assert f'{{"{row.name}", FMU_TYPE_{row.type.upper()}, ' in header
    assert f'"{table.VARIABLES[1].start}", 0}}' in header  # the path's default text


@pytest.mark.slow
def test_a_default_changed_in_the_python_table_reaches_the_c_fmu(tmp_path):
    """A copy of the blocks with the lookahead's default changed from 5 m to 2.5 m in the
    Python table only: the rebuilt C FMU starts with Delta = 2.5 and computes with it,
    psi_d(0) = alpha(w0) + atan(-y_e(0)/Delta) (auh_guidance_model.start)."""
    fmus = tmp_path / "fmus"
    for name in ("guidance", "guidance_c", "c_common"):
        shutil.copytree(ROOT / "fmus" / name, fmus / name)
    shutil.copy(ROOT / "fmus" / "table_slave.py", fmus / "table_slave.py")
    table = fmus / "guidance" / "auh_guidance_interface.py"
    original = 'Variable("Delta", "Real", "parameter", "tunable", 5.0,'
    assert original in table.read_text()
    table.write_text(table.read_text().replace(original, original.replace("5.0", "2.5")))
    rebuilt = cbuild.build_fmu(fmus / "guidance_c", tmp_path / "guidance_c.fmu")
    starts = {v.name: v.start for v in read_model_description(str(rebuilt)).modelVariables}
    assert starts["Delta"] == "2.5"
    instance = Instance(rebuilt, "g")
    instance.start({}, {"x": 0.0, "y": 0.0})  # the default circle R = 10 about the origin
    psi_d, y_e, alpha = instance.get(["psi_d", "y_e", "alpha"])
    instance.free()
    assert y_e == pytest.approx(10.0, abs=1e-12) and alpha == pytest.approx(math.pi / 2)
    assert psi_d == math.remainder(alpha + math.atan(-y_e / 2.5), 2 * math.pi)
