"""autopilot_c.fmu against the second implementation of the same controller, the Python
autopilot auh_autopilot_model.AutopilotModel: every case of the circle (ssp/circle: the
recommended laws and the paper's cases 1 to 6), with and without current, closed loop for
150 s, and variants that reach what the cases do not (thrust limits that hold an axis in
saturation for long, no anti-windup, the heading loop set by bandwidth, a desired yaw rate, a
depth change, tunable gains changed during the run, a step that is not a multiple of dt).

Each autopilot closes its own loop with its own copies of the same Python guidance and the
same Python plant (fmus/guidance, fmus/vehicle), so a difference in one autopilot's forces
would feed back through its plant and grow. The two loops must agree at every communication
point, outputs and states alike, within 1e-12 relative to max(1, |value|). Why that bound:
both autopilots evaluate the same IEEE-754 operations in the same order (the C file follows
the Python model line by line, compiled with -ffp-contract=off), and the only library
functions they call are remainder (exact by its IEEE definition), fabs and, for the heading
loop by bandwidth, pow(x, 2) (which CPython's x ** 2 calls too): the expected difference is
0, and 1e-12 leaves room for a one-ulp difference of a platform's pow while any slip of the
port (a wrong sign, a term, a saturation or clamping branch) shows as 1e-6 or more within a
few steps of a closed loop that saturates from its start.

Measured: the two loops are identical to the last bit in every run (largest difference 0)."""
import math
from typing import NamedTuple

import pytest

import auh_autopilot_model as python_autopilot
from auh_guidance_model import GuidanceModel
from auh_vehicle_model import VehicleModel
from orchestrator.core import ssp

from support.fmi_driver import CBlock, PythonBlock

TOLERANCE = 1e-12  # relative to max(1, |value|); see the module docstring
DURATION = 150.0   # s, the paper's run
STEP = 0.05        # s: 5 sub-steps of the autopilot's dt = 0.01 s
CASES = ["default", "los", "alos", "ilos", "elos", *(f"case{k}" for k in range(1, 7))]
# V_c [m/s], beta_c [rad]: a current across the circle's start, as in the guidance's tests
CURRENTS = {"no current": {}, "current": {"current_speed": 0.1, "current_direction": 2.2}}
# name: (autopilot parameters, guidance parameters, communication step [s])
VARIANTS = {
    "tight thrust limits": ({"T_max_h": 40.0, "T_max_v": 10.0}, {"z_ref": 1.5}, STEP),
    "no anti-windup": ({"anti_windup": False, "T_max_h": 60.0}, {"z_ref": 1.0}, STEP),
    "heading by bandwidth": ({"heading_bandwidth": 0.6, "heading_damping": 0.8}, {}, STEP),
    "desired yaw rate": ({"r_d": 0.05}, {"z_ref": -0.5}, 0.01),
    "step not a multiple of dt": ({}, {"z_ref": 2.0}, 0.0125),
}
RETUNE_TIME = 75.0  # s: two tunable gains change in every run
RETUNED = {"Kp_u": 400.0, "Ki_z": 12.0}


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["autopilot_c.fmu"]


@pytest.fixture(scope="module")
def case_parameters(built, tmp_path_factory):
    """case -> component -> {parameter: value}, as the orchestrator applies them."""
    from orchestrator.core import parameters
    by_case = {}
    for case in CASES:
        chosen = None if case == "default" else case
        system = ssp.load_ssp(built["ssp"]["circle"], tmp_path_factory.mktemp(case), case=chosen)
        values = {}
        for parameter_set in parameters.applied_sets(system, chosen):
            for value in parameter_set.values:
                values.setdefault(value.component, {})[value.variable] = value.value
        by_case[case] = values
    return by_case


def autopilot_inputs(guidance, plant, desired_rate):
    """The autopilot's inputs as the circle wires them; r_d from the guidance where it gives
    one (connected, as a connection outranks a start value), else the held `desired_rate`."""
    g, p = guidance.outputs, plant.outputs
    return {"psi_d": g["psi_d"], "U_d": g["U_d"], "z_d": g["z_d"], "psi": p["psi"],
            "r": p["r"], "u": p["u"], "z": p["z"], "w": p["w"],
            "r_d": g.get("r_d", desired_rate)}


