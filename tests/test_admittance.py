"""The admittance law (eqs. 18-23, 48)."""

import numpy as np
import pytest

from controller.admittance import AdmittanceLaw, AdmittanceParameters, required_tool_velocity
from controller.errors import VdcError

TABLE1 = dict(M_d=[25.0, 25.0, 12.5], D_d=[250.0, 250.0, 125.0], K_d=[0.0, 0.0, 0.0])
SECTION53 = dict(M_d=[200.0, 200.0, 40.0], D_d=[1000.0, 1000.0, 200.0],
                 K_d=[15000.0, 15000.0, 1200.0])


def test_lambdas_of_table_1_equal_eq_20():
    p = AdmittanceParameters(**TABLE1, M_rot=[0.15] * 3, D_rot=[1.5] * 3, K_rot=[0.0] * 3,
                             orientation="compliant")
    np.testing.assert_allclose(p.Lambda_a, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(p.Lambda_b, [0.1, 0.1, 0.1])
    np.testing.assert_allclose(p.Lambda_c, [0.004, 0.004, 0.008])
    lam = p.lambdas()
    np.testing.assert_allclose(lam[:, 3], [0.0, 0.1, 2.0 / 3.0])  # Table 1, x rotation


def test_lambdas_of_section_5_3_equal_the_papers_values():
    p = AdmittanceParameters(**SECTION53)
    np.testing.assert_allclose(p.Lambda_a, [15.0, 15.0, 6.0])
    np.testing.assert_allclose(p.Lambda_b, [0.2, 0.2, 0.2])
    np.testing.assert_allclose(p.Lambda_c, [0.001, 0.001, 0.005])


def test_hold_mode_uses_a_proportional_orientation_law():
    p = AdmittanceParameters(**TABLE1, hold_gain=[4.0, 5.0, 6.0])
    np.testing.assert_allclose(p.lambdas()[:, 3:], [[4.0, 5.0, 6.0], [0, 0, 0], [0, 0, 0]])


@pytest.mark.parametrize(
    "field, value",
    [
        ("M_d", [np.nan, 1.0, 1.0]),
        ("M_d", [-1.0, 1.0, 1.0]),
        ("D_d", [0.0, 1.0, 1.0]),
        ("D_d", [250.0, -1.0, 1.0]),
        ("D_d", [250.0, 250.0]),
        ("K_d", [0.0, -5.0, 0.0]),
        ("K_d", [[0.0, 0.0, 0.0]]),
        ("K_d", [0.0, np.inf, 0.0]),
        ("K_d", "stiff"),
        ("D_rot", [1.5, 0.0, 1.5]),
        ("M_rot", [0.1, np.nan, 0.1]),
        ("K_rot", [-1.0, 0.0, 0.0]),
        ("hold_gain", [-1.0, 1.0, 1.0]),
        ("orientation", "wobbly"),
    ],
)
def test_bad_admittance_values_raise_an_error_naming_the_field(field, value):
    args = dict(TABLE1)
    args[field] = value
    with pytest.raises(VdcError, match=field):
        AdmittanceParameters(**args)


def test_parameters_are_read_only():
    p = AdmittanceParameters(**TABLE1)
    with pytest.raises(ValueError):
        p.D_d[0] = 1.0


def test_required_tool_velocity_is_eq_19():
    rng = np.random.default_rng(0)
    la, lb, lc = rng.uniform(0, 10, 3), rng.uniform(0, 1, 3), rng.uniform(0, 0.01, 3)
    xd_dot, x_d, x, xd_ddot, x_ddot, f_d, f_e = rng.normal(size=(7, 3))
    got = required_tool_velocity(xd_dot, x_d, x, xd_ddot, x_ddot, f_d, f_e, la, lb, lc)
    np.testing.assert_allclose(got, xd_dot + la * (x_d - x) + lb * (xd_ddot - x_ddot)
                               + lc * (f_e - f_d))


def test_at_rest_the_law_puts_the_tool_at_f_over_k_d():
    p = AdmittanceParameters(**SECTION53)
    f = np.array([10.0, -10.0, 10.0])
    x = f / p.K_d  # where the tool must be under a constant push (x_d = 0)
    z = np.zeros(3)
    v = required_tool_velocity(z, z, x, z, z, z, f, p.Lambda_a, p.Lambda_b, p.Lambda_c)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)


