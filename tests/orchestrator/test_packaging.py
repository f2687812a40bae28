"""A non-editable install (`pip install .`) runs the circle from a checkout as the editable one
does: the builder takes the project folder from the SSP's location, never from where the
package is installed."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def tracked_files() -> list[str]:
    run = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if run.returncode != 0:
        pytest.skip("not a git checkout")
    return [name for name in run.stdout.splitlines() if (ROOT / name).is_file()]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(a fresh copy of the checkout's tracked files, a folder the package is installed in)."""
    base = tmp_path_factory.mktemp("packaging")
    clone = base / "clone"
    for name in tracked_files():
        (clone / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, clone / name)
    site = base / "site"
    run = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                          "--target", str(site), str(clone)], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    return clone, site


def run_installed(site: Path, cwd: Path, *args) -> subprocess.CompletedProcess:
    """`python -m orchestrator ...` with the installed copy first on the path."""
    env = dict(os.environ, PYTHONPATH=str(site))
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_the_installed_package_is_the_one_that_runs(installed, tmp_path):
    _clone, site = installed
    env = dict(os.environ, PYTHONPATH=str(site))
    run = subprocess.run([sys.executable, "-c", "import orchestrator.builder.build as b; "
                          "print(b.__file__)"], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert Path(run.stdout.strip()).is_relative_to(site)


def test_a_non_editable_install_builds_and_runs_the_circle_of_the_checkout(installed, tmp_path):
    clone, site = installed
    run = run_installed(site, tmp_path, "simulate", str(clone / "ssp" / "circle.ssp"),
                        "--stop-time", "3", "--no-plots", "-o", "out")
    assert run.returncode == 0, run.stderr[-3000:]
    assert "building it first" in run.stderr and "Traceback" not in run.stderr
    assert (clone / "build" / "fmus" / "guidance.fmu").is_file()   # in the checkout's build/
    lines = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert lines[-1].split(",")[0] == "3.0"


def test_outside_a_project_build_is_a_one_line_error(installed, tmp_path):
    _clone, site = installed
    run = run_installed(site, tmp_path, "build")
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert "not inside a project folder" in run.stderr
