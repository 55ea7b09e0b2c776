"""The bridge from the impedance analysis to the simulator (``weaver analyze bridge``).

Under the servo model's gearbox friction (BAM, sticking below its budget) a payload step within the
friction band does not reach the currents, so the impedance does not yield as the linear analysis
says; the lumped model, running the servo model's own friction, must say so too, and a step beyond the
band must reach the currents in part. Its helpers are checked against closed forms first.
"""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.core.analysis import continuous as co
from weaver_sandbox.core.analysis import second_order as so
from weaver_sandbox.core.analysis import sensing
from weaver_sandbox.core.controllers.impedance import ImpedanceParams
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, ImpedanceModel
from weaver_sandbox.core.kinematics import jacobian, nominal_stance_q
from weaver_sandbox.core.robot import N_LEGS, WEAVER
from weaver_sandbox.studies.bridge import bench as bench_mod
from weaver_sandbox.studies.bridge import compare, lumped, response

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# --- helpers against closed forms ---------------------------------------------------------------


def test_leg_z_motion_moves_the_foot_along_z_and_gives_the_compliance_stiffness():
    q = nominal_stance_q()
    k_q = np.tile([35.7, 48.9, 48.9, 35.7, 35.7], (N_LEGS, 1))
    g = lumped.leg_z_motion(q, k_q)
    j = jacobian(q)[:, :3, :]
    np.testing.assert_allclose(np.einsum("lij,lj->li", j, g), np.tile([0.0, 0.0, 1.0], (N_LEGS, 1)), atol=1e-9)
    compliance = np.einsum("lij,lj,lkj->lik", j, 1.0 / k_q, j)
    np.testing.assert_allclose((k_q * g**2).sum(axis=1), np.linalg.inv(compliance)[:, 2, 2], rtol=1e-9)


@pytest.mark.parametrize("damping", [0.3, 0.7])
def test_response_figures_match_the_closed_form_second_order_figures(damping):
    w0 = 20.0
    t = np.linspace(0.0, 2.0, 200001)
    y = 0.004 * so.second_order_step(t, w0, damping)
    fig = response.response_figures(t, y, tol=0.05, final=0.004)
    assert fig["overshoot_pct"] == pytest.approx(100 * so.second_order_overshoot(damping), rel=1e-4)
    assert fig["peak_time_s"] == pytest.approx(so.second_order_peak_time(w0, damping), abs=2e-5)
    assert fig["rise_time_s"] == pytest.approx(so.second_order_rise_time(w0, damping), abs=2e-5)
    assert fig["settling_time_s"] == pytest.approx(so.second_order_settling_time(w0, damping, 0.05), abs=2e-5)
    steady = response.response_figures(t, y, tol=0.05)["steady_m"]  # mean of the last 30 %: settled long before
    assert steady == pytest.approx(0.004, rel=1e-4)


def test_analytic_response_is_the_analysis_step_and_zero_before_it():
    imp = ImpedanceModel.paper(25.0)
    t = np.array([-0.1, 0.0, 0.05, 0.2, 1.0])
    y = response.analytic_response(imp, 5.0, t)
    assert y[0] == 0.0 and y[1] == pytest.approx(0.0, abs=1e-15)
    assert y[-1] == pytest.approx(5.0 / 1044.0, rel=1e-4)
    assert y[3] == pytest.approx(co.deflection_at(imp, 5.0, 0.2), rel=1e-3)


def test_lumped_model_without_physics_reproduces_the_rk4_map_one_tick_late():
    """Stiff, critically damped servo springs, a light body, no friction or rotor inertia, no force
    filter: every leg carries F/6 at once and the controller code is the analysis' RK4 map -- the
    force measured at the load tick is still zero, so the model trails the map by exactly one tick
    (OpenSHC's time scale 25, so that it settles within the 60 ticks)."""
    params = ImpedanceParams(force_filter_tau_s=0.0, time_scale=25.0)
    dt, n, mass, k = 1.0 / 38.0, 60, 0.5, 1e5
    joints = {name: np.zeros((N_LEGS, 5)) for name in ("emf_damping", "viscous", "armature")}
    g = np.zeros((N_LEGS, 5))
    g[:, 0] = 1.0  # one joint per leg, 1 rad per metre: the leg values are the joint values
    joints["stiffness"] = np.full((N_LEGS, 5), k)
    joints["emf_damping"][:, 0] = 2.0 * math.sqrt(N_LEGS * k * mass) / N_LEGS  # critical damping of the body mode
    joints["kt"] = np.ones((N_LEGS, 5))
    zeros = np.zeros(N_LEGS * 5)
    gearbox = bench_mod.GearboxState(friction=(), motor_torque_nm=zeros, output_torque_nm=zeros, presliding_rad=zeros)
    model = lumped.LumpedModel(mass_kg=mass, leg_motion_rad_m=g, joints=joints, gearbox=gearbox,
                               estimate_per_motor=np.ones((N_LEGS, 5)), params=params, dt_s=dt, substeps=400,
                               friction=False, armature=False)
    pred = model.simulate(30.0, n)
    imp = params.model()
    _, y_rk4 = response.rk4_response(imp, 5.0, 38.0, n)
    static = 5.0 / params.c_virt_n_per_m
    assert np.max(np.abs(pred["commanded"] - y_rk4)) < 0.02 * static
    assert pred["body"][-1] == pytest.approx(static + 5.0 / k, rel=0.01)


