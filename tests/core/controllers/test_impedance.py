"""Impedance leg plug-in: eq. (20)/(21), the time base, pre-stressing, yielding and the obstacle reflex."""

import dataclasses

import numpy as np
import pytest

from weaver_sandbox.core.controllers import build_controller, registry
from weaver_sandbox.core.controllers.impedance import ImpedanceParams
from weaver_sandbox.core.controllers.protocol import LegContext
from weaver_sandbox.core.estimation import static_load_shares
from weaver_sandbox.core.gait import gait_to_coxa, nominal_feet_body
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, rk4_mass_spring_damper
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import forward_kinematics, jacobian, nominal_stance_q
from weaver_sandbox.core.mass_model import leg_holding_torques
from weaver_sandbox.core.robot import WEAVER

DT = 1.0 / 38.0
Q0 = nominal_stance_q()
NOM2 = gait_to_coxa(nominal_feet_body())
DOWN = np.tile([0.0, 0.0, 1.0], (6, 1))


def torques_for(force_coxa, q=Q0, leg_weight=True):
    """Joint torques (6, 5) the servos of a level robot report for a foot force (6, 3) exerted on the
    ground: M = J_v^T F plus the torques that hold the legs' own weight (as the servos really do)."""
    tau = np.einsum("lij,li->lj", jacobian(q)[:, :3, :], force_coxa)
    return tau + leg_holding_torques(q, DOWN) if leg_weight else tau


def obs_at(t, force_coxa, q=Q0, leg_weight=True):
    return Observation(t_s=t, q_rad=q.copy(), current_a=np.zeros((6, 5)),
                       torque_nm=torques_for(force_coxa, q, leg_weight))


def ctx(t=0.0, stance=None, progress=None, dt=DT):
    stance = np.ones(6, bool) if stance is None else np.asarray(stance, bool)
    return LegContext(t_s=t, dt_s=dt, foot_coxa_m=NOM2.copy(), foot_vel_coxa_mps=np.zeros((6, 3)),
                      tarsus_dir_coxa=DOWN, stance=stance,
                      swing_progress=np.zeros(6) if progress is None else np.asarray(progress, float),
                      phase=np.zeros(6), feet_body_m=nominal_feet_body(), up_body=np.array([0.0, 0.0, 1.0]),
                      step_height_m=np.full(6, 0.04), base_step_height_m=0.04)


def impedance(**params):
    return registry.make("impedance", dt_s=DT, **params)


def commanded_z2(q_goal):
    return forward_kinematics(q_goal)[:, 2]


def step_response(omega, d, t):
    wd = omega * np.sqrt(1 - d**2)
    return 1.0 - np.exp(-d * omega * t) * (np.cos(wd * t) + d / np.sqrt(1 - d**2) * np.sin(wd * t))


def test_defaults_are_the_papers_and_m_b_c_is_equivalent():
    params = ImpedanceParams()
    assert (params.omega0_rad_s, params.damping_ratio) == (0.89, 0.7)  # shown as used, not None
    assert params.gravity_compensation == "constant_prestress" and params.time_scale == DEFAULT_TIME_SCALE == 3.0
    p = params.model()
    assert (p.c_n_per_m, p.omega0_virtual_rad_s, p.damping_ratio) == (1044.0, 0.89, 0.7)
    assert p.m_virtual_kg == pytest.approx(1044 / 0.89**2) and p.m_virtual_kg == pytest.approx(1318, abs=1)
    assert p.omega0_effective_rad_s == pytest.approx(0.89 * 3.0)
    assert p.m_effective_kg == pytest.approx(p.m_virtual_kg / 3.0**2)
    assert p.b_effective_n_s_per_m == pytest.approx(p.b_virtual_n_s_per_m / 3.0)
    q = ImpedanceParams(m_virt_kg=p.m_virtual_kg, b_virt_n_s_per_m=p.b_virtual_n_s_per_m).model()
    assert q.omega0_virtual_rad_s == pytest.approx(0.89) and q.damping_ratio == pytest.approx(0.7)
    with pytest.raises(ValueError, match="either"):
        ImpedanceParams(m_virt_kg=10.0, b_virt_n_s_per_m=5.0, omega0_rad_s=2.0)
    with pytest.raises(ValueError, match="either"):
        ImpedanceParams(m_virt_kg=10.0, b_virt_n_s_per_m=5.0, damping_ratio=0.3)


