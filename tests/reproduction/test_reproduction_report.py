"""The reproduction report, checked from the numbers it writes (report.json) and what it says
(report.md).

The session fixture runs `python -m orchestrator reproduce --quick` (about 2.5 minutes on two
cores: the six cases and their step halving at full length, fewer sweep points, currents and
pool starts). To check a report made beforehand (CI runs the command once, keeps the report as
an artifact and runs these tests on it), set AUH_REPRODUCTION_REPORT to its report.json.

What is checked:
- the paper's numbers in the report are the paper's (paper Tables 5, 7), each ratio is ours/paper;
- every first criterion is recomputed here from the MAE and must carry the flag the report
  gives it; the criteria that hold in this model are asserted; every criterion not met must be
  named as not met in report.md with its number;
- where a criterion is not met, what is true instead, against independent truths: the LOS
  offset from the plant's steady-turn sideslip, the ALOS estimate wound the wrong way, the limit
  cycle of ELOS/IELOS, the along-track balance that sets case 4's x_e, the first-order sampling
  offset that moves the x_e MAE with the step;
- the pool scenario: every run completes, the depth reaches 4 m, IELOS beats LOS;
- the figures exist.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow   # every test reads the whole reproduction's report

ROOT = Path(__file__).resolve().parents[2]

# paper Tables 5 and 7: (x_e, y_e) MAE [m]
PAPER_CASES = {1: (0.0310, 1.4261), 2: (0.0192, 0.9265), 3: (0.0143, 0.7753),
               4: (0.3809, 0.8365), 5: (0.0143, 0.7656), 6: (0.0139, 0.7682)}
PAPER_POOL = {"LOS": (0.9439, 0.7395), "ALOS": (0.0392, 0.2641), "IELOS": (0.0309, 0.2001)}
CIRCLE_RADIUS_M, SPEED_M_S, DELTA_M, ALOS_GAIN = 10.0, 0.5, 2.0, 0.005
FIGURES = ("fig_trajectories.png", "fig_cross_track.png", "fig_sideslip.png", "fig_torque.png",
           "fig_pool.png", "fig_sweep.png", "fig_currents.png", "fig_trajectories_overlaid.png",
           "fig_x_e_convergence.png", "fig_stability_map.png")
DOCUMENT = ROOT / "docs" / "reproduction.md"


@pytest.fixture(scope="session")
def report_files(tmp_path_factory):
    given = os.environ.get("AUH_REPRODUCTION_REPORT")
    if given:
        path = Path(given)
        return json.loads(path.read_text()), (path.parent / "report.md").read_text(), path.parent
    folder = tmp_path_factory.mktemp("reproduction")
    run = subprocess.run([sys.executable, "-m", "orchestrator", "reproduce", "--quick", "-o",
                          str(folder)], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "criteria met:" in run.stdout
    return (json.loads((folder / "report.json").read_text()), (folder / "report.md").read_text(),
            folder)


@pytest.fixture(scope="session")
def report(report_files):
    return report_files[0]


@pytest.fixture(scope="session")
def text(report_files):
    return report_files[1]


def mae(report, case, variable, item="cases"):
    return report[item][str(case)][f"mae_{variable}_m"]


# ------------------------------------------------------------------ the table beside the paper's


def test_the_six_cases_carry_the_papers_numbers_and_the_ratio(report, text):
    for case, (paper_x, paper_y) in PAPER_CASES.items():
        entry = report["cases"][str(case)]
        assert entry["complete"], case
        assert (entry["paper_mae_x_e_m"], entry["paper_mae_y_e_m"]) == (paper_x, paper_y)
        assert entry["ratio_y_e"] == pytest.approx(entry["mae_y_e_m"] / paper_y, rel=1e-12)
        assert entry["ratio_x_e"] == pytest.approx(entry["mae_x_e_m"] / paper_x, rel=1e-12)
        assert entry["simulated_time_s"] == pytest.approx(150.0)
        assert f"| {case} | {entry['law']} | {paper_x:.4f} | {entry['mae_x_e_m']:.4f} |" in text
    for name in ("mean_abs_tau_N_Nm", "max_sideslip_rate_deg_s", "r_std_last_deg_s"):
        assert all(math.isfinite(report["cases"][str(c)][name]) for c in PAPER_CASES), name


# ------------------------------------------------------------------ the criteria


def recomputed_criteria(report):
    """The first criteria, computed here from the MAE in the report."""
    ye = {c: mae(report, c, "y_e") for c in PAPER_CASES}
    xe = {c: mae(report, c, "x_e") for c in PAPER_CASES}

    def within(value, paper, tolerance):
        return abs(value - paper) <= tolerance * paper

    def halving(variable):
        return all(abs(mae(report, c, variable, "halved") / mae(report, c, variable) - 1.0) <= 0.02
                   for c in PAPER_CASES)

    return {
        "ye_los_above_alos": ye[1] > ye[2],
        "ye_alos_above_best_eso": ye[2] > min(ye[3], ye[5], ye[6]),
        "ye_case3_within_20pct": within(ye[3], 0.7753, 0.20),
        "ye_case5_within_20pct": within(ye[5], 0.7656, 0.20),
        "ye_case6_within_20pct": within(ye[6], 0.7682, 0.20),
        "ye_los_within_25pct": within(ye[1], 1.4261, 0.25),
        "xe_case4_within_25pct": within(xe[4], 0.3809, 0.25),
        "xe_case4_over_5x_others": all(xe[4] > 5.0 * xe[c] for c in PAPER_CASES if c != 4),
        "halving_y_e_below_2pct": halving("y_e"),
        "halving_x_e_below_2pct": halving("x_e"),
    }


def test_every_criterion_flag_agrees_with_the_numbers(report):
    flags = {c["id"]: c["met"] for c in report["criteria"]}
    assert flags == recomputed_criteria(report)


def test_every_criterion_not_met_is_named_in_the_report_with_its_number(report, text):
    for criterion in report["criteria"]:
        row = f"| {criterion['criterion']} | {criterion['value'].replace('|', chr(92) + '|')} |"
        assert row in text, criterion["id"]
        if not criterion["met"]:
            assert f"{row} {criterion['target'].replace('|', chr(92) + '|')} | **NO** |" in text


def test_criteria_that_hold_in_this_model(report):
    """Of the first criteria: ALOS above the best ESO law; ELOS k = 10 within 20 % of the
    paper's y_e; case 4's x_e far above every other; y_e independent of the step."""
    ye = {c: mae(report, c, "y_e") for c in PAPER_CASES}
    xe = {c: mae(report, c, "x_e") for c in PAPER_CASES}
    assert ye[2] > min(ye[3], ye[5], ye[6])
    assert abs(ye[3] / 0.7753 - 1.0) <= 0.20
    assert all(xe[4] > 5.0 * xe[c] for c in PAPER_CASES if c != 4)
    for c in PAPER_CASES:
        assert abs(mae(report, c, "y_e", "halved") / ye[c] - 1.0) <= 0.02, c


# ------------------------------------------------------------------ the criteria


def recomputed_new_criteria(report):
    """The criteria, computed here from the numbers in the report."""
    near, lag = report["near_ideal"], report["paper_lag"]
    ye = {c: lag[str(c)]["mae_y_e_m"] for c in (1, 2, 3, 5, 6)}
    steps = report["x_e_convergence"]["mae_x_e_m"]
    order = math.log2((steps[-3] - steps[-2]) / (steps[-2] - steps[-1]))
    flags = {f"near_ideal_case{c}_within_10pct":
             abs(near[str(c)]["mae_y_e_m"] / PAPER_CASES[c][1] - 1.0) <= 0.10 for c in (3, 5, 6)}
    flags["paper_lag_ranking"] = ye[1] > ye[2] > max(ye[3], ye[5], ye[6])
    flags["xe_first_order_in_h"] = 0.7 <= order <= 1.3
    flags["halving_y_e_below_2pct"] = all(
        abs(mae(report, c, "y_e", "halved") / mae(report, c, "y_e") - 1.0) <= 0.02
        for c in PAPER_CASES)
    for law, study in report["boundary"].items():
        flags[f"boundary_{law.lower()}_within_5pct"] = abs(
            study["measured_boundary_k"] / study["linear_boundary_k"] - 1.0) <= 0.05
        flags[f"limit_cycle_mode_{law.lower()}_within_5pct"] = all(
            p["growth_rate_1_s"] is not None and p["period_s"] is not None
            and abs(p["growth_rate_1_s"] / p["linear_growth_rate_1_s"] - 1.0) <= 0.05
            and abs(p["period_s"] / p["linear_period_s"] - 1.0) <= 0.05
            for p in study["paper_k"])
    flags["alos_long_run_below_los"] = (report["long"]["2"]["mae_y_e_last_m"]
                                        < report["long"]["1"]["mae_y_e_last_m"])
    return flags


def test_every_new_criterion_flag_agrees_with_the_numbers(report):
    assert {c["id"]: c["met"] for c in report["new_criteria"]} == recomputed_new_criteria(report)


def test_the_new_criteria_pass(report):
    """Every one of the criteria holds in this model."""
    assert all(recomputed_new_criteria(report).values()), recomputed_new_criteria(report)


def test_the_old_criteria_are_still_reported_and_the_replaced_ones_say_why(report, text):
    for criterion in report["criteria"]:
        if criterion["replaced"]:
            assert criterion["reason"] and criterion["reason"] in text, criterion["id"]


def kinematic_los_offset_m(heading_lag, course_lag):
    """Plain LOS on the circle with the kinematic plant: y_e = -Delta tan(r (T_psi + T_chi)),
    r = U/(R + d) (tests/compliance/test_fmu_loops.py, los_steady_offset, derived there)."""
    offset = 0.0
    for _ in range(100):
        offset = DELTA_M * math.tan(SPEED_M_S / (CIRCLE_RADIUS_M + offset)
                                    * (heading_lag + course_lag))
    return offset


def test_near_ideal_los_keeps_the_offset_of_the_lags(report, built):
    """On the near-ideal plant LOS's steady error is the lags' alone: T_psi = 0.1 s and the
    kinematic vehicle's course lag (its default, and 8.07 s in near_ideal_paper_lag)."""
    from orchestrator.studies.reproduce.analysis import fmu_parameter_defaults
    course_lag = fmu_parameter_defaults(built["fmus"]["kinematic_vehicle.fmu"])["T_chi"]
    for item, lag in (("near_ideal", course_lag), ("paper_lag", 8.07)):
        assert report[item]["1"]["mae_y_e_last_m"] == pytest.approx(
            kinematic_los_offset_m(0.1, lag), rel=0.05), item


