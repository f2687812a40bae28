"""The pieces of `orchestrator reproduce` against independent truths (fast: no FMU is run).

- the metrics against signals whose MAE, rates and deviations are known in closed form;
- the criteria evaluator against hand-made numbers on both sides of each threshold;
- the x_e sampling offset the report predicts against the plain guidance model driven by a
  vehicle that moves exactly along the path;
- the linearised loop (`loop_matrix`) against the plain-Python models of the three FMUs closed in
  the same Gauss-Seidel order as the master: growth rate and period of the unstable ELOS mode.
"""
import math

import numpy as np
import pytest

from orchestrator.core.errors import OrchestratorError
from orchestrator.studies import reproduce
from orchestrator.studies.reproduce import boundary, document
from orchestrator.studies.reproduce import criteria as criteria_module
from orchestrator.studies.reproduce import report as report_module

# ------------------------------------------------------------------ metrics


def synthetic_columns(t, **overrides):
    """Result columns of a run, every variable the metrics read; overrides replace some."""
    n = len(t)
    columns = {name: np.zeros(n) for name in (
        "guidance.x_e", "guidance.y_e", "guidance.beta_hat", "guidance.psi_d", "guidance.alpha",
        "autopilot.tau_N", "autopilot.tau_N_demand", "vehicle.beta", "vehicle.r", "vehicle.z",
        "vehicle.chi")}
    columns["vehicle.U"] = np.full(n, 0.5)
    columns["time"] = t
    columns.update(overrides)
    return columns


def test_mae_and_oscillation_measures_match_closed_forms():
    t = np.arange(0.0, 200.0 + 1e-9, 0.01)
    omega = 2.0 * math.pi / 10.0                    # 20 whole periods in 200 s
    columns = synthetic_columns(
        t, **{"guidance.y_e": 0.8 * np.sin(omega * t), "guidance.x_e": np.full(len(t), -0.03),
              "vehicle.r": 0.2 * np.sin(omega * t)})
    m = reproduce.run_metrics(columns)
    assert m["mae_y_e_m"] == pytest.approx(0.8 * 2.0 / math.pi, rel=1e-3)   # mean |sin| = 2/pi
    assert m["mae_x_e_m"] == pytest.approx(0.03, rel=1e-12)
    # std of a sinusoid over whole periods (the last 50 s are 5 periods): amplitude/sqrt(2)
    assert m["r_std_last_deg_s"] == pytest.approx(math.degrees(0.2 / math.sqrt(2.0)), rel=1e-3)
    assert m["max_abs_y_e_last_m"] == pytest.approx(0.8, rel=1e-4)


def test_saturation_fraction_counts_samples_where_the_demand_exceeds_the_realized_moment():
    t = np.arange(0.0, 10.0, 0.01)                  # 1000 samples
    demand = np.where(t < 2.5, 300.0, 100.0)        # first quarter above the 240 N.m limit
    realized = np.clip(demand, -240.0, 240.0)
    m = reproduce.run_metrics(synthetic_columns(
        t, **{"autopilot.tau_N_demand": demand, "autopilot.tau_N": realized}))
    assert m["tau_N_saturated_fraction"] == pytest.approx(0.25)
    assert m["mean_abs_tau_N_Nm"] == pytest.approx(0.25 * 240.0 + 0.75 * 100.0)


def test_sideslip_rate_is_the_largest_derivative_and_ignores_wrapping():
    t = np.arange(0.0, 60.0, 0.01)
    amplitude, omega = 0.7, 0.9                     # max rate 0.63 rad/s = 36.1 deg/s
    beta = amplitude * np.sin(omega * t)
    rate = reproduce.max_rate_deg_s(t, beta, np.ones(len(t), bool))
    assert rate == pytest.approx(math.degrees(amplitude * omega), rel=1e-3)
    # a steady rotation of 0.3 rad/s, wrapped to (-pi, pi]: the 2 pi jumps are not rates
    wrapped = np.remainder(0.3 * t + math.pi, 2.0 * math.pi) - math.pi
    assert reproduce.max_rate_deg_s(t, wrapped, np.ones(len(t), bool)) == pytest.approx(
        math.degrees(0.3), rel=1e-6)
    # samples at rest are left out (beta = atan2(v, u) means nothing there)
    spiky = beta.copy()
    spiky[100] += 1.0
    valid = np.ones(len(t), bool)
    valid[100] = False
    assert reproduce.max_rate_deg_s(t, spiky, valid) == pytest.approx(
        math.degrees(amplitude * omega), rel=1e-3)


