"""The files ``weaver hardware`` commands write (``--record``, ``--link``): checked before anything runs
(its folder exists and is writable, an existing file is replaced only with ``--overwrite``), written in
one rename."""

from __future__ import annotations

import io
import os
from pathlib import Path

import click
import numpy as np

from weaver_sandbox.cli.common import UserInputError


def overwrite_option(what: str):
    """``--overwrite`` of a command whose output files are ``what``."""
    return click.option("--overwrite", is_flag=True, help=f"Replace an existing {what} file.")


def npz_path(path: Path) -> Path:
    """The file numpy writes for ``path`` (it appends .npz to a name without it)."""
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def output_file(option: str, path: Path | None, overwrite: bool) -> Path | None:
    """An output file checked before anything runs (:func:`weaver_sandbox.io.outfile.file_problem`):
    its folder exists and is writable, it is not a folder, and an existing file is replaced only with
    ``--overwrite``."""
    from weaver_sandbox.io.outfile import file_problem, short

    if path is None:
        return None
    path = Path(os.path.expanduser(path))
    problem = file_problem(path, overwrite=overwrite)
    if problem:
        raise UserInputError(f"{option} {short(path)}: {problem}")
    return path


def write_npz(path: Path, **arrays) -> None:
    """Write ``arrays`` to ``path`` in one rename (an interrupted write leaves no half file)."""
    from weaver_sandbox.io.results import atomic_write_bytes

    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())
