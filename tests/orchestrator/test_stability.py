"""`orchestrator stability`: the dominant mode of small deviations, computed through the FMUs.

Truths: for the fit, sums of exponentials written down here; for the map, the analytic
linearisation of the guidance-autopilot-plant loop on a straight path (`loop_matrix`,
orchestrator/studies/reproduce/analysis.py), at points on both sides of the stability boundary,
with the ESO on psi_d and on psi; on the C plant, the same map on the Python plant (the two
plants agree to 1e-15, tests/vehicle_c)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from orchestrator.core.errors import ParameterError
from orchestrator.studies import mode_fit, stability
from orchestrator.studies.reproduce import analysis

LINE = "guidance.path=line(0, 0, 1000, 0)"   # northwards through the circle's start point
SPEED, LOOKAHEAD = 0.5, 5.0                   # the recommended sets' U_ref and Delta
DELTA = f"guidance.Delta={LOOKAHEAD!r}"       # given, so the tests do not hang on the set's


# ------------------------------------------------------------------ the fit alone

@pytest.mark.parametrize("rate, period", [(0.05, 16.3), (-0.03, 12.0), (0.55, 6.5)])
def test_the_fit_finds_the_dominant_mode_of_a_sum_of_exponentials(rate, period):
    t = np.arange(0.0, 60.0, 0.01)
    deviation = 1e-7 * (np.exp(rate * t) * np.cos(2 * np.pi / period * t + 0.3)
                        + 3 * np.exp(-0.5 * t) * np.cos(1.3 * t) + 2 * np.exp(-0.2 * t))
    fit = mode_fit.fit_dominant_mode(t, deviation, fit_from_s=5.0, linear_limit=1e-3,
                                     noise_floor=1e-20)
    assert fit.undecided is None
    assert fit.growth_rate_1_s == pytest.approx(rate, rel=1e-6)
    assert fit.period_s == pytest.approx(period, rel=1e-6)


def test_the_fit_stops_where_the_deviation_leaves_the_linear_range():
    t = np.arange(0.0, 60.0, 0.01)
    deviation = 1e-7 * np.exp(0.55 * t) * np.cos(t)
    fit = mode_fit.fit_dominant_mode(t, deviation, fit_from_s=5.0, linear_limit=1e-3,
                                     noise_floor=1e-20)
    beyond = t[np.argmax(np.abs(deviation) > 1e-3)]   # the first sample past the limit
    assert np.log(1e4) / 0.55 <= beyond                # |cos| <= 1: not before 16.7 s
    assert beyond - 0.2 < fit.window_s[1] < beyond     # samples every 0.1 s, up to it
    assert fit.growth_rate_1_s == pytest.approx(0.55, rel=1e-6)


def test_a_window_too_short_is_undecided():
    t = np.arange(0.0, 10.0, 0.01)
    fit = mode_fit.fit_dominant_mode(t, 1e-7 * np.exp(2.0 * t), fit_from_s=5.0,
                                     linear_limit=1e-3, noise_floor=1e-20)
    assert fit.growth_rate_1_s is None and "only" in fit.undecided


@pytest.mark.parametrize("text", ["guidance.k_eso", "k_eso=1,2", "guidance.k_eso=1,x",
                                  "guidance.k_eso=1,1", "guidance.k_eso=nan",
                                  "guidance.k_eso=1:2:0", "guidance.k_eso=0:1:3:log"])
def test_a_bad_grid_is_refused(text):
    with pytest.raises(ParameterError, match="--grid"):
        stability.parse_grid(text)


def test_a_map_takes_the_grid_grammar_of_every_campaign():
    """The ranges of `sweep` name a map's axis too, with the same values."""
    ranged = stability.parse_grid("guidance.k_eso=0.1:0.4:4")
    assert ranged.name == "guidance.k_eso" and ranged.values[0] == 0.1 and ranged.values[-1] == 0.4
    assert ranged.values == pytest.approx((0.1, 0.2, 0.3, 0.4), rel=1e-12)
    logged = stability.parse_grid("guidance.k_eso=0.01:1:3:log")
    assert logged.name == "guidance.k_eso" and logged.values[0] == 0.01
    assert logged.values[-1] == 1.0 and logged.values[1] == pytest.approx(0.1, rel=1e-12)


# ------------------------------------------------------------------ through the FMUs

def predicted(project, k_eso, eso_heading, bandwidth=0.0):
    plant = analysis.plant_parameters(project.build_dir,
                                      autopilot_overrides={"heading_bandwidth": bandwidth})
    return analysis.dominant_mode(analysis.loop_matrix(plant, "IELOS", SPEED, LOOKAHEAD,
                                                       k_eso=k_eso, eso_heading=eso_heading))


