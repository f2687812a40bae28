"""The project's FMUs in closed loops through fmpy's FMU2Slave, with a fixed-step loop written here.

The loop (`run_loop`) is a Jacobi master: at t_k every connected input gets the value its source
output has at t_k, then every FMU steps from t_k to t_k+1 with its inputs held. During
initialization the outputs that depend only on parameters are propagated first (the plant's),
then the others, in the order of `connections`.

1. guidance.fmu + kinematic_vehicle.fmu follow the circle of radius R = 10 m from its centre
   (the paper's start): LOS keeps the steady offset derived from the plant's lags, the four
   compensating laws remove it.
2. vehicle.fmu + autopilot.fmu with constant set-points reach them within the time derived from
   the autopilot's documented tuning (fmus/autopilot/README.md, "Tuning").
"""
import math
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from auh_guidance_laws import GuidanceLaw

STEP_S = 0.05          # communication step: 5 internal steps of 0.01 s per step
WINDOW_S = 30.0        # the final window over which convergence is judged


# -- a tiny fixed-step master ---------------------------------------------------------------------

class Member:
    """One FMU2Slave of the loop, instantiated and in initialization mode."""

    def __init__(self, fmu, instance, params, inputs):
        self.description = read_model_description(str(fmu))
        self.folder = extract(str(fmu))
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=self.folder,
                               modelIdentifier=self.description.coSimulation.modelIdentifier,
                               instanceName=instance)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        for name, value in {**params, **inputs}.items():
            self.set(name, value)
        self.slave.enterInitializationMode()

    def set(self, name, value):
        variable = self.variables[name]
        setter = {"Real": (self.slave.setReal, float), "Integer": (self.slave.setInteger, int),
                  "Boolean": (self.slave.setBoolean, bool),
                  "String": (self.slave.setString, str)}[variable.type]
        setter[0]([variable.valueReference], [setter[1](value)])

    def get(self, name):
        return self.slave.getReal([self.variables[name].valueReference])[0]

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.folder, ignore_errors=True)


def run_loop(members, connections, stop, step, record):
    """Run members {instance: (fmu, params, constant inputs)} connected by
    [(source instance, output, sink instance, input)]; return the times t_0..t_N and
    {"instance.variable": array at t_0..t_N} of the recorded (instance, variable) pairs."""
    opened = {}
    try:
        for instance, (fmu, params, inputs) in members.items():
            opened[instance] = Member(fmu, instance, params, inputs)

        def propagate():
            for source, output, sink, input_name in connections:
                opened[sink].set(input_name, opened[source].get(output))

        propagate()
        for member in opened.values():
            member.slave.exitInitializationMode()
        count = round(stop / step)
        rows = [[opened[i].get(v) for i, v in record]]
        for k in range(count):
            propagate()
            for member in opened.values():
                member.slave.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            rows.append([opened[i].get(v) for i, v in record])
    finally:
        for member in opened.values():
            member.close()
    values = np.asarray(rows)
    result = {f"{i}.{v}": values[:, j] for j, (i, v) in enumerate(record)}
    return np.arange(count + 1) * step, result


def real_defaults(fmu):
    """{name: start value} of the FMU's Real parameters, from its modelDescription.xml."""
    return {v.name: float(v.start) for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "parameter" and v.type == "Real"}


def wrap(angle):
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


# -- 1. guidance + kinematic vehicle on the circle -------------------------------------------------

CIRCLE_RADIUS_M = 10.0   # the guidance's default path: circle(cx=0, cy=0, R=10, dir=ccw)
GUIDANCE_PLANT_CONNECTIONS = (
    [("plant", name, "guidance", name) for name in ("x", "y", "psi", "u", "v")]
    + [("guidance", "psi_d", "plant", "psi_d"), ("guidance", "U_d", "plant", "U_d")])


def los_steady_offset(speed, radius, lookahead, heading_lag, course_lag):
    """Steady cross-track offset d [m] (outside the circle) of plain LOS with the kinematic plant.

    In a steady turn at yaw rate r every angle ramps at r, and each first-order lag trails its
    input by r times its time constant (kinematic_vehicle README): psi_d - psi = r T_psi and
    psi - chi = r T_chi (the course lags the heading: the steady-turn sideslip). On the circle the
    course is tangent, chi = alpha, so psi_d - alpha = r (T_psi + T_chi). LOS (eq. 30) sets
    psi_d - alpha = atan(-y_e/Delta), hence y_e = -Delta tan(r (T_psi + T_chi)): the vehicle runs
    outside the circle, at radius R + d, so r = U/(R + d). Solved here by fixed-point iteration
    (a contraction: d changes r by a factor 1/(1 + d/R) only).

    Neglected: the loop's delays of one to two communication steps (about r 2h = 0.005 rad of
    extra lag, i.e. Delta 0.005/cos^2 = 0.01 m) and the guidance's sampling offset of x_e.
    """
    offset = 0.0
    for _ in range(100):
        offset = lookahead * math.tan(speed / (radius + offset) * (heading_lag + course_lag))
    return offset


