"""Never a wrong result with exit 0: a user's archive is never rewritten, two runs never share
an output folder, results are complete only when the run reached its stop time, and what
cannot be simulated is refused up front; each with the command a user would type."""
import json
import shutil
import sys
import time
import zipfile
from pathlib import Path

import pytest

from support.robust import finish, last_time, leftover_temporary_folders, run_cli, start

from orchestrator.core.errors import ParameterError  # noqa: E402
from orchestrator.core.run_options import default_output_dir  # noqa: E402


def one_error_line(run, *fragments, code=2):
    assert run.returncode == code, run.text
    assert "Traceback" not in run.text
    errors = [line for line in run.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, run.stderr
    for fragment in fragments:
        assert fragment in errors[0], (fragment, errors[0])


def test_a_users_archive_with_a_newer_folder_beside_it_is_run_as_it_is(built, tmp_path):
    """The user unpacked my.ssp into my/ to read it: my/ is not a source to rebuild from."""
    demo = tmp_path / "demo"
    demo.mkdir()
    archive = Path(shutil.copy2(built["ssp"]["circle"], demo / "my.ssp"))
    before = archive.read_bytes()
    with zipfile.ZipFile(archive) as zf:
        zf.extractall(demo / "my")
    time.sleep(0.01)
    (demo / "my" / "SystemStructure.ssd").touch()
    run = run_cli(["simulate", "my.ssp", "-o", "out", "--no-plots", "--stop-time", "2"], demo)
    assert run.returncode == 0, run.text
    assert "packing" not in run.text and "building" not in run.text
    assert archive.read_bytes() == before
    summary = json.loads((demo / "out" / "summary.json").read_text())
    assert summary["complete"] and summary["simulated_time_s"] == 2.0


@pytest.mark.slow
def test_a_second_run_into_a_folder_in_use_is_refused_and_the_first_is_untouched(
        built, circle, tmp_path):
    first_case, second_case = tmp_path / "a", tmp_path / "b"
    for case in (first_case, second_case):
        case.mkdir()
    output = tmp_path / "out"
    started = time.monotonic()
    # long enough to be still running when the second starts (a 30 s circle now takes under
    # a second, less than the second's own start-up)
    first = start(["simulate", circle, "-p", "case1", "-o", output, "--no-plots",
                   "--stop-time", "300"], first_case)
    while (last_time(output / "results.incomplete.csv") or 0.0) <= 0.0:
        assert first.poll() is None and time.monotonic() - started < 120
        time.sleep(0.02)
    second = run_cli(["simulate", circle, "-p", "case6", "-o", output, "--no-plots",
                      "--stop-time", "30"], second_case)
    one_error_line(second, "in use by another run", "pid ")
    first_run = finish(first, first_case, started)
    assert first_run.returncode == 0, first_run.text
    summary = json.loads((output / "summary.json").read_text())
    assert summary["parameter_set"] == "case1" and summary["complete"]
    assert summary["simulated_time_s"] == 300.0


def test_runs_that_differ_get_different_default_folders():
    plain = default_output_dir(Path("ssp/circle.ssp"), None)
    assert plain == Path("results/circle")
    assert default_output_dir(Path("ssp/circle.ssp"), "case1") == Path("results/circle-case1")
    variants = {default_output_dir(Path("ssp/circle.ssp"), None, overrides, **options)
                for overrides, options in [
                    (["guidance.Delta=3"], {}), (["guidance.Delta=4"], {}),
                    ((), {"stop_time": 10.0}), ((), {"algorithm": "jacobi"})]}
    assert len(variants) == 4 and plain not in variants
    assert default_output_dir(Path("ssp/circle.ssp"), None, (), algorithm="gauss-seidel") == \
        plain


@pytest.mark.parametrize("options, fragments", [
    (["--step-size", "1e-320"], ["step_size", "more than", "steps"]),
    (["--stop-time", "1e308"], ["step_size", "more than", "steps"]),
    (["--set", "guidance.path=circle(\udcff"], ["guidance.path", "not valid UTF-8"]),
])
def test_what_cannot_be_simulated_is_refused_before_any_step(circle, tmp_path, options,
                                                             fragments):
    run = run_cli(["simulate", circle, "-o", "out", "--no-plots", *options], tmp_path)
    one_error_line(run, *fragments)
    assert not (tmp_path / "out" / "results.csv").exists()
    assert leftover_temporary_folders(tmp_path) == []


def test_a_time_the_step_cannot_resolve_is_bad_input(circle, tmp_path):
    from orchestrator import simulate
    with pytest.raises(ParameterError, match="cannot be represented"):
        simulate(circle, start_time=1e17, stop_time=1e17 + 32, output_dir=tmp_path / "out",
                 make_plots=False, log=lambda _m: None)


@pytest.mark.parametrize("make_bad", ["folder", "dangling symlink"])
def test_a_summary_path_that_cannot_be_a_file_is_refused_before_the_run(circle, tmp_path,
                                                                        make_bad):
    output = tmp_path / "out"
    output.mkdir()
    elsewhere = tmp_path / "elsewhere.json"
    if make_bad == "folder":
        (output / "summary.json").mkdir()
    else:
        (output / "summary.json").symlink_to(elsewhere)
    run = run_cli(["simulate", circle, "-o", output, "--no-plots", "--stop-time", "1"],
                  tmp_path)
    if make_bad == "folder":
        one_error_line(run, "summary.json")
        assert not (output / "results.csv").exists()
    else:   # the stale link is removed, never followed: nothing is written outside
        assert run.returncode == 0, run.text
        assert not elsewhere.exists() and not (output / "summary.json").is_symlink()


def test_validate_lists_every_problem_in_one_run_and_exits_1(circle, tmp_path):
    """A plant swapped in with other connector names: every mismatch at once, not one per run;
    a value out of range named with its set; a connection of a component to itself warned."""
    from support.robust import archive_members, replace_once, variant

    def edit(text):
        text = replace_once(text, '<ssd:Connector name="x" kind="output"><ssc:Real unit="m"/>',
                            '<ssd:Connector name="north" kind="output"><ssc:Real unit="m"/>')
        text = replace_once(text, 'startElement="vehicle" startConnector="x"',
                            'startElement="vehicle" startConnector="north"')
        text = replace_once(text, '<ssd:Connector name="y" kind="input"><ssc:Real unit="m"/>',
                            '<ssd:Connector name="y" kind="input"><ssc:Real unit="s"/>')
        return text.replace("</ssd:Connections>", '  <ssd:Connection startElement="guidance" '
                             'startConnector="psi_d" endElement="guidance" endConnector="psi"/>'
                             "\n    </ssd:Connections>")
    case1 = archive_members(circle)["resources/guidance_case1.ssv"].decode()
    broken = variant(circle, tmp_path / "swapped.ssp", edit=edit, files={
        "resources/guidance_case1.ssv": case1.replace(
            '<ssv:Integer value="0"/>', '<ssv:Integer value="9"/>')})
    run = run_cli(["validate", broken], tmp_path)
    assert run.returncode == 1, run.text
    problems = [line.strip() for line in run.stdout.splitlines()[1:]]
    expected = ['connector not found among the variables', "'north'",
                "warning: unit of connector guidance.y: SSD 's', FMU 'm': values pass "
                "unconverted",
                "parameter set case1: ", "above the FMU's max = 5",
                "input connected more than once", "connects guidance to itself"]
    for fragment in expected:
        assert any(fragment in line for line in problems), (fragment, run.stdout)
    assert sum("connector not found" in line for line in problems) == 1   # once, not per set


@pytest.mark.slow
@pytest.mark.parametrize("command", [["validate"], ["inspect"],
                                     ["simulate", "--stop-time", "1", "--no-plots"]])
@pytest.mark.parametrize("given", ["folder", "ssd"])
def test_a_projects_source_folder_stands_for_its_archive(built, project, tmp_path, command,
                                                         given):
    source = project.ssp_dir / "circle"
    if given == "ssd":   # the file a user just edited
        source = source / "SystemStructure.ssd"
    arguments = [command[0], source, *command[1:]]
    if command[0] == "simulate":
        arguments += ["-o", tmp_path / "out"]
    run = run_cli(arguments, tmp_path)
    assert run.returncode == 0, run.text
    assert "Traceback" not in run.text
    assert not (project.ssp_dir / "circle.partial").exists()
    if command[0] == "inspect":
        assert "Gauss-Seidel order: vehicle -> guidance -> autopilot" in run.stdout


def test_the_command_ends_when_its_work_is_done_even_if_an_fmu_left_a_thread(faulty_ssp,
                                                                              tmp_path):
    """An FMU that starts a thread which never ends (not a daemon; the faulty plant's mode 5)
    must not keep the command alive after its run: exit 0 within seconds, results complete."""
    started = time.monotonic()
    run = run_cli(["simulate", faulty_ssp, "--set", "plant.mode=5", "-o", "out", "--no-plots"],
                  tmp_path)
    assert run.returncode == 0, run.text
    assert time.monotonic() - started < 60
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["complete"]
    assert leftover_temporary_folders(tmp_path) == []


def test_what_a_killed_run_left_in_the_temporary_folder_is_removed_by_the_next(circle,
                                                                                tmp_path):
    """SIGKILL leaves the unpacked archive behind; the next run removes the folders of
    processes that no longer run, and keeps those of a live one."""
    import os
    import subprocess as sp
    dead = sp.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                  text=True).stdout.strip()
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    stale = scratch / f"orchestrator_ssp_{dead}_abc"
    live = scratch / f"orchestrator_ssp_{os.getpid()}_def"
    for folder in (stale, live):
        (folder / "resources").mkdir(parents=True)
        (folder / "resources" / "big.fmu").write_bytes(bytes(1024))
    run = run_cli(["simulate", circle, "-o", "out", "--no-plots", "--stop-time", "1"],
                  tmp_path)
    assert run.returncode == 0, run.text
    assert not stale.exists() and live.exists()


