"""The browser replay of a results folder (``weaver view``): one self-contained HTML file.

:func:`replay_data` reads a run's folder (``series.csv``, ``scenario.yaml``, ``metrics.json``) into the
data the page needs: frames downsampled to :data:`FPS` (recorded samples, never interpolated: the body
pose in m and rad, the 30 joint angles in rad, the six contact flags), the robot as the URDF text
(:func:`weaver_sandbox.sim.urdf_gen.generate_urdf`, the file ``weaver urdf`` writes), the terrain as a
height grid sampled from the scenario's own terrain regenerated from its seed (numpy only: PyBullet is
not imported), and the series plotted beside the 3D view. :func:`page_html` inlines that data, meshcat's
bundled three.js viewer and :file:`viewer_assets/viewer.js` into one HTML file that works offline.
:func:`link_frames_world` is the reference the page's drawing is tested against: the world frames of
every leg link from the numpy core's forward kinematics. Why this design: D-180 (docs/design/viewer.md).
"""

from __future__ import annotations

import base64
import json
import math
import re
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.kinematics import body_from_coxa, joint_frames, world_from_body
from weaver_sandbox.core.robot import JOINT_NAMES, N_LEGS, WEAVER, WeaverParams

#: Frames per second of the replay (a run's control rate is 38 Hz: every row at or below it is kept,
#: a faster recording is thinned to this rate by taking the recorded row nearest each frame time).
FPS = 30.0
#: Most vertices of the terrain grid; the cell grows beyond MIN_CELL_M to stay under it (a 7 x 1.8 m
#: testbed at 1 cm is 0.13 million).
MAX_TERRAIN_VERTICES = 150_000
#: Finest terrain cell (m): the testbed's smallest pebbles are 1.2 cm.
MIN_CELL_M = 0.01
#: Margin of flat ground drawn around the terrain's field and the body path (m).
PAD_M = 0.6
#: Decimals kept in the page's numbers: 1e-6 m and 1e-6 rad (a 0.4 m leg moves < 2 um for 4 such steps).
DECIMALS = 6
#: Name of the page a results folder gets by default.
PAGE_NAME = "view.html"

#: Columns a series.csv must have, besides the joint angles and contacts built below.
POSE_COLUMNS = ("t_s", "body_pos_m_x", "body_pos_m_y", "body_pos_m_z",
                "body_rpy_rad_x", "body_rpy_rad_y", "body_rpy_rad_z")
Q_COLUMNS = tuple(f"q_rad_l{leg + 1}_{joint}" for leg in range(N_LEGS) for joint in JOINT_NAMES)
CONTACT_COLUMNS = tuple(f"contact_l{leg + 1}" for leg in range(N_LEGS))
#: Optional columns (plotted when present).
OPTIONAL_COLUMNS = ("servo_power_w",)


class ViewerInputError(InputError):
    """A results folder (or a file in it) the viewer cannot read: one line naming the file and problem."""


@dataclass(frozen=True)
class Replay:
    """The frames of a replay: ``t_s`` (N,) s, ``body_pos_m`` (N, 3) m and ``body_rpy_rad`` (N, 3) rad
    (ZYX, world frame 0), ``q_rad`` (N, 6, 5) rad, ``contact`` (N, 6) bool, ``servo_power_w`` (N,) W
    (NaN if not recorded), ``rows`` (N,) the series.csv row (0-based, after the header) of each frame."""

    t_s: np.ndarray
    body_pos_m: np.ndarray
    body_rpy_rad: np.ndarray
    q_rad: np.ndarray
    contact: np.ndarray
    servo_power_w: np.ndarray
    rows: np.ndarray


