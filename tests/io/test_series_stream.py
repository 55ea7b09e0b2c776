"""The streamed series: a fixed-size buffer spooled to disk, read back equal to what was recorded,
memory that does not grow with the number of ticks, and CSV bytes identical to formatting at once."""

import csv
import io
import tracemalloc
from types import SimpleNamespace

import numpy as np
import pytest

from weaver_sandbox.core.robot import JOINT_NAMES, WEAVER
from weaver_sandbox.io import series
from weaver_sandbox.io.results import flatten_series, series_to_csv, write_series_csv
from weaver_sandbox.io.series import SeriesStream, csv_chunks
from weaver_sandbox.studies.runner import SeriesRecorder

SHAPES = {"t_s": (), "q": (2, 3), "flag": (4,)}
DTYPES = {"t_s": float, "q": float, "flag": bool}


def _fill(stream, n, rng):
    """Record ``n`` random ticks; return the same ticks as in-memory arrays."""
    ref = {k: np.zeros((n, *s), dtype=DTYPES[k]) for k, s in SHAPES.items()}
    for i in range(n):
        ref["t_s"][i], ref["q"][i], ref["flag"][i] = i * 0.01, rng.normal(size=(2, 3)), rng.random(4) < 0.5
        for k in SHAPES:
            stream.buffers[k][stream.slot] = ref[k][i]
        stream.commit()
    return ref


@pytest.mark.parametrize("mapped", [False, True], ids=["in_memory", "mapped"])
@pytest.mark.parametrize("n", [0, 1, 4, 5, 6, 23])
def test_read_back_equals_what_was_recorded_across_chunk_boundaries(n, mapped, monkeypatch):
    monkeypatch.setattr(series, "MAP_ABOVE_BYTES", -1 if mapped else 2**30)
    stream = SeriesStream(SHAPES, DTYPES, capacity=30, chunk_ticks=5)
    ref = _fill(stream, n, np.random.default_rng(n))
    out = stream.arrays()
    for k in SHAPES:
        assert out[k].shape == (n, *SHAPES[k]) and out[k].dtype == np.dtype(DTYPES[k])
        assert np.array_equal(out[k], ref[k]), k
    assert stream.arrays()["q"] is out["q"]  # one read-back, the same arrays


@pytest.mark.parametrize("mapped", [False, True], ids=["in_memory", "mapped"])
def test_read_back_is_writable_privately_and_recording_ends(mapped, monkeypatch):
    monkeypatch.setattr(series, "MAP_ABOVE_BYTES", -1 if mapped else 2**30)
    stream = SeriesStream(SHAPES, DTYPES, capacity=10, chunk_ticks=3)
    _fill(stream, 7, np.random.default_rng(0))
    q = stream.arrays()["q"]
    q[0] = 99.0  # consumers may write into their arrays, as they could before
    assert q[0, 0, 0] == 99.0
    with pytest.raises(RuntimeError):
        stream.commit()


def test_capacity_is_enforced():
    stream = SeriesStream(SHAPES, DTYPES, capacity=2, chunk_ticks=8)
    _fill(stream, 2, np.random.default_rng(0))
    with pytest.raises(IndexError):
        stream.commit()


def _peak_bytes(n):
    """Peak traced allocation while recording ``n`` ticks of (6, 5) floats and mapping them back."""
    tracemalloc.start()
    stream = SeriesStream({"q": (6, 5)}, {"q": float}, capacity=n, chunk_ticks=64)
    row = np.ones((6, 5))
    for _ in range(n):
        stream.buffers["q"][stream.slot] = row
        stream.commit()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert float(stream.arrays()["q"].sum()) == 30.0 * n
    return peak


def test_memory_while_recording_does_not_grow_with_the_ticks(monkeypatch):
    monkeypatch.setattr(series, "MAP_ABOVE_BYTES", 100_000)  # 20000 ticks are mapped, 500 read back
    small, large = _peak_bytes(500), _peak_bytes(20_000)  # 20000 ticks would be 4.8 MB in memory
    assert large < small + 200_000, (small, large)


def _fake_tick(i):
    q = np.full((6, 5), 0.01 * i)
    obs = SimpleNamespace(imu_roll_rad=0.1 * i, imu_pitch_rad=-0.1 * i, q_rad=q, current_a=q + 1, torque_nm=q + 2)
    truth = SimpleNamespace(t_s=0.02 * i, body_pos_m=(i, 0, 0), body_vel_mps=(0, i, 0), body_rpy_rad=(0, 0, i),
                            body_rate_rad_s=(i, i, i), torque_true_nm=q + 3, foot_world_m=np.full((6, 3), i),
                            contact=np.arange(6) % 2 == i % 2, normal_force_n=np.full(6, float(i)),
                            servo_power_w=float(i), foot_sliding=np.zeros(6, bool), foot_friction=np.full(6, 0.5))
    return obs, truth


def test_recorder_streams_every_key_in_order():
    rec = SeriesRecorder(12, chunk_ticks=5)
    for i in range(11):
        obs, truth = _fake_tick(i)
        rec.record(obs, truth, obs.q_rad, WEAVER, operator_cmd=(i, 0, 0), on_terrain=i < 5)
    s = rec.arrays()
    assert set(s) == set(SeriesRecorder.SHAPES) and rec.n == 11
    assert np.array_equal(s["t_s"], 0.02 * np.arange(11))
    assert np.array_equal(s["q_goal_rad"][:, 2, 3], 0.01 * np.arange(11))
    assert np.array_equal(s["on_terrain"], np.arange(11) < 5) and s["contact"].dtype == bool
    assert np.array_equal(s["operator_cmd"][:, 0], np.arange(11))


def _csv_at_once(series, joint_names):
    """The series.csv writer before streaming (golden reference for the bytes)."""
    cols = flatten_series(series, joint_names)
    names = list(cols)
    data = np.column_stack([np.asarray(cols[n], dtype=float) for n in names])
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(names)
    for row in data:
        writer.writerow([repr(float(v)) for v in row])
    return buf.getvalue()


@pytest.mark.parametrize("n", [0, 1, 7, 600])
def test_csv_bytes_equal_formatting_all_rows_at_once(n, tmp_path):
    rng = np.random.default_rng(n)
    series = {"t_s": np.arange(n) * 0.026, "q_rad": rng.normal(size=(n, 6, 5)) * 10.0 ** rng.integers(-9, 9, (n, 6, 5)),
              "contact": rng.random((n, 6)) < 0.5, "body_pos_m": rng.normal(size=(n, 3))}
    if n:
        series["body_pos_m"][0] = (np.nan, np.inf, -0.0)
    golden = _csv_at_once(series, list(JOINT_NAMES))
    assert series_to_csv(series, list(JOINT_NAMES)) == golden
    for rows in (1, 3, 256):
        assert b"".join(csv_chunks(flatten_series(series, list(JOINT_NAMES)), rows)).decode() == golden
    write_series_csv(tmp_path / "series.csv", series, list(JOINT_NAMES))
    assert (tmp_path / "series.csv").read_text() == golden


def test_interrupted_csv_write_leaves_nothing(tmp_path, monkeypatch):
    from weaver_sandbox.io import results

    def broken(columns):
        yield b"t_s\n"
        raise KeyboardInterrupt

    monkeypatch.setattr(results, "csv_chunks", broken)
    with pytest.raises(KeyboardInterrupt):
        write_series_csv(tmp_path / "series.csv", {"t_s": np.zeros(3)}, list(JOINT_NAMES))
    assert list(tmp_path.iterdir()) == []
