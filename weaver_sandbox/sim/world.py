"""The PyBullet world: Weaver on a terrain, driven by servo models, read through its own sensors.

:class:`SimRobot` implements :class:`weaver_sandbox.core.interface.RobotInterface` (and
``SupportsPidGains``): ``write_goal_positions`` -> ``step`` -> ``read``, plus ground-truth accessors
for logging (:meth:`SimRobot.ground_truth`). One ``BulletClient`` per object, DIRECT (headless) by
default, ``gui=True`` opens a window; no global state.

Rates
-----
Control period ``control_dt_s`` = 1/38 s by default: the real robot's servo bus ran at 38 Hz (table
III). The physics step ``physics_dt_s`` must divide it exactly (checked to 1e-9 relative; ValueError
otherwise, :func:`~weaver_sandbox.sim.engine.substeps_for`); it defaults to the reference profile's
:data:`~weaver_sandbox.sim.engine.REFERENCE_SUBSTEPS` substeps per tick (the scenarios' ``sim.physics_rate_hz``; D-150):
the servo model's position loop runs every physics step like the ~1 kHz firmware loop it models; explicit
integration of the servo torque is stable with the armature in the link inertias (urdf_gen) at a
margin of about 3 at the reference rate (D-030); the 100 Hz IMU is sampled on its own clock at the first
physics step at or after each instant (<= one step of lag).

Bullet's solver and contact parameters come from ``engine`` (:mod:`weaver_sandbox.sim.engine`; PyBullet's
own defaults unless a scenario's ``sim`` section or profile sets them); contact behaviour depends on
the step (``weaver converge``), so change ``physics_dt_s`` only knowingly.

Each physics step: read the 30 joint states, ``ServoBank.torque`` (position PID + DC motor +
friction), apply with TORQUE_CONTROL (the default velocity motors are disabled once), step, then let
the foot friction model switch each foot link between static and kinetic friction
(:mod:`weaver_sandbox.sim.contact`, coefficients from :mod:`weaver_sandbox.sim.materials`). The
observation is taken once per control tick at its end (encoder-quantised position, the servo's
reported current, torque = k_C I, the held IMU sample), so ``read`` is free of side effects.

Determinism: no wall-clock, no global RNG; noise comes only from generators the caller passes in
(servo bank, IMU). A rebuilt world fed the same goals gives bit-identical series.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from weaver_sandbox.sim.quiet import quiet_stdout_fd

with quiet_stdout_fd((1, 2)):
    import pybullet

from weaver_sandbox.assets import DEFAULT_URDF
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import (
    body_from_coxa,
    forward_kinematics,
    nominal_stance_q,
    transform_points,
    world_from_body,
)
from weaver_sandbox.core.robot import GRAVITY_M_S2, JOINT_NAMES, N_JOINTS, N_LEGS, WEAVER, WeaverParams
from weaver_sandbox.sim.client import connect
from weaver_sandbox.sim.contact import FootContactDriver, FootFriction, StickSlipFriction, SurfaceMap
from weaver_sandbox.sim.engine import (
    DEFAULT_CONTROL_DT_S,
    DEFAULT_PHYSICS_DT_S,
    EngineSettings,
    configure_engine,
    substeps_for,
)
from weaver_sandbox.sim.flat_ground import FlatGround, Terrain
from weaver_sandbox.sim.ground_truth import GroundTruth, classify_contacts
from weaver_sandbox.sim.imu_model import ImuModel
from weaver_sandbox.sim.pose import cross3, ground_plane_tilt, quaternion_matrix, rpy_from_quaternion
from weaver_sandbox.sim.servo_model import PidGains, ServoBank, quantise_position_rad


class SimRobot:
    """Weaver in PyBullet behind the :class:`~weaver_sandbox.core.interface.RobotInterface`.

    Args:
        params: robot parameters (they must match the URDF, which is generated from them).
        terrain: a component with ``build(client) -> list[int]`` (and optionally ``height_at``);
            default :class:`FlatGround`.
        servos: the 30 servo models, joints in ``[leg, joint]`` order flattened; default
            ``ServoBank`` with firmware gains and no current noise.
        imu: default a noiseless :class:`ImuModel` at ``params.imu_rate_hz``.
        gui: open a PyBullet window instead of DIRECT.
        control_dt_s, physics_dt_s: see the module docstring.
        spawn_xy_m, spawn_yaw_rad: where the body starts (world frame); it is placed in the nominal
            stance ``spawn_clearance_m`` above the highest terrain point under its feet, then settles
            for ``settle_s`` seconds with the servos holding the stance. The clock starts at 0 after.
        urdf_path: the URDF to load (default the checked-in urdf/weaver.urdf).
        foot_friction: the feet's friction model (:mod:`weaver_sandbox.sim.contact`); default
            :class:`~weaver_sandbox.sim.contact.StickSlipFriction` with the material table's pairs for
            the terrain (carpet outside its segments).
        engine: Bullet's solver parameters (:mod:`weaver_sandbox.sim.engine`); default PyBullet's own.
    """

    def __init__(
        self,
        params: WeaverParams = WEAVER,
        *,
        terrain: Terrain | None = None,
        servos: ServoBank | None = None,
        imu: ImuModel | None = None,
        gui: bool = False,
        control_dt_s: float = DEFAULT_CONTROL_DT_S,
        physics_dt_s: float = DEFAULT_PHYSICS_DT_S,
        spawn_xy_m: Sequence[float] = (0.0, 0.0),
        spawn_yaw_rad: float = 0.0,
        spawn_clearance_m: float = 0.005,
        settle_s: float = 0.5,
        urdf_path: str | Path = DEFAULT_URDF,
        foot_friction: FootFriction | None = None,
        engine: EngineSettings | None = None,
    ) -> None:
        self.substeps = substeps_for(control_dt_s, physics_dt_s)
        self.params = params
        self.dt_s = float(control_dt_s)
        self.physics_dt_s = float(physics_dt_s)
        self.terrain = terrain if terrain is not None else FlatGround()
        self.stance_q = nominal_stance_q(params)
        specs = [params.servo(j) for _ in range(N_LEGS) for j in range(N_JOINTS)]
        self.servos = servos if servos is not None else ServoBank(specs, supply_voltage_v=params.supply_voltage_v)
        if self.servos.n != N_LEGS * N_JOINTS:
            raise ValueError(f"servos: expected a bank of {N_LEGS * N_JOINTS}, got {self.servos.n}")
        self.imu = imu if imu is not None else ImuModel(params.imu_rate_hz, 0.0, 0.0)
        self._k_c = np.tile(params.k_c_nm_per_a, (N_LEGS, 1))
        self._lower = np.array(params.joint_lower_rad)
        self._upper = np.array(params.joint_upper_rad)
        self.client = connect(gui)
        self._build_world(Path(urdf_path))
        self.engine = configure_engine(self.client, engine)
        model = foot_friction if foot_friction is not None else StickSlipFriction(SurfaceMap.for_terrain(self.terrain))
        self.feet_contact = FootContactDriver(self.client, self.robot_id, self.foot_links, self.terrain_ids, model,
                                             self.physics_dt_s)
        if gui:
            self.client.resetDebugVisualizerCamera(1.0, 45.0, -30.0, [spawn_xy_m[0], spawn_xy_m[1], 0.1])
        self._allocate()
        self._spawn(np.asarray(spawn_xy_m, dtype=float), float(spawn_yaw_rad), spawn_clearance_m)
        self._settle(settle_s)

    # ----------------------------------------------------------------- construction
    def _build_world(self, urdf_path: Path) -> None:
        c = self.client
        c.setPhysicsEngineParameter(fixedTimeStep=self.physics_dt_s, deterministicOverlappingPairs=1)
        c.setGravity(0.0, 0.0, -GRAVITY_M_S2)
        self.terrain_ids = list(self.terrain.build(c))
        self.robot_id = c.loadURDF(str(urdf_path), flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        by_name = {c.getJointInfo(self.robot_id, j)[12].decode(): j for j in range(c.getNumJoints(self.robot_id))}
        self.joint_indices = [by_name[f"{m.name}_{n}"] for m in self.params.legs for n in JOINT_NAMES]
        self.foot_links = [by_name[f"{m.name}_foot"] for m in self.params.legs]
        self._foot_slot = {link: k for k, link in enumerate(self.foot_links)}
        self._leg_of_link = {j: k // N_JOINTS for k, j in enumerate(self.joint_indices)}
        c.setJointMotorControlArray(self.robot_id, self.joint_indices, pybullet.VELOCITY_CONTROL,
                                    forces=[0.0] * len(self.joint_indices))
        local = c.getDynamicsInfo(self.robot_id, -1)[3:5]
        self._com_in_base = local  # base inertial frame in the URDF base frame
        self._base_in_com = c.invertTransform(*local)
        self._base_is_com = np.allclose(local[0], 0.0) and np.allclose(local[1], (0.0, 0.0, 0.0, 1.0))
        # bound API calls of the inner loop (BulletClient builds a partial on every attribute access)
        self._get_joint_states = c.getJointStates
        self._step_simulation = c.stepSimulation
        self._joint_tuple, self._client_id = tuple(self.joint_indices), c._client  # no partial: faster
        self._get_base_pose = c.getBasePositionAndOrientation
        self._get_base_velocity = c.getBaseVelocity
        self._multiply_transforms = c.multiplyTransforms
        self._get_link_states = c.getLinkStates
        self._get_contact_points = c.getContactPoints

    def _allocate(self) -> None:
        n = N_LEGS * N_JOINTS
        self._q = np.zeros(n)
        self._qd = np.zeros(n)
        self._tau = np.zeros(n)
        self._power_w = 0.0
        self._motor_power_w = np.zeros((self.substeps, n))  # per physics step of the present tick
        self._goal = self.stance_q.copy()
        self._t = 0.0
        self._n_physics = 0
        self._imu_next_index = 0

    def _spawn(self, xy: np.ndarray, yaw: float, clearance_m: float) -> None:
        """Nominal stance over ``xy``, the lowest foot ``clearance_m`` above the ground under it.

        If the ground under the six feet is a tilted plane (an incline: heights fit a plane to
        :data:`SPAWN_PLANE_TOL_M`), the body is aligned with it, as a robot set down on the incline by
        hand; otherwise (flat ground, blocks, stones) it starts level, so a level start is unchanged.
        Spawning level on an incline would drop the downhill legs from up to tan(angle) x the stance
        length and let the robot land and slide before the run starts.
        """
        feet_body = transform_points(body_from_coxa(self.params), forward_kinematics(self.stance_q, self.params.leg))
        height_at = getattr(self.terrain, "height_at", None)
        roll = pitch = 0.0
        if height_at is not None:
            for _ in range(3):  # the feet's xy move as the body tilts: refit under the tilted stance
                feet_xy = transform_points(world_from_body([xy[0], xy[1], 0.0], roll, pitch, yaw), feet_body)[:, :2]
                tilt = ground_plane_tilt(feet_xy, np.array([height_at(x, y) for x, y in feet_xy]), yaw)
                if tilt is None:
                    roll = pitch = 0.0
                    break
                roll, pitch = tilt
        pose = world_from_body([xy[0], xy[1], 0.0], roll, pitch, yaw)
        feet_w = transform_points(pose, feet_body)
        if height_at is not None:
            ground = np.array([height_at(x, y) for x, y in feet_w[:, :2]])
            z = float(np.max(ground - feet_w[:, 2])) + clearance_m
        else:
            z = -float(feet_w[:, 2].min()) + clearance_m
        self._set_base_pose([xy[0], xy[1], z], pybullet.getQuaternionFromEuler([roll, pitch, yaw]))
        for j, q in zip(self.joint_indices, self.stance_q.ravel(), strict=True):
            self.client.resetJointState(self.robot_id, j, float(q), 0.0)
        self.servos.reset(self.stance_q.ravel())
        self.feet_contact.reset()

    def _settle(self, settle_s: float) -> None:
        """Hold the stance for ``settle_s`` (rounded to control ticks), then restart the clock at 0. The feet
        stick meanwhile (set down by hand: the drop of ``spawn_clearance_m`` does not start a slide)."""
        self.feet_contact.held = True
        for _ in range(int(round(settle_s / self.dt_s))):
            self.write_goal_positions(self.stance_q)
            self.step()
        self.feet_contact.held = False
        self._t = 0.0
        self._n_physics = 0
        self._imu_next_index = 0
        self.imu.reset()
        self._sample_imu()
        self._observe()

    # ----------------------------------------------------------------- RobotInterface
    def read(self) -> Observation:
        """The sensors of the present tick (a fresh copy; reading has no side effects)."""
        o = self._obs
        return Observation(t_s=o.t_s, q_rad=o.q_rad.copy(), current_a=o.current_a.copy(),
                           torque_nm=o.torque_nm.copy(), imu_roll_rad=o.imu_roll_rad,
                           imu_pitch_rad=o.imu_pitch_rad, imu_rate_rad_s=o.imu_rate_rad_s.copy())

    def write_goal_positions(self, q_goal_rad: np.ndarray) -> None:
        """Goal Position of the 30 servos, (6, 5) rad, clipped to the joint limits like the servos'
        Min/Max Position Limit; takes effect at the next :meth:`step`."""
        q = np.asarray(q_goal_rad, dtype=float)
        if q.shape != (N_LEGS, N_JOINTS) or not np.all(np.isfinite(q)):
            raise ValueError(f"q_goal_rad must be a finite ({N_LEGS}, {N_JOINTS}) array, got shape {q.shape}")
        np.clip(q, self._lower, self._upper, out=self._goal)

    def step(self) -> None:
        """Advance one control period: ``substeps`` physics steps with servo torques, then observe."""
        self.servos.set_goal(self._goal.ravel())
        rows = self._motor_power_w
        physics_step = self._physics_step
        for i in range(self.substeps):
            physics_step(rows[i])
        self._tau[:] = self.servos.last_torque_nm  # the torque of the last physics step (ground truth)
        # energy of the tick: supply power of each physics step (converted for all steps at once) x dt
        energy_j, dt = 0.0, self.physics_dt_s
        for p_w in self.servos.supply_power_w(rows).sum(axis=1).tolist():
            energy_j += p_w * dt
        self._power_w = energy_j / self.dt_s
        self._observe()

    def set_pid_gains(self, p_gain, i_gain, d_gain) -> None:
        """Position P/I/D gains in control-table units, each scalar, (5,) per joint or (6, 5)."""
        gains = [np.broadcast_to(np.asarray(g, dtype=float), (N_LEGS, N_JOINTS)).ravel() for g in (p_gain, i_gain,
                                                                                                  d_gain)]
        self.servos.set_pid_gains(PidGains(*gains))

    # ----------------------------------------------------------------- inner loop
    def _physics_step(self, motor_power_w: np.ndarray) -> None:
        """One physics step; the servos' motor power of the step is written into ``motor_power_w``."""
        q, qd = self._read_states()
        self._write_torques(self.servos.torque(q, qd, self.physics_dt_s))
        self._step_simulation()
        self.feet_contact.update()
        self.servos.motor_power_w(out=motor_power_w)
        self._n_physics += 1
        self._t = self._n_physics * self.physics_dt_s
        if self._t * self.imu.rate_hz + 1e-9 >= self._imu_next_index:
            self._sample_imu()

    def _read_states(self) -> tuple[np.ndarray, np.ndarray]:
        """The 30 joint positions (rad) and speeds (rad/s) from the engine, in this world's buffers."""
        q, qd = self._q, self._qd
        for k, state in enumerate(self._get_joint_states(self.robot_id, self._joint_tuple)):
            q[k] = state[0]
            qd[k] = state[1]
        return q, qd

    def _write_torques(self, tau_nm: np.ndarray) -> None:
        """Apply the 30 joint torques (Nm) for the next physics step (a list: the same doubles, read faster)."""
        pybullet.setJointMotorControlArray(self.robot_id, self._joint_tuple, pybullet.TORQUE_CONTROL,
                                           forces=tau_nm.tolist(), physicsClientId=self._client_id)

    def _sample_imu(self) -> None:
        quat, omega = self._base_orientation_and_rate()
        rpy = rpy_from_quaternion(quat)
        rate_body = quaternion_matrix(quat).T @ omega
        sample = self.imu.update(self._t, rpy[0], rpy[1], rate_body)
        self._imu_sample = sample
        self._imu_next_index = sample.index + 1

    def _observe(self) -> None:
        states = self._get_joint_states(self.robot_id, self.joint_indices)
        self._joint_states = states  # nothing moves until the next step: ground_truth reuses them
        for k, state in enumerate(states):
            self._q[k] = state[0]
        current = self.servos.present_current_a().reshape(N_LEGS, N_JOINTS)
        s = self._imu_sample
        self._obs = Observation(
            t_s=self._t, q_rad=quantise_position_rad(self._q).reshape(N_LEGS, N_JOINTS), current_a=current,
            torque_nm=self._k_c * current, imu_roll_rad=s.roll_rad, imu_pitch_rad=s.pitch_rad,
            imu_rate_rad_s=np.array(s.rate_rad_s))

    # ----------------------------------------------------------------- base pose helpers
    def _set_base_pose(self, pos, quat) -> None:
        """Put the URDF base (body frame 1) at pos/quat; PyBullet positions the base's inertial frame."""
        if not self._base_is_com:
            pos, quat = self.client.multiplyTransforms(pos, quat, *self._com_in_base)
        self.client.resetBasePositionAndOrientation(self.robot_id, pos, quat)

    def _base_pose(self) -> tuple[np.ndarray, tuple]:
        pos, quat = self.client.getBasePositionAndOrientation(self.robot_id)
        if not self._base_is_com:
            pos, quat = self.client.multiplyTransforms(pos, quat, *self._base_in_com)
        return np.array(pos), quat

    def _base_orientation_and_rate(self) -> tuple[tuple, np.ndarray]:
        _, quat = self._get_base_pose(self.robot_id)
        if not self._base_is_com:
            quat = self._multiply_transforms((0, 0, 0), quat, *self._base_in_com)[1]
        return quat, np.array(self._get_base_velocity(self.robot_id)[1])

    # ----------------------------------------------------------------- ground truth
    @property
    def t_s(self) -> float:
        """Simulated time since the end of settling, s."""
        return self._t

    def ground_truth(self) -> GroundTruth:
        """The engine's state at the present tick (fresh arrays; a few batch API calls; the joint
        states are those :meth:`_observe` read at the end of the last step)."""
        body = self.robot_id
        com_pos, com_quat = self._get_base_pose(body)
        pos, quat = (com_pos, com_quat) if self._base_is_com else self._multiply_transforms(com_pos, com_quat,
                                                                                             *self._base_in_com)
        pos = np.array(pos)
        lin, ang = (np.array(v) for v in self._get_base_velocity(body))
        rot = quaternion_matrix(quat)
        states = self._joint_states
        q = np.array([s[0] for s in states]).reshape(N_LEGS, N_JOINTS)
        qd = np.array([s[1] for s in states]).reshape(N_LEGS, N_JOINTS)
        feet = np.array([s[4] for s in self._get_link_states(body, self.foot_links, computeForwardKinematics=True)])
        contact, force, body_contact, leg_contact = self._contacts()
        return GroundTruth(
            t_s=self._t, body_pos_m=pos, body_vel_mps=lin + cross3(ang, pos - np.array(com_pos)),
            body_rpy_rad=rpy_from_quaternion(quat), body_quat_xyzw=np.array(quat), body_rate_rad_s=rot.T @ ang,
            body_omega_world_rad_s=ang, q_rad=q, qdot_rad_s=qd, foot_world_m=feet, contact=contact,
            normal_force_n=force, body_contact=body_contact, leg_link_contact=leg_contact,
            torque_true_nm=self._tau.reshape(N_LEGS, N_JOINTS).copy(), servo_power_w=self._power_w,
            foot_sliding=self.feet_contact.sliding.copy(), foot_slip_speed_mps=self.feet_contact.slip_speed_mps.copy(),
            foot_friction=self.feet_contact.mu.copy(), foot_slip_path_m=self.feet_contact.slip_path_m.copy())

    def _contacts(self) -> tuple[np.ndarray, np.ndarray, bool, np.ndarray]:
        """Per-foot contact flags and summed normal forces (N), body box contact, per-leg link contact."""
        return classify_contacts(self._get_contact_points(bodyA=self.robot_id), self.robot_id, self._foot_slot,
                                 self._leg_of_link)

    # ----------------------------------------------------------------- lifetime
    def close(self) -> None:
        """Disconnect this object's physics client (idempotent)."""
        if getattr(self, "client", None) is not None:
            self.client.disconnect()
            del self.client  # closed: no client left (getattr above makes close idempotent)

    @property
    def closed(self) -> bool:
        """The physics client has been disconnected (:meth:`close`)."""
        return getattr(self, "client", None) is None

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