def test_p_E_vanishes_when_the_target_admittance_holds():
    # Eq. (48): if (18) holds, xr_dot = x_dot (eq. 22) and the virtual power
    # flow at {E} is zero; also its expanded quadratic form, term by term.
    rng = np.random.default_rng(1)
    for _ in range(100):
        m, d, k = rng.uniform(0, 50, 3), rng.uniform(1, 500, 3), rng.uniform(0, 5000, 3)
        p = AdmittanceParameters(M_d=m, D_d=d, K_d=k)
        la, lb, lc = p.Lambda_a, p.Lambda_b, p.Lambda_c
        x, x_d, v, v_d, a, a_d, f_d = rng.normal(size=(7, 3))
        f_e = f_d + m * (a - a_d) + d * (v - v_d) + k * (x - x_d)  # (18), forces on the robot
        v_r = required_tool_velocity(v_d, x_d, x, a_d, a, f_d, f_e, la, lb, lc)
        force_error = f_e - f_d
        p_e = (v_r - v) @ force_error
        assert abs(p_e) < 1e-9 * (1.0 + np.abs(force_error).max() * np.abs(v).max())
        ex, ev, ea = x_d - x, v_d - v, a_d - a
        expanded = (ex @ ((k * lc * k - la * k) * ex) + ev @ ((d * lc * d - d) * ev)
                    + ea @ ((m * lc * m - lb * m) * ea) + ev @ ((2 * d * lc * k - la * d - k) * ex)
                    + ea @ ((2 * d * lc * m - lb * d - m) * ev) + ea @ ((2 * m * lc * k - lb * k - la * m) * ex))
        assert abs(expanded) < 1e-9 * (1.0 + np.abs(k).max() + np.abs(d).max())


def _law_velocity(law, wrench, ticks):
    out = []
    z3, z6 = np.zeros(3), np.zeros(6)
    for _ in range(ticks):
        out.append(law.required_velocity(z3, z3, z3, z3, z6, z6, wrench).copy())
    return np.array(out)


def test_a_gain_change_is_blended_without_a_jump():
    wrench = np.array([10.0, 0, 0, 0, 0, 0])
    old, new = AdmittanceParameters(**TABLE1), AdmittanceParameters(**{**TABLE1, "D_d": [100.0, 250.0, 125.0]})
    steps = {}
    for blend in (0.0, 0.08):
        law = AdmittanceLaw(old, 1e-3, blend_time=blend)
        before = _law_velocity(law, wrench, 10)
        law.set_parameters(new)
        after = _law_velocity(law, wrench, 200)
        v = np.vstack([before, after])[:, 0]
        steps[blend] = np.abs(np.diff(v)).max()
        np.testing.assert_allclose(after[-1, 0], 10.0 / 100.0)  # ends at the new Lambda_c f
        np.testing.assert_allclose(law.current, new.lambdas())
    jump = 10.0 / 100.0 - 10.0 / 250.0
    assert steps[0.0] == pytest.approx(jump)
    assert steps[0.08] < 0.03 * jump  # smoothstep over 80 ticks: max slope 1.5 / 80


def test_a_blend_interrupted_by_another_change_starts_where_it_is():
    law = AdmittanceLaw(AdmittanceParameters(**TABLE1), 1e-3, blend_time=0.1)
    wrench = np.array([10.0, 0, 0, 0, 0, 0])
    law.set_parameters(AdmittanceParameters(**{**TABLE1, "D_d": [100.0, 250.0, 125.0]}))
    first = _law_velocity(law, wrench, 50)
    law.set_parameters(AdmittanceParameters(**TABLE1))
    second = _law_velocity(law, wrench, 150)
    v = np.concatenate([first[:, 0], second[:, 0]])
    assert np.abs(np.diff(v)).max() < 0.03 * (0.1 - 0.04)
    assert v[-1] == pytest.approx(0.04)


def test_rotation_compliance_about_x_only_keeps_the_other_axes_held():
    base = AdmittanceParameters(M_d=[25, 25, 12.5], D_d=[250, 250, 125], K_d=[0, 0, 0],
                                M_rot=[0.15] * 3, D_rot=[1.5] * 3, K_rot=[0] * 3)
    lam = base.with_rotation_compliance((True, False, False)).lambdas()
    np.testing.assert_allclose(lam[:, 3], [0.0, 0.1, 1 / 1.5])
    np.testing.assert_allclose(lam[:, 4:], base.lambdas()[:, 4:])


