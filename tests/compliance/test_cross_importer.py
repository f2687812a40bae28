"""Every project FMU, alone, gives the same outputs in three independent FMI hosts.

For each FMU a deterministic input file (smooth sinusoids plus steps, physically sensible
magnitudes, headings that cross +-pi) is written to a CSV file, read back, and run over 20 s at
h = 0.05 s (five of the FMUs' 0.01 s internal steps per communication step, so sub-stepping is
exercised) in fmpy, libcosimpy and ecospy (tests/support/hosts.py). Then:
- every output agrees between each pair of hosts to 1e-9 (absolute, relative above 1);
- every output varies visibly, except the few that are constant by design, which must equal
  their documented value (a comparison of constants would prove nothing);
- in each host, independent checks show that the parameters of every type (Real, Integer,
  Boolean, String) and the inputs at t_0 reached the FMU, and (autopilot) that the row at t_k
  reflects the inputs held from t_k-1, i.e. the hosts apply the same zero-order hold.
The guidance runs with each of its six laws.
"""
import itertools
import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from support import hosts

pytestmark = pytest.mark.hosts   # a third-party host runs: the slow tier

STOP_S = 20.0
STEP_S = 0.05
AGREEMENT = 1e-9        # |a - b| <= AGREEMENT * max(1, |a|, |b|)
VARIATION_FLOOR = 1e-3  # peak-to-peak, SI units: a million times the agreement tolerance


def wrap(angle):
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def step_at(t, time_s):
    return (t >= time_s - 1e-9).astype(float)


@dataclass
class Case:
    id: str
    fmu: str
    params: dict
    inputs: object                                  # t -> {input name: column}
    constant: dict = field(default_factory=dict)   # output -> its value by design
    check: object = None                            # (table, result, variables) -> None
    hosts: tuple = tuple(hosts.HOSTS)               # the hosts that load the FMU


# libcosim (libcosimpy 0.0.x) loads FMI 1.0 and 2.0 FMUs only: an FMI 3.0 FMU crashes it
# (segmentation fault in add_local_slave); fmpy and ecospy load FMI 3.0.
FMI3_HOSTS = ("fmpy", "ecospy")


# -- guidance: a vehicle moving around the (shifted) 10 m circle -----------------------------------

GUIDANCE_CENTRE = (2.0, -1.0)
GUIDANCE_RADIUS_M = 10.0
GUIDANCE_W0 = 1.2                 # rad: the vehicle starts at this polar angle, on the path point
GUIDANCE_START_OFFSET_M = 0.8     # and this far outside the circle
GUIDANCE_LAWS = {0: "LOS", 1: "ALOS", 2: "ILOS", 3: "ELOS", 4: "IELOS", 5: "COLOS"}


def guidance_inputs(t):
    polar = GUIDANCE_W0 + 0.05 * t                 # 0.5 m/s around 10 m
    radial = GUIDANCE_START_OFFSET_M * np.cos(0.15 * t) + 0.5 * step_at(t, 10.0)
    # heading along the tangent (polar + pi/2) with a weave: crosses +-pi near t = 7.4 s
    return {"x": GUIDANCE_CENTRE[0] + (GUIDANCE_RADIUS_M + radial) * np.cos(polar),
            "y": GUIDANCE_CENTRE[1] + (GUIDANCE_RADIUS_M + radial) * np.sin(polar),
            "psi": wrap(polar + math.pi / 2 + 0.15 * np.sin(0.3 * t)),
            "u": 0.5 + 0.05 * np.sin(0.3 * t),
            "v": -0.03 + 0.02 * np.sin(0.5 * t),
            "tau_X": 160.0 + 20.0 * np.sin(0.2 * t)}   # N: COLOS's observer


def guidance_params(law):
    return {"law": law, "w0": GUIDANCE_W0, "Delta": 2.5, "U_ref": 0.6, "z_ref": 3.0,
            "path": f"circle(cx={GUIDANCE_CENTRE[0]}, cy={GUIDANCE_CENTRE[1]}, "
                    f"R={GUIDANCE_RADIUS_M}, dir=ccw)"}


