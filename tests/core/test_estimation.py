"""Foot-force estimate with the legs' own weight compensated (paper sec. III-B), and its conditioning guard.

Pure numpy. The torques a leg's weight causes are generated here independently of the implementation
(finite differences of the leg's potential energy), so these tests check the triple-product formula
of ``mass_model.leg_holding_torques`` and its use in ``estimation.foot_forces_coxa``.
"""

import numpy as np
import pytest

from weaver_sandbox.core import mass_model
from weaver_sandbox.core.estimation import SIGMA_FLOOR_M, foot_forces_coxa, leg_weight_torques, up_in_body
from weaver_sandbox.core.kinematics import (
    body_from_coxa,
    foot_force,
    gravity_direction_coxa,
    inverse_kinematics_direction,
    jacobian,
    nominal_stance_q,
)
from weaver_sandbox.core.mass_model import MASS_MODEL, leg_coms_coxa, leg_holding_torques, leg_mass_kg, leg_point_masses
from weaver_sandbox.core.robot import GRAVITY_M_S2, N_JOINTS, WEAVER

Q0 = nominal_stance_q()
ATTITUDES_DEG = [(0.0, 0.0), (20.0, 0.0), (0.0, -20.0), (14.0, 14.0), (-25.0, 10.0), (8.0, -30.0)]


def potential_gradient(q, gravity_coxa, h=1e-6):
    """dV/dq (6, 5) of the legs' potential energy V = -sum_j m_j g u . c_j by central differences:
    the torques that hold the legs' weight, computed without the implementation's formula."""
    m = leg_point_masses().mass_kg

    def v(qq):
        return -GRAVITY_M_S2 * np.einsum("j,lji,li->l", m, leg_coms_coxa(qq), gravity_coxa)

    out = np.zeros_like(q)
    for k in range(N_JOINTS):
        dq = np.zeros_like(q)
        dq[:, k] = h
        out[:, k] = (v(q + dq) - v(q - dq)) / (2 * h)
    return out


def random_poses(rng, n=4):
    return [Q0 + rng.uniform(-0.35, 0.35, size=Q0.shape) for _ in range(n)]


# --- the mass model is the URDF's ------------------------------------------------------------------


def test_leg_point_masses_are_the_urdf_inertials():
    pm = leg_point_masses()
    assert pm.total_kg == pytest.approx(leg_mass_kg(WEAVER, MASS_MODEL)) == pytest.approx(0.771)
    for j in range(N_JOINTS):
        link = mass_model.leg_link_inertial(WEAVER, mass_model.MASS_MODEL, j, armature=True)  # armature is massless
        assert pm.mass_kg[j] == pytest.approx(link.mass_kg)
        np.testing.assert_allclose(pm.com_link_m[j], link.com_m, atol=1e-15)
    np.testing.assert_allclose(pm.com_link_m[-1], mass_model.foot_inertial(mass_model.MASS_MODEL).com_m)
    body = mass_model.body_inertial(WEAVER, mass_model.MASS_MODEL)
    assert body.mass_kg + 6 * pm.total_kg == pytest.approx(WEAVER.mass_kg)
    assert mass_model.MassModel is mass_model.MASS_MODEL.__class__  # one class, re-exported by urdf_gen


# --- holding torques ---------------------------------------------------------------------------------


@pytest.mark.parametrize("roll_deg, pitch_deg", ATTITUDES_DEG)
def test_holding_torques_are_the_gradient_of_the_legs_potential_energy(roll_deg, pitch_deg):
    g = gravity_direction_coxa(np.radians(roll_deg), np.radians(pitch_deg))
    for q in [Q0, *random_poses(np.random.default_rng(int(abs(roll_deg * 7 + pitch_deg))))]:
        np.testing.assert_allclose(leg_holding_torques(q, g), potential_gradient(q, g), atol=1e-8)


def test_holding_torques_level_stance_magnitudes_and_yaw_axis():
    tau = leg_holding_torques(Q0, gravity_direction_coxa(0.0, 0.0))
    # the coxa axis is vertical on level ground: gravity has no moment about it
    np.testing.assert_allclose(tau[:, 0], 0.0, atol=1e-12)
    # the coxa_t joint (roll about the leg's outward axis) holds the whole leg out: 0.1-0.5 Nm
    assert np.all(np.abs(tau[:, 1:]).max(axis=1) > 0.1) and np.abs(tau).max() < 0.5
    # all six legs are the same leg in the same pose
    np.testing.assert_allclose(tau, np.broadcast_to(tau[0], tau.shape), atol=1e-12)


def test_leg_weight_torques_take_world_up_in_the_body_frame_and_broadcast():
    roll, pitch = np.radians([10.0, -5.0, 22.0]), np.radians([3.0, 18.0, -9.0])
    q = np.stack(random_poses(np.random.default_rng(1), 3))  # (3, 6, 5)
    got = leg_weight_torques(q, up_in_body(roll, pitch))  # up (3, 3)
    for i in range(3):
        np.testing.assert_allclose(got[i], leg_holding_torques(q[i], gravity_direction_coxa(roll[i], pitch[i])),
                                   atol=1e-12)
    # the gravity direction the function uses is the body's -up turned into each Coxa frame
    r = body_from_coxa()[:, :3, :3]
    np.testing.assert_allclose(np.einsum("lij,lj->li", r, gravity_direction_coxa(roll[0], pitch[0])),
                               np.broadcast_to(-up_in_body(roll[0], pitch[0]), (6, 3)), atol=1e-12)