# ------------------------------------------------------------------ criteria


def paper_like_runs(**changes):
    """Cases with exactly the paper's MAE, then the changes {case: (x_e, y_e)}."""
    cases = {c: {"mae_x_e_m": x, "mae_y_e_m": y} for c, (x, y) in reproduce.PAPER_MAE.items()}
    for key, (x, y) in changes.items():
        cases[int(key[1:])] = {"mae_x_e_m": x, "mae_y_e_m": y}
    return cases


def met(criteria):
    return {c["id"]: c["met"] for c in criteria}


def test_the_paper_itself_meets_every_criterion():
    cases = paper_like_runs()
    flags = met(reproduce.evaluate_criteria(cases, cases))
    assert all(flags.values()), flags


@pytest.mark.parametrize("changes, failing", [
    ({"c1": (0.031, 0.90), "c2": (0.0192, 0.95)}, {"ye_los_above_alos", "ye_los_within_25pct"}),
    ({"c2": (0.0192, 0.70)}, {"ye_alos_above_best_eso"}),        # ALOS below case 3's 0.7753
    ({"c6": (0.0139, 0.7682 * 1.21)}, {"ye_case6_within_20pct"}),
    ({"c6": (0.0139, 0.7682 * 1.19)}, set()),
    ({"c5": (0.0143, 0.7656 * 0.79)}, {"ye_case5_within_20pct"}),
    ({"c1": (0.031, 1.4261 * 1.26)}, {"ye_los_within_25pct"}),
    ({"c4": (0.3809 * 1.3, 0.8365)}, {"xe_case4_within_25pct"}),
    ({"c4": (0.09, 0.8365)}, {"xe_case4_within_25pct", "xe_case4_over_5x_others"}),  # < 5 x 0.031
])
def test_each_criterion_fails_exactly_where_its_threshold_is_crossed(changes, failing):
    cases = paper_like_runs(**changes)
    flags = met(reproduce.evaluate_criteria(cases, cases))
    assert {name for name, ok in flags.items() if not ok} == failing


def test_halving_criterion_measures_the_relative_change_of_every_mae():
    cases = paper_like_runs()
    halved = {c: dict(v) for c, v in cases.items()}
    halved[3]["mae_y_e_m"] *= 1.019
    flags = met(reproduce.evaluate_criteria(cases, halved))
    assert flags["halving_y_e_below_2pct"] and flags["halving_x_e_below_2pct"]
    halved[1]["mae_x_e_m"] *= 0.97
    flags = met(reproduce.evaluate_criteria(cases, halved))
    assert flags["halving_y_e_below_2pct"] and not flags["halving_x_e_below_2pct"]


# ------------------------------------------------------------------ sampling offset of x_e


@pytest.mark.parametrize("step", [0.01, 0.005, 0.02])
def test_predicted_x_e_sampling_offset_matches_the_guidance_model(step):
    """A vehicle moving exactly along a straight path at U; in the master's Gauss-Seidel order the
    guidance sees the position at the end of each step. Its x_e settles at the offset the report
    uses to explain the step dependence of the x_e MAE."""
    from auh_guidance_model import GuidanceModel
    speed = reproduce.CIRCLE_SPEED_M_S
    guidance = GuidanceModel({"law": 0, "path": "line(0, 0, 1000, 0)", "kappa": 10.0})
    assert guidance.dt_internal == reproduce.GUIDANCE_DT_INTERNAL_S
    inputs = {"x": 0.0, "y": 0.0, "psi": 0.0, "u": speed, "v": 0.0}
    guidance.start(inputs)
    steps = int(round(20.0 / step))
    for k in range(1, steps + 1):
        inputs["x"] = speed * k * step
        guidance.step(inputs, step)
    assert guidance.outputs["x_e"] == pytest.approx(reproduce.sampling_offset_m(step), rel=0.02)