def test_x_e_refinement_follows_the_sampling_offset(report):
    """Below the guidance's 0.005 s sub-step the sampled offset is U h (first order): the x_e
    MAE of LOS falls between successive halvings by about what the offset falls."""
    convergence = report["x_e_convergence"]
    steps, errors = convergence["steps_s"], convergence["mae_x_e_m"]
    assert steps == sorted(steps, reverse=True) and steps[-1] < 0.005
    for i in range(len(steps) - 3, len(steps) - 1):
        predicted = SPEED_M_S * (steps[i] - steps[i + 1])
        assert errors[i] - errors[i + 1] == pytest.approx(predicted, rel=0.25), steps[i]
    assert 0.0 < convergence["extrapolated_m"] < errors[-1]


def test_alos_over_the_long_run_estimates_the_sideslip(report):
    """Over 600 s (three of its 196 s adaptation times) ALOS's estimate reaches the sideslip it
    must cancel, and its error falls below LOS's."""
    alos = report["long"]["2"]
    assert alos["simulated_time_s"] == pytest.approx(600.0)
    assert alos["beta_hat_end_deg"] == pytest.approx(alos["beta_last_deg"], rel=0.1)
    assert alos["mae_y_e_last_m"] < 0.2 * report["long"]["1"]["mae_y_e_last_m"]


