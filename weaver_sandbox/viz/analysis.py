"""The ``weaver analyze impedance`` figures (matplotlib ``Figure`` objects, no pyplot state) of one report,
and the stiffness-schedule figure of :mod:`weaver_sandbox.core.analysis.schedule`.

Deflections in mm, times in s, frequencies in Hz or rad/s of the real-time system.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import control as ct
import numpy as np

from weaver_sandbox.core.analysis.contact_loop import contact_loop
from weaver_sandbox.core.analysis.continuous import (
    continuous_poles,
    response_horizon_s,
    stance_load_n,
    transfer_function,
)
from weaver_sandbox.core.analysis.discretisation import rk4_discretise, rk4_polynomial, zoh_discretise
from weaver_sandbox.core.analysis.schedule import SchedulePoint, least_margin
from weaver_sandbox.core.analysis.second_order import SETTLING_TOL
from weaver_sandbox.core.analysis.time_base import MIN_GAIN_MARGIN
from weaver_sandbox.core.impedance_model import ImpedanceModel


def bode_figure(imp, report: dict):
    """Compliance |G| c in dB and phase vs frequency: continuous, RK4 and ZOH; bandwidth and gait marked."""
    from matplotlib.figure import Figure

    rate = report["discrete"]["rate_hz"]
    nyquist_hz = rate / 2.0
    f_lo = min(report["bandwidth_hz"], report["gait"]["stride_hz"]) / 30.0
    f_hi = max(nyquist_hz, 10.0 * report["bandwidth_hz"])
    f_hz = np.geomspace(f_lo, f_hi, 800)
    f_d = f_hz[f_hz < nyquist_hz]
    c = imp.c_n_per_m
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    curves = [("continuous", transfer_function(imp), f_hz, "-", "k")]
    if report["discrete"]["rk4"]["stable"]:
        curves.append((f"RK4 @ {rate:g} Hz", rk4_discretise(imp, rate), f_d, "--", "tab:red"))
    curves.append((f"ZOH @ {rate:g} Hz", zoh_discretise(imp, rate), f_d, ":", "tab:blue"))
    for label, sys, f, style, color in curves:
        if f.size == 0:  # a rate so low that the whole plotted band lies above its Nyquist frequency
            continue
        resp = ct.frequency_response(-sys, 2.0 * np.pi * f)  # dz / (-F_z): the compliance to a load
        ax_m.semilogx(f, 20.0 * np.log10(np.squeeze(resp.magnitude) * c), style, color=color, label=label)
        phase = np.degrees(np.unwrap(np.squeeze(resp.phase)))
        ax_p.semilogx(f, phase - 360.0 * np.round(phase[0] / 360.0), style, color=color, label=label)
    for ax in (ax_m, ax_p):
        ax.axvline(report["bandwidth_hz"], color="tab:green", lw=1.2, label="-3 dB bandwidth")
        for h in report["gait"]["harmonics"]:
            if h["force_amplitude_n"] > 1e-9 * report["load_n"]:
                ax.axvline(h["frequency_hz"], color="tab:orange", lw=0.8, alpha=0.7,
                           label="stride harmonics" if h["order"] == 1 else None)
        ax.axvline(nyquist_hz, color="grey", ls="-.", lw=1, label="Nyquist")
        ax.grid(True, which="both", alpha=0.3)
    ax_m.axhline(-3.0, color="tab:green", ls=":", lw=0.8)
    ax_m.set_ylabel("|G| c (dB re 1/c)")
    ax_p.set_ylabel("phase of dz / (-F_z) (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_m.legend(fontsize=8, loc="lower left")
    f0_hz = imp.omega0_effective_rad_s / (2.0 * np.pi)  # the axis is in Hz: give the corner there too
    ax_m.set_title(f"Virtual impedance: c = {c:g} N/m, f0 = {f0_hz:.3g} Hz (omega0 = "
                   f"{imp.omega0_effective_rad_s:.3g} rad/s, real time), D = {imp.damping_ratio:.3g}", fontsize=9)
    ax_m.axvline(f0_hz, color="0.5", ls="--", lw=0.8)
    ax_p.axvline(f0_hz, color="0.5", ls="--", lw=0.8)
    return fig


def step_figure(imp, report: dict):
    """Deflection after a load step of one stance leg's weight share: continuous vs RK4 vs ZOH, and errors."""
    from matplotlib.figure import Figure

    load = report["load_n"]
    rate = report["discrete"]["rate_hz"]
    static = report["static_deflection_m"]
    horizon = response_horizon_s(imp) * 0.4
    t = np.linspace(0.0, horizon, 2000)
    g_load = transfer_function(imp) * (-load)
    y = np.squeeze(ct.step_response(g_load, timepts=t).outputs)
    k = np.arange(int(math.ceil(horizon * rate)) + 1) / rate
    y_k = np.squeeze(ct.step_response(g_load, timepts=k).outputs)
    fig = Figure(figsize=(8, 7), layout="constrained")
    ax, ax_e = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    ax.plot(t, 1e3 * y, "k-", label="continuous")
    every = max(1, len(k) // 60)
    for method, marker, color in (("rk4", "x", "tab:red"), ("zoh", "o", "tab:blue")):
        sys_d = rk4_discretise(imp, rate) if method == "rk4" else zoh_discretise(imp, rate)
        with np.errstate(over="ignore", invalid="ignore"):  # an unstable map overflows: shown clipped
            y_d = np.squeeze(ct.step_response(sys_d * (-load), timepts=k).outputs)
        stable = report["discrete"][method]["stable"]
        y_plot = np.clip(y_d, -3.0 * static, 3.0 * static)  # an unstable map would swamp the plot
        ax.step(k, 1e3 * y_plot, where="post", color=color, lw=0.8, alpha=0.5)
        ax.plot(k, 1e3 * y_plot, marker, color=color, ms=5, mfc="none", markevery=every,
                label=f"{method.upper()} @ {rate:g} Hz" + ("" if stable else " UNSTABLE"))
        with np.errstate(all="ignore"):
            err = np.abs(y_d - y_k) / static  # clipped to 1e12 in the plot: an unstable map's 1e300 overflows the axis
        ax_e.semilogy(k, np.clip(err, 1e-17, 1e12), marker + "-", color=color, ms=3, lw=0.8, markevery=every,
                      label=f"{method.upper()}: max {np.max(err):.2g}")
    ax.axhline(1e3 * static, color="grey", ls="--", lw=1,
               label=f"static (robot weight / 3) / c = {1e3 * static:.1f} mm")
    band = SETTLING_TOL * static
    ax.axhspan(1e3 * (static - band), 1e3 * (static + band), color="grey", alpha=0.2, label="2 % band")
    if math.isfinite(report["settling_time_s"]):
        ts = report["settling_time_s"]
        ax.axvline(ts, color="tab:green", lw=1, label=f"settled {ts:.3g} s")
    ax.set_ylim(-0.1 * 1e3 * static, 1.35 * 1e3 * max(float(np.max(y)), static))
    ax.set_ylabel("foot displacement dz (mm, along z2 = down: the leg yields)")
    ax.set_title(f"Load step F_z = -{load:.1f} N (robot weight / 3): overshoot {report['overshoot_pct']:.1f} %",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax_e.set_ylabel("|discrete - continuous| / static")
    ax_e.set_xlabel("time (s)")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_e.legend(fontsize=8, loc="lower right")
    return fig


def pzmap_figure(imp, report: dict):
    """s-plane poles with the RK4 stability region at the rate, and z-plane poles of RK4 and ZOH."""
    from matplotlib.figure import Figure

    rate = report["discrete"]["rate_hz"]
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax_s, ax_z = fig.subplots(1, 2)
    poles = continuous_poles(imp)
    text = ", ".join(f"{complex(p).real:.3g}{complex(p).imag:+.3g}j" for p in poles)
    ax_s.plot(poles.real, poles.imag, "kx", ms=10, mew=2,
              label=f"impedance poles {text}\n|lambda dt| = {report['discrete']['lambda_dt']:.3g}")
    extent = 1.3 * max(float(np.max(np.abs(poles))), 2.9 * rate)
    xx, yy = np.meshgrid(np.linspace(-extent, 0.3 * extent, 400), np.linspace(-extent, extent, 400))
    radius = np.abs(rk4_polynomial((xx + 1j * yy) / rate))
    ax_s.contourf(xx, yy, radius, levels=[0.0, 1.0], colors=["tab:green"], alpha=0.15)
    ax_s.contour(xx, yy, radius, levels=[1.0], colors=["tab:green"])
    ax_s.plot([], [], color="tab:green", label=f"RK4 stable region at {rate:g} Hz")
    ax_s.axhline(0, color="grey", lw=0.5)
    ax_s.axvline(0, color="grey", lw=0.5)
    ax_s.set_xlabel("Re s (1/s)")
    ax_s.set_ylabel("Im s (rad/s)")
    ax_s.set_title("continuous poles (real time)", fontsize=10)
    ax_s.legend(fontsize=8, loc="upper left")
    ax_s.set_aspect("equal")
    theta = np.linspace(0.0, 2.0 * np.pi, 400)
    ax_z.plot(np.cos(theta), np.sin(theta), color="grey", lw=1)
    for method, marker, color in (("rk4", "x", "tab:red"), ("zoh", "+", "tab:blue")):
        z = np.array([complex(*p) for p in report["discrete"][method]["poles_z"]])
        ax_z.plot(z.real, z.imag, marker, color=color, ms=10, mew=2,
                  label=f"{method.upper()} (|z| max {np.max(np.abs(z)):.4g})")
    ax_z.set_aspect("equal")
    lim = max(1.1, 1.1 * float(np.max([np.hypot(*p) for p in report["discrete"]["rk4"]["poles_z"]])))
    ax_z.set_xlim(-lim, lim)
    ax_z.set_ylim(-lim, lim)
    ax_z.set_xlabel("Re z")
    ax_z.set_ylabel("Im z")
    ax_z.set_title(f"discrete poles at {rate:g} Hz (unit circle = stability limit)", fontsize=10)
    ax_z.legend(fontsize=8, loc="upper left")
    ax_z.grid(True, alpha=0.3)
    return fig


def delay_figure(imp, report: dict):
    """Yield dz / r of the leg on the contact spring after a ground step r, for each delay."""
    from matplotlib.figure import Figure

    rate = report["discrete"]["rate_hz"]
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.subplots()
    n = int(max(40, math.ceil(0.4 * response_horizon_s(imp) * rate)))
    k = np.arange(n) / rate
    for res in report["delay"]:
        loop = contact_loop(imp, rate, res["delay_ticks"], res["ground_stiffness_n_m"])
        with np.errstate(over="ignore", invalid="ignore"):  # an unstable loop overflows: shown clipped
            y = np.squeeze(ct.step_response(ct.feedback(loop, 1), timepts=k).outputs)
        label = f"{res['delay_ticks']} tick(s) delay, k_max = {res['max_ground_stiffness_n_m']:.3g} N/m"
        ax.step(k, np.clip(y, -2.0, 3.0), where="post", label=label + ("" if res["stable"] else " UNSTABLE"))
    static = report["delay"][0]["static_yield"]
    ax.axhline(static, color="grey", ls="--", lw=1, label=f"k_e / (c + k_e) = {static:.3f}")
    ax.set_ylim(-0.5, 2.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("leg yield dz / ground step r")
    ax.set_title(f"Leg on a {report['delay'][0]['ground_stiffness_n_m']:g} N/m contact, ground raised by r; "
                 f"force estimate delayed (RK4 @ {rate:g} Hz)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return fig


def grid_figure(rows: list[dict], omegas, dampings, imp, rate_hz: float):
    """Heat maps over (omega0, D): overshoot, settling time, peak deflection, deflection after one stance."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    shape = (len(omegas), len(dampings))
    fig = Figure(figsize=(12, 9), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    panels = (("overshoot_pct", 1.0, "overshoot (%)"), ("settling_time_s", 1.0, "2 % settling time (s)"),
              ("peak_deflection_m", 1e3, "peak deflection (mm)"),
              ("stance_deflection_m", 1e3, "deflection after one stance phase (mm)"))
    unstable = np.array([not r["rk4_stable"] for r in rows]).reshape(shape).T
    for ax, (key, scale, title) in zip(axes, panels, strict=True):
        values = scale * np.array([r[key] for r in rows], dtype=float).reshape(shape).T
        norm = "log" if key == "settling_time_s" else None
        mesh = ax.pcolormesh(np.arange(len(omegas) + 1), np.arange(len(dampings) + 1), values,
                             shading="flat", cmap="viridis", norm=norm)
        fig.colorbar(mesh, ax=ax, label=title)
        for i in range(len(omegas)):
            for j in range(len(dampings)):
                ax.text(i + 0.5, j + 0.5, f"{values[j, i]:.3g}", ha="center", va="center", fontsize=6,
                        color="white" if not unstable[j, i] else "red")
        ax.set_xticks(np.arange(len(omegas)) + 0.5, [f"{w:.3g}" for w in omegas], rotation=45, fontsize=7)
        ax.set_yticks(np.arange(len(dampings)) + 0.5, [f"{d:g}" for d in dampings], fontsize=7)
        ax.set_xlabel("omega0, real time (rad/s)")
        ax.set_ylabel("damping ratio D")
        ax.set_title(title, fontsize=10)
        x_op = np.interp(np.log(imp.omega0_effective_rad_s), np.log(omegas), np.arange(len(omegas))) + 0.5
        y_op = np.interp(imp.damping_ratio, dampings, np.arange(len(dampings))) + 0.5
        ax.plot([x_op], [y_op], "r*", ms=14, mec="white")
        for i, j in zip(*np.nonzero(unstable.T), strict=True):
            ax.add_patch(Rectangle((i, j), 1, 1, fill=False, hatch="xx", edgecolor="red", lw=0))
    fig.suptitle(f"c = {imp.c_n_per_m:g} N/m, load {rows[0]['static_deflection_m'] * imp.c_n_per_m:.1f} N; "
                 f"star: this impedance; hatched red: RK4 unstable at {rate_hz:g} Hz", fontsize=11)
    return fig


def sensing_figure(imp, report: dict):
    """Contact-loop gain margins over the candidate time scales, and the leg's yield to a ground step."""
    from matplotlib.figure import Figure

    tb, sens = report["time_base"], report["sensing"]
    rate = report["discrete"]["rate_hz"]
    rows = tb["candidates"]
    x = [r["time_scale"] for r in rows]
    fig = Figure(figsize=(12, 5), layout="constrained")
    ax_m, ax_s = fig.subplots(1, 2)
    d = sens["read_delay_ticks"]
    for key, style, label in (("linear_no_delay", "k:", "linear, no read delay"),
                              ("linear", "b--", f"linear, {d} tick(s) read delay"),
                              ("quantised", "c-.", "+ current quantum (worst case)"),
                              ("friction", "m--", "+ gearbox friction"),
                              ("gain_margin", "r-o", "whole chain")):
        ax_m.plot(x, [r[key] if r[key] > 0 else math.nan for r in rows], style, label=label, ms=4)
    ax_m.set_xscale("log")
    if any(r["gain_margin"] > 0 for r in rows):  # all 0 when the RK4 map itself is unstable
        ax_m.set_yscale("log")
    ax_m.axhline(tb["min_gain_margin"], color="grey", lw=1, label=f"required {tb['min_gain_margin']:g}")
    if tb["chosen_time_scale"] is not None:
        ax_m.axvline(tb["chosen_time_scale"], color="tab:green", lw=1.2,
                     label=f"chosen time scale {tb['chosen_time_scale']:g}")
    ax_m.set_xlabel("time scale X (virtual s per real s)")
    ax_m.set_ylabel("gain margin of the contact loop")
    ax_m.set_title(f"leg on {sens['operating_point']['contact_stiffness_n_m']:.0f} N/m contact, RK4 @ {rate:g} Hz "
                   "(curves that coincide hide each other)", fontsize=10)
    ax_m.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=8)
    k_e = sens["operating_point"]["contact_stiffness_n_m"]
    shown = sorted({1.0, imp.time_scale, 25.0} | ({tb["chosen_time_scale"]} - {None}))
    k = np.arange(max(40, int(2.0 * rate))) / rate
    for ts in shown:
        cand = ImpedanceModel.from_mbc(imp.m_virtual_kg, imp.b_virtual_n_s_per_m, imp.c_n_per_m, ts)
        closed = ct.feedback(contact_loop(cand, rate, d, k_e), 1)
        with np.errstate(over="ignore", invalid="ignore"):  # an unstable loop overflows: shown as NaN
            y = np.squeeze(ct.step_response(closed, timepts=k).outputs)
        unstable = float(np.max(np.abs(closed.poles()))) >= 1.0
        ax_s.step(k, np.where(np.abs(y) < 3.0, y, np.nan), where="post", lw=0.8 if unstable else 1.5,
                  label=f"time scale {ts:g}" + (" UNSTABLE" if unstable else ""))
    ax_s.axhline(k_e / (imp.c_n_per_m + k_e), color="grey", ls="--", lw=1, label="k_e / (c + k_e)")
    ax_s.set_ylim(-0.5, 2.5)
    ax_s.set_xlabel("time (s)")
    ax_s.set_ylabel("leg yield dz / ground step r")
    ax_s.set_title(f"ground raised by r, force read {d} tick(s) late (linear)", fontsize=10)
    ax_s.grid(True, alpha=0.3)
    ax_s.legend(fontsize=8)
    return fig


def schedule_figure(points: Sequence[SchedulePoint], models: Sequence[ImpedanceModel], load_n: float | None = None,
                    min_margin: float = MIN_GAIN_MARGIN):
    """Gain margin over c (log-log, the minimum marked) and the load-step deflection at every point."""
    from matplotlib.figure import Figure

    load = stance_load_n() if load_n is None else load_n
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax_m, ax_s = fig.subplots(1, 2)
    c = np.array([p.c_n_per_m for p in points])
    ax_m.loglog(c, [p.gain_margin for p in points], "o-", color="k", label="sensing chain")
    ax_m.loglog(c, [p.linear_margin for p in points], "s--", color="0.5", mfc="none", label="linear, read delay")
    ax_m.axhline(min_margin, color="tab:red", lw=1.0, label=f"minimum {min_margin:g}")
    ax_m.set(xlabel="c_virt (N/m)", ylabel="contact-loop gain margin (-)", title="gain margin over the schedule")
    ax_m.set_ylim(bottom=min(min_margin, least_margin(points)) / 1.5)
    ax_m.legend(fontsize=8)
    horizon = max(max(response_horizon_s(m) for m in models) * 0.3, 1.0)
    t = np.linspace(0.0, horizon, 800)
    for p, imp, color in zip(points, models, _colors(len(points)), strict=True):
        y = np.squeeze(ct.step_response(transfer_function(imp) * (-load), timepts=t).outputs)
        ax_s.plot(t, 1e3 * y, color=color, lw=1.0, label=f"{p.c_n_per_m:.4g} N/m")
    ax_s.set(xlabel="time (s)", ylabel="deflection dz (mm)",
             title=f"load step of {load:.3g} N (one stance leg's share)")
    ax_s.legend(fontsize=7, ncol=2)
    return fig


def _colors(n: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.9, n)] if n > 1 else [cmap(0.0)]
