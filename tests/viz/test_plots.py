"""Every plot function writes a readable, non-empty PNG from synthetic runs, without leaking figures."""

import sys

import numpy as np
import pytest
from matplotlib.image import imread

from weaver_sandbox.core import metrics as mt
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.viz import plots

SEGMENTS = {"A": (0.0, 1.0), "B": (1.0, 1.6), "C": (1.6, 2.2), "D": (2.2, 3.0)}


def synthetic_run(seed=0, v=0.1, duration=30.0, dt=0.02, wobble=1.0, stuck_at=None):
    """A tripod walk along x0 with swing arcs, body wobble, terrain-like foot heights and torques."""
    rng = np.random.default_rng(seed)
    t = np.arange(0, duration, dt)
    n = len(t)
    x = v * t if stuck_at is None else np.minimum(v * t, stuck_at)
    phase = (t % 1.0) / 0.5  # 0..2: first half tripod a swings, second half tripod b
    tripod_b = np.array([1, 0, 1, 0, 1, 0], dtype=bool)
    contact = np.where(phase[:, None] < 1.0, tripod_b[None], ~tripod_b[None])
    s = np.where(phase < 1.0, phase, phase - 1.0)[:, None]  # 0..1 within the half cycle
    swing_x = np.where(contact, 0.05 - 0.1 * s, -0.05 + 0.1 * s)
    nominal = np.array([[0.25, 0.2], [0.0, 0.3], [-0.25, 0.2], [0.25, -0.2], [0.0, -0.3], [-0.25, -0.2]])
    terrain = 0.02 * wobble * np.sin(3.0 * (x[:, None] + nominal[None, :, 0]))
    z = np.where(contact, -0.15 + terrain, -0.15 + terrain + 0.05 * np.sin(np.pi * s))
    foot_body = np.stack([nominal[None, :, 0] + swing_x, np.broadcast_to(nominal[:, 1], (n, 6)), z], axis=-1)
    pos = np.column_stack([x, 0.005 * np.sin(2 * np.pi * t), np.full(n, 0.15)])
    rpy = np.column_stack([wobble * 0.03 * np.sin(2 * np.pi * t + 0.3) + 0.002 * rng.standard_normal(n),
                           wobble * 0.02 * np.cos(2 * np.pi * t) + 0.002 * rng.standard_normal(n), np.zeros(n)])
    feet_world = foot_body + pos[:, None, :]
    stall = mt.stall_torque_nm(WEAVER)
    tau = (0.5 * stall * np.sin(2 * np.pi * t[:, None, None] + np.arange(6)[None, :, None])
           + 0.1 * rng.standard_normal((n, 6, 5)))
    tau[:, 1, 2] = np.clip(1.3 * stall[2] * np.sin(2 * np.pi * t), -stall[2], stall[2])  # saturates
    return {
        "t_s": t, "body_pos_m": pos, "body_rpy_rad": rpy, "imu_roll_rad": rpy[:, 0], "imu_pitch_rad": rpy[:, 1],
        "foot_body_fk_m": foot_body, "foot_world_m": feet_world, "contact": contact,
        "servo_power_w": 110.0 + 10 * rng.standard_normal(n) + 20 * wobble * (x > 2.2),
        "torque_true_nm": tau, "torque_est_nm": tau * 1.05,
    }


@pytest.fixture(scope="module")
def groups():
    imp = [synthetic_run(seed=s, v=0.1, wobble=0.5) for s in range(4)]
    pos = [synthetic_run(seed=10, v=0.12, wobble=1.5, stuck_at=0.8),
           synthetic_run(seed=11, v=0.12, wobble=1.5, duration=25.0)]
    return {"impedance + inclination": imp, "position": pos}


def check_png(path, min_px=(400, 300)):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    img = imread(path)
    assert img.shape[1] >= min_px[0] and img.shape[0] >= min_px[1]
    assert img[..., :3].std() > 0.05  # not a blank canvas
    assert not list(path.parent.glob(".*.tmp"))  # the atomic write left no temporary file


