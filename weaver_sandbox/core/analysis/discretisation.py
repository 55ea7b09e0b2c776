"""One RK4 step (or an exact zero-order hold) of the impedance per control tick, as a discrete LTI map."""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

from weaver_sandbox.core.analysis.continuous import (
    bandwidth_rad_s,
    continuous_poles,
    natural_parameters_from_poles,
    response_horizon_s,
    state_space,
    transfer_function,
)
from weaver_sandbox.core.impedance_model import ImpedanceModel

#: Relative error of omega0 or D above which a discretisation counts as badly distorted (5 %).
DISTORTION_TOL = 0.05


def rk4_polynomial(z) -> np.ndarray:
    """RK4's stability function R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 (z = lambda h)."""
    z = np.asarray(z, dtype=complex)
    return 1.0 + z + z**2 / 2.0 + z**3 / 6.0 + z**4 / 24.0


def rk4_matrices(a: np.ndarray, b: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Gamma) of one RK4 step of x' = A x + B u with u held over dt_s (exact for linear systems)."""
    ha = dt_s * np.asarray(a, dtype=float)
    eye = np.eye(ha.shape[0])
    terms = [eye]
    for j in range(1, 5):
        terms.append(terms[-1] @ ha / j)  # (hA)^j / j!
    phi = sum(terms[1:], start=terms[0])
    # sum_{j=0..3} (hA)^j / (j+1)! = sum_{j=0..3} terms[j] / (j+1)
    gamma = dt_s * sum(terms[j] / (j + 1) for j in range(4)) @ np.asarray(b, dtype=float)
    return phi, gamma


def rk4_discretise(imp: ImpedanceModel, rate_hz: float) -> ct.StateSpace:
    """The RK4 one-step map at rate_hz as a discrete state space (dt = 1 / rate_hz)."""
    cont = state_space(imp)
    dt = 1.0 / rate_hz
    phi, gamma = rk4_matrices(cont.A, cont.B, dt)
    return ct.ss(phi, gamma, cont.C, cont.D, dt, inputs="F_z", outputs="dz")


def zoh_discretise(imp: ImpedanceModel, rate_hz: float) -> ct.StateSpace:
    """Exact zero-order-hold discretisation at rate_hz (python-control c2d 'zoh')."""
    return ct.c2d(state_space(imp), 1.0 / rate_hz, method="zoh")


def equivalent_continuous(z_poles, dt_s: float) -> tuple[float, float] | None:
    """(w0 rad/s, D) of the continuous system whose exact sampling has these poles, or None.

    s = ln(z) / dt (principal branch). None when a pole sits on the negative real axis (a
    sample-to-sample sign flip no continuous second-order system produces).
    """
    z = np.asarray(z_poles, dtype=complex)
    if np.any((np.abs(z.imag) < 1e-12) & (z.real <= 0.0)):
        return None
    s = np.log(z) / dt_s
    if np.real(np.prod(s)) <= 0.0:  # a pole at or right of the origin: no natural frequency
        return None
    return natural_parameters_from_poles(s)


def _relative_errors(imp: ImpedanceModel, eq: tuple[float, float] | None) -> tuple[float, float]:
    """Relative errors of w0 and D (D relative to max(D, 0.1), so D = 0 stays meaningful)."""
    if eq is None:
        return math.inf, math.inf
    w0_err = abs(eq[0] - imp.omega0_effective_rad_s) / imp.omega0_effective_rad_s
    d_err = abs(eq[1] - imp.damping_ratio) / max(imp.damping_ratio, 0.1)
    return w0_err, d_err


def rk4_spectral_radius(imp: ImpedanceModel, rate_hz: float) -> float:
    """Largest |pole| of the RK4 map at rate_hz (stable below 1)."""
    return float(np.max(np.abs(rk4_polynomial(continuous_poles(imp) / rate_hz))))


def _first_bad_step(bad, r_max: float) -> float:
    """Smallest r in (0, r_max] with bad(r) > 0 (scan then bisect); r_max when never bad."""
    grid = np.geomspace(1e-4, r_max, 600)
    values = np.array([bad(r) for r in grid])
    idx = np.flatnonzero(values > 0.0)
    if idx.size == 0:
        return r_max
    if idx[0] == 0:
        return float(grid[0])
    return brentq(bad, grid[idx[0] - 1], grid[idx[0]], xtol=1e-12)


def rk4_stability_limit_hz(imp: ImpedanceModel) -> float:
    """Lowest control rate (Hz) at which one RK4 step per tick is stable: max |R(lambda/rate)| < 1."""
    lam = continuous_poles(imp)
    scale = float(np.max(np.abs(lam)))
    # 1e-12: on the imaginary axis (D = 0) |R| - 1 is -y^6/72, lost in round-off for tiny steps
    h_norm = _first_bad_step(lambda r: float(np.max(np.abs(rk4_polynomial(lam * r / scale)))) - 1.0 - 1e-12, 4.0)
    return scale / h_norm


def rk4_distortion(imp: ImpedanceModel, rate_hz: float) -> tuple[float, float]:
    """Relative errors (w0, D) of the RK4 map's equivalent continuous system at rate_hz."""
    dt = 1.0 / rate_hz
    return _relative_errors(imp, equivalent_continuous(rk4_polynomial(continuous_poles(imp) * dt), dt))