def with_second_guidance(circle, path, edit):
    """The circle with a component `guidance2` whose FMU is the circle's guidance.fmu with each
    member passed through `edit(name, data) -> data`."""
    from support.robust import archive_members, rewrite_fmu, variant
    second = rewrite_fmu(archive_members(circle)["resources/guidance.fmu"], edit)
    return variant(circle, path, edit=lambda text: text.replace(
        '      <ssd:Component name="autopilot"',
        '      <ssd:Component name="guidance2" source="resources/guidance2.fmu"/>\n'
        '      <ssd:Component name="autopilot"', 1),
        files={"resources/guidance2.fmu": second})


def guidance_start_value(fmu_path, name: str) -> float:
    from fmpy import read_model_description
    return float(next(v.start for v in read_model_description(str(fmu_path)).modelVariables
                      if v.name == name))


@pytest.mark.slow
@pytest.mark.parametrize("changed", [True, False])
def test_two_pythonfmu_fmus_sharing_a_module_name_each_run_their_own_code(
        built, circle, tmp_path, changed):
    """A second guidance FMU whose auh_guidance_model differs would silently run the first's
    code in pythonfmu's one interpreter: by default it runs in a process of its own (a note
    says so, in simulate and validate) and its outputs are its own; with --isolate none the pair
    is refused, naming both. The same FMU twice shares the process."""
    archive = with_second_guidance(circle, tmp_path / "two.ssp", lambda name, data: data.replace(
        b'outputs["U_d"] = self.U_ref', b'outputs["U_d"] = self.U_ref + 1.0')
        if changed and name == "resources/auh_guidance_model.py" else data)
    run = run_cli(["simulate", archive, "-o", "out", "--no-plots", "--stop-time", "1"],
                  tmp_path / "simulate")
    check = run_cli(["validate", archive], tmp_path / "validate")
    assert run.returncode == 0, run.text
    assert check.returncode == 0, check.text
    note = "component 'guidance2' runs in a process of its own"
    assert (note in run.stderr) == changed and (note in check.stdout) == changed
    from orchestrator.core.results import read_csv
    columns = read_csv(tmp_path / "simulate" / "out" / "results.csv")
    u_ref = guidance_start_value(built["fmus"]["guidance.fmu"], "U_ref")
    assert columns["guidance2.U_d"][-1] == u_ref + (1.0 if changed else 0.0)
    if changed:
        refused = run_cli(["simulate", archive, "-o", "out", "--no-plots", "--stop-time", "1",
                           "--isolate", "none"], tmp_path / "refused")
        one_error_line(refused, "'guidance' and 'guidance2'", "'auh_guidance_model' differs",
                       "--isolate none")


