"""The leg on a contact spring k_e (N/m) with the force estimate delayed by whole control ticks."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import control as ct
import numpy as np
from scipy.optimize import brentq

from weaver_sandbox.core.analysis.continuous import transfer_function
from weaver_sandbox.core.analysis.discretisation import rk4_discretise
from weaver_sandbox.core.analysis.sensing import (
    OperatingPoint,
    SensingChain,
    amplitude_grid,
    describing_function,
    df_gain_margin,
    operating_point,
)
from weaver_sandbox.core.impedance_model import ImpedanceModel

#: ASSUMPTION: stiffness of the contact (ground + foot + servo compliance in series), N/m, for the
#: delay loop; about 10 c. Only the stability margins depend on it; the limit is reported as well.
DEFAULT_GROUND_STIFFNESS_N_M = 10_000.0


def delay_tf(ticks: int, dt_s: float) -> ct.TransferFunction:
    """z^-ticks as a discrete transfer function with sample time dt_s."""
    return ct.tf([1.0], [1.0] + [0.0] * ticks, dt_s)


def contact_loop(imp: ImpedanceModel, rate_hz: float, delay_ticks: int, ground_stiffness_n_m: float = 1.0):
    """Discrete loop gain L(z) = k_e z^-d (-G_rk4(z)) of the leg on a contact spring k_e (N/m).

    Unity negative feedback of L gives dz / r, the leg's yield to a ground step r (m).
    """
    g = ct.ss2tf(rk4_discretise(imp, rate_hz))
    return delay_tf(delay_ticks, 1.0 / rate_hz) * g * (-ground_stiffness_n_m)


def continuous_contact_loop(imp: ImpedanceModel, delay_s: float, ground_stiffness_n_m: float = 1.0, order: int = 6):
    """Continuous L(s) = k_e e^{-s delay} / (m s^2 + b s + c), the delay as a Pade approximant."""
    g = transfer_function(imp) * (-ground_stiffness_n_m)
    if delay_s <= 0.0:
        return g
    num, den = ct.pade(delay_s, order)
    return g * ct.tf(num, den)


def _loop_value(loop, omega_rad_s: float) -> complex:
    """L(j w) for a continuous loop, L(e^{j w dt}) for a discrete one."""
    x = np.exp(1j * omega_rad_s * loop.dt) if loop.isdtime() else 1j * omega_rad_s
    return complex(np.squeeze(loop(x)))


def max_ground_stiffness_n_m(loop_unit_stiffness, omega_max_rad_s: float = 1e4) -> float:
    """Largest contact stiffness (N/m) for which unity feedback of k_e L_1 is stable: the gain margin.

    Found on the Nyquist plot of the open loop (stable for a stable RK4 map): k_max = 1 / max(-L_1(w))
    over the frequencies where L_1 crosses the negative real axis. 0 when the open loop is unstable,
    inf when it never crosses.
    """
    loop = loop_unit_stiffness
    if loop.isdtime():
        if np.max(np.abs(loop.poles())) >= 1.0:
            return 0.0
        omega_max_rad_s = math.pi / loop.dt
    w = np.geomspace(1e-3, omega_max_rad_s, 20000)
    with warnings.catch_warnings():  # D = 0: a grid point or a root may fall on a pole (inf there)
        warnings.simplefilter("ignore", RuntimeWarning)
        resp = np.squeeze(ct.frequency_response(loop, w).complex)
        idx = np.flatnonzero(np.sign(resp.imag[:-1]) != np.sign(resp.imag[1:]))
        worst = 0.0
        for i in idx:
            w_pc = brentq(lambda x: _loop_value(loop, x).imag, w[i], w[i + 1], xtol=1e-12)
            worst = max(worst, -_loop_value(loop, w_pc).real)
    if loop.isdtime():  # the Nyquist frequency itself may sit on the negative real axis
        worst = max(worst, -_loop_value(loop, math.pi / loop.dt).real)
    return math.inf if worst <= 0.0 else 1.0 / worst


@dataclass(frozen=True)
class DelayResult:
    """The contact loop with a force estimate delayed by d ticks (RK4 at the rate)."""

    delay_ticks: int  #: estimation delay on top of the one tick of integrate-then-command
    delay_s: float
    max_ground_stiffness_n_m: float  #: discrete loop, RK4 impedance
    continuous_max_ground_stiffness_n_m: float  #: continuous impedance, Pade delay (d + 1/2) dt
    ground_stiffness_n_m: float
    gain_margin: float  #: max_ground_stiffness / ground_stiffness (> 1: stable)
    stable: bool
    closed_loop_radius: float
    closed_loop_damping_ratio: float  #: of the least damped closed-loop pole (equivalent continuous)
    static_yield: float  #: dz / r in steady state, k_e / (c + k_e)


def delay_analysis(imp: ImpedanceModel, rate_hz: float, delay_ticks: int, ground_stiffness_n_m: float) -> DelayResult:
    """Stability of the contact loop with delay_ticks of force-estimation delay.

    The continuous estimate models the sampled loop as the continuous impedance with a pure delay
    of d ticks plus half a tick (the hold); it agrees with the discrete one while |lambda dt| is small.
    """
    dt = 1.0 / rate_hz
    unit = contact_loop(imp, rate_hz, delay_ticks)
    cl_poles = np.asarray(ct.feedback(unit * ground_stiffness_n_m, 1).poles()).astype(complex)
    with np.errstate(divide="ignore", invalid="ignore"):  # a pole at z = 0 (a dead-beat mode): log 0 = -inf
        s_eq = np.log(cl_poles) / dt
        zeta = -np.real(s_eq) / np.maximum(np.abs(s_eq), 1e-300)
    radius = float(np.max(np.abs(cl_poles)))
    k_max = max_ground_stiffness_n_m(unit)
    return DelayResult(
        delay_ticks=delay_ticks,
        delay_s=delay_ticks * dt,
        max_ground_stiffness_n_m=k_max,
        continuous_max_ground_stiffness_n_m=max_ground_stiffness_n_m(
            continuous_contact_loop(imp, (delay_ticks + 0.5) * dt)
        ),
        ground_stiffness_n_m=ground_stiffness_n_m,
        gain_margin=k_max / ground_stiffness_n_m,
        stable=radius < 1.0,
        closed_loop_radius=radius,
        closed_loop_damping_ratio=float(np.min(zeta)),
        static_yield=ground_stiffness_n_m / (imp.c_n_per_m + ground_stiffness_n_m),
    )


@dataclass(frozen=True)
class SensingResult:
    """Gain margins (dimensionless, > 1: no oscillation predicted) of the contact loop with the sensing chain.

    All at the chain's contact stiffness (servo spring in series with the ground); ``linear_*`` treat
    the reading as exact, ``*_quantised`` adds the current quantum, ``*_friction`` the gearbox friction,
    ``gain_margin`` all of it (describing functions, :mod:`.sensing`).
    """

    read_delay_ticks: int
    operating_point: OperatingPoint
    linear_no_delay: float  #: the estimate used in the same tick it was sampled
    linear: float  #: with the read delay
    quantised: float
    friction: float
    gain_margin: float  #: read delay + quantum + friction
    worst_amplitude_m: float  #: retraction amplitude of the predicted least-margin oscillation


def _unit_response(imp: ImpedanceModel, rate_hz: float, delay_ticks: int, n: int = 2500) -> np.ndarray:
    """L_1(e^{j w dt}) (1/(N/m)) of :func:`contact_loop` from near 0 up to the Nyquist frequency."""
    w = np.geomspace(1e-3, math.pi * rate_hz, n)
    return np.squeeze(ct.frequency_response(contact_loop(imp, rate_hz, delay_ticks), w).complex)


def sensing_analysis(imp: ImpedanceModel, rate_hz: float, chain: SensingChain, load_n: float) -> SensingResult:
    """Margins of the leg on the contact with the chain of :class:`SensingChain` at one stance leg's load
    (all 0 when the RK4 map itself is unstable at rate_hz)."""
    op = operating_point(chain, load_n)
    if np.max(np.abs(rk4_discretise(imp, rate_hz).poles())) >= 1.0:
        return SensingResult(chain.read_delay_ticks, op, 0.0, 0.0, 0.0, 0.0, 0.0, math.nan)
    k = np.array([op.contact_stiffness_n_m])
    amps = amplitude_grid(op)
    resp = _unit_response(imp, rate_hz, chain.read_delay_ticks)

    def margin(point: OperatingPoint) -> tuple[float, int]:
        return df_gain_margin(resp, describing_function(point, chain, amps))

    full, worst = margin(op)
    return SensingResult(
        read_delay_ticks=chain.read_delay_ticks,
        operating_point=op,
        linear_no_delay=df_gain_margin(_unit_response(imp, rate_hz, 0), k)[0],
        linear=df_gain_margin(resp, k)[0],
        quantised=margin(replace(op, friction_band_n=0.0))[0],
        friction=margin(replace(op, force_quantum_n=0.0))[0],
        gain_margin=full,
        worst_amplitude_m=float(amps[worst]),
    )
