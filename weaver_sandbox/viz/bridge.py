"""The bridge plot: deflection sim vs analytic vs lumped model, the errors, per-leg force estimates, the figures."""

from __future__ import annotations

import numpy as np

from weaver_sandbox.core.controllers.impedance import ImpedanceParams
from weaver_sandbox.core.impedance_model import ImpedanceModel
from weaver_sandbox.core.robot import N_LEGS
from weaver_sandbox.studies.bridge.bench import BenchRecord
from weaver_sandbox.studies.bridge.response import analytic_response, force_increments, signals
from weaver_sandbox.studies.bridge.text import text_block

_STYLE = {"commanded": ("tab:red", "sim commanded dz (eq. 21)"),
          "measured": ("tab:blue", "sim measured: FK(q) foot rise toward body"),
          "body": ("tab:grey", "sim body drop (ground truth)")}


def _finish(ax, ylabel: str) -> None:
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")


def _deflection_panel(ax, rec: BenchRecord, imp: ImpedanceModel, report: dict, sig: dict, t_lo: float) -> None:
    su, cv = report["setup"], report["curves"]
    share, static = su["share_per_leg_n"], report["explanation"]["static_deflection_m"]
    k_t = np.asarray(cv["model_t_s"])
    fine = np.linspace(t_lo, su["window_s"], 3000)
    ax.plot(fine, 1e3 * analytic_response(imp, share, fine), "k-", lw=2.2,
            label=f"analytic G(s), step {share:.2f} N per leg")
    ax.plot(k_t, 1e3 * np.asarray(cv["rk4_m"]), "kx", ms=4, label=f"analytic RK4 @ {su['control_rate_hz']:g} Hz")
    for name, (t, y) in sig.items():
        color, label = _STYLE[name]
        ax.plot(t, 1e3 * y, ".-", color=color, ms=4, lw=1.2, label=label)
    ax.plot(k_t + rec.dt_s, 1e3 * np.asarray(cv["full_commanded"]), ":", color="tab:red", lw=2,
            label="lumped model dz (body + rotor inertia + friction + servo springs)")
    ax.plot(k_t, 1e3 * np.asarray(cv["full_body"]), ":", color="tab:blue", lw=2, label="lumped model body drop")
    ax.plot(k_t + rec.dt_s, 1e3 * np.asarray(cv["massless_frictionless_commanded"]), "--", color="tab:orange",
            lw=1, label="lumped model dz without rotor inertia and friction")
    servo = report["explanation"]["servo_compliance"]["predicted_extra_deflection_m"]
    ax.axhline(1e3 * static, color="k", ls="--", lw=0.8, label=f"F/(n c) = {1e3 * static:.2f} mm")
    ax.axhline(1e3 * (static + servo), color="tab:blue", ls="--", lw=0.8,
               label=f"+ F/(n k_servo) = {1e3 * (static + servo):.2f} mm")
    ax.axvline(0.0, color="tab:green", lw=1)
    ax.set_title(f"Load step {su['force_n']:g} N ({su['payload_kg']:.2f} kg payload on the body) at "
                 f"t0 = {su['load_time_s']:.2f} s; impedance c = {imp.c_n_per_m:g} N/m, omega0 = "
                 f"{imp.omega0_virtual_rad_s:g} 1/s x time scale {imp.time_scale:g} = "
                 f"{imp.omega0_effective_rad_s:.3g} rad/s, D = {imp.damping_ratio:g}", fontsize=10)
    _finish(ax, "deflection: leg shortens / body sinks (mm)")


def _error_panel(ax, rec: BenchRecord, imp: ImpedanceModel, report: dict, sig: dict, t_lo: float) -> None:
    sim, cv = report["sim"], report["curves"]
    share = report["setup"]["share_per_leg_n"]
    k_t = np.asarray(cv["model_t_s"])
    for name, (t, y) in sig.items():
        post = t >= t_lo
        rms_mm = 1e3 * sim[name]["rms_error_vs_analytic_m"]
        ax.plot(t[post], 1e3 * (y[post] - analytic_response(imp, share, t[post])), ".-", ms=3, lw=1,
                color=_STYLE[name][0], label=f"{name} - analytic (RMS {rms_mm:.2f} mm)")
    tc, yc = sig["commanded"]
    post = tc >= 0.0
    rms_mm = 1e3 * sim["commanded"]["rms_error_vs_model_m"]
    ax.plot(tc[post], 1e3 * (yc[post] - np.interp(tc[post], k_t + rec.dt_s, cv["full_commanded"])), ":",
            color="tab:red", lw=2, label=f"commanded - lumped model (RMS {rms_mm:.2f} mm)")
    ax.axhline(0.0, color="k", lw=0.8)
    _finish(ax, "sim - prediction (mm)")


def _force_panel(ax, rec: BenchRecord, report: dict, t_lo: float) -> None:
    share = report["setup"]["share_per_leg_n"]
    t, f_est, f_true = force_increments(rec)
    keep = t >= t_lo
    for leg in range(N_LEGS):
        ax.plot(t[keep], f_est[keep, leg], "-", color="tab:red", lw=0.6, alpha=0.5,
                label="per-leg F_z2 estimate from currents (eq. 3, low-passed)" if leg == 0 else None)
    ax.plot(t[keep], f_est[keep].mean(axis=1), "-", color="tab:red", lw=2, label="estimate, mean of legs")
    ax.plot(t[keep], f_true[keep].mean(axis=1), "-", color="tab:green", lw=1.5,
            label="true contact normal force, mean of legs")
    ax.axhline(share, color="k", ls="--", lw=0.8, label=f"F / n = {share:.2f} N")
    bd = report["explanation"]["body_dynamics"]
    margin = bd["friction_band_per_leg_n"] - bd["friction_engaged_per_leg_n"]
    ax.axhline(margin, color="tab:purple", ls=":", lw=1.2,
               label=f"gearbox friction margin {margin:.2f} N per leg (a smaller step is held)")
    ax.set_xlim(t_lo, report["setup"]["window_s"])
    ax.set_xlabel("time after the load step (s)")
    _finish(ax, "force increment (N)")


def bridge_figure(rec: BenchRecord, params: ImpedanceParams, report: dict):
    """Deflection sim vs analytic vs lumped model; errors; per-leg force estimates; the figures as text."""
    from matplotlib.figure import Figure

    imp = params.model()
    sig = signals(rec)
    t_lo = -min(0.2, 0.1 * report["setup"]["window_s"])
    fig = Figure(figsize=(15, 10), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=[2.3, 1.0], height_ratios=[2.2, 1.0, 1.2])
    ax = fig.add_subplot(grid[0, 0])
    ax_e = fig.add_subplot(grid[1, 0], sharex=ax)
    ax_f = fig.add_subplot(grid[2, 0], sharex=ax)
    ax_t = fig.add_subplot(grid[:, 1])
    _deflection_panel(ax, rec, imp, report, sig, t_lo)
    _error_panel(ax_e, rec, imp, report, sig, t_lo)
    _force_panel(ax_f, rec, report, t_lo)
    ax_t.axis("off")
    ax_t.text(0.0, 1.0, "\n".join(text_block(report)), va="top", ha="left", family="monospace", fontsize=7.6,
              transform=ax_t.transAxes)
    return fig
