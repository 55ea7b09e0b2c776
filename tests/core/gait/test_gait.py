"""Gait engine: patterns, support, stance kinematics, Bezier swings, commands, workspace."""

import numpy as np
import pytest

from weaver_sandbox.core.gait import (
    GAIT_PATTERNS,
    GaitEngine,
    GaitParams,
    VelocityCommand,
    bezier,
    bezier_derivative,
    bezier_swing_control_points,
    gait_to_coxa,
    nominal_feet_body,
    stance_flow,
)
from weaver_sandbox.core.kinematics import inverse_kinematics_direction

DT_FINE = 1.0 / 600.0


def run(engine, seconds, dt=DT_FINE, command=None):
    if command is not None:
        engine.set_command(command)
    return [engine.step(dt) for _ in range(int(round(seconds / dt)))]


def stance_matrix(states):
    return np.array([s.stance for s in states])


@pytest.mark.parametrize("pattern,duty", [("tripod", 1 / 2), ("wave", 5 / 6), ("ripple", 2 / 3)])
def test_duty_factor_and_phase_offsets(pattern, duty):
    gp = GaitParams(pattern=pattern)
    assert gp.gait_pattern.duty_factor == pytest.approx(duty)
    e = GaitEngine(gp)
    run(e, 3.0, command=(0.08, 0.0, 0.0))  # past the ramp: steady walking
    states = run(e, 4.0)  # four strides at 1 Hz
    st = stance_matrix(states)
    np.testing.assert_allclose(st.mean(axis=0), duty, atol=2 * DT_FINE)
    # lift-off instants: leg i lifts (duty - offset_i) of a stride after global phase 0
    t = np.array([s.t_s for s in states])
    offsets = np.asarray(gp.gait_pattern.phase_offsets)
    lift_t = [t[1:][st[:-1, i] & ~st[1:, i]][0] for i in range(6)]
    rel = (np.array(lift_t) - lift_t[0]) % 1.0
    expected = ((duty - offsets) - (duty - offsets[0])) % 1.0
    np.testing.assert_allclose(np.minimum(np.abs(rel - expected), 1 - np.abs(rel - expected)), 0, atol=2 * DT_FINE)


def test_phase_offsets_of_the_named_patterns():
    tri = GAIT_PATTERNS["tripod"].phase_offsets
    assert tri[0] == tri[2] == tri[4] and tri[1] == tri[3] == tri[5] and (tri[1] - tri[0]) % 1 == 0.5
    wave = np.array(GAIT_PATTERNS["wave"].phase_offsets)
    assert sorted(np.round(wave * 6).astype(int)) == list(range(6))  # one leg per sixth


@pytest.mark.parametrize("pattern,min_down", [("tripod", 3), ("wave", 5), ("ripple", 4)])
def test_minimum_number_of_feet_down_including_start_and_stop(pattern, min_down):
    e = GaitEngine(GaitParams(pattern=pattern))
    states = run(e, 0.3)  # standing
    states += run(e, 5.0, command=(0.1, 0.02, 0.2))  # start and walk
    states += run(e, 4.0, command=(0.0, 0.0, 0.0))  # stop
    down = stance_matrix(states).sum(axis=1)
    assert down.min() >= min_down
    assert down[:10].min() == 6 and states[-1].standing
    assert down.min() == min_down  # the gait did walk


def test_custom_gait_and_validation():
    gp = GaitParams(pattern="custom", duty_factor=0.75, phase_offsets=(0, 0.25, 0.5, 0.75, 0.5, 0.0))
    e = GaitEngine(gp)
    run(e, 2.0, command=(0.05, 0, 0))
    st = stance_matrix(run(e, 2.0))
    np.testing.assert_allclose(st.mean(axis=0), 0.75, atol=2 * DT_FINE)
    assert GaitParams(pattern="tripod", duty_factor=0.6).gait_pattern.duty_factor == 0.6
    with pytest.raises(ValueError, match="custom"):
        GaitParams(pattern="custom", duty_factor=0.5)
    with pytest.raises(ValueError, match="phase_offsets"):
        GaitParams(pattern="wave", phase_offsets=(0,) * 6)
    with pytest.raises(ValueError, match="unknown gait pattern 'gallop'"):
        GaitParams(pattern="gallop")
    with pytest.raises(ValueError, match="stride_frequency_hz"):
        GaitParams(stride_frequency_hz=0)