# The course lag of these loops: m11 / (d1 + d2 U) = 875.67 / (20 + 590.4 x 0.5) = 2.778 s, the
# vehicle's `mixed_bodies` set (fmus/vehicle/README.md, "One body"). The kinematic vehicle's
# default follows the vehicle's default body (6.48 s); on it, with the default heading lag of
# 2.5 s, the laws' default gains (and the bound below) are not made for the slower loop: these
# tests are about the laws closing the loop, so they keep the plant they were derived for.
COURSE_LAG_S = 875.6716 / (20.0 + 590.4 * 0.5)


def run_circle(built, law, stop, **guidance_params):
    members = {
        "guidance": (built["fmus"]["guidance.fmu"], {"law": law, **guidance_params}, {}),
        # from the circle's centre, heading north, at rest: the paper's start (y_e(0) = R)
        "plant": (built["fmus"]["kinematic_vehicle.fmu"],
                  {"x0": 0.0, "y0": 0.0, "psi0": 0.0, "T_chi": COURSE_LAG_S}, {}),
    }
    record = [("guidance", "y_e"), ("guidance", "beta_hat"), ("plant", "x"), ("plant", "y"),
              ("plant", "beta")]
    return run_loop(members, GUIDANCE_PLANT_CONNECTIONS, stop, STEP_S, record)


def lag_offset(built):
    """(LOS offset d [m], guidance defaults, plant defaults) for the FMUs as built."""
    guidance = real_defaults(built["fmus"]["guidance.fmu"])
    plant = {**real_defaults(built["fmus"]["kinematic_vehicle.fmu"]), "T_chi": COURSE_LAG_S}
    offset = los_steady_offset(speed=guidance["U_ref"], radius=CIRCLE_RADIUS_M,
                               lookahead=guidance["Delta"], heading_lag=plant["T_psi"],
                               course_lag=plant["T_chi"])
    return offset, guidance, plant


def _final(times, values):
    return values[times >= times[-1] - WINDOW_S]


def test_los_keeps_the_offset_derived_from_the_plant_lags(built):
    predicted, guidance, plant = lag_offset(built)
    times, result = run_circle(built, law=GuidanceLaw.LOS, stop=150.0)
    assert result["guidance.y_e"][0] == pytest.approx(CIRCLE_RADIUS_M)   # from the centre
    # d = 2 tan(0.05 x 5.28) = 0.51 m for the defaults: larger than Delta tan|beta| = 0.27 m of
    # the sideslip alone, because LOS lags the heading response (T_psi) as well
    y_e = _final(times, result["guidance.y_e"])
    distance = _final(times, np.hypot(result["plant.x"], result["plant.y"]))
    assert np.mean(y_e) == pytest.approx(-predicted, abs=0.05)
    assert np.ptp(y_e) < 0.05                          # settled: a steady offset, not a swing
    assert np.mean(distance) - CIRCLE_RADIUS_M == pytest.approx(predicted, abs=0.05)
    # the sideslip of the kinematic plant is the steady-turn value -r T_chi, r = U/(R + d)
    steady_rate = guidance["U_ref"] / (CIRCLE_RADIUS_M + predicted)
    assert np.mean(_final(times, result["plant.beta"])) == pytest.approx(
        -math.atan(steady_rate * plant["T_chi"]), abs=0.01)


# Compensating laws must do much better than LOS: a bound well below the uncompensated offset
# (0.51 m at the defaults, see los_steady_offset) and 2 % of R.
COMPENSATED_BOUND_M = 0.2


def alos_settling_time(built):
    """ALOS's slow mode: with y_e at its quasi-steady value -Delta (tan theta + beta_hat) (theta
    the LOS lag angle above), eq. 31 gives beta_hat_dot = -l U Delta cos(theta) (tan theta +
    beta_hat): time constant tau = 1/(l U Delta cos theta), 80 s at the defaults (Delta = 5 m).
    The run lasts the approach (30 s) + 3 tau (the initial compensation error down to e^-3 =
    5 %; at e^-2 = 14 % the larger offset of Delta = 5 m leaves 0.23 m) + the window."""
    offset, guidance, _plant = lag_offset(built)
    theta = math.atan(offset / guidance["Delta"])
    tau = 1.0 / (guidance["l_alos"] * guidance["U_ref"] * guidance["Delta"] * math.cos(theta))
    return tau, math.ceil((30.0 + 3.0 * tau + WINDOW_S) / 10.0) * 10.0