# ------------------------------------------------------------------ the linearised loop


def closed_loop_on_a_line(guidance_params, y0, stop, step=0.01):
    """The plain models of vehicle, guidance and autopilot in the master's Gauss-Seidel order
    (vehicle, guidance, autopilot; the vehicle uses the forces of the previous step) on the
    straight path northwards; returns (t, y_e)."""
    from auh_autopilot_model import AutopilotModel
    from auh_guidance_model import GuidanceModel
    from auh_vehicle_model import VehicleModel
    speed = reproduce.CIRCLE_SPEED_M_S
    vehicle = VehicleModel({"y0": y0, "u0": speed})
    guidance = GuidanceModel(dict(guidance_params, path="line(0, 0, 1000, 0)", U_ref=speed))
    autopilot = AutopilotModel({})
    vehicle.start({"tau_X": 0.0, "tau_Z": 0.0, "tau_N": 0.0})
    v, g, a = vehicle.outputs, guidance.outputs, autopilot.outputs

    def guidance_inputs():
        return {name: v[name] for name in ("x", "y", "psi", "u", "v")}

    def autopilot_inputs():
        return {"psi_d": g["psi_d"], "U_d": g["U_d"], "z_d": g["z_d"], "psi": v["psi"],
                "r": v["r"], "u": v["u"], "z": v["z"], "w": v["w"], "r_d": 0.0}

    guidance.start(guidance_inputs())
    autopilot.start(autopilot_inputs())
    n = int(round(stop / step))
    y_e = np.empty(n + 1)
    y_e[0] = g["y_e"]
    for k in range(1, n + 1):
        vehicle.step({"tau_X": a["tau_X"], "tau_Z": a["tau_Z"], "tau_N": a["tau_N"]}, step)
        guidance.step(guidance_inputs(), step)
        autopilot.step(autopilot_inputs(), step)
        y_e[k] = g["y_e"]
    return np.arange(n + 1) * step, y_e


def growth_and_period(t, signal, t_from):
    """Growth rate [1/s] from a least-squares line through log of the positive peaks after
    t_from, and the mean period [s] between them."""
    peaks = [i for i in range(1, len(signal) - 1) if t[i] >= t_from
             and signal[i] > 0 and signal[i] >= signal[i - 1] and signal[i] > signal[i + 1]]
    times = t[peaks]
    slope = np.polyfit(times, np.log(signal[peaks]), 1)[0]
    return slope, float(np.mean(np.diff(times)))


@pytest.mark.parametrize("eso_heading, stop, t_from", [(0, 45.0, 10.0), (1, 70.0, 15.0)])
def test_linearised_loop_predicts_the_unstable_mode_of_elos(built, project, eso_heading, stop,
                                                           t_from):
    """ELOS k = 2 (as in the paper's discussion of case 4 with kappa = 10), started 1e-6 m off a
    straight path: in the simulated loop the cross-track error grows as the dominant mode of
    `loop_matrix` says (the amplitude stays far below where the torque or the atan saturate)."""
    params = {"law": 3, "k_eso": 2.0, "kappa": 10.0, "Delta": 2.0, "eso_heading": eso_heading}
    t, y_e = closed_loop_on_a_line(params, 1e-6, stop)
    assert np.max(np.abs(y_e)) < 0.05   # still linear
    growth, period = growth_and_period(t, y_e, t_from)
    mode = reproduce.dominant_mode(reproduce.loop_matrix(
        reproduce.plant_parameters(project.build_dir), "ELOS", reproduce.CIRCLE_SPEED_M_S,
        reproduce.CIRCLE_DELTA_M, k_eso=2.0, eso_heading=eso_heading))
    assert mode["growth_rate_1_s"] > 0.0
    assert growth == pytest.approx(mode["growth_rate_1_s"], rel=0.05)
    assert period == pytest.approx(mode["period_s"], rel=0.02)