def read_series(path: Path) -> dict[str, np.ndarray]:
    """The columns the viewer needs from a run's ``series.csv`` (name -> (N,) float array).

    Raises :class:`ViewerInputError` for a missing or unreadable file, a missing column, a value that is
    not a number, no rows, or times that do not increase."""
    if not path.is_file():
        raise ViewerInputError("no such file (a results folder of weaver run has one)", file=str(path))
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            header = fh.readline().strip().split(",")
    except (OSError, UnicodeDecodeError) as exc:
        raise ViewerInputError(f"cannot read it: {exc}", file=str(path)) from None
    required = (*POSE_COLUMNS, *Q_COLUMNS, *CONTACT_COLUMNS)
    missing = [c for c in required if c not in header]
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise ViewerInputError(f"not a weaver series: no column {', '.join(missing[:3])}{more}", file=str(path))
    names = [*required, *(c for c in OPTIONAL_COLUMNS if c in header)]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data": reported below
            data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[header.index(c) for c in names], ndmin=2)
    except (ValueError, IndexError) as exc:
        raise ViewerInputError(f"bad row (a damaged or cut file?): {exc}", file=str(path)) from None
    if data.shape[0] == 0:
        raise ViewerInputError("has a header but no rows", file=str(path))
    if not np.all(np.isfinite(data[:, : len(POSE_COLUMNS) + len(Q_COLUMNS)])):
        raise ViewerInputError("a time, body pose or joint angle is not finite", file=str(path))
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ViewerInputError("t_s does not increase from row to row", file=str(path))
    return {name: data[:, i] for i, name in enumerate(names)}


def frame_rows(t_s: np.ndarray, fps: float = FPS) -> np.ndarray:
    """Rows of a recording at times ``t_s`` (s, increasing) kept as frames: every row if the recording
    is no faster than ``fps``, else the row nearest each time t_0 + k / fps (each row at most once)."""
    if len(t_s) < 2 or (t_s[-1] - t_s[0]) / (len(t_s) - 1) >= 1.0 / fps:
        return np.arange(len(t_s))
    wanted = t_s[0] + np.arange(int(math.floor((t_s[-1] - t_s[0]) * fps)) + 1) / fps
    idx = np.clip(np.searchsorted(t_s, wanted), 1, len(t_s) - 1)
    nearer_left = (wanted - t_s[idx - 1]) <= (t_s[idx] - wanted)
    return np.unique(np.where(nearer_left, idx - 1, idx))


def replay_from_columns(columns: dict[str, np.ndarray], fps: float = FPS) -> Replay:
    """The :class:`Replay` of :func:`read_series`'s columns at ``fps``."""
    rows = frame_rows(columns["t_s"], fps)
    n = len(rows)
    pos = np.stack([columns[f"body_pos_m_{a}"][rows] for a in "xyz"], axis=1)
    rpy = np.stack([columns[f"body_rpy_rad_{a}"][rows] for a in "xyz"], axis=1)
    q = np.stack([columns[c][rows] for c in Q_COLUMNS], axis=1).reshape(n, N_LEGS, len(JOINT_NAMES))
    contact = np.stack([columns[c][rows] for c in CONTACT_COLUMNS], axis=1) > 0.5
    power = columns["servo_power_w"][rows] if "servo_power_w" in columns else np.full(n, np.nan)
    return Replay(columns["t_s"][rows], pos, rpy, q, contact, power, rows)


def link_frames_world(body_pos_m, body_rpy_rad, q_rad, params: WeaverParams = WEAVER) -> np.ndarray:
    """World frames of every leg's DH frames (numpy core FK): (..., 6, 6, 4, 4) for a body pose (..., 3)
    m / (..., 3) rad and joint angles (..., 6, 5) rad. Index [leg, k]: k = 0..4 the frames whose origins
    are the coxa, coxa_t, femur, tibia and tarsus joints (the URDF links' origins, D-051), 5 the foot tip
    frame (the URDF foot link, x along the tarsus)."""
    pos, rpy = np.asarray(body_pos_m, float), np.asarray(body_rpy_rad, float)
    world = world_from_body(pos, rpy[..., 0], rpy[..., 1], rpy[..., 2])  # (..., 4, 4)
    legs = body_from_coxa(params)[:, None] @ joint_frames(q_rad, params.leg)  # (..., 6, 6, 4, 4)
    return world[..., None, None, :, :] @ legs


