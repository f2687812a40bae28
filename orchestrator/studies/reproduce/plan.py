"""The run plan: which simulations the report needs (`plan`), each a `RunSpec`.

The six cases of the paper (ssp/circle.ssp, sets case1..case6, 150 s) at the SSD's step h and
at h/2; ELOS/IELOS with the ESO fed the measured heading; a sweep of the ESO bandwidth k for
ELOS and IELOS; the laws (with ILOS) in ocean currents; the pool scenario (ssp/pool.ssp) from
several start points of its 3 m x 5 m start patch; and, in the full report only, the start at
rest, a heading loop of twice the bandwidth, and the guidance driving the kinematic plant with a
near-ideal heading (ssp/circle_kinematic.ssp, the paper's Assumption 1). `--quick` keeps the six
cases and their step halving unchanged (the criteria are about them) and takes fewer sweep
points, currents and pool start points: the CI version.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from ...builder.project import Project
from ...core.inspection import describe
from .paper import CASES

# The archives the report runs, by name: ssp/<name>.ssp of the project (circle_kinematic: the
# guidance and the kinematic plant, no autopilot).
ARCHIVE_NAMES = ("circle", "pool", "circle_kinematic")
GUIDANCE_FMU = "guidance.fmu"   # in the project's build/fmus/: its `law` lists the law codes


def archives(project: Project) -> dict[str, Path]:
    """The report's archives in `project`, by name."""
    return {name: project.ssp_dir / f"{name}.ssp" for name in ARCHIVE_NAMES}

SWEEP_K_FULL = {"ELOS": (0.1, 0.2, 0.5, 1.0, 2.0, 10.0), "IELOS": (0.1, 0.2, 0.5, 1.0, 2.0, 10.0)}
SWEEP_K_QUICK = {"ELOS": (0.1, 2.0, 10.0), "IELOS": (2.0, 10.0)}   # IELOS: cases 6 and 5
SWEEP_K_MEASURED_FULL = (0.1, 0.5, 2.0, 10.0)
ESO_MEASURED_CASES_FULL = (3, 4, 5, 6)
ESO_MEASURED_CASES_QUICK = (3, 6)
CURRENT_SPEEDS_FULL = (0.1, 0.2)                   # m/s (0 is the cases themselves)
CURRENT_SPEEDS_QUICK = (0.2,)
CURRENT_DIRECTIONS_FULL_DEG = (0.0, 120.0, 240.0)  # towards, from north, clockwise
CURRENT_DIRECTIONS_QUICK_DEG = (90.0,)


class CurrentLaw(NamedTuple):
    """A law run in currents: the paper's parameter set, with another law of the guidance FMU
    (its name; None: the set's own)."""
    parameter_set: str
    law: str | None = None


# Laws under current: the paper's sets (ILOS: case 1's Delta and kappa with the law ILOS).
# ALOS is left out: with l = 0.005 it adapts in about 200 s and stays within 5 % of LOS.
CURRENT_LAWS = {"LOS": CurrentLaw("case1"), "ILOS": CurrentLaw("case1", "ilos"),
                "ELOS k=10": CurrentLaw("case3"), "IELOS k=2": CurrentLaw("case6")}
CURRENT_LAWS_QUICK = ("LOS", "ILOS", "IELOS k=2")
# Pool start points: the patch (ssp/pool/resources/vehicle_pool.ssv) is 3 m across the path
# (north, x = 8.5 .. 11.5 m) by 5 m along it (east, y = -2.5 .. 2.5 m), centred on w(0) = 0.
POOL_STARTS_FULL = {"centre": (10.0, 0.0), "inner-west": (8.5, -2.5), "outer-east": (11.5, 2.5),
                    "inner-east": (8.5, 2.5), "outer-west": (11.5, -2.5)}
