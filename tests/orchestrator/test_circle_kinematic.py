"""ssp/circle_kinematic.ssp: the guidance drives the kinematic plant directly (no autopilot);
the system runs through the orchestrator and the vehicle converges onto the circle."""
import numpy as np

from orchestrator import api

RADIUS_M = 10.0


# The course lag of the vehicle's mixed_bodies set, 875.67 / (20 + 590.4 x 0.5) = 2.778 s
# (fmus/vehicle/README.md, "One body"): ILOS's set converges on it; with the default body's
# 6.48 s and the 2.5 s heading lag the same gains keep swinging (1.3 deg/s over 300 s).
MIXED_BODIES_COURSE_LAG = "vehicle.T_chi=2.778"


def test_the_kinematic_circle_runs_and_converges(built, tmp_path):
    run = api.simulate(built["ssp"]["circle_kinematic"], "ilos", output_dir=tmp_path,
                       overrides=[MIXED_BODIES_COURSE_LAG], make_plots=False,
                       log=lambda _m: None)
    assert run.summary["complete"]
    t = run.time
    last = t >= t[-1] - 30.0
    distance = np.hypot(run["vehicle.x"], run["vehicle.y"])
    # from the centre (y_e(0) = R = 10 m) onto the circle: the last 30 s within 2 % of R
    assert abs(run["guidance.y_e"][0] - RADIUS_M) < 1e-9
    assert np.mean(np.abs(run["guidance.y_e"][last])) < 0.02 * RADIUS_M
    assert np.max(np.abs(distance[last] - RADIUS_M)) < 0.05 * RADIUS_M


def test_the_kinematic_circle_runs_with_its_default_set(built, tmp_path):
    run = api.simulate(built["ssp"]["circle_kinematic"], stop_time=30.0, output_dir=tmp_path,
                       make_plots=False, log=lambda _m: None)
    assert run.summary["complete"] and run.time[-1] == 30.0
    assert run.summary["parameter_set"] is None