def test_the_boundary_brackets_are_decided_on_both_sides(report):
    for law, study in report["boundary"].items():
        assert [p["verdict"] for p in study["bracket"]] == ["stable", "unstable"], law


def _block(text, name):
    start = text.index(f"<!-- BEGIN reproduce:{name} -->")
    return text[start:text.index(f"<!-- END reproduce:{name} -->", start)]


def test_the_document_shows_the_command_s_blocks_and_figures(report):
    """docs/reproduction.md: every generated block is one the report makes (and, for the full
    report it was made from, reads as the report renders it); every figure it shows exists, and
    those in docs/reproduction/ are figures the command writes."""
    from orchestrator.studies.reproduce import document
    from orchestrator.studies.reproduce.markdown import FULL_REPORT_BLOCKS, document_blocks
    text = DOCUMENT.read_text()
    blocks = document_blocks(report)
    made_elsewhere = set(FULL_REPORT_BLOCKS) if report["mode"] == "quick" else set()
    assert set(document.block_names(text)) - made_elsewhere <= set(blocks)
    assert {"paper-table", "criteria", "pool-table", "figures"} <= set(document.block_names(text))
    if report["mode"] == "full":   # the document is regenerated from the full report
        rendered = document.render_blocks(text, blocks)
        for name in document.block_names(text):
            if name != "run-times":    # wall times differ from run to run
                assert _block(rendered, name) == _block(text, name), name
    for relative in document.figures_referenced(text):
        path = DOCUMENT.parent / relative
        assert path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", relative
        assert path.stat().st_size < 150_000, relative
        if relative.startswith(document.FIGURE_FOLDER + "/"):
            assert path.name in report["figures"], relative


