"""Headless video of a 1 s run: GIF through Pillow, MP4 through imageio-ffmpeg when installed."""

import importlib.util

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from weaver_sandbox.cli import main
from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.io import video
from weaver_sandbox.io.video import VideoRecorder
from weaver_sandbox.studies.runner import run_scenario

HAVE_FFMPEG = importlib.util.find_spec("imageio_ffmpeg") is not None


def _run_with(recorder, seconds=1.0):
    sc = load_scenario("flat", [f"duration_s={seconds}", "controller.leg=impedance"])
    return run_scenario(sc, frame_hook=recorder)


def test_gif_of_a_one_second_run_follows_the_robot(tmp_path):
    path = tmp_path / "run.gif"
    rec = VideoRecorder(path, every=4, width=160, height=128)
    result = _run_with(rec)
    assert not path.exists()  # nothing under the final name before save()
    assert rec.save() == path
    n_ticks = len(result.series["t_s"])
    with Image.open(path) as im:
        assert im.size == (160, 128)
        assert im.n_frames == (n_ticks + 3) // 4 == rec.n_frames
        im.seek(im.n_frames // 2)
        frame = np.asarray(im.convert("RGB"), dtype=float)
    assert frame.std() > 10.0  # a picture, not a blank frame
    dark = frame.max(axis=2) < 90  # the robot's dark body (floor: light checker)
    h, w = dark.shape
    assert dark[h // 4: 3 * h // 4, w // 4: 3 * w // 4].mean() > 0.03  # ... in the middle of the view
    assert dark[:, : w // 8].mean() < 0.01 and dark[:, -w // 8:].mean() < 0.01
    assert not list(tmp_path.glob(".*partial*"))


@pytest.mark.skipif(not HAVE_FFMPEG, reason="imageio-ffmpeg is not installed")
def test_mp4_of_a_one_second_run(tmp_path):
    import imageio.v2 as imageio

    path = tmp_path / "run.mp4"
    rec = VideoRecorder(path, every=2)
    _run_with(rec)
    rec.save()
    reader = imageio.get_reader(path)
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == rec.n_frames and frames[0].shape == (240, 320, 3)


def test_bad_video_paths_and_options_are_rejected(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="use .gif or .mp4"):
        VideoRecorder(tmp_path / "run.avi")
    with pytest.raises(ValueError, match="every"):
        VideoRecorder(tmp_path / "run.gif", every=0)
    monkeypatch.setattr(video, "_have_ffmpeg", lambda: False)
    with pytest.raises(ValueError, match="imageio-ffmpeg.*gif"):
        VideoRecorder(tmp_path / "run.mp4")
    rec = VideoRecorder(tmp_path / "run.gif")
    with pytest.raises(ValueError, match="no frames"):
        rec.save()
    with pytest.raises(ValueError, match="frame must be"):
        rec.add_frame(np.zeros((10, 10, 3), np.uint8))


def test_weaver_run_video_option(tmp_path):
    out, gif = tmp_path / "run", tmp_path / "v.gif"
    res = CliRunner().invoke(main, ["run", "flat", "--duration", "0.5", "--no-plots", "--video", str(gif),
                                    "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert gif.stat().st_size > 0
    res = CliRunner().invoke(main, ["run", "flat", "--video", str(tmp_path / "v.avi"), "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and ".gif or .mp4" in res.output and not (tmp_path / "x").exists()
