"""The impedance analysis against closed-form second-order results and independent computations."""

import math

import control as ct
import numpy as np
import pytest

from weaver_sandbox.core import paper
from weaver_sandbox.core.analysis import contact_loop as cl
from weaver_sandbox.core.analysis import continuous as co
from weaver_sandbox.core.analysis import discretisation as di
from weaver_sandbox.core.analysis import second_order as so
from weaver_sandbox.core.analysis import summary as su
from weaver_sandbox.core.impedance_model import OPENSHC_TIME_SCALE, ImpedanceModel
from weaver_sandbox.core.robot import WEAVER

LOAD_N = 23.0
CASES = [  # (omega0 rad/s, D): under-, lightly under-, critically and over-damped
    (3.0, 0.2),
    (paper.IMPEDANCE_OMEGA0_RAD_S, paper.IMPEDANCE_DAMPING_RATIO),
    (5.0, 1.0),
    (2.0, 2.0),
]


def _imp(w0, d, c=paper.IMPEDANCE_STIFFNESS_N_PER_M, time_scale=1.0):
    return ImpedanceModel.from_natural(c, w0, d, time_scale)


# --- the model of eq. (20) -------------------------------------------------------------------


def test_transfer_function_is_eq_20_with_its_sign():
    imp = ImpedanceModel.paper()
    m = paper.IMPEDANCE_STIFFNESS_N_PER_M / paper.IMPEDANCE_OMEGA0_RAD_S**2
    assert imp.m_virtual_kg == pytest.approx(m) == pytest.approx(1318.0154, rel=1e-6)
    assert imp.b_virtual_n_s_per_m == pytest.approx(2 * 0.7 * math.sqrt(m * 1044.0))
    # -F/m = dz'' + 2 D w0 dz' + w0^2 dz: a static load F gives dz = -F / c
    assert float(ct.dcgain(co.transfer_function(imp))) == pytest.approx(-1.0 / 1044.0)
    w0, d = paper.IMPEDANCE_OMEGA0_RAD_S, paper.IMPEDANCE_DAMPING_RATIO
    expected = np.roots([1.0, 2 * d * w0, w0**2])
    assert np.sort_complex(co.continuous_poles(imp)) == pytest.approx(np.sort_complex(expected))
    ss = co.state_space(imp)
    assert float(ct.dcgain(ss)) == pytest.approx(-1.0 / 1044.0)


def test_from_mbc_and_from_natural_agree():
    a = ImpedanceModel.from_mbc(2.0, 30.0, 800.0)
    b = ImpedanceModel.from_natural(800.0, a.omega0_effective_rad_s, a.damping_ratio)
    assert (b.m_virtual_kg, b.b_virtual_n_s_per_m) == pytest.approx((2.0, 30.0))
    assert a.omega0_effective_rad_s == pytest.approx(20.0)
    assert a.damping_ratio == pytest.approx(30.0 / (2 * math.sqrt(1600.0)))


def test_time_scale_stretches_time_only():
    lit, fast = ImpedanceModel.paper(1.0), ImpedanceModel.paper(25.0)
    assert fast.omega0_effective_rad_s == pytest.approx(25 * 0.89)
    assert fast.damping_ratio == pytest.approx(lit.damping_ratio)
    assert fast.m_effective_kg == pytest.approx(lit.m_virtual_kg / 625)
    t = np.linspace(0.0, 1.0, 201)
    y_fast = np.squeeze(ct.step_response(co.transfer_function(fast), timepts=t).outputs)
    y_lit = np.squeeze(ct.step_response(co.transfer_function(lit), timepts=25 * t).outputs)
    assert y_fast == pytest.approx(y_lit, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(m_virtual_kg=-1.0, b_virtual_n_s_per_m=1.0, c_n_per_m=1.0),
        dict(m_virtual_kg=1.0, b_virtual_n_s_per_m=-1.0, c_n_per_m=1.0),
        dict(m_virtual_kg=1.0, b_virtual_n_s_per_m=1.0, c_n_per_m=0.0),
        dict(m_virtual_kg=1.0, b_virtual_n_s_per_m=1.0, c_n_per_m=1.0, time_scale=0.0),
        dict(m_virtual_kg=math.nan, b_virtual_n_s_per_m=1.0, c_n_per_m=1.0),
    ],
)
def test_rejects_non_physical_parameters(kwargs):
    with pytest.raises(ValueError):
        ImpedanceModel(**kwargs)


def test_from_natural_rejects_negative_damping():
    with pytest.raises(ValueError, match="damping ratio"):
        ImpedanceModel.from_natural(1044.0, 0.89, -0.1)


def test_stance_load_is_a_third_of_the_weight():
    assert co.stance_load_n() == pytest.approx(7.03 * 9.81 / 3)
    assert co.stance_load_n(stance_legs=6) == pytest.approx(WEAVER.weight_n / 6)