def check_guidance(table, result, _variables, params):
    # the path (String), w0 and Delta (Real) and the position at t_0 reached the FMU: on the
    # README's ccw circle x_k = cx + R cos w, the path angle is w + pi/2, the vehicle outside
    # the circle is on the left (y_e < 0), and psi_d(0) = alpha + atan(-y_e/Delta) (eq. 30,
    # every estimate 0 at the start)
    alpha0 = float(wrap(GUIDANCE_W0 + math.pi / 2))
    assert result["x_p"][0] == pytest.approx(
        GUIDANCE_CENTRE[0] + GUIDANCE_RADIUS_M * math.cos(GUIDANCE_W0), abs=1e-12)
    assert result["y_p"][0] == pytest.approx(
        GUIDANCE_CENTRE[1] + GUIDANCE_RADIUS_M * math.sin(GUIDANCE_W0), abs=1e-12)
    assert result["w_path"][0] == pytest.approx(GUIDANCE_W0, abs=1e-12)
    assert result["alpha"][0] == pytest.approx(alpha0, abs=1e-12)
    assert result["x_e"][0] == pytest.approx(0.0, abs=1e-12)
    assert result["y_e"][0] == pytest.approx(-GUIDANCE_START_OFFSET_M, abs=1e-12)
    if params["law"] != 5:   # COLOS's psi_d(0) is the heading for the course (its C6)
        assert result["psi_d"][0] == pytest.approx(
            alpha0 + math.atan(GUIDANCE_START_OFFSET_M / params["Delta"]), abs=1e-12)


def guidance_constants(law, params):
    """Outputs constant by design (README "Which states move"): the pass-through set-points,
    and the estimates of the laws not running."""
    constant = {"U_d": params["U_ref"], "z_d": params["z_ref"]}
    colos = ("r_d", "current_north", "current_east")
    unused = {0: ("beta_hat", "beta_eso", "beta_td", "g_hat") + colos,
              1: ("beta_eso", "beta_td", "g_hat") + colos,
              2: ("beta_eso", "beta_td", "g_hat") + colos, 3: ("beta_td",) + colos, 4: colos,
              5: ("beta_eso", "beta_td", "g_hat")}[law]
    return constant | {name: 0.0 for name in unused}


# -- vehicle: forces of tens of newtons, turning across +-pi ---------------------------------------

VEHICLE_PARAMS = {"x0": 1.0, "y0": -2.0, "z0": 3.0, "psi0": 2.9, "u0": 0.3, "r0": 0.05,
                  "current_speed": 0.2, "current_direction": 1.0}


def vehicle_inputs(t):
    # 10 N.m holds r = 0.18 rad/s (30 r + 119.6 r^2 = 10): psi passes pi within 2 s; the -25 N.m
    # step at 10 s turns it back across pi
    return {"tau_X": 60.0 + 20.0 * np.sin(0.3 * t),
            "tau_Z": 30.0 * np.sin(0.2 * t) + 20.0 * step_at(t, 5.0),
            "tau_N": 10.0 + 10.0 * np.sin(0.25 * t) - 25.0 * step_at(t, 10.0)}


def check_vehicle(_table, result, _variables, params):
    for output, parameter in (("x", "x0"), ("y", "y0"), ("z", "z0"), ("psi", "psi0"),
                              ("u", "u0"), ("r", "r0")):
        assert result[output][0] == pytest.approx(params[parameter], abs=1e-12), output
    assert result["w"][0] == 0.0 and result["v"][0] == 0.0
    # over ground in body axes: u_r = u - V_c cos(beta_c - psi) (Fossen 2021, section 10.3)
    assert result["u_r"][0] == pytest.approx(
        params["u0"] - params["current_speed"] * math.cos(params["current_direction"]
                                                          - params["psi0"]), abs=1e-12)
    assert np.any(np.abs(np.diff(result["psi"])) > math.pi)    # the heading wrapped


# -- kinematic vehicle: heading command across +-pi, depth following on ----------------------------

KINEMATIC_PARAMS = {"x0": 1.0, "y0": -2.0, "z0": 3.0, "psi0": 2.9, "U0": 0.2, "follow_z_d": True,
                    "current_speed": 0.1, "current_direction": -0.5}


def kinematic_inputs(t):
    return {"psi_d": wrap(3.0 + 0.4 * np.sin(0.3 * t) - 0.8 * step_at(t, 12.0)),
            "U_d": 0.5 + 0.1 * np.sin(0.2 * t),
            "z_d": 3.0 + 1.0 * step_at(t, 4.0) + 0.2 * np.sin(0.5 * t)}


def check_kinematic(table, result, variables, params):
    T_psi = float(variables["T_psi"]["start"])
    T_z = float(variables["T_z"]["start"])
    for output, parameter in (("x", "x0"), ("y", "y0"), ("z", "z0"), ("psi", "psi0"),
                              ("U_r", "U0")):
        assert result[output][0] == pytest.approx(params[parameter], abs=1e-12), output
    # README: r = wrap(psi_d - psi)/T_psi, and w = (z_d - z)/T_z with follow_z_d (Boolean) on
    assert result["r"][0] == pytest.approx(
        float(wrap(table["psi_d"][0] - params["psi0"])) / T_psi, abs=1e-12)
    assert result["w"][0] == pytest.approx((table["z_d"][0] - params["z0"]) / T_z, abs=1e-12)
    assert np.ptp(result["z"]) > 0.5                           # depth followed z_d
    assert np.any(np.abs(np.diff(result["psi"])) > math.pi)    # the heading wrapped


