"""Single-servo bench of the MX-64 / MX-106 model: torque-speed curve, current-torque hysteresis,
time to a protection shutdown under constant load; each next to the datasheet's numbers.

Numpy only (no PyBullet): each servo drives one rigid inertia (armature + ``link_inertia``) under a
prescribed external torque, integrated by semi-implicit Euler like PyBullet. All servos of one
experiment run in one vectorised :class:`~weaver_sandbox.sim.servo_model.ServoBank`. Torques at the
output shaft in Nm, speeds in rad/s (rpm in the plots), temperatures in C.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.core.dynamixel.datasheet import DATASHEET, MX64, MX106, ServoSpec
from weaver_sandbox.sim.servo_firmware import OVERHEATING_ERROR, OVERLOAD_ERROR, FirmwareSettings
from weaver_sandbox.sim.servo_model import ServoBank

SERVOS: tuple[ServoSpec, ...] = (MX64, MX106)
RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)
#: A firmware without the overload bit in Shutdown (the torque-speed sweep holds full duty for a second).
NO_OVERLOAD = FirmwareSettings(shutdown=OVERHEATING_ERROR)


def integrate(bank: ServoBank, goal_rad: np.ndarray, load: Callable[[float, np.ndarray], np.ndarray],
              t_end_s: float, dt_s: float, link_inertia_kg_m2: float,
              record: Callable[[float, np.ndarray, np.ndarray], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run every servo of ``bank`` from rest at q = 0 toward ``goal_rad`` under ``load(t, q)`` (Nm).

    ``record(t, q, qdot)`` is called after each step. Returns the final (q, qdot).
    """
    j = bank.armature_kg_m2 + link_inertia_kg_m2
    q = np.zeros(bank.n)
    qd = np.zeros(bank.n)
    bank.reset(q)
    bank.set_goal(goal_rad)
    n = int(round(t_end_s / dt_s))
    for k in range(n):
        t = k * dt_s
        qd = qd + dt_s * (bank.torque(q, qd, dt_s) + load(t, q)) / j
        q = q + dt_s * qd
        if record is not None:
            record(t + dt_s, q, qd)
    return q, qd


# ----------------------------------------------------------------------------- torque-speed curve
@dataclass(frozen=True)
class TorqueSpeed:
    """Steady full-duty operating points of one servo type: load torque -> speed and current."""

    model: str
    supply_voltage_v: float
    load_nm: np.ndarray  #: opposing external torque
    speed_rad_s: np.ndarray  #: steady speed (negative: the load back-drives the gearbox)
    current_a: np.ndarray


def torque_speed(spec: ServoSpec, supply_voltage_v: float, n_points: int = 41, t_end_s: float = 1.0,
                 dt_s: float = 1e-3, link_inertia_kg_m2: float = 1e-3) -> TorqueSpeed:
    """Goal far ahead (duty at its limit) against constant loads from 0 to 1.8 x the datasheet stall."""
    loads = np.linspace(0.0, 1.8 * DATASHEET[spec.model][paper.SUPPLY_VOLTAGE_V][0], n_points)
    bank = ServoBank([spec] * n_points, supply_voltage_v=supply_voltage_v, firmware=NO_OVERLOAD)
    speeds = []

    def record(t: float, q: np.ndarray, qd: np.ndarray) -> None:
        if t > 0.8 * t_end_s:
            speeds.append(qd.copy())

    integrate(bank, np.full(n_points, 100.0), lambda t, q: -loads, t_end_s, dt_s, link_inertia_kg_m2, record)
    return TorqueSpeed(spec.model, supply_voltage_v, loads, np.mean(speeds, axis=0), bank.motor_current_a.copy())


# ----------------------------------------------------------------------------- hysteresis
@dataclass(frozen=True)
class Hysteresis:
    """A pendulum moved slowly up and down: load torque vs what the current says."""

    model: str
    load_nm: np.ndarray  #: torque the gearbox holds against, m g l sin q (sign of the motor's work)
    kt_current_nm: np.ndarray  #: k_t I (the motor's torque)
    kc_current_nm: np.ndarray  #: k_C I, the paper's estimate with k_C = stall torque / stall current
    qdot_rad_s: np.ndarray


def hysteresis(spec: ServoSpec, load_fraction: float = 0.4, amplitude_rad: float = 1.2, period_s: float = 5.0,
               cycles: float = 2.0, dt_s: float = 1e-3, link_inertia_kg_m2: float = 0.01) -> Hysteresis:
    """Goal = A sin(2 pi t / T) against gravity m g l sin q with m g l = fraction x datasheet stall."""
    mgl = load_fraction * DATASHEET[spec.model][paper.SUPPLY_VOLTAGE_V][0]
    bank = ServoBank([spec])
    rows: list[tuple[float, float, float, float]] = []
    dt = dt_s
    t_end = cycles * period_s

    def record(t: float, q: np.ndarray, qd: np.ndarray) -> None:
        bank.set_goal(np.array([amplitude_rad * np.sin(2.0 * np.pi * t / period_s)]))
        if t > period_s / 2:  # skip the start-up transient
            i = bank.motor_current_a[0]
            rows.append((mgl * np.sin(q[0]), bank.kt_nm_per_a[0] * i, spec.k_c_nm_per_a * i, qd[0]))

    integrate(bank, np.zeros(1), lambda t, q: -mgl * np.sin(q), t_end, dt, link_inertia_kg_m2, record)
    a = np.array(rows)
    return Hysteresis(spec.model, a[:, 0], a[:, 1], a[:, 2], a[:, 3])


