"""The docs site builds with `mkdocs build --strict`: every page of docs/ in the navigation,
no broken link or anchor (mkdocs.yml's validation settings), the included READMEs found."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs", reason="needs the docs extra: pip install -e '.[docs]'")
    pytest.importorskip("material", reason="needs mkdocs-material (the docs extra)")
    build = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                            "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                           capture_output=True, text=True, timeout=600,
                           env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert build.returncode == 0, build.stderr[-4000:]
    site = tmp_path / "site"
    assert (site / "index.html").is_file()
    assert "cross-track" in (site / "fmus" / "guidance" / "index.html").read_text()
    assert (site / "examples" / "getting-started" / "index.html").is_file()
    reference = (site / "cli-reference" / "index.html").read_text()
    assert "--output-variables" in reference
