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
from weaver_sandbox.core.dynamixel.datasheet import CONTINUOUS_FRACTION, DATASHEET, MX64, MX106, ServoSpec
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


# ----------------------------------------------------------------------------- figures
def _style(ax) -> None:
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_torque_speed(curves: list[TorqueSpeed], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(SERVOS), figsize=(11, 7), sharex="col")
    for col, spec in enumerate(SERVOS):
        ax_w, ax_i = axes[0, col], axes[1, col]
        for c in (c for c in curves if c.model == spec.model):
            line = ax_w.plot(c.load_nm, c.speed_rad_s * RPM_PER_RAD_S, label=f"model {c.supply_voltage_v:g} V")[0]
            ax_i.plot(c.load_nm, c.current_a, color=line.get_color())
            tau_s, i_s, rpm = DATASHEET[spec.model][c.supply_voltage_v]
            ax_w.plot([0.0, tau_s], [rpm, 0.0], "o--", color=line.get_color(), mfc="none",
                      label=f"datasheet {c.supply_voltage_v:g} V (stall, no-load)")
            ax_i.plot([tau_s], [i_s], "o", color=line.get_color(), mfc="none")
        ax_w.axhline(0.0, color="k", lw=0.5)
        ax_w.set_title(f"{spec.model}: full duty against a constant load")
        ax_w.set_ylabel("steady speed, rpm (< 0: back-driven)")
        ax_i.set_ylabel("winding current, A")
        ax_i.set_xlabel("load torque at the output, Nm")
        _style(ax_w)
        ax_i.grid(alpha=0.3)
    _save(fig, path)


def plot_hysteresis(loops: list[Hysteresis], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(loops), figsize=(11, 4.8))
    for ax, h in zip(np.atleast_1d(axes), loops, strict=True):
        up = h.qdot_rad_s * h.load_nm > 0  # lifting: the motor does positive work against gravity
        ax.plot(h.load_nm[up], h.kt_current_nm[up], ".", ms=2, label="k_t I while lifting")
        ax.plot(h.load_nm[~up], h.kt_current_nm[~up], ".", ms=2, label="k_t I while lowering")
        ax.plot(h.load_nm, h.kc_current_nm, ",", color="0.5", label="k_C I (paper's estimate)")
        lim = np.max(np.abs(h.load_nm)) * 1.1
        ax.plot([-lim, lim], [-lim, lim], "k--", lw=0.8, label="estimate = load (no friction)")
        ax.set_title(f"{h.model}: pendulum moved +-69 deg at 0.2 Hz")
        ax.set_xlabel("gravity torque held, Nm")
        ax.set_ylabel("torque from the current, Nm")
        _style(ax)
    _save(fig, path)


def plot_endurance(results: list[Endurance], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    for e, marker in zip(results, ("o", "s"), strict=True):
        stall = DATASHEET[e.model][paper.SUPPLY_VOLTAGE_V][0]
        t = np.where(np.isnan(e.shutdown_s), e.t_end_s, e.shutdown_s)
        label = f"{e.model}: holding (overheating if unmarked)"
        line = ax.semilogy(e.load_nm / stall, t, marker + "-", label=label)[0]
        ax.semilogy([1.0], [e.stall_overload_s], marker, color=line.get_color(), ms=11, mfc="none",
                    label=f"{e.model}: output locked, overload (assumed {FirmwareSettings().overload_time_s:g} s)")
        for x, y, w, c in zip(e.load_nm / stall, t, e.peak_winding_c, e.cause, strict=True):
            tag = " overload" if c & OVERLOAD_ERROR else ""
            ax.annotate(f"{w:.0f}C{tag}", (x, y), fontsize=7, textcoords="offset points", xytext=(3, 4))
    ax.axvline(CONTINUOUS_FRACTION, color="k", ls=":", label="ROBOTIS: design for <= 1/5 stall")
    ax.axhline(results[0].t_end_s, color="0.6", lw=0.8)
    ax.set_xlabel("constant load / datasheet stall torque (14.8 V)")
    ax.set_ylabel("time to shutdown, s (top line: none within the run)")
    ax.set_title("Holding a constant load at rest (labels: peak winding temperature)")
    _style(ax)
    _save(fig, path)


def run_bench(out_dir: Path, endurance_s: float = 1800.0, progress: Callable[[str], None] = lambda s: None) -> dict:
    """All three experiments for both servo types; PNGs into ``out_dir``; returns the key numbers."""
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
