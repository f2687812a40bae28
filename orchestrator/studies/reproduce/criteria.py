"""The first criteria (`evaluate_criteria`) and the paper's claims with our evidence
(`paper_claims`), from the report's numbers."""
from typing import NamedTuple

import numpy as np

from .metrics import LAST_WINDOW_S
from .paper import CASES, PAPER_MAE

# The first criteria (the paper's numbers), as relative tolerances.
TOL_CASES_YE = 0.20     # cases 3, 5, 6 within 20 % of the paper's y_e
TOL_LOS_YE = 0.25       # LOS within 25 % of 1.4261
TOL_CASE4_XE = 0.25     # case 4 x_e within 25 % of 0.3809
CASE4_XE_FACTOR = 5.0   # ... and more than 5 times every other case
TOL_HALVING = 0.02      # halving the step changes no MAE by more than 2 %
# The criteria that replaced some of them:
TOL_NEAR_IDEAL_YE = 0.10          # cases 3, 5, 6 within 10 % on the near-ideal-heading plant
FIRST_ORDER_RANGE = (0.7, 1.3)    # observed order of the x_e MAE in h: first order
TOL_BOUNDARY = 0.05               # stability boundary in k, FMUs against the linearisation
TOL_MODE = 0.05                   # growth rate and period at the paper's k, the same
# Why some of the first criteria were replaced: criterion id -> (replaced by, reason).
REPLACED = {
    "ye_los_above_alos": ("paper_lag_ranking", "the ranking is the paper's under its "
                          "Assumption 1 and its LOS's course lag; the dynamic plant's ALOS "
                          "cannot adapt in 150 s (slow root 1/196 s)"),
    "ye_alos_above_best_eso": ("paper_lag_ranking", "as above"),
    "ye_case3_within_20pct": ("near_ideal_case3_within_10pct", "the paper's ESO numbers are "
                              "those of a heading that follows psi_d at once (Assumption 1)"),
    "ye_case5_within_20pct": ("near_ideal_case5_within_10pct", "as above"),
    "ye_case6_within_20pct": ("near_ideal_case6_within_10pct", "as above"),
    "ye_los_within_25pct": ("paper_lag_ranking", "LOS's error is the plant's sideslip: no single "
                            "plant matches the paper's circle and pool (vehicle README, 'One "
                            "body')"),
    "xe_case4_within_25pct": (None, "case 4's x_e measures the size of the limit cycle the "
                              "linearised loop predicts, not a property of the law"),
    "halving_x_e_below_2pct": ("xe_first_order_in_h", "x_e is a first-order coupling error of "
                               "the co-simulation: a 2 % change cannot hold at any practical "
                               "step"),
}


class Criterion(NamedTuple):
    id: str
    criterion: str
    value: str      # what is compared, as the report shows it
    target: str
    met: bool


class Claim(NamedTuple):
    claim: str
    evidence: str
    verdict: str


def relative_error(ours, paper) -> float:
    return (ours - paper) / paper


def mean_or_nan(values) -> float:
    return float(np.mean(values)) if len(values) else float("nan")


