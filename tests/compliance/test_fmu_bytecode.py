"""The bytecode the pythonfmu FMUs carry (orchestrator/builder/fmubuild.bytecode_entries): one
checked-hash pyc (PEP 552) per Python module of resources/, whose hash is that of the module's
source in the same FMU, and which a Python of this version imports without compiling the
source; a changed source is compiled, not run from the stale bytecode."""
import importlib.util
import subprocess
import sys
import zipfile

import pytest
from fmpy import extract

PYTHON_FMUS = ["guidance.fmu", "vehicle.fmu", "kinematic_vehicle.fmu", "autopilot.fmu"]

# Imports a module from resources/ in a fresh interpreter that writes no bytecode, and prints
# the modules whose source it had to compile (importlib's SourceLoader.source_to_code is
# what turns a source into code when no valid bytecode is found).
IMPORTER = """
import importlib._bootstrap_external as external, sys
compiled = []
original = external.SourceLoader.source_to_code
def recording(self, data, path, *, _optimize=-1):
    compiled.append(path)
    return original(self, data, path, _optimize=_optimize)
external.SourceLoader.source_to_code = recording
sys.dont_write_bytecode = True
sys.path.insert(0, sys.argv[1])
__import__(sys.argv[2])
print("\\n".join(p for p in compiled if p.startswith(sys.argv[1])))
"""


def _pyc_name(source: str) -> str:
    return importlib.util.cache_from_source(source).replace("\\", "/")


@pytest.mark.parametrize("name", PYTHON_FMUS)
def test_every_module_has_checked_hash_bytecode_of_its_own_source(built, name):
    with zipfile.ZipFile(built["fmus"][name]) as fmu:
        names = set(fmu.namelist())
        sources = sorted(n for n in names if n.startswith("resources/") and n.endswith(".py"))
        assert sources, name
        for source in sources:
            pyc = fmu.read(_pyc_name(source))
            assert pyc[:4] == importlib.util.MAGIC_NUMBER, source
            assert int.from_bytes(pyc[4:8], "little") == 0b11, source   # hash, checked
            assert pyc[8:16] == importlib.util.source_hash(fmu.read(source)), source


@pytest.mark.parametrize("name", PYTHON_FMUS)
def test_a_host_imports_the_fmus_modules_without_compiling_them(built, name, tmp_path):
    folder = extract(str(built["fmus"][name]), str(tmp_path / "fmu"))
    module = (tmp_path / "fmu" / "resources" / "slavemodule.txt").read_text().strip()
    resources = str(tmp_path / "fmu" / "resources")
    run = subprocess.run([sys.executable, "-c", IMPORTER, resources, module],
                         capture_output=True, text=True, cwd=folder)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == ""   # every module of the FMU came from its bytecode


def test_a_changed_source_is_compiled_not_run_from_stale_bytecode(built, tmp_path):
    folder = extract(str(built["fmus"]["guidance.fmu"]), str(tmp_path / "fmu"))
    resources = tmp_path / "fmu" / "resources"
    helper = next(p for p in sorted(resources.glob("auh_guidance_*.py"))
                  if not p.name.endswith("fmu.py"))
    helper.write_text(helper.read_text() + "\nCHANGED_AFTER_BUILD = True\n")
    run = subprocess.run([sys.executable, "-c", IMPORTER + "\nimport " + helper.stem +
                          "\nassert " + helper.stem + ".CHANGED_AFTER_BUILD\n",
                          str(resources), helper.stem], capture_output=True, text=True,
                         cwd=folder)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == [str(helper)]
