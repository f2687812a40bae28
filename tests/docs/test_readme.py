"""The README stays a five-minute read: at most 150 lines, the two commands first, and every
link it gives into the repository leads to a file."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
LINK = re.compile(r"\]\(([^)#\s]+)(#[^)]*)?\)")


def test_the_readme_is_short_and_starts_with_the_two_commands():
    lines = README.read_text().splitlines()
    assert len(lines) <= 150
    commands = [line for line in lines if line.startswith("python3 -m venv .venv")]
    assert commands[0].endswith("orchestrator simulate ssp/circle.ssp")
    assert commands[1].endswith("python -m pytest")


def test_every_link_of_the_readme_leads_to_a_file():
    targets = [match.group(1) for match in LINK.finditer(README.read_text())
               if not match.group(1).startswith(("http://", "https://"))]
    assert len(targets) > 20
    missing = [target for target in targets if not (ROOT / target).exists()]
    assert missing == []
