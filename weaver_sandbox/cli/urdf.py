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

from weaver_sandbox.assets import DEFAULT_URDF
from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.io.outfile import file_problem, short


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
            raise UserInputError(f"--out {short(path)}: is not a regular file")
        with open(path, "rb") as f:
            head = f.read(len(expected) + 1)
        try:
            text = head.decode("utf-8")
        except UnicodeDecodeError as exc:
            if exc.reason == "unexpected end of data" and len(head) > len(expected):
                return ""  # a character cut at the end of what was read: longer than a URDF, so it differs
            raise UserInputError(f"--out {short(path)}: not a UTF-8 text file (byte {exc.start}), so not a "
                                 "URDF written by weaver urdf") from None
        return "" if len(head) > len(expected) else text
    except OSError as exc:
        raise UserInputError(f"--out {short(path)}: cannot read it: {exc.strerror or exc}") from None


def _write_problem(path: Path, overwrite: bool) -> str | None:
    """Why ``path`` may not be written (:func:`weaver_sandbox.io.outfile.file_problem`), or None."""
    return file_problem(path, overwrite=overwrite,
                        exists_hint="differs from a fresh generation; pass --overwrite to replace it, or choose "
                                    "another name")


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
            raise UserInputError(f"--out {short(path)}: appeared while writing and was kept; pass --overwrite "
                                 "to replace it") from None
        except OSError:  # no hard links on this file system
            if os.path.lexists(path):
                raise UserInputError(f"--out {short(path)}: appeared while writing and was kept") from None
            os.replace(tmp, path)
    except OSError as exc:
        raise UserInputError(f"--out {short(path)}: cannot write it: {exc.strerror or exc}") from None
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
            click.echo(f"{short(out_path)} {reason}; run `weaver urdf --out {short(out_path)} --overwrite`",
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
        raise UserInputError(f"--out {short(out_path)}: {problem}")
    _write(out_path, data, overwrite)
    click.echo(f"wrote {out_path}")
