"""urdf/weaver.urdf: generated, physically valid, 7.03 kg, and PyBullet's frames match table I's FK."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli.urdf import urdf as urdf_command
from weaver_sandbox.core import mass_model
from weaver_sandbox.core.kinematics import body_from_coxa, nominal_stance_q, rotation_rpy, world_from_body
from weaver_sandbox.core.robot import JOINT_NAMES, WEAVER
from weaver_sandbox.sim import urdf_gen

from support.paths import REPO_ROOT

URDF_PATH = REPO_ROOT / "urdf" / "weaver.urdf"


def _links(root):
    return {link.get("name"): link for link in root.iter("link")}


def _principal_moments(link) -> tuple[float, np.ndarray]:
    inertial = link.find("inertial")
    i = inertial.find("inertia")
    tensor = np.array([[float(i.get(f"i{a}{b}" if f"i{a}{b}" in i.attrib else f"i{b}{a}")) for b in "xyz"]
                       for a in "xyz"])
    return float(inertial.find("mass").get("value")), tensor


@pytest.fixture(scope="module")
def root():
    return ET.fromstring(URDF_PATH.read_text(encoding="utf-8"))


def test_checked_in_urdf_equals_fresh_generation():
    assert URDF_PATH.read_text(encoding="utf-8") == urdf_gen.generate_urdf()


def test_cli_check_flags_a_stale_file(tmp_path):
    target = tmp_path / "weaver.urdf"
    runner = CliRunner()
    assert runner.invoke(urdf_command, ["--out", str(target), "--check"]).exit_code == 1  # missing
    assert runner.invoke(urdf_command, ["--out", str(target)]).exit_code == 0
    assert runner.invoke(urdf_command, ["--out", str(target), "--check"]).exit_code == 0
    target.write_text(target.read_text().replace('effort="7.3"', 'effort="7.4"', 1))
    assert runner.invoke(urdf_command, ["--out", str(target), "--check"]).exit_code == 1


def test_masses_sum_to_table_iii_and_none_is_tiny(root):
    masses = [_principal_moments(link)[0] for link in _links(root).values()]
    assert len(masses) == 1 + 6 * 6
    assert sum(masses) == pytest.approx(WEAVER.mass_kg, abs=1e-9)
    assert min(masses) >= 0.015


def test_inertias_positive_definite_and_triangle_inequality(root):
    for name, link in _links(root).items():
        _, tensor = _principal_moments(link)
        assert mass_model.is_physical(tensor), name
        assert np.linalg.eigvalsh(tensor)[0] > 1e-6, name


def test_is_physical_rejects_invalid_tensors():
    assert mass_model.is_physical(np.diag([1.0, 1.0, 2.0]))
    assert not mass_model.is_physical(np.diag([1.0, 1.0, 2.1]))  # triangle inequality
    assert not mass_model.is_physical(np.diag([0.0, 1.0, 1.0]))  # not positive definite
    assert not mass_model.is_physical([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # asymmetric


def test_servo_masses_sit_in_the_links():
    # each leg carries four servos (coxa_t .. tarsus joints) and the body the six coxa MX-64
    leg = mass_model.leg_mass_kg(WEAVER, mass_model.MASS_MODEL)
    assert leg == pytest.approx(sum(mass_model.MASS_MODEL.link_structure_kg) + mass_model.MASS_MODEL.foot_kg
                                + 2 * 0.153 + 2 * 0.135)
    body = mass_model.body_inertial(WEAVER, mass_model.MASS_MODEL)
    assert body.mass_kg == pytest.approx(WEAVER.mass_kg - 6 * leg)
    assert body.mass_kg - 6 * 0.135 > 1.0  # batteries, NUC and frame remain


def test_joint_limits_effort_and_velocity_from_the_servos(root):
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert sum(j.get("type") == "revolute" for j in joints.values()) == 30
    for leg in WEAVER.legs:
        for k, name in enumerate(JOINT_NAMES):
            limit = joints[f"{leg.name}_{name}_joint"].find("limit")
            servo = WEAVER.servo(k)
            assert float(limit.get("lower")) == WEAVER.joint_lower_rad[k]
            assert float(limit.get("upper")) == WEAVER.joint_upper_rad[k]
            assert float(limit.get("effort")) == servo.stall_torque_nm
            assert float(limit.get("velocity")) == pytest.approx(servo.no_load_speed_rad_s, rel=1e-11)


def test_rpy_round_trip_including_gimbal_lock():
    rng = np.random.default_rng(3)
    angles = list(rng.uniform(-3, 3, size=(20, 3))) + [(0.3, np.pi / 2, 0.0), (-0.7, -np.pi / 2, 0.0)]
    for roll, pitch, yaw in angles:
        r = rotation_rpy(roll, pitch, yaw)
        np.testing.assert_allclose(rotation_rpy(*urdf_gen.rpy_from_matrix(r)), r, atol=1e-12)


def test_armature_adds_inertia_about_each_joint():
    q = nominal_stance_q()
    without = mass_model.composite_inertia(q, armature=False)
    with_armature = mass_model.composite_inertia(q, armature=True)
    assert with_armature.mass_kg == pytest.approx(WEAVER.mass_kg)
    np.testing.assert_allclose(with_armature.com_m, without.com_m, atol=1e-15)
    extra = np.diag(with_armature.inertia_kg_m2 - without.inertia_kg_m2)
    # six legs: sum of J about the own axis plus J/2 about the two others, so trace grows by 2 * 6 * sum(J)
    assert extra.sum() == pytest.approx(12 * WEAVER.joint_array("armature_kg_m2").sum())


# --- PyBullet -----------------------------------------------------------------------------------


def _load(client, text: str | None = None, tmp_path: Path | None = None):
    import pybullet

    path = URDF_PATH
    if text is not None:
        path = tmp_path / "weaver.urdf"
        path.write_text(text, encoding="utf-8")
    return client.loadURDF(str(path), useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE)


def _link_index(client, body) -> dict[str, int]:
    return {client.getJointInfo(body, j)[12].decode(): j for j in range(client.getNumJoints(body))}


def _matrix(quat) -> np.ndarray:
    x, y, z, w = quat
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@pytest.mark.sim
def test_pybullet_link_frames_match_dh_kinematics(client):
    rng = np.random.default_rng(7)
    body = _load(client)
    index = _link_index(client, body)
    lo, hi = np.array(WEAVER.joint_lower_rad), np.array(WEAVER.joint_upper_rad)
    for _ in range(5):
        pos, rpy = rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3) * [0.3, 0.3, 1.0]
        client.resetBasePositionAndOrientation(body, pos, client.getQuaternionFromEuler(rpy))
        q = rng.uniform(lo, hi, size=(6, 5))
        for leg, mount in enumerate(WEAVER.legs):
            for k, name in enumerate(JOINT_NAMES):
                client.resetJointState(body, index[f"{mount.name}_{name}"], q[leg, k])
        world_coxa = world_from_body(pos, *rpy) @ body_from_coxa()
        expected = world_coxa[:, None] @ mass_model.link_frames_in_coxa(q)  # (6 legs, 6 links, 4, 4)
        for leg, mount in enumerate(WEAVER.legs):
            names = [f"{mount.name}_{n}" for n in JOINT_NAMES] + [f"{mount.name}_foot"]
            states = client.getLinkStates(body, [index[n] for n in names], computeForwardKinematics=True)
            for k, state in enumerate(states):
                np.testing.assert_allclose(state[4], expected[leg, k, :3, 3], atol=1e-6, err_msg=names[k])
                np.testing.assert_allclose(_matrix(state[5]), expected[leg, k, :3, :3], atol=1e-6, err_msg=names[k])


@pytest.mark.sim
def test_pybullet_foot_tips_match_forward_kinematics(client):
    from weaver_sandbox.core.kinematics import forward_kinematics, transform_points

    rng = np.random.default_rng(11)
    body = _load(client)
    index = _link_index(client, body)
    pos, rpy = np.array([0.4, -0.2, 0.3]), np.array([0.2, -0.15, 1.1])
    client.resetBasePositionAndOrientation(body, pos, client.getQuaternionFromEuler(rpy))
    q = rng.uniform(WEAVER.joint_lower_rad, WEAVER.joint_upper_rad, size=(6, 5))
    for leg, mount in enumerate(WEAVER.legs):
        for k, name in enumerate(JOINT_NAMES):
            client.resetJointState(body, index[f"{mount.name}_{name}"], q[leg, k])
    feet = [index[f"{m.name}_foot"] for m in WEAVER.legs]
    got = np.array([s[4] for s in client.getLinkStates(body, feet, computeForwardKinematics=True)])
    want = transform_points(world_from_body(pos, *rpy) @ body_from_coxa(), forward_kinematics(q))
    np.testing.assert_allclose(got, want, atol=1e-6)


@pytest.mark.sim
def test_pybullet_mass_matrix_carries_the_armature(client, tmp_path):
    body_with = _load(client)
    body_without = _load(client, urdf_gen.generate_urdf(armature=False), tmp_path)
    index = _link_index(client, body_with)
    revolute = [j for j in range(client.getNumJoints(body_with)) if client.getJointInfo(body_with, j)[2] == 0]
    q = nominal_stance_q()
    order = [index[f"{m.name}_{n}"] for m in WEAVER.legs for n in JOINT_NAMES]
    assert sorted(order) == revolute
    for b in (body_with, body_without):
        for j, value in zip(order, q.ravel(), strict=True):
            client.resetJointState(b, j, value)
    qs = [client.getJointState(body_with, j)[0] for j in revolute]
    m_with = np.array(client.calculateMassMatrix(body_with, qs))
    m_without = np.array(client.calculateMassMatrix(body_without, qs))
    armature = np.tile(WEAVER.joint_array("armature_kg_m2"), 6)
    dof = [revolute.index(j) for j in order]  # mass matrix rows follow the revolute joints' order
    extra = np.diag(m_with)[dof] - np.diag(m_without)[dof]
    assert np.all(extra >= armature - 1e-12)
    tarsus = np.arange(4, 30, 5)  # the last joint of each leg sees only its own disk
    np.testing.assert_allclose(extra[tarsus], armature[tarsus], rtol=1e-9)
    assert np.all(np.diag(m_without)[dof][tarsus] < 0.1 * armature[tarsus])  # the armature dominates


@pytest.mark.sim
def test_pybullet_gravity_torques_are_the_estimators_leg_holding_torques(client):
    """The estimator's leg-weight compensation (mass_model, numpy) and the generated URDF are one mass
    model: PyBullet's inverse dynamics at rest, fixed base, gravity along a tilted direction, equals
    leg_holding_torques for every joint."""
    from weaver_sandbox.core.kinematics import gravity_direction_coxa
    from weaver_sandbox.core.mass_model import leg_holding_torques

    body = _load(client)
    index = _link_index(client, body)
    revolute = [j for j in range(client.getNumJoints(body)) if client.getJointInfo(body, j)[2] == 0]
    dof = [revolute.index(index[f"{m.name}_{n}"]) for m in WEAVER.legs for n in JOINT_NAMES]
    rng = np.random.default_rng(4)
    for roll, pitch in [(0.0, 0.0), (0.35, 0.0), (-0.2, 0.45), (0.5, -0.3)]:
        q = nominal_stance_q() + rng.uniform(-0.4, 0.4, size=(6, 5))
        client.setGravity(*(rotation_rpy(roll, pitch, 0.0).T @ [0.0, 0.0, -9.81]))  # world gravity in body frame
        q_dof = np.zeros(30)
        q_dof[dof] = q.ravel()
        tau = np.array(client.calculateInverseDynamics(body, list(q_dof), [0.0] * 30, [0.0] * 30))[dof]
        np.testing.assert_allclose(tau.reshape(6, 5), leg_holding_torques(q, gravity_direction_coxa(roll, pitch)),
                                   atol=1e-9)
