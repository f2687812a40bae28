"""COLOS (auh_guidance_colos; fmus/guidance/README.md, "COLOS") against independent truths: the
analytic lead and crab angle of a point mass, the current a simulated point-mass vehicle is
given, the closed form of the trim's gate, the wrap of the rate feed-forward.

The plant of these tests is the earth-frame point mass of eq. C4 integrated by classical RK4
here (not the guidance's Euler): m V_dot = tau e(psi) - D(|V - V_c|)(V - V_c), p_dot = V, its
heading set to psi_d at each communication step (an ideal heading loop)."""
import math

import pytest

import auh_guidance_colos as colos
from auh_guidance_model import COLOS, GuidanceModel

MODEL = colos.VehicleModel(2043.6, 20.0, 590.4)   # the FMU's defaults (the one-body AUH)


def drag_force(model, speed):
    return (model.drag_linear + model.drag_quadratic * speed) * speed


@pytest.mark.parametrize("speed, radius", [(0.5, 10.0), (0.3, 10.0), (0.7, 25.0)])
def test_the_heading_leads_the_course_by_the_analytic_lead_of_a_steady_turn(speed, radius):
    """A point mass on a circle at constant speed U needs the normal force m U^2 / R from its
    thrust: tan(psi - chi) = m (U^2 / R) / (D(U) U)."""
    command = colos.CourseCommand(0.7, speed / radius)
    heading = colos.heading_for_course(command, speed, 0.0, 0.0, MODEL, 0.0)
    lead = math.atan(MODEL.mass * speed * speed / radius / drag_force(MODEL, speed))
    assert heading - 0.7 == pytest.approx(lead, rel=1e-12)


@pytest.mark.parametrize("current", [0.2, -0.15])
def test_on_a_straight_course_the_heading_crabs_into_a_cross_current(current):
    """No turn: the thrust points along the water velocity U e(chi) - V_c; with the current
    across the course (V_c = c n(chi)) the crab is -atan(c / U)."""
    chi, speed = -2.4, 0.5
    command = colos.CourseCommand(chi, 0.0)
    heading = colos.heading_for_course(command, speed, -current * math.sin(chi),
                                       current * math.cos(chi), MODEL, 0.0)
    assert heading - chi == pytest.approx(-math.atan(current / speed), rel=1e-12)


class PointMass:
    """The plant of C4, RK4 with 10 sub-steps per step, heading and thrust held."""

    def __init__(self, model, current, position, velocity):
        self.model, self.current = model, current
        self.state = (*position, *velocity)

    def rates(self, state, heading, thrust):
        _, _, vn, ve = state
        wn, we = vn - self.current[0], ve - self.current[1]
        damping = self.model.drag_linear + self.model.drag_quadratic * math.hypot(wn, we)
        return (vn, ve, (thrust * math.cos(heading) - damping * wn) / self.model.mass,
                (thrust * math.sin(heading) - damping * we) / self.model.mass)

    def step(self, heading, thrust, h, substeps=10):
        dt = h / substeps
        for _ in range(substeps):
            s = self.state
            k1 = self.rates(s, heading, thrust)
            k2 = self.rates(tuple(a + 0.5 * dt * b for a, b in zip(s, k1)), heading, thrust)
            k3 = self.rates(tuple(a + 0.5 * dt * b for a, b in zip(s, k2)), heading, thrust)
            k4 = self.rates(tuple(a + dt * b for a, b in zip(s, k3)), heading, thrust)
            self.state = tuple(a + dt / 6.0 * (b + 2.0 * c + 2.0 * d + e)
                               for a, b, c, d, e in zip(s, k1, k2, k3, k4))

    def inputs(self, heading, thrust):
        """The guidance's inputs: position, heading, velocity over ground in body axes."""
        x, y, vn, ve = self.state
        cos_psi, sin_psi = math.cos(heading), math.sin(heading)
        return {"x": x, "y": y, "psi": heading, "u": vn * cos_psi + ve * sin_psi,
                "v": -vn * sin_psi + ve * cos_psi, "tau_X": thrust}


