"""The Reference FMUs through the command: a bare FMU run with its default experiment, an FMU's
stop reported as an early end, every type written to results.csv, unrunnable FMUs refused
with the reason, and an internal error's exit code."""
import csv
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from support.reference_fmus import fmu, needs_reference_fmus

pytestmark = needs_reference_fmus
fmpy = pytest.importorskip("fmpy")

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="{name}"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssd:System name="{name}">
    <ssd:Elements>
      <ssd:Component name="{name}" source="resources/{name}.fmu"
                     type="application/x-fmu-sharedlibrary"/>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:FixedStepAlgorithm xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"
                                baseStepSize="{step}"/>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def one_component_ssp(folder: Path, path: Path, stop: float, step: float) -> Path:
    archive = folder / f"{path.stem}.ssp"
    with zipfile.ZipFile(archive, "w") as ssp:
        ssp.writestr("SystemStructure.ssd", SSD.format(name=path.stem, stop=stop, step=step))
        ssp.write(path, f"resources/{path.stem}.fmu")
    return archive


def orchestrator(*arguments) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *map(str, arguments)],
                          capture_output=True, text=True, timeout=300,
                          env=os.environ | {"PYTHONUTF8": "1"})


def read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], rows[1:]


@pytest.mark.parametrize("version", (2, 3))
def test_a_bare_fmu_runs_with_its_default_experiment_as_fmpy(version, tmp_path):
    done = orchestrator("simulate", fmu(version, "VanDerPol"), "--no-plots", "-o", tmp_path)
    assert done.returncode == 0, done.stderr
    header, rows = read_rows(tmp_path / "results.csv")
    # its default experiment: 0 .. 20 s at 10 ms, each step recorded (fmpy's own default
    # records every other step: it keeps a run under 1000 rows)
    expected = fmpy.simulate_fmu(str(fmu(version, "VanDerPol")), step_size=0.01,
                                 output_interval=0.01)
    assert header == ["time [s]", "VanDerPol.x0", "VanDerPol.x1"]
    ours = np.array(rows, dtype=float)
    assert ours[-1, 0] == 20.0 and len(ours) == len(expected)
    assert ours[:, 1].tolist() == expected["x0"].tolist()
    assert ours[:, 2].tolist() == expected["x1"].tolist()


@pytest.mark.parametrize("version", (2, 3))
def test_inspect_and_validate_take_a_bare_fmu(version):
    shown = orchestrator("inspect", fmu(version, "BouncingBall"))
    assert shown.returncode == 0, shown.stderr
    assert "BouncingBall" in shown.stdout
    checked = orchestrator("validate", fmu(version, "BouncingBall"))
    assert checked.returncode == 0, checked.stdout + checked.stderr


