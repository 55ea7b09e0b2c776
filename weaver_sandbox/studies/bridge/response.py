"""The bench's signals (deflections in m after the step, along the body's z), the analytic prediction
and the figures of a sampled step response (times in s)."""

from __future__ import annotations

import math

import control as ct
import numpy as np

from weaver_sandbox.core.analysis.discretisation import rk4_discretise
from weaver_sandbox.core.analysis.second_order import second_order_step
from weaver_sandbox.core.impedance_model import ImpedanceModel
from weaver_sandbox.core.robot import N_LEGS
from weaver_sandbox.studies.bridge.bench import PRE_WINDOW_S, BenchRecord

#: Band of the settling times compared here (fraction of the final value); 5 % so that encoder and
#: current quantisation (about 0.2 mm and 0.1 N per leg) do not decide the simulated figures.
DEFAULT_TOL = 0.05
#: Fraction of the post-step window at its end taken as the steady state.
STEADY_FRACTION = 0.3
#: The bench's signals: the impedance's dz, FK of the measured joints, the ground-truth body drop.
SIGNALS = ("commanded", "measured", "body")


def _pre(rec: BenchRecord) -> np.ndarray:
    return (rec.t_s < rec.load_time_s) & (rec.t_s >= rec.load_time_s - PRE_WINDOW_S - 1e-9)


def signals(rec: BenchRecord) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """name -> (time after the step in s, deflection in m), see the module docstring."""
    pre = _pre(rec)
    t = rec.t_s - rec.load_time_s
    dz = rec.dz_m.mean(axis=1)
    fk = rec.foot_z_fk_m.mean(axis=1)
    return {
        "commanded": (t + rec.dt_s, dz - dz[pre].mean()),
        "measured": (t, fk - fk[pre].mean()),
        "body": (t, -(rec.body_z_m - rec.body_z_m[pre].mean())),
    }


def force_increments(rec: BenchRecord) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time after the step, per-leg estimated F_z2 increment (N, 6), per-leg true normal force increment)."""
    pre = _pre(rec)
    return (rec.t_s - rec.load_time_s, rec.force_est_n - rec.force_est_n[pre].mean(axis=0),
            rec.normal_force_n - rec.normal_force_n[pre].mean(axis=0))


def analytic_response(imp: ImpedanceModel, load_n: float, t_s) -> np.ndarray:
    """dz (m) of the analysis' G(s) after a load step F_z = -load_n at t = 0 (0 before): the closed-form
    second-order step response, which tests/core/analysis/test_analysis.py checks against python-control's."""
    t = np.asarray(t_s, dtype=float)
    y = load_n / imp.c_n_per_m * second_order_step(np.maximum(t, 0.0), imp.omega0_effective_rad_s, imp.damping_ratio)
    return np.where(t >= 0.0, y, 0.0)


def rk4_response(imp: ImpedanceModel, load_n: float, rate_hz: float, n_ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(k dt, dz) of the RK4 map at the control rate after the load step (analysis.rk4_discretise)."""
    k = np.arange(n_ticks) / rate_hz
    y = np.squeeze(ct.step_response(rk4_discretise(imp, rate_hz) * (-load_n), timepts=k).outputs)
    return k, y


def _crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time y rises through level (linear interpolation); nan if never."""
    idx = np.flatnonzero(y >= level)
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1]))


def response_figures(t: np.ndarray, y: np.ndarray, tol: float = DEFAULT_TOL, final: float | None = None) -> dict:
    """Steady state (mean of the last 30 %, unless ``final`` given), overshoot, peak, 10-90 % rise and settling
    (band tol of the final value) of a sampled step response y(t), t >= 0."""
    keep = t >= 0.0
    t, y = t[keep], y[keep]
    if final is None:
        final = float(y[t >= t[-1] * (1.0 - STEADY_FRACTION)].mean())
    i_peak = int(np.argmax(y))
    outside = np.flatnonzero(np.abs(y - final) > tol * abs(final))
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == len(t) - 1:
        settle = math.inf
    else:
        settle = float(t[outside[-1] + 1])
    return {
        "steady_m": final,
        "peak_m": float(y[i_peak]),
        "overshoot_pct": 100.0 * max(0.0, float(y[i_peak]) - final) / abs(final),
        "peak_time_s": float(t[i_peak]),
        "rise_time_s": _crossing(t, y, 0.9 * final) - _crossing(t, y, 0.1 * final),
        "settling_time_s": settle,
    }


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def _time_to(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First t >= 0 at which y reaches level (nan if never)."""
    keep = t >= 0.0
    return _crossing(t[keep], y[keep], level)


def series_columns(rec: BenchRecord) -> dict[str, np.ndarray]:
    """The bench's time series as named columns (one row per control tick) for a CSV."""
    sig = signals(rec)
    t, f_est, f_true = force_increments(rec)
    cols = {"t_s": rec.t_s, "t_after_step_s": t, "commanded_t_after_step_s": sig["commanded"][0],
            "commanded_dz_m": sig["commanded"][1],
            "measured_fk_m": sig["measured"][1], "body_drop_m": sig["body"][1], "body_tilt_rad": rec.body_tilt_rad}
    for leg in range(N_LEGS):
        cols[f"dz_l{leg + 1}_m"] = rec.dz_m[:, leg]
        cols[f"force_est_increment_l{leg + 1}_n"] = f_est[:, leg]
        cols[f"normal_force_increment_l{leg + 1}_n"] = f_true[:, leg]
    return cols
