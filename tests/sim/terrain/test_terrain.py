"""Terrains: every type builds headless without PyBullet output, layouts are reproducible from a seed,
and height_at agrees with ray tests against the built geometry (heightfield offset, slope headings,
stones), and the testbed has the paper's segment height differences."""

import math

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from weaver_sandbox.config.scenario import Start, validate_scenario
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.sim.terrain import available, load, make_terrain
from weaver_sandbox.sim.terrain.blocks import BlocksTerrain
from weaver_sandbox.sim.terrain.components import HeightGrid
from weaver_sandbox.sim.terrain.geometry import (
    polytope_vertices,
    polytope_volume_centroid,
    quat_from_rpy,
    rotation_from_rpy,
)
from weaver_sandbox.sim.terrain.slope import SlopeTerrain
from weaver_sandbox.sim.terrain.stones import HULL_MARGIN_M

from support.fds import captured_fd_output
from support.terrain import ray_heights

TERRAIN_TYPES = available()

pytestmark = pytest.mark.sim


def terrain_of(kind: str, seed: int = 0, start: Start | None = None, **fields):
    config = validate_scenario({"name": "t", "terrain": {"type": kind, **fields}}).terrain
    return make_terrain(config, np.random.default_rng(seed), start)


def mismatch_m(terrain, rays: np.ndarray, x: np.ndarray, y: np.ndarray, slack_xy_m: float = 0.0) -> np.ndarray:
    """Vertical distance of each ray hit from height_at; with ``slack_xy_m`` from the range of
    height_at within that horizontal distance (steep stone flanks: a 1 mm shift is a big height step)."""
    if slack_xy_m == 0.0:
        return np.abs(rays - terrain.height_at(x, y))
    d = slack_xy_m * np.array([-1.0, 0.0, 1.0])
    near = np.stack([terrain.height_at(x + dx, y + dy) for dx in d for dy in d])
    return np.maximum(0.0, np.maximum(near.min(0) - rays, rays - near.max(0)))


def body_poses(client, ids):
    return np.array([np.concatenate(client.getBasePositionAndOrientation(b)) for b in ids])


# ------------------------------------------------------------------------------------- helpers


def test_capture_sees_pybullet_warnings(client):
    text = captured_fd_output(lambda: pytest.raises(pybullet.error, client.loadURDF, "no_such_file.urdf"))
    assert "not found" in text  # so an empty capture below really means "nothing printed"


def test_rotation_helpers_match_pybullet(client):
    for rpy in [(0.0, 0.0, 0.0), (0.3, -0.2, 2.5), (-1.0, 0.7, -3.0)]:
        assert np.allclose(quat_from_rpy(*rpy), client.getQuaternionFromEuler(rpy), atol=1e-12)
        matrix = np.reshape(client.getMatrixFromQuaternion(client.getQuaternionFromEuler(rpy)), (3, 3))
        assert np.allclose(rotation_from_rpy(*rpy), matrix, atol=1e-12)


def test_polytope_volume_and_centroid():
    normals = np.vstack([np.eye(3), -np.eye(3), [np.ones(3) / math.sqrt(3)]])
    offsets = np.array([1, 1, 1, 1, 1, 1, 2 / math.sqrt(3)])  # cube [-1, 1]^3 minus the corner x+y+z > 2
    verts = polytope_vertices(normals, offsets)
    assert len(verts) == 7 + 3
    volume, centroid = polytope_volume_centroid(normals, offsets, verts)
    assert volume == pytest.approx(8 - 1 / 6)
    # the cut tetrahedron (volume 1/6) has its centroid at (0.75, 0.75, 0.75)
    assert centroid == pytest.approx(-(1 / 6) * np.full(3, 0.75) / volume)


def test_registry_holds_the_builtin_types_with_their_configs():
    assert set(TERRAIN_TYPES) >= {"flat", "slope", "blocks", "rubble", "heightfield", "testbed"}
    for kind in TERRAIN_TYPES:  # each type's config class is what the scenario validates with
        assert type(validate_scenario({"name": "t", "terrain": {"type": kind}}).terrain) is load(kind).Config
    with pytest.raises(ValueError, match="unknown terrain type"):
        make_terrain(type("C", (), {"type": "lava"})(), np.random.default_rng(0))


def test_random_layout_needs_regenerate():
    with pytest.raises(RuntimeError, match="regenerate"):
        BlocksTerrain().height_at(0.0, 0.0)


# ---------------------------------------------------------------------------------- every type