POOL_STARTS_QUICK = ("centre",)
POOL_STARTS_FULL_USED = ("centre", "inner-west", "outer-east")
POOL_LAWS = ("LOS", "ALOS", "ELOS", "IELOS")
# The paper's Assumption 1: the guidance drives the kinematic plant
# (ssp/circle_kinematic.ssp) whose heading follows psi_d with a lag of 0.1 s, starting at
# 0.5 m/s: its vehicle set near_ideal (the course lag of the vehicle's default body) and
# near_ideal_paper_lag (the 8.07 s course lag the paper's LOS implies). The guidance is set to
# each paper case by overrides (the kinematic SSP's guidance default is case 6's set).
NEAR_IDEAL_SETS = {"near_ideal": "near_ideal", "paper_lag": "near_ideal_paper_lag"}
NEAR_IDEAL_CASES_QUICK = (1, 2, 3, 5, 6)
# law, k_eso [1/s], kappa [1/s] of the paper's Table 4 (Delta = 2 m, l = 0.005 for all)
CASE_GUIDANCE = {1: ("los", 2.0, 10.0), 2: ("alos", 2.0, 10.0), 3: ("elos", 10.0, 10.0),
                 4: ("elos", 2.0, 0.3), 5: ("ielos", 10.0, 10.0), 6: ("ielos", 2.0, 10.0)}
# The circle's recommended sets by name (the recommended sets; the numbers come from the
# runs): each paper case compared with the recommended set of its law.
RECOMMENDED_SET_OF_CASE = {1: "los", 2: "alos", 3: "elos", 4: "elos", 5: "ielos", 6: "ielos"}
# The pool's sets, in one place: the paper's gains (paper_<law>) and the recommended ones
# (docs/stability-and-gains.md, "Recommended gains"; the plain names).
POOL_PAPER_SETS = {"LOS": "paper_los", "ALOS": "paper_alos", "ELOS": "paper_elos",
                   "IELOS": "paper_ielos", "ILOS": "paper_ilos"}
POOL_RECOMMENDED_SETS = {"LOS": "los", "ALOS": "alos", "ELOS": "elos", "IELOS": "ielos",
                         "ILOS": "ilos"}
# x_e under step refinement (case 1, LOS): the SSD's h times these factors; h and h/2 are the
# cases and the halving themselves. At and below h/2 = 0.005 s the guidance takes one internal
# step per communication step, so the sampling offset is U h, first order in h alone (above,
# its sub-step stays at 0.005 s and the offset is U (h + 0.005)/2: analysis.sampling_offset_m);
# the order is judged on h/2, h/4, h/8.
STEP_FACTORS_CONVERGENCE = (2.0, 0.25, 0.125)
STEP_CONVERGENCE_CASES = (1,)
LONG_RUN_S = 600.0                 # ALOS against LOS over a run long enough to adapt (4 x 196 s)
# A faster heading loop (full mode): the autopilot's own design rule (fmus/autopilot/README.md,
# "Tuning": poles (s^2 + 2 zeta wn s + wn^2)(s + wn/10), zeta = 1, on m66 = 334.125 kg.m2 and
# N_r = 30 N.m.s) at wn = 2 rad/s instead of 1: Kp = m66 (wn^2 + 2 zeta wn p), Ki = m66 wn^2 p,
# Kd = m66 (2 zeta wn + p) - N_r with p = wn/10.
HEADING_WN_FAST = 2.0
_M66, _N_R, _P = 334.125, 30.0, HEADING_WN_FAST / 10.0
_WN = HEADING_WN_FAST
FAST_HEADING_GAINS = (f"autopilot.Kp_psi={_M66 * (_WN ** 2 + 2 * _WN * _P)!r}",   # 1603.8
                      f"autopilot.Ki_psi={_M66 * _WN ** 2 * _P!r}",               # 267.3
                      f"autopilot.Kd_psi={_M66 * (2 * _WN + _P) - _N_R!r}")       # 1373.3


