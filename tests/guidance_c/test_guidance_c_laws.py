"""guidance_c.fmu against the second implementation of the same law, the Python guidance
auh_guidance_model.GuidanceModel: every law on every path type, with and without current,
closed loop for 150 s.

Each guidance closes its own loop with its own copy of the same plant, the Python kinematic
vehicle (fmus/kinematic_vehicle: the paper's Assumption 1 with a sideslip lag and a constant
current), so a difference in one guidance's outputs would feed back through its plant and
grow; the two loops must stay equal within 1e-12 at every communication point, outputs and
states alike. The communication steps differ by path so that the sub-stepping is exercised
with h a multiple of dt_internal (0.05 s: 10 sub-steps; 0.02 s: 4) and not (0.0125 s: 3
sub-steps of 1/240 s).

Measured: the two loops are identical to the last bit in all 80 runs (largest difference 0),
with fmus/c_common/fmu_math.c's correctly rounded hypot; with glibc's hypot they differed by
up to 3e-12 (IELOS on the circle), from one-unit differences in the last place."""
import math

import pytest

import auh_guidance_model as python_guidance
from auh_kinvehicle_model import KinematicVehicleModel

from support.fmi_driver import CBlock, PythonBlock

TOLERANCE = 1e-12  # the criterion
DURATION = 150.0   # s, the paper's run

# path, the vehicle's start (x0, y0, psi0), communication step [s]
PATHS = {
    "circle": ("circle(cx=0, cy=0, R=10, dir=ccw)", (0.0, 0.0, 0.0), 0.05),
    "circle cw": ("circle(3, -2, R=8, dir=cw)", (6.0, 4.0, 1.0), 0.02),
    "line": ("line(0, 0, 100, 30)", (0.0, 6.0, -0.5), 0.0125),
    "waypoints": ("waypoints((0, 0), (20, 0), (20, 20), (-5, 25))", (-2.0, 3.0, 0.3), 0.05),
    "lemniscate": ("lemniscate(cx=1, cy=-1, a=20)", (0.0, 2.0, 0.8), 0.02),
}
CURRENTS = {"no current": (0.0, 0.0), "current": (0.1, 2.2)}  # V_c [m/s], beta_c [rad]
# ALOS with the paper's l = 0.005 barely moves in 150 s (tests/guidance); 0.1 adapts visibly
# Delta = 2 m, the paper's (the FMU default is the recommended 5 m): ALOS's l = 0.1 is for it
LAW_PARAMETERS = {law.name: {"law": int(law), "l_alos": 0.1 if law.name == "ALOS" else 0.005,
                             "Delta": 2.0}
                  for law in python_guidance.GuidanceLaw}
# The course lag the bound below was measured with: the vehicle's mixed_bodies set,
# 875.67 / (20 + 590.4 x 0.5) = 2.778 s (fmus/vehicle/README.md, "One body"); the kinematic
# vehicle's default follows the default body (6.48 s), on which these gains follow the
# waypoints' corners less closely (3.0 m).
COURSE_LAG_S = 875.6716 / (20.0 + 590.4 * 0.5)
# COLOS models this plant's course lag as a point mass with m / D(0.5 m/s) = COURSE_LAG_S; the
# plant has no surge force, so COLOS runs without its observer, and with it on a surge force
# made up from the plant's speed (any signal both loops get alike exercises the observer).
LAW_PARAMETERS["COLOS"] |= {"model_mass": 875.6716, "current_observer": 0}
# The options: the measured heading in the ESO, a TD that sub-steps the internal step, a
# tunable parameter changed during the run, COLOS's current observer.
VARIANTS = {
    "ELOS eso_heading=1": {"law": 3, "eso_heading": 1},
    "IELOS eso_heading=1 td_step": {"law": 4, "eso_heading": 1, "td_step": 0.002},
    "IELOS beta_max=0.05": {"law": 4, "beta_max": 0.05, "r_td": 10.0, "h_td": 0.1},
    "COLOS observer": LAW_PARAMETERS["COLOS"] | {"current_observer": 1},
}
RETUNE_TIME = 75.0  # s: Delta and kappa change (tunable) in every run
RETUNED = {"Delta": 3.0, "kappa": 5.0}
SPEED = {"U0": 0.4}  # m/s: the plant starts slower than U_ref, so U changes


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["guidance_c.fmu"]


def plant_inputs(guidance_values, names):
    by_name = dict(zip(names, guidance_values))
    return {"psi_d": by_name["psi_d"], "U_d": by_name["U_d"], "z_d": by_name["z_d"]}


def guidance_inputs(plant):
    inputs = {name: plant.outputs[name] for name in ("x", "y", "psi", "u", "v")}
    speed = math.hypot(inputs["u"], inputs["v"])
    inputs["tau_X"] = (20.0 + 590.4 * speed) * speed   # the drag at the speed over ground [N]
    return inputs


def closed_loops(fmu, params, start, current, h):
    """The largest difference between the two loops' guidance outputs and states over the
    run, and the Python loop's mean absolute cross-track error over its second half [m]."""
    x0, y0, psi0 = start
    plant_params = {"x0": x0, "y0": y0, "psi0": psi0, "current_speed": current[0],
                    "current_direction": current[1], "T_chi": COURSE_LAG_S} | SPEED
    plants = [KinematicVehicleModel(dict(plant_params)) for _ in range(2)]
    for plant in plants:
        plant.start({"psi_d": psi0, "U_d": 0.5, "z_d": 0.0})
    first_inputs = guidance_inputs(plants[0])
    c_guidance = CBlock(fmu, "guidance_c", params, first_inputs)
    names = c_guidance.instance.outputs + c_guidance.instance.states
    loops = [(PythonBlock(python_guidance.GuidanceModel, params, first_inputs), plants[0]),
             (c_guidance, plants[1])]
    worst = 0.0
    cross_track = []
    for k in range(round(DURATION / h)):
        retune = RETUNED if k == round(RETUNE_TIME / h) else {}
        rows = []
        for guidance, plant in loops:   # Jacobi: both advance from the values at t_k
            commands = plant_inputs(guidance.values(names), names)
            guidance.step(guidance_inputs(plant), h, retune)
            plant.step(commands, h)
            rows.append(guidance.values(names))
        worst = max(worst, max(abs(a - b) for a, b in zip(*rows)))
        assert all(math.isfinite(value) for value in rows[1])
        cross_track.append(abs(loops[0][0].model.outputs["y_e"]))
    c_guidance.instance.free()
    second_half = cross_track[len(cross_track) // 2:]
    return worst, sum(second_half) / len(second_half)


@pytest.mark.slow
@pytest.mark.parametrize("current", sorted(CURRENTS))
@pytest.mark.parametrize("path", sorted(PATHS))
@pytest.mark.parametrize("law", list(LAW_PARAMETERS) + sorted(VARIANTS))
def test_closed_loop_outputs_equal_the_python_guidance(fmu, law, path, current):
    text, start, h = PATHS[path]
    params = (LAW_PARAMETERS | VARIANTS)[law] | {"path": text}
    worst, settled_cross_track = closed_loops(fmu, params, start, CURRENTS[current], h)
    assert worst <= TOLERANCE, f"largest difference {worst:.3g}"
    # the loop does follow the path (a comparison of two diverging runs would prove little):
    # measured at most 1.95 m (ALOS, waypoints: the corners; LOS in current keeps an offset),
    # on paths 8 m to 25 m across
    assert settled_cross_track < 2.5
