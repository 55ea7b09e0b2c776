"""Two-node thermal model of N servo motors: winding -> housing -> ambient, temperatures in C.

C_w dT_w/dt = P_cu - (T_w - T_h) / Rth_wh,   C_h dT_h/dt = (T_w - T_h) / Rth_wh - (T_h - T_a) / Rth_ha,
with the copper loss P_cu = I^2 R(T_w) and R(T) = R_ref (1 + alpha (T_w - T_ref)). Explicit Euler
(the fastest time constant is seconds, the step a millisecond). Only the winding's copper loss
heats the network (gear friction and electronics: D-027).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from weaver_sandbox.core.dynamixel.identified import AMBIENT_C, ThermalParams


class MotorThermal:
    """Winding and housing temperatures of N motors (arrays (N,), C)."""

    def __init__(self, params: Sequence[ThermalParams], reference_temperature_c: np.ndarray,
                 ambient_c: float = AMBIENT_C) -> None:
        if not np.isfinite(ambient_c):
            raise ValueError(f"ambient_c: must be finite, got {ambient_c}")
        self.ambient_c = float(ambient_c)
        self.rth_wh = np.array([p.rth_winding_housing_k_per_w for p in params])
        self.rth_ha = np.array([p.rth_housing_ambient_k_per_w for p in params])
        self.c_w = np.array([p.winding_capacity_j_per_k for p in params])
        self.c_h = np.array([p.housing_capacity_j_per_k for p in params])
        self.alpha = np.array([p.alpha_per_k for p in params])
        self.max_winding_c = np.array([p.max_winding_c for p in params])
        self.reference_c = np.asarray(reference_temperature_c, dtype=float)
        self.winding_c = np.full(len(params), self.ambient_c)
        self.housing_c = np.full(len(params), self.ambient_c)

    def reset(self) -> None:
        """All motors at ambient temperature."""
        self.winding_c.fill(self.ambient_c)
        self.housing_c.fill(self.ambient_c)

    def resistance_factor(self) -> np.ndarray:
        """R(T_w) / R_ref = 1 + alpha (T_w - T_ref) (dimensionless, (N,))."""
        return 1.0 + self.alpha * (self.winding_c - self.reference_c)

    def step(self, winding_loss_w: np.ndarray, dt_s: float) -> None:
        """Advance both nodes by ``dt_s`` with the copper loss ``winding_loss_w`` (W, (N,))."""
        q_wh = (self.winding_c - self.housing_c) / self.rth_wh
        q_ha = (self.housing_c - self.ambient_c) / self.rth_ha
        self.winding_c += dt_s * (np.asarray(winding_loss_w) - q_wh) / self.c_w
        self.housing_c += dt_s * (q_wh - q_ha) / self.c_h

    def steady_state_c(self, winding_loss_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(winding, housing) steady temperatures for a constant loss, C (resistance held fixed)."""
        p = np.asarray(winding_loss_w, dtype=float)
        housing = self.ambient_c + p * self.rth_ha
        return housing + p * self.rth_wh, housing