def closed_loop(path, current, duration, h=0.01, start=(0.0, 0.0), params=None, plant=MODEL,
                watch=None):
    """COLOS steering the point mass (ideal heading; a PI speed loop holds the surge over
    ground at U_ref, as the AUH's autopilot does: COLOS takes the ground speed as at least
    U_ref); the guidance after the run and the |y_e| of its last 30 s. Without the trim unless
    the params give it: with the plant's own model the rest is exact. `watch(outputs)`, if
    given, sees the guidance's outputs after every step."""
    guidance = GuidanceModel({"law": COLOS, "path": path, "Delta": 3.0, "k_trim": 0.0,
                              **(params or {})})
    plant = PointMass(plant, current, start, (0.5, 0.0))
    heading, thrust, integral = 0.0, drag_force(MODEL, 0.5), 0.0
    guidance.start(plant.inputs(heading, thrust))
    tail = []
    for k in range(round(duration / h)):
        heading = guidance.outputs["psi_d"]
        error = 0.5 - plant.inputs(heading, thrust)["u"]
        integral += h * 400.0 * error
        thrust = max(0.0, drag_force(MODEL, 0.5) + 1000.0 * error + integral)
        plant.step(heading, thrust, h)
        guidance.step(plant.inputs(heading, thrust), h)
        if watch is not None:
            watch(guidance.outputs)
        if (k + 1) * h > duration - 30.0:
            tail.append(abs(guidance.outputs["y_e"]))
    return guidance, tail


@pytest.mark.slow
@pytest.mark.parametrize("current", [(0.15, -0.1), (-0.2, 0.0), (0.0, 0.0)])
def test_the_observer_finds_the_current_the_plant_was_given(current):
    """The estimate converges to the simulated current, both components, on a straight path
    (the surge force is an input, so no turn is needed to tell the current from the thrust)."""
    guidance, tail = closed_loop("line(0, 0, 100, 30)", current, 100.0)
    assert guidance.outputs["current_north"] == pytest.approx(current[0], abs=1e-4)
    assert guidance.outputs["current_east"] == pytest.approx(current[1], abs=1e-4)
    assert tail[-1] < 1e-3   # the course LOS converges with the time constant Delta / U = 6 s


def test_the_sideslip_output_stays_wrapped_as_the_heading_crosses_pi():
    """beta_hat = chi_d - psi_d, wrapped: on the circle the course and the heading cross
    +-pi at slightly different times, and the difference of the two wrapped angles would
    jump by 2 pi there; wrapped it stays the crab plus the lead, well under 1 rad."""
    seen = []
    closed_loop("circle(cx=0, cy=0, R=10, dir=ccw)", (0.0, 0.2), 40.0, start=(10.0, 0.0),
                watch=lambda outputs: seen.append((outputs["beta_hat"], outputs["psi_d"])))
    assert any(abs(psi_d) > 3.0 for _beta, psi_d in seen)   # the heading went through pi
    assert all(-math.pi < beta <= math.pi and abs(beta) < 1.0 for beta, _psi_d in seen)


@pytest.mark.slow
@pytest.mark.parametrize("direction", [0.0, 1.3, math.pi, -2.2])
def test_the_circle_is_held_in_a_current_with_the_model_of_the_plant(direction):
    """On the 10 m circle in 0.2 m/s from any direction, with the vehicle model right, the
    course command, the crab and the lead leave millimetres (the paper's IELOS keeps 0.7 to
    0.9 m on the dynamic plant, docs/currents.md)."""
    current = (0.2 * math.cos(direction), 0.2 * math.sin(direction))
    guidance, tail = closed_loop("circle(cx=0, cy=0, R=10, dir=ccw)", current, 200.0,
                                 start=(10.0, 0.0))
    assert max(tail) < 0.02
    assert math.hypot(guidance.outputs["current_north"] - current[0],
                      guidance.outputs["current_east"] - current[1]) < 1e-3