def test_m_and_b_params_show_the_omega0_and_d_they_imply():
    """m = 100 kg, b = 200 N s/m, c = 1044 N/m: omega0 = sqrt(c/m) = 3.2311 1/s, D = b / (2 sqrt(m c)) = 0.30949."""
    p = ImpedanceParams(m_virt_kg=100.0, b_virt_n_s_per_m=200.0)
    assert p.omega0_rad_s == pytest.approx(3.231099, rel=1e-6) and p.damping_ratio == pytest.approx(0.309492, rel=1e-5)
    again = ImpedanceParams(**dataclasses.asdict(p))  # rebuilt from its own fields: consistent, accepted
    assert again == p and again.model() == p.model()
    assert registry.make("impedance", dt_s=DT, m_virt_kg=100.0, b_virt_n_s_per_m=200.0).params == p
    with pytest.raises(ValueError, match="both m_virt_kg and b_virt"):
        ImpedanceParams(m_virt_kg=10.0)
    with pytest.raises(ValueError, match="unknown parameter 'stifness'"):
        impedance(stifness=100.0)
    with pytest.raises(ValueError, match="'c_virt_n_per_m' must be a number"):
        impedance(c_virt_n_per_m="soft")


def test_constant_force_settles_at_f_over_c():
    leg = impedance(gravity_compensation="none", force_filter_tau_s=0.0, time_scale=25.0)
    f = np.zeros((6, 3))
    f[:, 2] = np.linspace(5, 30, 6)  # N the feet press on the ground (z2 down)
    leg.reset(obs_at(0, f), ctx())
    for k in range(1, 200):
        cmd = leg.step(obs_at(k * DT, f), ctx(k * DT))
    np.testing.assert_allclose(leg.dz, f[:, 2] / 1044.0, rtol=1e-6)
    # eq. (21): the commanded foot is the reference moved up (-z2) by dz, x and y untouched
    p = forward_kinematics(cmd.q_goal_rad)
    np.testing.assert_allclose(p[:, 2], NOM2[:, 2] - f[:, 2] / 1044.0, atol=1e-9)
    np.testing.assert_allclose(p[:, :2], NOM2[:, :2], atol=1e-9)


@pytest.mark.parametrize("time_scale,horizon_s", [(25.0, 1.0), (1.0, 12.0)])
def test_step_response_matches_the_analytic_second_order_response(time_scale, horizon_s):
    leg = impedance(gravity_compensation="none", force_filter_tau_s=0.0, time_scale=time_scale)
    f = np.zeros((6, 3))
    f[:, 2] = 20.0
    leg.reset(obs_at(0, np.zeros((6, 3))), ctx())
    n = int(horizon_s / DT)
    dz = []
    for k in range(1, n + 1):
        leg.step(obs_at(k * DT, f), ctx(k * DT))
        dz.append(leg.dz[0])
    t = DT * np.arange(1, n + 1)
    ref = 20.0 / 1044.0 * step_response(0.89 * time_scale, 0.7, t)
    assert np.abs(np.array(dz) - ref).max() < 0.005 * 20.0 / 1044.0
    # the overshoot of D = 0.7 is exp(-pi D / sqrt(1 - D^2)) = 4.6 %
    assert max(dz) / (20.0 / 1044.0) == pytest.approx(1 + np.exp(-np.pi * 0.7 / np.sqrt(1 - 0.49)), abs=0.005)


def test_rk4_step_is_fourth_order_accurate():
    m, b, c, u = 2.0, 30.0, 1044.0, 10.0
    w, d = np.sqrt(c / m), b / (2 * np.sqrt(m * c))
    errs = []
    for h in (0.02, 0.01):
        z, zd = np.zeros(1), np.zeros(1)
        for _ in range(int(round(0.2 / h))):
            z, zd = rk4_mass_spring_damper(z, zd, u, m, b, c, h)
        errs.append(abs(z[0] - u / c * step_response(w, d, 0.2)))
    assert errs[0] / errs[1] == pytest.approx(16, rel=0.25)