def _world_from_body_path(states):
    """Integrate the commanded twist to the body pose (x, y, yaw) in the world at every state."""
    x = y = yaw = 0.0
    poses, t_prev = [], states[0].t_s - DT_FINE
    for s in states:
        dt = s.t_s - t_prev
        t_prev = s.t_s
        vx, vy, w = s.command
        # exact for a constant twist over dt
        if abs(w) > 1e-12:
            dx = (np.sin(w * dt) * vx - (1 - np.cos(w * dt)) * vy) / w
            dy = ((1 - np.cos(w * dt)) * vx + np.sin(w * dt) * vy) / w
        else:
            dx, dy = vx * dt, vy * dt
        c, sn = np.cos(yaw), np.sin(yaw)
        x, y, yaw = x + c * dx - sn * dy, y + sn * dx + c * dy, yaw + w * dt
        poses.append((x, y, yaw))
    return np.array(poses)


def test_stance_feet_stay_fixed_in_the_world_while_walking_and_turning():
    e = GaitEngine(GaitParams(pattern="tripod"))
    states = run(e, 6.0, command=(0.08, -0.03, 0.3))
    poses = _world_from_body_path(states)
    feet_w = []
    for s, (x, y, yaw) in zip(states, poses, strict=True):
        c, sn = np.cos(yaw), np.sin(yaw)
        p = s.foot_body_m
        feet_w.append(np.stack([x + c * p[:, 0] - sn * p[:, 1], y + sn * p[:, 0] + c * p[:, 1]], axis=-1))
    feet_w = np.array(feet_w)
    st = stance_matrix(states)
    for leg in range(6):
        # split the stance samples into contiguous stance periods
        idx = np.flatnonzero(st[:, leg])
        for period in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
            drift = np.ptp(feet_w[period, leg], axis=0)
            assert drift.max() < 2e-4, (leg, drift)


def test_stance_flow_is_exact_for_pure_rotation_and_translation():
    p = np.array([0.3, 0.2, -0.15])
    np.testing.assert_allclose(stance_flow(p, (0.1, -0.05, 0.0), 2.0), p - [0.2, -0.1, 0.0], atol=1e-15)
    th = 0.7
    r = np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])  # Rz(-th)
    np.testing.assert_allclose(stance_flow(p, (0.0, 0.0, th), 1.0)[:2], r @ p[:2], atol=1e-15)
    # composition: two half steps equal one full step
    tw = (0.1, 0.05, 0.4)
    np.testing.assert_allclose(stance_flow(stance_flow(p, tw, 0.3), tw, 0.3), stance_flow(p, tw, 0.6), atol=1e-14)


def test_swing_starts_and_ends_on_the_stance_trajectory_with_continuous_velocity():
    gp = GaitParams(pattern="tripod", step_height_m=0.04)
    e = GaitEngine(gp)
    run(e, 3.0, command=(0.1, 0.02, 0.15))
    states = run(e, 3.0)
    p = np.array([s.foot_body_m for s in states])
    v = np.array([s.foot_vel_body_mps for s in states])
    st = stance_matrix(states)
    # analytic velocity matches finite differences everywhere (so it is the real velocity)
    fd = np.diff(p, axis=0) / DT_FINE
    vm = 0.5 * (v[1:] + v[:-1])
    assert np.abs(fd - vm).max() < 0.01
    # no jump in position or velocity at lift-off and touchdown
    changes = np.flatnonzero(np.any(st[1:] != st[:-1], axis=1))
    assert len(changes) >= 4
    speed = np.linalg.norm(v, axis=-1).max()
    for k in changes:
        assert np.abs(p[k + 1] - p[k]).max() < 1.5 * speed * DT_FINE
        assert np.abs(v[k + 1] - v[k]).max() < 0.02  # m/s; the curve's own acceleration over one fine step
    # the swing rises by the step height above the stance plane
    z0 = nominal_feet_body()[0, 2]
    assert p[..., 2].max() == pytest.approx(z0 + 0.04, abs=1e-4)
    assert np.all(p[st][..., 2] == pytest.approx(z0))


