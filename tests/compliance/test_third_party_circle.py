"""Every SSP archive the project builds, unchanged, in three third-party hosts beside the
orchestrator: libcosim, Ecos and OMSimulator (all three fixed-step Jacobi masters) give the
orchestrator's Jacobi trajectories to 1e-9, for the default run and for each case in every
host that can select it (docs/ssp-reading.md, "Cases", says how each host selects one).

Each third-party host runs in a process of its own (tests/orchestrator/*_run.py). The default
run is 10 s (1000 steps: the vehicle is well under way and every loop has acted); each other
case 1 s (100 steps), enough for a case's parameters, applied at initialization, to show:
`test_each_case_is_a_different_run` checks that each case's trajectory differs from the
default's by far more than the 1e-9 agreement, so a host that ignored the case would fail.

The pairs a host cannot run are left out when the tests are collected, so that a skip means
something: libcosim 0.0.6 crashes on FMI 3.0 FMUs and OMSimulator 3.0.0 refuses them
(tests/compliance/test_cross_importer.py), so they get the FMI 2.0 archives only; Ecos
applies only the sets named as it is told, so a run in which it would leave out a set that
changes a start value (the pool's, whose vehicle set all cases share under the name "pool") is
left out of its list. Collecting them builds the archives (what the `built` fixture would do
first anyway).
"""
import csv
import functools
import json
import re
import os
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator import api
from orchestrator.builder import build, cbuild
from orchestrator.builder.project import Project
from orchestrator.core import parameters, ssp
from orchestrator.core.modeldescription import model_description

pytestmark = pytest.mark.hosts   # a third-party host runs: the slow tier

ROOT = Path(__file__).resolve().parents[2]
RUNNERS = Path(__file__).parents[1] / "orchestrator"
SYSTEMS = [source.name for source in build.ssp_sources(Project.at(ROOT))]
DEFAULT_STOP, CASE_STOP = 10.0, 1.0   # s
TOLERANCE = 1e-9


class Case:
    """One run to compare: an archive, a case (None: the default), its stop time, what to
    record (every output a connection carries) and the step."""

    def __init__(self, archive: Path, case: str | None, workdir: Path):
        system = ssp.load_ssp(archive, workdir, case=case)
        self.archive, self.case = archive, case
        self.stop = DEFAULT_STOP if case is None else CASE_STOP
        self.step = system.experiment.step_size
        self.variables = list(dict.fromkeys(
            f"{c.start_component}.{c.start_connector}" for c in system.connections))
        self.default_set = system.parameter_sets[0].name   # the name Ecos is given by default
        self.fmi_versions = {model_description(c.fmu_path).fmiVersion
                             for c in system.components.values()}
        self.system = system

    def sets_ecos_skips(self, name: str) -> list[str]:
        """The sets of this run that Ecos, given `name`, does not apply although they change
        a start value: Ecos applies only the sets of that name (docs/ssp-reading.md, "Cases"),
        e.g. the pool's vehicle set, shared by every case under the name "pool"."""
        skipped = []
        for chosen in parameters.applied_sets(self.system, self.case):
            if chosen.name == name:
                continue
            component = self.system.components[chosen.component]
            starts = {v.name: v for v in model_description(component.fmu_path).modelVariables}
            if any(parameters.coerce_value(value, starts[value.variable]) !=
                   parameters.convert_text(starts[value.variable].type,
                                           str(starts[value.variable].start))
                   for value in chosen.values):
                skipped.append(f"{chosen.component}: {chosen.source}")
        return skipped

    def orchestrator_rows(self, folder: Path) -> np.ndarray:
        run = api.simulate(self.archive, self.case, stop_time=self.stop, step_size=self.step,
                           algorithm="jacobi", output_dir=folder, make_plots=False,
                           log=lambda _m: None)
        return np.column_stack([run[name][1:] for name in self.variables])

    def host_rows(self, script: str, *arguments, env=None) -> np.ndarray:
        run = subprocess.run([sys.executable, str(RUNNERS / script), *map(str, arguments),
                              *self.variables], capture_output=True, text=True, timeout=600,
                             env=env)
        assert run.returncode == 0, run.stderr[-3000:]
        # the JSON line (OMSimulator says at exit where its log went)
        rows = [line for line in run.stdout.splitlines() if line.startswith("[")]
        return np.array(json.loads(rows[-1]))