def test_compliant_axes_must_be_three_booleans():
    with pytest.raises(VdcError, match="compliant_axes"):
        AdmittanceParameters(M_d=[1, 1, 1], D_d=[1, 1, 1], K_d=[0, 0, 0], compliant_axes=(1, 0))


@pytest.mark.parametrize("freq_hz", [0.1, 0.5, 0.87, 1.5, 3.0])
def test_virtual_model_form_renders_the_analytic_admittance(freq_hz):
    # Independent reference: H(jw) = 1 / (-M w^2 + j D w + K) of eq. (18).
    p = AdmittanceParameters(**SECTION53, form="virtual_model")
    law = AdmittanceLaw(p, dt=1e-3)
    law.reset_virtual_model(np.zeros(3), np.zeros(3))
    w = 2 * np.pi * freq_hz
    t = np.arange(int(round(10.0 / freq_hz * 1000))) * 1e-3  # ten periods
    z3 = np.zeros(3)
    xs = np.empty((t.size, 3))
    for k, tk in enumerate(t):
        x_c, _, _ = law.virtual_target(z3, z3, z3, np.full(3, 10.0 * np.sin(w * tk)))
        xs[k] = x_c
    keep = t > t[-1] / 2  # steady state
    t_state = t[keep] + 1e-3  # the step at t_k gives the model's state at t_k + dt
    basis = np.column_stack([np.sin(w * t_state), np.cos(w * t_state), np.ones(keep.sum())])
    for axis in range(3):
        a, b, _ = np.linalg.lstsq(basis, xs[keep, axis], rcond=None)[0]
        # x_c(t) = 10 |H| sin(w t + arg H): a = 10 |H| cos(arg), b = 10 |H| sin(arg)
        rendered = (a + 1j * b) / 10.0
        desired = 1.0 / (-p.M_d[axis] * w * w + 1j * p.D_d[axis] * w + p.K_d[axis])
        assert 20 * np.log10(abs(rendered / desired)) == pytest.approx(0.0, abs=0.05)
        assert np.degrees(np.angle(rendered / desired)) == pytest.approx(0.0, abs=0.5)


def test_virtual_model_form_tracks_the_model_with_the_tracking_gain_only():
    p = AdmittanceParameters(**SECTION53, form="virtual_model", virtual_tracking_gain=25.0)
    lam = p.lambdas()
    np.testing.assert_allclose(lam[:, :3], [[25.0] * 3, [0.0] * 3, [0.0] * 3])
    np.testing.assert_allclose(lam[:, 3:], AdmittanceParameters(**SECTION53).lambdas()[:, 3:])


def test_the_virtual_model_is_tracked_ahead_by_its_lead():
    # x_c + tau v_c and v_c + tau a_c: a first-order prediction of the model tau later.
    tau, dt = 0.005, 1e-3
    plain = AdmittanceLaw(AdmittanceParameters(**SECTION53, form="virtual_model"), dt=dt)
    led = AdmittanceLaw(AdmittanceParameters(**SECTION53, form="virtual_model", virtual_lead=tau),
                        dt=dt)
    zero, push = np.zeros(3), np.array([0.0, 0.0, 10.0])
    for law in (plain, led):
        law.reset_virtual_model(zero, zero)
    for _ in range(200):
        x0, v0, _ = plain.virtual_target(zero, zero, zero, push)
        x1, v1, _ = led.virtual_target(zero, zero, zero, push)
        a_c = plain.virtual_state[2].copy()
        np.testing.assert_allclose(x1, x0 + tau * v0, atol=1e-15)
        np.testing.assert_allclose(v1, v0 + tau * a_c, atol=1e-15)
    assert v0[2] > 0 and x1[2] > x0[2]  # ahead along the push


@pytest.mark.parametrize("changes, field", [
    (dict(form="integrated"), "form"),
    (dict(form="virtual_model", M_d=[0.0, 1.0, 1.0]), "M_d"),
    (dict(form="virtual_model", virtual_tracking_gain=0.0), "virtual_tracking_gain"),
    (dict(virtual_tracking_gain=float("nan")), "virtual_tracking_gain"),
    (dict(virtual_lead=-0.001), "virtual_lead"),
    (dict(virtual_lead=0.05), "virtual_lead"),
    (dict(virtual_lead=float("nan")), "virtual_lead"),
])
def test_bad_admittance_forms_are_refused_naming_the_field(changes, field):
    args = dict(SECTION53)
    args.update(changes)
    with pytest.raises(VdcError, match=field):
        AdmittanceParameters(**args)