def evaluate_criteria(cases: dict, halved: dict) -> list[dict]:
    """The first criteria from the six cases' MAE (cases[c]["mae_y_e_m"] ...) and the halved-step
    runs. Each: id, criterion (its text), value (what is compared), target, met."""
    ye = {c: cases[c]["mae_y_e_m"] for c in CASES}
    xe = {c: cases[c]["mae_x_e_m"] for c in CASES}
    out = [Criterion("ye_los_above_alos", "y_e: LOS above ALOS",
                     f"LOS {ye[1]:.4f} m, ALOS {ye[2]:.4f} m", "LOS > ALOS", ye[1] > ye[2])]
    best = min(ye[3], ye[5], ye[6])
    out.append(Criterion("ye_alos_above_best_eso", "y_e: ALOS above the lowest of cases 3, 5 and 6",
                         f"ALOS {ye[2]:.4f} m, lowest {best:.4f} m", "ALOS > min(3, 5, 6)",
                         ye[2] > best))
    for c in (3, 5, 6):
        err = relative_error(ye[c], PAPER_MAE[c][1])
        out.append(Criterion(f"ye_case{c}_within_20pct", f"y_e of case {c} within 20 % of the "
                             f"paper's {PAPER_MAE[c][1]}", f"{ye[c]:.4f} m ({100 * err:+.1f} %)",
                             "|error| <= 20 %", abs(err) <= TOL_CASES_YE))
    err = relative_error(ye[1], PAPER_MAE[1][1])
    out.append(Criterion("ye_los_within_25pct", "y_e of LOS within 25 % of 1.4261",
                         f"{ye[1]:.4f} m ({100 * err:+.1f} %)", "|error| <= 25 %",
                         abs(err) <= TOL_LOS_YE))
    err = relative_error(xe[4], PAPER_MAE[4][0])
    out.append(Criterion("xe_case4_within_25pct", "x_e of case 4 within 25 % of 0.3809",
                         f"{xe[4]:.4f} m ({100 * err:+.1f} %)", "|error| <= 25 %",
                         abs(err) <= TOL_CASE4_XE))
    others = max(xe[c] for c in CASES if c != 4)
    out.append(Criterion("xe_case4_over_5x_others", "x_e of case 4 more than 5 times every "
                         "other case", f"{xe[4]:.4f} m vs largest other {others:.4f} m "
                         f"({xe[4] / others:.1f} x)", "> 5 x", xe[4] > CASE4_XE_FACTOR * others))
    out += [_halving_criterion(cases, halved, variable) for variable in ("y_e", "x_e")]
    return [dict(criterion._asdict(), met=bool(criterion.met),
                 replaced_by=REPLACED.get(criterion.id, (None, None))[0],
                 replaced=criterion.id in REPLACED,
                 reason=REPLACED.get(criterion.id, (None, None))[1]) for criterion in out]


def evaluate_new_criteria(report: dict) -> list[dict]:
    """The criteria: the near-ideal-heading plant against the paper's ESO numbers, the
    paper's ranking with the course lag its LOS implies, the x_e MAE first order in h, y_e
    independent of the step, ALOS against LOS over a long run."""
    near, lag = report["near_ideal"], report["paper_lag"]
    out = []
    for c in (3, 5, 6):
        err = relative_error(near[str(c)]["mae_y_e_m"], PAPER_MAE[c][1])
        out.append(Criterion(f"near_ideal_case{c}_within_10pct", f"near-ideal heading: y_e of "
                             f"case {c} within 10 % of the paper's {PAPER_MAE[c][1]}",
                             f"{near[str(c)]['mae_y_e_m']:.4f} m ({100 * err:+.1f} %)",
                             "|error| <= 10 %", abs(err) <= TOL_NEAR_IDEAL_YE))
    ye = {c: lag[str(c)]["mae_y_e_m"] for c in (1, 2, 3, 5, 6)}
    eso = max(ye[3], ye[5], ye[6])
    out.append(Criterion("paper_lag_ranking", "paper's course lag: LOS above ALOS above every "
                         "ESO law (cases 3, 5, 6)", f"LOS {ye[1]:.4f}, ALOS {ye[2]:.4f}, "
                         f"highest ESO {eso:.4f} m", "LOS > ALOS > max(3, 5, 6)",
                         ye[1] > ye[2] > eso))
    convergence = report["x_e_convergence"]
    out.append(Criterion("xe_first_order_in_h", "x_e MAE of LOS first order in h "
                         "(observed order over the finest three steps)",
                         f"order {convergence['observed_order']:.2f}, h -> 0: "
                         f"{convergence['extrapolated_m']:.5f} m",
                         f"{FIRST_ORDER_RANGE[0]} <= order <= {FIRST_ORDER_RANGE[1]}",
                         FIRST_ORDER_RANGE[0] <= convergence["observed_order"]
                         <= FIRST_ORDER_RANGE[1]))
    out.append(_halving_criterion({c: report["cases"][str(c)] for c in CASES},
                                  {c: report["halved"][str(c)] for c in CASES}, "y_e"))
    out += _boundary_criteria(report["boundary"])
    los, alos = report["long"]["1"], report["long"]["2"]
    out.append(Criterion("alos_long_run_below_los", f"ALOS over {alos['simulated_time_s']:.0f} s "
                         "ends below LOS (y_e MAE, last 50 s)", f"ALOS {alos['mae_y_e_last_m']:.4f}"
                         f" m, LOS {los['mae_y_e_last_m']:.4f} m", "ALOS < LOS",
                         alos["mae_y_e_last_m"] < los["mae_y_e_last_m"]))
    return [dict(criterion._asdict(), met=bool(criterion.met)) for criterion in out]


