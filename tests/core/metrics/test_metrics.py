"""Metrics against hand-computed cases (eqs. 22-23, R_a, NESM, slip, torque limits) and edge cases."""

import json

import numpy as np
import pytest

from weaver_sandbox.core import metrics as mt
from weaver_sandbox.core.kinematics import rotation_rpy
from weaver_sandbox.core.metrics.stability import NESM_CHUNK
from weaver_sandbox.core.robot import GRAVITY_M_S2, WEAVER

MG = WEAVER.mass_kg * GRAVITY_M_S2  # 68.964 N


def walking_series(n=501, dt=0.02, v=0.119, servo_power=112.2, yaw=0.0, sway_m=0.0, stride_s=1.0):
    """A straight walk at speed v along heading ``yaw``: tripod contacts, level body, feet on flat ground."""
    t = np.arange(n) * dt
    fwd = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    lat = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    pos = v * t[:, None] * fwd + sway_m * np.sin(2 * np.pi * t / stride_s)[:, None] * lat + [0, 0, 0.15]
    rpy = np.zeros((n, 3))
    rpy[:, 0] = 0.02 * np.sin(2 * np.pi * t / stride_s)
    rpy[:, 1] = 0.01 * np.cos(2 * np.pi * t / stride_s)
    rpy[:, 2] = yaw
    tripod_a = (np.floor(2 * t / stride_s) % 2 == 0)
    contact = np.zeros((n, 6), dtype=bool)
    contact[:, [0, 2, 4]] = tripod_a[:, None]
    contact[:, [1, 3, 5]] = ~tripod_a[:, None]
    nominal = np.array([[0.2, 0.2, 0], [0, 0.3, 0], [-0.2, 0.2, 0], [0.2, -0.2, 0], [0, -0.3, 0], [-0.2, -0.2, 0]])
    feet = pos[:, None, :] * [1, 1, 0] + nominal  # feet follow the body (enough for the metrics here)
    feet[..., 2] = np.where(contact, 0.0, 0.04)
    foot_body = np.einsum("nji,nlj->nli", rotation_rpy(rpy[:, 0], rpy[:, 1], rpy[:, 2]), feet - pos[:, None, :])
    return {
        "t_s": t, "body_pos_m": pos, "body_vel_mps": np.gradient(pos, t, axis=0), "body_rpy_rad": rpy,
        "body_rate_rad_s": np.gradient(rpy, t, axis=0), "imu_roll_rad": rpy[:, 0], "imu_pitch_rad": rpy[:, 1],
        "foot_world_m": feet, "foot_body_fk_m": foot_body, "contact": contact,
        "servo_power_w": np.full(n, servo_power), "torque_true_nm": np.full((n, 6, 5), 1.0),
        "torque_est_nm": np.full((n, 6, 5), 1.0),
    }


# --- cost of transport (eq. 22) ---------------------------------------------------------------


def test_cot_table_iv_numbers():
    # 124.2 W at 0.119 m/s for 7.03 kg
    assert mt.cost_of_transport(124.2, 0.119, 7.03) == pytest.approx(124.2 / (7.03 * 9.81 * 0.119))
    assert mt.cost_of_transport(124.2, 0.119, 7.03) == pytest.approx(15.13, abs=0.005)


def test_cot_zero_or_negative_velocity_is_inf_not_a_crash():
    cot = mt.cost_of_transport(np.array([100.0, 100.0, 100.0, np.nan]), np.array([0.0, -0.1, 0.1, 0.1]))
    assert np.isinf(cot[0]) and np.isinf(cot[1]) and np.isnan(cot[3])
    assert cot[2] == pytest.approx(100.0 / (MG * 0.1))


def test_summarize_constant_walk_gives_table_iv_cot():
    s = mt.summarize(walking_series(), electronics_power_w=12.0)
    assert s["duration_s"] == pytest.approx(10.0)
    assert s["distance_m"] == pytest.approx(1.19)
    assert s["mean_velocity_mps"] == pytest.approx(0.119)
    assert s["mean_servo_power_w"] == pytest.approx(112.2)
    assert s["mean_power_w"] == pytest.approx(124.2)
    assert s["energy_j"] == pytest.approx(1242.0)
    assert s["cot"] == pytest.approx(15.134, abs=1e-3)
    assert s["electronics_power_w"] == 12.0


def test_electronics_constant_is_a_parameter():
    a = mt.summarize(walking_series(), electronics_power_w=0.0)
    b = mt.summarize(walking_series(), electronics_power_w=mt.ELECTRONICS_POWER_W)
    assert a["mean_power_w"] == pytest.approx(112.2)
    assert b["mean_power_w"] - a["mean_power_w"] == pytest.approx(mt.ELECTRONICS_POWER_W)
    assert 5.0 <= mt.ELECTRONICS_POWER_W <= 20.0