# --- closed-form second-order formulas -------------------------------------------------------


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_closed_form_step_solves_the_ode(w0, d):
    t = np.linspace(0.0, 10.0 / w0, 2001)
    y = so.second_order_step(t, w0, d)
    y_ref = np.squeeze(ct.step_response(ct.tf([w0**2], [1, 2 * d * w0, w0**2]), timepts=t).outputs)
    assert y == pytest.approx(y_ref, abs=1e-9)


def test_textbook_overshoot_and_bandwidth_values():
    assert so.second_order_overshoot(0.7) == pytest.approx(0.04599, abs=1e-5)
    assert so.second_order_overshoot(1.0) == 0.0
    # -3.0103 dB (1/sqrt 2) gives the textbook formula; D = 1/sqrt(2) gives exactly w0
    d = 0.6
    textbook = math.sqrt(1 - 2 * d**2 + math.sqrt(4 * d**4 - 4 * d**2 + 2))
    assert so.second_order_bandwidth(1.0, d, db=20 * math.log10(0.5**0.5)) == pytest.approx(textbook)
    assert so.second_order_bandwidth(2.0, 0.5**0.5, db=20 * math.log10(0.5**0.5)) == pytest.approx(2.0)


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_closed_form_settling_time_is_the_last_exit_from_the_band(w0, d):
    ts = so.second_order_settling_time(w0, d)
    assert abs(so.second_order_step(ts, w0, d) - 1.0) == pytest.approx(so.SETTLING_TOL, rel=1e-9)
    later = np.linspace(ts + 1e-9, ts + 20.0 / w0, 20001)
    assert np.all(np.abs(so.second_order_step(later, w0, d) - 1.0) <= so.SETTLING_TOL)
    if d < 1.0:  # the exponential envelope bounds it from above
        envelope = -math.log(so.SETTLING_TOL * math.sqrt(1 - d * d)) / (d * w0)
        assert ts <= envelope


# --- every reported figure equals the closed form ---------------------------------------------


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_step_figures_equal_closed_form(w0, d):
    imp = _imp(w0, d)
    fig = co.step_figures(imp, LOAD_N)
    assert fig.static_deflection_m == pytest.approx(LOAD_N / imp.c_n_per_m, rel=1e-12)
    assert fig.overshoot_pct == pytest.approx(100 * so.second_order_overshoot(d), abs=1e-4)
    assert fig.peak_deflection_m == pytest.approx(LOAD_N / imp.c_n_per_m * (1 + so.second_order_overshoot(d)),
                                                  rel=1e-5)
    if d < 1.0:
        assert fig.peak_time_s == pytest.approx(math.pi / (w0 * math.sqrt(1 - d * d)), rel=1e-3)
    else:
        assert fig.peak_time_s == math.inf
    assert fig.rise_time_s == pytest.approx(so.second_order_rise_time(w0, d), rel=1e-3)
    assert fig.settling_time_s == pytest.approx(so.second_order_settling_time(w0, d), rel=1e-3)


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_frequency_figures_equal_closed_form(w0, d):
    imp = _imp(w0, d)
    assert co.bandwidth_rad_s(imp) == pytest.approx(so.second_order_bandwidth(w0, d), rel=1e-6)
    w0_p, d_p = co.natural_parameters_from_poles(co.continuous_poles(imp))
    assert (w0_p, d_p) == pytest.approx((w0, d), rel=1e-9)


def test_undamped_impedance_never_settles():
    imp = _imp(3.0, 0.0)
    fig = co.step_figures(imp, LOAD_N)
    assert fig.settling_time_s == math.inf
    assert fig.overshoot_pct == pytest.approx(100.0, abs=1e-3)
    assert fig.peak_time_s == pytest.approx(math.pi / 3.0, rel=1e-3)


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_report_json_figures_equal_closed_form(w0, d):
    rep = su.analyse(_imp(w0, d), rate_hz=200.0, load_n=LOAD_N)
    cf = rep["closed_form"]
    assert rep["omega0_rad_s"] == pytest.approx(w0)
    assert rep["damping_ratio"] == pytest.approx(d)
    for key, rel in (("static_deflection_m", 1e-12), ("bandwidth_rad_s", 1e-6), ("settling_time_s", 1e-3)):
        assert rep[key] == pytest.approx(cf[key], rel=rel), key
    assert rep["overshoot_pct"] == pytest.approx(cf["overshoot_pct"], abs=1e-4)