# -- autopilot: measurements and set-points, heading set-point across +-pi -------------------------

AUTOPILOT_PARAMS = {"anti_windup": False, "T_max_h": 180.0}


def autopilot_inputs(t):
    psi_d = (3.0 * (1 - step_at(t, 6.0)) - 2.2 * (step_at(t, 6.0) - step_at(t, 14.0))
             + 2.95 * step_at(t, 14.0))
    return {"psi_d": psi_d, "U_d": 0.5 + 0.0 * t, "z_d": 3.0 + step_at(t, 5.0),
            "psi": wrap(2.9 + 0.3 * np.sin(0.2 * t)), "r": 0.06 * np.cos(0.2 * t),
            "u": 0.4 + 0.1 * np.sin(0.25 * t), "z": 3.0 + 0.5 * np.sin(0.1 * t),
            "w": 0.05 * np.cos(0.1 * t), "r_d": 0.05 * np.sin(0.3 * t)}


def check_autopilot(table, result, _variables, params):
    # The errors are functions of the inputs only (README). Outputs change only in a step and
    # are computed from the inputs held over it: row 0 from the inputs at t_0, row k from those
    # at t_k-1. This pins the zero-order hold of each host, not only their agreement.
    held = {name: np.concatenate([column[:1], column[:-1]]) for name, column in table.items()}
    assert np.max(np.abs(result["heading_error"] - wrap(held["psi_d"] - held["psi"]))) < 1e-12
    assert np.max(np.abs(result["speed_error"] - (held["U_d"] - held["u"]))) < 1e-12
    assert np.max(np.abs(result["depth_error"] - (held["z_d"] - held["z"]))) < 1e-12
    # T_max_h (Real) reached the FMU: the horizontal thrusts saturate at it, not at 200 N
    horizontal = np.abs(np.concatenate([result["thrust_1"], result["thrust_2"]]))
    assert np.max(horizontal) == pytest.approx(params["T_max_h"], abs=1e-9)


CASES = (
    [Case("guidance.fmu", "guidance.fmu", guidance_params(4), guidance_inputs,
          guidance_constants(4, guidance_params(4)), check_guidance)]
    + [Case(f"guidance.fmu-{GUIDANCE_LAWS[law]}", "guidance.fmu", guidance_params(law),
            guidance_inputs, guidance_constants(law, guidance_params(law)), check_guidance)
       for law in (0, 1, 2, 3, 5)]
    + [Case(f"guidance_c.fmu-{GUIDANCE_LAWS[law]}", "guidance_c.fmu", guidance_params(law),
            guidance_inputs, guidance_constants(law, guidance_params(law)), check_guidance)
       for law in (0, 3, 4, 5)]
    + [Case("guidance_c_fmi3.fmu", "guidance_c_fmi3.fmu", guidance_params(4), guidance_inputs,
            guidance_constants(4, guidance_params(4)), check_guidance, FMI3_HOSTS)]
    + [Case("vehicle.fmu", "vehicle.fmu", VEHICLE_PARAMS, vehicle_inputs, {}, check_vehicle),
       Case("vehicle_c.fmu", "vehicle_c.fmu", VEHICLE_PARAMS, vehicle_inputs, {},
            check_vehicle),
       Case("vehicle_c_fmi3.fmu", "vehicle_c_fmi3.fmu", VEHICLE_PARAMS, vehicle_inputs, {},
            check_vehicle, FMI3_HOSTS),
       Case("kinematic_vehicle.fmu", "kinematic_vehicle.fmu", KINEMATIC_PARAMS,
            kinematic_inputs, {}, check_kinematic),
       Case("autopilot.fmu", "autopilot.fmu", AUTOPILOT_PARAMS, autopilot_inputs, {},
            check_autopilot),
       Case("autopilot_c.fmu", "autopilot_c.fmu", AUTOPILOT_PARAMS, autopilot_inputs, {},
            check_autopilot),
       Case("autopilot_c_fmi3.fmu", "autopilot_c_fmi3.fmu", AUTOPILOT_PARAMS,
            autopilot_inputs, {}, check_autopilot, FMI3_HOSTS)])


def test_every_project_fmu_has_a_cross_importer_case(built):
    assert set(built["fmus"]) <= {case.fmu for case in CASES}