@dataclass(frozen=True)
class RunSpec:
    """One simulation: an SSP, a parameter set, overrides, the step; hashable (runs are shared
    between report items: the sweep's k = 10 point of ELOS is case 3 itself)."""

    ssp: str                       # one of ARCHIVE_NAMES
    parameter_set: str
    overrides: tuple = ()
    step_size: float | None = None  # [s]; None: the SSD's
    series: bool = False           # keep downsampled time series for the figures
    stop_time: float | None = None  # [s]; None: the SSD's

    def label(self) -> str:
        extra = " ".join(self.overrides)
        step = "" if self.step_size is None else f" h={self.step_size:g}"
        stop = "" if self.stop_time is None else f" stop={self.stop_time:g}"
        return f"{self.ssp}:{self.parameter_set}{step}{stop}{(' ' + extra) if extra else ''}"

    def identity(self) -> tuple:
        """What makes two specs the same run (whether series are kept does not)."""
        return (self.ssp, self.parameter_set, self.overrides, self.step_size, self.stop_time)


def _circle(parameter_set, *overrides, step=None, series=False, stop=None) -> RunSpec:
    return RunSpec("circle", parameter_set, tuple(overrides), step, series, stop)


def circle_step_size(circle: Path) -> float:
    """The circle SSD's communication step [s] (osp:FixedStepAlgorithm baseStepSize)."""
    return float(describe(circle)["default_experiment"]["step_size"])


def plan(quick: bool, step: float, law_codes: dict[str, int]) -> dict[str, dict[str, RunSpec]]:
    """Report item -> {point -> RunSpec}. Identical RunSpecs run once. `step` [s] is the
    circle's communication step, `law_codes` the guidance FMU's (guidance_laws.law_codes)."""
    items: dict[str, dict[str, RunSpec]] = {}
    items["cases"] = {str(c): _circle(f"case{c}", series=True) for c in CASES}
    items["halved"] = {str(c): _circle(f"case{c}", step=step / 2.0) for c in CASES}
    items["eso_measured"] = {str(c): _circle(f"case{c}", "guidance.eso_heading=1")
                             for c in (ESO_MEASURED_CASES_QUICK if quick
                                       else ESO_MEASURED_CASES_FULL)}
    items["sweep"] = _sweep(quick)
    items["currents"] = _currents(quick, law_codes)
    items["pool"] = _pool_starts(quick)
    items["pool_recommended"] = {law: _pool(name, "centre")
                                 for law, name in POOL_RECOMMENDED_SETS.items()}
    for name, vehicle_set in NEAR_IDEAL_SETS.items():
        items[name] = {str(c): _near_ideal(vehicle_set, c, law_codes)
                       for c in (NEAR_IDEAL_CASES_QUICK if quick else CASES)}
    items["recommended"] = {str(c): _circle(RECOMMENDED_SET_OF_CASE[c]) for c in CASES}
    items["step_convergence"] = {f"{c}/{factor:g}": _circle(f"case{c}", step=step * factor)
                                 for c in STEP_CONVERGENCE_CASES
                                 for factor in STEP_FACTORS_CONVERGENCE}
    items["long"] = {str(c): _circle(f"case{c}", stop=LONG_RUN_S) for c in (1, 2)}
    if not quick:
        items["start_at_rest"] = {str(c): _circle(f"case{c}", "vehicle.u0=0.0")
                                  for c in (1, 2, 3, 6)}
        items["fast_heading"] = {str(c): _circle(f"case{c}", *FAST_HEADING_GAINS)
                                 for c in (1, 3, 4, 5, 6)}
    return items


def _near_ideal(vehicle_set: str, case: int, law_codes: dict[str, int]) -> RunSpec:
    """A paper case on the kinematic plant with the vehicle set `vehicle_set`."""
    law, k_eso, kappa = CASE_GUIDANCE[case]
    return RunSpec("circle_kinematic", vehicle_set,
                   (f"guidance.law={law_codes[law]}", f"guidance.k_eso={k_eso!r}",
                    f"guidance.kappa={kappa!r}", "guidance.Delta=2.0",
                    "guidance.l_alos=0.005", "guidance.eso_heading=0"), series=True)


