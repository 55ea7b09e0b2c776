"""The servo bench's figures (:mod:`weaver_sandbox.studies.servo_bench`): torque-speed curves against the
datasheet, the current-torque hysteresis and the time to shutdown under a constant load, as PNG.
Torques in Nm, speeds in rpm at the user's edge, currents in A, times in s."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.core.dynamixel.datasheet import CONTINUOUS_FRACTION, DATASHEET
from weaver_sandbox.sim.servo_firmware import OVERLOAD_ERROR, FirmwareSettings
from weaver_sandbox.studies.servo_bench import (
    RPM_PER_RAD_S,
    SERVOS,
    Endurance,
    Hysteresis,
    TorqueSpeed,
)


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
    ax.set_xlabel(f"constant load / datasheet stall torque ({paper.SUPPLY_VOLTAGE_V:g} V)")
    ax.set_ylabel("time to shutdown, s (top line: none within the run)")
    ax.set_title("Holding a constant load at rest (labels: peak winding temperature)")
    _style(ax)
    _save(fig, path)