def cases_of(name: str) -> list[tuple[str, str | None]]:
    """(system, case) for the default run and every other case of a source folder."""
    from orchestrator.builder import sspcases
    from orchestrator.core.xmlsafe import DEFAULT_LIMITS, read_xml_file
    source = ROOT / "ssp" / name
    root = read_xml_file(source / ssp.SSD_NAME, str(source), DEFAULT_LIMITS)
    _defaults, others = sspcases.case_names(sspcases.component_sets(root, source))
    return [(name, None)] + [(name, case) for case in others]


ALL_CASES = [pair for name in SYSTEMS for pair in cases_of(name)]


def uses_fmi3(name: str) -> bool:
    """Whether a system's source SSD names an FMI 3.0 build (cbuild's <block>_fmi3.fmu)."""
    text = (ROOT / "ssp" / name / ssp.SSD_NAME).read_text()
    return any(cbuild.standard_of(Path(fmu)).version == "3.0"
               for fmu in re.findall(r'source="resources/([^"/]+\.fmu)"', text))


@functools.cache
def built_archives() -> dict:
    return build.build_stale(Project.at(ROOT), log=lambda _m: None)


def ecos_runs(name: str, case: str | None) -> bool:
    """Whether Ecos, given the case's set name, applies every set of the run that changes a
    start value (Case.sets_ecos_skips), on the archives as the project builds them."""
    archive = built_archives()[name]
    with tempfile.TemporaryDirectory() as workdir:
        run = Case(archive, case, Path(workdir))
        return not run.sets_ecos_skips(case or run.default_set)


def pairs(runnable) -> list:
    """The (system, case) pairs `runnable(name, case)` accepts, as pytest parameters."""
    return [pytest.param(name, case, id=f"{name}-{case or 'default'}")
            for name, case in ALL_CASES if runnable(name, case)]


FMI2_PAIRS = pairs(lambda name, _case: not uses_fmi3(name))


def _agree(ours: np.ndarray, theirs: np.ndarray, run: Case) -> None:
    assert ours.shape == theirs.shape == (round(run.stop / run.step), len(run.variables))
    worst = np.max(np.abs(ours - theirs), axis=0)
    assert worst.max() < TOLERANCE, dict(zip(run.variables, worst))


@pytest.fixture
def make_case(built, tmp_path):
    def make(name, case):
        return Case(built["ssp"][name], case, tmp_path / "ssp")
    return make


def test_the_pairs_left_out_are_the_fmi3_archives_and_ecos_sets():
    """What collection leaves out: the FMI 3.0 archives for libcosim and OMSimulator (every
    FMU of circle_fmi3 is an FMI 3.0 build), the pool's cases for Ecos; the rest run."""
    assert uses_fmi3("circle_fmi3") and not uses_fmi3("circle")
    left_out = {name for name, _case in ALL_CASES} - {p.values[0] for p in FMI2_PAIRS}
    assert left_out == {name for name in SYSTEMS if uses_fmi3(name)} and left_out
    assert all(p.values[0] != "pool" for p in ECOS_PAIRS)
    assert any(p.values[0] == "circle_fmi3" for p in ECOS_PAIRS)


@pytest.mark.parametrize("name, case", FMI2_PAIRS)
def test_libcosim_runs_each_case_unchanged_and_agrees(make_case, tmp_path, name, case):
    run = make_case(name, case)
    arguments = ["--case", case] if case else []
    theirs = run.host_rows("libcosim_run.py", *arguments, run.archive, run.stop, run.step)
    _agree(run.orchestrator_rows(tmp_path / "ours"), theirs, run)


