"""Static and sliding friction of the feet, expressed in Bullet's one-coefficient Coulomb contact.

Bullet knows one lateral friction coefficient per body (link) and multiplies the two bodies' values
for a contact. A foot therefore cannot have static and kinetic coefficients at once, but its link's
coefficient can be switched between them: :class:`StickSlipFriction` keeps a per-foot state,
*sticking* or *sliding*, from the tangential speed of the foot's contact point relative to the body
it touches, with a hysteresis band (:class:`SlipHysteresis`), and sets the foot link's coefficient to
the pair's ``mu_static`` while it sticks and ``mu_kinetic`` while it slides. The terrain body keeps
its scenario coefficient (``terrain.friction``, default 1.0), so the engine's effective coefficient is
``pair value x terrain.friction``: the table's pair value on default terrain.

The world evaluates the switch after every physics step (:meth:`weaver_sandbox.sim.world.SimRobot.step`),
so a foot that starts sliding at ``mu_static`` gets ``mu_kinetic`` one physics step (about 1 ms)
later. Limits (one coefficient per body, that delay, no anisotropy, no velocity dependence):
D-033 (docs/design/contact.md).

:class:`FixedFriction` is the previous model (one coefficient, never switched) for comparisons.
Both satisfy the :class:`FootFriction` protocol; the world only calls ``reset`` and ``update``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from weaver_sandbox.core.robot import N_LEGS
from weaver_sandbox.sim.materials import DEFAULT_SURFACE, FrictionPair, friction_pair, surface_for_segment


@dataclass(frozen=True)
class SlipHysteresis:
    """Tangential contact speeds (m/s) at which a foot changes state: sticking -> sliding above
    ``slide_above_mps``, sliding -> sticking below ``stick_below_mps`` (a band, so that solver noise
    around one threshold does not toggle the coefficient every step)."""

    slide_above_mps: float = 0.005
    stick_below_mps: float = 0.001

    def __post_init__(self) -> None:
        if not 0.0 < self.stick_below_mps < self.slide_above_mps:
            raise ValueError(f"need 0 < stick_below_mps < slide_above_mps, got {self.stick_below_mps}, "
                             f"{self.slide_above_mps}")


@dataclass(frozen=True)
class _Region:
    x_min_m: float
    x_max_m: float
    half_width_m: float
    pair: FrictionPair


class SurfaceMap:
    """Which friction pair a foot at world (x0, y0) stands on: the first region containing it, else
    ``default`` (regions: x in [x_min_m, x_max_m), |y| <= half_width_m, world frame, m)."""

    def __init__(self, default: FrictionPair, regions: Sequence[_Region] = ()) -> None:
        self.default = default
        self.regions = tuple(regions)

    @classmethod
    def for_terrain(cls, terrain: Any) -> SurfaceMap:
        """The map of a terrain: its ``segments`` (name, x range, width, ``surface`` label, as the
        testbed's A-D) by :func:`~weaver_sandbox.sim.materials.surface_for_segment`, carpet elsewhere."""
        regions = [_Region(s.x_min_m, s.x_max_m, 0.5 * s.width_m, friction_pair(surface_for_segment(s.surface)))
                   for s in getattr(terrain, "segments", ()) or ()]
        return cls(friction_pair(DEFAULT_SURFACE), regions)

    def pair_at(self, x_m: float, y_m: float) -> FrictionPair:
        for r in self.regions:
            if r.x_min_m <= x_m < r.x_max_m and abs(y_m) <= r.half_width_m:
                return r.pair
        return self.default


class FootFriction(Protocol):
    """What the world needs of a foot friction model.

    ``update`` gets, per foot, whether it touches anything, the tangential speed of its contact
    point relative to the touched body (m/s) and its world xy (m), and returns the lateral friction
    coefficient each foot link should have, (6,). ``sliding`` (6,) bool is the present state.
    """

    sliding: np.ndarray

    def reset(self) -> None: ...

    def update(self, in_contact: np.ndarray, slip_speed_mps: np.ndarray,
               feet_xy_m: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray: ...


class StickSlipFriction:
    """Per-foot switch between static and kinetic coefficients of the pair under the foot.

    A foot out of contact is reset to sticking, so every touchdown starts from ``mu_static`` (a
    touchdown with tangential speed above the band slides at once).
    """

    def __init__(self, surfaces: SurfaceMap, hysteresis: SlipHysteresis = SlipHysteresis(), n_feet: int = N_LEGS):
        self.surfaces = surfaces
        self.hysteresis = hysteresis
        self.sliding = np.zeros(n_feet, dtype=bool)
        self._mu = np.zeros(n_feet)

    def reset(self) -> None:
        self.sliding[:] = False

    def update(self, in_contact: np.ndarray, slip_speed_mps: np.ndarray,
               feet_xy_m: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
        h = self.hysteresis
        for k in range(len(self.sliding)):
            if not in_contact[k]:
                self.sliding[k] = False
            elif self.sliding[k]:
                self.sliding[k] = slip_speed_mps[k] >= h.stick_below_mps
            else:
                self.sliding[k] = slip_speed_mps[k] > h.slide_above_mps
            pair = self.surfaces.pair_at(feet_xy_m[k][0], feet_xy_m[k][1])
            self._mu[k] = pair.mu_kinetic if self.sliding[k] else pair.mu_static
        return self._mu


class FixedFriction:
    """One coefficient for every foot link, never switched (the model before static/kinetic
    friction: 0.95 is the URDF's foot value). ``sliding`` still reports the hysteresis state, for
    comparisons."""

    def __init__(self, mu: float = 0.95, hysteresis: SlipHysteresis = SlipHysteresis(), n_feet: int = N_LEGS):
        if not (math.isfinite(mu) and mu > 0.0):
            raise ValueError(f"mu must be finite and > 0, got {mu}")
        self._state = StickSlipFriction(SurfaceMap(FrictionPair("fixed", mu, mu, (mu, mu), (mu, mu), "", "")),
                                        hysteresis, n_feet)
        self.sliding = self._state.sliding

    def reset(self) -> None:
        self._state.reset()

    def update(self, in_contact: np.ndarray, slip_speed_mps: np.ndarray,
               feet_xy_m: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
        return self._state.update(in_contact, slip_speed_mps, feet_xy_m)


def foot_slip_speeds(points: Iterable[tuple], robot_id: int, foot_slot: Mapping[int, int],
                     foot_states: Sequence[tuple], body_velocity) -> tuple[np.ndarray, np.ndarray]:
    """Per foot: in contact (bool) and the largest tangential speed (m/s) of its contact points
    relative to the touched body.

    ``points``: PyBullet contact points with ``bodyA`` the robot; ``foot_states``: ``getLinkStates``
    of the foot links with ``computeLinkVelocity=1`` (COM position [0], linear [6] and angular [7]
    velocity, world frame); ``body_velocity(body_id, point)`` gives the touched body's velocity at a
    world point (zero for static bodies). Tangential = minus the component along the contact normal.
    """
    n = len(foot_states)
    in_contact = np.zeros(n, dtype=bool)
    speed = np.zeros(n)
    for p in points:
        slot = foot_slot.get(p[3])
        if slot is None or p[2] == robot_id:
            continue
        in_contact[slot] = True
        com, v_lin, w = foot_states[slot][0], foot_states[slot][6], foot_states[slot][7]
        pa = p[5]
        r = (pa[0] - com[0], pa[1] - com[1], pa[2] - com[2])
        vb = body_velocity(p[2], pa)
        v = (v_lin[0] + w[1] * r[2] - w[2] * r[1] - vb[0],
             v_lin[1] + w[2] * r[0] - w[0] * r[2] - vb[1],
             v_lin[2] + w[0] * r[1] - w[1] * r[0] - vb[2])
        nrm = p[7]
        vn = v[0] * nrm[0] + v[1] * nrm[1] + v[2] * nrm[2]
        vt = math.sqrt(max(0.0, v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - vn * vn))
        speed[slot] = max(speed[slot], vt)
    return in_contact, speed


class FootContactDriver:
    """Runs a :class:`FootFriction` model on the foot links of one robot in one PyBullet client.

    :meth:`update` (after each physics step) reads the feet's contact points and link states, asks
    the model for each foot link's coefficient and sets the ones that changed (``changeDynamics``
    lateralFriction). ``mu`` (6,) is what the foot links have now, ``slip_speed_mps`` (6,) the last
    tangential contact speeds, ``slip_path_m`` (6,) the path its contact points have slid since the
    world was built (speed x ``dt_s`` summed over updates, m; rolling of the foot sphere is not slip),
    ``sliding`` (6,) bool the model's state. While ``held`` is True (the
    world's settling, a robot set down by hand and held until it rests) the model sees zero slip speed,
    so every foot sticks at its pair's ``mu_static``.
    """

    def __init__(self, client: Any, robot_id: int, foot_links: Sequence[int], terrain_ids: Iterable[int],
                 model: FootFriction, dt_s: float) -> None:
        self.model = model
        self.dt_s = float(dt_s)
        self._robot = robot_id
        self._feet = list(foot_links)
        self._slot = {link: k for k, link in enumerate(self._feet)}
        self._contact_points = client.getContactPoints
        self._link_states = client.getLinkStates
        self._change_dynamics = client.changeDynamics
        self._base_velocity = client.getBaseVelocity
        self._base_position = client.getBasePositionAndOrientation
        self._movable = {b for b in terrain_ids if client.getDynamicsInfo(b, -1)[0] > 0.0}
        self.mu = np.full(len(self._feet), np.nan)
        self.slip_speed_mps = np.zeros(len(self._feet))
        self.slip_path_m = np.zeros(len(self._feet))
        self.held = False

    @property
    def sliding(self) -> np.ndarray:
        return self.model.sliding

    def reset(self) -> None:
        self.model.reset()
        self.slip_speed_mps[:] = 0.0

    def update(self) -> None:
        states = self._link_states(self._robot, self._feet, computeLinkVelocity=1, computeForwardKinematics=1)
        in_contact, self.slip_speed_mps = foot_slip_speeds(self._contact_points(bodyA=self._robot), self._robot,
                                                           self._slot, states, self._velocity_at)
        self.slip_path_m += self.slip_speed_mps * self.dt_s
        seen = np.zeros_like(self.slip_speed_mps) if self.held else self.slip_speed_mps
        mu = self.model.update(in_contact, seen, [s[4] for s in states])
        for k, link in enumerate(self._feet):
            if mu[k] != self.mu[k]:
                self._change_dynamics(self._robot, link, lateralFriction=float(mu[k]))
                self.mu[k] = mu[k]

    def _velocity_at(self, body: int, point: Sequence[float]) -> tuple[float, float, float]:
        """World velocity (m/s) of a point fixed to ``body``; zero for static terrain bodies."""
        if body not in self._movable:
            return (0.0, 0.0, 0.0)
        (vx, vy, vz), (wx, wy, wz) = self._base_velocity(body)
        com = self._base_position(body)[0]
        rx, ry, rz = point[0] - com[0], point[1] - com[1], point[2] - com[2]
        return (vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx)
