"""Result files are complete or absent, never half-written."""

import json

import numpy as np
import pytest

from weaver_sandbox.io.results import atomic_write_json, series_to_csv, staged_directory

JOINTS = ["coxa", "coxa_t", "femur", "tibia", "tarsus"]


def test_staged_directory_replaces_only_on_success(tmp_path):
    out = tmp_path / "run"
    with staged_directory(out) as stage:
        (stage / "metrics.json").write_text("{}")
    assert (out / "metrics.json").exists()
    assert json.loads((out / "weaver-result.json").read_text())["files"] == {"metrics.json": 2}  # what it wrote
    with pytest.raises(KeyboardInterrupt), staged_directory(out) as stage:
        (stage / "metrics.json").write_text('{"half": ')
        raise KeyboardInterrupt
    assert (out / "metrics.json").read_text() == "{}"  # the earlier complete result survives
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no staging debris


def test_json_handles_numpy_and_infinity(tmp_path):
    p = atomic_write_json(tmp_path / "m.json", {"cot": float("inf"), "v": np.float64(0.1), "a": np.arange(2)})
    assert json.loads(p.read_text()) == {"cot": "inf", "v": 0.1, "a": [0, 1]}


def test_csv_flattens_legs_joints_and_axes():
    n = 3
    series = {"t_s": np.arange(n) / 38, "q_rad": np.zeros((n, 6, 5)), "body_pos_m": np.ones((n, 3)),
              "contact": np.ones((n, 6), bool)}
    header, *rows = series_to_csv(series, JOINTS).splitlines()
    cols = header.split(",")
    assert len(rows) == n
    assert cols[:2] == ["t_s", "q_rad_l1_coxa"] and "q_rad_l6_tarsus" in cols
    assert "body_pos_m_z" in cols and "contact_l6" in cols
    assert len(cols) == 1 + 30 + 3 + 6
