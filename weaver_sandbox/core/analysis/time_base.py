"""Choosing the impedance's time base (``time_scale``) by the contact loop's gain margin with the sensing chain.

For each candidate X, the paper's impedance (or the given c, omega0, D) on X virtual seconds per real
second is put on the contact of :mod:`.sensing`; the chosen X is the largest candidate whose margin
(read delay, current quantum and gearbox friction included) is at least :data:`MIN_GAIN_MARGIN`.
The controller's default, :data:`weaver_sandbox.core.impedance_model.DEFAULT_TIME_SCALE`, is this
choice at the defaults (tests/core/analysis/test_analysis.py checks that it still is).
"""

from __future__ import annotations

from dataclasses import dataclass

from weaver_sandbox.core.analysis.contact_loop import SensingResult, sensing_analysis
from weaver_sandbox.core.analysis.continuous import step_figures
from weaver_sandbox.core.analysis.sensing import SensingChain
from weaver_sandbox.core.impedance_model import ImpedanceModel

#: Time stretches compared; 1 is the paper's literal reading, 25 OpenSHC's.
TIME_SCALE_CANDIDATES = (1.0, 2.0, 3.0, 4.0, 5.0, 8.0, 10.0, 15.0, 20.0, 25.0)
#: Required gain margin of the contact loop (a factor 2 on the loop gain, the usual design rule).
MIN_GAIN_MARGIN = 2.0


@dataclass(frozen=True)
class TimeBaseRow:
    """One candidate: its effective omega0 (rad/s), load-step figures (s) and contact-loop margins."""

    time_scale: float
    omega0_effective_rad_s: float
    settling_time_s: float  #: 2 % settling of a load step
    peak_time_s: float
    sensing: SensingResult


def time_base_table(imp: ImpedanceModel, rate_hz: float, chain: SensingChain, load_n: float,
                    candidates=TIME_SCALE_CANDIDATES) -> list[TimeBaseRow]:
    """``imp``'s c, omega0 and D at each candidate time scale: step figures and sensing margins."""
    rows = []
    for x in candidates:
        cand = ImpedanceModel.from_mbc(imp.m_virtual_kg, imp.b_virtual_n_s_per_m, imp.c_n_per_m, x)
        step = step_figures(cand, load_n, n_points=2001)
        rows.append(TimeBaseRow(x, cand.omega0_effective_rad_s, step.settling_time_s, step.peak_time_s,
                                sensing_analysis(cand, rate_hz, chain, load_n)))
    return rows


def choose_time_scale(rows: list[TimeBaseRow], min_margin: float = MIN_GAIN_MARGIN) -> float | None:
    """Largest candidate whose full-chain gain margin is >= min_margin; None if none is."""
    ok = [r.time_scale for r in rows if r.sensing.gain_margin >= min_margin]
    return max(ok) if ok else None
