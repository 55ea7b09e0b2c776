"""Stability of explicit integration for a :class:`~weaver_sandbox.sim.servo_model.ServoBank`.

Linearised about a sticking joint: J qddot = -K q - c qdot, K the position loop plus the presliding
stiffness, c back-EMF + viscous + presliding damping + D term. Semi-implicit Euler (what PyBullet
does) is stable iff K dt^2 + 2 c dt < 4 J, J including the armature (D-030).
"""

from __future__ import annotations

import numpy as np

from weaver_sandbox.sim.servo_model import PWM_FULL_SCALE, ServoBank
from weaver_sandbox.sim.servo_validate import per_servo


def damping_nm_s_per_rad(bank: ServoBank) -> np.ndarray:
    """Small-signal damping at rest (N,): back-EMF + viscous + presliding + D term, Nm s/rad."""
    emf = bank.kt_nm_per_a ** 2 / bank.resistance_ref_ohm
    per_duty = bank.kt_nm_per_a * bank.supply_voltage_v / bank.resistance_ref_ohm
    d_term = bank.gains_d_pwm_per_rad_s / PWM_FULL_SCALE * per_duty
    return emf + bank.friction_budget.viscous + bank.friction.damping_nm_s_per_rad + d_term


def max_stable_dt_s(bank: ServoBank, link_inertia_kg_m2: float | np.ndarray) -> np.ndarray:
    """Largest stable semi-implicit Euler step (N,), s, for each joint sticking at rest.

    ``link_inertia_kg_m2``: inertia about the joint axis of what the joint moves, WITHOUT the
    armature (scalar or (N,)); the armature is added here.
    """
    j_link = per_servo(link_inertia_kg_m2, bank.n, "link_inertia_kg_m2")
    if np.any(j_link < 0.0):
        raise ValueError("link_inertia_kg_m2: must be >= 0")
    j = j_link + bank.armature_kg_m2
    k = bank.stiffness_nm_per_rad + bank.friction.stiffness_nm_per_rad
    c = damping_nm_s_per_rad(bank)
    return (np.sqrt(c * c + 4.0 * k * j) - c) / k