def _boundary_criteria(boundary: dict) -> list[Criterion]:
    """Per law: the boundary k measured through the FMUs within 5 % of the linearisation's, and
    at the paper's k the growth rate and period of the growing mode within 5 %."""
    out = []
    for law, study in boundary.items():
        linear, measured = study["linear_boundary_k"], study["measured_boundary_k"]
        err = relative_error(measured, linear)
        out.append(Criterion(f"boundary_{law.lower()}_within_5pct", f"{law}: the stability "
                             "boundary in k through the FMUs within 5 % of the linearisation",
                             f"{measured:.4f} vs {linear:.4f} 1/s ({100 * err:+.1f} %)",
                             "|error| <= 5 %", abs(err) <= TOL_BOUNDARY))
        cells, ok = [], True
        for point in study["paper_k"]:
            rate = point["growth_rate_1_s"]
            period = point["period_s"]
            good = (rate is not None and period is not None and point["linear_period_s"]
                    and abs(relative_error(rate, point["linear_growth_rate_1_s"])) <= TOL_MODE
                    and abs(relative_error(period, point["linear_period_s"])) <= TOL_MODE)
            ok &= bool(good)
            cells.append(f"k = {point['k']:g}: {_g(rate, '+.4f')} 1/s, {_g(period, '.2f')} s "
                         f"(linear {point['linear_growth_rate_1_s']:+.4f}, "
                         f"{_g(point['linear_period_s'], '.2f')})")
        out.append(Criterion(f"limit_cycle_mode_{law.lower()}_within_5pct", f"{law} at the "
                             "paper's k: growth rate and period of the growing mode within 5 % "
                             "of the linearisation", "; ".join(cells), "both within 5 %", ok))
    return out


def _g(value, spec) -> str:
    return "-" if value is None else format(value, spec)


def _halving_criterion(cases: dict, halved: dict, variable: str) -> Criterion:
    changes = {c: relative_error(halved[c][f"mae_{variable}_m"], cases[c][f"mae_{variable}_m"])
               for c in CASES}
    worst = max(changes, key=lambda c: abs(changes[c]))
    return Criterion(f"halving_{variable}_below_2pct", f"halving the step changes no MAE of "
                     f"{variable} by more than 2 %", f"largest change {100 * changes[worst]:+.2f} "
                     f"% (case {worst})", "|change| <= 2 %",
                     all(abs(v) <= TOL_HALVING for v in changes.values()))


# ----------------------------------------------------------------------------------------------
# The paper's claims
# ----------------------------------------------------------------------------------------------