def test_pythonfmu_fmus_of_two_versions_run_apart_or_are_refused(circle, tmp_path):
    archive = with_second_guidance(circle, tmp_path / "two.ssp", lambda name, data: data.replace(
        b'generationTool="PythonFMU 0.7.0"', b'generationTool="PythonFMU 0.6.9"')
        if name == "modelDescription.xml" else data)
    run = run_cli(["simulate", archive, "-o", "out", "--no-plots", "--stop-time", "1"],
                  tmp_path / "apart")
    assert run.returncode == 0, run.text
    assert "component 'guidance2' runs in a process of its own" in run.stderr
    refused = run_cli(["simulate", archive, "-o", "out", "--no-plots", "--stop-time", "1",
                       "--isolate", "none"], tmp_path / "refused")
    one_error_line(refused, "pythonfmu FMUs of different versions cannot share a process",
                   "'vehicle' (PythonFMU 0.7.0)", "'guidance2' (PythonFMU 0.6.9)")


def assert_stopped_cleanly(run, case, code, *fragments):
    """Exit code, one error line, every finished row kept and parseable, the summary saying
    what happened, nothing left in the temporary folder."""
    one_error_line(run, *fragments, code=code)
    partial = case / "out" / "results.incomplete.csv"
    lines = partial.read_text().splitlines()
    assert len(lines) > 50 and not (case / "out" / "results.csv").exists()
    assert all(len(line.split(",")) == len(lines[0].split(",")) for line in lines)
    summary = json.loads((case / "out" / "summary.json").read_text())
    assert not summary["complete"] and all(f in summary["error"] for f in fragments)
    assert summary["simulated_time_s"] == pytest.approx(1.0, abs=0.011)   # fails after 1 s
    assert leftover_temporary_folders(case) == []


