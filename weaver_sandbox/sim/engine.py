"""Bullet's solver and contact parameters for one world, and the named profiles that set them.

:class:`EngineSettings` holds what ``setPhysicsEngineParameter`` exposes that changes results besides the
time step: the solver's iteration count and the error-reduction / constraint-force-mixing factors.
Its defaults are the values PyBullet's physics server starts with (bullet3
``PhysicsServerCommandProcessor::createEmptyDynamicsWorld`` and ``btContactSolverInfo``: 50 iterations,
``erp`` 0.2, ``contactERP`` 0.08, ``frictionERP`` 0.2, ``globalCFM`` 0), so applying the defaults leaves
every run bit-identical to one that never set them. :func:`configure_engine` is called once per world,
before the first step.

:data:`PROFILES` names presets of physics rate + these settings (``reference`` = the defaults at
1140 Hz; ``fast`` chosen by ``weaver converge``, evidence in D-103). No PyBullet
import here: the client is passed in.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from weaver_sandbox.core import paper


@dataclass(frozen=True)
class EngineSettings:
    """Bullet solver parameters (dimensionless).

    ``solver_iterations``: sequential-impulse iterations per step (``numSolverIterations``);
    ``erp``: error reduction of joint and non-contact constraints per step (``erp``);
    ``contact_erp``: of contact penetration (``contactERP``);
    ``friction_erp``: of friction anchors (``frictionERP``);
    ``global_cfm``: constraint force mixing, a softening added to every constraint (``globalCFM``).
    """

    solver_iterations: int = 50
    erp: float = 0.2
    contact_erp: float = 0.08
    friction_erp: float = 0.2
    global_cfm: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: Physics steps per control tick of the reference profile, and its physics rate (those steps at the bus rate).
REFERENCE_SUBSTEPS = 30
REFERENCE_PHYSICS_RATE_HZ = REFERENCE_SUBSTEPS * paper.SERVO_BUS_RATE_HZ
#: Physics steps per control tick of the ``fast`` profile.
FAST_SUBSTEPS = 6
#: A world's default control period (the servo bus's, table III) and physics step (the reference profile's).
DEFAULT_CONTROL_DT_S = 1.0 / paper.SERVO_BUS_RATE_HZ
DEFAULT_PHYSICS_DT_S = DEFAULT_CONTROL_DT_S / REFERENCE_SUBSTEPS
_RATIO_RTOL = 1e-9


def substeps_for(control_dt_s: float, physics_dt_s: float) -> int:
    """The integer n with control_dt_s = n * physics_dt_s; ValueError if there is none."""
    for name, value in (("control_dt_s", control_dt_s), ("physics_dt_s", physics_dt_s)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value}")
    n = round(control_dt_s / physics_dt_s)
    if n < 1 or abs(n * physics_dt_s - control_dt_s) > _RATIO_RTOL * control_dt_s:
        raise ValueError(f"control period {control_dt_s} s is not an integer multiple of the physics step "
                         f"{physics_dt_s} s (ratio {control_dt_s / physics_dt_s:.6f})")
    return n

#: PyBullet's own start-up values (see the module docstring).
BULLET_DEFAULTS = EngineSettings()

#: Named presets of ``sim`` keys: physics rate (Hz) and the :class:`EngineSettings` fields.
#: ``fast``: 228 Hz (6 physics steps per 38 Hz control tick) with Bullet's solver defaults: the only
#: rate of the convergence study that runs ~3x faster (fewer solver iterations save nothing: the solver
#: already stops early). Flat and slope walking CoT / velocity stay within 2.4 %; the static incline
#: verdicts (position at 45 and 50 deg) and the testbed do not (the stick-slip foot model's speed band
#: sees the larger per-step contact speeds): D-103 (docs/design/performance.md).
PROFILES: dict[str, dict[str, Any]] = {
    "reference": {"physics_rate_hz": REFERENCE_PHYSICS_RATE_HZ, **BULLET_DEFAULTS.as_dict()},
    "fast": {"physics_rate_hz": FAST_SUBSTEPS * paper.SERVO_BUS_RATE_HZ, **BULLET_DEFAULTS.as_dict()},
}


def configure_engine(client: Any, settings: EngineSettings | None = None) -> EngineSettings:
    """Set ``settings`` (default :data:`BULLET_DEFAULTS`) on a connected ``BulletClient``; returns them."""
    s = settings if settings is not None else BULLET_DEFAULTS
    client.setPhysicsEngineParameter(numSolverIterations=int(s.solver_iterations), erp=float(s.erp),
                                     contactERP=float(s.contact_erp), frictionERP=float(s.friction_erp),
                                     globalCFM=float(s.global_cfm))
    return s