# ------------------------------------------------------------------ what is true where not met


def steady_los_offset_m():
    """Plain LOS on the circle: y_e = Delta tan(beta), tan(beta) = -m11 r/(d1 + d2 U) from the
    vehicle's sway balance m11 r u = -(d1 + d2 U) v, r = U/(R - y_e), u = 0.5 m/s held by the
    speed loop; the coefficients are the vehicle model's defaults. Solved by iteration."""
    import auh_vehicle_model as vehicle
    p = vehicle.DEFAULT_PARAMETERS
    m11 = p["mass"] + p["added_mass_surge_sway"]
    y_e, tan_beta = 0.0, 0.0
    for _ in range(100):
        speed = SPEED_M_S * math.hypot(1.0, tan_beta)
        rate = speed / (CIRCLE_RADIUS_M - y_e)
        tan_beta = -m11 * rate / (p["damping_surge_sway_linear"]
                                  + p["damping_surge_sway_quadratic"] * speed)
        y_e = DELTA_M * tan_beta
    return y_e


def test_los_keeps_the_offset_of_the_plants_steady_sideslip(report):
    """LOS's MAE misses 1.4261: its steady error is Delta tan(beta) of this plant's turn, which
    the simulation reproduces; the report's own analysis gives the same number."""
    offset = steady_los_offset_m()
    assert offset < 0.0   # outside the circle: the course lags the heading
    assert report["cases"]["1"]["mae_y_e_last_m"] == pytest.approx(abs(offset), rel=0.05)
    assert report["analysis"]["los_steady_offset"]["y_e_m"] == pytest.approx(offset, rel=1e-6)


def test_alos_adapts_too_slowly_within_the_paper_s_150_s(report):
    """ALOS is hardly below LOS over 150 s: its linear adaptation time 1/(l U Delta) exceeds the
    run, and its estimate averages less than a quarter of the turn's sideslip it must cancel
    (on the plant of before, mixed_bodies, the approach from the centre even wound it the wrong
    way first)."""
    alos = report["cases"]["2"]
    assert abs(alos["beta_hat_mean_deg"]) < 0.25 * abs(alos["beta_last_deg"])
    assert 1.0 / (ALOS_GAIN * SPEED_M_S * DELTA_M) > 150.0
    assert report["analysis"]["alos_adaptation_time_s"] > 150.0


def test_elos_and_ielos_keep_oscillating_where_the_linear_loop_is_unstable(report):
    """Case 6 misses the paper: ELOS and IELOS at k = 2 and 10 do not settle. The yaw rate's
    deviation in the last 50 s is that of a sustained oscillation (LOS settles), and the
    linearised loop is unstable at those k."""
    cases = report["cases"]
    settled = cases["1"]["r_std_last_deg_s"]
    for c in (3, 4, 5, 6):
        assert cases[str(c)]["r_std_last_deg_s"] > max(5.0, 10.0 * settled), c
    for row in report["analysis"]["stability"]["eso"]:
        if row["k"] >= 2.0:
            assert row["ELOS_psi_d"]["growth_rate_1_s"] > 0.0
            assert row["IELOS_psi_d"]["growth_rate_1_s"] > 0.0


