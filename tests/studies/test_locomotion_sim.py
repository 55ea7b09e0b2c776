"""Headless integration: the controller stack walks, climbs, stands on slopes and meets a block in
PyBullet, through ``runner.run_scenario`` with scenario overrides (issue 4, "Headless integration").

Everything is judged from ground truth: body pose from the engine, tarsus directions from the
PyBullet link frames (tarsus joint -> foot tip), cross-checked against forward kinematics of the true
joint angles composed with the true body pose.
"""

import math

import numpy as np
import pybullet
import pytest

from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.core.kinematics import body_from_coxa, rotation_rpy, tarsus_direction
from weaver_sandbox.core.robot import N_JOINTS, N_LEGS
from weaver_sandbox.studies.runner import run_scenario
from weaver_sandbox.studies.session import Simulation

RATE = 38.0


def tilt_deg(rpy: np.ndarray) -> np.ndarray:
    """Angle (deg) between body z1 and world up for rows of (roll, pitch, yaw)."""
    return np.degrees(np.arccos(np.clip(np.cos(rpy[..., 0]) * np.cos(rpy[..., 1]), -1.0, 1.0)))


# --- walking on flat ground ---------------------------------------------------------------------


@pytest.mark.slow
def test_tripod_position_walks_a_metre_in_15_s_without_falling():
    """0.1 m/s commanded for 15 s (1 s ramps at start and end): >= 1 m along the start heading."""
    sc = load_scenario("flat", ["duration_s=15", "controller.leg=position", "gait.pattern=tripod",
                                "command.forward_mps=0.1", "controller.inclination=false"])
    res = run_scenario(sc)
    s = res.series
    assert res.status == "completed", res.message
    assert s["t_s"][-1] == pytest.approx(15.0, abs=1.5 / RATE)
    assert res.metrics["distance_m"] >= 1.0
    # straight: relative to where it was set down (the start pose varies by a few cm and deg per seed)
    drift_m = s["body_pos_m"][-1, 1] - s["body_pos_m"][0, 1]
    turn_deg = math.degrees(s["body_rpy_rad"][-1, 2] - s["body_rpy_rad"][0, 2])
    assert abs(drift_m) < 0.05 and abs(turn_deg) < 3.0
    assert tilt_deg(s["body_rpy_rad"]).max() < 5.0
    assert s["body_pos_m"][:, 2].min() > 0.12  # the body never sags toward the ground (0.15 m nominal)
    assert s["contact"][s["t_s"] > 2.0].sum(axis=1).min() >= 3  # a tripod is always down


def test_wave_gait_walks_with_five_feet_down_most_of_the_time():
    sc = load_scenario("flat", ["duration_s=8", "gait.pattern=wave", "command.forward_mps=0.06"])
    res = run_scenario(sc)
    s = res.series
    assert res.status == "completed", res.message
    # 0.06 m/s for ~7 s: clearly forward (the exact figure is not the point here)
    assert res.metrics["distance_m"] > 0.25
    assert tilt_deg(s["body_rpy_rad"]).max() < 5.0
    feet = s["contact"][s["t_s"] > 2.0].sum(axis=1)
    assert feet.min() >= 4 and np.mean(feet >= 5) > 0.7


# --- climbing -------------------------------------------------------------------------------------


@pytest.mark.slow
def test_impedance_and_inclination_walk_up_slope_20():
    """slope_20: 0.6 m run-up, then 20 deg up. In 20 s the robot reaches the incline and climbs it:
    the body rises with the ground it walks on, pitched nose-up by (1 - k_p1) 20 deg, and does not fall."""
    sc = load_scenario("slope_20", ["duration_s=20"])
    assert sc.controller.leg == "impedance" and sc.controller.inclination
    res = run_scenario(sc)
    s = res.series
    assert res.status in ("completed", "goal_reached"), res.message
    x, z = s["body_pos_m"][:, 0], s["body_pos_m"][:, 2]
    run_up, angle = sc.terrain.run_up_m, sc.terrain.angle_rad
    assert x[-1] > run_up + 0.5  # well onto the incline
    rise = z[-1] - z[0]
    assert rise > 0.15
    assert rise == pytest.approx((x[-1] - run_up) * math.tan(angle), rel=0.25)  # it climbs, not slides
    on_slope = x > run_up + 0.3
    pitch = np.degrees(s["body_rpy_rad"][on_slope, 1])
    assert np.median(pitch) == pytest.approx(-(1 - 0.35) * 20.0, abs=2.0)  # eq. (16): body partly levelled
    assert tilt_deg(s["body_rpy_rad"]).max() < 25.0
    roll = np.degrees(np.abs(s["body_rpy_rad"][:, 0]))
    assert roll.max() < 8.0  # ~6 deg at the foot of the incline, where the feet are on two planes
    assert np.median(roll[x > run_up + 0.5]) < 1.0


