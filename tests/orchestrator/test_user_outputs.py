"""What a user of the results sees: what is recorded (interval, variables, the SSD's default),
the units in the header, a summary.json that reruns the run, a folder that never mixes two
runs, results in memory from Python, the plots' artists and the HTML report."""
import hashlib
import json
import shlex
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import orchestrator
from orchestrator.core import results

from support.cli import run_cli

QUIET = {"log": lambda _message: None}


def test_output_interval_and_variables_select_rows_and_columns(built, tmp_path):
    circle = built["ssp"]["circle"]
    run = run_cli("simulate", circle, "-o", tmp_path / "some", "--no-plots", "--stop-time",
                  "3", "--output-interval", "0.5", "--output-variables", "vehicle.?",
                  "guidance.y_e")
    assert run.returncode == 0, run.stderr
    lines = (tmp_path / "some" / "results.csv").read_text().splitlines()
    assert lines[0] == ("time [s],vehicle.x [m],vehicle.y [m],vehicle.z [m],vehicle.u [m/s],"
                        "vehicle.v [m/s],vehicle.w [m/s],vehicle.r [rad/s],vehicle.U [m/s],"
                        "guidance.y_e [m]")
    some = results.read_csv(tmp_path / "some" / "results.csv")
    assert some["time"].tolist() == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    # the same numbers as a run that records everything, at those times
    every = orchestrator.simulate(circle, stop_time=3, **QUIET)
    picked = np.isin(every.time, some["time"])
    for name in some:
        assert np.array_equal(every[name][picked], some[name]), name
    summary = json.loads((tmp_path / "some" / "summary.json").read_text())
    assert summary["output_interval_s"] == 0.5
    assert summary["output_variables"] == ["vehicle.?", "guidance.y_e"]


@pytest.mark.parametrize("options, fragment", [
    (["--output-interval", "0.015"], "--output-interval: output interval: the output "
     "interval must be a whole number of communication steps (step size 0.01 s) "
     "(value: 0.015)"),
    (["--output-interval", "0"], "must be a finite number > 0"),
    (["--output-variables", "guidance.y_ee"], "--output-variables: output variable: matches "
     "no output or connected input of the system (did you mean 'guidance.y_e'?)"),
])
def test_a_bad_output_option_is_refused(built, tmp_path, options, fragment):
    run = run_cli("simulate", built["ssp"]["circle"], "-o", tmp_path, "--no-plots",
                  "--stop-time", "1", *options)
    assert run.returncode == 2, run.stderr
    assert fragment in run.stderr and "Traceback" not in run.stderr
    assert not (tmp_path / "results.csv").exists()


OUTPUT_ANNOTATION = (
    '<ssd:Annotations><ssc:Annotation type="orchestrator.output">'
    '<out:Output xmlns:out="urn:orchestrator:output" interval="0.25" '
    'variables="vehicle.x guidance.*_e"/></ssc:Annotation>')