# --- eq. (3) with the leg weight compensated ------------------------------------------------------------


@pytest.mark.parametrize("roll_deg, pitch_deg", ATTITUDES_DEG)
def test_a_leg_in_the_air_reads_zero_after_compensation(roll_deg, pitch_deg):
    """Servo torques that only hold the legs' weight: ~0 N with compensation, newtons without."""
    roll, pitch = np.radians(roll_deg), np.radians(pitch_deg)
    g, up = gravity_direction_coxa(roll, pitch), up_in_body(roll, pitch)
    for q in [Q0, *random_poses(np.random.default_rng(3))]:
        tau = potential_gradient(q, g)
        f = foot_forces_coxa(q, tau, up_body=up)
        assert np.abs(f).max() < 1e-5
        raw = np.linalg.norm(foot_forces_coxa(q, tau), axis=-1)
        assert raw.max() > 1.5  # the uncompensated eq. (3) reads the leg weight as foot force


def test_level_stance_offset_without_compensation_is_the_simulated_2_5_n():
    f = foot_forces_coxa(Q0, potential_gradient(Q0, gravity_direction_coxa(0.0, 0.0)))
    np.testing.assert_allclose(f[:, 2], -2.5, atol=0.15)  # what the simulation showed on every leg


@pytest.mark.parametrize("roll_deg, pitch_deg", ATTITUDES_DEG)
def test_a_known_foot_force_is_recovered_with_the_leg_weight_present(roll_deg, pitch_deg):
    roll, pitch = np.radians(roll_deg), np.radians(pitch_deg)
    g, up = gravity_direction_coxa(roll, pitch), up_in_body(roll, pitch)
    rng = np.random.default_rng(11)
    for q in [Q0, *random_poses(rng)]:
        f_true = rng.uniform([-6, -6, 5], [6, 6, 30], size=(6, 3))  # foot on the ground, N
        tau = np.einsum("lij,li->lj", jacobian(q)[:, :3, :], f_true) + potential_gradient(q, g)
        np.testing.assert_allclose(foot_forces_coxa(q, tau, up_body=up), f_true, atol=1e-5)
        assert np.abs(foot_forces_coxa(q, tau) - f_true).max() > 0.5


def test_batches_of_ticks_broadcast():
    rng = np.random.default_rng(5)
    q = np.stack(random_poses(rng, 5))
    tau = rng.normal(size=q.shape)
    up = up_in_body(rng.uniform(-0.3, 0.3, 5), rng.uniform(-0.3, 0.3, 5))
    got = foot_forces_coxa(q, tau, up_body=up)
    for i in range(5):
        np.testing.assert_allclose(got[i], foot_forces_coxa(q[i], tau[i], up_body=up[i]), atol=1e-12)


# --- conditioning guard ------------------------------------------------------------------------------


def test_guard_leaves_every_ordinary_pose_untouched():
    """Over the workspace the robot stands and walks in, J_v's smallest singular value stays above the
    floor, so the estimate is the plain least squares of kinematics.foot_force."""
    rng = np.random.default_rng(2)
    y, z = np.meshgrid(np.linspace(0.15, 0.24, 10), np.linspace(0.10, 0.20, 6))
    p = np.stack([rng.uniform(-0.06, 0.06, y.size), y.ravel(), z.ravel()], axis=-1)
    res = inverse_kinematics_direction(p, np.array([0.0, 0.0, 1.0]))
    q = res.q_rad[res.ok]
    assert len(q) > 40
    s_min = np.linalg.svd(jacobian(q)[:, :3, :], compute_uv=False)[:, -1]
    assert s_min.min() > 2 * SIGMA_FLOOR_M
    tau = rng.normal(size=q.shape)
    np.testing.assert_allclose(foot_forces_coxa(q[:, None], tau[:, None])[:, 0], foot_force(q, tau), atol=1e-9)


def test_guard_bounds_the_estimate_of_a_nearly_stretched_leg_and_is_continuous():
    """Leg stretched straight out (q = 0): force along the leg (y2) is unobservable. Raw least squares
    amplifies torque noise by 1 / sigma_min; the guard drops that component, keeps the others."""
    tau = np.array([0.1, 0.2, -0.3, 0.05, 0.01])
    q_near = np.array([0.0, 0.0, 0.0, -1e-7, 0.0])
    assert np.linalg.norm(foot_force(q_near, tau)) > 1e4
    guarded = foot_forces_coxa(q_near, tau)
    assert np.linalg.norm(guarded) < 20.0
    np.testing.assert_allclose(guarded, foot_force(np.zeros(5), tau), atol=1e-3)  # the singular limit
    # an observable force (perpendicular to the leg) is still recovered
    f = np.array([4.0, 0.0, 20.0])
    np.testing.assert_allclose(foot_forces_coxa(q_near, jacobian(q_near)[:3].T @ f), f, atol=1e-4)
    # no jump where the guard starts: bend the knee through the floor
    bends = np.linspace(-0.02, -1.0, 400)
    qs = np.zeros((len(bends), 5))
    qs[:, 3] = bends
    s_min = np.linalg.svd(jacobian(qs)[:, :3, :], compute_uv=False)[:, -1]
    assert s_min.min() < SIGMA_FLOOR_M < s_min.max()
    est = foot_forces_coxa(qs, np.broadcast_to(tau, qs.shape))
    assert np.abs(np.diff(est, axis=0)).max() < 0.5
    with pytest.raises(ValueError):
        foot_forces_coxa(q_near, tau, sigma_floor_m=-1.0)
