"""Model API: sub-stepping, state restore, start, validation, and the interface table.

Truths: exact rational arithmetic for the sub-step count, the held-input semantics (one step of
h is n steps of h/n), the PID law at t0 by hand, and perturbation of every input for the
declared initial dependencies.
"""
import math
from fractions import Fraction

import numpy as np
import pytest

import auh_autopilot_interface as interface
import auh_autopilot_model as ap


def _inputs(**values):
    base = dict(psi_d=0.0, U_d=0.0, z_d=0.0, psi=0.0, r=0.0, u=0.0, z=0.0, w=0.0)
    base.update(values)
    return base


@pytest.mark.parametrize("h", ["0.05", "0.1", "0.3", "0.7", "0.025", "0.001", "1.0", "0.015"])
@pytest.mark.parametrize("dt", ["0.01", "0.1", "0.005"])
def test_substep_count_is_the_exact_ceiling(h, dt):
    expected = math.ceil(Fraction(h) / Fraction(dt))   # exact decimal arithmetic
    assert ap.substep_count(float(h), float(dt)) == expected


def _saturating_inputs(k):
    """Inputs that saturate yaw and depth part of the time, so that clamping switches."""
    return _inputs(psi_d=2.5 * math.sin(0.05 * k), U_d=0.6, z_d=8.0 * math.cos(0.03 * k),
                   psi=0.1 * k % 3.0, r=0.05 * math.cos(0.2 * k), u=0.3, z=1.0, w=0.02,
                   r_d=0.01)


def test_one_step_equals_its_substeps_bit_for_bit():
    coarse, fine = ap.AutopilotModel({}), ap.AutopilotModel({})
    coarse.start(_saturating_inputs(0))
    fine.start(_saturating_inputs(0))
    for k in range(60):
        held = _saturating_inputs(k)
        coarse.step(held, 0.1)          # 10 sub-steps of 0.01 s
        for _ in range(10):
            fine.step(held, 0.01)
        assert coarse.states == fine.states
        assert coarse.outputs == fine.outputs


def test_restored_states_and_outputs_continue_bit_for_bit():
    original = ap.AutopilotModel({})
    original.start(_saturating_inputs(0))
    for k in range(40):
        original.step(_saturating_inputs(k), 0.05)
    saved_states, saved_outputs = dict(original.states), dict(original.outputs)
    reference = []
    for k in range(40, 90):
        original.step(_saturating_inputs(k), 0.05)
        reference.append(dict(original.outputs))
    assert any(v != 0.0 for v in saved_states.values())

    restored = ap.AutopilotModel({})
    restored.start(_inputs())
    restored.states.update(saved_states)
    restored.outputs.update(saved_outputs)
    for k, expected in zip(range(40, 90), reference):
        restored.step(_saturating_inputs(k), 0.05)
        assert restored.outputs == expected


def test_start_gives_the_control_law_at_t0_with_zero_integrals():
    p = ap.DEFAULT_PARAMETERS
    inputs = _inputs(psi_d=0.2, psi=0.1, r=0.01, U_d=0.4, u=0.35, z_d=3.5, z=3.4, w=0.01)
    model = ap.AutopilotModel({})
    model.start(inputs)
    tau_N = p["Kp_psi"] * 0.1 - p["Kd_psi"] * 0.01
    tau_X = p["X_u"] * 0.4 + p["X_uu"] * 0.16 + p["Kp_u"] * 0.05
    tau_Z = p["Kp_z"] * 0.1 - p["Kd_z"] * 0.01
    out = model.outputs
    assert out["tau_N"] == pytest.approx(tau_N, rel=1e-9)
    assert out["tau_X"] == pytest.approx(tau_X, rel=1e-9)
    assert out["tau_Z"] == pytest.approx(tau_Z, rel=1e-9)
    assert out["thrust_1"] - out["thrust_2"] == pytest.approx(tau_N / p["arm_y"], rel=1e-9)
    assert all(v == 0.0 for v in model.states.values())


