"""Write docs/cli-reference.md, the command-line reference, from the parser itself
(`orchestrator.cli.parser()`): each command's description, usage, arguments and examples.

    python docs/scripts/cli_reference.py          # rewrite docs/cli-reference.md
    python docs/scripts/cli_reference.py --check  # exit 1 if the committed file is out of date

tests/docs/test_cli_reference.py runs the check, so the page cannot fall behind the code."""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TARGET = ROOT / "docs" / "cli-reference.md"
COMMAND = "python docs/scripts/cli_reference.py"
WIDTH = 96   # the usage lines' width: fixed, so that the page does not depend on the terminal

HEADER = f"""# Command-line reference

<!-- Generated from orchestrator.cli.parser() by `{COMMAND}`; do not edit by hand. -->

Every command of `orchestrator` and every option, as `orchestrator COMMAND --help` gives
them. The guide to the commands, with examples and what each writes, is
[the command line](command-line.md); the exit codes and every error are in
[errors](errors.md).
"""


class _FixedWidth(argparse.HelpFormatter):
    def __init__(self, prog):
        super().__init__(prog, width=WIDTH, max_help_position=40)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _names(action: argparse.Action, formatter: argparse.HelpFormatter) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`"
    takes = "" if action.nargs == 0 else " " + formatter._format_args(
        action, formatter._get_default_metavar_for_optional(action))
    return ", ".join(f"`{name}{takes}`" for name in action.option_strings)


def _arguments_table(command: argparse.ArgumentParser) -> list[str]:
    formatter = _FixedWidth(command.prog)
    rows = ["| argument | meaning |", "|---|---|"]
    for action in command._actions:
        if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
            continue
        meaning = formatter._expand_help(action) if action.help else ""
        rows.append(f"| {_cell(_names(action, formatter))} | {_cell(meaning)} |")
    return rows


def _section(name: str, command: argparse.ArgumentParser) -> list[str]:
    command.formatter_class = _FixedWidth
    lines = [f"## `orchestrator {name}`", "", command.description or "", "",
             "```text", command.format_usage().strip(), "```", ""]
    lines += _arguments_table(command) + [""]
    if command.epilog:
        lines += ["```text", command.epilog.strip(), "```", ""]
    return lines


def render() -> str:
    """The page, from the parser as it is now."""
    from orchestrator.cli import parser
    top = parser()
    commands = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    lines = [HEADER, "| command | what it does |", "|---|---|"]
    lines += [f"| [`{choice.dest}`](#orchestrator-{choice.dest}) | {_cell(choice.help)} |"
              for choice in commands._choices_actions]
    lines.append("")
    for name, command in commands.choices.items():
        lines += _section(name, command)
    return "\n".join(lines).rstrip() + "\n"


def main(argv=None) -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--check", action="store_true",
                         help="compare with the committed page instead of writing it")
    check = options.parse_args(argv).check
    text = render()
    if not check:
        TARGET.write_text(text)
        print(f"wrote {TARGET}")
        return 0
    if TARGET.read_text() != text:
        print(f"{TARGET} is out of date: run `{COMMAND}`", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