def test_time_base_sets_how_far_a_leg_yields_within_one_stance():
    """Deflection reached 0.5 s (one tripod stance) after a load step: nearly all at OpenSHC's 25, the
    analytic 46 % at the default 3 (omega0 2.67 rad/s, D 0.7), about 10 % at the literal 1."""
    frac = {}
    for ts in (25.0, 3.0, 1.0):
        leg = impedance(gravity_compensation="none", force_filter_tau_s=0.0, time_scale=ts)
        f = np.zeros((6, 3))
        f[:, 2] = 20.0
        leg.reset(obs_at(0, f), ctx())
        for k in range(1, int(0.5 / DT) + 1):
            leg.step(obs_at(k * DT, f), ctx(k * DT))
        frac[ts] = leg.dz[0] / (20.0 / 1044.0)
    assert frac[25.0] > 0.95
    assert frac[3.0] == pytest.approx(step_response(0.89 * 3.0, 0.7, 19 * DT), abs=0.005)
    assert 0.4 < frac[3.0] < 0.55
    assert frac[1.0] < 0.12


def standing_forces(extra_leg0=0.0):
    """Foot forces of a robot standing level on six legs (W/6 each), plus an extra load on leg 1."""
    f = np.zeros((6, 3))
    f[:, 2] = WEAVER.weight_n / 6.0
    f[0, 2] += extra_leg0
    return f


def test_prestressing_cancels_the_static_sag():
    comp = build_controller("impedance", {"force_filter_tau_s": 0.0, "time_scale": 25.0}, False, None, None, None,
                            dt_s=DT)
    raw = build_controller("impedance", {"force_filter_tau_s": 0.0, "gravity_compensation": "none", "time_scale": 25.0},
                           False, None, None, None, dt_s=DT)
    f = standing_forces()
    last = {}
    for name, c in (("comp", comp), ("raw", raw)):
        c.reset(obs_at(0.0, f))
        for k in range(1, 80):
            last[name] = c.step(obs_at(k * DT, f))
    np.testing.assert_allclose(commanded_z2(last["comp"]), NOM2[:, 2], atol=1e-6)  # no sag
    np.testing.assert_allclose(commanded_z2(last["raw"]), NOM2[:, 2] - WEAVER.weight_n / 6 / 1044.0, atol=1e-6)


TRIPOD = np.array([True, False, True, False, True, False])  # legs 1, 3, 5 (core/gait.py)


def tripod_forces():
    """Level robot on the tripod of legs 1, 3, 5: each of those carries its exact static
    share, the others nothing (N, F_z2)."""
    f = np.zeros((6, 3))
    f[:, 2] = static_load_shares(nominal_feet_body(), TRIPOD, np.array([0.0, 0.0, 1.0]), WEAVER.weight_n)
    return f


@pytest.mark.parametrize("compensation", ["constant_prestress", "static_share", "none"])
def test_gravity_compensation_golden_tripod_stance(compensation):
    """Settled stance deflection on a tripod (W = 7.03 kg g = 68.96 N, c = 1044 N/m):
    constant_prestress: (share - W/6) / c, W/(6 c) = 11.01 mm for an even share (the paper's pre-stress of
    the six legs; a tripod leg carries twice that); static_share: 0; none: share / c."""
    f = tripod_forces()
    share = f[:, 2]
    assert share[TRIPOD].sum() == pytest.approx(WEAVER.weight_n) and share[TRIPOD].min() > 0.2 * WEAVER.weight_n
    leg = impedance(gravity_compensation=compensation, time_scale=25.0)
    leg.reset(obs_at(0.0, f), ctx(stance=TRIPOD))
    for k in range(1, 120):
        leg.step(obs_at(k * DT, f), ctx(k * DT, stance=TRIPOD))
    expected = {"constant_prestress": (share - WEAVER.weight_n / 6.0) / 1044.0, "static_share": np.zeros(6),
                "none": share / 1044.0}[compensation]
    np.testing.assert_allclose(leg.dz[TRIPOD], expected[TRIPOD], atol=2e-6)
    np.testing.assert_allclose(leg.dz[~TRIPOD], 0.0, atol=1e-9)  # swing legs: zero input
    assert WEAVER.weight_n / 6.0 / 1044.0 == pytest.approx(0.011009, abs=1e-6)
    np.testing.assert_allclose(leg.telemetry()["static_force_n"], {
        "constant_prestress": np.full(6, WEAVER.weight_n / 6.0), "static_share": np.where(TRIPOD, share, 0.0),
        "none": np.zeros(6)}[compensation], atol=1e-9)