BAD_VALUES = [
    ("T_max_h", 0.0), ("T_max_h", -200.0), ("T_max_v", 0.0), ("T_max_v", -1.0),
    ("arm_y", 0.0), ("arm_y", -0.6), ("dt", 0.0), ("dt", -0.01),
    ("Kp_psi", -1.0), ("Ki_psi", -0.1), ("Kd_psi", -5.0), ("Kp_u", -1.0), ("Ki_u", -1.0),
    ("Kp_z", -1.0), ("Ki_z", -1.0), ("Kd_z", -1.0), ("X_u", -20.0), ("X_uu", -1.0),
    ("N_r", -1.0), ("N_rr", -1.0),
    ("Kp_psi", float("nan")), ("T_max_h", float("inf")), ("dt", float("nan")),
    ("X_uu", float("-inf")), ("arm_y", "0.6"), ("anti_windup", 2), ("anti_windup", 0.5),
    ("no_such_gain", 1.0),
]


@pytest.mark.parametrize("name, value", BAD_VALUES)
def test_bad_parameters_raise_value_error_naming_parameter_and_value(name, value):
    with pytest.raises(ValueError) as caught:
        ap.AutopilotModel({name: value})
    assert f"parameter {name} = {value!r}" in str(caught.value)
    model = ap.AutopilotModel({})
    with pytest.raises(ValueError, match=f"parameter {name} ="):
        model.set_parameter(name, value)
    if name in ap.DEFAULT_PARAMETERS:
        assert model.params[name] == ap.DEFAULT_PARAMETERS[name]   # refused value not kept


def test_bad_communication_step_is_refused():
    model = ap.AutopilotModel({})
    model.start(_inputs())
    for h in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="communication step h"):
            model.step(_inputs(), h)


def test_interface_table_matches_the_model():
    names = [v.name for v in interface.VARIABLES]
    assert len(set(names)) == len(names)                      # unique names
    model = ap.AutopilotModel({})
    model.start(_inputs())
    by_causality = lambda c: {v.name for v in interface.VARIABLES if v.causality == c}
    outputs = by_causality("output")
    inputs = by_causality("input")
    assert set(model.outputs) == outputs
    assert set(model.states) == by_causality("local")
    # The connector contract (docs/connector-contract.md).
    assert {"psi_d", "U_d", "z_d", "psi", "r", "u", "z", "w"} <= inputs
    assert {"tau_X", "tau_Z", "tau_N"} | {f"thrust_{i}" for i in range(1, 7)} <= outputs
    assert set(interface.INITIAL_DEPENDENCIES) == outputs
    for variable in interface.VARIABLES:
        if variable.causality == "parameter":
            ap.AutopilotModel({variable.name: variable.start})  # every default passes validation


def test_initial_dependencies_are_exactly_the_inputs_that_matter():
    """Perturb each input at generic operating points: an output changes only with a declared
    input, and each declared input changes it somewhere (saturated or not)."""
    rng = np.random.default_rng(5)
    inputs_names = [v.name for v in interface.VARIABLES if v.causality == "input"]
    changed = {name: set() for name in interface.INITIAL_DEPENDENCIES}
    for _ in range(60):
        base = {n: float(rng.uniform(-1.0, 1.0)) for n in inputs_names}
        model = ap.AutopilotModel({})
        model.start(base)
        reference = dict(model.outputs)
        for name in inputs_names:
            model.start(dict(base, **{name: base[name] + 0.05}))
            for output, value in model.outputs.items():
                # Beyond rounding: arm (T1 - T2) carries the ulps of the common-mode thrust.
                if abs(value - reference[output]) > 1e-12 * (1.0 + abs(reference[output])):
                    changed[output].add(name)
    for output, declared in interface.INITIAL_DEPENDENCIES.items():
        assert changed[output] == set(declared), output