@pytest.mark.parametrize("name, case", FMI2_PAIRS)
def test_omsimulator_runs_each_case_unchanged_and_agrees(make_case, omsimulator_env, tmp_path,
                                                         name, case):
    run = make_case(name, case)
    (tmp_path / "oms").mkdir()
    theirs = run.host_rows("omsimulator_run.py", run.archive, case or "-", run.stop, run.step,
                           tmp_path / "oms", env=omsimulator_env)
    _agree(run.orchestrator_rows(tmp_path / "ours"), theirs, run)


ECOS_PAIRS = pairs(ecos_runs)


@pytest.mark.parametrize("name, case", ECOS_PAIRS)
def test_ecos_runs_each_case_unchanged_and_agrees(make_case, tmp_path, name, case):
    run = make_case(name, case)
    given = case or run.default_set
    theirs = run.host_rows("ecospy_run.py", run.archive, given, run.stop, run.step)
    _agree(run.orchestrator_rows(tmp_path / "ours"), theirs, run)


@pytest.mark.parametrize("name", SYSTEMS)
def test_each_case_is_a_different_run(make_case, tmp_path, name):
    """Each case differs from the default run within the compared span by far more than the
    tolerance: the agreement above shows that each host ran the case, not the default."""
    default = make_case(name, None)
    default.stop = CASE_STOP
    first = default.orchestrator_rows(tmp_path / "default")
    for _name, case in cases_of(name)[1:]:
        other = make_case(name, case).orchestrator_rows(tmp_path / case)
        assert np.max(np.abs(other - first)) > 1e3 * TOLERANCE, case


def test_the_omsimulator_command_line_runs_the_circle_with_libpython_preloaded(
        make_case, omsimulator, tmp_path):
    """The README's command: OMSimulator's own executable, which has no Python in it, runs the
    pythonfmu FMUs with libpython preloaded. Its CSV holds 12 significant digits, so the
    agreement is relative, 1e-9; a time written twice (an event row) counts once, its last."""
    run = make_case("circle", None)
    run.stop = 2.0
    result = tmp_path / "oms.csv"
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")
    done = subprocess.run([str(omsimulator / "bin" / "OMSimulator"), str(run.archive),
                           f"--stopTime={run.stop}", f"--stepSize={run.step}",
                           f"--resultFile={result}", f"--tempDir={tmp_path / 'oms'}"],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path,
                          env={**os.environ, "LD_PRELOAD": str(libpython)})
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    with open(result, newline="") as stream:
        table = list(csv.DictReader(stream))
    last_row_at = {round(float(row["time"]) / run.step): row for row in table}
    prefix = "circle.circle"   # the model (the SSD's name=) and its root system
    theirs = np.array([[float(last_row_at[k][f"{prefix}.{name}"]) for name in run.variables]
                       for k in range(1, round(run.stop / run.step) + 1)])
    ours = run.orchestrator_rows(tmp_path / "ours")
    assert ours.shape == theirs.shape
    assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.abs(ours))) < TOLERANCE


@pytest.mark.parametrize("host, name", [("libcosim", "circle_native"), ("ecos", "circle_native"),
                                        ("ecos", "circle_fmi3")])
def test_the_native_circles_run_150_s_in_the_hosts_as_in_the_jacobi_master(make_case, tmp_path,
                                                                          host, name):
    """The whole native loop (no Python in it) over the paper's 150 s: libcosim and Ecos end
    where the orchestrator's Jacobi run ends, within 1e-9 (m for the positions) at every
    communication point (OMSimulator's command line: tests/compliance/test_omsimulator.py,
    the C host: test_c_host.py)."""
    run = make_case(name, None)
    run.stop = 150.0
    theirs = run.host_rows("libcosim_run.py", run.archive, run.stop, run.step) \
        if host == "libcosim" else \
        run.host_rows("ecospy_run.py", run.archive, run.default_set, run.stop, run.step)
    _agree(run.orchestrator_rows(tmp_path / "ours"), theirs, run)