@pytest.mark.slow
def test_the_trim_takes_up_what_the_vehicle_model_misses():
    """The plant 20 % heavier and 20 % less draggy than the guidance's model, on the circle in
    a current: the trim takes up the part of the error that is constant along the path (what
    is left varies with the water speed around the lap), halving the largest error."""
    plant = colos.VehicleModel(1.2 * MODEL.mass, 0.8 * MODEL.drag_linear,
                               0.8 * MODEL.drag_quadratic)
    current = (0.0, 0.15)
    path = "circle(cx=0, cy=0, R=10, dir=ccw)"
    _, untrimmed = closed_loop(path, current, 200.0, start=(10.0, 0.0), plant=plant)
    _, trimmed = closed_loop(path, current, 200.0, start=(10.0, 0.0), plant=plant,
                             params={"k_trim": 0.1})
    assert sum(trimmed) / len(trimmed) < 0.5 * sum(untrimmed) / len(untrimmed)
    assert max(trimmed) < 0.5 * max(untrimmed)


def test_the_trim_integrates_fastest_at_the_gate():
    """C2: k y / (1 + (y / g)^2) has its maximum k g / 2 at y = g, and is odd."""
    k_trim, gate = 0.03, 0.3
    samples = [i * 1e-3 for i in range(1, 3000)]
    best = max(samples, key=lambda y: colos.trim_rate(y, k_trim, gate))
    assert best == pytest.approx(gate, abs=1e-3)
    assert colos.trim_rate(gate, k_trim, gate) == pytest.approx(k_trim * gate / 2.0, rel=1e-15)
    assert colos.trim_rate(-0.7, k_trim, gate) == -colos.trim_rate(0.7, k_trim, gate)


def test_the_rate_feed_forward_wraps_across_pi_and_is_bounded():
    assert colos.rate_feedforward(-3.1, 3.1, 1.0, 1.0) == pytest.approx(2 * math.pi - 6.2,
                                                                        rel=1e-12)
    assert colos.rate_feedforward(0.5, 0.0, 0.01, 0.2) == 0.2
    assert colos.rate_feedforward(-0.5, 0.0, 0.01, 0.2) == -0.2


def test_the_current_estimate_is_projected_into_its_bound():
    assert colos.bounded_current(3.0, 4.0, 1.0) == pytest.approx((0.6, 0.8), rel=1e-15)
    assert colos.bounded_current(0.3, -0.4, 1.0) == (0.3, -0.4)


def test_the_observer_needs_an_inertia():
    with pytest.raises(ValueError, match=r"^parameter model_mass = 0\.0: the current observer"):
        GuidanceModel({"law": COLOS, "model_mass": 0.0})
    GuidanceModel({"law": COLOS, "model_mass": 0.0, "current_observer": 0})   # accepted


def test_r_d_is_the_rate_of_psi_d_and_the_paper_laws_give_none():
    """r_d after a step is (psi_d - psi_d before) / h, wrapped; 0 for the paper's laws."""
    inputs = {"x": 2.0, "y": -1.0, "psi": 0.3, "u": 0.5, "v": 0.05, "tau_X": 170.0}
    model = GuidanceModel({"law": COLOS, "r_d_max": 10.0})
    model.start(inputs)
    before = model.outputs["psi_d"]
    model.step(dict(inputs, x=2.005), 0.01)
    change = math.remainder(model.outputs["psi_d"] - before, 2 * math.pi)
    assert model.outputs["r_d"] == pytest.approx(change / 0.01, rel=1e-12)
    paper = GuidanceModel({"law": 4})
    paper.start(inputs)
    paper.step(dict(inputs, x=2.005), 0.01)
    assert paper.outputs["r_d"] == 0.0