@pytest.mark.slow
@pytest.mark.parametrize("mode", [6, 7], ids=["sleeps", "busy-loops"])
def test_a_hung_fmu_is_stopped_by_the_step_timeout(faulty_ssp, tmp_path, mode):
    started = time.monotonic()
    run = run_cli(["simulate", faulty_ssp, "--set", f"plant.mode={mode}", "-o", "out",
                   "--no-plots", "--step-timeout", "2"], tmp_path)
    assert time.monotonic() - started < 60
    assert_stopped_cleanly(run, tmp_path, 3, "plant: fmi2DoStep at t = 1",
                           "did not return within the step timeout of 2 s")


@pytest.mark.slow
@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
def test_a_signal_stops_a_hung_fmu_within_seconds(faulty_ssp, tmp_path, signal_name):
    import signal
    started = time.monotonic()
    process = start(["simulate", faulty_ssp, "--set", "plant.mode=7", "-o", "out",
                     "--no-plots", "--step-timeout", "0"], tmp_path)
    try:   # a busy-looping FMU: never leave the process behind, whatever fails here
        while not (tmp_path / "out" / "results.incomplete.csv").exists():   # under way
            assert process.poll() is None and time.monotonic() - started < 120
            time.sleep(0.05)
        time.sleep(3.0)   # the 1 s of simulated time takes well under that: it hangs by now
        sent = time.monotonic()
        process.send_signal(getattr(signal, signal_name))
        run = finish(process, tmp_path, started, timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert time.monotonic() - sent < 15
    assert_stopped_cleanly(run, tmp_path, 130, f"interrupted by {signal_name}",
                           "plant was inside fmi2DoStep")


CRASHES = pytest.mark.parametrize("mode, how", [(8, "exit code 1"), (9, "killed by SIGSEGV"),
                                                (10, "killed by SIGKILL")],
                                   ids=["os._exit", "segfault", "kills-itself"])


@CRASHES
def test_a_crashing_fmu_is_reported_and_the_rows_kept(faulty_ssp, tmp_path, mode, how):
    """The master runs in a child process the command supervises: an FMU that takes that
    process down ends the run with exit 3 and a message naming the component, the call and the
    time; every row computed is kept and nothing is left in the temporary folder."""
    run = run_cli(["simulate", faulty_ssp, "--set", f"plant.mode={mode}", "-o", "out",
                   "--no-plots"], tmp_path)
    assert_stopped_cleanly(run, tmp_path, 3, "plant: fmi2DoStep at t = 1 s: the run's process "
                           f"ended ({how}): the FMU crashed")
    rows = (tmp_path / "out" / "results.incomplete.csv").read_text().splitlines()
    assert float(rows[-1].split(",")[0]) == 1.0   # every step up to the crash: none lost


@CRASHES
def test_a_crashing_isolated_fmu_is_reported_and_the_rows_kept(faulty_ssp, tmp_path, mode, how):
    """In a process of its own, an FMU that takes its process down ends the run with exit 3
    and a message naming the component, the call and the time; nothing computed is lost."""
    run = run_cli(["simulate", faulty_ssp, "--set", f"plant.mode={mode}", "-o", "out",
                   "--no-plots", "--isolate", "plant"], tmp_path)
    assert_stopped_cleanly(run, tmp_path, 3, "plant: at t = 1 s: fmi2DoStep: the FMU's process "
                           f"ended ({how})")
    rows = (tmp_path / "out" / "results.incomplete.csv").read_text().splitlines()
    assert float(rows[-1].split(",")[0]) == 1.0   # every step up to the crash: none lost


def orphaned_fmu_hosts() -> list[str]:
    """FMU host processes whose master is gone (re-parented to init, PID 1)."""
    import subprocess
    found = subprocess.run(["pgrep", "-f", "orchestrator.core.process.fmu_host"],
                           capture_output=True, text=True).stdout.split()
    orphans = []
    for pid in found:
        try:
            if Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1] == "1":
                orphans.append(pid)
        except (OSError, IndexError):
            pass   # it ended meanwhile
    return orphans