def test_case4_x_e_is_the_along_track_balance_of_the_swinging_desired_heading(report):
    """x_e_dot = U cos(chi - alpha) + alpha_dot y_e - u_p with u_p = U cos(psi_d - alpha)
    + kappa x_e (eqs. 6, 14): over a window in which x_e does not drift, its mean is the mean of
    U (cos(chi - alpha) - cos(psi_d - alpha)) + alpha_dot y_e over kappa. Case 4's large x_e is
    that balance with kappa = 0.3 and a desired heading swinging far from the path."""
    case4 = report["cases"]["4"]
    predicted = case4["x_e_balance_numerator_last_m_s"] / 0.3
    assert case4["mean_x_e_last_m"] == pytest.approx(predicted, rel=0.05)
    assert case4["mean_cos_psi_d_alpha_last"] < 0.9


def test_the_x_e_change_under_step_halving_is_the_sampling_offset(report):
    """Where the x_e MAE moves by more than 2 %, it moves by no more than the change of the
    sampled offset of the guidance's zero-order hold between h and h/2 (with the guidance's
    0.005 s sub-step: -U h at h = 0.005 s, -U (h + h/2)/2 to first order at 0.01 s)."""
    step = report["step_size_s"]
    assert step == pytest.approx(0.01)
    offset_change = SPEED_M_S * (step + step / 2.0) / 2.0 - SPEED_M_S * step / 2.0
    for c in PAPER_CASES:
        change = mae(report, c, "x_e", "halved") - mae(report, c, "x_e")
        if abs(change) > 0.02 * mae(report, c, "x_e"):
            assert abs(change) <= 1.5 * offset_change, c


# ------------------------------------------------------------------ the paper's other claims


def test_ielos_lowers_the_torque_of_elos_at_the_same_bandwidth(report):
    sweep = report["sweep"]
    pairs = [(sweep[f"ELOS/psi_d/{k}"], sweep[f"IELOS/psi_d/{k}"]) for k in ("2", "10")]
    for elos, ielos in pairs:
        assert ielos["mean_abs_tau_N_Nm"] < elos["mean_abs_tau_N_Nm"]


def test_elos_with_k2_and_kappa10_does_not_fail(report, text):
    """The paper says this run crashes; here it completes, and the report says so."""
    assert report["sweep"]["ELOS/psi_d/2"]["complete"]
    assert "not reproduced: no failure" in text


def test_every_claim_has_evidence_and_a_verdict(report):
    assert len(report["claims"]) >= 10
    for claim in report["claims"]:
        assert claim["evidence"] and claim["verdict"], claim["claim"]


# ------------------------------------------------------------------ pool and beyond the paper


def test_pool_runs_complete_reach_the_depth_and_ielos_beats_los(report, text):
    pool = report["pool_summary"]
    assert set(pool) >= {"LOS", "ALOS", "ELOS", "IELOS"}
    for law, entry in pool.items():
        assert entry["complete_all"], law
        assert entry["z_end_m_min"] == pytest.approx(4.0, abs=0.02), law
    assert pool["IELOS"]["mae_y_e_m"] < pool["LOS"]["mae_y_e_m"]
    for law, (paper_x, paper_y) in PAPER_POOL.items():
        assert f"| {law} | {pool[law]['starts']} | {paper_x:.4f} |" in text
        assert f"{paper_y:.4f}" in text


def test_beyond_the_paper_sections_are_present(report):
    assert report["eso_measured"] and all(e["complete"] for e in report["eso_measured"].values())
    laws = {key.split("/")[0] for key in report["currents"]}
    assert "ILOS" in laws and len(laws) >= 3
    speeds = {key.split("/")[1] for key in report["currents"]}
    assert {"0", "0.2"} <= speeds
    assert len([k for k in report["sweep"] if k.startswith("ELOS/")]) >= 3


def test_figures_are_written(report_files):
    report, _text, folder = report_files
    for name in FIGURES:
        assert name in report["figures"]
        assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