def test_distance_along_start_heading_and_path_variant():
    s = mt.summarize(walking_series(yaw=np.pi / 2, sway_m=0.02))  # walks along +y0, swaying sideways
    assert s["distance_m"] == pytest.approx(1.19, abs=1e-9)
    assert s["path_length_m"] > s["distance_m"] * 1.05  # the sway adds path
    assert s["cot_path"] < s["cot"]
    # an explicit heading across the walk sees no progress: CoT infinite, JSON "inf"
    across = mt.summarize(walking_series(), heading_rad=np.pi / 2)
    assert across["distance_m"] == pytest.approx(0.0, abs=1e-12)
    assert across["cot"] == "inf"


def test_summarize_standing_still_is_strict_json():
    s = mt.summarize(walking_series(v=0.0))
    assert s["cot"] == "inf" and s["mean_velocity_mps"] == 0.0
    json.dumps(s, allow_nan=False)
    assert float(s["cot"]) == np.inf


def test_summarize_full_series_has_every_key_and_no_nan():
    s = mt.summarize(walking_series())
    keys = {"distance_m", "duration_s", "mean_velocity_mps", "mean_power_w", "cot", "roll_var_rad2",
            "pitch_var_rad2", "roughness_ra_m", "nesm_mean_m", "nesm_min_m", "torque_limit_hit_fraction",
            "foot_slip_m"}
    assert keys <= s.keys()
    assert all(s[k] is not None for k in keys)
    assert all(isinstance(s[k], float) for k in keys)
    json.dumps(s, allow_nan=False)
    assert s["roll_var_rad2"] == pytest.approx(0.02**2 / 2, rel=0.01)
    assert s["pitch_var_rad2"] == pytest.approx(0.01**2 / 2, rel=0.01)
    assert s["roughness_ra_m"] == pytest.approx(0.0, abs=1e-12)  # flat ground, level stance feet
    assert s["foot_slip_m"] > 0  # these synthetic feet are dragged with the body


def test_summarize_missing_series():
    ser = walking_series()
    with pytest.raises(KeyError, match="servo_power_w"):
        mt.summarize({k: v for k, v in ser.items() if k != "servo_power_w"})
    s = mt.summarize({k: ser[k] for k in ("t_s", "body_pos_m", "servo_power_w")})
    assert s["cot"] is not None and s["nesm_mean_m"] is None and s["roughness_ra_m"] is None
    assert s["roll_var_rad2"] is None and s["foot_slip_m"] is None


def test_single_tick_run_has_no_duration():
    ser = {k: v[:1] for k, v in walking_series().items()}
    s = mt.summarize(ser)
    assert s["duration_s"] == 0.0 and s["mean_velocity_mps"] is None and s["cot"] is None
    json.dumps(s, allow_nan=False)


def test_cot_along_x_by_bin_and_stuck_bin():
    dt = 0.01
    t = np.arange(0, 17.0 + dt / 2, dt)
    x = np.minimum(0.1 * t, 1.2)  # walks 1.2 m in 12 s, then stands 5 s at x = 1.2
    pos = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.15)])
    cot = mt.cot_along_x(t, np.full_like(t, 100.0), pos, [0.0, 0.5, 1.0, 1.5, 2.0])
    assert cot[0] == pytest.approx(100.0 / (MG * 0.1), rel=1e-6)
    assert cot[1] == pytest.approx(100.0 / (MG * 0.1), rel=1e-6)
    assert cot[2] == pytest.approx(700.0 / (MG * 0.2), rel=1e-3)  # 2 s walking + 5 s standing for 0.2 m
    assert np.isnan(cot[3])  # never reached
    # stuck: shuffles back and forth inside one bin, no net progress
    x2 = 0.75 + 0.1 * np.sin(t)
    t2 = t[: int(2 * np.pi / dt)]
    pos2 = np.column_stack([x2[: len(t2)], np.zeros(len(t2)), np.zeros(len(t2))])
    pos2[-1, 0] = pos2[0, 0]
    stuck = mt.cot_along_x(t2, np.full_like(t2, 100.0), pos2, [0.5, 1.0])
    assert np.isinf(stuck[0])