# ELOS and IELOS with the ESO fed psi_d (as printed in the paper's eq. 8) integrate the course
# error with gain k_eso; linearised around the circle, the loop is stable only for k_eso below
# about 0.2 1/s (docs/reproduction.md, section 4). They are tried at
# k_eso = 0.1, inside that range; the paper's k = 2 is pinned separately below.
STABLE_K_ESO = {GuidanceLaw.ELOS: 0.1, GuidanceLaw.IELOS: 0.1}


@pytest.mark.slow
@pytest.mark.parametrize("law", [GuidanceLaw.ALOS, GuidanceLaw.ILOS, GuidanceLaw.ELOS,
                                 GuidanceLaw.IELOS], ids=lambda law: law.name)
def test_compensating_laws_bring_the_vehicle_onto_the_circle(built, law):
    name = law.name
    stop = alos_settling_time(built)[1] if law == GuidanceLaw.ALOS else 150.0
    # the ESO on psi_d as printed (eso_heading = 0), as the comment above reasons; the FMU's
    # default is now the measured heading (the project's recommendation)
    extra = {"k_eso": STABLE_K_ESO[law], "eso_heading": 0} if law in STABLE_K_ESO else {}
    times, result = run_circle(built, law=law, stop=stop, **extra)
    y_e = _final(times, result["guidance.y_e"])
    distance = _final(times, np.hypot(result["plant.x"], result["plant.y"]))
    mean_abs = float(np.mean(np.abs(y_e)))
    assert mean_abs < COMPENSATED_BOUND_M, (
        f"{name}: mean |y_e| = {mean_abs:.3f} m over the last {WINDOW_S:g} s of {stop:g} s "
        f"(range {y_e.min():.3f} .. {y_e.max():.3f} m, beta_hat "
        f"{_final(times, result['guidance.beta_hat']).min():.2f} .. "
        f"{_final(times, result['guidance.beta_hat']).max():.2f} rad)")
    assert abs(np.mean(distance) - CIRCLE_RADIUS_M) < COMPENSATED_BOUND_M


# -- 2. vehicle + autopilot with constant set-points -----------------------------------------------

AUTOPILOT_CONNECTIONS = (
    [("plant", name, "autopilot", name) for name in ("psi", "r", "u", "z", "w")]
    + [("autopilot", name, "plant", name) for name in ("tau_X", "tau_Z", "tau_N")])
HEADING_BAND_RAD = math.radians(1.0)
SPEED_BAND_FRACTION = 0.02
DEPTH_BAND_M = 0.05


def _last_time_outside(matrix, initial, band):
    """Last time [s] at which the first state of x' = A x, x(0) = initial, is outside +-band."""
    times = np.linspace(0.0, 600.0, 60001)
    eigenvalues, vectors = np.linalg.eig(matrix)
    weights = np.linalg.solve(vectors, initial)
    first = np.real(np.exp(np.outer(times, eigenvalues)) @ (vectors[0] * weights))
    outside = np.nonzero(np.abs(first) > band)[0]
    return float(times[outside[-1]]) if outside.size else 0.0


def autopilot_settling_times(heading_step_rad, speed_setpoint, depth_step_m):
    """Settling times [s] into the bands of the three loops, linear, from the documented design
    (fmus/autopilot/README.md, "Tuning"): the gains of auh_autopilot_interface on the design
    plant built from the vehicle's default coefficients.

    Heading, error e = psi_d - psi: e' = -r, Iz r' = -N_r r + Kp e + I - Kd r, I' = Ki e.
    Surge, linearized at U_d with the drag feed-forward: e = u - U_d,
    m_u e' = -(d_u + Kp) e + I, I' = -Ki e, d_u = X_u + 2 X_uu U_d.
    Depth, e = z_d - z: e' = -w, m_w w' = -Z_w w + Kp e + I - Kd w, I' = Ki e.
    """
    from auh_autopilot_model import DEFAULT_PARAMETERS as gains
    from auh_vehicle_model import DEFAULT_PARAMETERS as plant

    def pid_on_mass_damper(mass, damping, kp, ki, kd):
        """States (e, rate, I): e' = -rate, mass rate' = -damping rate + kp e + I - kd rate,
        I' = ki e."""
        return np.array([[0.0, -1.0, 0.0],
                         [kp / mass, -(damping + kd) / mass, 1.0 / mass],
                         [ki, 0.0, 0.0]])

    heading = pid_on_mass_damper(plant["Iz"] + plant["added_inertia_yaw"],
                                 plant["damping_yaw_linear"],
                                 gains["Kp_psi"], gains["Ki_psi"], gains["Kd_psi"])
    surge_mass = plant["mass"] + plant["added_mass_surge_sway"]
    surge_damping = (plant["damping_surge_sway_linear"]
                     + 2.0 * plant["damping_surge_sway_quadratic"] * speed_setpoint)
    surge = np.array([[-(surge_damping + gains["Kp_u"]) / surge_mass, 1.0 / surge_mass],
                      [-gains["Ki_u"], 0.0]])
    depth = pid_on_mass_damper(plant["mass"] + plant["added_mass_heave"],
                               plant["damping_heave_linear"],
                               gains["Kp_z"], gains["Ki_z"], gains["Kd_z"])
    return {
        "heading": _last_time_outside(heading, np.array([heading_step_rad, 0.0, 0.0]),
                                      HEADING_BAND_RAD),
        "speed": _last_time_outside(surge, np.array([-speed_setpoint, 0.0]),
                                    SPEED_BAND_FRACTION * speed_setpoint),
        "depth": _last_time_outside(depth, np.array([depth_step_m, 0.0, 0.0]), DEPTH_BAND_M),
    }