def test_paper_defaults():
    rep = su.analyse(ImpedanceModel.paper())
    assert rep["static_deflection_m"] == pytest.approx(7.03 * 9.81 / 3 / 1044, rel=1e-9)  # 22.0 mm
    assert rep["overshoot_pct"] == pytest.approx(4.599, abs=1e-3)
    assert rep["settling_time_s"] == pytest.approx(6.718, abs=2e-3)
    assert rep["gait"]["stride_over_bandwidth"] > 5  # literal reading: far below the stride frequency
    assert any(w.startswith("SLOW") for w in rep["warnings"])
    assert not any(w.startswith(("UNSTABLE", "DISTORTED")) for w in rep["warnings"])


# --- discrete time ----------------------------------------------------------------------------


def _rk4_step(a, b, x, u, h):
    """Classic RK4 on x' = A x + B u, u held: the reference implementation."""

    def f(xx):
        return a @ xx + b @ u

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("rate_hz", [2.0, 38.0])
def test_rk4_map_equals_runge_kutta_steps(rate_hz):
    imp = _imp(6.0, 0.4)
    ss = co.state_space(imp)
    sys_d = di.rk4_discretise(imp, rate_hz)
    rng = np.random.default_rng(3)
    x = rng.normal(size=2)
    for _ in range(20):
        u = rng.normal(size=1) * 10.0
        x_ref = _rk4_step(ss.A, ss.B, x, u, 1.0 / rate_hz)
        x_map = sys_d.A @ x + sys_d.B @ u
        assert x_map == pytest.approx(x_ref, rel=1e-12, abs=1e-15)
        x = x_ref


def test_rk4_keeps_the_static_compliance_and_zoh_is_exact_at_the_ticks():
    imp = _imp(6.0, 0.4)
    rk4 = di.discrete_model(imp, 10.0, "rk4", LOAD_N)
    zoh = di.discrete_model(imp, 10.0, "zoh", LOAD_N)
    assert rk4.dc_gain_m_per_n == pytest.approx(-1 / imp.c_n_per_m, rel=1e-12)
    assert zoh.step_error < 1e-10
    assert rk4.step_error > 1e-6  # RK4 is not exact ...
    assert zoh.omega0_error < 1e-12 and zoh.damping_error < 1e-12


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_discrete_models_converge_to_continuous(w0, d):
    imp = _imp(w0, d)
    rates = np.array([4.0, 8.0, 16.0, 32.0]) * w0
    rk4 = [di.discrete_model(imp, r, "rk4", LOAD_N) for r in rates]
    zoh = [di.discrete_model(imp, r, "zoh", LOAD_N) for r in rates]
    step_err = np.array([m.step_error for m in rk4])
    assert np.all(np.diff(np.log(step_err)) < -np.log(8.0))  # 4th order: ~16x per doubling
    assert step_err[-1] < 1e-5
    w_err = np.array([max(m.omega0_error, m.damping_error) for m in rk4])
    assert np.all(np.diff(w_err) < 0) and w_err[-1] < 1e-6
    # ZOH's frequency response carries the hold's half-tick lag: first order, halves per doubling
    phase_err = np.abs([m.bandwidth_phase_error_deg for m in zoh])
    assert np.all(np.diff(phase_err) < 0)
    assert phase_err[-1] == pytest.approx(math.degrees(co.bandwidth_rad_s(imp) / rates[-1] / 2), rel=0.05)


def test_rk4_stability_limit_on_the_real_axis():
    x_crit = -np.roots([1.0, 4.0, 12.0, 24.0]).real.min()  # R(x) = 1 <=> x (24 + 12 x + 4 x^2 + x^3) = 0
    assert x_crit == pytest.approx(2.7853, abs=1e-4)
    imp = _imp(2.0, 3.0)  # overdamped: the fast real pole sets the limit
    fast = float(np.max(np.abs(co.continuous_poles(imp))))
    limit = di.rk4_stability_limit_hz(imp)
    assert limit == pytest.approx(fast / x_crit, rel=1e-6)
    assert np.max(np.abs(di.rk4_discretise(imp, 0.99 * limit).poles())) > 1.0
    assert np.max(np.abs(di.rk4_discretise(imp, 1.01 * limit).poles())) < 1.0


@pytest.mark.parametrize(("w0", "d"), CASES)
def test_stability_and_distortion_limits_bracket_the_behaviour(w0, d):
    imp = _imp(w0, d)
    stab, dist = di.rk4_stability_limit_hz(imp), di.rk4_distortion_limit_hz(imp)
    assert stab < dist
    assert di.rk4_spectral_radius(imp, 0.98 * stab) > 1.0 > di.rk4_spectral_radius(imp, 1.02 * stab)
    assert max(di.rk4_distortion(imp, 0.98 * dist)) > di.DISTORTION_TOL > max(di.rk4_distortion(imp, 1.02 * dist))