def test_bench_rejects_a_scenario_it_cannot_use():
    with pytest.raises(ValueError, match="controller.leg = impedance"):
        bench_mod.bench_params(load_scenario("flat", ["command.forward_mps=0"]))
    with pytest.raises(ValueError, match="standing robot"):
        bench_mod.bench_params(load_scenario("impedance_bench", ["command.forward_mps=0.1"]))
    sc = load_scenario("impedance_bench")
    with pytest.raises(ValueError, match="force_n"):
        bench_mod.run_bench(sc, force_n=-5.0)
    with pytest.raises(ValueError, match="t0"):
        bench_mod.run_bench(sc, t0_s=0.1)


# --- the simulated bench --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bench():
    sc = load_scenario("impedance_bench")
    params = bench_mod.bench_params(sc)
    rec = bench_mod.run_bench(sc, force_n=30.0, window_s=1.2)
    return rec, params, compare.compare(rec, params)


def test_bench_payload_step_is_held_by_the_gearbox_friction(bench):
    """5 N more per leg lies inside what the sticking gearboxes hold (BAM friction: a budget of about
    0.1 N m plus 0.2-0.5 x the holding torque per joint, +-7.7 N at the foot at the standing load,
    analysis.sensing). The contact forces carry the payload, but the joints do not move, the position
    error and so the currents stay: eq. (3) does not see the step and the impedance does not yield."""
    rec, params, rep = bench
    assert rec.status == "completed" and rec.n_stance == 6
    assert rec.payload_kg == pytest.approx(30.0 / 9.81)
    share, static = 5.0, 5.0 / params.c_virt_n_per_m
    assert rep["analytic"]["steady_m"] == pytest.approx(static)
    fe = rep["explanation"]["force_estimation"]
    assert fe["true_step_gain"] == pytest.approx(1.0, abs=0.05)  # the ground carries the payload
    band = sensing.operating_point(sensing.SensingChain(), WEAVER.weight_n / 6).friction_band_n
    model = rep["model"]
    margin = model["leg_friction_band_n"] - model["leg_friction_engaged_n"]  # what the friction can still take
    assert share < band and np.all(share < margin)
    assert abs(fe["step_gain"]) < 0.1
    assert abs(rep["sim"]["commanded"]["steady_m"]) < 0.1 * static
    # stuck joints: the servo springs in series (F / (n k_servo)) do not deflect either
    ex = rep["explanation"]["servo_compliance"]
    assert 5000.0 < ex["leg_stiffness_n_m"] < 10000.0  # bam's k_t: 50 / 79 N m/rad per joint at P = 850
    assert abs(rep["sim"]["body"]["steady_m"]) < 0.5 * ex["predicted_extra_deflection_m"]
    assert rep["explanation"]["contact"]["max_tilt_change_deg"] < 0.2
    assert [w.split(":")[0] for w in rep["warnings"]] == ["STICKING"]  # stable loop, feet down, no oscillation


def test_lumped_model_with_the_servo_friction_explains_the_sticking(bench):
    """The lumped model runs the servo model's own friction from the bank's state at the load tick: it
    predicts the held step; without friction it predicts a yielding leg, read low by eq. (3)'s k_C, which
    is 12 % (MX-64) / 28 % (MX-106) below bam's k_t."""
    rec, params, rep = bench
    static = 5.0 / params.c_virt_n_per_m
    att = rep["explanation"]["attribution_rms_commanded_m"]
    assert att["full"] < 0.2 * att["analytic"]  # measured 0.04 against 3.0 mm
    assert att["full"] < 0.2 * att["no_friction"] and att["full"] < 0.2 * att["massless_frictionless"]
    variants = rep["model"]["variants"]
    assert abs(variants["full"]["commanded"]["steady_m"]) < 0.15 * static
    assert 0.6 * static < variants["no_friction"]["commanded"]["steady_m"] < 0.9 * static
    assert rep["model"]["moving_mass_kg"] > rep["model"]["mass_kg"] == pytest.approx(rec.robot_mass_kg
                                                                                      + rec.payload_kg)


