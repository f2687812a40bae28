"""The heading loop set by a bandwidth and a damping (README "Tuning", "Heading loop by
bandwidth").

Truths: the roots of the design plant's closed-loop polynomial Iz s^3 + (N_r + Kd) s^2 + Kp s +
Ki computed by numpy from the gains the model uses (read back through its torque demand), against
the poles asked for; the README's rounded wn = 1 design (the raw defaults)."""
import numpy as np
import pytest

import auh_autopilot_model as ap

DESIGN_IZ = 334.125   # kg.m2 (heading_design_inertia's default)
DESIGN_NR = 30.0      # N.m.s


def _inputs(**values):
    base = dict(psi_d=0.0, U_d=0.0, z_d=0.0, psi=0.0, r=0.0, u=0.0, z=0.0, w=0.0)
    base.update(values)
    return base


def gains_in_use(params):
    """(Kp, Ki, Kd) as the model applies them: the demand of a pure heading error gives Kp, of a
    pure rate gives -Kd, and one second of integration (no saturation) gives Ki."""
    model = ap.AutopilotModel(dict(params))
    model.start(_inputs(psi_d=0.01))
    kp = model.outputs["tau_N_demand"] / 0.01
    model.step(_inputs(psi_d=0.01), 1.0)
    ki = (model.outputs["tau_N_demand"] - kp * 0.01) / 0.01
    rate_model = ap.AutopilotModel(dict(params))
    rate_model.start(_inputs(r=0.01))
    kd = -rate_model.outputs["tau_N_demand"] / 0.01
    return kp, ki, kd


@pytest.mark.parametrize("bandwidth, damping", [(0.5, 1.0), (1.0, 1.0), (2.0, 0.7),
                                                (0.3, 1.5)])
def test_placed_gains_put_the_design_loop_poles_where_asked(bandwidth, damping):
    kp, ki, kd = gains_in_use({"heading_bandwidth": bandwidth, "heading_damping": damping})
    poles = np.sort_complex(np.roots([DESIGN_IZ, DESIGN_NR + kd, kp, ki]))
    wanted = np.sort_complex(np.concatenate([
        np.roots([1.0, 2.0 * damping * bandwidth, bandwidth ** 2]), [-bandwidth / 10.0]]))
    assert poles == pytest.approx(wanted, abs=1e-6 * bandwidth)


def test_bandwidth_one_gives_the_raw_defaults_they_were_rounded_from():
    placed = gains_in_use({"heading_bandwidth": 1.0})
    raw = gains_in_use({})
    assert raw == pytest.approx((401.0, 33.41, 671.7), rel=1e-12)   # bandwidth 0: raw gains
    assert placed == pytest.approx(raw, rel=2e-4)


def test_a_raw_gain_beside_a_bandwidth_is_refused_with_both_names():
    with pytest.raises(ValueError, match="Kp_psi = 500.0.*heading_bandwidth = 1.0"):
        ap.AutopilotModel({"heading_bandwidth": 1.0, "Kp_psi": 500.0})
    model = ap.AutopilotModel({"Kp_psi": 500.0})   # raw gains alone: fine
    with pytest.raises(ValueError, match="heading_bandwidth"):
        model.set_parameter("heading_bandwidth", 1.0)
    assert model.params["heading_bandwidth"] == 0.0   # the refused value is not kept


def test_a_bandwidth_too_low_for_the_plant_damping_is_refused():
    # Kd = Iz (2 zeta wn + wn/10) - N_r < 0 below wn = 30 / (334.125 x 2.1) = 0.0428 rad/s
    with pytest.raises(ValueError, match="negative"):
        ap.AutopilotModel({"heading_bandwidth": 0.04})
    ap.AutopilotModel({"heading_bandwidth": 0.045})
