"""Static building blocks of the terrains: ground plane, ramp, block grid, heightfield, plus the
client protocol and named segments. Each component has ``build(client, friction) -> ids`` and
``heights(x, y)`` (m, world frame 0; ``NO_GROUND`` = -inf where it has no surface). PyBullet is not
imported: shape constants are the client's attributes (``client.GEOM_BOX``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from weaver_sandbox.sim.terrain.geometry import quat_from_rpy

#: Height of a component where it has no surface (the ground is the maximum over components).
NO_GROUND = -np.inf


class Client(Protocol):
    """The subset of ``pybullet_utils.bullet_client.BulletClient`` the terrains use."""

    GEOM_PLANE: int
    GEOM_BOX: int
    GEOM_SPHERE: int
    GEOM_MESH: int
    GEOM_HEIGHTFIELD: int
    ACTIVATION_STATE_ENABLE_SLEEPING: int

    def createCollisionShape(self, *args: Any, **kwargs: Any) -> int: ...  # noqa: N802
    def createMultiBody(self, *args: Any, **kwargs: Any) -> int: ...  # noqa: N802
    def changeDynamics(self, *args: Any, **kwargs: Any) -> None: ...  # noqa: N802


@dataclass(frozen=True)
class Segment:
    """A named stretch of terrain, x0 in [x_min_m, x_max_m), |y0| <= width_m / 2 (world frame, m)."""

    name: str
    x_min_m: float
    x_max_m: float
    width_m: float
    max_height_difference_m: float  #: designed max - min of the ground height over the segment
    surface: str

    def contains(self, x_m: float | np.ndarray) -> bool | np.ndarray:
        return (np.asarray(x_m) >= self.x_min_m) & (np.asarray(x_m) < self.x_max_m)



def finish_body(client: Client, body: int, friction: float, rolling_m: float | None = None) -> int:
    """Friction and restitution of a new body. Movable ones (``rolling_m`` given) also get rolling
    friction ``rolling_m`` (m; a sphere of radius r stays put up to atan(rolling_m / r)), a little
    spinning friction, and may sleep once at rest, so a resting stone costs no solver time until
    something touches it (Bullet wakes it deterministically)."""
    extra = {}
    if rolling_m is not None:
        extra = {"rollingFriction": rolling_m, "spinningFriction": 0.005,
                 "activationState": client.ACTIVATION_STATE_ENABLE_SLEEPING}
    client.changeDynamics(body, -1, lateralFriction=friction, restitution=0.0, **extra)
    return body


@dataclass(frozen=True)
class GroundPlane:
    """Infinite horizontal plane at z0 = 0."""

    def build(self, client: Client, friction: float) -> list[int]:
        shape = client.createCollisionShape(client.GEOM_PLANE)
        return [finish_body(client, client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape), friction)]

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(x))


@dataclass(frozen=True)
class Ramp:
    """A planar incline rising ``angle_rad`` toward world yaw ``ascent_yaw_rad``, then a plateau.

    Local frame: u along the ascent (horizontal), v across it, origin on the foot line at ``foot_xy_m``.
    Built as a rotated box (the incline) and an upright box (the plateau), both static.
    """

    foot_xy_m: tuple[float, float]
    ascent_yaw_rad: float
    angle_rad: float
    length_m: float  #: along the incline
    width_m: float
    plateau_m: float
    thickness_m: float = 0.1

    @property
    def top_m(self) -> float:
        return self.length_m * math.sin(self.angle_rad)

    @property
    def run_m(self) -> float:
        return self.length_m * math.cos(self.angle_rad)

    def _to_world(self, u: float, v: float) -> list[float]:
        c, s = math.cos(self.ascent_yaw_rad), math.sin(self.ascent_yaw_rad)
        return [self.foot_xy_m[0] + c * u - s * v, self.foot_xy_m[1] + s * u + c * v]

    def build(self, client: Client, friction: float) -> list[int]:
        if self.angle_rad <= 0.0:
            return []
        a, t = self.angle_rad, self.thickness_m
        # incline box: top face from the foot line (u=0, z=0) to (run, top); centre half a thickness below
        uc = 0.5 * self.run_m + 0.5 * t * math.sin(a)
        zc = 0.5 * self.top_m - 0.5 * t * math.cos(a)
        shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=[self.length_m / 2, self.width_m / 2, t / 2])
        quat = quat_from_rpy(0.0, -a, self.ascent_yaw_rad)
        body = client.createMultiBody(0.0, shape, basePosition=[*self._to_world(uc, 0.0), zc],
                                      baseOrientation=quat.tolist())
        ids = [finish_body(client, body, friction)]
        if self.plateau_m > 0.0:
            half = [self.plateau_m / 2, self.width_m / 2, self.top_m / 2]
            shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
            pos = [*self._to_world(self.run_m + self.plateau_m / 2, 0.0), self.top_m / 2]
            body = client.createMultiBody(0.0, shape, basePosition=pos,
                                          baseOrientation=quat_from_rpy(0.0, 0.0, self.ascent_yaw_rad).tolist())
            ids.append(finish_body(client, body, friction))
        return ids

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c, s = math.cos(self.ascent_yaw_rad), math.sin(self.ascent_yaw_rad)
        dx, dy = x - self.foot_xy_m[0], y - self.foot_xy_m[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        across = np.abs(v) <= self.width_m / 2
        h = np.full(np.shape(x), NO_GROUND)
        if self.angle_rad <= 0.0:
            return h
        on_incline = across & (u >= 0.0) & (u <= self.run_m)
        on_plateau = across & (u > self.run_m) & (u <= self.run_m + self.plateau_m)
        h[on_incline] = u[on_incline] * math.tan(self.angle_rad)
        h[on_plateau] = self.top_m
        return h


@dataclass(frozen=True)
class BlockGrid:
    """Square upright blocks standing on z0 = 0, block (i, j) over
    x0 in [x0 + i cell, x0 + (i+1) cell), y0 in [y0 + j cell, ...), height ``heights_m[i, j]``."""

    x0_m: float
    y0_m: float
    cell_m: float
    heights_m: np.ndarray  #: (nx, ny)

    def build(self, client: Client, friction: float) -> list[int]:
        ids = []
        nx, ny = self.heights_m.shape
        for i in range(nx):
            for j in range(ny):
                h = float(self.heights_m[i, j])
                shape = client.createCollisionShape(client.GEOM_BOX,
                                                    halfExtents=[self.cell_m / 2, self.cell_m / 2, h / 2])
                pos = [self.x0_m + (i + 0.5) * self.cell_m, self.y0_m + (j + 0.5) * self.cell_m, h / 2]
                ids.append(finish_body(client, client.createMultiBody(0.0, shape, basePosition=pos), friction))
        return ids

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        nx, ny = self.heights_m.shape
        i = np.floor((x - self.x0_m) / self.cell_m).astype(int)
        j = np.floor((y - self.y0_m) / self.cell_m).astype(int)
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        h = np.full(np.shape(x), NO_GROUND)
        h[inside] = self.heights_m[i[inside], j[inside]]
        return h


@dataclass(frozen=True)
class HeightGrid:
    """A PyBullet heightfield, vertex (i, j) at (x0 + i cell, y0 + j cell, heights_m[j, i]) in the world.

    PyBullet centres a heightfield between its lowest and highest value; the body is placed at
    z0 = (min + max) / 2 to undo that. Each cell is split into two triangles along the diagonal from
    vertex (i+1, j) to (i, j+1), as PyBullet does (verified with ray tests).
    """

    x0_m: float
    y0_m: float
    cell_m: float
    heights_m: np.ndarray  #: (ny, nx), row j along y0, column i along x0

    def build(self, client: Client, friction: float) -> list[int]:
        ny, nx = self.heights_m.shape
        shape = client.createCollisionShape(
            client.GEOM_HEIGHTFIELD, meshScale=[self.cell_m, self.cell_m, 1.0],
            heightfieldData=self.heights_m.ravel().tolist(), numHeightfieldRows=nx, numHeightfieldColumns=ny,
        )
        centre = [self.x0_m + 0.5 * (nx - 1) * self.cell_m, self.y0_m + 0.5 * (ny - 1) * self.cell_m,
                  0.5 * (float(self.heights_m.min()) + float(self.heights_m.max()))]
        return [finish_body(client, client.createMultiBody(0.0, shape, basePosition=centre), friction)]

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        ny, nx = self.heights_m.shape
        u, v = (x - self.x0_m) / self.cell_m, (y - self.y0_m) / self.cell_m
        inside = (u >= 0) & (u <= nx - 1) & (v >= 0) & (v <= ny - 1)
        i = np.clip(np.floor(u), 0, nx - 2).astype(int)
        j = np.clip(np.floor(v), 0, ny - 2).astype(int)
        fu, fv = u - i, v - j
        hm = self.heights_m
        h00, h10, h01, h11 = hm[j, i], hm[j, i + 1], hm[j + 1, i], hm[j + 1, i + 1]
        lower = h00 + fu * (h10 - h00) + fv * (h01 - h00)
        upper = h11 + (1 - fu) * (h01 - h11) + (1 - fv) * (h10 - h11)
        return np.where(inside, np.where(fu + fv <= 1.0, lower, upper), NO_GROUND)


@dataclass(frozen=True)
class Surface:
    """The upper envelope of some components (what a stone can rest on)."""

    parts: tuple[Any, ...]

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.maximum.reduce([p.heights(x, y) for p in self.parts])