def test_bezier_control_points_match_end_positions_and_velocities():
    rng = np.random.default_rng(3)
    p_lo, p_td = rng.normal(size=3), rng.normal(size=3)
    p_lo[2] = p_td[2] = -0.15
    v_lo, v_td = rng.normal(size=3), rng.normal(size=3)
    v_lo[2] = v_td[2] = 0.0
    dur, h = 0.5, 0.04
    cp = bezier_swing_control_points(p_lo, v_lo, p_td, v_td, dur, h)
    np.testing.assert_allclose(bezier(cp, 0.0), p_lo)
    np.testing.assert_allclose(bezier(cp, 1.0), p_td)
    np.testing.assert_allclose(bezier_derivative(cp, 0.0) / dur, v_lo, atol=1e-12)
    np.testing.assert_allclose(bezier_derivative(cp, 1.0) / dur, v_td, atol=1e-12)
    u = np.linspace(0, 1, 1001)
    z = bezier(np.broadcast_to(cp, (u.size, 6, 3)), u)[:, 2]
    assert z.max() == pytest.approx(-0.15 + h, abs=1e-9)
    assert u[np.argmax(z)] == pytest.approx(0.5)


def test_stride_length_is_velocity_times_stance_duration_and_clamped():
    gp = GaitParams(pattern="tripod", stride_frequency_hz=1.0, max_stride_length_m=0.06)
    e = GaitEngine(gp)
    np.testing.assert_allclose(e.stride_lengths((0.05, 0, 0)), 0.05 * 0.5)
    e.set_command(VelocityCommand(0.5, 0.0, 0.0))
    np.testing.assert_allclose(e.target, [0.12, 0, 0])  # 0.06 m / 0.5 s
    e.set_command((0.3, 0.3, 0.0))
    assert e.target[0] == pytest.approx(e.target[1])  # direction kept
    assert e.stride_lengths(e.target).max() == pytest.approx(0.06)
    e.set_command((0.2, 0.0, 1.0))  # turning: the outer legs have the longest stride
    s = e.stride_lengths(e.target)
    assert s.max() == pytest.approx(0.06) and e.target[2] / e.target[0] == pytest.approx(5.0)
    # the walked stride equals v T_stance
    run(e, 3.0, command=(0.06, 0, 0))
    states = run(e, 2.0)
    x = np.array([s.foot_body_m[1, 0] for s in states])
    st = stance_matrix(states)[:, 1]
    assert np.ptp(x[st]) == pytest.approx(0.06 * 0.5, abs=1e-3)


def test_command_is_rate_limited_and_stop_returns_to_the_nominal_stance():
    gp = GaitParams(max_accel_mps2=0.2, max_yaw_accel_rad_s2=0.5)
    e = GaitEngine(gp)
    states = run(e, 2.0, command=(0.1, 0.0, 0.3))
    cmd = np.array([s.command for s in states])
    acc = np.abs(np.diff(cmd, axis=0)) / DT_FINE
    assert acc[:, 0].max() <= 0.2 + 1e-9 and acc[:, 2].max() <= 0.5 + 1e-9
    assert cmd[0, 0] < 0.001
    np.testing.assert_allclose(cmd[-1], e.target)  # reached (stride-clamped: 0.1 m/s and 0.3 rad/s scaled)
    assert e.target[2] / e.target[0] == pytest.approx(3.0)
    states = run(e, 4.0, command=(0.0, 0.0, 0.0))
    assert states[-1].standing
    np.testing.assert_allclose(states[-1].foot_body_m, nominal_feet_body(), atol=1e-12)
    # standing: nothing moves any more
    later = run(e, 1.0)
    np.testing.assert_allclose(later[-1].foot_body_m, nominal_feet_body(), atol=1e-12)
    assert stance_matrix(later).all()


