"""``SimPlant``: the emulated servos' shafts are the 30 joints of a running simulation.

Any :class:`~weaver_sandbox.core.interface.RobotInterface` with ``ground_truth()`` and
``set_pid_gains`` (the PyBullet ``SimRobot`` built for a scenario, see ``weaver hardware emulate
--physics``) stands behind the bus: each step the Goal Position and Position P/I/D Gain of every
servo's control table go into the simulation, one simulation step runs, and present position,
velocity and current come back into the tables (temperature follows from the current through the
emulator's thermal model). So currents carry gravity and contacts, and eq. 3's force estimate and
the impedance controller mean through the hardware path what they mean in simulation.

Time: the simulation is held (the robot stands in its settled stance, as if held by hand) until a client
first switches torque on (the servos then report the settled simulation's currents); from then on one
simulation step runs whenever the simulated time lags the wall clock, so the simulation steps at its own
rate while wall time advances. If the host cannot keep up, the lag is capped at ``max_lag_s`` and
simulated time slips behind wall time (the real-time factor drops below 1); with ``pacing="bus"`` it
also waits for a client that went quiet. With ``pacing="lockstep"`` no clock steps the simulation: it
advances exactly one control period per Goal Position sync write after torque on (one complete adapter
cycle: sync read of the state, then sync write of the goals), inside the handling of that packet, so the
next sync read returns the state after that step, whatever the host's timing (D-200). The link file
(:mod:`.link`) publishes simulated time and the IMU so a client can run on simulated time.
A servo with torque off gets zero gains (no drive, only back-EMF braking and friction in the servo model).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from weaver_sandbox.core.dynamixel.units import CENTER_TICKS, RAD_PER_TICK
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.link import LinkWriter
from weaver_sandbox.hardware.emulator.servo import EmulatedServo
from weaver_sandbox.hardware.protocol import Addr

#: ``wall``: the simulation follows the wall clock whatever the client does (a stalled host sees the robot
#: move on, its watchdog fires). ``bus``: the simulation also waits while no packet arrived for
#: ``bus_horizon_s`` of simulated time (a starved client does not fall behind the world: what differs
#: from a direct simulation is the bus timing alone).
#: ``lockstep``: one simulation step per Goal Position sync write (after torque on), no wall clock at all.
PACINGS = ("wall", "bus", "lockstep")


class Stepper(Protocol):
    """What :class:`SimPlant` steps: the PyBullet ``SimRobot`` of a scenario, or any object with the same
    small surface (the studies' session wrapper). ``dt_s``: one control period (s)."""

    dt_s: float

    def read(self):
        """The sensors now (:class:`~weaver_sandbox.core.interface.Observation`)."""
        ...

    def ground_truth(self):
        """Ground truth now (needs ``qdot_rad_s`` (6, 5))."""
        ...

    def write_goal_positions(self, q_goal_rad: np.ndarray) -> None:
        """(6, 5) goals (rad) for the next :meth:`step`."""
        ...

    def step(self) -> None:
        """Advance exactly one control period."""
        ...

    def set_pid_gains(self, p_gain, i_gain, d_gain) -> None:
        """(6, 5) position gains in control-table units."""
        ...


class SimPlant:
    """A simulation behind the bus. ``ids``: servo IDs in the simulation's [leg, joint] row-major order;
    ``direction`` / ``zero_ticks`` (6, 5): the hardware config's mounting (ticks = 2048 + zero + dir q / rad_per_tick).

    ``on_step(obs, truth, q_goal_rad)`` is called after every simulation step (recording)."""

    def __init__(self, sim: Stepper, ids: list[int], direction: np.ndarray, zero_ticks: np.ndarray,
                 link: LinkWriter | None = None, max_lag_s: float = 0.05,
                 on_step: Callable | None = None, pacing: str = "wall", bus_horizon_s: float = 0.05) -> None:
        if pacing not in PACINGS:
            raise ValueError(f"pacing must be one of {PACINGS}, got {pacing!r}")
        self.sim = sim
        self.ids = list(ids)
        self.direction = np.asarray(direction, dtype=float).ravel()
        self.zero = np.asarray(zero_ticks, dtype=float).ravel()
        self.link, self.max_lag_s, self.on_step = link, max_lag_s, on_step
        self.pacing, self.bus_horizon_s = pacing, bus_horizon_s
        self._heard_s = 0.0
        self.dt_s = float(sim.dt_s)
        self.started = False
        self.steps = 0
        self._offset_s = 0.0  # wall - simulated time at the start, grows when the host falls behind
        self._wall_start_s = 0.0
        self._servos: dict[int, EmulatedServo] = {}
        self._gains: tuple | None = None
        self.obs = sim.read()
        self.qdot_rad_s = np.zeros(len(self.ids))

    def initial_ticks(self) -> np.ndarray:
        """(6, 5) present ticks of the settled simulation (the emulator's power-up positions)."""
        return np.rint(self._ticks(self.obs.q_rad.ravel())).astype(int).reshape(6, 5)

    def _ticks(self, q_rad: np.ndarray) -> np.ndarray:
        return CENTER_TICKS + self.zero + self.direction * q_rad / RAD_PER_TICK

    # -- Plant ----------------------------------------------------------------------------------
    def now(self, wall_s: float) -> float:
        return self.steps * self.dt_s

    def pace(self, wall_s: float) -> float:
        """One simulation step if simulated time lags ``wall_s`` (after the first torque on)."""
        t_sim = self.steps * self.dt_s
        if self.pacing == "lockstep" or not self._start(wall_s):
            return t_sim
        if self.pacing == "bus" and t_sim >= self._heard_s + self.bus_horizon_s:
            self._offset_s = wall_s - t_sim  # the host is late: the world waits for it
            return t_sim
        target = wall_s - self._offset_s
        if target - t_sim > self.max_lag_s:  # the host cannot keep up: slip instead of a burst
            self._offset_s += target - t_sim - self.max_lag_s
        if t_sim + self.dt_s <= wall_s - self._offset_s:
            self._step(wall_s)
        return self.steps * self.dt_s

    def _start(self, wall_s: float) -> bool:
        """Whether the simulation runs: it starts at the first torque on seen."""
        if not self.started and any(s.torque_on for s in self._servos.values()):
            t_sim = self.steps * self.dt_s
            self.started, self._offset_s, self._wall_start_s = True, wall_s - t_sim, wall_s
            self._present([self._servos[i] for i in self.ids], self.obs, self.sim.ground_truth())
        return self.started

    def heard(self, t_s: float) -> None:
        self._heard_s = t_s

    def received(self, packet, wall_s: float) -> bool:
        """Lockstep: a Goal Position sync write after torque on runs one simulation step with its goals."""
        if self.pacing != "lockstep" or not self._start(wall_s):
            return False
        if packet.instruction != pr.Instruction.SYNC_WRITE or not packet.crc_ok or len(packet.params) < 4:
            return False
        if pr.le_int(packet.params[0:2]) != Addr.GOAL_POSITION:
            return False
        self._step(wall_s)
        return True

    def advance(self, servos: dict[int, EmulatedServo], t_s: float) -> None:
        self._servos = servos  # the state itself is set by each simulation step

    def real_time_factor(self, wall_s: float) -> float:
        """Simulated over wall time since the start (1.0 before it)."""
        wall = wall_s - self._wall_start_s
        return self.steps * self.dt_s / wall if self.started and wall > 0 else 1.0

    # -- one simulation step --------------------------------------------------------------------
    def _step(self, wall_s: float) -> None:
        servos = [self._servos[i] for i in self.ids]
        goal_ticks = np.array([s.get(Addr.GOAL_POSITION, signed=True) for s in servos], dtype=float)
        q_goal = ((goal_ticks - CENTER_TICKS - self.zero) * RAD_PER_TICK * self.direction).reshape(6, 5)
        self._apply_gains(servos)
        self.sim.write_goal_positions(q_goal)
        self.sim.step()
        self.steps += 1
        self.obs = obs = self.sim.read()
        truth = self.sim.ground_truth()
        self._present(servos, obs, truth)
        if self.link is not None:
            self.link.publish(self.steps * self.dt_s, wall_s, obs.imu_roll_rad, obs.imu_pitch_rad,
                              obs.imu_rate_rad_s, self.real_time_factor(wall_s))
        if self.on_step is not None:
            self.on_step(obs, truth, q_goal)

    def _present(self, servos: list[EmulatedServo], obs, truth) -> None:
        """The simulation's present position, velocity and current into the servos (their tables follow)."""
        ticks = self._ticks(obs.q_rad.ravel())
        qdot = self.direction * truth.qdot_rad_s.ravel()
        current = self.direction * obs.current_a.ravel()
        for k, s in enumerate(servos):
            s.position_ticks, s.velocity_rad_s, s.current_a = float(ticks[k]), float(qdot[k]), float(current[k])

    def _apply_gains(self, servos: list[EmulatedServo]) -> None:
        """Position P/I/D from each control table, zero where torque is off; sent only when they change."""
        gains = tuple(tuple(s.get(a) if s.torque_on else 0 for s in servos)
                      for a in (Addr.POSITION_P_GAIN, Addr.POSITION_I_GAIN, Addr.POSITION_D_GAIN))
        if gains != self._gains:
            self._gains = gains
            self.sim.set_pid_gains(*(np.array(g, dtype=float).reshape(6, 5) for g in gains))


def physics_emulator(sim, config, link_path=None, on_step: Callable | None = None,
                     max_lag_s: float = 0.05, pacing: str = "wall"):
    """A :class:`~.server.ServoBusEmulator` of ``config``'s 30 servos with ``sim`` behind it (not started).

    ``link_path``: where to publish simulated time and IMU (:mod:`.link`), or None. Returns the
    emulator and its :class:`SimPlant`; the servos power up where the settled simulation stands."""
    from weaver_sandbox.hardware.emulator.server import ServoBusEmulator

    link = LinkWriter(link_path) if link_path is not None else None
    plant = SimPlant(sim, [int(i) for i in config.id_array().ravel()], config.direction_array(),
                     config.zero_offset_array(), link, max_lag_s, on_step, pacing)
    if link is not None:
        obs = plant.obs
        link.publish(0.0, 0.0, obs.imu_roll_rad, obs.imu_pitch_rad, obs.imu_rate_rad_s, 1.0)
    q0 = pr.ticks_to_rad(plant.initial_ticks(), config.direction_array(), config.zero_offset_array())
    return ServoBusEmulator.from_config(config, initial_q_rad=q0, plant=plant), plant