def rk4_distortion_limit_hz(imp: ImpedanceModel, tol: float = DISTORTION_TOL) -> float:
    """Lowest rate (Hz) above which RK4 distorts both w0 and D by less than tol (relative)."""
    scale = float(np.max(np.abs(continuous_poles(imp))))

    def bad(r: float) -> float:
        w_err, d_err = rk4_distortion(imp, scale / r)
        return min(max(w_err, d_err), 10.0) - tol

    return scale / _first_bad_step(bad, 4.0)


def discrete_step_error(imp: ImpedanceModel, sys_d: ct.StateSpace, load_n: float, horizon_s: float) -> float:
    """Max |dz_discrete[k] - dz_continuous(k dt)| over the horizon, relative to the static deflection."""
    n = int(math.ceil(horizon_s / sys_d.dt)) + 1
    t = np.arange(n) * sys_d.dt
    y_d = np.squeeze(ct.step_response(sys_d * (-load_n), timepts=t).outputs)
    y_c = np.squeeze(ct.step_response(transfer_function(imp) * (-load_n), timepts=t).outputs)
    if not np.all(np.isfinite(y_d)):
        return math.inf
    return float(np.max(np.abs(y_d - y_c)) / (load_n / imp.c_n_per_m))


def frequency_error(imp: ImpedanceModel, sys_d: ct.StateSpace, omega_rad_s: float) -> tuple[float, float]:
    """(magnitude error in dB, phase error in deg) of a discrete model vs the continuous one at omega."""
    gc = complex(np.squeeze(ct.frequency_response(transfer_function(imp), [omega_rad_s]).complex))
    gd = complex(np.squeeze(ct.frequency_response(sys_d, [omega_rad_s]).complex))
    mag = 20.0 * math.log10(abs(gd) / abs(gc))
    phase = math.degrees(np.angle(gd / gc))
    return mag, phase


@dataclass(frozen=True)
class DiscreteModel:
    """One discretisation at one rate: poles, equivalent w0/D, errors against the continuous model."""

    method: str
    rate_hz: float
    poles_z: tuple[complex, ...]
    spectral_radius: float
    stable: bool
    equivalent_omega0_rad_s: float | None
    equivalent_damping_ratio: float | None
    omega0_error: float  #: relative
    damping_error: float  #: relative to max(D, 0.1)
    dc_gain_m_per_n: float
    step_error: float  #: max deviation at the ticks / static deflection
    bandwidth_gain_error_db: float
    bandwidth_phase_error_deg: float


def discrete_model(imp: ImpedanceModel, rate_hz: float, method: str, load_n: float) -> DiscreteModel:
    """Evaluate the 'rk4' or 'zoh' discretisation of the impedance at rate_hz."""
    sys_d = rk4_discretise(imp, rate_hz) if method == "rk4" else zoh_discretise(imp, rate_hz)
    z = np.asarray(sys_d.poles())
    radius = float(np.max(np.abs(z)))
    eq = equivalent_continuous(z, sys_d.dt)
    w_err, d_err = _relative_errors(imp, eq)
    stable = radius < 1.0
    bw = bandwidth_rad_s(imp)
    nyquist = math.pi * rate_hz
    mag_err, ph_err = frequency_error(imp, sys_d, bw) if bw < nyquist else (math.nan, math.nan)
    return DiscreteModel(
        method=method,
        rate_hz=rate_hz,
        poles_z=tuple(complex(p) for p in z),
        spectral_radius=radius,
        stable=stable,
        equivalent_omega0_rad_s=None if eq is None else eq[0],
        equivalent_damping_ratio=None if eq is None else eq[1],
        omega0_error=w_err,
        damping_error=d_err,
        dc_gain_m_per_n=float(np.real(ct.dcgain(sys_d))) if stable else math.nan,
        step_error=discrete_step_error(imp, sys_d, load_n, response_horizon_s(imp)) if stable else math.inf,
        bandwidth_gain_error_db=mag_err,
        bandwidth_phase_error_deg=ph_err,
    )


def discretisation_warnings(imp: ImpedanceModel, rk4: DiscreteModel, tol: float = DISTORTION_TOL) -> list[str]:
    """Human-readable flags for an unstable, oscillating or distorted RK4 map and for aliasing."""
    rate = rk4.rate_hz
    lam_dt = float(np.max(np.abs(continuous_poles(imp)))) / rate
    out = []
    if not rk4.stable:
        out.append(
            f"UNSTABLE: RK4 at {rate:g} Hz has |lambda*dt| = {lam_dt:.3g}, outside the RK4 stability region "
            f"(pole radius {rk4.spectral_radius:.3g} > 1); needs >= {rk4_stability_limit_hz(imp):.3g} Hz"
        )
    elif rk4.equivalent_omega0_rad_s is None:
        out.append(f"DISTORTED: RK4 at {rate:g} Hz has a pole on the negative real axis (alternating samples)")
    elif max(rk4.omega0_error, rk4.damping_error) > tol:
        out.append(
            f"DISTORTED: RK4 at {rate:g} Hz shifts omega0 by {100 * rk4.omega0_error:.1f} % and D by "
            f"{100 * rk4.damping_error:.1f} % (> {100 * tol:g} %); needs >= {rk4_distortion_limit_hz(imp, tol):.3g} Hz"
        )
    wd = float(np.max(np.abs(np.imag(continuous_poles(imp)))))
    if wd > math.pi * rate:
        nyq = math.pi * rate
        out.append(f"ALIASING: damped frequency {wd:.3g} rad/s is above the Nyquist frequency {nyq:.3g} rad/s")
    return out
