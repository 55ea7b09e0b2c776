"""Headless video of a run: PyBullet's software renderer, a camera following the robot, GIF or MP4.

Use as the runner's ``frame_hook``::

    rec = VideoRecorder("run.gif")            # or "run.mp4"
    run_scenario(scenario, frame_hook=rec)    # rec(sim, tick) grabs every ``every``-th control tick
    rec.save()

``ER_TINY_RENDERER`` (CPU, no display; it does **not draw heightfield terrain**). The camera looks at
the robot's base from ``distance_m`` at a fixed ``yaw_deg`` / ``pitch_deg`` (world frame), following its
position, not its orientation. ``.gif`` needs Pillow, ``.mp4`` the optional ``imageio-ffmpeg`` (else
ValueError at construction); :meth:`save` writes a temporary file and renames it into place.

:func:`check_video_path` checks a video path before a run (the ``weaver run --video`` rule for one
output file): the folder must exist and be writable, the name must fit, an existing file is kept
unless ``overwrite`` and then replaced only if it is a video of that format, never a folder or device,
never inside the results folder.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.io.outfile import file_problem, short

if TYPE_CHECKING:
    from imageio.core.format import Format

#: Smallest and largest frame side, pixels.
MIN_SIDE_PX = 16
MAX_SIDE_PX = 4096

FORMATS = (".gif", ".mp4")
#: The stem is cut to this many bytes in the temporary file's name, so a name that fits NAME_MAX also has
#: a temporary sibling that fits (``.<stem>.<pid>.partial<suffix>``).
_TMP_STEM_MAX = 120


class VideoPathError(InputError):
    """A --video path that must not be written (one line, naming the path and the problem)."""


def _tmp_name(path: Path, pid: int | None = None) -> Path:
    stem = os.fsencode(path.stem)[:_TMP_STEM_MAX].decode(errors="ignore")
    return path.with_name(f".{stem}.{os.getpid() if pid is None else pid}.partial{path.suffix.lower()}")


def _looks_like(path: Path, suffix: str) -> bool:
    """Whether the file at ``path`` starts like a GIF (``GIF8``) or an MP4 (``ftyp`` box)."""
    with open(path, "rb") as f:
        head = f.read(12)
    return head.startswith(b"GIF8") if suffix == ".gif" else head[4:8] == b"ftyp"


def _inside(path: Path, folder: Path) -> bool:
    for a in {Path(os.path.abspath(path)), Path(os.path.realpath(path))}:
        for b in {Path(os.path.abspath(folder)), Path(os.path.realpath(folder))}:
            if a == b or b in a.parents:
                return True
    return False


def _path_problem(path: Path, overwrite: bool, out_dir) -> str | None:
    if out_dir is not None and (_inside(path, Path(out_dir)) or _inside(Path(out_dir), path)):
        return (f"is inside --out {short(out_dir)} (or is it, or holds it); the results folder holds only the "
                "run's own files: write the video beside it")
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        return f"unsupported format {suffix[:20] or '(none)'!r}; use .gif or .mp4"
    problem = file_problem(path, overwrite=overwrite, probe_name=_tmp_name(path).name,
                           exists_hint="pass --overwrite to replace an earlier video, or choose another name")
    if problem is None and overwrite and os.path.lexists(path) and not _looks_like(path, suffix):
        kind = "a GIF" if suffix == ".gif" else "an MP4"
        return f"exists and is not {kind} video; --overwrite replaces only an earlier video, choose another name"
    return problem


def check_video_path(path: str | os.PathLike, *, overwrite: bool = False, out_dir=None,
                     option: str = "--video") -> Path:
    """Check, before anything runs, that a video may be written at ``path``; return it (``~`` expanded).

    Refused (:class:`VideoPathError`, one line): a format other than .gif/.mp4, a path inside (or equal
    to) ``out_dir``, a folder in /dev, /proc or /sys, a parent folder that does not exist (it is not
    created), a name longer than the file system allows, an existing folder/device/link, an existing
    file unless ``overwrite`` (and then only a video of the same format), a folder that cannot be written.
    """
    p = Path(os.path.expanduser(os.fspath(path)))
    try:
        problem = _path_problem(p, overwrite, out_dir)
    except OSError as exc:
        problem = f"cannot check it: {exc.strerror or exc}"
    if problem:
        raise VideoPathError(f"{option} {short(path)}: {problem}")
    return p


def _have_ffmpeg() -> bool:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


class VideoRecorder:
    """Grab frames of a :class:`weaver_sandbox.sim.world.SimRobot` and write them as GIF or MP4.

    ``every``: grab every k-th control tick (default 4: 9.5 frames/s of simulated time at 38 Hz);
    ``fps``: playback rate (default: real time, ``control_rate / every`` once known, else 10);
    ``width``/``height`` in pixels (multiples of 16 keep H.264 from rescaling); ``overwrite=False``: a
    file found at ``path`` when saving is kept (:meth:`save` raises VideoPathError naming the temporary file).
    """

    def __init__(self, path: str | os.PathLike, *, every: int = 4, width: int = 320, height: int = 240,
                 fps: float | None = None, distance_m: float = 1.3, yaw_deg: float = 35.0, pitch_deg: float = -25.0,
                 fov_deg: float = 60.0, overwrite: bool = True) -> None:
        self.path = Path(path)
        self.overwrite = bool(overwrite)  # False: save() never replaces a file that appeared at ``path``
        suffix = self.path.suffix.lower()
        if suffix not in FORMATS:
            raise VideoPathError(f"video file {self.path}: unsupported format {suffix or '(none)'!r}; use .gif or .mp4")
        if suffix == ".mp4" and not _have_ffmpeg():
            raise VideoPathError(f"video file {self.path}: MP4 needs the imageio-ffmpeg package (pip install "
                                 "-e \".[video]\", it bundles ffmpeg); or write a .gif instead")
        if not (isinstance(every, int) and every >= 1):
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        if not (MIN_SIDE_PX <= width <= MAX_SIDE_PX and MIN_SIDE_PX <= height <= MAX_SIDE_PX):
            raise ValueError(f"video size must be {MIN_SIDE_PX}..{MAX_SIDE_PX} pixels per side, got {width} x {height}")
        if fps is not None and not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.format = suffix
        self.every, self.width, self.height = every, int(width), int(height)
        self.fps = fps
        self.distance_m, self.yaw_deg, self.pitch_deg, self.fov_deg = distance_m, yaw_deg, pitch_deg, fov_deg
        self.frames: list = []  # GIF: PIL images (palette)
        self.n_frames = 0
        self._writer: Format.Writer | None = None  # MP4: imageio writer
        self._tmp: Path | None = None
        self._dt_s: float | None = None

    # --- capture ------------------------------------------------------------------------------------
    def __call__(self, sim, tick_index: int) -> None:
        """The runner's frame hook: render after control tick ``tick_index`` (0-based) if it is due."""
        if tick_index % self.every:
            return
        if self._dt_s is None:
            self._dt_s = float(getattr(sim, "dt_s", 1.0 / paper.SERVO_BUS_RATE_HZ))
        self.add_frame(self.render(sim))

    def render(self, sim) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of ``sim`` from the following camera."""
        import pybullet

        client, body = sim.client, sim.robot_id
        target = client.getBasePositionAndOrientation(body)[0]
        view = client.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=target, distance=self.distance_m,
                                                        yaw=self.yaw_deg, pitch=self.pitch_deg, roll=0.0,
                                                        upAxisIndex=2)
        proj = client.computeProjectionMatrixFOV(fov=self.fov_deg, aspect=self.width / self.height, nearVal=0.02,
                                                 farVal=20.0)
        _, _, rgba, _, _ = client.getCameraImage(self.width, self.height, viewMatrix=view, projectionMatrix=proj,
                                                 renderer=pybullet.ER_TINY_RENDERER)
        img = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)
        return img[:, :, :3].copy()

    def add_frame(self, rgb: np.ndarray) -> None:
        """Append one (height, width, 3) uint8 frame."""
        rgb = np.asarray(rgb, dtype=np.uint8)
        if rgb.shape != (self.height, self.width, 3):
            raise ValueError(f"frame must be ({self.height}, {self.width}, 3), got {rgb.shape}")
        if self.format == ".gif":
            from PIL import Image

            self.frames.append(Image.fromarray(rgb, "RGB").quantize(colors=255, method=Image.Quantize.MEDIANCUT))
        else:
            self._mp4_writer().append_data(rgb)
        self.n_frames += 1

    def playback_fps(self) -> float:
        if self.fps is not None:
            return float(self.fps)
        return 1.0 / (self._dt_s * self.every) if self._dt_s else 10.0

    def _mp4_writer(self) -> Format.Writer:
        if self._writer is None:
            import imageio.v2 as imageio

            self._tmp = _tmp_name(self.path)
            self._writer = imageio.get_writer(self._tmp, format="FFMPEG", fps=self.playback_fps(), codec="libx264",
                                              quality=7, macro_block_size=16, ffmpeg_log_level="error")
        return self._writer

    # --- output -------------------------------------------------------------------------------------
    def save(self) -> Path:
        """Write the video to ``path`` (atomically); raises ValueError if no frame was grabbed."""
        if self.n_frames == 0:
            self.discard()
            raise ValueError(f"video file {self.path}: no frames were recorded")
        if self.format == ".gif":
            tmp = _tmp_name(self.path)
            try:
                ms = max(20, int(round(1000.0 / self.playback_fps() / 10.0)) * 10)  # GIF delays are in 10 ms steps
                self.frames[0].save(tmp, format="GIF", save_all=True, append_images=self.frames[1:], duration=ms,
                                    loop=0, optimize=False, disposal=1)
                self._place(tmp)
            except VideoPathError:
                raise  # the run's video stays in tmp
            except BaseException:
                with contextlib.suppress(FileNotFoundError):
                    tmp.unlink()
                raise
            self.frames = []
        else:
            assert self._writer is not None and self._tmp is not None  # frames were grabbed: the writer is open
            self._writer.close()
            self._writer = None
            tmp, self._tmp = self._tmp, None
            self._place(tmp)
        return self.path

    def _place(self, tmp: Path) -> None:
        """Move the finished ``tmp`` to ``path``; without ``overwrite`` a file that appeared there meanwhile
        is kept (hard link: no replace) and VideoPathError names ``tmp``, which keeps this run's video."""
        if self.overwrite:
            os.replace(tmp, self.path)
            return
        try:
            os.link(tmp, self.path)
        except FileExistsError:
            pass
        except OSError:  # no hard links on this file system
            if not os.path.lexists(self.path):
                os.replace(tmp, self.path)
                return
        else:
            os.unlink(tmp)
            return
        raise VideoPathError(f"video file {short(self.path)} appeared during the run and was kept; this run's "
                             f"video is in {short(tmp)}")

    def discard(self) -> None:
        """Drop the frames and any partial file (e.g. after an interrupted run)."""
        self.frames = []
        if self._writer is not None:
            with contextlib.suppress(Exception):
                self._writer.close()
            self._writer = None
        if self._tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                self._tmp.unlink()
            self._tmp = None
