"""The testbed terrain type: the paper's multi-terrain testbed (Fig. 10), segments A-D along x0."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.sim.terrain.base import LayeredTerrain, TerrainConfig
from weaver_sandbox.sim.terrain.components import BlockGrid, GroundPlane, HeightGrid, Segment, Surface
from weaver_sandbox.sim.terrain.extent import SurfaceExtent
from weaver_sandbox.sim.terrain.stones import Stone, StoneSet, StoneSpec, draw_stones, marker_block


class TestbedTerrainConfig(TerrainConfig):
    """The paper's multi-terrain testbed (Fig. 10), segments A-D along x0; layout fixed in
    :class:`TestbedTerrain`, stones drawn from the seed."""

    __test__ = False  # not a pytest test class despite the name

    type: str = "testbed"
    movable_fraction: float = Field(0.3, ge=0, le=1, description="share of large-enough stones with mass (-)")


class TestbedTerrain(LayeredTerrain):
    """The paper's multi-terrain testbed (Fig. 10): a flat start pad, then segments A-D along x0.

    Heights are relative to Weaver's body height, taken as ``WEAVER.nominal_body_height_m`` = 0.15 m
    (the body centre over flat ground in the nominal stance, robot.py). The paper's maximum height
    differences 113 %, 28 %, 11 %, 72 % then are 0.1695, 0.042, 0.0165 and 0.108 m; each segment's
    ground (max - min over its footprint, as built) spans exactly that.

    ===  ==============  =====================================================================
    pad  x0 -0.6..0.6    flat
    A    0.6..2.4        12 x 9 wooden blocks (0.15 m), tops on a mound that rises along x0 and
                         tilts toward +y0, then falls and tilts toward -y0, plus random steps
    B    2.4..3.4        gravel texture and pebbles (2-4.5 cm) on a base rising toward +y0
    C    3.4..4.2        fine gravel, small flat pebbles (1.2-3 cm), base rising along +x0
    D    4.2..5.4        bigger stones (5-13 cm), some movable, base rising toward +x0 / -y0
    ===  ==============  =====================================================================

    Width 1.35 m (|y0| <= 0.675; an assumption, the paper gives no width: D-039),
    flat ground beyond, no side boards; :meth:`surface_extent` is A-D. B-D share one heightfield (5 cm cells) whose
    texture and incline are drawn from the seed and fade to 0 at every segment boundary, so no
    segment's relief leaks into its neighbour; each rubble segment holds one fixed flat-topped stone
    whose top defines its maximum height, the other stones are capped below it. Stones of at least
    ``MIN_MOVABLE_SIZE_M`` (5 cm; segment D) are movable with probability ``movable_fraction``; movable
    ones are rounded (spheres), which keeps their contacts with the heightfield cheap.
    """

    Config: ClassVar[type[TestbedTerrainConfig]] = TestbedTerrainConfig

    __test__ = False  # not a pytest test class despite the name

    BODY_HEIGHT_M: ClassVar[float] = WEAVER.nominal_body_height_m
    HEIGHT_FRACTIONS: ClassVar[dict[str, float]] = {"A": 1.13, "B": 0.28, "C": 0.11, "D": 0.72}
    X_EDGES_M: ClassVar[tuple[float, ...]] = (0.6, 2.4, 3.4, 4.2, 5.4)
    PAD_X_M: ClassVar[tuple[float, float]] = (-0.6, 0.6)
    BLOCK_M: ClassVar[float] = 0.15
    WIDTH_M: ClassVar[float] = 1.35
    CELL_M: ClassVar[float] = 0.05
    #: per rubble segment: base incline direction (deg, world yaw of ascent), incline rise (m),
    #: gravel texture (m), stone count, size range (m), stone kinds.
    RUBBLE: ClassVar[dict[str, dict[str, Any]]] = {
        "B": dict(ascent_deg=90.0, rise_m=0.012, texture_m=0.004, count=60, sizes=(0.02, 0.045),
                  kinds=(("box", 0.2), ("hull", 0.5), ("sphere", 0.3)), surface="gravel and pebbles"),
        "C": dict(ascent_deg=0.0, rise_m=0.005, texture_m=0.003, count=50, sizes=(0.012, 0.03),
                  kinds=(("box", 0.3), ("hull", 0.7)), surface="fine gravel and small pebbles"),
        "D": dict(ascent_deg=-45.0, rise_m=0.035, texture_m=0.006, count=35, sizes=(0.05, 0.13),
                  kinds=(("box", 0.3), ("hull", 0.6), ("sphere", 0.1)), surface="bigger stones, some movable"),
    }
    _TAPER_M: ClassVar[float] = 0.15
    #: A box or hull resting on a heightfield keeps costing contact work even asleep (per triangle
    #: it overlaps: 10 of them cost more than the robot), a sphere little. So the testbed's movable
    #: stones are rounded river stones (spheres) of at least 5 cm, in practice segment D's.
    MIN_MOVABLE_SIZE_M: ClassVar[float] = 0.05

    def __init__(self, *, movable_fraction: float = 0.3, friction: float = 1.0) -> None:
        super().__init__(friction)
        self.movable_fraction = float(movable_fraction)
        surfaces = {"A": "wooden blocks", **{k: v["surface"] for k, v in self.RUBBLE.items()}}
        self.segments = tuple(
            Segment(name, x0, x1, self.WIDTH_M, self.HEIGHT_FRACTIONS[name] * self.BODY_HEIGHT_M, surfaces[name])
            for name, x0, x1 in zip("ABCD", self.X_EDGES_M[:-1], self.X_EDGES_M[1:], strict=True)
        )

    @classmethod
    def from_config(cls, config: Any, start: Any = None) -> TestbedTerrain:
        return cls(movable_fraction=config.movable_fraction, friction=config.friction)

    def surface_extent(self) -> SurfaceExtent:
        """Segments A-D: x0 from the start of A to the end of D, |y0| <= WIDTH_M / 2 (the start pad
        and the floor beyond D are approach and run-out, not testbed)."""
        half = self.WIDTH_M / 2
        return SurfaceExtent.box((self.X_EDGES_M[0], self.X_EDGES_M[-1]), (-half, half))

    def segment(self, name: str) -> Segment:
        return next(s for s in self.segments if s.name == name)

    def regenerate(self, rng: np.random.Generator) -> None:
        blocks = self._blocks(rng, self.segment("A"))
        base = self._rubble_base(rng)
        ground = Surface((GroundPlane(), base))
        stones: list[Stone] = []
        for name in "BCD":
            stones.extend(self._rubble_stones(rng, self.segment(name), ground))
        self._components = (GroundPlane(), blocks, base, StoneSet(tuple(stones)))

    def _blocks(self, rng: np.random.Generator, seg: Segment) -> BlockGrid:
        nx, ny = round((seg.x_max_m - seg.x_min_m) / self.BLOCK_M), round(self.WIDTH_M / self.BLOCK_M)
        u = (np.arange(nx) + 0.5) / nx
        v = ((np.arange(ny) + 0.5) / ny) * 2 - 1
        uu, vv = np.meshgrid(u, v, indexing="ij")
        raw = np.sin(np.pi * uu) + 0.35 * vv * np.cos(np.pi * uu) + rng.uniform(0.0, 0.25, size=(nx, ny))
        heights = 0.01 + seg.max_height_difference_m * (raw - raw.min()) / np.ptp(raw)
        return BlockGrid(seg.x_min_m, -self.WIDTH_M / 2, self.BLOCK_M, heights)

    def _rubble_base(self, rng: np.random.Generator) -> HeightGrid:
        x0, x1 = self.X_EDGES_M[1], self.X_EDGES_M[-1]
        nx, ny = round((x1 - x0) / self.CELL_M) + 1, round(self.WIDTH_M / self.CELL_M) + 1
        xs, ys = x0 + np.arange(nx) * self.CELL_M, -self.WIDTH_M / 2 + np.arange(ny) * self.CELL_M
        xx, yy = np.meshgrid(xs, ys)  # (ny, nx)
        heights = np.zeros((ny, nx))
        for name, p in self.RUBBLE.items():
            seg = self.segment(name)
            cols = (xs >= seg.x_min_m) & (xs <= seg.x_max_m)
            a = math.radians(p["ascent_deg"])
            along = math.cos(a) * xx[:, cols] + math.sin(a) * yy[:, cols]
            incline = (along - along.min()) / np.ptp(along)
            taper = np.minimum((xs[cols] - seg.x_min_m), (seg.x_max_m - xs[cols])) / self._TAPER_M
            fade = 0.5 - 0.5 * np.cos(np.pi * np.clip(taper, 0.0, 1.0))
            texture = rng.uniform(0.0, 1.0, size=incline.shape)
            heights[:, cols] = (p["rise_m"] * incline + p["texture_m"] * texture) * fade[None, :]
        return HeightGrid(x0, -self.WIDTH_M / 2, self.CELL_M, heights)

    def _rubble_stones(self, rng: np.random.Generator, seg: Segment, base: Surface) -> list[Stone]:
        p = self.RUBBLE[seg.name]
        half = self.WIDTH_M / 2
        spec = StoneSpec((seg.x_min_m, seg.x_max_m), (-half, half), p["count"], p["sizes"][0], p["sizes"][1],
                         self.movable_fraction, kinds=p["kinds"], cap_m=seg.max_height_difference_m,
                         min_movable_size_m=self.MIN_MOVABLE_SIZE_M, movable_kinds=(("sphere", 1.0),))
        marker = marker_block(rng, spec, base)
        taken = [(float(marker.position_m[0]), float(marker.position_m[1]), marker.radius_m)]
        return [marker, *draw_stones(rng, spec, base, taken)]

    def base_height_at(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """Ground without the stones (blocks, heightfield, plane), m: the designed inclines."""
        x, y = np.broadcast_arrays(np.atleast_1d(np.asarray(x_m, float)), np.atleast_1d(np.asarray(y_m, float)))
        ground, blocks, base, _ = self.layout()
        return np.maximum.reduce([ground.heights(x, y), blocks.heights(x, y), base.heights(x, y)])