def guidance_inputs(plant):
    return {name: plant.outputs[name] for name in ("x", "y", "psi", "u", "v")}


class LoopResult(NamedTuple):
    worst: float             # the largest difference, relative to max(1, |value|)
    largest_moment: float    # the Python loop's largest |tau_N| [N.m]
    saturated_steps: int     # its steps ending with a demand the thrusts could not give
    cross_track: float       # its |y_e| at the end [m]


def saturated(outputs):
    return any(abs(outputs[f"{axis}_demand"] - outputs[axis]) > 1e-6
               for axis in ("tau_X", "tau_Z", "tau_N"))


def closed_loops(fmu, autopilot_params, guidance_params, plant_params, h) -> LoopResult:
    """The two loops run side by side (see the module docstring)."""
    desired_rate = autopilot_params.get("r_d", 0.0)
    autopilot_params = {k: v for k, v in autopilot_params.items() if k != "r_d"}
    plants = [VehicleModel(dict(plant_params)) for _ in range(2)]
    guidances = [GuidanceModel(dict(guidance_params)) for _ in range(2)]
    for plant, guidance in zip(plants, guidances):
        plant.start({"tau_X": 0.0, "tau_Z": 0.0, "tau_N": 0.0})
        guidance.start(guidance_inputs(plant))
    first = autopilot_inputs(guidances[0], plants[0], desired_rate)
    c_autopilot = CBlock(fmu, "autopilot_c", autopilot_params, first)
    names = c_autopilot.instance.outputs + c_autopilot.instance.states
    autopilots = [PythonBlock(python_autopilot.AutopilotModel, autopilot_params, first),
                  c_autopilot]
    worst, largest_moment, saturated_steps = 0.0, 0.0, 0
    for k in range(round(DURATION / h)):
        retune = RETUNED if k == round(RETUNE_TIME / h) else {}
        rows = []
        for autopilot, guidance, plant in zip(autopilots, guidances, plants):
            # Jacobi: every block advances from the values at t_k
            forces = dict(zip(names, autopilot.values(names)))
            commands = autopilot_inputs(guidance, plant, desired_rate)
            navigation = guidance_inputs(plant)
            autopilot.step(commands, h, retune)
            guidance.step(navigation, h)
            plant.step({n: forces[n] for n in ("tau_X", "tau_Z", "tau_N")}, h)
            rows.append(autopilot.values(names))
        worst = max(worst, max(abs(a - b) / max(1.0, abs(a)) for a, b in zip(*rows)))
        assert all(math.isfinite(value) for value in rows[1])
        largest_moment = max(largest_moment, abs(autopilots[0].model.outputs["tau_N"]))
        saturated_steps += saturated(autopilots[0].model.outputs)
    c_autopilot.instance.free()
    return LoopResult(worst, largest_moment, saturated_steps, abs(guidances[0].outputs["y_e"]))


def check_loop(fmu, autopilot_params, guidance_params, plant_params, h) -> LoopResult:
    result = closed_loops(fmu, autopilot_params, guidance_params, plant_params, h)
    assert result.worst <= TOLERANCE, f"largest difference {result.worst:.3g}"
    # a comparison of two idle or diverging loops would prove little: the autopilot acted
    # and the vehicle reached the 10 m circle
    assert result.largest_moment > 10.0
    assert result.cross_track < 2.0
    return result


@pytest.mark.slow
@pytest.mark.parametrize("current", sorted(CURRENTS))
@pytest.mark.parametrize("case", CASES)
def test_closed_loop_outputs_equal_the_python_autopilot(fmu, case_parameters, case, current):
    values = case_parameters[case]
    check_loop(fmu, values.get("autopilot", {}), values.get("guidance", {}),
               values.get("vehicle", {}) | CURRENTS[current], STEP)


@pytest.mark.slow
@pytest.mark.parametrize("current", sorted(CURRENTS))
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_variants_equal_the_python_autopilot(fmu, case_parameters, variant, current):
    autopilot_params, guidance_params, h = VARIANTS[variant]
    values = case_parameters["default"]
    result = check_loop(fmu, values.get("autopilot", {}) | autopilot_params,
               values.get("guidance", {}) | guidance_params,
               values.get("vehicle", {}) | CURRENTS[current], h)
    if "limits" in variant or "windup" in variant:
        assert result.saturated_steps > 0  # the clamping (or its absence) was exercised
