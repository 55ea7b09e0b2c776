"""Foot friction: the material table, the stick/slide switch, the contact-point slip speed, and the
switch in Bullet (a body on an incline between atan(mu_kinetic) and atan(mu_static))."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from weaver_sandbox.sim.contact import (
    FixedFriction,
    FootContactDriver,
    SlipHysteresis,
    StickSlipFriction,
    SurfaceMap,
    _Region,
    foot_slip_speeds,
)
from weaver_sandbox.sim.materials import (
    DEFAULT_SURFACE,
    RUBBER_ON,
    SEGMENT_SURFACES,
    FrictionPair,
    friction_pair,
    surface_for_segment,
)
from weaver_sandbox.sim.terrain.testbed import TestbedTerrain

CARPET = RUBBER_ON["carpet"]
WOOD = RUBBER_ON["wood"]


# ------------------------------------------------------------------------------------------ table
@pytest.mark.parametrize("key", sorted(RUBBER_ON))
def test_every_pair_is_sourced_and_consistent(key):
    pair = RUBBER_ON[key]
    assert pair.surface == key
    assert 0.0 < pair.mu_kinetic <= pair.mu_static
    assert pair.mu_static_range[0] <= pair.mu_static <= pair.mu_static_range[1]
    assert pair.mu_kinetic_range[0] <= pair.mu_kinetic <= pair.mu_kinetic_range[1]
    assert len(pair.source) > 20 and len(pair.note) > 10


def test_a_pair_outside_its_own_range_or_kinetic_above_static_is_rejected():
    with pytest.raises(ValueError, match="mu_kinetic <= mu_static"):
        FrictionPair("x", 0.5, 0.6, (0.4, 0.7), (0.4, 0.7), "s", "n")
    with pytest.raises(ValueError, match="outside its range"):
        FrictionPair("x", 0.9, 0.6, (0.4, 0.7), (0.4, 0.7), "s", "n")


def test_segment_labels_map_to_table_keys_and_unknown_names_fail_clearly():
    assert set(SEGMENT_SURFACES.values()) <= set(RUBBER_ON)
    assert DEFAULT_SURFACE in RUBBER_ON
    with pytest.raises(ValueError, match="unknown surface 'ice'"):
        friction_pair("ice")
    with pytest.raises(ValueError, match="'lava' has no friction pair"):
        surface_for_segment("lava")


def test_testbed_segments_get_their_materials_and_carpet_elsewhere():
    surfaces = SurfaceMap.for_terrain(TestbedTerrain())
    by_segment = {s.name: surfaces.pair_at(0.5 * (s.x_min_m + s.x_max_m), 0.0).surface
                  for s in TestbedTerrain().segments}
    assert by_segment == {"A": "wood", "B": "pebbles", "C": "pebbles", "D": "river_stones"}
    assert surfaces.pair_at(0.0, 0.0) is CARPET  # the start pad
    assert surfaces.pair_at(1.0, 5.0) is CARPET  # beside the segments
    assert SurfaceMap.for_terrain(object()).pair_at(3.0, 0.0) is CARPET  # no segments at all


# ----------------------------------------------------------------------------------------- switch
def _step(model, contact, speed, xy=(0.0, 0.0)):
    n = len(model.sliding)
    return model.update(np.full(n, contact), np.full(n, speed), np.tile(xy, (n, 1))).copy()


def test_switch_follows_the_hysteresis_band():
    h = SlipHysteresis(slide_above_mps=0.005, stick_below_mps=0.001)
    model = StickSlipFriction(SurfaceMap(CARPET), h, n_feet=1)
    # (in contact, tangential speed) -> expected state after the update
    cases = [(True, 0.0, False), (True, 0.004, False), (True, 0.006, True), (True, 0.003, True),
             (True, 0.001, True), (True, 0.0009, False), (True, 0.004, False), (True, 0.02, True),
             (False, 0.02, False), (True, 0.004, False)]
    for contact, speed, sliding in cases:
        mu = _step(model, contact, speed)
        assert model.sliding[0] == sliding, (contact, speed)
        assert mu[0] == (CARPET.mu_kinetic if sliding else CARPET.mu_static)


def test_switch_takes_the_pair_under_each_foot_and_resets():
    surfaces = SurfaceMap(CARPET, [_Region(1.0, 2.0, 0.5, WOOD)])
    model = StickSlipFriction(surfaces, n_feet=3)
    xy = np.array([[0.0, 0.0], [1.5, 0.2], [1.5, 0.9]])  # carpet, wood, beside the wood
    mu = model.update(np.ones(3, bool), np.array([0.0, 0.1, 0.1]), xy)
    np.testing.assert_array_equal(mu, [CARPET.mu_static, WOOD.mu_kinetic, CARPET.mu_kinetic])
    model.reset()
    assert not model.sliding.any()


def test_fixed_friction_never_changes_its_coefficient_but_reports_sliding():
    model = FixedFriction(0.95, n_feet=2)
    for speed in (0.0, 0.1, 0.0):
        assert np.all(_step(model, True, speed) == 0.95)
    assert not model.sliding.any()
    _step(model, True, 0.1)
    assert model.sliding.all()
    with pytest.raises(ValueError):
        FixedFriction(0.0)


def test_hysteresis_band_must_be_ordered():
    with pytest.raises(ValueError):
        SlipHysteresis(slide_above_mps=0.001, stick_below_mps=0.002)


# ------------------------------------------------------------------------------------- slip speed
def _point(link, pos, normal=(0.0, 0.0, 1.0), body_b=7):
    """A PyBullet contact point tuple with the fields foot_slip_speeds reads."""
    return (0, 1, body_b, link, -1, pos, pos, normal, 0.0, 10.0, 0.0, (1, 0, 0), 0.0, (0, 1, 0))


def _state(com, v, w):
    return (com, (0, 0, 0, 1), (0, 0, 0), (0, 0, 0, 1), com, (0, 0, 0, 1), v, w)


def test_slip_speed_is_the_tangential_contact_point_velocity():
    slot = {10: 0, 11: 1}
    # foot 0: moves 0.3 m/s along x and 0.2 m/s into the ground (normal part dropped)
    # foot 1: rolls without slipping: v = 0.02 m/s along x, w = -1 rad/s about y at 0.02 m above contact
    states = [_state((0, 0, 0.02), (0.3, 0.0, -0.2), (0, 0, 0)), _state((1, 0, 0.02), (0.02, 0, 0), (0, 1.0, 0))]
    points = [_point(10, (0, 0, 0)), _point(11, (1, 0, 0)), _point(99, (5, 5, 0))]  # 99: not a foot
    contact, speed = foot_slip_speeds(points, 1, slot, states, lambda body, p: (0.0, 0.0, 0.0))
    np.testing.assert_array_equal(contact, [True, True])
    np.testing.assert_allclose(speed, [0.3, 0.0], atol=1e-12)


def test_slip_speed_is_relative_to_a_moving_body_and_skips_self_contact():
    states = [_state((0, 0, 0.02), (0.1, 0.05, 0.0), (0, 0, 0))]
    moving = foot_slip_speeds([_point(10, (0, 0, 0))], 1, {10: 0}, states, lambda body, p: (0.1, 0.0, 0.0))
    assert moving[1][0] == pytest.approx(0.05)
    itself = foot_slip_speeds([_point(10, (0, 0, 0), body_b=1)], 1, {10: 0}, states, lambda body, p: (0, 0, 0))
    assert not itself[0][0] and itself[1][0] == 0.0


# ------------------------------------------------------------------------------------ in Bullet
class _Sled:
    """A 1 kg plate on four 2 cm rubber sphere 'foot' links, on a plane tilted by ``angle_deg`` about y."""

    CORNERS = [[0.1, 0.1, -0.02], [0.1, -0.1, -0.02], [-0.1, 0.1, -0.02], [-0.1, -0.1, -0.02]]  # tips at 68 deg

    def __init__(self, model, angle_deg: float, push_mps: float = 0.0):
        self.c = BulletClient(connection_mode=pybullet.DIRECT)
        c, a = self.c, math.radians(angle_deg)
        c.setGravity(0, 0, -9.81)
        c.setPhysicsEngineParameter(fixedTimeStep=0.001)
        quat = c.getQuaternionFromEuler([0, a, 0])
        plane = c.createMultiBody(0, c.createCollisionShape(pybullet.GEOM_PLANE), baseOrientation=quat)
        c.changeDynamics(plane, -1, lateralFriction=1.0, restitution=0.0)
        box = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.11, 0.11, 0.005])
        ball = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=0.02)
        normal = np.array([math.sin(a), 0.0, math.cos(a)])
        n = len(self.CORNERS)
        self.body = c.createMultiBody(1.0, box, basePosition=list(0.04 * normal), baseOrientation=quat,
                                      linkMasses=[0.05] * n, linkCollisionShapeIndices=[ball] * n,
                                      linkVisualShapeIndices=[-1] * n, linkPositions=self.CORNERS,
                                      linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
                                      linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
                                      linkJointTypes=[pybullet.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 0]] * n)
        for link in range(n):
            c.changeDynamics(self.body, link, rollingFriction=0.0, spinningFriction=0.0, restitution=0.0)
        self.driver = FootContactDriver(c, self.body, list(range(n)), [plane], model, 0.001)
        self.driver.held = True
        for _ in range(300):  # settle held by hand: feet stick
            c.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
            c.stepSimulation()
            self.driver.update()
        self.driver.held = False
        downhill = np.array([math.cos(a), 0.0, -math.sin(a)])
        c.resetBaseVelocity(self.body, list(push_mps * downhill), [0, 0, 0])

    def slide_after(self, seconds: float) -> float:
        start = np.array(self.c.getBasePositionAndOrientation(self.body)[0])
        for _ in range(int(seconds / 0.001)):
            self.c.stepSimulation()
            self.driver.update()
        moved = np.linalg.norm(np.array(self.c.getBasePositionAndOrientation(self.body)[0]) - start)
        self.c.disconnect()
        return float(moved)


PAIR = FrictionPair("test", 1.2, 0.8, (1.2, 1.2), (0.8, 0.8), "test pair", "between tan 38.7 and tan 50.2 deg")


def test_in_bullet_a_resting_foot_holds_on_an_incline_steeper_than_atan_mu_kinetic():
    sled = _Sled(StickSlipFriction(SurfaceMap(PAIR), n_feet=4), angle_deg=45.0)
    assert sled.slide_after(1.0) < 2e-3
    assert np.all(sled.driver.mu == 1.2)  # the engine got mu_static


def test_in_bullet_a_sliding_foot_keeps_sliding_at_mu_kinetic_on_the_same_incline():
    sled = _Sled(StickSlipFriction(SurfaceMap(PAIR), n_feet=4), angle_deg=45.0, push_mps=0.2)
    # sliding at mu_k = 0.8 < tan 45: accelerates at g (sin 45 - 0.8 cos 45) = 1.39 m/s^2
    assert sled.slide_after(0.5) > 0.2 * 0.5 + 0.5 * 1.0 * 0.5**2
    assert sled.driver.sliding.all() and np.all(sled.driver.mu == 0.8)


def test_in_bullet_a_pushed_foot_stops_again_where_atan_mu_kinetic_exceeds_the_incline():
    sled = _Sled(StickSlipFriction(SurfaceMap(PAIR), n_feet=4), angle_deg=30.0, push_mps=0.2)
    moved = sled.slide_after(1.0)  # decelerates at g (0.8 cos 30 - sin 30) = 1.9 m/s^2: stops within ~1.1 cm
    assert 2e-3 < moved < 3e-2
    np.testing.assert_allclose(sled.driver.slip_path_m, moved, rtol=0.1)  # the feet slid, none rolled
    assert not sled.driver.sliding.any() and np.all(sled.driver.mu == 1.2)


def test_in_bullet_fixed_friction_slides_off_where_mu_static_would_have_held():
    sled = _Sled(FixedFriction(0.95, n_feet=4), angle_deg=45.0, push_mps=0.0)
    assert sled.slide_after(1.0) > 0.05  # tan 45 = 1 > 0.95