def test_wake_up_lifts_a_leg_without_waiting_a_stride():
    e = GaitEngine(GaitParams(pattern="tripod"))
    run(e, 0.77)  # standing, the phase clock is at an arbitrary point
    states = run(e, 0.1, command=(0.1, 0, 0))
    assert (~stance_matrix(states)).any()


def test_injected_clock_advance_to_equals_steps():
    a, b = GaitEngine(), GaitEngine()
    a.set_command((0.1, 0, 0.2))
    b.set_command((0.1, 0, 0.2))
    for k in range(1, 200):
        sa = a.step(1 / 38)
        sb = b.advance_to(k / 38)
    np.testing.assert_allclose(sa.foot_body_m, sb.foot_body_m, atol=1e-12)
    # a large dt is sub-stepped, so no lift-off or touchdown is skipped: same phase and support as many
    # small steps, feet equal up to the discretisation of the ramped command (held over each sub-step)
    c, d = GaitEngine(), GaitEngine()
    c.set_command((0.1, 0, 0))
    d.set_command((0.1, 0, 0))
    sc = c.step(1.3)
    for _ in range(130):
        sd = d.step(0.01)
    np.testing.assert_allclose(sc.phase, sd.phase, atol=1e-9)
    np.testing.assert_array_equal(sc.stance, sd.stance)
    np.testing.assert_allclose(sc.foot_body_m, sd.foot_body_m, atol=3e-3)


def test_per_leg_step_height_override_raises_that_leg_only_and_keeps_z_continuous():
    e = GaitEngine(GaitParams(step_height_m=0.03, step_height_rate_mps=0.3))
    run(e, 3.0, command=(0.08, 0, 0))
    h = np.full(6, np.nan)
    h[1] = 0.05
    e.set_step_height_override(h)
    states = run(e, 2.0)
    z = np.array([s.foot_body_m[:, 2] for s in states]) - nominal_feet_body()[0, 2]
    assert z[:, 1].max() == pytest.approx(0.05, abs=1e-3)
    assert z[:, 0].max() == pytest.approx(0.03, abs=1e-3)
    assert np.abs(np.diff(z, axis=0)).max() < 0.3 * DT_FINE + 1e-3 * 0.5  # bounded rate, no jump
    e.set_step_height_override(None)
    states = run(e, 2.0)
    z = np.array([s.foot_body_m[:, 2] for s in states]) - nominal_feet_body()[0, 2]
    assert z[-800:, 1].max() == pytest.approx(0.03, abs=1e-3)


@pytest.mark.parametrize("pattern", ["tripod", "wave", "ripple"])
@pytest.mark.parametrize("twist", [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0.7, 0.7, 0), (-0.7, 0.7, 0), (0, 0, 5),
                                   (0.3, 0.0, 2.0)])
def test_feet_stay_reachable_at_the_maximum_stride(pattern, twist):
    """Every foot reference (stance and swing) is reachable with the tarsus vertical, at full stride."""
    e = GaitEngine(GaitParams(pattern=pattern))
    states = run(e, 5.0, dt=1 / 200, command=twist)
    p = np.array([s.foot_body_m for s in states])
    res = inverse_kinematics_direction(gait_to_coxa(p), np.array([0.0, 0.0, 1.0]))
    assert res.ok.all(), np.argwhere(~res.ok)[:5]
    assert e.stride_lengths(states[-1].command).max() == pytest.approx(e.params.max_stride_length_m)
