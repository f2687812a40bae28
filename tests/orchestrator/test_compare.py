"""`orchestrator compare`: the laws side by side on one system, each run as `simulate` runs it."""
import json
from pathlib import Path
import math
import subprocess
import sys

import pytest

from orchestrator import api

LINE = "guidance.path=line(0, 0, 1000, 0)"           # northwards from the start point
CROSS_CURRENT = ["vehicle.current_speed=0.2", f"vehicle.current_direction={math.pi / 2}"]
# case 1 sets no sigma_ilos: the FMU's default 0.2 m/s is unstable on the one-body plant at
# Delta = 2 m (+0.012 1/s, docs/stability-and-gains.md "Recommended gains"); 0.05 decays at
# 0.027 1/s there
ILOS_SIGMA = "guidance.sigma_ilos=0.05"
# LOS's slowest mode on the default plant decays at 0.039 1/s (loop_matrix, 26 s): measured
# after 200 s it is within e^-7.7 = 5e-4 of its steady state; 300 s in all
STOP_S, SETTLING_S = 300, 200


def compare(*arguments):
    return subprocess.run([sys.executable, "-m", "orchestrator", "compare", *arguments],
                          capture_output=True, text=True, timeout=600)


def los_offset_in_a_cross_current(lookahead, speed_over_ground, current):
    """LOS on a straight path in a current V_c across it, steady state: the course is along
    the path, so the hull points into the current with U_r sin(psi - alpha) = -V_c; the disk
    has no side force when going straight, so its water velocity lies along the hull. The
    autopilot holds the surge speed over ground u = U_r + V_c sin(psi - alpha) = U_d, hence
    U_r^2 - U_d U_r - V_c^2 = 0, and eq. (30), psi - alpha = atan(-y_e/Delta), gives
    y_e = -Delta tan(psi - alpha)."""
    water_speed = (speed_over_ground + math.sqrt(speed_over_ground ** 2 + 4 * current ** 2)) / 2
    crab = math.asin(-current / water_speed)
    return -lookahead * math.tan(crab)


