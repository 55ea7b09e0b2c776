"""Run one scenario headless: build the world, drive the controller, record, judge, measure.

The loop is the same for every controller: the operator (``scenario.operator``) sees the body's
planar pose and sets the command, the controller reads the robot's own sensors and computes joint
goals, they are sent, one control period passes, ground truth is recorded next to what the robot
sensed. Random streams (terrain layout, servo current noise, IMU noise, controller, start pose
jitter, servo parameter spread) are children of one ``SeedSequence(scenario.seed)``, so a run is
bit-identical for a seed and the terrain does not change when, say, the IMU noise is switched off.
A repetition differs from another as a real one does (``scenario.spread``): the robot is set down a
little differently, its servos are other units within tolerance, the terrain is rebuilt, the IMU
noise differs. The course (goal line, operator's centre line, terrain placement) is the nominal
start pose's.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from weaver_sandbox.config.scenario import Scenario
from weaver_sandbox.core.kinematics import feet_in_body
from weaver_sandbox.core.operators import CourseLine, OperatedCommand, PlanarPose, make_operator
from weaver_sandbox.core.robot import JOINT_NAMES, N_JOINTS, N_LEGS, WEAVER, WeaverParams
from weaver_sandbox.core.termination import Status, TerminationRules

#: Order of the random streams spawned from the scenario seed (append only: keeps old seeds valid).
STREAMS = ("terrain", "servo", "imu", "controller", "start", "servo_spread")


@dataclass
class RunResult:
    """Everything a run produced. ``series`` follows the table in ARCHITECTURE.md."""

    scenario: Scenario
    status: Status
    series: dict[str, np.ndarray]
    metrics: dict
    segments: dict[str, tuple[float, float]] = field(default_factory=dict)
    wall_time_s: float = 0.0
    message: str = ""
    peak_rss_mib: float = 0.0  #: the process's peak resident memory when the run ended (MiB; 0 if unknown)

    def columns(self) -> dict[str, np.ndarray]:
        """The series as named 1-D columns (N,), as ``series.csv`` has them (``q_rad[:, 2, 4]`` is
        ``q_rad_l3_tarsus``): ``pandas.DataFrame(result.columns())`` where pandas is installed."""
        from weaver_sandbox.io.results import flatten_series

        return flatten_series(self.series, list(JOINT_NAMES))


def random_streams(seed: int) -> dict[str, np.random.Generator]:
    """One independent Generator per purpose, all from ``SeedSequence(seed)``."""
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.default_rng(s) for name, s in zip(STREAMS, children, strict=True)}


def termination_rules(scenario: Scenario) -> TerminationRules:
    t = scenario.termination
    return TerminationRules(max_tilt_rad=t.max_tilt_rad, stuck_time_s=t.stuck_time_s,
                            stuck_distance_m=t.stuck_distance_m, goal_distance_m=scenario.goal.distance_m)


class SeriesRecorder:
    """The run's series for up to ``n`` ticks, streamed to disk through a fixed-size buffer
    (:class:`weaver_sandbox.io.series.SeriesStream`, spool in ``spool_dir``, default ``TMPDIR``);
    :meth:`arrays` returns the recorded ticks as (ticks, ...) arrays, memory-mapped from the spool."""

    SHAPES = {
        "t_s": (), "body_pos_m": (3,), "body_vel_mps": (3,), "body_rpy_rad": (3,), "body_rate_rad_s": (3,),
        "imu_roll_rad": (), "imu_pitch_rad": (), "q_rad": (N_LEGS, N_JOINTS), "q_goal_rad": (N_LEGS, N_JOINTS),
        "current_a": (N_LEGS, N_JOINTS), "torque_est_nm": (N_LEGS, N_JOINTS), "torque_true_nm": (N_LEGS, N_JOINTS),
        "foot_world_m": (N_LEGS, 3), "foot_body_fk_m": (N_LEGS, 3), "contact": (N_LEGS,),
        "normal_force_n": (N_LEGS,), "servo_power_w": (), "operator_cmd": (3,), "on_terrain": (),
        "foot_sliding": (N_LEGS,), "foot_friction": (N_LEGS,),
    }
    BOOL = ("contact", "on_terrain", "foot_sliding")

    def __init__(self, n: int, *, spool_dir=None, chunk_ticks: int | None = None, telemetry: Sequence[str] = ()):
        """``telemetry``: the scalar controller telemetry keys recorded as columns once the controller
        reports them (the plug-ins' declaration, :func:`weaver_sandbox.core.controllers.protocol.telemetry_columns`)."""
        from weaver_sandbox.io.series import CHUNK_TICKS, SeriesStream

        dtypes = {k: bool if k in self.BOOL else float for k in self.SHAPES}
        self._stream = SeriesStream(self.SHAPES, dtypes, n, chunk_ticks=chunk_ticks or CHUNK_TICKS,
                                    spool_dir=spool_dir)
        self.telemetry_columns: tuple[str, ...] = tuple(telemetry)
        self._telemetry: dict[str, np.ndarray] = {}  # one float per tick, allocated when first reported

    @property
    def n(self) -> int:
        """Ticks recorded so far."""
        return self._stream.n

    def record(self, obs, truth, q_goal, params: WeaverParams, *, operator_cmd=(0.0, 0.0, 0.0),
               on_terrain: bool = True) -> None:
        """One tick. ``operator_cmd``: twist sent (forward m/s, lateral m/s, yaw rad/s); ``on_terrain``:
        body centre on the terrain's surface extent (always True for an unbounded terrain)."""
        i, d = self._stream.slot, self._stream.buffers
        if self.n >= self._stream.capacity:
            raise IndexError(f"series full ({self._stream.capacity} ticks)")
        d["t_s"][i] = truth.t_s
        d["body_pos_m"][i], d["body_vel_mps"][i] = truth.body_pos_m, truth.body_vel_mps
        d["body_rpy_rad"][i], d["body_rate_rad_s"][i] = truth.body_rpy_rad, truth.body_rate_rad_s
        d["imu_roll_rad"][i], d["imu_pitch_rad"][i] = obs.imu_roll_rad, obs.imu_pitch_rad
        d["q_rad"][i], d["q_goal_rad"][i] = obs.q_rad, q_goal
        d["current_a"][i], d["torque_est_nm"][i] = obs.current_a, obs.torque_nm
        d["torque_true_nm"][i] = truth.torque_true_nm
        d["foot_world_m"][i] = truth.foot_world_m
        d["foot_body_fk_m"][i] = feet_in_body(obs.q_rad, params)
        d["contact"][i], d["normal_force_n"][i] = truth.contact, truth.normal_force_n
        d["servo_power_w"][i] = truth.servo_power_w
        d["foot_sliding"][i], d["foot_friction"][i] = truth.foot_sliding, truth.foot_friction
        d["operator_cmd"][i], d["on_terrain"][i] = operator_cmd, on_terrain
        self._stream.commit()

    def record_telemetry(self, telemetry) -> None:
        """The :attr:`telemetry_columns` entries of the last recorded tick's controller telemetry (a mapping)."""
        for key in self.telemetry_columns:
            if key in telemetry:
                if key not in self._telemetry:
                    self._telemetry[key] = np.full(self._stream.capacity, np.nan)
                self._telemetry[key][self.n - 1] = float(telemetry[key])

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded ticks per key (copy-on-write maps of the spool) and the reported telemetry
        columns (NaN before a controller first reported them); ends recording."""
        out = self._stream.arrays()
        out.update({k: col[:self.n] for k, col in self._telemetry.items()})
        return out


def start_pose(scenario: Scenario, rng: np.random.Generator) -> tuple[float, float, float]:
    """Where the robot is set down: the scenario's start (x m, y m, yaw rad, world frame 0) plus a
    uniform jitter of +-``spread.start_xy_m`` on x and y and +-``spread.start_yaw_deg`` on the yaw."""
    sp, st = scenario.spread, scenario.start
    dx, dy = rng.uniform(-1.0, 1.0, size=2) * sp.start_xy_m
    dyaw = float(rng.uniform(-1.0, 1.0)) * sp.start_yaw_rad
    return st.x_m + float(dx), st.y_m + float(dy), st.yaw_rad + dyaw


def servo_scales(scenario: Scenario, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(torque-constant scale, winding-resistance scale), each (n,), uniform in 1 +- the spread's
    tolerance: the servos of one robot are n units, each a little off the type's nominal values."""
    sp = scenario.spread
    kt = 1.0 + rng.uniform(-1.0, 1.0, size=n) * sp.servo_kt_tolerance
    r = 1.0 + rng.uniform(-1.0, 1.0, size=n) * sp.servo_resistance_tolerance
    return kt, r


def scaled_servo_parameters(spec, kt_scale: float, resistance_scale: float):
    """The identified parameters (:func:`weaver_sandbox.core.dynamixel.identified.servo_parameters`) of one unit
    of ``spec``'s type whose torque constant is ``kt_scale`` and winding resistance
    ``resistance_scale`` times the identified ones."""
    from weaver_sandbox.core.dynamixel.identified import servo_parameters

    p = servo_parameters(spec)
    if kt_scale == 1.0 and resistance_scale == 1.0:
        return p
    motor = dataclasses.replace(p.motor, kt_nm_per_a=p.motor.kt_nm_per_a * kt_scale,
                                resistance_ohm=p.motor.resistance_ohm * resistance_scale)
    return dataclasses.replace(p, motor=motor)


def servo_units(specs, kt_scale: np.ndarray, resistance_scale: np.ndarray, uncertainty=None) -> dict:
    """The servo-spread hook: ``ServoBank`` construction arguments for units whose torque constant and
    winding resistance are the identified ones times the per-servo scales ((n,) each), and whose
    uncertain parameters are scaled by ``uncertainty`` (``sim.uncertainty``, default none)."""
    from weaver_sandbox.core.dynamixel.identified import scaled_parameters

    factors = uncertainty.servo_scales() if uncertainty is not None else {}
    params = [scaled_parameters(scaled_servo_parameters(s, float(a), float(b)), **factors)
              for s, a, b in zip(specs, kt_scale, resistance_scale, strict=True)]
    return {"specs": list(specs), "parameters": params}


def build_simulation(scenario: Scenario, rngs: dict[str, np.random.Generator], *, gui: bool = False,
                     params: WeaverParams = WEAVER):
    """The PyBullet world of a scenario: terrain, servo bank (units spread by ``rngs["servo_spread"]``),
    IMU and the robot spawned at :func:`start_pose` (``rngs["start"]``)."""
    from weaver_sandbox.sim.imu_model import ImuModel
    from weaver_sandbox.sim.servo_model import PidGains, ServoBank
    from weaver_sandbox.sim.terrain import make_terrain
    from weaver_sandbox.sim.world import SimRobot

    sim = scenario.sim
    terrain = make_terrain(scenario.terrain, rngs["terrain"], start=scenario.start)
    nominal = [params.servo(j) for _ in range(N_LEGS) for j in range(N_JOINTS)]
    units = servo_units(nominal, *servo_scales(scenario, rngs["servo_spread"], len(nominal)), sim.uncertainty)
    gains = PidGains(sim.servo.p_gain, sim.servo.i_gain, sim.servo.d_gain)
    servos = ServoBank(gains=gains, current_noise_a=sim.servo.current_noise_a, rng=rngs["servo"],
                       supply_voltage_v=params.supply_voltage_v, **units)
    imu = ImuModel(sim.imu.rate_hz, sim.imu.noise_std_rad, 2.0 * sim.imu.noise_std_rad, sim.imu.bias_rad,
                   rng=rngs["imu"])
    x, y, yaw = start_pose(scenario, rngs["start"])
    return SimRobot(params, terrain=terrain, servos=servos, imu=imu, gui=gui,
                    control_dt_s=sim.control_dt_s, physics_dt_s=sim.physics_dt_s,
                    spawn_xy_m=(x, y), spawn_yaw_rad=yaw, engine=sim.engine)


def build_scenario_controller(scenario: Scenario, dt_s: float, rng: np.random.Generator,
                              params: WeaverParams = WEAVER):
    """The controller stack the scenario names (leg plug-in, inclination on/off, gait, command)."""
    from weaver_sandbox.core.controllers import stack_from_scenario

    return stack_from_scenario(scenario, dt_s=dt_s, rng=rng, params=params)


def course_heading_rad(scenario: Scenario) -> float:
    """Direction of travel of the course (world yaw, rad): nominal start yaw plus the commanded
    direction in the body frame; the nominal yaw when the command does not move the body."""
    cmd = scenario.command
    moving = abs(cmd.forward_mps) + abs(cmd.lateral_mps) > 1e-6
    return scenario.start.yaw_rad + (math.atan2(cmd.lateral_mps, cmd.forward_mps) if moving else 0.0)


def planar_pose(truth) -> PlanarPose:
    """The body's planar pose (ground truth, world frame 0) as a person watching sees it."""
    return PlanarPose(float(truth.body_pos_m[0]), float(truth.body_pos_m[1]), float(truth.body_rpy_rad[2]))


def operated_command(scenario: Scenario, truth) -> OperatedCommand:
    """The scenario's operator on the scripted (ramped) command, steering to the course line through
    the nominal start along :func:`course_heading_rad`."""
    from weaver_sandbox.core.controllers import ramped_command

    cmd = scenario.command
    scripted = ramped_command((cmd.forward_mps, cmd.lateral_mps, cmd.yaw_rate_rad_s), cmd.ramp_s,
                              scenario.duration_s)
    operator = make_operator(scenario.operator.name, scenario.operator.params)
    course = CourseLine(scenario.start.x_m, scenario.start.y_m, course_heading_rad(scenario))
    return OperatedCommand(operator, scripted, course, planar_pose(truth))


class TerrainBounds:
    """The terrain's surface extent as two per-tick flags: body on it, body beside it."""

    def __init__(self, terrain) -> None:
        self.extent = terrain.surface_extent() if hasattr(terrain, "surface_extent") else None

    def flags(self, body_pos_m) -> tuple[bool, bool]:
        if self.extent is None:
            return True, False
        x, y = float(body_pos_m[0]), float(body_pos_m[1])
        return self.extent.contains(x, y), self.extent.beside(x, y)


def run_scenario(scenario: Scenario, *, gui: bool = False, params: WeaverParams = WEAVER,
                 on_tick: Callable[[int, int], None] | None = None, frame_hook=None) -> RunResult:
    """Simulate ``scenario`` to its end and return the recorded run with its metrics: the steppable
    session (:class:`weaver_sandbox.studies.session.Simulation`, the one control loop) stepped until done.

    ``on_tick(i, n)`` is called after every control tick (progress bars); ``frame_hook(sim, i)``
    lets a video recorder grab frames. A run never hangs (bounded by ``duration_s``) and never
    raises on a bad physical state: that ends it with status ``diverged``. A body beside the
    terrain's surface ends it with ``left_terrain``.
    """
    from weaver_sandbox.studies.session import Simulation

    with Simulation(scenario, params=params, gui=gui, on_tick=on_tick, frame_hook=frame_hook) as sim:
        sim.reset()
        while not sim.done:
            sim.step()
    return sim.result()


def peak_rss_mib() -> float:
    """This process's peak resident set size so far (MiB, ``getrusage``); 0.0 where unavailable."""
    try:
        import resource
    except ImportError:  # not POSIX
        return 0.0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10  # bytes on macOS, KiB on Linux