# --- inclination: tarsi vertical on slopes of any heading -----------------------------------------


def tarsus_angles_from_links(robot) -> np.ndarray:
    """(6,) angle (deg) between each tarsus (tarsus joint -> foot tip, PyBullet link frames) and world down."""
    c, body = robot.client, robot.robot_id
    tarsus_links = [robot.joint_indices[leg * N_JOINTS + 4] for leg in range(N_LEGS)]
    origin = np.array([s[4] for s in c.getLinkStates(body, tarsus_links, computeForwardKinematics=True)])
    foot = np.array([s[4] for s in c.getLinkStates(body, robot.foot_links, computeForwardKinematics=True)])
    d = foot - origin
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(-d[:, 2], -1.0, 1.0)))


def tarsus_angles_from_fk(q_rad: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """The same from FK of joint angles q (6, 5) composed with the body attitude."""
    d = np.einsum("ij,ljk,lk->li", rotation_rpy(*rpy), body_from_coxa()[:, :3, :3], tarsus_direction(q_rad))
    return np.degrees(np.arccos(np.clip(-d[:, 2], -1.0, 1.0)))


def stand_on_slope(angle_deg: float, heading_deg: float, leg: str = "position", duration_s: float = 4.0,
                   extra: tuple[str, ...] | list[str] = ()):
    """incline_static with the given slope; mean tarsus angles (links and FK) and attitude over the last second."""
    sc = load_scenario("incline_static", [f"terrain.angle_deg={angle_deg}", f"terrain.heading_deg={heading_deg}",
                                          f"duration_s={duration_s}", f"controller.leg={leg}",
                                          "controller.inclination=true", *extra])
    n_ticks = int(math.ceil(duration_s * RATE - 1e-9))
    links, fk, goal_fk = [], [], []

    def hook(robot, i):
        if i >= n_ticks - int(RATE):
            truth = robot.ground_truth()
            links.append(tarsus_angles_from_links(robot))
            fk.append(tarsus_angles_from_fk(truth.q_rad, truth.body_rpy_rad))
            goal_fk.append(tarsus_angles_from_fk(robot.servos.goal_rad.reshape(N_LEGS, N_JOINTS), truth.body_rpy_rad))

    res = run_scenario(sc, frame_hook=hook)
    return res, np.mean(links, axis=0), np.mean(fk, axis=0), np.mean(goal_fk, axis=0)


SLOPE_CASES = [
    pytest.param(a, h, marks=[] if (a, h) in ((20, 45), (30, 90)) else [pytest.mark.slow], id=f"{a}deg-heading{h}")
    for a in (10, 20, 30) for h in (0, 45, 90, 180)
]


@pytest.mark.parametrize("angle_deg, heading_deg", SLOPE_CASES)
def test_inclination_keeps_the_tarsi_vertical_on_slopes(angle_deg, heading_deg):
    """Standing, position legs + inclination (eqs. 15-19): every tarsus within 2 deg of world vertical,
    the body tilted back toward level by k_1 = 0.35 of the slope about the slope's own axis."""
    res, links, fk, goal = stand_on_slope(angle_deg, heading_deg)
    assert res.status == "completed", res.message
    np.testing.assert_allclose(links, fk, atol=0.2)  # the two measurements agree
    assert goal.max() < 1.0  # what the controller commanded, under the true body attitude
    rpy = res.series["body_rpy_rad"][-1]
    assert tilt_deg(rpy) == pytest.approx((1 - 0.35) * angle_deg, abs=1.0)
    # body z1 leans like the ground normal does: away from the ascent direction
    z1 = rotation_rpy(*rpy)[:, 2]
    ascent = math.radians(heading_deg) + res.series["body_rpy_rad"][0, 2]
    lean = math.degrees(math.atan2(-z1[1], -z1[0])) - math.degrees(ascent)
    assert abs((lean + 180.0) % 360.0 - 180.0) < 8.0
    assert links.max() <= 2.0, f"tarsus angles to vertical {np.round(links, 2)} deg"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_impedance_and_inclination_keep_the_tarsi_vertical_on_a_20_deg_diagonal_slope(seed):
    """Impedance legs stay near vertical. With the paper's constant pre-stress (weight/6 per leg) the legs
    that carry less than that on a diagonal slope yield: the worst tarsus is 2.25-2.40 deg off at seeds
    0-2 (measured; the exact static share gives 1.97, position legs 0.78 at seed 0). Needs the leg
    weight compensated in the force estimate (without it the worst tarsus was 3.0 deg off) and no lag
    in the force path (a 20 ms force filter made six standing legs chatter)."""
    res, links, _, goal = stand_on_slope(20, 45, leg="impedance", extra=[f"seed={seed}"])
    # commanded tarsus angle under the true attitude: 1.2-1.3 deg with the present defaults (time scale 3,
    # constant pre-stress, BAM gearbox friction; measured, seeds 0-2), within the docstring's 2 deg
    assert res.status == "completed" and goal.max() < 2.0
    assert links.max() <= 2.6, f"tarsus angles to vertical {np.round(links, 2)} deg"
    last = res.series["t_s"] > res.series["t_s"][-1] - 1.0
    assert res.series["contact"][last].all()  # no foot lifts (the chattering loop lifted two)


# --- obstacle reflex: lift-off is no obstacle ------------------------------------------------------


def _run_with_controller(sc, block=None):
    """The scenario's run (a session stepped to its end) with the controller kept (its reflex flags per
    tick) and an optional fixed box {"half": (3,), "centre": (3,)} placed at the first tick."""
    reflex = []

    def hook(robot, i):
        if block is not None and i == 0:
            c = robot.client
            shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=block["half"])
            c.changeDynamics(c.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape,
                                               basePosition=block["centre"]), -1, lateralFriction=1.0)
        reflex.append(sim.controller.leg.reflex.copy())

    with Simulation(sc, frame_hook=hook) as sim:
        sim.reset()
        while not sim.done:
            sim.step()
    res = sim.result()
    kept = {"ctrl": sim.controller}
    return res, kept["ctrl"].leg, np.array(reflex)


