"""Stability of a stiffness schedule: the contact loop at every c_virt an adaptive impedance can reach.

A schedule (e.g. the ``adaptive_impedance`` leg plug-in) moves c between two bounds with omega0 (virtual
clock), D and the time scale held, so m = c / omega0^2 and b scale with c. Each stiffness of a grid
over [c_min, c_max] is analysed frozen (as a fixed impedance: valid while c changes slowly compared
with the loop, D-109): the contact loop's gain margin with the force-sensing chain
(:func:`.contact_loop.sensing_analysis`), the RK4 map's stability and the load-step figures. A
schedule is refused when any point's margin is below :data:`.time_base.MIN_GAIN_MARGIN`.
Stiffness in N/m, deflections in m, times in s, frequencies real-time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from weaver_sandbox.core.analysis.contact_loop import sensing_analysis
from weaver_sandbox.core.analysis.continuous import stance_load_n, step_figures
from weaver_sandbox.core.analysis.discretisation import rk4_spectral_radius
from weaver_sandbox.core.analysis.sensing import SensingChain
from weaver_sandbox.core.analysis.time_base import MIN_GAIN_MARGIN
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.impedance_model import ImpedanceModel

#: Columns of :func:`schedule_csv` / :func:`schedule_markdown`.
COLUMNS = ("c_n_per_m", "gain_margin", "linear_margin", "rk4_radius", "static_deflection_m", "overshoot_pct",
           "settling_time_s", "stable")


@dataclass(frozen=True)
class SchedulePoint:
    """One reachable stiffness, analysed frozen."""

    c_n_per_m: float
    gain_margin: float  #: full sensing chain (read delay, current quantum, gearbox friction)
    linear_margin: float  #: exact reading with the read delay
    rk4_radius: float  #: spectral radius of the RK4 map at the control rate (< 1: stable)
    static_deflection_m: float  #: one stance leg's load / c
    overshoot_pct: float
    settling_time_s: float
    stable: bool  #: RK4 stable and gain margin >= the minimum


def schedule_models(stiffnesses_n_per_m: Sequence[float], omega0_rad_s: float, damping_ratio: float,
                    time_scale: float) -> list[ImpedanceModel]:
    """The impedances of a schedule over c (N/m) with omega0 (virtual clock, rad/s), D and time scale held."""
    return [ImpedanceModel.from_natural(float(c), omega0_rad_s, damping_ratio, time_scale)
            for c in stiffnesses_n_per_m]


def schedule_points(models: Sequence[ImpedanceModel], rate_hz: float, chain: SensingChain | None = None,
                    load_n: float | None = None, min_margin: float = MIN_GAIN_MARGIN) -> list[SchedulePoint]:
    """:class:`SchedulePoint` per reachable impedance (rate in Hz; load in N, default one stance leg's share)."""
    chain = SensingChain() if chain is None else chain
    load = stance_load_n() if load_n is None else load_n
    out = []
    for imp in models:
        c = imp.c_n_per_m
        sens = sensing_analysis(imp, rate_hz, chain, load)
        step = step_figures(imp, load, n_points=4001)
        radius = float(rk4_spectral_radius(imp, rate_hz))
        out.append(SchedulePoint(float(c), sens.gain_margin, sens.linear, radius, step.static_deflection_m,
                                 step.overshoot_pct, step.settling_time_s,
                                 radius < 1.0 and sens.gain_margin >= min_margin))
    return out


def check_schedule(points: Sequence[SchedulePoint], min_margin: float = MIN_GAIN_MARGIN) -> None:
    """Raise :class:`~weaver_sandbox.core.errors.InputError` (one line) naming the least stable reachable
    stiffness if any point is not stable."""
    bad = [p for p in points if not p.stable]
    if not bad:
        return
    worst = min(bad, key=lambda p: (p.rk4_radius < 1.0, p.gain_margin))
    why = ("the RK4 map is unstable" if worst.rk4_radius >= 1.0
           else f"the contact loop's gain margin is {worst.gain_margin:.3g} < {min_margin:g}")
    ok = [p.c_n_per_m for p in points if p.stable]
    hint = f"; stable from {min(ok):.4g} N/m on the grid" if ok else ""
    raise InputError(f"schedule leaves the stable region: at c_virt = {worst.c_n_per_m:.4g} N/m {why}{hint}")


def _cell(p: SchedulePoint, col: str) -> str:
    v = getattr(p, col)
    return str(v) if isinstance(v, bool) else repr(float(v))


def schedule_csv(points: Sequence[SchedulePoint]) -> str:
    """The points as CSV text (SI units)."""
    return "\n".join([",".join(COLUMNS)] + [",".join(_cell(p, c) for c in COLUMNS) for p in points]) + "\n"


def schedule_lines(points: Sequence[SchedulePoint], min_margin: float = MIN_GAIN_MARGIN) -> list[str]:
    """A text table (deflections in mm) and the least margin over the schedule."""
    head = f"{'c_virt N/m':>11}  {'gain margin':>11}  {'linear':>7}  {'RK4 |z|':>7}  {'static mm':>9}  " \
           f"{'overshoot %':>11}  {'settling s':>10}"
    lines = [head]
    for p in points:
        lines.append(f"{p.c_n_per_m:>11.5g}  {p.gain_margin:>11.4g}  {p.linear_margin:>7.4g}  {p.rk4_radius:>7.4f}  "
                     f"{1e3 * p.static_deflection_m:>9.3f}  {p.overshoot_pct:>11.3f}  {p.settling_time_s:>10.4g}")
    least = min(points, key=lambda p: p.gain_margin)
    lines.append(f"least gain margin over the schedule: {least.gain_margin:.4g} at c_virt = {least.c_n_per_m:.5g} N/m "
                 f"(minimum {min_margin:g})")
    return lines


def least_margin(points: Sequence[SchedulePoint]) -> float:
    """Smallest gain margin over the points (nan if none)."""
    return min((p.gain_margin for p in points), default=math.nan)