def paper_claims(report: dict) -> list[dict]:
    """Each result claimed by the paper (sections 4.2, 4.3, 5), our evidence, and a verdict."""
    cases, sweep = report["cases"], report["sweep"]
    claims = [*_ranking_claims(cases), _overshoot_claim(cases),
              _alos_claim(cases, report["analysis"]["alos_adaptation_time_s"])]
    if sweep.get("ELOS/psi_d/2") is not None:
        claims.append(_crash_claim(sweep["ELOS/psi_d/2"]))
    claims += [_torque_claim(cases, sweep), _differentiator_claim(cases),
               _sideslip_rate_claim(cases), _bandwidth_claim(sweep), _oscillation_claim(cases)]
    if report["pool_summary"]:
        claims += _pool_claims(report["pool_summary"], report["analysis"]["pool"])
    return [claim._asdict() for claim in claims]


def _by_case(cases: dict, key: str) -> dict:
    return {c: cases[str(c)][key] for c in CASES}


def _ranking_claims(cases: dict) -> list[Claim]:
    ye, xe = _by_case(cases, "mae_y_e_m"), _by_case(cases, "mae_x_e_m")
    ranking_ok = ye[1] > ye[2] > ye[4] and ye[4] >= max(ye[3], ye[5], ye[6]) * 0.95
    x_rank_ok = xe[4] > xe[1] > xe[2] and xe[2] >= 0.8 * max(xe[3], xe[5], xe[6])
    case4_dominates = xe[4] > 5 * max(xe[c] for c in CASES if c != 4)
    return [
        Claim("y_e ranking: case 1 > case 2 > case 4 ~ cases 3/5/6 (Table 5)",
              "y_e MAE " + ", ".join(f"case {c} {ye[c]:.3f}" for c in CASES),
              "reproduced" if ranking_ok else "not reproduced"),
        Claim("x_e ranking: case 4 > case 1 > case 2 ~ cases 3/5/6 (Table 5)",
              "x_e MAE " + ", ".join(f"case {c} {xe[c]:.4f}" for c in CASES) + "; the x_e of "
              "cases 1 and 2 is mostly the sampling offset of the zero-order hold (see step "
              "halving)",
              "partly: case 4 is far the largest, but LOS and ALOS have the smallest x_e"
              if case4_dominates and not x_rank_ok
              else ("reproduced" if x_rank_ok else "not reproduced")),
    ]


def _overshoot_claim(cases: dict) -> Claim:
    overshoot = all(cases[str(c)]["min_y_e_m"] < 1.5 * cases[str(c)]["max_abs_y_e_last_m"] * -1
                    for c in (1, 2))
    eso_settle = max(cases[str(c)]["max_abs_y_e_last_m"] for c in (3, 4, 5, 6))
    return Claim(
        "LOS and ALOS overshoot the path; ELOS and IELOS converge without overshoot",
        "most negative y_e (beyond the path, outside the circle): " + ", ".join(
            f"case {c} {cases[str(c)]['min_y_e_m']:.2f} m" for c in CASES) + "; largest |y_e| "
        f"in the last {LAST_WINDOW_S:g} s: " + ", ".join(
            f"case {c} {cases[str(c)]['max_abs_y_e_last_m']:.2f} m" for c in CASES),
        ("LOS and ALOS overshoot beyond their steady offset, as in the paper; " if overshoot
         else "LOS and ALOS do not overshoot; ")
        + ("but ELOS and IELOS do not converge: they keep oscillating about the path (limit "
           "cycle, see the stability analysis)" if eso_settle > 0.1
           else "ELOS and IELOS converge"))


def _alos_claim(cases: dict, alos_time_s: float) -> Claim:
    alos = cases["2"]
    wrong_way = alos["beta_hat_mean_deg"] * alos["beta_last_deg"] < 0.0
    return Claim(
        "ALOS converges towards the path over time, LOS keeps a deviation",
        f"y_e MAE in the last {LAST_WINDOW_S:g} s: LOS {cases['1']['mae_y_e_last_m']:.3f} m, "
        f"ALOS {alos['mae_y_e_last_m']:.3f} m; ALOS with l = 0.005 adapts with a time constant "
        f"of {alos_time_s:.0f} s (slow root of s^2 + (U/Delta) s + l U^2), longer than the 150 s "
        f"run; its estimate averages {alos['beta_hat_mean_deg']:+.1f} deg against a sideslip of "
        f"{alos['beta_last_deg']:+.1f} deg to cancel"
        + ("; the approach from the circle's centre (y_e > 0) drives it the wrong way first"
           if wrong_way else ""),
        "not reproduced: ALOS is slightly worse than LOS over 150 s"
        if cases["2"]["mae_y_e_m"] >= cases["1"]["mae_y_e_m"] else "partly")