def with_output_annotation(archive: Path, destination: Path) -> Path:
    """A copy of `archive` whose SSD's DefaultExperiment carries an output annotation."""
    with zipfile.ZipFile(archive) as source, zipfile.ZipFile(destination, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "SystemStructure.ssd":
                text = data.decode()
                assert "<ssd:Annotations>" in text.split("<ssd:DefaultExperiment")[1]
                head, tail = text.split("<ssd:DefaultExperiment", 1)
                tail = tail.replace("<ssd:Annotations>", OUTPUT_ANNOTATION, 1)
                data = (head + "<ssd:DefaultExperiment" + tail).encode()
            target.writestr(item, data)
    return destination


def test_the_ssd_can_carry_the_default_recording_and_options_override_it(built, tmp_path):
    archive = with_output_annotation(built["ssp"]["circle"], tmp_path / "annotated.ssp")
    run = orchestrator.simulate(archive, stop_time=1, **QUIET)
    assert list(run.columns) == ["time", "vehicle.x", "guidance.x_e", "guidance.y_e"]
    assert run.time.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert orchestrator.inspect(archive, **QUIET)["default_experiment"]["output_interval"] \
        == 0.25
    shown = run_cli("inspect", archive)
    assert "Default recording: every 0.25 s, vehicle.x guidance.*_e" in shown.stdout
    given = orchestrator.simulate(archive, stop_time=1, output_interval=0.5,
                                  output_variables=["vehicle.y"], **QUIET)
    assert list(given.columns) == ["time", "vehicle.y"] and len(given.time) == 3


def test_units_reach_every_reader(built, tmp_path):
    run = orchestrator.simulate(built["ssp"]["circle"], stop_time=0.5, output_dir=tmp_path,
                                make_plots=False, **QUIET)
    units = results.read_units(tmp_path / "results.csv")
    assert units["vehicle.psi"] == "rad" and units["autopilot.tau_N"] == "N.m"
    assert units["time"] == "s" and units["guidance.w_path"] is None
    assert run.units == units                       # what the run returns says the same
    assert "vehicle.psi" in results.read_csv(tmp_path / "results.csv")   # bare names
    pandas = pytest.importorskip("pandas")
    frame = pandas.read_csv(tmp_path / "results.csv")   # a plain CSV to pandas
    assert "vehicle.psi [rad]" in frame.columns and frame["time [s]"].iloc[-1] == 0.5


def test_the_summary_says_what_was_run_and_its_command_reruns_it(built, tmp_path):
    circle = built["ssp"]["circle"]
    run = run_cli("simulate", circle, "-o", tmp_path / "first", "--no-plots", "--stop-time",
                  "2", "--set", "guidance.Delta=3", "--output-interval", "0.1")
    assert run.returncode == 0, run.stderr
    summary = json.loads((tmp_path / "first" / "summary.json").read_text())
    assert summary["parameter_set"] is None       # none asked for; what was applied:
    applied = {(s["component"], s["name"]) for s in summary["parameter_sets_applied"]}
    assert ("guidance", "colos") in applied and ("vehicle", "colos") in applied
    assert summary["overrides"] == ["guidance.Delta=3"]
    assert summary["parameters_in_effect"]["guidance"]["Delta"] == 3.0
    # the default set's value (ssp/circle/resources/guidance_colos.ssv), not the FMU's start
    # value (0.005)
    assert summary["parameters_in_effect"]["guidance"]["l_alos"] == 0.01
    values = [v for v in summary["parameter_values"] if v["name"] == "guidance.Delta"]
    assert values[-1] == {"name": "guidance.Delta", "value": "3", "origin": "--set"}
    assert summary["archive_sha256"] == hashlib.sha256(Path(circle).read_bytes()).hexdigest()
    guidance = summary["fmus"]["guidance"]
    assert guidance["guid"].startswith("{") and guidance["generation_tool"]
    assert set(summary["versions"]) == {"orchestrator", "fmpy", "pythonfmu", "python"}
    assert summary["versions"]["orchestrator"] == orchestrator.__version__
    # the command it records makes the same results, bit for bit
    words = shlex.split(summary["command"])
    assert words[:2] == ["orchestrator", "simulate"]
    again = run_cli(*words[1:], "-o", tmp_path / "again", "--no-plots")
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again" / "results.csv").read_bytes() == \
        (tmp_path / "first" / "results.csv").read_bytes()


def test_a_folder_never_holds_the_files_of_two_runs(built, tmp_path):
    circle = built["ssp"]["circle"]
    first = orchestrator.simulate(circle, stop_time=2, output_dir=tmp_path, **QUIET)
    assert (tmp_path / "trajectory.png").exists() and (tmp_path / "report.html").exists()
    assert len(first.summary["plots"]) == 5
    orchestrator.simulate(circle, stop_time=2, output_dir=tmp_path, make_plots=False,
                          **QUIET)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".orchestrator.lock", "results.csv",
                                                           "summary.json"]


