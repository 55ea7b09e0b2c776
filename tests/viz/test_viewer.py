"""``weaver view``: the export of a results folder, the one-file page, the command, and the page itself in a
real headless browser (Chromium from the system packages, driven by Playwright; D-180).

The browser test reads the link frames the page draws (``window.weaverViewer.linkPoses()``) at two slider
positions and compares them with the numpy core's forward kinematics of the recorded joint angles and body
pose (not the rounded numbers in the page), and takes a screenshot.
"""

from __future__ import annotations

import base64
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.core.kinematics import feet_in_body, transform_points, world_from_body
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.viz import viewer as vw

pytestmark = pytest.mark.sim
CHROMIUM = "/usr/bin/chromium"
#: Largest distance (m) between a link origin the page draws and the core's FK of the recorded row.
FK_TOLERANCE_M = 1e-3


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    """A 2 s flat run's results folder (series.csv, scenario.yaml, metrics.json, marker)."""
    out = tmp_path_factory.mktemp("view") / "flat"
    res = CliRunner().invoke(main, ["run", "flat", "--duration", "2", "--no-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out


@pytest.fixture(scope="module")
def columns(run_folder) -> dict[str, np.ndarray]:
    return vw.read_series(run_folder / "series.csv")


def test_frames_are_recorded_rows_thinned_to_the_frame_rate() -> None:
    t38 = np.arange(38 * 60) / 38.0  # a 60 s run at the 38 Hz control rate
    rows = vw.frame_rows(t38, 30.0)
    assert len(rows) == 30 * 60 and np.all(np.diff(rows) > 0)
    assert np.abs(t38[rows] - (np.arange(len(rows)) / 30.0)).max() <= 0.5 / 38
    t10 = np.arange(100) / 10.0
    assert np.array_equal(vw.frame_rows(t10, 30.0), np.arange(100))  # slower than the frame rate: every row


def test_link_frames_are_the_core_kinematics_and_match_the_simulated_feet(run_folder, columns) -> None:
    replay = vw.replay_from_columns(columns)
    frames = vw.link_frames_world(replay.body_pos_m, replay.body_rpy_rad, replay.q_rad)
    assert frames.shape == (len(replay.t_s), 6, 6, 4, 4)
    rpy = replay.body_rpy_rad
    feet = transform_points(world_from_body(replay.body_pos_m, rpy[:, 0], rpy[:, 1], rpy[:, 2])[:, None],
                            feet_in_body(replay.q_rad))
    assert np.allclose(frames[:, :, 5, :3, 3], feet, atol=1e-12)
    sim = np.stack([np.stack([_column(run_folder, f"foot_world_m_l{leg}_{a}") for a in "xyz"], axis=-1)
                    for leg in range(1, 7)], axis=1)[replay.rows]
    assert np.abs(sim - feet).max() < 1e-3  # the simulator's foot links agree with the FK of the sensed angles


def _column(folder: Path, name: str) -> np.ndarray:
    header = (folder / "series.csv").read_text().splitlines()[0].split(",")
    return np.loadtxt(folder / "series.csv", delimiter=",", skiprows=1, usecols=[header.index(name)])


def test_replay_data_holds_the_recorded_rows(run_folder, columns) -> None:
    data = vw.replay_data(run_folder)
    replay = vw.replay_from_columns(columns)
    assert len(data["t"]) == len(data["pos"]) == len(data["q"]) == len(data["contact"]) == len(replay.t_s)
    assert np.abs(np.array(data["q"]) - replay.q_rad.reshape(len(replay.t_s), -1)).max() <= 1e-6
    assert np.abs(np.array(data["pos"]) - replay.body_pos_m).max() <= 1e-6
    assert data["contact"][0] == "".join("1" if c else "0" for c in replay.contact[0])
    assert data["legs"] == [m.name for m in WEAVER.legs] and len(data["legs"]) == 6
    assert "<robot" in data["urdf"] and data["terrain"]["type"] == "flat"


@pytest.mark.parametrize(("name", "overrides", "relief_m"), [
    ("flat", [], (0.0, 0.0)), ("slope_20", [], (0.5, 3.0)), ("rubble", [], (0.02, 0.2)),
    ("testbed", [], (0.15, 0.2)), ("flat", ["terrain={type: blocks}"], (0.02, 0.2)),
])
def test_every_terrain_type_becomes_a_height_grid_without_pybullet(name, overrides, relief_m) -> None:
    scenario = load_scenario(name, overrides)
    grid = vw.terrain_grid(scenario, np.array([[0.0, 0.0], [1.0, 0.2]]))
    h = np.frombuffer(base64.b64decode(grid["heights_b64"]), "<i2").reshape(grid["ny"], grid["nx"]) * grid["scale_m"]
    assert grid["nx"] * grid["ny"] <= vw.MAX_TERRAIN_VERTICES and grid["cell_m"] >= vw.MIN_CELL_M
    assert relief_m[0] <= h.max() - h.min() <= relief_m[1] + 1e-9
    assert grid["x0"] <= -vw.PAD_M and grid["x0"] + grid["cell_m"] * (grid["nx"] - 1) >= 1.0 + vw.PAD_M


def test_the_export_imports_no_pybullet(run_folder) -> None:
    code = ("import sys; from weaver_sandbox.viz.viewer import replay_data; replay_data(sys.argv[1]); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pybullet'))")
    out = subprocess.run([sys.executable, "-c", code, str(run_folder)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_page_is_one_offline_file(run_folder) -> None:
    pytest.importorskip("meshcat")
    html = vw.page_html(vw.replay_data(run_folder))
    assert not re.search(r"<(link|img|iframe)\b|<script[^>]*\bsrc=", html, re.I), "the page loads nothing"
    assert html.lower().count("</script") == html.lower().count("<script")  # nothing ends a script early
    blob = re.search(r'<script id="weaver-data" type="application/json">(.*?)</script>', html, re.S).group(1)
    assert json.loads(blob)["name"] == "flat"


def test_the_command_writes_the_page_into_the_folder_and_its_marker(run_folder, tmp_path) -> None:
    pytest.importorskip("meshcat")
    folder = tmp_path / "copy"
    shutil.copytree(run_folder, folder)
    res = CliRunner().invoke(main, ["view", str(folder)])
    assert res.exit_code == 0, res.output
    page = folder / "view.html"
    assert str(page) in res.output and page.stat().st_size > 500_000
    marker = json.loads((folder / "weaver-result.json").read_text())
    assert marker["files"]["view.html"] == page.stat().st_size  # a later weaver run --out may replace it
    again = CliRunner().invoke(main, ["view", str(folder)])
    assert again.exit_code == 2 and "exists" in again.output and len(again.output.strip().splitlines()) == 1
    assert CliRunner().invoke(main, ["view", str(folder), "--overwrite"]).exit_code == 0
    rerun = CliRunner().invoke(main, ["run", "flat", "--duration", "0.3", "--no-plots", "--out", str(folder),
                                      "--overwrite"])
    assert rerun.exit_code == 0, rerun.output  # the folder holds only what weaver wrote, the page included


@pytest.mark.parametrize(("damage", "expected"), [
    ("missing", "does not exist"), ("no_series", "series.csv: no such file"),
    ("no_scenario", "scenario.yaml: no such file"), ("bad_csv", "series.csv: bad row"),
    ("no_columns", "series.csv: not a weaver series: no column"), ("empty", "has a header but no rows"),
])
def test_a_bad_folder_is_one_line_naming_the_file_exit_2(run_folder, tmp_path, damage, expected) -> None:
    folder = tmp_path / "bad"
    if damage != "missing":
        shutil.copytree(run_folder, folder)
    series = folder / "series.csv"
    if damage == "no_series":
        series.unlink()
    elif damage == "no_scenario":
        (folder / "scenario.yaml").unlink()
    elif damage == "bad_csv":
        lines = series.read_text().splitlines()
        series.write_text("\n".join([*lines[:5], lines[5].replace(",", ",x", 1)]) + "\n")
    elif damage == "no_columns":
        series.write_text("t_s,a\n0,1\n")
    elif damage == "empty":
        series.write_text(series.read_text().splitlines()[0] + "\n")
    res = CliRunner().invoke(main, ["view", str(folder), "--out", str(tmp_path / "v.html")])
    assert res.exit_code == 2, res.output
    assert expected in res.output and len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "v.html").exists()


def _browser():
    """Playwright's sync API with the system Chromium there, else a skip saying what is missing (a failure in
    CI, whose .ci/run installs both: the browser test must not be skipped there)."""
    missing = [] if Path(CHROMIUM).is_file() else [f"{CHROMIUM} (apt-get install -y chromium)"]
    for module in ("playwright", "meshcat"):
        if importlib.util.find_spec(module) is None:
            missing.append(f"{module} (pip install -e '.[view]')")
    if missing:
        (pytest.fail if os.environ.get("CI") == "true" else pytest.skip)(f"needs {', '.join(missing)}")
    from playwright.sync_api import sync_playwright

    return sync_playwright


def fk_errors(poses: dict, columns: dict[str, np.ndarray], replay: vw.Replay) -> tuple[float, float]:
    """(largest position error m, largest foot-rotation error) of the page's link frames against the core's
    FK of the recorded (full-precision) series row of the frame the page shows."""
    row = int(replay.rows[poses["frame"]])
    full = vw.replay_from_columns({k: v[row:row + 1] for k, v in columns.items()})
    ref = vw.link_frames_world(full.body_pos_m[0], full.body_rpy_rad[0], full.q_rad[0])
    drawn = np.array([[link["position"] for link in leg] for leg in poses["legs"]])
    foot_rot = np.array([leg[5]["rotation"] for leg in poses["legs"]])
    position_error = np.linalg.norm(drawn - ref[:, :, :3, 3], axis=-1).max()
    return float(position_error), float(np.abs(foot_rot - ref[:, 5, :3, :3]).max())


def test_the_page_draws_the_recorded_run_in_a_real_browser(run_folder, columns, tmp_path) -> None:
    sync_playwright = _browser()
    page_file = tmp_path / "view.html"
    page_file.write_text(vw.page_html(vw.replay_data(run_folder)), encoding="utf-8")
    replay = vw.replay_from_columns(columns)
    problems: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM,
                                    args=["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 760})
            page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(str(e)))
            page.goto(page_file.as_uri())
            page.wait_for_function("window.weaverViewer && window.weaverViewer.ready", timeout=60_000)
            errors = []
            for fraction in (0.3, 0.8):
                t = replay.t_s[0] + fraction * (replay.t_s[-1] - replay.t_s[0])
                page.evaluate(f"window.weaverViewer.setTime({t})")
                poses = page.evaluate("window.weaverViewer.linkPoses()")
                assert abs(poses["t"] - t) <= 1.0 / vw.FPS + 1e-9
                assert poses["footColors"] == [0xFF7F0E if c else 0x202020 for c in poses["contact"]]
                assert poses["contact"] == list(replay.contact[poses["frame"]])
                errors.append(fk_errors(poses, columns, replay))
            page.wait_for_timeout(500)
            shot = tmp_path / "view.png"
            page.screenshot(path=str(shot))
        finally:
            browser.close()
    print("page vs core FK (position m, foot rotation):", errors)
    assert not problems, f"console errors: {problems}"
    assert max(e[0] for e in errors) < FK_TOLERANCE_M and max(e[1] for e in errors) < 1e-4
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (760, 1280) and pixels[:, :800].std() > 10  # the 3D view is drawn, not blank