@pytest.mark.slow
@pytest.mark.parametrize("mode", [6, 5], ids=["hangs", "leaves-a-thread"])
def test_an_isolated_fmu_that_hangs_or_leaves_a_thread_leaves_no_process(
        faulty_ssp, tmp_path, mode):
    """The child of a hung FMU ends with the master (the step timeout ends the master), and
    one whose FMU left a thread running ends when the run does: no process outlives the run."""
    run = run_cli(["simulate", faulty_ssp, "--set", f"plant.mode={mode}", "-o", "out",
                   "--no-plots", "--isolate", "all", "--step-timeout", "2"], tmp_path)
    assert run.returncode == (3 if mode == 6 else 0), run.text
    deadline = time.monotonic() + 10
    while orphaned_fmu_hosts() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert orphaned_fmu_hosts() == []
    assert leftover_temporary_folders(tmp_path) == []


@pytest.mark.parametrize("where", ["supervised", "in-process"])
def test_an_fmu_that_changes_the_working_folder_does_not_move_the_results(
        faulty_ssp, tmp_path, where):
    """Mode 11 calls os.chdir("/") after 1 s: a relative -o still means the folder the command
    was started in, and the run completes there."""
    extra = ["--in-process"] if where == "in-process" else []
    run = run_cli(["simulate", faulty_ssp, "--set", "plant.mode=11", "-o", "out", "--no-plots",
                   "--stop-time", "2", *extra], tmp_path)
    assert run.returncode == 0, run.text
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"] and summary["simulated_time_s"] == 2.0
    assert (tmp_path / "out" / "results.csv").exists()
    assert not Path("/out").exists()