def test_report_flags_unstable_and_distorted_rates():
    imp = ImpedanceModel.paper(OPENSHC_TIME_SCALE)  # 22 rad/s in real time
    stab, dist = di.rk4_stability_limit_hz(imp), di.rk4_distortion_limit_hz(imp)
    unstable = su.analyse(imp, rate_hz=0.8 * stab)
    assert not unstable["discrete"]["rk4"]["stable"]
    assert any(w.startswith("UNSTABLE") for w in unstable["warnings"])
    distorted = su.analyse(imp, rate_hz=0.5 * (stab + dist))
    assert distorted["discrete"]["rk4"]["stable"]
    assert any(w.startswith("DISTORTED") for w in distorted["warnings"])
    fine = su.analyse(imp, rate_hz=38.0)
    assert not any(w.startswith(("UNSTABLE", "DISTORTED")) for w in fine["warnings"])


# --- delay in the contact loop ---------------------------------------------------------------


@pytest.mark.parametrize("time_scale", [1.0, 25.0])
@pytest.mark.parametrize("ticks", [0, 1, 2])
def test_max_ground_stiffness_is_the_stability_boundary(time_scale, ticks):
    imp = ImpedanceModel.paper(time_scale)
    unit = cl.contact_loop(imp, 38.0, ticks)
    k_max = cl.max_ground_stiffness_n_m(unit)
    assert 0 < k_max < math.inf
    below = np.max(np.abs(ct.feedback(unit * 0.97 * k_max, 1).poles()))
    above = np.max(np.abs(ct.feedback(unit * 1.03 * k_max, 1).poles()))
    assert below < 1.0 < above


def test_delay_lowers_the_tolerable_contact_stiffness():
    imp = ImpedanceModel.paper(25.0)
    res = [cl.delay_analysis(imp, 38.0, k, 1000.0) for k in range(4)]
    k_max = [r.max_ground_stiffness_n_m for r in res]
    assert all(a > b for a, b in zip(k_max, k_max[1:], strict=False))
    # the continuous impedance with a Pade delay of (d + 1/2) ticks predicts the same boundary
    for r in res:
        assert r.continuous_max_ground_stiffness_n_m == pytest.approx(r.max_ground_stiffness_n_m, rel=0.15)
    # without any delay the continuous loop is stable for every contact stiffness
    assert cl.max_ground_stiffness_n_m(cl.continuous_contact_loop(imp, 0.0)) == math.inf


def test_contact_loop_yields_k_e_over_c_plus_k_e():
    imp = ImpedanceModel.paper()
    res = cl.delay_analysis(imp, 38.0, 1, 5000.0)
    closed = ct.feedback(cl.contact_loop(imp, 38.0, 1, 5000.0), 1)
    assert res.stable
    assert float(np.real(ct.dcgain(closed))) == pytest.approx(5000.0 / (1044.0 + 5000.0), rel=1e-9)
    assert res.static_yield == pytest.approx(5000.0 / 6044.0)


# --- gait content and grid ---------------------------------------------------------------------


def test_gait_harmonics_match_an_fft_of_the_stance_load():
    imp = ImpedanceModel.paper(25.0)
    stride_hz, n = 1.0, 4096
    t = np.arange(n) / n
    load = np.where(t < su.TRIPOD_DUTY, LOAD_N, 0.0)
    spectrum = 2.0 * np.abs(np.fft.rfft(load)) / n
    for h in su.gait_harmonics(imp, LOAD_N, stride_hz, n=6):
        assert h.force_amplitude_n == pytest.approx(spectrum[h.order], abs=2e-3 * LOAD_N)
        gain = abs(complex(np.squeeze(co.transfer_function(imp)(2j * math.pi * h.frequency_hz))))
        assert h.deflection_amplitude_m == pytest.approx(h.force_amplitude_n * gain, rel=1e-9, abs=1e-18)
        assert h.gain_db == pytest.approx(20 * math.log10(gain * imp.c_n_per_m))


def test_grid_rows_cover_the_grid_and_keep_the_static_deflection():
    omegas, dampings = (1.0, 50.0, 150.0), (0.3, 1.0)
    rows = su.impedance_grid(1044.0, LOAD_N, 0.5, 38.0, omegas, dampings)
    assert len(rows) == 6
    assert [r["static_deflection_m"] for r in rows] == pytest.approx([LOAD_N / 1044.0] * 6)
    stable = {(r["omega0_rad_s"], r["damping_ratio"]): r["rk4_stable"] for r in rows}
    assert stable[(1.0, 0.3)] and not stable[(150.0, 1.0)]
    slow = next(r for r in rows if r["omega0_rad_s"] == 1.0 and r["damping_ratio"] == 1.0)
    expected = LOAD_N / 1044.0 * so.second_order_step(0.5, 1.0, 1.0)
    assert slow["stance_deflection_m"] == pytest.approx(expected, rel=1e-4)
