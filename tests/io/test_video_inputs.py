"""``weaver run --video FILE``: a bad or taken video path is refused in one line, exit 2, before the
simulation runs (nothing created, nothing replaced); --overwrite replaces only an earlier video."""

import os
import sys

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main

from support.cli import assert_one_line_exit_2

RUN = ["run", "flat", "--duration", "0.5", "--no-plots"]


def _run(tmp_path, video, *extra):
    out = tmp_path / "o"
    res = CliRunner().invoke(main, [*RUN, "--out", str(out), "--video", str(video), *extra])
    return res, out


def _refused(res, out, *needles):
    """Exit 2, one line naming --video, no traceback, and the simulation never ran (no --out, no partials)."""
    assert_one_line_exit_2(res, "--video", *needles)
    assert not out.exists()
    assert not [p for p in out.parent.iterdir() if ".partial" in p.name]


def test_an_existing_file_is_not_replaced_without_overwrite(tmp_path):
    precious = tmp_path / "precious.gif"
    precious.write_text("precious\n")
    res, out = _run(tmp_path, precious)
    _refused(res, out, "exists", "--overwrite")
    assert precious.read_text() == "precious\n"


def test_overwrite_replaces_only_an_earlier_video(tmp_path):
    precious = tmp_path / "precious.gif"
    precious.write_text("precious\n")
    res, out = _run(tmp_path, precious, "--overwrite")
    _refused(res, out, "not a GIF")
    assert precious.read_text() == "precious\n"
    gif = tmp_path / "v.gif"
    res, out = _run(tmp_path, gif)
    assert res.exit_code == 0, res.output
    first = gif.stat().st_mtime_ns
    res = CliRunner().invoke(main, [*RUN, "--out", str(tmp_path / "o2"), "--video", str(gif), "--overwrite"])
    assert res.exit_code == 0, res.output
    assert gif.read_bytes()[:4] == b"GIF8" and gif.stat().st_mtime_ns >= first


def test_a_missing_parent_folder_is_refused_and_not_created(tmp_path):
    res, out = _run(tmp_path, tmp_path / "nonexist" / "dir" / "x.gif")
    _refused(res, out, "does not exist")
    assert not (tmp_path / "nonexist").exists()


@pytest.mark.skipif(not os.path.isdir("/dev"), reason="no /dev")
def test_a_file_in_dev_is_refused(tmp_path):
    res, out = _run(tmp_path, "/dev/null.gif")
    _refused(res, out, "/dev")
    assert not os.path.lexists("/dev/null.gif")


def test_a_video_inside_the_out_folder_is_refused_up_front(tmp_path):
    res, out = _run(tmp_path, tmp_path / "o" / "x.gif")
    _refused(res, out, "inside --out")
    res, out = _run(tmp_path, tmp_path / "o")  # the --out folder itself
    _refused(res, out, "--out")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc")
def test_an_unwritable_place_is_refused_up_front(tmp_path):
    res, out = _run(tmp_path, "/proc/x.gif")
    _refused(res, out, "/proc")


def test_a_name_too_long_is_refused_up_front(tmp_path):
    res, out = _run(tmp_path, tmp_path / ("v" * 296 + ".gif"))
    _refused(res, out, "too long")
    long_ok = tmp_path / ("w" * 250 + ".gif")  # fits NAME_MAX; its temporary name must fit too
    res, out = _run(tmp_path, long_ok)
    assert res.exit_code == 0, res.output
    assert long_ok.stat().st_size > 0 and not [p for p in tmp_path.iterdir() if ".partial" in p.name]


def test_a_folder_or_device_is_never_a_video_file(tmp_path):
    (tmp_path / "d.gif").mkdir()
    res, out = _run(tmp_path, tmp_path / "d.gif", "--overwrite")
    assert res.exit_code == 2 and "Traceback" not in res.output and not out.exists()


def test_a_file_that_appears_during_the_run_is_kept(tmp_path):
    import numpy as np

    from weaver_sandbox.io.video import VideoPathError, VideoRecorder

    path = tmp_path / "v.gif"
    rec = VideoRecorder(path, width=16, height=16, overwrite=False)
    rec.add_frame(np.zeros((16, 16, 3), np.uint8))
    path.write_text("someone else's\n")
    with pytest.raises(VideoPathError, match="appeared during the run"):
        rec.save()
    assert path.read_text() == "someone else's\n"
    kept = [p for p in tmp_path.iterdir() if p.name.endswith(".partial.gif")]
    assert len(kept) == 1 and kept[0].read_bytes()[:4] == b"GIF8"
