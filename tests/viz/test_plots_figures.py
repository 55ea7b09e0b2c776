"""The plot functions the tutorials use work in both modes: without a path they return the Figure (for a
notebook: nothing saved, no pyplot figure left open), with a path they write the PNG and return its Path,
and both modes draw the same picture (saving is one thin step after the one drawing function)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.image import imread  # noqa: E402

from weaver_sandbox.studies.bus_comparison import RunRecord  # noqa: E402
from weaver_sandbox.viz import plots  # noqa: E402
from weaver_sandbox.viz.bus_comparison import plot_comparison  # noqa: E402
from weaver_sandbox.viz.output import save_figure  # noqa: E402
from weaver_sandbox.viz.schedule_plots import plot_stiffness_schedule  # noqa: E402


def series(seed: int = 0, n: int = 200, dt: float = 0.05) -> dict[str, np.ndarray]:
    """A short synthetic walk along x0: every column the figures below read, in SI units."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    pos = np.column_stack([0.1 * t, np.zeros(n), np.full(n, 0.15)])
    rpy = np.column_stack([0.02 * np.sin(2 * np.pi * t), 0.01 * np.cos(2 * np.pi * t), np.zeros(n)])
    contact = (np.arange(6)[None, :] % 2) == ((t[:, None] % 1.0) < 0.5)
    feet = np.broadcast_to(np.array([0.2, 0.2, -0.15]), (n, 6, 3)) + 0.01 * rng.standard_normal((n, 6, 3))
    q = 0.1 * rng.standard_normal((n, 6, 5))
    return {"t_s": t, "body_pos_m": pos, "body_rpy_rad": rpy, "imu_roll_rad": rpy[:, 0], "imu_pitch_rad": rpy[:, 1],
            "contact": contact, "foot_body_fk_m": feet, "foot_world_m": feet + pos[:, None, :],
            "servo_power_w": 100.0 + rng.standard_normal(n), "torque_true_nm": rng.standard_normal((n, 6, 5)),
            "c_virt_n_per_m": np.linspace(2000.0, 1000.0, n), "ra_sched_m": np.linspace(0.0, 0.01, n),
            "q_rad": q, "q_goal_rad": q + 0.01}


SUMMARY = {"mean_power_w": 120.0, "mean_velocity_mps": 0.1, "cot": 15.0}
BUS = {"rise_ratio": 1.0, "max_path_gap_m": 0.01, "direct": {"tracking_rms_deg": 1.0},
       "bus": {"tracking_rms_deg": 1.2, "tick_rate_hz": 38.0}}
GROUPS = {"a": [series(0)], "b": [series(1), series(2)]}
#: name -> call(path): every public plot function the tutorials use (and the rest of viz/plots.py).
CASES = {
    "roll_pitch": lambda p: plots.plot_roll_pitch(GROUPS, p, title="t"),
    "phase_planes": lambda p: plots.plot_phase_planes(GROUPS, p),
    "testbed_cot": lambda p: plots.plot_testbed_cot(GROUPS, p, bin_edges_m=np.linspace(0.0, 1.0, 6)),
    "foot_trajectories": lambda p: plots.plot_foot_trajectories(series(), p),
    "joint_torques": lambda p: plots.plot_joint_torques(series(), p),
    "metric_comparison": lambda p: plots.plot_metric_comparison({"a": [SUMMARY], "b": [SUMMARY, SUMMARY]}, p,
                                                                paper={"a": {"cot": (15.2, 1.0)}}),
    "stiffness_schedule": lambda p: plot_stiffness_schedule(GROUPS, p, bin_edges_m=np.linspace(0.0, 1.0, 6)),
    "bus_comparison": lambda p: plot_comparison(RunRecord("direct", series(0), 38.0, 1.0),
                                                RunRecord("bus", series(1), 38.0, 1.0), BUS, p),
}


@pytest.mark.parametrize("name", CASES)
def test_without_a_path_the_figure_comes_back_and_nothing_is_written(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = plt.get_fignums()
    fig = CASES[name](None)
    assert isinstance(fig, Figure) and fig.axes and any(ax.has_data() for ax in fig.axes)
    assert plt.get_fignums() == before, "a notebook figure must not stay open in pyplot (it would show twice)"
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("name", CASES)
def test_with_a_path_the_png_is_written_and_its_path_returned_the_same_picture(name, tmp_path):
    before = plt.get_fignums()
    path = CASES[name](tmp_path / "sub" / f"{name}.png")
    assert isinstance(path, Path) and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plt.get_fignums() == before
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")], "temporary file left behind"
    dpi = 110 if name == "bus_comparison" else 120  # each function keeps the resolution it always had
    again = save_figure(CASES[name](None), tmp_path / "again.png", dpi=dpi)
    assert np.array_equal(imread(path), imread(again)), "the Figure and the file must be the same drawing"


def test_a_returned_figure_shows_as_an_image_in_a_jupyter_kernel():
    """In a fresh kernel that never touched pyplot, the Figure a plot function returns renders as PNG."""
    pytest.importorskip("ipykernel")
    nbformat = pytest.importorskip("nbformat")
    from nbclient import NotebookClient

    code = ("import numpy as np\nfrom weaver_sandbox.viz import plots\nt = np.arange(10.0)\n"
            "plots.plot_roll_pitch({'run': [{'t_s': t, 'body_rpy_rad': np.zeros((10, 3))}]})")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    NotebookClient(nb, kernel_name="python3", timeout=120).execute()
    assert "image/png" in nb.cells[0].outputs[0]["data"]


def test_metric_comparison_axes_start_at_zero_for_positive_metrics():
    """Issue 28 item 7: CoT 13.4 against 13.7 must not look like a factor of two."""
    from weaver_sandbox.viz.plots import plot_metric_comparison

    runs = {"a": [{"cot": 13.4, "mean_power_w": 85.0, "mean_velocity_mps": 0.09}],
            "b": [{"cot": 13.7, "mean_power_w": 86.0, "mean_velocity_mps": 0.088}]}
    fig = plot_metric_comparison(runs)
    assert [ax.get_ylim()[0] for ax in fig.axes] == [0.0, 0.0, 0.0]