def test_constant_prestress_follows_the_weight_along_z2():
    """Body tilted by 20 deg: the pre-stress is W/6 times the z2 component of gravity (cos 20 deg)."""
    leg = impedance()
    c = ctx()
    tilt = np.radians(20.0)
    c = dataclasses.replace(c, up_body=np.array([np.sin(tilt), 0.0, np.cos(tilt)]))
    np.testing.assert_allclose(leg.expected_static_force(c), WEAVER.weight_n / 6.0 * np.cos(tilt), rtol=1e-12)
    with pytest.raises(ValueError, match="gravity_compensation must be one of"):
        impedance(gravity_compensation="weight_over_six")


def test_a_foot_meeting_an_unexpected_block_yields_instead_of_lifting_the_body():
    """Force rises on one stance foot (a block under it): impedance pulls that foot up, position does not."""
    imp = build_controller("impedance", {}, False, None, None, None, dt_s=DT)
    pos = build_controller("position", {}, False, None, None, None, dt_s=DT)
    z = {}
    for name, c in (("imp", imp), ("pos", pos)):
        c.reset(obs_at(0.0, standing_forces()))
        zs = []
        for k in range(1, 60):
            t = k * DT
            extra = 30.0 * min(max(t - 0.3, 0.0) / 0.3, 1.0)  # block pushes from t = 0.3 s
            zs.append(commanded_z2(c.step(obs_at(t, standing_forces(extra))))[0])
        z[name] = np.array(zs)
    assert np.ptp(z["pos"]) < 1e-9  # the position controller keeps pushing the foot down: the body lifts
    assert z["imp"][-1] < NOM2[0, 2] - 0.02  # the impedance leg gave way by > 2 cm (about 30 N / c)
    assert np.all(np.diff(z["imp"][11:23]) < 0)  # and monotonically while the force rose (t = 0.3 .. 0.6 s)


def test_swing_legs_relax_to_zero_and_ignore_forces():
    leg = impedance(gravity_compensation="none", force_filter_tau_s=0.0, time_scale=25.0)
    f = np.zeros((6, 3))
    f[:, 2] = 25.0
    leg.reset(obs_at(0, f), ctx())
    for k in range(1, 40):
        leg.step(obs_at(k * DT, f), ctx(k * DT))
    assert leg.dz.min() > 0.02
    swing = np.zeros(6, bool)
    swing[[1, 3, 5]] = True
    for k in range(40, 80):
        leg.step(obs_at(k * DT, f), ctx(k * DT, stance=~swing, progress=np.where(swing, 0.3, 0.0)))
    assert np.abs(leg.dz[swing]).max() < 1e-3
    assert leg.dz[~swing].min() > 0.02


def test_obstacle_reflex_raises_the_step_height_of_that_leg_in_the_gait():
    """|F_t| above the threshold in swing -> that leg's step height goes up, and the gait really uses it."""
    c = build_controller("impedance", {"obstacle_force_threshold_n": 8.0, "obstacle_extra_height_m": 0.01},
                         False, None, {"step_height_m": 0.03}, (0.08, 0.0, 0.0), dt_s=DT)
    f = standing_forces()
    c.reset(obs_at(0.0, f))
    hit_leg, heights = None, []
    for k in range(1, 200):
        t = k * DT
        ff = f.copy()
        g = c.gait
        if hit_leg is None and k > 60 and g.in_swing.any():
            hit_leg = int(np.flatnonzero(g.in_swing)[0])
        if hit_leg is not None and g.in_swing[hit_leg]:
            ff[hit_leg] = [12.0, 0.0, 0.0]  # a swinging foot bumps into the side of an obstacle
        c.step(obs_at(t, ff))
        heights.append(c.telemetry()["step_height_m"].copy())
    heights = np.array(heights)
    assert hit_leg is not None
    assert heights[:, hit_leg].max() == pytest.approx(0.04, abs=1e-9)
    others = [i for i in range(6) if i != hit_leg]
    assert heights[:, others].max() == pytest.approx(0.03)
    assert c.telemetry()["reflex_events"] >= 1