@pytest.fixture(scope="module", params=CASES, ids=[case.id for case in CASES])
def runs(request, built, tmp_path_factory):
    """The case's input file written and read back, and its run in every host."""
    case = request.param
    fmu = built["fmus"][case.fmu]
    times = hosts.grid(STOP_S, STEP_S)
    generated = {"time": times, **case.inputs(times)}
    path = hosts.write_input_csv(tmp_path_factory.mktemp("inputs") / f"{case.id}.csv", generated)
    table = hosts.read_input_csv(path)
    for name, column in generated.items():
        assert np.array_equal(table[name], column), f"{name} did not survive the CSV file"
    outputs = hosts.names_of(fmu, "output")
    results = {host: hosts.HOSTS[host](fmu, case.params, table, STOP_S, STEP_S, outputs)
               for host in case.hosts}
    columns = {name: np.asarray(table[name]) for name in table.dtype.names}
    return case, fmu, columns, outputs, results


def test_the_csv_input_covers_every_input_of_the_fmu(runs):
    _case, fmu, table, _outputs, _results = runs
    assert set(table) - {"time"} == set(hosts.names_of(fmu, "input"))


def test_every_output_agrees_between_the_hosts(runs):
    case, fmu, _table, outputs, results = runs
    variables = hosts.model_variables(fmu)
    worst = []
    for (name_a, a), (name_b, b) in itertools.combinations(results.items(), 2):
        assert a["time"].shape == b["time"].shape == (round(STOP_S / STEP_S) + 1,)
        for output in outputs:
            difference = a[output] - b[output]
            if variables[output]["max"] == math.pi:   # wrapped angles: a +-pi flip is no error
                difference = wrap(difference)
            scale = np.maximum(1.0, np.maximum(np.abs(a[output]), np.abs(b[output])))
            error = np.abs(difference) / scale
            worst.append((float(np.max(error)), output, name_a, name_b, int(np.argmax(error))))
    largest = max(worst)
    assert largest[0] <= AGREEMENT, (
        f"{case.id}: {largest[1]} differs by {largest[0]:.3g} (relative above 1) between "
        f"{largest[2]} and {largest[3]} at t = {largest[4] * STEP_S:g} s")


def test_every_output_varies_or_has_its_documented_constant_value(runs):
    case, _fmu, _table, outputs, results = runs
    assert set(case.constant) <= set(outputs)
    for host, result in results.items():
        for output in outputs:
            values = result[output]
            assert np.all(np.isfinite(values)), f"{host}: {output} is not finite"
            if output in case.constant:
                assert np.all(values == pytest.approx(case.constant[output], abs=1e-12)), (
                    f"{host}: {output} should stay {case.constant[output]}")
            else:
                assert np.ptp(values) > VARIATION_FLOOR, (
                    f"{host}: {output} varies by only {np.ptp(values):.3g}")


def test_parameters_and_initial_inputs_reached_the_fmu_in_every_host(runs):
    case, fmu, table, _outputs, results = runs
    variables = hosts.model_variables(fmu)
    for host, result in results.items():
        try:
            case.check(table, result, variables, case.params)
        except AssertionError as error:
            raise AssertionError(f"{host}: {error}") from error


def test_libcosim_does_not_load_an_fmi3_fmu(built, tmp_path):
    """Why FMI3_HOSTS leaves libcosim out (and the README's table says no): libcosimpy, in a
    process of its own, runs the FMI 2.0 build of the native guidance, then fails on its FMI
    3.0 build (it crashes)."""
    pytest.importorskip("libcosimpy")
    script = (
        "import sys; sys.path.insert(0, {tests!r}); from support import hosts\n"
        "grid = hosts.grid(1.0, 0.05)\n"
        "table = hosts.read_input_csv(hosts.write_input_csv({csv!r}, {{'time': grid, "
        "**{{n: 0.0 * grid for n in ('x', 'y', 'psi', 'u', 'v')}}}}))\n"
        "hosts.run_libcosim({fmi2!r}, {{}}, table, 1.0, 0.05, ['psi_d'])\n"
        "print('FMI 2.0 ran', flush=True)\n"
        "hosts.run_libcosim({fmi3!r}, {{}}, table, 1.0, 0.05, ['psi_d'])\n"
    ).format(tests=str(Path(__file__).resolve().parents[1]), csv=str(tmp_path / "in.csv"),
             fmi2=str(built["fmus"]["guidance_c.fmu"]),
             fmi3=str(built["fmus"]["guidance_c_fmi3.fmu"]))
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert "FMI 2.0 ran" in run.stdout, run.stderr
    assert run.returncode != 0