def test_cot_sliding_window():
    dt = 0.05
    t = np.arange(0, 20.0 + dt / 2, dt)
    v = np.where((t > 8) & (t < 12), 0.0, 0.1)
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    pos = np.column_stack([x, 0 * x, 0 * x])
    cot = mt.cot_sliding_window(t, np.full_like(t, 50.0), pos, window_s=2.0)
    assert cot.shape == t.shape
    assert cot[np.searchsorted(t, 3.0)] == pytest.approx(50.0 / (MG * 0.1), rel=1e-6)
    assert np.isinf(cot[np.searchsorted(t, 10.0)])  # the whole window inside the stop


# --- variance reduction (eq. 23) ---------------------------------------------------------------


def test_variance_reduction_known_variances():
    u = np.tile([-0.2, 0.2], 50)  # Var = 0.04
    imp = np.tile([-0.1, 0.1], 50)  # Var = 0.01
    assert mt.variance_rad2(u) == pytest.approx(0.04)
    assert mt.variance_reduction_pct(imp, u) == pytest.approx(75.0)
    assert mt.variance_reduction_pct(u, imp) == pytest.approx(-300.0)


def test_variance_reduction_pools_runs_about_the_grand_mean():
    runs = [np.array([0.0, 0.2]), np.array([-0.2, 0.0])]  # pooled mean 0, Var = (0 + .04 + .04 + 0) / 4
    assert mt.variance_rad2(runs) == pytest.approx(0.02)
    u = np.array([-0.4, 0.4])  # Var 0.16
    assert mt.variance_reduction_pct(runs, u) == pytest.approx(100 * (1 - 0.02 / 0.16))


def test_variance_reduction_degenerate():
    assert mt.variance_reduction_pct(np.zeros(5), np.zeros(5)) == 0.0
    assert mt.variance_reduction_pct(np.array([0.0, 1.0]), np.zeros(5)) == -np.inf
    assert np.isnan(mt.variance_reduction_pct([], np.zeros(5)))


def test_variance_reduction_runs_in_a_segment():
    calm, rough = walking_series(), walking_series()
    rough["body_rpy_rad"] = rough["body_rpy_rad"] * [2.0, 3.0, 1.0]
    s = mt.variance_reduction_runs([calm, calm], [rough], x_range=(0.2, 1.0))
    assert s["s_roll_pct"] == pytest.approx(75.0, abs=1.0)
    assert s["s_pitch_pct"] == pytest.approx(100 * (1 - 1 / 9), abs=1.0)


# --- roughness R_a -------------------------------------------------------------------------------


def test_roughness_known_heights():
    feet = np.zeros((1, 6, 3))
    feet[0, :, 2] = [-0.15, -0.13, -0.11, 0.0, 0.0, 0.0]  # stance feet at 0, 2, 4 cm above the lowest
    stance = np.array([[True, True, True, False, False, False]])
    ra = mt.roughness_ra_m(feet, stance)
    assert ra[0] == pytest.approx(0.04 / 3)  # |dev| = 2, 0, 2 cm about the mean
    feet_all = np.zeros((1, 6, 3))
    feet_all[0, :, 2] = [0.0, 0.0, 0.0, 0.0, 0.06, 0.06]  # mean 2 cm, |dev| 4 x 2 + 2 x 4 cm
    assert mt.roughness_ra_m(feet_all)[0] == pytest.approx(0.16 / 6)


def test_roughness_needs_two_stance_feet():
    feet = np.zeros((2, 6, 3))
    stance = np.zeros((2, 6), dtype=bool)
    stance[0, 0] = True
    stance[1, :2] = True
    ra = mt.roughness_ra_m(feet, stance)
    assert np.isnan(ra[0]) and ra[1] == 0.0


def test_roughness_gravity_alignment_removes_body_tilt():
    # level feet on flat ground seen from a body pitched by 0.2 rad and rolled by 0.1 rad
    roll, pitch = 0.1, 0.2
    world_rel = np.array([[0.2, 0.2, -0.15], [0, 0.3, -0.15], [-0.2, 0.2, -0.15],
                          [0.2, -0.2, -0.15], [0, -0.3, -0.15], [-0.2, -0.2, -0.15]])
    body = (rotation_rpy(roll, pitch, 0.0).T @ world_rel.T).T[None]
    tilted = mt.roughness_ra_m(body)
    aligned = mt.roughness_ra_m(body, roll_rad=np.array([roll]), pitch_rad=np.array([pitch]))
    assert tilted[0] > 0.01
    assert aligned[0] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(mt.gravity_aligned_heights_m(body, [roll], [pitch]), -0.15 * np.ones((1, 6)))


