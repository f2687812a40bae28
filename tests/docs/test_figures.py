"""Every figure under docs/ is made again by docs/scripts/figures.py, with commands of today's
command line."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _figures_script():
    spec = importlib.util.spec_from_file_location("figures", ROOT / "docs" / "scripts" / "figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_png_under_docs_has_a_command_that_makes_it():
    in_docs = {path.relative_to(ROOT / "docs").as_posix()
               for path in (ROOT / "docs").rglob("*.png")}
    made = _figures_script().figures()
    assert in_docs - made == set(), "add them to docs/scripts/figures.py's GROUPS"
    assert made - in_docs == set(), "scripts/figures.py names figures docs/ does not have"


def test_the_commands_are_valid_for_todays_command_line():
    from orchestrator.cli import parser
    script = _figures_script()
    for group in script.GROUPS:
        for command in group.commands:
            if tuple(command[:3]) == script.ORCHESTRATOR:
                arguments = [part.replace("{out}", "build/figures") for part in command[3:]]
                assert parser().parse_args(arguments).command == arguments[0], group.name
            else:
                assert (ROOT / command[1]).is_file(), group.name