@pytest.fixture(scope="module")
def circle_map(built, tmp_path_factory):
    """IELOS on a straight path, Delta = 5 m: k = 0.05, 0.1 (stable) and 0.5 (unstable), ESO on
    psi_d and on psi (loop_matrix: -0.038, -0.020, +0.043 1/s on psi_d; -0.036, -0.019, +0.018
    on psi)."""
    return stability.stability(
        built["ssp"]["circle"], [stability.parse_grid("guidance.k_eso=0.05,0.1,0.5"),
                                 stability.parse_grid("guidance.eso_heading=0,1")],
        output_dir=tmp_path_factory.mktemp("map"), parameter_set="ielos", overrides=[LINE, DELTA],
        stop_time=60.0, log=lambda _m: None)


@pytest.mark.slow
def test_the_map_agrees_with_the_linearised_loop_on_both_sides_of_the_boundary(project,
                                                                               circle_map):
    verdicts = set()
    for point in circle_map["points"]:
        k_eso, eso_heading = point["coordinates"]
        mode = predicted(project, k_eso, int(eso_heading))
        assert point["growth_rate_1_s"] == pytest.approx(mode["growth_rate_1_s"], rel=0.05), \
            point
        if mode["period_s"] is None:
            assert point["period_s"] is None, point
        else:
            assert point["period_s"] == pytest.approx(mode["period_s"], rel=0.05), point
        assert point["verdict"] == ("stable" if mode["growth_rate_1_s"] < 0 else "unstable")
        verdicts.add((point["verdict"], eso_heading))
    assert verdicts == {("stable", 0), ("unstable", 0), ("stable", 1), ("unstable", 1)}


@pytest.mark.slow
def test_the_map_follows_the_heading_bandwidth(built, project, tmp_path):
    """The second axis: a faster heading loop makes k = 0.3 on psi_d stable (loop_matrix at
    Delta = 5 m: +0.019 1/s at wn = 1, -0.025 at wn = 3)."""
    report = stability.stability(
        built["ssp"]["circle"], [stability.parse_grid("autopilot.heading_bandwidth=1,3")],
        output_dir=tmp_path, parameter_set="ielos",
        overrides=[LINE, DELTA, "guidance.k_eso=0.3", "guidance.eso_heading=0"], stop_time=60.0,
        log=lambda _m: None)
    for point in report["points"]:
        mode = predicted(project, 0.3, 0, point["coordinates"][0])
        assert point["growth_rate_1_s"] == pytest.approx(mode["growth_rate_1_s"], rel=0.05)
        assert point["period_s"] == pytest.approx(mode["period_s"], rel=0.05)
    assert [p["verdict"] for p in report["points"]] == ["unstable", "stable"]


@pytest.mark.slow
def test_the_outputs_are_written(circle_map, tmp_path):
    # the fixture's folder is not returned: write one more, small, from the same report
    from orchestrator.studies.stability_figure import write_map
    assert write_map(circle_map, tmp_path) == "stability.png"
    assert (tmp_path / "stability.png").stat().st_size > 1000
    assert "| growth [1/s] |" in stability.markdown(circle_map, "stability.png")


@pytest.mark.slow
def test_the_c_plant_gives_the_python_plants_map(built, circle_map, tmp_path):
    """The same map on ssp/circle_c.ssp (the plant compiled from C): nothing in the study
    knows which plant runs."""
    report = stability.stability(
        built["ssp"]["circle_c"], [stability.parse_grid("guidance.k_eso=0.5")],
        output_dir=tmp_path, parameter_set="ielos",
        overrides=[LINE, DELTA, "guidance.eso_heading=0"],
        stop_time=60.0, log=lambda _m: None)
    python = next(p for p in circle_map["points"] if p["coordinates"] == [0.5, 0.0])
    assert report["points"][0]["growth_rate_1_s"] == pytest.approx(python["growth_rate_1_s"],
                                                                   rel=1e-6)