# ----------------------------------------------------------------------------- shutdown under load
@dataclass(frozen=True)
class Endurance:
    """Time to the first protection shutdown while holding constant loads at rest."""

    model: str
    load_nm: np.ndarray
    shutdown_s: np.ndarray  #: NaN: still running at ``t_end_s``
    cause: np.ndarray  #: Hardware Error Status at the end (uint8 bits)
    peak_winding_c: np.ndarray
    stall_overload_s: float  #: time to the overload shutdown with the output locked and the goal ahead
    t_end_s: float


def endurance(spec: ServoSpec, fractions=(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2), t_end_s: float = 1800.0,
              dt_s: float = 0.02, link_inertia_kg_m2: float = 1.0) -> Endurance:
    """Hold position (goal = start) under loads of ``fractions`` x datasheet stall, factory firmware.

    The large inertia only slows the (irrelevant) transient so that 20 ms steps stay stable over
    half an hour of heating.
    """
    loads = np.asarray(fractions) * DATASHEET[spec.model][paper.SUPPLY_VOLTAGE_V][0]
    bank = ServoBank([spec] * loads.size)
    peak = np.full(loads.size, bank.thermal.ambient_c)

    def record(t: float, q: np.ndarray, qd: np.ndarray) -> None:
        np.maximum(peak, bank.winding_temperature_c, out=peak)

    integrate(bank, np.zeros(loads.size), lambda t, q: -loads, t_end_s, dt_s, link_inertia_kg_m2, record)
    stall = ServoBank([spec])
    stall.reset(np.zeros(1))
    stall.set_goal(np.ones(1))
    t = 0.0
    while np.isnan(stall.shutdown_time_s[0]) and t < 60.0:
        stall.torque(np.zeros(1), np.zeros(1), 1e-3)
        t += 1e-3
    return Endurance(spec.model, loads, bank.shutdown_time_s, bank.hardware_error_status, peak,
                     float(stall.shutdown_time_s[0]), t_end_s)


def run_bench(out_dir: Path, endurance_s: float = 1800.0, progress: Callable[[str], None] = lambda s: None) -> dict:
    """All three experiments for both servo types; PNGs into ``out_dir``; returns the key numbers."""
    from weaver_sandbox.viz.servo_bench import plot_endurance, plot_hysteresis, plot_torque_speed

    out_dir.mkdir(parents=True, exist_ok=True)
    progress("torque-speed curves")
    curves = [torque_speed(s, v) for s in SERVOS for v in (12.0, paper.SUPPLY_VOLTAGE_V)]
    plot_torque_speed(curves, out_dir / "servo_torque_speed.png")
    progress("current-torque hysteresis")
    loops = [hysteresis(s) for s in SERVOS]
    plot_hysteresis(loops, out_dir / "servo_hysteresis.png")
    progress(f"shutdown under constant load ({endurance_s:g} s simulated)")
    ends = [endurance(s, t_end_s=endurance_s) for s in SERVOS]
    plot_endurance(ends, out_dir / "servo_endurance.png")
    return summary(curves, loops, ends)


def summary(curves: list[TorqueSpeed], loops: list[Hysteresis], ends: list[Endurance]) -> dict:
    out: dict = {}
    for c in curves:
        lifting = c.load_nm[c.speed_rad_s > 0.01]
        backdriven = c.load_nm[c.speed_rad_s < -0.01]
        out[f"{c.model}@{c.supply_voltage_v:g}V"] = {
            "no_load_rpm": float(c.speed_rad_s[0] * RPM_PER_RAD_S),
            "largest_lifted_load_nm": float(lifting.max()) if lifting.size else 0.0,
            "smallest_backdriving_load_nm": float(backdriven.min()) if backdriven.size else float("nan"),
            "datasheet_stall_nm": DATASHEET[c.model][c.supply_voltage_v][0],
            "datasheet_no_load_rpm": DATASHEET[c.model][c.supply_voltage_v][2]}
    for h in loops:
        width = np.abs(h.kt_current_nm - h.load_nm)
        out[f"{h.model} hysteresis"] = {"mean_abs_kt_error_nm": float(width.mean()),
                                        "mean_abs_kc_error_nm": float(np.abs(h.kc_current_nm - h.load_nm).mean())}
    for e in ends:
        out[f"{e.model} endurance"] = {
            "load_nm": e.load_nm.round(3).tolist(), "shutdown_s": [None if np.isnan(x) else round(float(x), 1)
                                                                   for x in e.shutdown_s],
            "overheating": [bool(c & OVERHEATING_ERROR) for c in e.cause],
            "overload": [bool(c & OVERLOAD_ERROR) for c in e.cause],
            "peak_winding_c": e.peak_winding_c.round(1).tolist(), "stall_overload_s": e.stall_overload_s}
    return out