@pytest.mark.slow
def test_obstacle_reflex_stays_quiet_on_flat_ground_and_fires_when_a_swing_hits_a_block():
    """Flat floor, impedance, tripod at 0.1 m/s: no reflex in 10 s (~60 swings; it fired on 24, at
    swing progress 0, before the detector waited for lift-off). A 8 cm wall across the front-left
    foot's path, halfway through one of its swings: the reflex fires on that leg, in that swing."""
    sc = load_scenario("flat", ["duration_s=10", "controller.leg=impedance"])
    res, leg, _ = _run_with_controller(sc)
    s = res.series
    assert res.status == "completed" and res.metrics["distance_m"] > 0.7
    swings = int((s["contact"][:-1] & ~s["contact"][1:]).sum())
    assert swings >= 50 and leg.n_reflex <= 1, (swings, leg.n_reflex)
    # the wall: between lift-off and touchdown of the front-left swing that starts after 2.4 s
    contact, foot, t = s["contact"][:, 0], s["foot_world_m"][:, 0], s["t_s"]
    lift = np.flatnonzero(contact[:-1] & ~contact[1:]) + 1
    lift = lift[t[lift] > 2.4][0]
    down = lift + np.flatnonzero(contact[lift:])[0]
    x0 = 0.5 * (foot[lift, 0] + foot[down, 0])
    block = {"half": [0.01, 0.03, 0.04], "centre": [x0 + 0.01, foot[down, 1], 0.04]}
    sc = load_scenario("flat", ["duration_s=3.5", "controller.leg=impedance"])
    res, leg, reflex = _run_with_controller(sc, block)
    onset = np.argwhere(reflex[1:] & ~reflex[:-1]) + [1, 0]
    assert len(onset) >= 1 and onset[0, 1] == 0, onset  # the front-left leg first
    assert lift <= onset[0, 0] < down  # in that swing
    assert res.series["contact"][onset[0, 0], 0]  # and its foot touches the wall then