def test_roughness_along_x_bins():
    ra = np.array([0.01, 0.03, np.nan, 0.05, 0.07])
    x = np.array([0.1, 0.2, 0.6, 1.1, 1.2])
    out = mt.roughness_along_x(ra, x, [0.0, 0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(out[[0, 2]], [0.02, 0.06])
    assert np.isnan(out[1]) and np.isnan(out[3])


# --- NESM -------------------------------------------------------------------------------------------


def _square(a=0.2, z=0.0):
    feet = np.zeros((1, 6, 3))
    feet[0, :4] = [[a, a, z], [-a, a, z], [-a, -a, z], [a, -a, z]]
    feet[0, 4:] = [[0.0, 0.0, 0.5], [0.0, 0.0, 0.5]]
    stance = np.array([[True, True, True, True, False, False]])
    return feet, stance


def _brute_force_rise(com, p1, p2):
    """Rotate the CoM about the axis p1-p2 by every angle and take the highest point (Rodrigues)."""
    e = (p2 - p1) / np.linalg.norm(p2 - p1)
    v = com - p1
    ang = np.linspace(-np.pi, np.pi, 200001)
    rot = (v[None] * np.cos(ang)[:, None] + np.cross(e, v)[None] * np.sin(ang)[:, None]
           + (e * (e @ v))[None] * (1 - np.cos(ang))[:, None])
    return rot[:, 2].max() - v[2]


def test_nesm_square_polygon_hand_computed():
    a, h = 0.2, 0.15
    feet, stance = _square(a)
    com = np.array([[0.0, 0.0, h]])
    assert mt.nesm_m(com, feet, stance)[0] == pytest.approx(np.hypot(a, h) - h)  # 0.1 m
    assert mt.nesm_m(com, feet, stance)[0] == pytest.approx(0.1)
    # CoM shifted 5 cm forward: the front edge (x = a) is the weakest
    com2 = np.array([[0.05, 0.0, h]])
    assert mt.nesm_m(com2, feet, stance)[0] == pytest.approx(np.hypot(a - 0.05, h) - h)


def test_nesm_inclined_edge_matches_brute_force_rotation():
    feet = np.zeros((1, 6, 3))
    feet[0, :3] = [[0.25, 0.15, 0.10], [-0.2, 0.2, 0.0], [0.0, -0.25, 0.03]]
    stance = np.array([[True, True, True, False, False, False]])
    com = np.array([0.02, 0.03, 0.18])
    expected = min(_brute_force_rise(com, feet[0, i], feet[0, j]) for i, j in ((0, 1), (1, 2), (2, 0)))
    assert mt.nesm_m(com[None], feet, stance)[0] == pytest.approx(expected, abs=1e-7)


def test_nesm_ignores_order_and_interior_feet():
    feet, stance = _square(0.2)
    perm = feet[:, [2, 0, 3, 1, 4, 5]]  # non-convex order
    perm[0, 4] = [0.05, 0.02, 0.0]  # a sixth foot inside the hull, in stance
    st = np.array([[True, True, True, True, True, False]])
    assert mt.nesm_m(np.array([[0.0, 0.0, 0.15]]), perm, st)[0] == pytest.approx(0.1)


def test_nesm_zero_cases():
    feet, stance = _square(0.2)
    com = np.array([[0.0, 0.0, 0.15]])
    two = stance.copy()
    two[0, 2:] = False
    assert mt.nesm_m(com, feet, two)[0] == 0.0  # fewer than three feet
    assert mt.nesm_m(np.array([[0.3, 0.0, 0.15]]), feet, stance)[0] == 0.0  # CoM outside the polygon
    line = feet.copy()
    line[0, :3] = [[0.2, 0.0, 0.0], [0.0, 0.0, 0.0], [-0.2, 0.0, 0.0]]
    three = np.array([[True, True, True, False, False, False]])
    assert mt.nesm_m(com, line, three)[0] == 0.0  # collinear feet: no area
    assert mt.nesm_m(np.array([[0.2, 0.0, 0.15]]), feet, stance)[0] == pytest.approx(0.0, abs=1e-12)  # on edge


def test_nesm_many_ticks_chunked_and_finite():
    n = NESM_CHUNK + 10
    feet, stance = _square(0.2)
    feet, stance = np.repeat(feet, n, 0), np.repeat(stance, n, 0)
    com = np.tile([0.0, 0.0, 0.15], (n, 1))
    out = mt.nesm_m(com, feet, stance)
    assert out.shape == (n,) and np.allclose(out, 0.1)


def test_com_world_offset_rotates_with_the_body():
    com = mt.com_world_m(np.array([[1.0, 2.0, 0.15]]), np.array([[0.0, 0.0, np.pi / 2]]), (0.1, 0.0, 0.0))
    np.testing.assert_allclose(com, [[1.0, 2.1, 0.15]], atol=1e-12)


# --- torque limits and slip -------------------------------------------------------------------------


def test_torque_limit_hits_per_joint_servo():
    tau = np.zeros((2, 6, 5))
    tau[0, 0, 0] = 7.2  # MX-64 coxa: 7.2 >= 0.98 * 7.3 = 7.154 -> hit
    tau[0, 1, 1] = 7.2  # MX-106 coxa_t: 7.2 < 9.8 -> no hit
    tau[0, 2, 2] = -9.9  # MX-106 femur, negative -> hit
    tau[1, 3, 3] = 7.1  # MX-64 tibia just below the threshold
    hits = mt.torque_limit_hits(tau)
    assert hits.sum() == 2 and hits[0, 0, 0] and hits[0, 2, 2]
    assert mt.torque_limit_hit_fraction(tau) == pytest.approx(2 / 60)
    ser = walking_series(n=2)
    ser["torque_true_nm"] = tau
    assert mt.summarize(ser)["torque_limit_tick_fraction"] == pytest.approx(0.5)


def test_foot_slip_dragged_foot():
    n = 30
    feet = np.zeros((n, 6, 3))
    contact = np.zeros((n, 6), dtype=bool)
    contact[0:10, 0] = True
    feet[0:10, 0, 0] = np.linspace(0.0, 0.03, 10)  # dragged 3 cm while in contact
    feet[10:20, 0, 0] = np.linspace(0.03, 0.13, 10)  # swing: moves freely, not slip
    feet[20:, 0, 0] = 0.13
    contact[20:, 0] = True  # second stance, no slip
    contact[5, 1] = True  # single-tick chatter, ignored
    contact[10:19, 2] = True
    feet[10:19, 2, 1] = 0.01 * (1 - np.abs(np.linspace(-1, 1, 9)))  # out 1 cm and back: net 0, path 2 cm
    slip = mt.foot_slip_m(feet, contact)
    assert list(slip["leg"]) == [0, 0, 2]
    np.testing.assert_allclose(slip["net_m"], [0.03, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(slip["path_m"], [0.03, 0.0, 0.02], atol=1e-12)
    assert list(slip["first_tick"]) == [0, 20, 10] and list(slip["last_tick"]) == [9, 29, 18]


def test_contact_episodes_cut_at_run_ends():
    c = np.zeros((5, 6), dtype=bool)
    c[:2, 0] = c[3:, 0] = True
    leg, first, last = mt.contact_episodes(c)
    assert list(leg) == [0, 0] and list(first) == [0, 3] and list(last) == [1, 4]


def test_summarize_foot_slip_mean_and_total():
    ser = walking_series()
    s = mt.summarize(ser)
    slip = mt.foot_slip_m(ser["foot_world_m"], ser["contact"])
    assert s["foot_slip_total_m"] == pytest.approx(slip["net_m"].sum())
    assert s["foot_slip_m"] == pytest.approx(slip["net_m"].mean())
    assert s["slip_episodes"] == len(slip["net_m"])
    # in this synthetic walk each stance foot moves with the body: ~0.119 m/s x 0.5 s per episode
    assert s["foot_slip_max_m"] == pytest.approx(0.119 * 0.48, rel=0.05)


# --- segments and windows -------------------------------------------------------------------------


def test_summarize_segments_split_distance_and_energy():
    ser = walking_series(n=1001, v=0.1)  # 2 m in 20 s
    ser["servo_power_w"] = np.where(ser["body_pos_m"][:, 0] < 1.0, 50.0, 150.0)
    seg = mt.summarize_segments(ser, {"A": (0.0, 1.0), "B": (1.0, 3.0)}, electronics_power_w=0.0)
    assert seg["A"]["distance_m"] == pytest.approx(1.0, abs=1e-3)
    assert seg["B"]["distance_m"] == pytest.approx(1.0, abs=1e-3)
    assert seg["A"]["cot"] == pytest.approx(50.0 / (MG * 0.1), rel=1e-2)
    assert seg["B"]["cot"] == pytest.approx(150.0 / (MG * 0.1), rel=1e-2)
    whole = mt.summarize(ser, electronics_power_w=0.0)
    assert seg["A"]["duration_s"] + seg["B"]["duration_s"] == pytest.approx(whole["duration_s"])


def test_summarize_time_window():
    s = mt.summarize(walking_series(), window=(2.0, 4.0))
    assert s["duration_s"] == pytest.approx(2.0)
    assert s["distance_m"] == pytest.approx(0.238)
