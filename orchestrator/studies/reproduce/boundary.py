"""The dynamic plant at the paper's gains: where the ESO bandwidth k makes path
following unstable, from the linearised loop (`analysis.loop_matrix`) and through the FMUs
(`studies.stability`, two runs per point on a straight path, where the loop is at rest and the
linearisation applies), and the growth rate and period of the mode that grows into the limit
cycle at the paper's k. Also the analytic stability map over k and the heading bandwidth with
the paper's cases on it.
"""
import math
from pathlib import Path

import numpy as np

from .. import stability
from .analysis import dominant_mode, loop_matrix, placed_heading_gains
from .paper import CIRCLE_DELTA_M, CIRCLE_SPEED_M_S

STRAIGHT_PATH = "guidance.path=line(0, 0, 1000, 0)"   # north from the start point, 1 km
BOUNDARY_RUN_S = 100.0        # two to three periods of the slow mode near the boundary (~29 s)
BRACKET = (0.9, 1.1)          # the measured points around the linearised boundary k*
PAPER_K = (2.0, 10.0)         # the paper's ESO bandwidths [1/s] (cases 4, 6 and 3, 5)
# law -> the circle's paper set it starts from (kappa = 10, Delta = 2; k is the grid axis)
BOUNDARY_SETS = {"ELOS": "case3", "IELOS": "case5"}
K_SEARCH = (1e-3, 1.0)        # 1/s: the bracket of the bisection for k*
MAP_K = tuple(float(k) for k in np.geomspace(0.02, 20.0, 25))
MAP_BANDWIDTH = tuple(float(w) for w in np.linspace(0.5, 3.0, 11))   # rad/s
DESIGN = {"heading_damping": 1.0, "heading_design_inertia": 334.125, "N_r": 30.0}


def growth(plant, law, k) -> float:
    """Growth rate [1/s] of the linearised loop's dominant mode at ESO bandwidth k [1/s]."""
    matrix = loop_matrix(plant, law, CIRCLE_SPEED_M_S, CIRCLE_DELTA_M, k_eso=k)
    return dominant_mode(matrix)["growth_rate_1_s"]


def linear_boundary(plant, law) -> float:
    """k* [1/s] where the linearised loop's dominant mode crosses zero (bisection in log k; the
    loop is stable at the low end of K_SEARCH and unstable at the high end)."""
    low, high = K_SEARCH
    if not growth(plant, law, low) < 0.0 < growth(plant, law, high):
        return float("nan")
    for _ in range(60):
        middle = math.sqrt(low * high)
        low, high = (middle, high) if growth(plant, law, middle) < 0.0 else (low, middle)
    return math.sqrt(low * high)


def measured_boundary(points) -> float:
    """k where the growth rate measured at the two bracketing points crosses zero (linear
    interpolation); NaN unless both were decided and have opposite signs."""
    (k1, g1), (k2, g2) = ((p["coordinates"][0], p.get("growth_rate_1_s")) for p in points)
    if g1 is None or g2 is None or not g1 < 0.0 < g2:
        return float("nan")
    return k1 - g1 * (k2 - k1) / (g2 - g1)


def boundary_study(circle: Path, plant: dict, folder: Path, *, workers, scheduler, log) -> dict:
    """Per law: k* of the linearisation, the FMUs' growth rate at BRACKET x k* and at PAPER_K
    (stability.stability, its output in folder/stability_<law>/), the measured boundary, and
    the linearisation's growth rate and period at the paper's k."""
    out = {}
    for law, parameter_set in BOUNDARY_SETS.items():
        k_star = linear_boundary(plant, law)
        values = (*(k_star * f for f in BRACKET), *PAPER_K)
        report = stability.stability(
            circle, [stability.GridAxis("guidance.k_eso", values)],
            output_dir=Path(folder) / f"stability_{law.lower()}", parameter_set=parameter_set,
            overrides=(STRAIGHT_PATH,), stop_time=BOUNDARY_RUN_S, workers=workers,
            scheduler=scheduler, plots=False, log=log)
        points = report["points"]
        paper = []
        for point in points[len(BRACKET):]:
            k = point["coordinates"][0]
            linear = dominant_mode(loop_matrix(plant, law, CIRCLE_SPEED_M_S, CIRCLE_DELTA_M,
                                               k_eso=k))
            paper.append({"k": k, "verdict": point["verdict"],
                          "growth_rate_1_s": point.get("growth_rate_1_s"),
                          "period_s": point.get("period_s"),
                          "linear_growth_rate_1_s": linear["growth_rate_1_s"],
                          "linear_period_s": linear["period_s"]})
        out[law] = {"linear_boundary_k": k_star,
                    "measured_boundary_k": measured_boundary(points[:len(BRACKET)]),
                    "bracket": [{"k": p["coordinates"][0], "verdict": p["verdict"],
                                 "growth_rate_1_s": p.get("growth_rate_1_s")}
                                for p in points[:len(BRACKET)]],
                    "paper_k": paper}
    return out


def analytic_map(plant: dict, cases: dict) -> dict:
    """The growth rate of IELOS (ESO on psi_d) over MAP_K x MAP_BANDWIDTH from the linearised
    loop, with the heading PID placed at each bandwidth by the autopilot's rule, in the layout
    of stability.json (so that stability_figure draws it); `cases`: {label: k} marked at the
    autopilot's 1 rad/s."""
    def rate(k, bandwidth):
        gains = placed_heading_gains({**DESIGN, "heading_bandwidth": bandwidth})
        return growth({**plant, **gains}, "IELOS", k)

    def entry(label, k, bandwidth):
        value = rate(k, bandwidth)
        return {"label": label, "coordinates": [k, bandwidth], "growth_rate_1_s": value,
                "verdict": "stable" if value < 0.0 else "unstable"}

    return {"axes": [{"name": "guidance.k_eso [1/s] (IELOS, linearised)", "values": list(MAP_K)},
                     {"name": "heading bandwidth [rad/s]", "values": list(MAP_BANDWIDTH)}],
            "points": [entry("", k, w) for k in MAP_K for w in MAP_BANDWIDTH],
            "marks": [entry(label, k, 1.0) for label, k in cases.items()]}
