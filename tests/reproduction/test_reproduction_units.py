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

from orchestrator.studies import reproduce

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
    # a slow ESO: k = 0.05 1/s, below the boundary of the default plant (about 0.075 1/s);
    # ILOS with sigma = 0.1 m/s (the guidance's default 0.2 grows at +0.012 1/s on the envelope
    # plant, as it did not on the mixed_bodies plant: its gains are to be chosen again for it)
    for law, kwargs in (("LOS", {}), ("ALOS", {"l_alos": 0.005}), ("ILOS", {"sigma_ilos": 0.1}),
                        ("ELOS", {"k_eso": 0.05}), ("IELOS", {"k_eso": 0.05})):
        mode = reproduce.dominant_mode(reproduce.loop_matrix(plant, law, speed, lookahead,
                                                             **kwargs))
        assert mode["growth_rate_1_s"] < 0.0, law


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