def test_linearised_loop_is_stable_for_los_and_for_a_slow_eso(built, project):
    plant = reproduce.plant_parameters(project.build_dir)
    speed, lookahead = reproduce.CIRCLE_SPEED_M_S, reproduce.CIRCLE_DELTA_M
    # a slow ESO: k = 0.05 1/s, below the boundary of the default plant (about 0.075 1/s,
    # test_linear_boundary_is_where_the_dominant_mode_crosses_zero); ILOS with sigma = 0.1 m/s
    # (the guidance's default 0.2 grows at +0.012 1/s on the envelope plant, as it did not on
    # the mixed_bodies plant: its gains are to be chosen again for this plant)
    for law, kwargs in (("LOS", {}), ("ALOS", {"l_alos": 0.005}), ("ILOS", {"sigma_ilos": 0.1}),
                        ("ELOS", {"k_eso": 0.05}), ("IELOS", {"k_eso": 0.05})):
        mode = reproduce.dominant_mode(reproduce.loop_matrix(plant, law, speed, lookahead,
                                                             **kwargs))
        assert mode["growth_rate_1_s"] < 0.0, law


@pytest.mark.parametrize("law", ["ELOS", "IELOS"])
def test_linear_boundary_is_where_the_dominant_mode_crosses_zero(built, project, law):
    plant = reproduce.plant_parameters(project.build_dir)
    k_star = boundary.linear_boundary(plant, law)
    assert boundary.growth(plant, law, 0.99 * k_star) < 0.0 < boundary.growth(plant, law,
                                                                            1.01 * k_star)


def test_measured_boundary_is_the_zero_of_the_line_through_the_two_points():
    points = [{"coordinates": [0.09], "growth_rate_1_s": -0.002},
              {"coordinates": [0.11], "growth_rate_1_s": 0.006}]
    assert boundary.measured_boundary(points) == pytest.approx(0.095, rel=1e-12)
    points[0]["growth_rate_1_s"] = None            # undecided: no boundary
    assert math.isnan(boundary.measured_boundary(points))
    points[0]["growth_rate_1_s"] = 0.001           # both unstable: not bracketed
    assert math.isnan(boundary.measured_boundary(points))


def convergence_report(mae_of_step, step=0.01):
    """The items x_e_convergence reads, from a function of the step h [s]."""
    return {"cases": {"1": {"mae_x_e_m": mae_of_step(step)}},
            "halved": {"1": {"mae_x_e_m": mae_of_step(step / 2.0)}},
            "step_convergence": {f"1/{f:g}": {"mae_x_e_m": mae_of_step(step * f)}
                                 for f in (2.0, 0.25, 0.125)}}


@pytest.mark.parametrize("order", [1.0, 2.0])
def test_x_e_convergence_finds_the_order_and_extrapolates_a_first_order_error(order):
    """e(h) = e0 + C h^p: the observed order over the finest three steps is p; at p = 1 the
    Richardson value 2 e(h/8) - e(h/4) is e0 exactly."""
    error = lambda h: 0.0018 + 0.3 * h ** order
    result = report_module.x_e_convergence(convergence_report(error), 0.01)
    assert result["steps_s"] == pytest.approx([0.02, 0.01, 0.005, 0.0025, 0.00125])
    assert result["observed_order"] == pytest.approx(order, rel=1e-9)
    if order == 1.0:
        assert result["extrapolated_m"] == pytest.approx(0.0018, rel=1e-9)


