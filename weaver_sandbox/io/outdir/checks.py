"""Checks of an ``--out`` folder before anything runs: where a results folder may not be made, what in a
folder must not be replaced, whether a resumable sweep folder is this sweep's and free."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from weaver_sandbox.io.outdir.leftovers import claim_problem, clean_stale_partials
from weaver_sandbox.io.outdir.records import OWNER, OutDirError, Report, file_sizes, read_json_object, replace_problem


def _protected(path: Path) -> str | None:
    """Which folder that must never be replaced ``path`` is, or None."""
    candidates = {Path(os.path.abspath(path)), Path(os.path.realpath(path))}
    for label, base in (("the current folder", Path.cwd()), ("your home folder", Path.home())):
        for b in {Path(os.path.abspath(base)), Path(os.path.realpath(base))}:
            for p in candidates:
                if p == b:
                    return f"is {label}"
                if p in b.parents:
                    return f"is a folder above {label}"
    return None


def _place_problem(out: Path) -> str | None:
    """Why no results folder can be made at ``out`` (protected, a file, unwritable), or None."""
    problem = _protected(out)
    if problem:
        return f"{problem}; results go to a new or empty folder, e.g. --out results/mine"
    if out.is_symlink():
        return "is a symbolic link; name the folder itself"
    absolute = Path(os.path.abspath(out))
    existing = absolute
    while not os.path.lexists(existing):
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    if existing == absolute:
        if os.path.ismount(absolute):
            return "is a mount point; name a folder inside it"
        existing = absolute.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".weaver-probe-", dir=existing))
    except OSError as exc:
        return f"cannot write in {existing}: {exc.strerror or exc}"
    return None


def _expand(path: str | os.PathLike) -> Path:
    return Path(os.path.expanduser(os.fspath(path)))


def _content_problem(out: Path, overwrite: bool) -> str | None:
    problem = replace_problem(out)
    if problem is None and os.path.lexists(out) and file_sizes(out) and not overwrite:
        problem = "holds an earlier weaver result; pass --overwrite to replace it, or choose another folder"
    return problem


def check_out_dir(path: str | os.PathLike, *, overwrite: bool = False, report: Report | None = None) -> Path:
    """Check, before anything runs, that a results folder may be written at ``path``; return it (``~`` expanded).

    Refused (:class:`OutDirError`): the current or home folder or one above them, a path through a
    file, an unwritable parent, a folder holding anything the sandbox did not write, and an earlier
    sandbox result unless ``overwrite``. Stale staging folders in the parent are cleaned or reported
    (``report(line)``).
    """
    out = _expand(path)
    try:
        problem = _place_problem(out) or _content_problem(out, overwrite)
    except OSError as exc:
        problem = f"cannot read it: {exc.strerror or exc}"
    if problem:
        raise OutDirError(f"--out {path}: {problem}")
    clean_stale_partials(Path(os.path.abspath(out)).parent, report)
    return out


def check_sweep_dir(path: str | os.PathLike, sweep_name: str, *, report: Report | None = None) -> Path:
    """Like :func:`check_out_dir` for a resumable sweep folder: empty, new, or holding this sweep's
    ``design.json``, and not being written by another live weaver (:func:`claimed_folder`)."""
    out = _expand(path)
    problem = _place_problem(out) or claim_problem(out)
    found = sorted(set(file_sizes(out)) - {OWNER}) if problem is None and out.is_dir() else []
    if found:
        design = read_json_object(out / "design.json")
        if design is None or not isinstance(design.get("sweep"), str):
            problem = ("holds a design.json that is not a weaver sweep design (unreadable, or changed since "
                       "weaver wrote it); choose a new or empty folder" if os.path.lexists(out / "design.json")
                       else f"holds {found[0]} and is not a weaver sweep folder (no design.json); "
                            "choose a new or empty folder")
        elif design["sweep"] != sweep_name:
            problem = f"holds the sweep {design['sweep']!r}, not {sweep_name!r}; choose another folder"
    if problem:
        raise OutDirError(f"--out {path}: {problem}")
    clean_stale_partials(Path(os.path.abspath(out)).parent, report)
    return out

