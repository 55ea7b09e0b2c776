"""Electrical power, energy and the cost of transport of eq. (22) (W, J, dimensionless).

Power is integrated with the trapezoidal rule; an interval belongs to a position bin by the body x at
its midpoint. A CoT with no forward progress is ``inf`` (fig. 12's "towards infinity"); no data ``nan``.
"""

from __future__ import annotations

import numpy as np

from weaver_sandbox.core.metrics.motion import binned_sum, forward_increments_m, interval_dt_s
from weaver_sandbox.core.robot import GRAVITY_M_S2, WEAVER

#: Constant electrical power of the on-board electronics that are not servos (NUC, IMU, USB
#: adapters, DC-DC losses), W, part of the paper's measured P = U I. An estimate from the parts'
#: typical draw (D-035), not a measurement: pass ``electronics_power_w`` to change it.
ELECTRONICS_POWER_W = 12.0

#: Forward speeds below this (m/s) count as no progress: the CoT is ``inf``.
MIN_VELOCITY_MPS = 1e-6


def total_power_w(servo_power_w, electronics_power_w: float = ELECTRONICS_POWER_W) -> np.ndarray:
    """P = P_servos + P_electronics, W: the power the battery supplies (the paper's U I)."""
    return np.asarray(servo_power_w, dtype=float) + float(electronics_power_w)


def interval_energy_j(t_s, power_w) -> np.ndarray:
    """Electrical energy per interval, J, trapezoidal: ``0.5 (P_k + P_{k+1}) dt_k``, shape (N-1,)."""
    p = np.asarray(power_w, dtype=float)
    return 0.5 * (p[:-1] + p[1:]) * interval_dt_s(t_s)


def cost_of_transport(power_w, velocity_mps, mass_kg: float = WEAVER.mass_kg,
                      g_m_s2: float = GRAVITY_M_S2) -> np.ndarray | float:
    """Eq. (22): CoT = U I / (m g v) = P / (m g v), dimensionless, broadcast.

    ``power_w`` in W, ``velocity_mps`` the forward speed in m/s, ``mass_kg`` the robot's mass. A
    speed below :data:`MIN_VELOCITY_MPS` (standing, stuck or walking backwards) gives ``inf``; a
    ``nan`` input stays ``nan``.
    """
    p = np.asarray(power_w, dtype=float)
    v = np.asarray(velocity_mps, dtype=float)
    moving = v >= MIN_VELOCITY_MPS
    with np.errstate(divide="ignore", invalid="ignore"):
        cot = np.where(moving, p / (mass_kg * g_m_s2 * np.where(moving, v, 1.0)), np.inf)
    cot = np.where(np.isnan(p) | np.isnan(v), np.nan, cot)
    return float(cot) if cot.ndim == 0 else cot


def cot_from_energy(energy_j, distance_m, mass_kg: float = WEAVER.mass_kg,
                    g_m_s2: float = GRAVITY_M_S2) -> np.ndarray | float:
    """CoT = E / (m g d), identical to eq. (22) with P = E / T and v = d / T, broadcast.

    ``energy_j`` in J, ``distance_m`` the forward progress in m. ``inf`` where the progress is below
    :data:`MIN_VELOCITY_MPS` x 1 s (no progress), ``nan`` where an input is ``nan`` (no data).
    """
    return cost_of_transport(energy_j, distance_m, mass_kg, g_m_s2)



def cot_along_x(t_s, power_w, pos_m, bin_edges_m, *, mass_kg: float = WEAVER.mass_kg,
                heading_rad: float = 0.0) -> np.ndarray:
    """CoT per position bin of the body's world x0 (fig. 12), shape (n_bins,).

    For each bin: CoT_b = E_b / (m g d_b), E_b the energy of the intervals whose midpoint x lies in
    the bin (J, from ``power_w`` in W, which should already include the electronics), d_b the sum of
    their forward increments along ``heading_rad`` (m). A bin the robot never reached is ``nan``; a
    bin where it spent energy without forward progress (stuck) is ``inf``.
    """
    pos = np.asarray(pos_m, dtype=float)
    x_mid = 0.5 * (pos[:-1, 0] + pos[1:, 0])
    edges = np.asarray(bin_edges_m, dtype=float)
    energy = binned_sum(interval_energy_j(t_s, power_w), x_mid, edges)
    dist = binned_sum(forward_increments_m(pos, heading_rad), x_mid, edges)
    visited = binned_sum(np.ones_like(x_mid), x_mid, edges) > 0
    return np.where(visited, cot_from_energy(energy, dist, mass_kg), np.nan)


def cot_sliding_window(t_s, power_w, pos_m, window_s: float, *, mass_kg: float = WEAVER.mass_kg,
                       heading_rad: float = 0.0) -> np.ndarray:
    """CoT over a time window centred on each tick, shape (N,).

    CoT_k = E / (m g d) over the intervals inside ``[t_k - window_s/2, t_k + window_s/2]`` (clipped at
    the run's ends), E in J from ``power_w`` (W), d the forward displacement along ``heading_rad``.
    ``inf`` where the robot made no progress in the window.
    """
    t = np.asarray(t_s, dtype=float)
    e_cum = np.concatenate([[0.0], np.cumsum(interval_energy_j(t, power_w))])
    d_cum = np.concatenate([[0.0], np.cumsum(forward_increments_m(pos_m, heading_rad))])
    lo = np.searchsorted(t, t - 0.5 * window_s, side="left")
    hi = np.searchsorted(t, t + 0.5 * window_s, side="right") - 1
    return np.asarray(cot_from_energy(e_cum[hi] - e_cum[lo], d_cum[hi] - d_cum[lo], mass_kg))
