"""Each built FMU's public interface equals its checked-in golden copy (golden/<fmu>.json):
a change to the contract must be deliberate (see tests/support/golden_interface.py)."""
import json
from pathlib import Path

import pytest

from support.golden_interface import golden_path, interface

FMUS = ["guidance.fmu", "vehicle.fmu", "kinematic_vehicle.fmu", "autopilot.fmu"]


@pytest.mark.parametrize("name", FMUS)
def test_interface_matches_the_golden_copy(built, name):
    fmu = built["fmus"][name]
    golden = json.loads(golden_path(fmu).read_text())
    actual = interface(fmu)
    assert actual["modelIdentifier"] == golden["modelIdentifier"]
    assert actual["canGetAndSetFMUstate"] and actual["canSerializeFMUstate"]
    expected = {v["name"]: v for v in golden["variables"]}
    found = {v["name"]: v for v in actual["variables"]}
    assert sorted(found) == sorted(expected), "variables added or removed"
    for variable_name, variable in expected.items():
        assert found[variable_name] == variable, variable_name


def test_the_spec_connectors_are_in_the_golden_interfaces():
    """The connector contract (docs/connector-contract.md): the names other tools depend on."""
    spec = {
        "vehicle.fmu": {"input": ["tau_X", "tau_Z", "tau_N"],
                        "output": ["x", "y", "z", "psi", "u", "v", "w", "r", "U", "beta"]},
        "guidance.fmu": {"input": ["x", "y", "psi", "u", "v"],
                         "output": ["psi_d", "U_d", "z_d", "x_e", "y_e", "beta_hat", "alpha",
                                    "w_path", "x_p", "y_p"]},
        "autopilot.fmu": {"input": ["psi_d", "U_d", "z_d", "psi", "r", "u", "z", "w"],
                          "output": ["tau_X", "tau_Z", "tau_N"] +
                                    [f"thrust_{i}" for i in range(1, 7)]},
    }
    for name, kinds in spec.items():
        golden = json.loads((Path(__file__).with_name("golden") / f"{name[:-4]}.json")
                            .read_text())
        causality = {v["name"]: v["causality"] for v in golden["variables"]}
        for kind, names in kinds.items():
            for connector in names:
                assert causality.get(connector) == kind, (name, connector)