@pytest.mark.parametrize("psi0_deg, psi_d_deg", [(0.0, 60.0), (-170.0, 170.0)],
                         ids=["60deg", "across-pi"])
def test_autopilot_brings_the_vehicle_to_its_set_points(built, psi0_deg, psi_d_deg):
    psi0, psi_d = math.radians(psi0_deg), math.radians(psi_d_deg)
    speed_d, depth0, depth_d = 0.5, 3.0, 4.0
    heading_step = float(wrap(psi_d - psi0))     # 60 deg, or -20 deg across +-pi
    settling = autopilot_settling_times(abs(heading_step), speed_d, depth_d - depth0)
    # Margin 2 on the slowest loop (depth, 40 s): the linear design ignores the thrust limits
    # (the 60 deg step asks 420 N.m of 240 available), the quadratic damping and the coupling
    # of surge and yaw through the shared horizontal propellers.
    stop = math.ceil(2.0 * max(settling.values()) / 5.0) * 5.0
    members = {
        "autopilot": (built["fmus"]["autopilot.fmu"], {},
                      {"psi_d": psi_d, "U_d": speed_d, "z_d": depth_d}),
        "plant": (built["fmus"]["vehicle.fmu"], {"psi0": psi0, "z0": depth0}, {}),
    }
    record = [("plant", "psi"), ("plant", "u"), ("plant", "z")]
    times, result = run_loop(members, AUTOPILOT_CONNECTIONS, stop, STEP_S, record)
    heading_error = wrap(psi_d - result["plant.psi"])
    assert heading_error[0] == pytest.approx(heading_step)
    final = times >= stop - 5.0
    assert np.max(np.abs(heading_error[final])) < HEADING_BAND_RAD
    assert np.max(np.abs(result["plant.u"][final] - speed_d)) < SPEED_BAND_FRACTION * speed_d
    assert np.max(np.abs(result["plant.z"][final] - depth_d)) < DEPTH_BAND_M
    # the short way round: the wrapped error never grows beyond the initial one plus the
    # design's overshoot (11.5 %, README), with margin; the long way (340 deg through 0) would
    # take it to 180 deg
    assert np.max(np.abs(heading_error)) <= 1.25 * abs(heading_step)


@pytest.mark.slow
@pytest.mark.parametrize("law", [GuidanceLaw.ELOS, GuidanceLaw.IELOS], ids=lambda law: law.name)
def test_at_the_papers_k_eso_of_2_elos_and_ielos_keep_oscillating(built, law):
    """The finding of docs/reproduction.md, pinned: at k_eso = 2 (above the ~0.2 1/s limit of
    the linearised loop) the cross-track error does not settle but keeps swinging, while the
    same law at k_eso = 0.1 settles."""
    name = law.name
    times, oscillating = run_circle(built, law=law, stop=150.0, k_eso=2.0, eso_heading=0)
    _, settled = run_circle(built, law=law, stop=150.0, k_eso=0.1, eso_heading=0)
    swing = np.ptp(_final(times, oscillating["guidance.y_e"]))
    assert swing > 0.5, f"{name}: y_e swings only {swing:.3f} m over the last {WINDOW_S:g} s"
    mean_oscillating = np.mean(np.abs(_final(times, oscillating["guidance.y_e"])))
    mean_settled = np.mean(np.abs(_final(times, settled["guidance.y_e"])))
    assert mean_settled < 0.5 * mean_oscillating, (name, mean_settled, mean_oscillating)