def _sweep(quick: bool) -> dict[str, RunSpec]:
    """The ESO bandwidth sweep: 'LAW/heading/k', heading psi_d (as printed) or psi."""
    sweep = {}
    for law, ks in (SWEEP_K_QUICK if quick else SWEEP_K_FULL).items():
        for k in ks:
            sweep[f"{law}/psi_d/{k:g}"] = _k_point("case3" if law == "ELOS" else "case5", k, 0)
    if not quick:
        for k in SWEEP_K_MEASURED_FULL:
            sweep[f"ELOS/psi/{k:g}"] = _k_point("case3", k, 1)
            sweep[f"IELOS/psi/{k:g}"] = _k_point("case5", k, 1)
    return sweep


def _currents(quick: bool, law_codes: dict[str, int]) -> dict[str, RunSpec]:
    """The laws in constant currents: 'LAW/speed [m/s]/direction [deg]'."""
    currents = {}
    speeds = CURRENT_SPEEDS_QUICK if quick else CURRENT_SPEEDS_FULL
    directions = CURRENT_DIRECTIONS_QUICK_DEG if quick else CURRENT_DIRECTIONS_FULL_DEG
    for name, law in CURRENT_LAWS.items():
        if quick and name not in CURRENT_LAWS_QUICK:
            continue
        extra = () if law.law is None else (f"guidance.law={law_codes[law.law]}",)
        currents[f"{name}/0/0"] = _circle(law.parameter_set, *extra)
        for speed in speeds:
            for direction in directions:
                currents[f"{name}/{speed:g}/{direction:g}"] = _circle(
                    law.parameter_set, *extra, f"vehicle.current_speed={speed!r}",
                    f"vehicle.current_direction={math.radians(direction)!r}")
    return currents


def _pool_starts(quick: bool) -> dict[str, RunSpec]:
    """The pool scenario per law and start point: 'LAW/start'."""
    pool = {}
    starts = POOL_STARTS_QUICK if quick else POOL_STARTS_FULL_USED
    for law in POOL_LAWS:
        for start in starts:
            pool[f"{law}/{start}"] = _pool(POOL_PAPER_SETS[law], start,
                                           series=start == "centre")
    if not quick:
        for start in starts:
            pool[f"ELOS-measured/{start}"] = _pool(POOL_PAPER_SETS["ELOS"], start,
                                                   "guidance.eso_heading=1",
                                                   series=start == "centre")
        pool["ILOS/centre"] = _pool(POOL_PAPER_SETS["ILOS"], "centre", series=True)
    return pool


def _k_point(parameter_set, k, eso_heading) -> RunSpec:
    """ELOS (case 3's set) or IELOS (case 5's) with Delta = 2, kappa = 10 and the ESO gain k.
    Written so that the paper's own points are the cases' RunSpecs (no second run)."""
    own_k = {"case3": 10.0, "case5": 10.0}[parameter_set]
    overrides = [] if k == own_k else [f"guidance.k_eso={k!r}"]
    if parameter_set == "case5" and k == 2.0:
        parameter_set, overrides = "case6", []        # case 6 is IELOS k = 2, kappa = 10
    if eso_heading:
        overrides.append("guidance.eso_heading=1")
    return _circle(parameter_set, *overrides, series=False)


def _pool(parameter_set, start, *overrides, series=False) -> RunSpec:
    x0, y0 = POOL_STARTS_FULL[start]
    position = () if start == "centre" else (f"vehicle.x0={x0!r}", f"vehicle.y0={y0!r}")
    return RunSpec("pool", parameter_set, tuple(position) + tuple(overrides), None, series)


def unique_runs(items) -> list[RunSpec]:
    """The distinct runs of a plan; a RunSpec asked for with and without series keeps them."""
    by_identity: dict[tuple, RunSpec] = {}
    for points in items.values():
        for spec in points.values():
            known = by_identity.get(spec.identity())
            if known is None or (spec.series and not known.series):
                by_identity[spec.identity()] = spec
    return list(by_identity.values())
