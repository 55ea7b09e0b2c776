"""``weaver urdf``: write (or check) urdf/weaver.urdf, generated from the robot parameters.

The one output file follows the sandbox's rule: an existing file that differs is replaced only with
``--overwrite`` (one already up to date is left alone), the folder must exist, and a path that cannot
be written is refused in one line, exit code 2, before anything is written. ``--check`` reads the file
as UTF-8; one that cannot be read as such is one line, exit code 2.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import click

from weaver_sandbox.cli.common import UserInputError

#: The checked-in URDF, relative to the repository root.
DEFAULT_URDF = Path(__file__).resolve().parents[2] / "urdf" / "weaver.urdf"
#: Folders of the kernel's and devices' pseudo files: never a place for a URDF.
SYSTEM_DIRS = ("/dev", "/proc", "/sys")


def _short(path, keep: int = 100) -> str:
    """``path`` for a one-line message: a long one keeps its start and end around '...'."""
    text = os.fspath(path)
    return text if len(text) <= keep else f"{text[: keep - 30]}...{text[-27:]}"


def _tmp_path(path: Path) -> Path:
    """A temporary sibling whose name fits whenever ``path``'s does (the name is cut, not extended past it)."""
    stem = os.fsencode(path.name)[:120].decode(errors="ignore")
    return path.with_name(f".{stem}.{os.getpid()}.tmp")


def _read_current(path: Path, expected: bytes) -> str | None:
    """The file's text if it is a readable regular file (None if missing, '' if longer than ``expected``:
    it differs, and at most ``len(expected) + 1`` bytes are read); UserInputError (one line) if it is not a
    regular file, cannot be read or is not UTF-8 text."""
    if not os.path.lexists(path):
        return None
    try:
        if not path.is_file():
            raise UserInputError(f"--out {_short(path)}: is not a regular file")
        with open(path, "rb") as f:
            head = f.read(len(expected) + 1)
        try:
            text = head.decode("utf-8")
        except UnicodeDecodeError as exc:
            if exc.reason == "unexpected end of data" and len(head) > len(expected):
                return ""  # a character cut at the end of what was read: longer than a URDF, so it differs
            raise UserInputError(f"--out {_short(path)}: not a UTF-8 text file (byte {exc.start}), so not a "
                                 "URDF written by weaver urdf") from None
        return "" if len(head) > len(expected) else text
    except OSError as exc:
        raise UserInputError(f"--out {_short(path)}: cannot read it: {exc.strerror or exc}") from None


def _write_problem(path: Path, overwrite: bool) -> str | None:
    """Why ``path`` may not be written (see the module docstring), or None."""
    parent = Path(os.path.abspath(path)).parent
    real_parent = Path(os.path.realpath(parent))
    for base in SYSTEM_DIRS:
        if real_parent == Path(base) or Path(base) in real_parent.parents:
            return f"is in {base}, a system folder of pseudo files; write to an ordinary folder"
    if not parent.is_dir():
        return f"folder {_short(parent)} {'is not a folder' if os.path.lexists(parent) else 'does not exist'}; " \
               "create it first"
    name_max = os.pathconf(parent, "PC_NAME_MAX") if hasattr(os, "pathconf") else 255
    if len(os.fsencode(path.name)) > name_max:
        return f"file name is too long ({len(os.fsencode(path.name))} bytes, at most {name_max})"
    if os.path.lexists(path) and (path.is_symlink() or not path.is_file()):
        return "exists and is not a regular file; name a new file"
    if os.path.lexists(path) and not overwrite:
        return "exists and differs from a fresh generation; pass --overwrite to replace it, or choose another name"
    return None


def _write(path: Path, data: bytes, overwrite: bool) -> None:
    """Write ``data`` atomically; without ``overwrite`` a file that appeared meanwhile is kept (hard link)."""
    tmp = _tmp_path(path)
    try:
        with open(tmp, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if overwrite:
            os.replace(tmp, path)
            return
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise UserInputError(f"--out {_short(path)}: appeared while writing and was kept; pass --overwrite "
                                 "to replace it") from None
        except OSError:  # no hard links on this file system
            if os.path.lexists(path):
                raise UserInputError(f"--out {_short(path)}: appeared while writing and was kept") from None
            os.replace(tmp, path)
    except OSError as exc:
        raise UserInputError(f"--out {_short(path)}: cannot write it: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


@click.command("urdf")
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), default=DEFAULT_URDF,
              show_default=True, help="Where to write (or, with --check, which file to compare); its folder must "
              "exist.")
@click.option("--check", is_flag=True, help="Do not write; exit 1 if the file differs from a fresh generation.")
@click.option("--overwrite", is_flag=True, help="Replace an existing --out file that differs from a fresh "
              "generation (without it such a file is kept and the command exits 2; one up to date is left as it is).")
def urdf(out_path: Path, check: bool, overwrite: bool) -> None:
    """Generate Weaver's URDF from weaver_sandbox.core.robot (never edit the file by hand)."""
    from weaver_sandbox.sim.urdf_gen import generate_urdf

    out_path = Path(os.path.expanduser(os.fspath(out_path)))
    text = generate_urdf()
    data = text.encode("utf-8")
    try:
        current = _read_current(out_path, data)
    except UserInputError:
        if check:
            raise
        current = ""  # differs; whether it may be replaced is decided below
    if check:
        if current != text:
            reason = "is missing" if current is None else "differs from a fresh generation"
            click.echo(f"{_short(out_path)} {reason}; run `weaver urdf --out {_short(out_path)} --overwrite`",
                       err=True)
            raise SystemExit(1)
        click.echo(f"{out_path} is up to date")
        return
    if current == text:
        click.echo(f"{out_path} is up to date")
        return
    try:
        problem = _write_problem(out_path, overwrite)
    except OSError as exc:
        problem = f"cannot check it: {exc.strerror or exc}"
    if problem:
        raise UserInputError(f"--out {_short(out_path)}: {problem}")
    _write(out_path, data, overwrite)
    click.echo(f"wrote {out_path}")