# --- a block under the next touchdown -------------------------------------------------------------


def _walk(leg: str, block: dict | None, overrides: list[str]):
    sc = load_scenario("flat", [f"controller.leg={leg}", *overrides])

    def hook(robot, i):
        if block is not None and i == 0:  # far ahead of the feet at the first tick; the controller knows nothing
            c = robot.client
            shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=block["half"])
            body = c.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=block["centre"])
            c.changeDynamics(body, -1, lateralFriction=1.0)

    return run_scenario(sc, frame_hook=hook)


@pytest.mark.slow
def test_a_foot_meeting_an_unexpected_block_yields_with_impedance_instead_of_lifting_the_body():
    """Wave gait (five feet down, so the load split depends on the legs' compliance), 0.05 m/s. A 30 mm
    block is placed where the front-left foot would touch down at ~2.6 s (from a run without it: from
    the apex of the swing to 4 cm past the touchdown point, so the foot lands on top). Against each
    controller's own block-free run, the impedance leg retracts more and the body rises and tilts less.

    (In a tripod the three stance forces are fixed by statics whatever the legs' stiffness, so the
    pre-stressed impedance sees no excess force and cannot yield -- this needs a redundant stance.)"""
    overrides = ["duration_s=4", "gait.pattern=wave", "command.forward_mps=0.05"]
    free = {"position": _walk("position", None, overrides)}
    s = free["position"].series
    contact, foot = s["contact"][:, 0], s["foot_world_m"][:, 0]
    touchdowns = np.flatnonzero(contact[1:] & ~contact[:-1]) + 1
    k = touchdowns[s["t_s"][touchdowns] > 2.4][0]
    lift = touchdowns[touchdowns < k][-1]
    swing = np.arange(lift, k)[~contact[lift:k]]
    x0, x1, height = foot[swing[np.argmax(foot[swing, 2])], 0] + 0.005, foot[k, 0] + 0.04, 0.03
    block = {"half": [(x1 - x0) / 2, 0.04, height / 2], "centre": [(x0 + x1) / 2, foot[k, 1], height / 2]}
    t_td = s["t_s"][k]
    figures = {}
    for leg in ("position", "impedance"):
        base = free[leg] if leg in free else _walk(leg, None, overrides)
        hit = _walk(leg, block, overrides)
        assert hit.status == base.status == "completed"
        a, b = base.series, hit.series
        w = (a["t_s"] >= t_td - 0.2) & (a["t_s"] <= t_td + 0.6)
        assert b["foot_world_m"][w, 0, 2].max() > 0.9 * height  # it did step onto the block
        figures[leg] = {
            "body_rise_mm": 1e3 * np.mean(np.abs(b["body_pos_m"][w, 2] - a["body_pos_m"][w, 2])),
            "tilt_deg": np.mean(np.abs(tilt_deg(b["body_rpy_rad"][w]) - tilt_deg(a["body_rpy_rad"][w]))),
            "leg_yield_mm": 1e3 * np.mean(b["foot_body_fk_m"][w, 0, 2] - a["foot_body_fk_m"][w, 0, 2]),
        }
    pos, imp = figures["position"], figures["impedance"]
    assert pos["body_rise_mm"] > 3.0  # the block matters for the stiff legs
    assert imp["body_rise_mm"] < 0.75 * pos["body_rise_mm"], figures
    assert imp["tilt_deg"] < pos["tilt_deg"], figures
    assert imp["leg_yield_mm"] > pos["leg_yield_mm"] + 2.0, figures