@pytest.mark.parametrize("kind", TERRAIN_TYPES)
def test_builds_headless_and_silently(client, kind):
    terrain = terrain_of(kind, seed=1)
    ids = []
    text = captured_fd_output(lambda: ids.extend(terrain.build(client)))
    assert text == ""
    assert len(ids) == client.getNumBodies() and 1 <= len(ids) <= 420
    assert all(client.getDynamicsInfo(b, -1)[1] == terrain.friction for b in ids)
    assert isinstance(terrain.height_at(0.3, -0.1), float)
    assert terrain.height_at(np.zeros((2, 3)), 0.0).shape == (2, 3)
    assert terrain.height_at(0.0, 0.0) == 0.0  # the start pose stands on flat ground (slope: run-up)


@pytest.mark.parametrize("kind", TERRAIN_TYPES)
def test_same_seed_same_layout(kind):
    poses, heights = [], []
    grid_x, grid_y = np.meshgrid(np.linspace(-0.5, 5.5, 120), np.linspace(-0.8, 0.8, 30))
    for _ in range(2):
        c = BulletClient(connection_mode=pybullet.DIRECT)
        terrain = terrain_of(kind, seed=42)
        ids = terrain.build(c)
        poses.append(body_poses(c, ids))
        heights.append(ray_heights(c, grid_x.ravel(), grid_y.ravel()))
        c.disconnect()
    assert np.array_equal(poses[0], poses[1])
    assert np.array_equal(heights[0], heights[1], equal_nan=True)


@pytest.mark.parametrize("kind", ["rubble", "testbed", "heightfield", "blocks"])
def test_different_seed_different_layout(client, kind):
    a, b = terrain_of(kind, seed=1), terrain_of(kind, seed=2)
    x, y = np.meshgrid(np.linspace(0.6, 5.3, 200), np.linspace(-0.6, 0.6, 40))
    assert not np.allclose(a.height_at(x, y), b.height_at(x, y))
    poses_a = body_poses(client, a.build(client))
    rays_a = ray_heights(client, x.ravel(), y.ravel())
    client.resetSimulation()
    poses_b = body_poses(client, b.build(client))
    rays_b = ray_heights(client, x.ravel(), y.ravel())
    assert not np.allclose(rays_a, rays_b, equal_nan=True)
    if kind in ("rubble", "testbed"):  # stones are placed elsewhere
        assert poses_a.shape != poses_b.shape or not np.allclose(poses_a, poses_b)


# --------------------------------------------------------------------------- height_at vs rays


def test_heightfield_offset_matches_rays(client):
    terrain = terrain_of("heightfield", seed=3, amplitude_m=0.12, cell_size_m=0.05, length_m=2.0, width_m=1.0)
    terrain.build(client)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0.5, 2.7, 3000), rng.uniform(-0.6, 0.6, 3000)
    rays = ray_heights(client, x, y)
    assert np.nanmax(terrain.height_at(x, y)) > 0.08  # there is relief to get wrong
    assert np.max(mismatch_m(terrain, rays, x, y)) < 1e-4


def test_heightgrid_offset_and_triangulation_without_ground(client):
    """A grid whose heights do not start at 0 (PyBullet centres it between min and max), with a
    strongly non-planar shape so a wrong diagonal or a missing offset shows up by centimetres."""
    rng = np.random.default_rng(5)
    heights = 0.3 + 0.2 * rng.random((7, 9))  # (ny, nx), 0.3 .. 0.5 m
    grid = HeightGrid(x0_m=-1.0, y0_m=0.4, cell_m=0.25, heights_m=heights)
    grid.build(client, 1.0)
    x, y = rng.uniform(-1.0, 1.0, 2000), rng.uniform(0.4, 1.9, 2000)
    rays = ray_heights(client, x, y)
    assert np.max(np.abs(rays - grid.heights(x, y))) < 1e-4
    assert np.isnan(ray_heights(client, np.array([-1.1]), np.array([1.0])))[0]  # nothing outside it


