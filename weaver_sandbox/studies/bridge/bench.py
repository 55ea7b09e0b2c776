"""The simulated bench: the standing robot of ``scenarios/impedance_bench.yaml`` gets a payload load step.

At the first tick >= ``t0`` the base's mass grows by ``force_n / g`` (PyBullet ``changeDynamics``; the
controller is not told). :class:`BenchRecord` holds one row per control tick (SI units, arrays over
the six legs, heights along the body frame's z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from weaver_sandbox.config.scenario import Scenario
from weaver_sandbox.core.analysis.second_order import second_order_settling_time
from weaver_sandbox.core.controllers.impedance import ImpedanceParams
from weaver_sandbox.core.dynamixel.identified import FrictionParams
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.impedance_model import ImpedanceModel
from weaver_sandbox.core.kinematics import feet_in_body
from weaver_sandbox.core.params import parse_params
from weaver_sandbox.core.robot import GRAVITY_M_S2, N_LEGS, WEAVER, WeaverParams
from weaver_sandbox.core.termination import COMPLETED

#: The bench's scenario file in ``scenarios/``.
BENCH_SCENARIO = "impedance_bench"
#: Default load step (N): a 3 kg payload, about 5 N per leg, 4.8 mm of static deflection at c = 1044 N/m
#: with an ideal force sensor; inside the gearboxes' friction margin (D-081).
DEFAULT_FORCE_N = 30.0
#: Window before the step over which the reference (zero) of every signal is averaged (s).
PRE_WINDOW_S = 0.25
#: Largest load step accepted (N): more would drive the servos near stall (about 40 N per leg).
MAX_FORCE_N = 120.0
_ROWS = ("t", "dz", "f", "st", "nf", "fk", "goal", "z", "tilt", "stance", "contact")


def bench_params(scenario: Scenario) -> ImpedanceParams:
    """The impedance parameters of a bench scenario; InputError unless its leg controller is ``impedance``."""
    if scenario.controller.leg != "impedance":
        raise InputError(f"the bridge needs controller.leg = impedance, the scenario has {scenario.controller.leg!r}",
                         file=scenario.name)
    if scenario.controller.inclination:
        raise InputError("the bridge needs controller.inclination = false (the body must stay on the gait frame)",
                         file=scenario.name)
    if abs(scenario.command.forward_mps) + abs(scenario.command.lateral_mps) + abs(scenario.command.yaw_rate_deg_s):
        raise InputError("the bridge needs a standing robot: command.forward_mps, lateral_mps, yaw_rate_deg_s = 0",
                         file=scenario.name)
    return parse_params(ImpedanceParams, dict(scenario.controller.leg_params), owner="impedance")


def auto_times(imp: ImpedanceModel) -> tuple[float, float]:
    """(t0, window) in s: the start transient dies out before the step (two 2 % settling times, at
    least 1.5 s) and the window after it shows three settling times (at least 1.5 s)."""
    ts = (second_order_settling_time(imp.omega0_effective_rad_s, imp.damping_ratio)
          if imp.damping_ratio > 0 else 10.0)
    return max(1.5, 2.0 * ts), max(1.5, 3.0 * ts)


@dataclass(frozen=True)
class GearboxState:
    """The servo bank's gearbox friction at the load tick, per joint (30,) in the bank's joint order.

    ``friction`` is the bank's own :class:`~weaver_sandbox.core.dynamixel.identified.FrictionParams` per joint;
    ``motor_torque_nm`` (k_t I), ``output_torque_nm`` (motor + friction) and ``presliding_rad`` (the
    friction state z) are the bank's state when the payload lands, so a model can start where the sim is.
    """

    friction: tuple[FrictionParams, ...]
    motor_torque_nm: np.ndarray
    output_torque_nm: np.ndarray
    presliding_rad: np.ndarray

    @classmethod
    def of(cls, servos) -> GearboxState:
        return cls(friction=tuple(p.friction for p in servos.parameters),
                   motor_torque_nm=np.array(servos.motor_torque_nm), output_torque_nm=np.array(servos.last_torque_nm),
                   presliding_rad=servos.friction.z_rad.copy())


@dataclass
class BenchRecord:
    """One bench run, a row per control tick k at time ``t_s[k]`` (arrays over the six legs).

    ``dz_m`` is the controller's dz after tick k's RK4 step (the state for t_k + dt), ``force_est_n``
    the low-passed F_z2 estimate the impedance used, ``static_n`` its pre-stressing term,
    ``foot_z_fk_m`` / ``foot_z_goal_m`` the foot height in the body frame from FK of the measured /
    goal joints, ``body_z_m`` and ``body_tilt_rad`` ground truth.
    """

    t_s: np.ndarray
    dt_s: float
    load_time_s: float
    force_n: float
    payload_kg: float
    robot_mass_kg: float
    dz_m: np.ndarray
    force_est_n: np.ndarray
    static_n: np.ndarray
    normal_force_n: np.ndarray
    foot_z_fk_m: np.ndarray
    foot_z_goal_m: np.ndarray
    body_z_m: np.ndarray
    body_tilt_rad: np.ndarray
    stance: np.ndarray
    contact: np.ndarray
    q_pre_rad: np.ndarray
    joints: dict  #: per-joint servo figures (6, 5): stiffness, emf_damping, viscous, armature, k_t
    gearbox: GearboxState  #: the servos' friction parameters and state at the load tick
    substeps: int
    status: str = COMPLETED

    @property
    def n_stance(self) -> int:
        return int(np.round(self.stance[self.t_s >= self.load_time_s].sum(axis=1).mean()))


def _bench_times(imp_params: ImpedanceParams, t0_s: float | None, window_s: float | None) -> tuple[float, float]:
    auto_t0, auto_window = auto_times(imp_params.model())
    t0 = auto_t0 if t0_s is None else float(t0_s)
    window = auto_window if window_s is None else float(window_s)
    if not (math.isfinite(t0) and t0 >= 2.0 * PRE_WINDOW_S):
        raise InputError(f"t0 must be >= {2 * PRE_WINDOW_S:g} s (a reference window precedes the step), got {t0}")
    if not (math.isfinite(window) and window >= 0.2):
        raise InputError(f"window must be >= 0.2 s, got {window}")
    return t0, window


def _append_row(rows: dict, obs, q_goal, tel: dict, truth, params: WeaverParams) -> None:
    rows["t"].append(obs.t_s)
    rows["dz"].append(tel["dz_m"])
    rows["f"].append(tel["foot_force_coxa_n"][:, 2])
    rows["st"].append(tel["static_force_n"])
    rows["nf"].append(truth.normal_force_n)
    rows["fk"].append(feet_in_body(obs.q_rad, params)[:, 2])
    rows["goal"].append(feet_in_body(q_goal, params)[:, 2])
    rows["z"].append(truth.body_pos_m[2])
    r, p = truth.body_rpy_rad[:2]
    rows["tilt"].append(math.acos(max(-1.0, min(1.0, math.cos(r) * math.cos(p)))))
    rows["stance"].append(tel["stance"])
    rows["contact"].append(truth.contact)


def _servo_joints(sb) -> dict:
    """Per-joint servo figures (6, 5): position-loop stiffness, back-EMF damping k_t^2 / R (k_t is also
    the back-EMF constant in SI units), viscous K_v, armature and k_t."""
    joints = {"stiffness": sb.stiffness_nm_per_rad, "emf_damping": sb.kt_nm_per_a**2 / sb.resistance_ohm,
              "viscous": sb.viscous_nm_s_per_rad, "armature": sb.armature_kg_m2, "kt": sb.kt_nm_per_a}
    return {k: np.array(v, dtype=float).reshape(N_LEGS, -1) for k, v in joints.items()}


def _step_loop(sim, t0: float, payload: float, params: WeaverParams):
    """Step the session to its end, adding the payload at the first tick >= t0: (rows, load time, pre-step q,
    gearbox, status). A row is a tick's observation and ground truth before it with the goals computed from them."""
    robot = sim.robot
    client, body = robot.client, robot.robot_id
    base_mass = client.getDynamicsInfo(body, -1)[0]
    rows: dict[str, list] = {k: [] for k in _ROWS}
    load_time, q_pre, gearbox = math.nan, None, None
    while not sim.done:
        obs, truth = sim.observation, sim.truth
        if math.isnan(load_time) and obs.t_s >= t0 - 1e-9:  # the physics only: the controller is not told
            client.changeDynamics(body, -1, mass=base_mass + payload)
            load_time, q_pre, gearbox = float(obs.t_s), obs.q_rad.copy(), GearboxState.of(robot.servos)
        step = sim.step()
        if sim.tick > len(rows["t"]):  # the tick was recorded (not a divergence before it)
            _append_row(rows, obs, step.q_goal_rad, sim.controller.telemetry(), truth, params)
    return rows, load_time, q_pre, gearbox, sim.status