def _xy_bounds(terrain, path_xy: np.ndarray) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of the grid: the terrain's field and the body path, padded (m)."""
    lo, hi = path_xy.min(axis=0), path_xy.max(axis=0)
    field = terrain.extent_xy_m()
    if field is not None:
        lo = np.minimum(lo, [field[0][0], field[1][0]])
        hi = np.maximum(hi, [field[0][1], field[1][1]])
    return lo[0] - PAD_M, hi[0] + PAD_M, lo[1] - PAD_M, hi[1] + PAD_M


def terrain_grid(scenario, path_xy: np.ndarray) -> dict:
    """The ground under a run as a height grid: the scenario's terrain regenerated from its seed (the
    layout the run had; movable stones at their start pose), ``height_at`` sampled on a regular grid over
    the field and the body path. Heights are int16 steps of ``scale_m`` (base64, little endian, row-major
    over y then x); x0, y0 the first vertex, cell_m the spacing (m)."""
    from weaver_sandbox.sim.terrain import make_terrain
    from weaver_sandbox.studies.runner import random_streams

    terrain = make_terrain(scenario.terrain, random_streams(scenario.seed)["terrain"], start=scenario.start)
    x0, x1, y0, y1 = _xy_bounds(terrain, path_xy)
    cell = max(MIN_CELL_M, math.sqrt((x1 - x0) * (y1 - y0) / MAX_TERRAIN_VERTICES))
    while (int(math.ceil((x1 - x0) / cell)) + 1) * (int(math.ceil((y1 - y0) / cell)) + 1) > MAX_TERRAIN_VERTICES:
        cell *= 1.01  # the rounding up of the counts above
    nx, ny = int(math.ceil((x1 - x0) / cell)) + 1, int(math.ceil((y1 - y0) / cell)) + 1
    xx, yy = np.meshgrid(x0 + cell * np.arange(nx), y0 + cell * np.arange(ny))
    heights = np.asarray(terrain.height_at(xx, yy), dtype=float)
    finite = np.isfinite(heights)
    heights[~finite] = heights[finite].min() if finite.any() else 0.0  # no surface: drawn at the lowest
    scale = max(float(np.abs(heights).max()) / 32000.0, 1e-5)
    steps = np.round(heights / scale).astype("<i2")
    return {"x0": x0, "y0": y0, "cell_m": cell, "nx": nx, "ny": ny, "scale_m": scale,
            "type": scenario.terrain.type, "heights_b64": base64.b64encode(steps.tobytes()).decode("ascii")}


def _rounded(a: np.ndarray) -> list:
    """``a`` as nested lists of numbers rounded to DECIMALS; a non-finite value becomes None (JSON null)."""
    a = np.round(np.asarray(a, dtype=float), DECIMALS)
    if np.isfinite(a).all():
        return a.tolist()
    out = a.astype(object)
    out[~np.isfinite(a)] = None
    return out.tolist()


def _plots(replay: Replay) -> list[dict]:
    """The series drawn beside the 3D view: title, unit and (name, colour, values) per line."""
    roll_deg, pitch_deg = np.degrees(replay.body_rpy_rad[:, 0]), np.degrees(replay.body_rpy_rad[:, 1])
    plots = [
        {"title": "body height", "unit": "m", "lines": [["z", "#1f77b4", _rounded(replay.body_pos_m[:, 2])]]},
        {"title": "roll / pitch", "unit": "deg",
         "lines": [["roll", "#d62728", _rounded(roll_deg)], ["pitch", "#2ca02c", _rounded(pitch_deg)]]},
    ]
    if np.isfinite(replay.servo_power_w).any():
        plots.append({"title": "servo power", "unit": "W", "lines": [["P", "#9467bd", _rounded(replay.servo_power_w)]]})
    return plots


