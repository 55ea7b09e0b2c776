"""Gearbox friction of N servos: bam's load-dependent friction budget with a presliding state.

The budget tau_fm (:class:`~weaver_sandbox.core.dynamixel.identified.FrictionParams`) is the largest
friction torque the gearbox can exert; it rises with the motor and the external torque and, at
low speed, by the Stribeck factor. How it is applied (a presliding spring that sticks below the
budget and slides at it, instead of bam's stopping-torque clip that needs the joint inertia):
D-026 (docs/design/servo-model.md). Output-shaft torques in Nm, speeds in rad/s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from weaver_sandbox.core.dynamixel.identified import FrictionParams

#: Presliding stiffness of the friction contact, Nm/rad (numerical; see D-026).
PRESLIDING_STIFFNESS_NM_PER_RAD = 1000.0
#: Damping ratio of the presliding spring against the armature alone.
PRESLIDING_DAMPING_RATIO = 1.0
#: Floor of the budget, Nm (keeps the relaxation rate finite).
_MIN_BUDGET_NM = 1e-9


def _scratch(shape: tuple) -> tuple:
    """Work arrays of :meth:`FrictionBudget.budget_into`: 5 float and 3 bool arrays of ``shape``."""
    return tuple(np.zeros(shape) for _ in range(5)), tuple(np.zeros(shape, dtype=bool) for _ in range(3))


class FrictionBudget:
    """Vectorised bam m5/m6 friction budget for N servos (parameters stacked per servo).

    :meth:`budget_into` computes it in preallocated (N,) buffers (the servo bank calls it every physics
    step); :meth:`budget_nm` returns a new array.
    """

    def __init__(self, params: Sequence[FrictionParams]) -> None:
        def col(name: str) -> np.ndarray:
            return np.array([getattr(p, name) for p in params], dtype=float)

        self.base, self.stribeck = col("base_nm"), col("stribeck_nm")
        self.k_m, self.k_e = col("load_motor"), col("load_external")
        self.k_ms, self.k_es = col("load_motor_stribeck"), col("load_external_stribeck")
        self.k_mq, self.k_eq = col("quad_motor_per_nm"), col("quad_external_per_nm")
        self.speed, self.alpha = col("stribeck_speed_rad_s"), col("stribeck_exponent")
        self.viscous = col("viscous_nm_s_per_rad")
        self._scratch = _scratch(self.base.shape)


    def stribeck_factor(self, qdot_rad_s: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """exp(-|qdot / qdot_s|^alpha): 1 at rest, -> 0 when sliding fast (into ``out`` if given)."""
        s = np.divide(qdot_rad_s, self.speed, out)
        np.abs(s, s)
        np.power(s, self.alpha, s)
        np.negative(s, s)
        return np.exp(s, s)

    def budget_nm(self, tau_motor_nm: np.ndarray, tau_external_nm: np.ndarray,
                  qdot_rad_s: np.ndarray) -> np.ndarray:
        """Largest friction torque (>= 0), Nm, for motor torque, external torque and speed (new array).

        Torques are those acting on the joint (tau_m + tau_e + tau_f = J qddot); a static load
        held by the motor has tau_e = -tau_m.
        """
        tm, te, qd = (np.asarray(x, dtype=float) for x in (tau_motor_nm, tau_external_nm, qdot_rad_s))
        shape = np.broadcast_shapes(tm.shape, te.shape, qd.shape, self.base.shape)
        return self.budget_into(tm, te, qd, np.zeros(shape), _scratch(shape))

    def budget_into(self, tm: np.ndarray, te: np.ndarray, qdot_rad_s: np.ndarray, out: np.ndarray,
                    scratch: tuple | None = None) -> np.ndarray:
        """:meth:`budget_nm` of float arrays (N,), written into ``out`` (N,); returns ``out``."""
        (abs_m, abs_e, quad, work, s), (opposed, m_larger, e_larger) = scratch or self._scratch
        np.abs(tm, abs_m)
        np.abs(te, abs_e)
        np.not_equal(np.sign(tm, work), np.sign(te, quad), opposed)
        # where the loads oppose: k_eq te^2 where |tm| > |te|, k_mq tm^2 where |te| > |tm|, else 0
        np.logical_and(np.greater(abs_m, abs_e, m_larger), opposed, m_larger)
        np.logical_and(np.greater(abs_e, abs_m, e_larger), opposed, e_larger)
        quad.fill(0.0)
        np.multiply(self.k_eq, te, work)
        work *= te
        np.copyto(quad, work, where=m_larger)
        np.multiply(self.k_mq, tm, work)
        work *= tm
        np.copyto(quad, work, where=e_larger)
        # static = stribeck + |k_ms tm - k_es te| + quad, in that order
        np.subtract(np.multiply(self.k_ms, tm, abs_m), np.multiply(self.k_es, te, abs_e), work)
        np.abs(work, work)
        np.add(self.stribeck, work, work)
        static = np.add(work, quad, quad)
        np.multiply(self.stribeck_factor(qdot_rad_s, s), static, static)
        # sliding = base + |k_m tm - k_e te|
        np.subtract(np.multiply(self.k_m, tm, abs_m), np.multiply(self.k_e, te, abs_e), out)
        np.abs(out, out)
        np.add(self.base, out, out)
        return np.add(out, static, out)


class PreslidingFriction:
    """Friction state z (presliding deflection, rad) of N gearboxes; LuGre-type, exact per step.

    dz/dt = qdot - sigma0 |qdot| z / tau_fm, friction = -(sigma0 z + sigma1 dz/dt): a spring of
    stiffness sigma0 that holds any load below the budget and slides at the budget. The update is
    the exact solution for constant qdot over the step (stable for any step). ``z_rad`` is updated
    in place.
    """

    def __init__(self, armature_kg_m2: np.ndarray, stiffness_nm_per_rad: float = PRESLIDING_STIFFNESS_NM_PER_RAD,
                 damping_ratio: float = PRESLIDING_DAMPING_RATIO) -> None:
        armature = np.asarray(armature_kg_m2, dtype=float)
        self.stiffness_nm_per_rad = float(stiffness_nm_per_rad)
        self.damping_nm_s_per_rad = 2.0 * damping_ratio * np.sqrt(self.stiffness_nm_per_rad * armature)
        self.z_rad = np.zeros(armature.shape)
        self._budget, self._z_max, self._low = (np.zeros(armature.shape) for _ in range(3))
        self._z_old, self._decay, self._z_inf = (np.zeros(armature.shape) for _ in range(3))
        self._k = np.full(armature.shape, self.stiffness_nm_per_rad)
        self._min_budget = np.full(armature.shape, _MIN_BUDGET_NM)
        self._per_dt: tuple = (None,)  # (dt, -dt as array, damping / dt) of the last step

    def reset(self) -> None:
        self.z_rad.fill(0.0)

    def torque_nm(self, qdot_rad_s: np.ndarray, budget_nm: np.ndarray, dt_s: float,
                  out: np.ndarray | None = None) -> np.ndarray:
        """Advance z by ``dt_s`` and return the friction torque (opposing motion), Nm (into ``out``
        if given, else a new array)."""
        if self._per_dt[0] != dt_s:  # scalars as arrays: array-array ufuncs are the fastest calls
            self._per_dt = (dt_s, np.full(self.z_rad.shape, -dt_s), self.damping_nm_s_per_rad / dt_s)
        _, minus_dt, damping_per_dt = self._per_dt
        budget = np.maximum(budget_nm, self._min_budget, out=self._budget)
        z_max = np.divide(budget, self._k, out=self._z_max)
        low = np.negative(z_max, out=self._low)
        # a budget that fell releases the excess: clip(z, -z_max, z_max) as max/min, identical for bounds
        # that are not zero (z_max >= 1e-9 Nm / sigma0) and faster than the clip ufunc
        z_old = np.minimum(np.maximum(self.z_rad, low, out=self._z_old), z_max, out=self._z_old)
        decay = np.abs(qdot_rad_s, out=self._decay)
        decay *= minus_dt
        decay /= z_max
        np.exp(decay, out=decay)
        z_inf = np.copysign(z_max, qdot_rad_s, out=self._z_inf)
        z = np.subtract(z_old, z_inf, out=self.z_rad)
        z *= decay
        np.add(z_inf, z, out=z)
        friction = np.subtract(z, z_old, out=out)
        friction *= damping_per_dt
        np.multiply(self._k, z, out=z_old)  # z_old is no longer needed
        np.add(z_old, friction, out=friction)
        np.maximum(friction, np.negative(budget, out=low), out=friction)  # clip to +-budget (>= 1e-9 Nm)
        np.minimum(friction, budget, out=friction)
        return np.negative(friction, out=friction)