@pytest.mark.parametrize("heading_deg", [0.0, 37.0, 90.0, 180.0, -135.0])
def test_slope_height_matches_rays_for_any_heading(client, heading_deg):
    start = Start(x_m=0.4, y_m=-0.3, yaw_deg=20.0)
    terrain = terrain_of("slope", start=start, angle_deg=25.0, heading_deg=heading_deg, run_up_m=0.5,
                         length_m=2.0, width_m=1.5, plateau_m=0.5)
    terrain.build(client)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-3.0, 3.5, 4000), rng.uniform(-3.5, 3.0, 4000)
    rays = ray_heights(client, x, y)
    assert np.max(mismatch_m(terrain, rays, x, y)) < 1e-4
    # the incline rises toward start yaw + heading, starting run_up_m from the start position
    a = math.radians(20.0 + heading_deg)
    along = [terrain.height_at(start.x_m + d * math.cos(a), start.y_m + d * math.sin(a)) for d in (0.4, 1.0, 1.5)]
    assert along == pytest.approx([0.0, 0.5 * math.tan(math.radians(25)), 1.0 * math.tan(math.radians(25))])
    assert terrain.height_at(start.x_m + 2.4 * math.cos(a), start.y_m + 2.4 * math.sin(a)) == pytest.approx(
        2.0 * math.sin(math.radians(25)))  # plateau
    assert np.nanmax(rays) == pytest.approx(2.0 * math.sin(math.radians(25)), abs=1e-4)


def test_slope_start_can_lie_on_the_incline():
    terrain = SlopeTerrain(math.radians(40), 0.0, run_up_m=-1.0)
    assert terrain.height_at(0.0, 0.0) == pytest.approx(math.tan(math.radians(40)))
    assert terrain.height_at(-0.2, 0.0) < terrain.height_at(0.2, 0.0)


def test_blocks_height_matches_rays(client):
    terrain = terrain_of("blocks", seed=4, max_height_m=0.12)
    terrain.build(client)
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0.0, 3.0, 3000), rng.uniform(-1.0, 1.0, 3000)
    rays = ray_heights(client, x, y)
    assert np.max(mismatch_m(terrain, rays, x, y)) < 1e-4
    inside = terrain.height_at(np.linspace(0.61, 2.54, 50), 0.1)  # 13 blocks of 0.15 m from x = 0.6
    assert np.all((inside >= 0.01) & (inside <= 0.12)) and np.ptp(inside) > 0.03


def test_rubble_height_matches_rays(client):
    terrain = terrain_of("rubble", seed=5)
    terrain.build(client)
    kinds = {s.kind for s in terrain.stones}
    assert kinds == {"box", "hull", "sphere"}
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0.5, 2.7, 6000), rng.uniform(-0.8, 0.8, 6000)
    rays = ray_heights(client, x, y)
    on_stone = terrain.height_at(x, y) > 0.0
    assert on_stone.mean() > 0.04  # the sample really hits stones
    # within a mm horizontally (Bullet's ray tests on convex shapes are not exact at the edges)
    assert np.max(mismatch_m(terrain, rays, x, y, slack_xy_m=0.001)) < 0.0015
    # and exactly on the flat tops away from the edges: the hull margin is compensated
    assert np.median(mismatch_m(terrain, rays[on_stone], x[on_stone], y[on_stone])) < 1e-4


def test_hull_stone_top_is_compensated_for_margin(client):
    terrain = terrain_of("rubble", seed=6, min_size_m=0.05)
    ids = terrain.build(client)
    errors = []
    for stone, body in zip(terrain.stones, ids[1:], strict=True):
        x, y = stone.position_m[:2]
        hit = client.rayTest([x, y, 10.0], [x, y, -1.0])[0]
        if stone.kind == "hull" and hit[0] == body:  # fixed stones may overlap: another one may be on top
            errors.append(hit[3][2] - stone.top_heights(np.array([x]), np.array([y]))[0])
    assert len(errors) >= 10
    # uncompensated, every top would be a whole margin high; Bullet's convex ray casts stop up to
    # a few tenths of a millimetre early on some hulls
    assert np.median(np.abs(errors)) < 0.01 * HULL_MARGIN_M
    assert np.max(np.abs(errors)) < HULL_MARGIN_M


def test_rubble_movable_stones_rest_without_overlap(client):
    terrain = terrain_of("rubble", seed=7, movable_fraction=0.5)
    ids = terrain.build(client)
    stones = terrain.stones
    movable = [i for i, s in enumerate(stones) if s.mass_kg > 0]
    fixed = [i for i, s in enumerate(stones) if s.mass_kg == 0]
    assert len(movable) >= 5 and len(fixed) >= 5
    for i in movable:
        s = stones[i]
        assert s.mass_kg > 2600 * (s.radius_m / 2) ** 3  # density times a plausible volume
        assert client.getDynamicsInfo(ids[1 + i], -1)[0] == pytest.approx(s.mass_kg)
        for j in range(len(stones)):
            if j != i:
                gap = np.hypot(*(s.position_m[:2] - stones[j].position_m[:2])) - s.radius_m - stones[j].radius_m
                assert gap >= 0.0
    client.setGravity(0, 0, -9.81)
    client.setPhysicsEngineParameter(fixedTimeStep=1 / 1140)
    before = body_poses(client, ids)
    for _ in range(400):
        client.stepSimulation()
    moved = np.linalg.norm(body_poses(client, ids)[:, :3] - before[:, :3], axis=1)
    assert moved.max() < 0.003  # placed resting on the ground, not dropped or penetrating