def test_a_run_from_python_stays_in_memory(built, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = orchestrator.simulate(built["ssp"]["circle"], stop_time=1,
                                overrides={"guidance.Delta": 3.0, "guidance.law": 2}, **QUIET)
    assert list(tmp_path.iterdir()) == []               # nothing written
    assert run.folder is None and run.csv_path is None
    assert isinstance(run.data, np.ndarray) and run.data.dtype.names[:2] == ("time",
                                                                           "vehicle.x")
    assert np.array_equal(run.data["guidance.y_e"], run["guidance.y_e"])
    assert run.summary["overrides"] == ["guidance.Delta=3.0", "guidance.law=2"]
    as_texts = orchestrator.simulate(built["ssp"]["circle"], stop_time=1,
                                     overrides=["guidance.Delta=3", "guidance.law=2"], **QUIET)
    assert np.array_equal(as_texts["vehicle.y"], run["vehicle.y"])
    pandas = pytest.importorskip("pandas")
    frame = run.dataframe()
    assert isinstance(frame, pandas.DataFrame) and frame.attrs["units"]["vehicle.x"] == "m"
    assert frame["vehicle.x"].iloc[-1] == run["vehicle.x"][-1]


@pytest.fixture(scope="module")
def circle_run(built):
    """60 s of the circle with the horizontal thrust limit lowered to 150 N."""
    return orchestrator.simulate(built["ssp"]["circle"], stop_time=60,
                                 overrides={"autopilot.T_max_h": 150.0}, **QUIET)


def test_the_trajectory_shows_heading_time_start_and_end(circle_run):
    from orchestrator.studies import plots
    fig, ax = plots.plt.subplots()
    assert plots.plot_trajectory(circle_run, ax)
    outlines = [p for p in ax.patches if p.get_gid() == "heading-mark"]
    assert len(outlines) == 5                      # every 10 s of 60 s, ends excluded
    assert [t.get_text() for t in ax.texts] == ["10 s", "20 s", "30 s", "40 s", "50 s"]
    labels = ax.get_legend_handles_labels()[1]
    assert "start" in labels and "end" in labels
    end = next(line for line in ax.lines if line.get_label() == "end")
    assert end.get_xdata()[0] == circle_run["vehicle.y"][-1]
    # the outline at 10 s points along the heading psi (from north, clockwise)
    i = int(np.searchsorted(circle_run.time, 10.0))
    corners = outlines[0].get_xy()
    nose = corners[0]
    psi = circle_run["vehicle.psi"][i]
    direction = np.array([np.sin(psi), np.cos(psi)])   # (east, north)
    offset = nose - [circle_run["vehicle.y"][i], circle_run["vehicle.x"][i]]
    assert np.allclose(offset / np.linalg.norm(offset), direction)
    plots.plt.close(fig)


def test_the_thrust_plot_has_the_runs_limits_and_no_zero_lines(circle_run):
    from orchestrator.studies import plots
    fig, axes = plots.plt.subplots(2, 1)
    limits = plots.thrust_limits(circle_run.summary)
    assert limits["thrust_1"] == 150.0 and limits["thrust_3"] == 200.0  # T_max_h, T_max_v
    assert plots.plot_control(circle_run, axes, thrust_limits=limits)
    drawn = [line.get_label() for line in axes[1].lines if line.get_gid() != "thrust-limit"]
    assert drawn == ["thrust_1", "thrust_2"]      # the vertical ones are zero on the circle
    assert "thrust_3" in axes[1].get_title()
    levels = sorted(line.get_ydata()[0] for line in axes[1].lines
                    if line.get_gid() == "thrust-limit")
    assert levels == [-200.0, -150.0, 150.0, 200.0]
    assert np.max(np.abs(circle_run["autopilot.thrust_1"])) <= 150.0 + 1e-9
    plots.plt.close(fig)


def test_the_tracking_plot_shows_each_signal_against_its_demand(circle_run):
    from orchestrator.studies import plots
    fig, axes = plots.plt.subplots(4, 1)
    assert plots.plot_tracking(circle_run, axes)
    assert [len(ax.lines) for ax in axes] == [2, 2, 2, 1]
    heading, demand = axes[0].lines
    # psi_d on psi's branch: the same angle modulo 360 deg, never more than 180 deg apart
    gap = demand.get_ydata() - heading.get_ydata()
    assert np.all(np.abs(gap) <= 180.0)
    wrapped = np.degrees(np.angle(np.exp(1j * circle_run["guidance.psi_d"])))
    assert np.allclose(np.mod(demand.get_ydata() - wrapped + 180, 360) - 180, 0, atol=1e-9)
    assert np.allclose(axes[3].lines[0].get_ydata(), np.degrees(circle_run["vehicle.r"]))
    plots.plt.close(fig)


def test_overlay_draws_any_list_of_runs(built, circle_run):
    from orchestrator.studies import plots
    runs = [orchestrator.simulate(built["ssp"]["circle"], stop_time=5,
                                  overrides={"guidance.Delta": delta}, **QUIET)
            for delta in (1.5, 3.0)] + [circle_run]
    fig = plots.overlay(runs)
    track, cross = fig.axes
    labels = [line.get_label() for line in cross.lines if not line.get_label().startswith("_")]
    assert labels == ["guidance.Delta=1.5", "guidance.Delta=3.0", "autopilot.T_max_h=150.0"]
    assert [line.get_label() for line in track.lines if not line.get_label().startswith("_")] \
        == ["path", *labels]
    plots.plt.close(fig)


@pytest.mark.slow
def test_the_html_report_is_self_contained(built, tmp_path):
    """The page holds plotly.js and the run's charts; nothing is fetched (a script or style
    sheet of its own by address). Drawn in a browser: test_report_in_browser.py."""
    run = run_cli("simulate", built["ssp"]["circle"], "-o", tmp_path, "--stop-time", "20")
    assert run.returncode == 0, run.stderr
    assert f"report:  {tmp_path / 'report.html'}" in run.stdout
    page = (tmp_path / "report.html").read_text()
    assert "<script src" not in page and "<link" not in page   # nothing to fetch
    assert "plotly.js v" in page and "Plotly.newPlot(" in page
    assert "Run again with: <code>orchestrator simulate" in page
    for title in ("Trajectory (NED seen from above)", "Heading", "Speed", "Propeller thrusts"):
        assert f"<h2>{title}</h2>" in page, title
    # --no-report: the plots without the page (the previous run's page is gone too)
    again = run_cli("simulate", built["ssp"]["circle"], "-o", tmp_path, "--stop-time", "2",
                    "--no-report")
    assert again.returncode == 0 and "report:" not in again.stdout
    assert (tmp_path / "trajectory.png").exists() and not (tmp_path / "report.html").exists()


def test_the_progress_bar_shows_elapsed_eta_and_simulated_time():
    import io
    from orchestrator.core.progress import StepProgress

    class Terminal(io.StringIO):
        def isatty(self):
            return True
    terminal = Terminal()
    progress = StepProgress(terminal)
    if not progress.enabled:   # CI set: the bar is off by design
        pytest.skip("CI is set")
    for step in range(1, 501):
        progress(step, 500, 0.01 * step)
    shown = terminal.getvalue().rsplit("\r", 1)[-1]
    assert "500/500 steps" in shown and "elapsed" in shown and "left" in shown
    assert "t = 5.00 s" in shown
    piped = StepProgress(io.StringIO())
    piped(1, 2, 0.5)
    assert not piped.enabled


def test_help_gives_examples_and_explains_inspect_and_validate():
    top = run_cli("--help")
    assert top.returncode == 0 and "examples:\n  orchestrator simulate ssp/circle.ssp" in top.stdout
    inspect = run_cli("inspect", "--help")
    assert "--set" in inspect.stdout and "orchestrator inspect build/fmus/guidance.fmu" \
        in inspect.stdout
    validate = run_cli("validate", "--help")
    assert "fmpy's validation" in validate.stdout and "exit code 1" in validate.stdout


def test_bash_completion_completes_commands_and_options():
    script = run_cli("completion")
    assert script.returncode == 0
    if shutil.which("bash") is None:
        pytest.skip("no bash")
    probe = ('_orchestrator; echo "${COMPREPLY[@]}"')
    def complete(*words):
        line = " ".join(words)
        run = subprocess.run(["bash", "-c", f"{script.stdout}\nCOMP_WORDS=({line}); "
                              f"COMP_CWORD={len(words) - 1}; {probe}"],
                             capture_output=True, text=True, timeout=30)
        return run.stdout.split()
    assert complete("orchestrator", "si") == ["simulate"]
    assert complete("orchestrator", "simulate", "--output-v") == ["--output-variables"]
    assert complete("orchestrator", "inspect", "--j") == ["--json"]


def test_inspect_lists_what_set_can_set_with_default_unit_and_range(built):
    shown = run_cli("inspect", built["ssp"]["circle"])
    assert shown.returncode == 0, shown.stderr
    section = shown.stdout.split("Parameters (--set COMPONENT.NAME=VALUE):")[1]
    delta = next(line for line in section.splitlines() if line.split()[:1] == ["Delta"])
    assert "Real" in delta and "= 5.0" in delta and "[m]" in delta and "in [0.0, ]" in delta
    assert any(line.split()[:1] == ["current_speed"] for line in section.splitlines())
    assert any(line.split()[:1] == ["path"] for line in section.splitlines())


@pytest.mark.parametrize("fmu", ["guidance.fmu", "vehicle.fmu", "vehicle_c.fmu"])
def test_fmus_carry_their_readme_as_index_html_and_stay_valid(built, fmu):
    from fmpy.validation import validate_fmu
    path = built["fmus"][fmu]
    with zipfile.ZipFile(path) as archive:
        page = archive.read("documentation/index.html").decode()
        readme = archive.read("documentation/README.md").decode()
    first_heading = readme.splitlines()[0].lstrip("# ").strip()
    assert page.startswith("<!DOCTYPE html>") and f"<h1>{first_heading}</h1>" in page
    lines = [line.strip() for line in readme.splitlines()]
    tables = sum(line.startswith("|---") or line.startswith("| ---") for line in lines)
    fences = sum(line.startswith("```") for line in lines)
    assert page.count("<table>") == tables and page.count("<pre><code") == fences // 2
    assert page.count("<h2>") == sum(line.startswith("## ") for line in lines)
    assert validate_fmu(str(path)) == []


def test_markdown_conversion_of_the_parts_the_readmes_use():
    from orchestrator.builder.markdown import to_html
    page = to_html("# T <1>\n\ntext with `a_b` and **bold** and [link](x.md)\n"
                   "continued\n\n| a | b |\n|---|---|\n| 1 | x\\|y |\n\n- one\n- two\n  more\n\n"
                   "1. first\n2. second\n\n```python\nif a < b:\n```\n", "t")
    assert "<h1>T &lt;1&gt;</h1>" in page
    assert ("<p>text with <code>a_b</code> and <strong>bold</strong> and "
            '<a href="x.md">link</a> continued</p>') in page
    assert "<thead><tr><th>a</th><th>b</th></tr></thead>" in page
    assert "<tr><td>1</td><td>x|y</td></tr>" in page
    assert "<ul>\n<li>one</li>\n<li>two more</li>\n</ul>" in page
    assert "<ol>\n<li>first</li>\n<li>second</li>\n</ol>" in page
    assert '<pre><code class="language-python">if a &lt; b:</code></pre>' in page


def test_every_file_a_run_writes_is_removed_before_the_next():
    from orchestrator.studies import plots, run
    assert {spec.filename for spec in plots.PLOTS} | {"report.html"} == set(run.RUN_FILES)