def test_roll_pitch(tmp_path, groups):
    out = plots.plot_roll_pitch(groups, tmp_path / "roll_pitch.png")
    assert out == tmp_path / "roll_pitch.png"
    check_png(out)
    check_png(plots.plot_roll_pitch({"one": groups["position"][:1]}, tmp_path / "imu.png", source="imu"))
    with pytest.raises(ValueError, match="source"):
        plots.plot_roll_pitch(groups, tmp_path / "bad.png", source="gps")


def test_phase_planes_per_segment(tmp_path, groups):
    check_png(plots.plot_phase_planes(groups, tmp_path / "phase.png"))
    out = plots.plot_phase_planes(groups, tmp_path / "phase_segments.png",
                                  segments={"A": SEGMENTS["A"], "B-C-D": (1.0, 3.0)})
    check_png(out, min_px=(1000, 900))  # two rows


def test_angle_rate():
    t = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(plots.angle_rate_rad_s(t, 0.3 * t), 0.3)


def test_testbed_cot_with_stuck_run(tmp_path, groups):
    edges = np.linspace(0.0, 3.0, 31)
    out = plots.plot_testbed_cot(groups, tmp_path / "fig12.png", bin_edges_m=edges, segments=SEGMENTS)
    check_png(out)
    # the stuck position run really has an infinite bin, which the plot must survive
    stuck = plots._run_cot_along_x(groups["position"][0], edges, WEAVER, mt.ELECTRONICS_POWER_W)
    assert np.isinf(stuck).any()


def test_finite_mean_std_ignores_inf_and_empty():
    rows = np.array([[1.0, np.inf, np.nan], [3.0, 2.0, np.nan]])
    mean, std = plots._finite_mean_std(rows)
    np.testing.assert_allclose(mean[:2], [2.0, 2.0])
    np.testing.assert_allclose(std[:2], [1.0, 0.0])
    assert np.isnan(mean[2])


def test_foot_trajectories(tmp_path, groups):
    check_png(plots.plot_foot_trajectories(groups["impedance + inclination"][0], tmp_path / "feet.png"))
    check_png(plots.plot_foot_trajectories(groups["position"][0], tmp_path / "feet_2.png", legs=[1, 4],
                                           t_range=(2.0, 6.0)))


def test_joint_torques(tmp_path, groups):
    check_png(plots.plot_joint_torques(groups["position"][1], tmp_path / "torques.png"))
    check_png(plots.plot_joint_torques(groups["position"][1], tmp_path / "torques_est.png", key="torque_est_nm"))


def test_metric_comparison_with_paper(tmp_path, groups):
    summaries = {name: [mt.summarize(r) for r in runs] for name, runs in groups.items()}
    summaries["position"][0]["cot"] = "inf"  # a stuck run
    paper = {"position": {"mean_power_w": (124.2, 8.5), "mean_velocity_mps": (0.119, 0.0051), "cot": (15.2, 1.25)},
             "impedance + inclination": {"mean_power_w": (132.4, 9.5), "mean_velocity_mps": (0.103, 0.0035),
                                         "cot": (18.1, 1.61)}}
    check_png(plots.plot_metric_comparison(summaries, tmp_path / "compare.png", paper=paper))
    check_png(plots.plot_metric_comparison(summaries, tmp_path / "compare_2.png",
                                           metrics=("roll_var_rad2", "nesm_mean_m")))
    vals, n_inf = plots._values(summaries["position"], "cot")
    assert n_inf == 1 and vals.size == 1


def test_no_pyplot_figures_left_open(tmp_path, groups):
    plots.plot_roll_pitch(groups, tmp_path / "x.png")
    if "matplotlib.pyplot" in sys.modules:
        assert sys.modules["matplotlib.pyplot"].get_fignums() == []