# ------------------------------------------------------------------------------------- testbed


@pytest.fixture(scope="module")
def testbed():
    return terrain_of("testbed", seed=0)


def test_testbed_segments_in_order(testbed):
    assert [s.name for s in testbed.segments] == ["A", "B", "C", "D"]
    edges = [(s.x_min_m, s.x_max_m) for s in testbed.segments]
    assert all(a[1] == b[0] for a, b in zip(edges, edges[1:], strict=False))
    assert edges[0][0] > 0.3  # a flat pad under the start pose
    assert testbed.segments_x_m["D"] == edges[3]
    assert testbed.height_at(np.linspace(-0.5, 0.55, 30), np.linspace(-0.6, 0.6, 30)) == pytest.approx(0.0)


@pytest.mark.parametrize(("name", "fraction"), [("A", 1.13), ("B", 0.28), ("C", 0.11), ("D", 0.72)])
def test_testbed_height_differences_are_the_papers(testbed, name, fraction):
    seg = testbed.segment(name)
    target = fraction * WEAVER.nominal_body_height_m
    assert seg.max_height_difference_m == pytest.approx(target)
    x, y = np.meshgrid(np.arange(seg.x_min_m, seg.x_max_m, 0.004), np.arange(-0.675, 0.675, 0.004))
    h = testbed.height_at(x, y)
    assert np.ptp(h) == pytest.approx(target, abs=0.003)
    assert h.max() <= h.min() + target + 1e-9


@pytest.mark.parametrize("seed", [1, 2])
def test_testbed_height_differences_hold_for_other_seeds(seed):
    terrain = terrain_of("testbed", seed=seed)
    for seg in terrain.segments:
        x, y = np.meshgrid(np.arange(seg.x_min_m, seg.x_max_m, 0.005), np.arange(-0.675, 0.675, 0.005))
        assert np.ptp(terrain.height_at(x, y)) == pytest.approx(seg.max_height_difference_m, abs=0.004)


def test_testbed_inclines_point_in_several_directions(testbed):
    """Least-squares planes through the ground without stones: A rises then falls along x and tilts
    to opposite sides, B tilts sideways, D diagonally; not everything runs along x."""
    def gradient(x0, x1):
        x, y = np.meshgrid(np.linspace(x0, x1, 40), np.linspace(-0.6, 0.6, 30))
        z = testbed.base_height_at(x.ravel(), y.ravel())
        coef, *_ = np.linalg.lstsq(np.column_stack([x.ravel(), y.ravel(), np.ones(x.size)]), z, rcond=None)
        return coef[:2]

    a_up, a_down = gradient(0.6, 1.5), gradient(1.5, 2.4)
    b, d = gradient(2.6, 3.2), gradient(4.35, 5.25)
    assert a_up[0] > 0 > a_down[0] and a_up[1] * a_down[1] < 0
    assert abs(b[1]) > 3 * abs(b[0])  # B rises across the walking direction
    assert abs(d[0]) > 0.01 and abs(d[1]) > 0.01  # D diagonally
    angles = np.degrees(np.arctan2(*np.array([a_up, a_down, b, d])[:, ::-1].T))
    assert np.ptp(angles) > 90


def test_testbed_matches_rays_and_stays_small(client, testbed):
    ids = testbed.build(client)
    assert 150 <= len(ids) <= 400
    masses = np.array([client.getDynamicsInfo(b, -1)[0] for b in ids])
    assert 1 <= (masses > 0).sum() <= 20  # some stones movable, not too many contacts
    rng = np.random.default_rng(4)
    x, y = rng.uniform(-0.5, 5.6, 6000), rng.uniform(-0.7, 0.7, 6000)
    rays = ray_heights(client, x, y)
    assert np.max(mismatch_m(testbed, rays, x, y, slack_xy_m=0.001)) < 0.0015
    assert np.quantile(mismatch_m(testbed, rays, x, y), 0.98) < 1e-4