def test_leg_weight_compensation_keeps_prestressed_legs_at_rest():
    """Servo torques include the legs' own weight (as in the simulation). Compensated, the pre-stressed
    legs stay at rest; raw eq. (3) reads every foot ~2.5 N light and the legs push down by ~2.5 N / c."""
    dz = {}
    for comp in (True, False):
        leg = impedance(leg_weight_compensation=comp)
        leg.reset(obs_at(0.0, standing_forces()), ctx())
        for k in range(1, 80):
            leg.step(obs_at(k * DT, standing_forces()), ctx(k * DT))
        dz[comp] = leg.dz.copy()
    np.testing.assert_allclose(dz[True], 0.0, atol=1e-6)
    np.testing.assert_allclose(dz[False], -2.5 / 1044.0, atol=0.2 / 1044.0)


def swing_of_leg0(forces_in_swing, params=None):
    """Stand 20 ticks on six legs (W/6 each), then swing leg 0 with the given (progress, force) ticks.
    Returns the controller and per swing tick (armed, reflex)."""
    leg = impedance(**(params or {}))
    leg.reset(obs_at(0.0, standing_forces()), ctx())
    k = 0
    for k in range(1, 21):
        leg.step(obs_at(k * DT, standing_forces()), ctx(k * DT))
    stance = np.ones(6, bool)
    stance[0] = False
    flags = []
    for progress, f0 in forces_in_swing:
        k += 1
        f = standing_forces()
        f[0] = f0
        f[1:, 2] = WEAVER.weight_n / 5.0
        cmd = leg.step(obs_at(k * DT, f), ctx(k * DT, stance=stance, progress=np.where(stance, 0.0, progress)))
        flags.append((bool(leg.armed[0]), bool(leg.reflex[0]), float(cmd.step_height_m[0])))
    return leg, flags


def test_reflex_ignores_lift_off_and_fires_on_an_obstacle_after_it():
    """Swing start: the foot still carries ~25 N and pushes ~11 N sideways (over the 10 N threshold);
    that is lift-off, not an obstacle. Once the foot has shed its load the detector is armed, and a
    sideways push in mid-swing raises the step height."""
    lift_off = [(0.0, [10.0, 5.0, 25.0]), (0.02, [10.0, 5.0, 22.0]), (0.05, [9.0, 5.0, 10.0])]
    in_air = [(0.1, [0.5, 0.3, 1.0]), (0.15, [0.3, 0.2, 0.5])]
    hit = [(0.3, [12.0, 0.0, 2.0]), (0.35, [12.0, 0.0, 2.0])]
    leg, flags = swing_of_leg0(lift_off + in_air + hit)
    armed, reflex, height = map(list, zip(*flags, strict=True))
    assert not any(armed[:3]) and not any(reflex[:5])  # lift-off: no reflex
    assert all(armed[3:])
    assert reflex[5:] == [True, True] and leg.n_reflex == 1
    assert np.isnan(height[4]) and height[5] == pytest.approx(0.04 + 0.02)
    # without the arming (fraction 1: armed as soon as F_z2 is below the full share) lift-off would fire
    leg, flags = swing_of_leg0(lift_off, {"obstacle_liftoff_fraction": 1.0})
    assert flags[-1][1] and leg.n_reflex == 1


def test_reflex_is_not_armed_while_the_foot_stays_loaded():
    """A swing whose foot never leaves the ground (pinned under load): sideways force is no obstacle."""
    leg, flags = swing_of_leg0([(p, [12.0, 0.0, 20.0]) for p in np.linspace(0.0, 0.7, 10)])
    assert not any(a or r for a, r, _ in flags) and leg.n_reflex == 0
    with pytest.raises(ValueError, match="obstacle_liftoff_fraction"):
        impedance(obstacle_liftoff_fraction=1.5)