@pytest.mark.slow
def test_the_kinematic_plant_is_mapped_the_same_way(built, tmp_path):
    """ssp/circle_kinematic.ssp: no autopilot, the guidance drives a first-order heading lag.
    The command is the same; each point is decided and written as JSON (there is no analytic
    linearisation of this loop in the project to compare with)."""
    run = subprocess.run(
        [sys.executable, "-m", "orchestrator", "stability", str(built["ssp"]["circle_kinematic"]),
         "-p", "ielos", "--set", LINE, "--set", "guidance.k_eso=0.1", "--grid",
         "vehicle.T_psi=0.5,2.5", "--stop-time", "60", "-o", str(tmp_path)],
        capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    report = json.loads((tmp_path / "stability.json").read_text())
    assert all(p["verdict"] in ("stable", "unstable") for p in report["points"]), report
    assert all(np.isfinite(p["growth_rate_1_s"]) for p in report["points"])
    assert "vehicle.T_psi" in run.stdout


@pytest.mark.slow
def test_a_limit_cycle_from_the_start_is_undecided(built, tmp_path):
    """Case 6 from the circle's centre: the first run is in its limit cycle over the window, so
    the difference measures the cycle, not the stability of path following."""
    report = stability.stability(
        built["ssp"]["circle"], [stability.parse_grid("guidance.k_eso=2")],
        output_dir=tmp_path, parameter_set="case6", stop_time=90.0, fit_from_s=50.0,
        log=lambda _m: None)
    point = report["points"][0]
    assert point["verdict"] == "undecided" and "not steady" in point["note"], point


def test_an_unknown_axis_or_perturbation_is_bad_input_before_any_run(built, tmp_path):
    for axes, perturbation, fragment in (
            (["guidance.k_esso=0.1"], stability.DEFAULT_PERTURBATION, "k_esso"),
            (["guidance.k_eso=0.1"], "vehicle.nope=1e-7", "vehicle.nope"),
            (["guidance.law=0.5"], stability.DEFAULT_PERTURBATION, "integer"),
            (["guidance.k_eso=0.1"], "guidance.law=1", "must be a Real")):
        with pytest.raises(ParameterError, match=fragment):
            stability.stability(built["ssp"]["circle"], [stability.parse_grid(a) for a in axes],
                                output_dir=tmp_path, perturbation=perturbation,
                                log=lambda _m: None)
    assert not (tmp_path / "stability.json").exists()


def test_the_analysis_places_the_heading_gains_as_the_autopilot_does(project):
    import auh_autopilot_model as ap
    for bandwidth, damping in ((0.5, 1.0), (2.0, 0.7)):
        params = dict(ap.DEFAULT_PARAMETERS, heading_bandwidth=bandwidth,
                      heading_damping=damping)
        fmu = ap.heading_gains(params)
        ours = analysis.placed_heading_gains(params)
        assert (ours["Kp"], ours["Ki"], ours["Kd"]) == pytest.approx(tuple(fmu), rel=1e-12)


# ------------------------------------------------------------------ the demand check

LIMIT = "tau_N_demand=2*autopilot.arm_y*autopilot.T_max_h"


@pytest.mark.slow
def test_the_demand_check_matches_the_torque_a_known_error_asks_by_hand(built, tmp_path):
    """LOS started 1 m beside the straight path, heading along it: at t = 0 the guidance asks
    psi_d = -atan(1 m / Delta) and the heading PID (r = 0, integral 0) demands
    Kp atan(1/Delta), Kp = Iz (wn^2 + 2 zeta wn p) = 1.2 Iz wn^2 at zeta = 1, p = wn/10; after
    t = 0 the error falls and the derivative term opposes, so that is the peak. The limit is
    2 arm_y T_max_h, read from the run: with T_max_h = 150 N it is 180 N.m, not 240. Delta is
    the paper's 2 m here."""
    lookahead = 2.0
    import auh_autopilot_model as ap
    inertia = ap.DEFAULT_PARAMETERS["heading_design_inertia"]
    report = stability.stability(
        built["ssp"]["circle"], [stability.parse_grid("autopilot.heading_bandwidth=0.8,1.3")],
        output_dir=tmp_path, parameter_set="los",
        overrides=[LINE, f"guidance.Delta={lookahead!r}", "autopilot.T_max_h=150"],
        stop_time=30.0, log=lambda _m: None,
        demand=stability.parse_demand_check(LIMIT, ["vehicle.y0=1"]))
    assert report["demand_check"]["start"] == ["vehicle.y0=1"]
    for point, bandwidth in zip(report["points"], (0.8, 1.3)):
        by_hand = 1.2 * inertia * bandwidth ** 2 * np.arctan(1.0 / lookahead)
        demand = point["demand"]
        assert demand["limit"] == pytest.approx(2 * 0.6 * 150.0, rel=1e-12)
        assert demand["peak"] == pytest.approx(by_hand, rel=1e-6), point
        assert demand["at_s"] == 0.0
        assert demand["ratio"] == pytest.approx(by_hand / 180.0, rel=1e-6)
        assert demand["within_limit"] == (by_hand <= 180.0)
    # 119 N.m at 0.8 rad/s is within, 314 N.m at 1.3 beyond: the table says which
    assert [p["demand"]["within_limit"] for p in report["points"]] == [True, False]
    assert "(beyond)" in stability.format_table(report)
    assert (tmp_path / "stability.png").stat().st_size > 1000   # drawn with the beyond marks


@pytest.mark.parametrize("limit, start, fragment", [
    ("tau_N_demand", ["vehicle.y0=1"], "--demand-limit"),
    ("tau_N_demand=240", ["vehicle.y0=1"], "--demand-limit"),
    ("tau_N_demand=2*arm_y", ["vehicle.y0=1"], "--demand-limit"),
    (LIMIT, [], "--demand-start")])
def test_a_bad_demand_check_is_refused(limit, start, fragment):
    with pytest.raises(ParameterError, match=fragment):
        stability.parse_demand_check(limit, start)


def test_a_demand_of_no_component_is_bad_input_before_any_run(built, tmp_path):
    for limit, fragment in (("tau_Q_demand=2*autopilot.arm_y", "tau_Q_demand"),
                            ("tau_N_demand=2*autopilot.arm_z", "autopilot.arm_z")):
        with pytest.raises(ParameterError, match=fragment):
            stability.stability(built["ssp"]["circle"],
                                [stability.parse_grid("guidance.k_eso=0.1")],
                                output_dir=tmp_path, log=lambda _m: None,
                                demand=stability.parse_demand_check(limit, ["vehicle.y0=1"]))
    assert not (tmp_path / "stability.json").exists()


def test_a_marked_set_is_placed_at_its_own_values(built):
    """Each case has its own SSD in the archive (one binding per component): a mark is placed
    where its own set puts it (ssp/circle/resources/guidance_case6.ssv: k = 2 on psi_d;
    guidance_ielos.ssv: 0.05 on psi), not at the default set's values."""
    layout = stability.plan(
        built["ssp"]["circle"], [stability.parse_grid("guidance.k_eso=0.5"),
                                 stability.parse_grid("guidance.eso_heading=0,1")],
        parameter_set="ielos", overrides=(), marks=("case6", "case3", "ielos"),
        perturbation=stability.DEFAULT_PERTURBATION, observed="y_e",
        settings={"stop_time": None, "step_size": None, "algorithm": "gauss-seidel"},
        fit_from_s=5.0)
    assert [m.coordinates for m in layout.marks] == [(2.0, 0.0), (10.0, 0.0), (0.05, 1.0)]
    assert [p.coordinates for p in layout.points] == [(0.5, 0.0), (0.5, 1.0)]


@pytest.mark.slow
def test_the_pools_recommended_ielos_decays_as_the_linearised_pool_loop_says(built, project,
                                                                            tmp_path):
    """ssp/pool.ssp, the recommended `ielos` (its own Delta, k_eso and ESO on psi, read from the
    set), on a straight path through the start point at the pool's 0.3 m/s and 4 m depth:
    the FMUs' dominant mode agrees with `loop_matrix` on the pool's vehicle values within 5 %,
    and it decays."""
    from orchestrator import api
    sets = {(s["component"], s["name"]): {k: float(v) for k, v in s["values"].items()
                                          if k != "path"}
            for s in api.inspect(built["ssp"]["pool"])["parameter_sets"]}
    guidance, vehicle = sets[("guidance", "ielos")], sets[("vehicle", "pool")]
    report = stability.stability(
        built["ssp"]["pool"], [stability.parse_grid(f"guidance.k_eso={guidance['k_eso']!r}")],
        output_dir=tmp_path, parameter_set="ielos",
        overrides=["guidance.path=line(10, 0, 1000, 0)", "vehicle.u0=0.3", "vehicle.z0=4"],
        stop_time=120.0, log=lambda _m: None)
    plant = analysis.plant_parameters(project.build_dir, vehicle)
    mode = analysis.dominant_mode(analysis.loop_matrix(
        plant, "IELOS", guidance["U_ref"], guidance["Delta"], k_eso=guidance["k_eso"],
        eso_heading=int(guidance["eso_heading"]), h_td=guidance["h_td"]))
    point = report["points"][0]
    assert point["growth_rate_1_s"] == pytest.approx(mode["growth_rate_1_s"], rel=0.05), point
    assert point["verdict"] == "stable" and mode["growth_rate_1_s"] < 0