def _crash_claim(crash: dict) -> Claim:
    status = "complete" if crash["complete"] else "FAILED"
    return Claim(
        "ELOS with k = 2 and kappa = 10 fails ('the simulation code crashes'), hence "
        "kappa = 0.3 for case 4",
        f"ELOS k = 2, kappa = 10: the run is {status}; y_e MAE "
        f"{crash['mae_y_e_m']:.3f} m, x_e {crash['mae_x_e_m']:.4f} m, max |beta_hat| "
        f"{crash['max_abs_beta_hat_deg']:.0f} deg",
        "not reproduced: no failure" if crash["complete"] else "reproduced: the run fails")


def _torque_claim(cases: dict, sweep: dict) -> Claim:
    tau = _by_case(cases, "mean_abs_tau_N_Nm")
    return Claim(
        "IELOS lowers the autopilot torque against ELOS, whatever k",
        f"mean |tau_N|: case 3 (ELOS k = 10) {tau[3]:.1f}, case 5 (IELOS k = 10) {tau[5]:.1f}; "
        f"case 4 (ELOS k = 2, kappa = 0.3) {tau[4]:.1f}, case 6 (IELOS k = 2) {tau[6]:.1f} N.m"
        + _sweep_torque_text(sweep),
        "reproduced (ESO on psi_d, as printed): lower, though the limit cycle remains"
        if tau[5] < tau[3] and tau[6] < tau[4] else "not reproduced")


def _differentiator_claim(cases: dict) -> Claim:
    return Claim(
        "IELOS's tracking differentiator removes the buffeting of beta_hat and tracks beta "
        "(cases 5, 6; the text swaps the labels)",
        "RMS(beta_hat - beta): " + ", ".join(
            f"case {c} {cases[str(c)]['rms_beta_hat_error_deg']:.0f} deg" for c in (3, 4, 5, 6))
        + "; max |beta_hat|: " + ", ".join(
            f"case {c} {cases[str(c)]['max_abs_beta_hat_deg']:.0f} deg" for c in (3, 4, 5, 6))
        + "; the TD's linear zone is a critically damped filter of 1/h = 20 rad/s, far faster "
        "than the ~0.6 rad/s oscillation, so it smooths little; the saturation at pi bounds it",
        "not reproduced: beta_hat of IELOS is bounded at +-180 deg but does not track beta")


def _sideslip_rate_claim(cases: dict) -> Claim:
    return Claim(
        "the true sideslip changes at up to 103 deg/s (case 5) and about 74 deg/s (cases 4, 6)",
        "max |d beta/dt|: " + ", ".join(
            f"case {c} {cases[str(c)]['max_sideslip_rate_deg_s']:.0f}" for c in CASES) + " deg/s",
        "same order (tens of deg/s with ELOS and IELOS, a few with LOS and ALOS)")


def _bandwidth_claim(sweep: dict) -> Claim:
    return Claim(
        "IELOS performs well whatever the bandwidth; ELOS varies strongly with it; the larger k, "
        "the better the ESO (section 5)",
        _sweep_text(sweep),
        "not reproduced: in this plant both laws are best at the lowest k and degrade above about "
        "0.2 1/s, where the loop loses stability")