def run_bench(scenario: Scenario, force_n: float = DEFAULT_FORCE_N, t0_s: float | None = None,
              window_s: float | None = None, params: WeaverParams = WEAVER) -> BenchRecord:
    """Simulate the bench: stand, add ``force_n / g`` of payload at the first tick >= t0, record. The
    scenario's session (:class:`~weaver_sandbox.studies.session.Simulation`) runs ``ceil((t0 + window) / dt) + 1``
    ticks (its ``duration_s`` is replaced by that)."""
    from weaver_sandbox.studies.session import Simulation

    if not (math.isfinite(force_n) and 0.0 < force_n <= MAX_FORCE_N):
        raise InputError(f"force_n must be in (0, {MAX_FORCE_N:g}] N, got {force_n}")
    t0, window = _bench_times(bench_params(scenario), t0_s, window_s)
    dt = scenario.sim.control_dt_s
    n = int(math.ceil((t0 + window) / dt - 1e-9)) + 1
    with Simulation(scenario.model_copy(update={"duration_s": n * dt}), params=params) as sim:
        sim.reset()
        robot = sim.robot
        client, body = robot.client, robot.robot_id
        links = sum(client.getDynamicsInfo(body, j)[0] for j in range(client.getNumJoints(body)))
        total_mass = client.getDynamicsInfo(body, -1)[0] + links
        payload = force_n / GRAVITY_M_S2
        rows, load_time, q_pre, gearbox, status = _step_loop(sim, t0, payload, params)
        joints, substeps = _servo_joints(robot.servos), robot.substeps
    a = {k: np.asarray(v, dtype=bool if k in ("stance", "contact") else float) for k, v in rows.items()}
    return BenchRecord(
        t_s=a["t"], dt_s=robot.dt_s, load_time_s=load_time, force_n=float(force_n), payload_kg=payload,
        robot_mass_kg=total_mass, dz_m=a["dz"], force_est_n=a["f"], static_n=a["st"], normal_force_n=a["nf"],
        foot_z_fk_m=a["fk"], foot_z_goal_m=a["goal"], body_z_m=a["z"], body_tilt_rad=a["tilt"], stance=a["stance"],
        contact=a["contact"], q_pre_rad=q_pre, joints=joints, gearbox=gearbox, substeps=substeps,
        status=status,
    )