def _read_json(path: Path) -> dict:
    """A JSON object file of the folder, {} if absent; ViewerInputError if it is there but not one."""
    if not path.is_file():
        return {}
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ViewerInputError(f"not a JSON file: {exc}", file=str(path)) from None
    if not isinstance(value, dict):
        raise ViewerInputError("not a JSON object", file=str(path))
    return value


def load_folder(folder: str | Path, fps: float = FPS):
    """(Replay, Scenario, metrics dict) of a results folder; ViewerInputError naming the file otherwise."""
    from weaver_sandbox.config.scenario import load_scenario

    folder = Path(folder)
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise ViewerInputError(f"{what} (give a results folder of weaver run)", file=str(folder))
    scenario_file = folder / "scenario.yaml"
    if not scenario_file.is_file():
        raise ViewerInputError("no such file (a results folder of weaver run has one)", file=str(scenario_file))
    replay = replay_from_columns(read_series(folder / "series.csv"), fps)
    return replay, load_scenario(scenario_file), _read_json(folder / "metrics.json")


def replay_data(folder: str | Path, fps: float = FPS, params: WeaverParams = WEAVER) -> dict:
    """Everything the page draws, as JSON-ready data (see the module docstring)."""
    from weaver_sandbox.sim.urdf_gen import generate_urdf

    replay, scenario, metrics = load_folder(folder, fps)
    keep = ("status", "distance_m", "mean_velocity_mps", "cot", "mean_power_w")
    return {
        "name": scenario.name, "status": str(metrics.get("status", "")), "fps": fps,
        "metrics": {k: metrics[k] for k in keep if k in metrics},
        "urdf": generate_urdf(params), "legs": [m.name for m in params.legs], "joints": list(JOINT_NAMES),
        "t": _rounded(replay.t_s), "pos": _rounded(replay.body_pos_m), "rpy": _rounded(replay.body_rpy_rad),
        "q": _rounded(replay.q_rad.reshape(len(replay.t_s), -1)),
        "contact": ["".join("1" if c else "0" for c in row) for row in replay.contact],
        "plots": _plots(replay), "terrain": terrain_grid(scenario, replay.body_pos_m[:, :2]),
    }


def meshcat_bundle() -> tuple[str, str]:
    """(meshcat's bundled viewer JS -- three.js included --, its licence notes) from the installed
    meshcat package (the ``view`` extra); ViewerInputError if it is not installed."""
    try:
        dist = resources.files("meshcat") / "viewer" / "dist"
        js = (dist / "main.min.js").read_text(encoding="utf-8")
        notes = (dist / "main.min.js.LICENSE.txt").read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError, OSError):
        raise ViewerInputError("the viewer needs the meshcat package: pip install -e '.[view]'",
                               key="weaver view") from None
    return js, notes


def _asset(name: str) -> str:
    return (resources.files("weaver_sandbox.viz") / "viewer_assets" / name).read_text(encoding="utf-8")


def _script_safe(js: str) -> str:
    """JS text that cannot end its <script> element early (``</script`` only occurs in strings there)."""
    return re.sub(r"</(script)", r"<\\/\1", js, flags=re.I)


def page_html(data: dict) -> str:
    """The self-contained page: template with meshcat's JS, the data (JSON, every '<' escaped) and the
    viewer script inlined; licence notes of the bundled code in a comment."""
    js, notes = meshcat_bundle()
    parts = {
        "LICENSES": notes.replace("--", "- -"),
        "TITLE": re.sub(r"[<>&\"]", "", f"weaver view: {data['name']}"),
        "MESHCAT_JS": _script_safe(js),
        "DATA_JSON": json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c"),
        "VIEWER_JS": _script_safe(_asset("viewer.js")),
    }
    return re.sub(r"@@([A-Z_]+)@@", lambda m: parts[m.group(1)], _asset("page.html"))