def _oscillation_claim(cases: dict) -> Claim:
    rstd = _by_case(cases, "r_std_last_deg_s")
    return Claim(f"sustained oscillation (std of r in the last {LAST_WINDOW_S:g} s)",
                 ", ".join(f"case {c} {rstd[c]:.1f} deg/s" for c in CASES),
                 "ELOS and IELOS oscillate without end (limit cycle); LOS and ALOS settle")


def _pool_claims(pool: dict, pool_analysis: dict) -> list[Claim]:
    claims = []
    elos, ielos, alos, los = (pool.get(law) for law in ("ELOS", "IELOS", "ALOS", "LOS"))
    if elos and ielos:
        claims.append(Claim(
            "pool: ELOS fails at k = 0.1 (chaotic trajectory) while IELOS converges",
            f"ELOS y_e MAE {elos['mae_y_e_m']:.3f} m (last {LAST_WINDOW_S:g} s "
            f"{elos['mae_y_e_last_m']:.3f}), IELOS {ielos['mae_y_e_m']:.3f} m; ELOS with the ESO "
            f"on the measured heading "
            f"{pool.get('ELOS-measured', {}).get('mae_y_e_m', float('nan')):.3f} m; the "
            "linearised loop is stable at k = 0.1",
            "not reproduced: ELOS converges like IELOS"
            if elos["complete_all"] and elos["mae_y_e_last_m"] < 0.1 else "reproduced"))
    if alos:
        claims.append(Claim(
            "pool: ALOS (l = 0.2) converges (y_e MAE 0.2641 m)",
            f"ALOS y_e MAE {alos['mae_y_e_m']:.3f} m, last {LAST_WINDOW_S:g} s "
            f"{alos['mae_y_e_last_m']:.3f} m; with Delta = 10 and U = 0.3 the law's own "
            f"linearisation s^2 + (U/Delta) s + l U^2 has damping "
            f"{pool_analysis['alos_ideal_damping']:.2f}, and the full loop's dominant mode grows "
            f"at {pool_analysis['ALOS']['growth_rate_1_s']:+.3f} 1/s",
            "not reproduced: ALOS oscillates" if alos["mae_y_e_last_m"] > 0.5 else "reproduced"))
    if los and ielos:
        claims.append(Claim(
            "pool: IELOS has the lowest MAE; LOS keeps a steady deviation",
            f"y_e MAE: LOS {los['mae_y_e_m']:.3f}, IELOS {ielos['mae_y_e_m']:.3f} m; LOS x_e "
            f"{los['mae_x_e_m']:.4f} m (paper 0.9439)",
            "reproduced for y_e" if ielos["mae_y_e_m"] < los["mae_y_e_m"] else "not reproduced"))
    return claims


def _sweep_torque_text(sweep) -> str:
    pairs = []
    for key, value in sweep.items():
        law, heading, k = key.split("/")
        if law == "ELOS" and heading == "psi_d":
            other = sweep.get(f"IELOS/{heading}/{k}")
            if other:
                pairs.append(f"k = {k}: ELOS {value['mean_abs_tau_N_Nm']:.0f} / IELOS "
                             f"{other['mean_abs_tau_N_Nm']:.0f}")
    return ("; at kappa = 10: " + ", ".join(pairs) + " N.m") if pairs else ""


def _sweep_text(sweep) -> str:
    parts = []
    for law in ("ELOS", "IELOS"):
        parts.append(f"{law} y_e MAE by k: " + ", ".join(
            f"{k:g}: {v['mae_y_e_m']:.3f}" for k, v in sweep_points(sweep, law, "psi_d")))
    return "; ".join(parts)


def sweep_points(sweep: dict, law: str, heading: str) -> list[tuple[float, dict]]:
    """The sweep's points of a law with the ESO on `heading` (psi_d or psi): (k [1/s],
    metrics), by increasing k."""
    return sorted(((float(key.split("/")[2]), value) for key, value in sweep.items()
                   if key.startswith(f"{law}/{heading}/")), key=lambda point: point[0])