@pytest.fixture(scope="module")
def cross_current(built, tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare")
    arguments = [str(built["ssp"]["circle"]), "-p", "case1", "--laws", "los,ilos",
                 "--stop-time", str(STOP_S), "--settling-time", str(SETTLING_S), "-o",
                 str(folder)]
    for override in (LINE, *CROSS_CURRENT, ILOS_SIGMA):
        arguments += ["--set", override]
    run = compare(*arguments)
    assert run.returncode == 0, run.stderr
    return folder, run, json.loads((folder / "compare.json").read_text())


@pytest.mark.slow
def test_los_keeps_the_analytic_offset_and_ilos_removes_it(cross_current):
    _folder, _run, report = cross_current
    los = report["laws"]["los"]["summary"]
    ilos = report["laws"]["ilos"]["summary"]
    expected = los_offset_in_a_cross_current(2.0, 0.5, 0.2)      # case 1: Delta = 2, U_d = 0.5
    assert expected == pytest.approx(0.749, abs=1e-3)
    assert los["mae_y_e_settled_m"] == pytest.approx(expected, rel=0.01)
    assert los["max_abs_y_e_settled_m"] == pytest.approx(expected, rel=0.01)  # it is steady
    assert ilos["mae_y_e_settled_m"] < 0.05 * expected


@pytest.mark.slow
def test_each_law_is_the_run_simulate_makes(cross_current, built, tmp_path):
    folder, run, report = cross_current
    direct = api.simulate(built["ssp"]["circle"], "case1", stop_time=STOP_S,
                          overrides=[LINE, *CROSS_CURRENT, ILOS_SIGMA, "guidance.law=2"],
                          output_dir=tmp_path, make_plots=False, settling_time=SETTLING_S,
                          log=lambda _m: None)
    ilos = report["laws"]["ilos"]["summary"]
    for key in ("mae_x_e_m", "mae_y_e_m", "mae_y_e_settled_m", "mean_abs_tau_N_Nm"):
        assert ilos[key] == direct.summary[key]
    assert (folder / "ilos" / "results.csv").read_text() == (tmp_path / "results.csv").read_text()
    # the table, the Markdown and the figures
    assert "LOS" in run.stdout and "ILOS" in run.stdout and "compare.md" in run.stdout
    text = (folder / "compare.md").read_text()
    assert "| ILOS | yes |" in text and "vehicle.current_speed=0.2" in text
    for figure in ("compare_trajectories.png", "compare_errors.png", "compare_control.png"):
        assert (folder / figure).stat().st_size > 10_000 and f"({figure})" in text
    page = (folder / "compare.html").read_text()   # the same table, interactive charts
    assert "<td>ILOS</td><td>yes</td>" in page and "<script src" not in page
    assert '"name":"ILOS"' in page and "<h2>Cross-track error</h2>" in page


@pytest.mark.parametrize("arguments, fragments", [
    (["--laws", "los,foo"], ["--laws", "unknown guidance law(s) foo", "'los,foo'"]),
    (["--laws", "los,los"], ["--laws", "named twice"]),
    (["--set", "guidance.law=1"], ["--set", "use --laws", "guidance.law=1"]),
    (["--set", "guidance.nosuch=1"], ["guidance.nosuch"]),
    (["--stop-time", "-3"], ["stop_time", "(value: -3.0)"]),
    (["--workers", "0"], ["--workers", "(value: 0)"]),
])
def test_bad_input_is_refused_before_any_run(built, tmp_path, arguments, fragments):
    run = compare(str(built["ssp"]["circle"]), "-o", str(tmp_path / "out"), *arguments)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    for fragment in fragments:
        assert fragment in run.stderr, (fragment, run.stderr)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.slow
def test_ctrl_c_stops_every_run_cleanly_and_keeps_what_they_computed(built, tmp_path):
    """Ctrl-C in a terminal signals the whole process group: the master's process and its
    workers. Each running law stops between two steps (no Fatal inside an FMU), the laws not
    started are cancelled, and the comparison is written with what there is."""
    import os
    import signal
    import time

    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", "compare", str(built["ssp"]["circle"]),
         "--laws", "los,alos,ilos,elos,ielos", "-o", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    started, running = time.monotonic(), set()
    while len(running) < 2:   # both workers' laws under way (whichever they are: a worker
        assert process.poll() is None and time.monotonic() - started < 120   # may start late)
        running = {partial.parent.name for partial in tmp_path.glob("*/results.incomplete.csv")
                   if partial.stat().st_size > 100_000}
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "Fatal" not in stderr
    assert "interrupted:" in stderr and "interrupted by SIGINT" in stderr
    report = json.loads((tmp_path / "compare.json").read_text())
    for law in running:   # each stopped between two steps, its rows kept under their name
        assert "interrupted by SIGINT" in report["laws"][law]["error"], law
        assert 0 < report["laws"][law]["summary"]["simulated_time_s"] < 150
        assert (tmp_path / law / "results.incomplete.csv").exists()
    assert "LOS" in stdout   # the table of what there is


@pytest.mark.slow
@pytest.mark.parametrize("delay_s", [0.0, 0.15, 0.4, 0.8, 1.5])
def test_ctrl_c_at_any_moment_of_the_workers_life_shows_no_traceback(built, tmp_path, delay_s):
    """Ctrl-C while the workers are still starting (spawning, importing, waiting for work),
    not only while they run: every worker blocks the signal until its stop request is in
    place, so none raises KeyboardInterrupt where nothing handles it."""
    import os
    import signal
    import time

    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", "compare", str(built["ssp"]["circle"]),
         "--laws", "los,alos,ilos", "--workers", "2", "-o", str(tmp_path),
         "--stop-time", "20"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    started = time.monotonic()
    while process.poll() is None and time.monotonic() - started < 60:   # workers spawned
        # by any thread of the master (the Dask cluster's own thread starts the workers)
        children = " ".join(path.read_text() for path in
                            Path(f"/proc/{process.pid}/task").glob("*/children"))
        if len(children.split()) >= 2:
            break
        time.sleep(0.01)
    assert process.poll() is None, "the comparison ended before its workers were seen"
    time.sleep(delay_s)
    os.killpg(process.pid, signal.SIGINT)
    _stdout, stderr = process.communicate(timeout=120)
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert process.returncode in (130, 0), stderr   # 0: every run ended before the signal
    if process.returncode == 130:
        assert "interrupted" in stderr


def test_the_laws_and_their_codes_come_from_the_guidance_fmus_description(built):
    """The codes of guidance.fmu's `law` parameter (fmus/guidance/README.md): the numbers in
    brackets of its description ("eq. 31, Fossen 2015") are not codes."""
    from orchestrator.studies.guidance_laws import law_codes
    assert law_codes(built["fmus"]["guidance.fmu"]) == {
        "los": 0, "alos": 1, "ilos": 2, "elos": 3, "ielos": 4, "colos": 5}


def test_a_law_description_without_codes_is_refused_naming_file_element_and_value(
        built, tmp_path):
    import zipfile

    from orchestrator.core.errors import OrchestratorError
    from orchestrator.studies.guidance_laws import law_codes
    folder = tmp_path / "guidance"          # an extracted FMU, its description without codes
    with zipfile.ZipFile(built["fmus"]["guidance.fmu"]) as fmu:
        fmu.extractall(folder)
    description = folder / "modelDescription.xml"
    text = description.read_text()
    start = text.index('description="Guidance law:')
    end = text.index('"', start + len('description="'))
    description.write_text(text[:start] + 'description="Guidance law"' + text[end + 1:])
    with pytest.raises(OrchestratorError) as error:
        law_codes(folder)
    message = str(error.value)
    assert str(folder) in message and "ScalarVariable 'law'" in message
    assert "(value: 'Guidance law')" in message


@pytest.mark.parametrize("status, error, exit_code", [
    ("failed", "its worker process died while running it", 3),
    ("interrupted", "cancelled before it started", 130)])
def test_a_law_that_never_reported_is_failed_or_interrupted(status, error, exit_code):
    """The campaign's own row for a law whose task returned nothing (its worker process died,
    or Ctrl-C cancelled it): only the second is an interruption."""
    from orchestrator.core import campaign
    from orchestrator.studies import compare as compare_module
    guidance = compare_module.Guidance("guidance", {"los": 0})
    plan = compare_module.law_plan(Path("circle.ssp"), ["los"], guidance, Path("out"),
                                   parameter_set=None, overrides=(), stop_time=None,
                                   step_size=None, algorithm="gauss-seidel",
                                   settling_time=50.0, plots=False)
    outcomes = compare_module.outcomes_of([{"key": "k", "status": status, "error": error}],
                                          plan)
    assert outcomes["los"]["exit_code"] == exit_code and outcomes["los"]["error"] == error
    assert outcomes["los"]["folder"] == str(Path("out") / "los")
    assert plan[0].settings["overrides"] == ["guidance.law=0"]
    assert isinstance(plan[0], campaign.PlannedRun)