def new_criteria_report(**changes):
    """A report whose issue-16 criteria all hold, with `changes` applied (dotted keys)."""
    near = {str(c): {"mae_y_e_m": reproduce.PAPER_MAE[c][1]} for c in (1, 2, 3, 5, 6)}
    lag = {"1": {"mae_y_e_m": 1.4}, "2": {"mae_y_e_m": 1.3}, "3": {"mae_y_e_m": 0.7},
           "5": {"mae_y_e_m": 0.75}, "6": {"mae_y_e_m": 0.8}}
    cases = {str(c): {"mae_y_e_m": 1.0, "mae_x_e_m": 0.01} for c in reproduce.CASES}
    paper_point = {"k": 2.0, "growth_rate_1_s": 0.2, "period_s": 13.0,
                   "linear_growth_rate_1_s": 0.2, "linear_period_s": 13.0}
    report = {"near_ideal": near, "paper_lag": lag, "cases": cases,
              "halved": {c: dict(v) for c, v in cases.items()},
              "x_e_convergence": {"observed_order": 1.0, "extrapolated_m": 0.0018},
              "boundary": {"IELOS": {"linear_boundary_k": 0.075, "measured_boundary_k": 0.075,
                                     "paper_k": [paper_point]}},
              "long": {"1": {"mae_y_e_last_m": 0.6, "simulated_time_s": 600.0},
                       "2": {"mae_y_e_last_m": 0.3, "simulated_time_s": 600.0}}}
    for key, value in changes.items():
        *path, last = key.split(".")
        node = report
        for part in path:
            node = node[part]
        node[last] = value
    return report


@pytest.mark.parametrize("changes, failing", [
    ({}, set()),
    ({"near_ideal.5.mae_y_e_m": 0.7656 * 1.11}, {"near_ideal_case5_within_10pct"}),
    ({"near_ideal.5.mae_y_e_m": 0.7656 * 1.09}, set()),
    ({"paper_lag.2.mae_y_e_m": 1.5}, {"paper_lag_ranking"}),       # ALOS above LOS
    ({"paper_lag.2.mae_y_e_m": 0.79}, {"paper_lag_ranking"}),      # ALOS below an ESO law
    ({"x_e_convergence.observed_order": 2.0}, {"xe_first_order_in_h"}),
    ({"halved.3.mae_y_e_m": 1.021}, {"halving_y_e_below_2pct"}),
    ({"boundary.IELOS.measured_boundary_k": 0.075 * 1.06}, {"boundary_ielos_within_5pct"}),
    ({"boundary.IELOS.paper_k": [{"k": 2.0, "growth_rate_1_s": 0.2, "period_s": 13.0 * 1.06,
                                  "linear_growth_rate_1_s": 0.2, "linear_period_s": 13.0}]},
     {"limit_cycle_mode_ielos_within_5pct"}),
    ({"long.2.mae_y_e_last_m": 0.61}, {"alos_long_run_below_los"}),
])
def test_each_new_criterion_fails_exactly_where_its_threshold_is_crossed(changes, failing):
    flags = met(criteria_module.evaluate_new_criteria(new_criteria_report(**changes)))
    assert {name for name, ok in flags.items() if not ok} == failing


def test_old_criteria_name_their_replacement_and_the_reason():
    cases = paper_like_runs()
    for criterion in reproduce.evaluate_criteria(cases, cases):
        if criterion["replaced"]:
            assert criterion["reason"], criterion["id"]
        else:
            assert criterion["id"] in ("xe_case4_over_5x_others", "halving_y_e_below_2pct")


# ------------------------------------------------------------------ the document's blocks


def test_document_blocks_are_replaced_and_their_figures_pointed_beside_it():
    text = ("# Title\nprose\n<!-- BEGIN reproduce:table -->\nold numbers\n"
            "<!-- END reproduce:table -->\nmore prose ![kept](other.png)\n")
    blocks = {"table": ["| a |", "|---|", "| 1 |", "", "![fig](fig_x.png)"]}
    updated = document.render_blocks(text, blocks)
    assert "old numbers" not in updated and "| 1 |" in updated
    assert "![fig](reproduction/fig_x.png)" in updated
    assert updated.startswith("# Title\nprose\n") and "![kept](other.png)" in updated
    assert document.block_names(updated) == ["table"]
    assert document.render_blocks(updated, blocks) == updated        # idempotent
    with pytest.raises(OrchestratorError, match="block"):
        document.render_blocks(text, {})


def test_alos_adaptation_time_is_the_slow_root_of_its_linearisation():
    """s^2 + (U/Delta) s + l U^2: for l U Delta^2 << 1 the slow root is about l U Delta."""
    time_s = reproduce.alos_adaptation_time_s(0.005, 0.5, 2.0)
    assert time_s == pytest.approx(1.0 / (0.005 * 0.5 * 2.0), rel=0.03)


