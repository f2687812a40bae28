"""The README's plant swap ("Swapping a plant, step by step"), done as a user would, on an FMU
this project's builder did not make: `auv_plant.fmu`, the plant with its variables renamed by
fmu-manipulation-toolbox (`fmutool -rename-from-csv docs/examples/plant-swap/to_auv_plant.csv`),
so that none of its connectors has the contract's name.

Two ways in, both from the README: SSD connections from its names to the contract's (the SSD
declares the FMU's own connectors), or the FMU renamed back with fmutool (only `source=`
changes). Renaming variables changes no value reference, so both must run exactly the circle's
trajectories: the independent truth here is the unswapped circle itself, compared bit for bit.
"""
import csv
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from orchestrator import api
from orchestrator.core.ssp import NS_SSD, SSD_NAME

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "plant-swap"
STOP = 20.0   # s: the approach to the circle, every loop acting
PAIRS = [("vehicle.x", "vehicle.north"), ("vehicle.y", "vehicle.east"),
         ("vehicle.psi", "vehicle.heading"), ("guidance.y_e", "guidance.y_e"),
         ("autopilot.tau_N", "autopilot.tau_N")]


def fmutool(*arguments) -> None:
    tool = Path(sys.executable).with_name("fmutool")
    run = subprocess.run([str(tool), *map(str, arguments)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def renames(table: Path) -> dict[str, str]:
    with open(table, newline="") as stream:
        return {row["name"]: row["newName"] for row in csv.DictReader(stream, delimiter=";")}


@pytest.fixture
def user_project(built, project, tmp_path) -> Path:
    """A project folder of the user's: the circle's source as `ssp/circle_auv/`, the
    guidance and autopilot FMUs, and `auv_plant.fmu` made by fmutool, in build/fmus/."""
    root = tmp_path / "mine"
    (root / "fmus").mkdir(parents=True)
    shutil.copytree(project.ssp_dir / "circle", root / "ssp" / "circle_auv")
    (root / "build" / "fmus").mkdir(parents=True)
    for name in ("guidance.fmu", "autopilot.fmu"):
        shutil.copy(project.build_dir / name, root / "build" / "fmus" / name)
    fmutool("-input", project.build_dir / "vehicle.fmu", "-rename-from-csv",
            EXAMPLE / "to_auv_plant.csv", "-output", root / "build" / "fmus" / "auv_plant.fmu")
    return root


def connect_by_ssd(ssd: Path, fmu: str, names: dict[str, str], drop=()) -> None:
    """The README's first way: `source=` to the new FMU, the component's connectors under the
    FMU's own names, and each connection's vehicle end renamed (those in `drop` removed)."""
    root = etree.parse(str(ssd))
    tag = f"{{{NS_SSD}}}"
    vehicle = next(c for c in root.iter(f"{tag}Component") if c.get("name") == "vehicle")
    vehicle.set("source", f"resources/{fmu}")
    for connector in vehicle.iter(f"{tag}Connector"):
        connector.set("name", names.get(connector.get("name"), connector.get("name")))
    for connection in list(root.iter(f"{tag}Connection")):
        for end in ("start", "end"):
            if connection.get(f"{end}Element") == "vehicle":
                old = connection.get(f"{end}Connector")
                connection.set(f"{end}Connector", names.get(old, old))
        if (connection.get("endElement"), connection.get("endConnector")) in drop:
            connection.getparent().remove(connection)
    root.write(str(ssd), xml_declaration=True, encoding="UTF-8")


def rows(run, names) -> np.ndarray:
    return np.column_stack([run[name] for name in names])


def circle_run(built, folder):
    return api.simulate(built["ssp"]["circle"], stop_time=STOP, output_dir=folder,
                        make_plots=False, log=lambda _m: None)


@pytest.mark.slow
def test_a_plant_with_other_names_connected_by_ssd_connections_runs_the_circle(
        built, user_project, tmp_path):
    source = user_project / "ssp" / "circle_auv"
    connect_by_ssd(source / SSD_NAME, "auv_plant.fmu", renames(EXAMPLE / "to_auv_plant.csv"))
    assert api.validate(source, log=lambda _m: None) == []   # every case, nothing to say
    swapped = api.simulate(source, stop_time=STOP, output_dir=tmp_path / "swapped",
                           make_plots=False, log=lambda _m: None)
    ours = circle_run(built, tmp_path / "circle")
    assert np.array_equal(rows(swapped, [b for _a, b in PAIRS]), rows(ours, [a for a, _b in PAIRS]))


@pytest.mark.slow
def test_a_plant_renamed_to_the_contract_by_fmutool_needs_only_its_source(
        built, user_project, tmp_path):
    build_dir = user_project / "build" / "fmus"
    fmutool("-input", build_dir / "auv_plant.fmu", "-rename-from-csv",
            EXAMPLE / "to_contract.csv", "-output", build_dir / "contract_plant.fmu")
    ssd = user_project / "ssp" / "circle_auv" / SSD_NAME
    ssd.write_text(ssd.read_text().replace('source="resources/vehicle.fmu"',
                                           'source="resources/contract_plant.fmu"'))
    swapped = api.simulate(ssd.parent, "case3", stop_time=STOP, output_dir=tmp_path / "s",
                           make_plots=False, log=lambda _m: None)
    ours = api.simulate(built["ssp"]["circle"], "case3", stop_time=STOP,
                        output_dir=tmp_path / "c", make_plots=False, log=lambda _m: None)
    names = [a for a, _b in PAIRS]
    assert np.array_equal(rows(swapped, names), rows(ours, names))


def test_an_input_left_unconnected_is_warned_once_over_every_case(user_project, tmp_path):
    source = user_project / "ssp" / "circle_auv"
    connect_by_ssd(source / SSD_NAME, "auv_plant.fmu", renames(EXAMPLE / "to_auv_plant.csv"),
                   drop={("vehicle", "yaw_moment")})
    lines = api.validate(source, log=lambda _m: None)
    archive = source.with_suffix(".ssp")
    assert lines == [f"{archive}: warning: input vehicle.yaw_moment is not connected: held at "
                     f"its start value 0.0"]


@pytest.mark.slow
def test_compare_says_a_swapped_plants_warning_once_not_once_per_law(user_project, tmp_path):
    from orchestrator.studies import compare
    source = user_project / "ssp" / "circle_auv"
    connect_by_ssd(source / SSD_NAME, "auv_plant.fmu", renames(EXAMPLE / "to_auv_plant.csv"),
                   drop={("vehicle", "yaw_moment")})
    said = []
    compare.compare(source, ["los", "ielos"], stop_time=0.5, output_dir=tmp_path / "cmp",
                    workers=1, log=said.append)
    warning = "warning: input vehicle.yaw_moment is not connected: held at its start value 0.0"
    assert said.count(warning) == 1, said


def test_a_replaced_plant_fmu_repacks_the_archive(user_project, tmp_path):
    """The plant is not built by the project: replacing its file in build/fmus is a change of
    the archive's sources like an edit of the SSD."""
    import os
    source = user_project / "ssp" / "circle_auv"
    connect_by_ssd(source / SSD_NAME, "auv_plant.fmu", renames(EXAMPLE / "to_auv_plant.csv"))
    archive = api.ensure_built(source, log=lambda _m: None)
    plant = user_project / "build" / "fmus" / "auv_plant.fmu"
    later = archive.stat().st_mtime + 10
    os.utime(plant, (later, later))
    said = []
    api.ensure_built(source, log=said.append)
    assert said[0] == f"{archive} is older than its sources: building it first"
