"""docs/cli-reference.md is what docs/scripts/cli_reference.py makes from the parser today."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _generator():
    spec = importlib.util.spec_from_file_location("cli_reference",
                                                  ROOT / "docs" / "scripts" / "cli_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_committed_reference_matches_the_parser():
    generator = _generator()
    assert generator.TARGET.read_text() == generator.render(), \
        f"docs/cli-reference.md is out of date: run `{generator.COMMAND}`"


def test_the_reference_lists_every_command_and_option():
    from orchestrator.cli import parser
    import argparse
    page = _generator().render()
    commands = next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in commands.choices.items():
        assert f"## `orchestrator {name}`" in page, name
        for action in command._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}" in page, (name, option)