def test_cli_writes_plot_json_and_series(tmp_path):
    out = tmp_path / "bridge"
    res = CliRunner().invoke(main, ["analyze", "bridge", "--out", str(out), "--force-n", "24", "--window", "0.8"])
    assert res.exit_code == 0, res.output
    assert (out / "bridge.png").read_bytes()[:8] == PNG_MAGIC
    rep = json.loads((out / "bridge.json").read_text())
    assert rep["setup"]["force_n"] == 24.0 and rep["setup"]["share_per_leg_n"] == pytest.approx(4.0)
    for key in ("rms_error_vs_analytic_m", "steady_error_vs_analytic_m", "overshoot_pct"):
        assert math.isfinite(rep["sim"]["commanded"][key]), key
    # a held step need not settle in a band around its near-zero final value: JSON writes inf as "inf"
    settle = rep["sim"]["commanded"]["settling_time_s"]
    assert settle == "inf" or math.isfinite(settle)
    assert rep["impedance"]["time_scale"] == DEFAULT_TIME_SCALE
    assert rep["impedance"]["omega0_rad_s"] == pytest.approx(0.89 * DEFAULT_TIME_SCALE)
    assert any(w.startswith("STICKING") for w in rep["warnings"])
    lines = (out / "bridge_series.csv").read_text().splitlines()
    assert lines[0].startswith("t_s,t_after_step_s,commanded_t_after_step_s,commanded_dz_m")
    assert len(lines) > 40
    assert "steady deflection" in res.output and not list(out.glob(".*"))


@pytest.mark.parametrize("args, message", [
    (["--force-n", "-3"], "--force-n"),
    (["--force-n", "500"], "stall"),
    (["--tol", "2"], "--tol"),
    (["--t0", "0.1"], "--t0"),
    (["--damping", "-1"], "--damping"),
    (["--scenario", "flat"], "controller.leg = impedance"),
    (["--set", "sim.servo.p_gain=-1"], "p_gain"),
])
def test_cli_rejects_bad_input_with_exit_2(tmp_path, args, message):
    res = CliRunner().invoke(main, ["analyze", "bridge", "--out", str(tmp_path / "x"), *args])
    assert res.exit_code == 2, res.output
    assert message in res.output and "Traceback" not in res.output


@pytest.mark.slow
def test_a_step_beyond_the_friction_margin_reaches_the_currents_in_part():
    """20 N per leg exceeds what the gearboxes hold at the standing load: the joints slide until the
    friction, whose budget grows with the holding torque, takes its share; the currents see the rest.
    What the impedance does with that rest is linear: its dz settles at (estimate increment) / c."""
    sc = load_scenario("impedance_bench")
    params = bench_mod.bench_params(sc)
    rep = compare.compare(bench_mod.run_bench(sc, force_n=120.0, window_s=1.5), params)
    fe, sim = rep["explanation"]["force_estimation"], rep["sim"]["commanded"]
    assert fe["true_step_gain"] == pytest.approx(1.0, abs=0.05)
    assert 0.1 < fe["step_gain"] < 0.6  # measured 0.27: friction keeps about 15 of the 20 N per leg
    seen = float(np.mean(fe["per_leg_step_n"]))
    assert sim["steady_m"] == pytest.approx(seen / params.c_virt_n_per_m, rel=0.1)
    assert sim["steady_m"] < 0.6 * rep["analytic"]["steady_m"]
    assert any(w.startswith("STICKING") for w in rep["warnings"])
    model = rep["model"]
    assert np.all(20.0 > model["leg_friction_band_n"] - model["leg_friction_engaged_n"])
    # the lumped model with the servo's friction follows the partial slide; without friction it yields fully
    att = rep["explanation"]["attribution_rms_commanded_m"]
    assert att["full"] < 0.2 * att["analytic"] and att["full"] < 0.2 * att["no_friction"]
    assert model["variants"]["full"]["commanded"]["steady_m"] == pytest.approx(sim["steady_m"], rel=0.25)


@pytest.mark.slow
def test_low_damping_oscillates_as_the_contact_loop_analysis_predicts():
    """D = 0.3 at time scale 25: analysis.delay_analysis says a leg on its ~7400 N/m servo spring is
    unstable; the bench indeed does not settle, and says so."""
    sc = load_scenario("impedance_bench", ["controller.leg_params.damping_ratio=0.3",
                                           "controller.leg_params.time_scale=25.0"])
    rep = compare.compare(bench_mod.run_bench(sc, window_s=1.5), bench_mod.bench_params(sc))
    assert not rep["contact_loop"]["stable"]
    assert rep["contact_loop"]["max_stiffness_n_m"] < rep["contact_loop"]["leg_stiffness_n_m"]
    assert any(w.startswith("OSCILLATING") for w in rep["warnings"])
    assert any(w.startswith("CONTACT LOOP") for w in rep["warnings"])