# ------------------------------------------------------------------ one set of run measures


def test_each_study_keeps_its_own_window_of_the_shared_measures():
    """`simulate`/`compare` measure after a settling time from the start, the reproduction over
    the last 50 s: on y_e = t/100 m over 0..200 s the settled MAE after 50 s is the mean of
    0.5..2 (1.25 m), the last-50-s MAE the mean of 1.5..2 (1.75 m), max |y_e| 2 m in both."""
    from orchestrator.studies import measures
    t = np.arange(0.0, 200.0 + 1e-9, 0.01)
    columns = synthetic_columns(t, **{"guidance.y_e": t / 100.0,
                                      "vehicle.r": np.where(t < 140.0, 0.0, 0.1)})
    summary = measures.summarize(columns, 50.0)
    metrics = reproduce.run_metrics(columns)
    assert summary["mae_y_e_settled_m"] == pytest.approx(1.25, rel=1e-4)
    assert metrics["mae_y_e_last_m"] == pytest.approx(1.75, rel=1e-4)
    assert summary["mae_y_e_m"] == metrics["mae_y_e_m"] == pytest.approx(1.0, rel=1e-4)
    assert summary["max_abs_y_e_settled_m"] == metrics["max_abs_y_e_last_m"]
    assert metrics["max_abs_y_e_last_m"] == pytest.approx(2.0, rel=1e-12)
    # r steps to 0.1 rad/s at 140 s: constant over the last 50 s; after 50 s, 40 % of the
    # samples at 0.1, so its std is 0.1 sqrt(0.4 x 0.6)
    assert metrics["r_std_last_deg_s"] == pytest.approx(0.0, abs=1e-9)
    settled_std = measures.yaw_rate_std_deg_s(columns, measures.after_settling(50.0))
    assert settled_std == pytest.approx(math.degrees(0.1 * math.sqrt(0.4 * 0.6)), rel=1e-3)


def test_series_for_figures_are_downsampled_by_period_or_by_count():
    from orchestrator.studies import measures
    t = np.arange(0.0, 10.0, 0.01)                  # 1000 samples
    columns = synthetic_columns(t, **{"guidance.y_e": t})
    series = {"y_e": measures.Y_E, "nosuch": measures.Column("nosuch", "guidance")}
    by_period = measures.downsampled(columns, series,
                                     measures.stride_for_period(columns, 0.1))
    assert len(by_period["time"]) == 100 and by_period["y_e"][1] == pytest.approx(0.1)
    assert "nosuch" not in by_period
    by_count = measures.downsampled(columns, series, measures.stride_for_points(columns, 300))
    assert len(by_count["time"]) == 250            # every 4th: no more than 300
    assert measures.downsampled({}, series, 1) == {}


def test_workers_below_one_is_the_same_bad_input_for_compare_and_reproduce(tmp_path):
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    for command in (["reproduce", "--quick"], ["compare", "ssp/circle.ssp"]):
        run = subprocess.run([sys.executable, "-m", "orchestrator", *command, "--workers", "0",
                              "-o", str(tmp_path / command[0])], cwd=root,
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 2, run.stderr
        assert "error: --workers: must be >= 1 (value: 0)" in run.stderr
        assert not (tmp_path / command[0]).exists()


def test_the_report_is_not_assembled_without_every_run(monkeypatch):
    """A run that did not report (its worker process died: the campaign's row says so) stops
    the report with a SimulationError naming the run, not a traceback while the report is
    assembled."""
    from orchestrator.core import campaign
    from orchestrator.core.errors import SimulationError
    from orchestrator.studies.reproduce import running

    def died(plan, _task, **_options):
        return campaign.CampaignResult([{**run.values, "key": "k", "status": "failed",
                                         "error": "its worker process died while running it"}
                                        for run in plan], False, 0)
    monkeypatch.setattr(running.campaign, "run_campaign", died)
    with pytest.raises(SimulationError, match="did not report: circle:case1 .its worker"):
        running.run_all([reproduce.RunSpec("circle", "case1")], campaign.Cluster(1),
                        {"circle": "ssp/circle.ssp"}, log=lambda _m: None)