@pytest.mark.parametrize("version", (2, 3))
def test_stair_ends_early_normally_with_a_note(version, tmp_path):
    archive = one_component_ssp(tmp_path, fmu(version, "Stair"), 10, 0.2)
    done = orchestrator("simulate", archive, "--no-plots", "-o", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert "note: component 'Stair' asked to end the run at t = 9 s" in done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"] is True
    assert summary["ended_early"]["component"] == "Stair"
    assert summary["ended_early"]["time_s"] == 9.0
    _, rows = read_rows(tmp_path / "out" / "results.csv")
    assert rows[-1] == ["9.0", "10"]


def test_every_fmi3_type_is_written_to_results_csv(tmp_path):
    archive = one_component_ssp(tmp_path, fmu(3, "Feedthrough"), 1, 0.5)
    done = orchestrator("simulate", archive, "--no-plots", "-o", tmp_path / "out",
                        "--set", 'Feedthrough.String_input=a, "b"',
                        "--set", "Feedthrough.Binary_input=00ff",
                        "--set", "Feedthrough.UInt64_input=18446744073709551615",
                        "--set", "Feedthrough.Boolean_input=true",
                        "--set", "Feedthrough.Enumeration_input=Option 2",
                        "--output-variables", "Feedthrough.*_output")
    assert done.returncode == 0, done.stderr
    header, rows = read_rows(tmp_path / "out" / "results.csv")
    last = dict(zip(header, rows[-1]))
    assert last["Feedthrough.String_output"] == 'a, "b"'   # quoted as csv writes it
    assert last["Feedthrough.Binary_output"] == "00ff"
    assert last["Feedthrough.UInt64_output"] == "18446744073709551615"
    assert last["Feedthrough.Boolean_output"] == "1"
    assert last["Feedthrough.Enumeration_output"] == "2"
    assert last["Feedthrough.Int8_output"] == "0"
    assert len(header) == 1 + 16   # time and every output


def test_output_variables_selects_a_string_output(tmp_path):
    archive = one_component_ssp(tmp_path, fmu(2, "Feedthrough"), 1, 0.5)
    done = orchestrator("simulate", archive, "--no-plots", "-o", tmp_path / "out",
                        "--output-variables", "Feedthrough.String_output")
    assert done.returncode == 0, done.stderr
    header, rows = read_rows(tmp_path / "out" / "results.csv")
    assert header == ["time [s]", "Feedthrough.String_output"]
    assert rows[0][1] == "Set me!"


@pytest.mark.parametrize("setting,problem", [
    ("Feedthrough.Int8_input=300", "Int8"), ("Feedthrough.Float64_continuous_input=fast",
                                             "does not convert")])
def test_a_value_out_of_its_type_is_refused_naming_the_variable(setting, problem, tmp_path):
    archive = one_component_ssp(tmp_path, fmu(3, "Feedthrough"), 1, 0.5)
    done = orchestrator("simulate", archive, "--no-plots", "-o", tmp_path / "out",
                        "--set", setting)
    assert done.returncode == 2
    assert setting.split("=")[0] in done.stderr and problem in done.stderr


def test_an_fmu_with_only_scheduled_execution_is_refused_with_the_reason(tmp_path):
    clocks = fmu(3, "Clocks")
    checked = orchestrator("validate", clocks)
    assert checked.returncode == 1
    assert "ScheduledExecution" in checked.stdout
    done = orchestrator("simulate", clocks, "--no-plots", "-o", tmp_path)
    assert done.returncode == 2 and "ScheduledExecution" in done.stderr


def test_a_model_exchange_only_fmu_runs_by_cvode(tmp_path):
    from support.reference_fmus import without_interface
    only_me = without_interface(fmu(2, "Dahlquist"), tmp_path / "Dahlquist.fmu", "CoSimulation")
    done = orchestrator("simulate", only_me, "--no-plots", "-o", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert "Model Exchange" in done.stderr
    _, rows = read_rows(tmp_path / "out" / "results.csv")
    times, x = np.array(rows, dtype=float).T
    assert np.max(np.abs(x - np.exp(-times))) < 1e-4   # CVODE at its default tolerance


@pytest.mark.parametrize("version", (2, 3))
def test_solver_option_runs_a_component_as_model_exchange_by_rk4(version, tmp_path):
    done = orchestrator("simulate", fmu(version, "Dahlquist"), "--no-plots", "-o", tmp_path,
                        "--solver", "Dahlquist=rk4,step=0.01")
    assert done.returncode == 0, done.stderr
    assert "Model Exchange interface, integrated by rk4 at 0.01 s" in done.stderr
    _, rows = read_rows(tmp_path / "results.csv")
    times, x = np.array(rows, dtype=float).T
    assert np.max(np.abs(x - np.exp(-times)) / np.exp(-times)) < 1e-4   # analytic
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "--solver Dahlquist=rk4,step=0.01" in summary["command"]


@pytest.mark.parametrize("text", ["Dahlquist=heun", "Dahlquist=rk4,step=-1", "Nobody=rk4",
                                  "rk4,order=5"])
def test_a_bad_solver_is_refused_naming_it(text, tmp_path):
    done = orchestrator("simulate", fmu(2, "Dahlquist"), "--no-plots", "-o", tmp_path,
                        "--solver", text)
    assert done.returncode == 2 and f"--solver: {text}" in done.stderr


CHAIN_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="chain"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="chain">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/Feedthrough.fmu"
                     type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="Enumeration_output" kind="output"><ssc:Enumeration name="Option"/></ssd:Connector>
          <ssd:Connector name="Binary_output" kind="output"><ssc:Binary/></ssd:Connector>
          <ssd:Connector name="Float32_continuous_output" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="Int8_output" kind="output"><ssc:Integer/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="inputs">
                <ssv:Parameters>
                  <ssv:Parameter name="Enumeration_input"><ssv:Enumeration value="Option 2"/></ssv:Parameter>
                  <ssv:Parameter name="Binary_input"><ssv:Binary value="c0ffee"/></ssv:Parameter>
                  <ssv:Parameter name="Int8_input"><ssv:Integer value="-5"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="resources/Feedthrough.fmu" implementation="ModelExchange"
                     type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="Enumeration_input" kind="input"><ssc:Enumeration name="Option"/></ssd:Connector>
          <ssd:Connector name="Binary_input" kind="input"><ssc:Binary/></ssd:Connector>
          <ssd:Connector name="Float32_continuous_input" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="Int8_input" kind="input"><ssc:Integer/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Annotations>
          <ssc:Annotation type="orchestrator.solver">
            <slv:Solver xmlns:slv="urn:orchestrator:solver" method="euler" step="0.25"/>
          </ssc:Annotation>
        </ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="Enumeration_output" endElement="b" endConnector="Enumeration_input"/>
      <ssd:Connection startElement="a" startConnector="Binary_output" endElement="b" endConnector="Binary_input"/>
      <ssd:Connection startElement="a" startConnector="Float32_continuous_output" endElement="b" endConnector="Float32_continuous_input"/>
      <ssd:Connection startElement="a" startConnector="Int8_output" endElement="b" endConnector="Int8_input"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:FixedStepAlgorithm xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"
                                baseStepSize="0.5"/>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def test_an_ssd_connects_enumerations_and_binaries_and_sets_them_from_an_ssv(tmp_path):
    archive = tmp_path / "chain.ssp"
    with zipfile.ZipFile(archive, "w") as ssp:
        ssp.writestr("SystemStructure.ssd", CHAIN_SSD)
        ssp.write(fmu(3, "Feedthrough"), "resources/Feedthrough.fmu")
    checked = orchestrator("validate", archive)
    assert checked.returncode == 0, checked.stdout
    assert "component 'b' runs its FMU's Model Exchange interface, integrated by euler at " \
           "0.25 s" in checked.stdout
    done = orchestrator("simulate", archive, "--no-plots", "-o", tmp_path / "out",
                        "--set", "a.Float32_continuous_input=0.5")
    assert done.returncode == 0, done.stderr
    header, rows = read_rows(tmp_path / "out" / "results.csv")
    last = dict(zip(header, rows[-1]))
    assert last["b.Enumeration_output"] == "2" and last["b.Binary_output"] == "c0ffee"
    assert last["b.Int8_output"] == "-5" and last["b.Float32_continuous_output"] == "0.5"


def test_an_unexpected_exception_exits_4_with_the_internal_error_line(tmp_path, monkeypatch,
                                                                     capsys):
    from orchestrator import cli
    from orchestrator.core import master

    def broken(*_arguments, **_keywords):
        raise KeyError("String")   # a defect of the master's own (a type it did not know)
    monkeypatch.setattr(master, "run", broken)
    code = cli.main(["simulate", str(fmu(2, "Dahlquist")), "--no-plots", "--in-process",
                     "-o", str(tmp_path)])
    assert code == 4
    assert "error: internal error, please report it" in capsys.readouterr().err


@pytest.mark.parametrize("in_folder", (False, True), ids=("in memory", "from results.csv"))
def test_the_api_results_hold_every_type_exactly(in_folder, tmp_path):
    from orchestrator import api
    run = api.simulate(fmu(3, "Feedthrough"), make_plots=False, log=lambda _m: None,
                       output_dir=tmp_path if in_folder else None,
                       overrides=["Feedthrough.String_input=h\u00e9, \"x\"",
                                  "Feedthrough.UInt64_input=18446744073709551615",
                                  "Feedthrough.Binary_input=0aff", "Feedthrough.Int8_input=-3"])
    assert run["Feedthrough.String_output"][-1] == "h\u00e9, \"x\""
    assert run["Feedthrough.Binary_output"][-1] == bytes.fromhex("0aff")
    assert run["Feedthrough.UInt64_output"][-1] == 2**64 - 1   # exact, not 2**64
    assert run["Feedthrough.Int8_output"][-1] == -3
    assert run.summary["complete"] is True
    assert {"name": "Feedthrough.Binary_input", "value": "0aff", "origin": "--set"} in \
        run.summary["parameter_values"]


def test_an_isolated_fmu_carries_every_type_and_its_stop(tmp_path):
    done = orchestrator("simulate", fmu(3, "Feedthrough"), "--no-plots", "-o", tmp_path / "a",
                        "--isolate", "all", "--set", "Feedthrough.Binary_input=0a0b",
                        "--set", "Feedthrough.UInt64_input=18446744073709551615")
    assert done.returncode == 0, done.stderr
    header, rows = read_rows(tmp_path / "a" / "results.csv")
    last = dict(zip(header, rows[-1]))
    assert last["Feedthrough.Binary_output"] == "0a0b"
    assert last["Feedthrough.UInt64_output"] == "18446744073709551615"
    stair = orchestrator("simulate", fmu(3, "Stair"), "--no-plots", "-o", tmp_path / "b",
                         "--isolate", "all")
    assert stair.returncode == 0 and "asked to end the run at t = 9 s" in stair.stderr
    assert read_rows(tmp_path / "b" / "results.csv")[1][-1] == ["9.0", "10"]


def test_inspect_names_fmi3_types_interfaces_and_array_dimensions():
    shown = orchestrator("inspect", fmu(3, "StateSpace"))
    assert shown.returncode == 0, shown.stderr
    assert "co-simulation: StateSpace, model exchange: StateSpace" in shown.stdout
    assert "Structural parameters:" in shown.stdout
    assert "Float64[r, n]" in shown.stdout   # C's dimensions, by their structural parameters
    feedthrough = orchestrator("inspect", fmu(3, "Feedthrough")).stdout
    assert "Int8_input" in feedthrough and " Int8 " in feedthrough


def test_output_variables_takes_an_array_element_by_its_name(tmp_path):
    done = orchestrator("simulate", fmu(3, "StateSpace"), "--no-plots", "-o", tmp_path,
                        "--output-variables", "StateSpace.y[2]")
    assert done.returncode == 0, done.stderr
    header, rows = read_rows(tmp_path / "results.csv")
    assert header == ["time [s]", "StateSpace.y[2]"] and rows[0] == ["0.0", "2.0"]
