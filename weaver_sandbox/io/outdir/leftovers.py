"""What a killed weaver leaves beside or inside a results folder, and how the next run into the same
place removes it (only what an owner record proves is the sandbox's, from a process that has ended)
or reports it: staging folders ``.<name>.partial-*``, set-aside earlier results ``.<name>.old-*``,
half-written ``.*.tmp`` files in a resumable (sweep) folder."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from weaver_sandbox.io.outdir.records import (
    MARKER,
    OWNER,
    OutDirError,
    Report,
    owner_gone,
    read_json_object,
    replace_problem,
    write_owner,
)

_PARTIAL_RE = re.compile(r"^\.(.+)\.partial-[A-Za-z0-9_]+$")
_OLD_RE = re.compile(r"^\.(.+)\.old-[A-Za-z0-9_]+$")


def _empty(folder: Path) -> bool:
    with os.scandir(folder) as entries:
        return next(entries, None) is None


def _removed(folder: Path, why: str) -> str:
    shutil.rmtree(folder, ignore_errors=True)
    if folder.exists():
        return f"could not remove {folder}, {why}"
    return f"removed {folder}: {why}"


def _partial_note(folder: Path, name: str) -> str | None:
    """Remove (or report) a staging folder ``.<name>.partial-*``; None while its writer runs."""
    owner = read_json_object(folder / OWNER)
    if owner is None:
        if _empty(folder):  # killed between making it and writing its owner record: nothing in it
            return _removed(folder, "an empty staging folder")
        if read_json_object(folder / MARKER) is not None:
            return f"kept {folder}: a complete result whose move to {name} was cut short (rename it to use it)"
        return f"kept {folder}: a staging folder without an owner record (remove it if no weaver writes there)"
    gone = owner_gone(owner)
    if gone is None:
        return f"kept {folder}: staging folder of pid {owner.get('pid')} on host {owner.get('host')}"
    if not gone:
        return None  # a run in progress
    return _removed(folder, f"left unfinished by weaver pid {owner['pid']}, which has ended")


def _old_note(folder: Path, name: str) -> str | None:
    """Remove, put back or report a folder ``.<name>.old-*`` that held the earlier ``name`` while it was replaced."""
    owner = read_json_object(folder / OWNER)
    if owner is None:
        if _empty(folder):
            return _removed(folder, "an empty set-aside folder")
        return f"kept {folder}: an earlier result set aside by an interrupted replace (remove it when not needed)"
    gone = owner_gone(owner)
    if gone is None:
        return f"kept {folder}: set aside by pid {owner.get('pid')} on host {owner.get('host')}"
    if not gone:
        return None
    earlier, target = folder / name, folder.parent / name
    if os.path.lexists(earlier) and not os.path.lexists(target):
        os.replace(earlier, target)  # the replacement never happened: the earlier result goes back
        shutil.rmtree(folder, ignore_errors=True)
        return f"restored {target}: weaver pid {owner['pid']} ended while replacing it"
    return _removed(folder, f"the earlier {name}, replaced by weaver pid {owner['pid']}, which has ended")


def clean_stale_partials(parent: str | os.PathLike[str], report: Report | None = None) -> list[str]:
    """Remove staging (``.<name>.partial-*``) and set-aside (``.<name>.old-*``) folders in ``parent`` whose
    owner process has ended (an earlier result whose replacement was cut short is put back); return
    (and report) one line per such folder found, removed, restored or kept."""
    notes: list[str] = []
    try:
        entries = sorted(os.scandir(parent), key=lambda e: e.name)
    except OSError:
        return notes
    for e in entries:
        match = _PARTIAL_RE.match(e.name) or _OLD_RE.match(e.name)
        if match is None or not e.is_dir(follow_symlinks=False):
            continue
        how = _partial_note if match.re is _PARTIAL_RE else _old_note
        with contextlib.suppress(OSError):
            note = how(Path(e.path), match.group(1))
            if note:
                notes.append(note)
                if report is not None:
                    report(note)
    return notes


def move_into_place(stage: Path, out: Path) -> None:
    """Rename the finished ``stage`` to ``out``. An earlier ``out`` (one the sandbox wrote, else
    :class:`OutDirError`) is first moved into an owned ``.<name>.old-*`` folder and removed after, so a
    kill at any point leaves either result whole and :func:`clean_stale_partials` knows which is which."""
    problem = replace_problem(out)
    if problem:
        raise OutDirError(f"{out} {problem}; the new results are kept in {stage}")
    if not os.path.lexists(out):
        os.replace(stage, out)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
    write_owner(old)
    os.replace(out, old / out.name)
    os.replace(stage, out)
    shutil.rmtree(old / out.name, ignore_errors=True)  # the owner record goes last
    shutil.rmtree(old, ignore_errors=True)


# ------------------------------------------------------------------------------ resumable folders

#: A temporary file of an atomic write (``.<name>.<random>.tmp``, see ``io.results.atomic_write_bytes``).
_TMP_RE = re.compile(r"^\..+\.tmp$")


def claim_problem(folder: Path) -> str | None:
    """Why this process may not write into the resumable ``folder`` (another live weaver does), or None."""
    owner = read_json_object(folder / OWNER)
    if owner is None or owner.get("pid") == os.getpid():
        return None
    gone = owner_gone(owner)
    if gone is False:
        return f"is being written by weaver pid {owner['pid']}; wait for it to end or stop it"
    if gone is None:
        return (f"is claimed by pid {owner.get('pid')} on host {owner.get('host')}; if no weaver writes there, "
                f"remove {folder / OWNER}")
    return None


def _leftover_tmp_files(folder: Path) -> list[Path]:
    found = []
    for sub in (folder, folder / "runs"):
        with contextlib.suppress(OSError), os.scandir(sub) as entries:
            found += [Path(e.path) for e in entries if _TMP_RE.match(e.name) and e.is_file(follow_symlinks=False)]
    return sorted(found)


def _clean_leftovers(folder: Path, previous: dict | None) -> str | None:
    """Remove the temporary files in ``folder`` if ``previous`` (the owner record found) shows whose they were."""
    leftovers = _leftover_tmp_files(folder)
    if not leftovers:
        return None
    if previous is None:
        return (f"kept {len(leftovers)} temporary file(s) such as {leftovers[0]} (no owner record: remove them "
                "if no weaver writes there)")
    for p in leftovers:  # its holder has ended (a live one is refused before)
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
    return f"removed {len(leftovers)} half-written file(s) in {folder} left by weaver pid {previous.get('pid')}"


@contextlib.contextmanager
def claimed_folder(folder: str | os.PathLike, report: Report | None = None) -> Iterator[Path]:
    """Hold the resumable ``folder`` (a sweep's) for this process: refused (:class:`OutDirError`) while
    another live weaver holds it; the temporary files of atomic writes a killed holder left in it (and
    in its ``runs/``) are removed, or reported when no owner record shows the holder ended. The owner
    record (:data:`OWNER`) is removed when the block ends, however it ends."""
    folder = Path(folder)
    problem = claim_problem(folder)
    if problem:
        raise OutDirError(f"--out {folder}: {problem}")
    note = _clean_leftovers(folder, read_json_object(folder / OWNER))
    if note and report is not None:
        report(note)
    folder.mkdir(parents=True, exist_ok=True)
    record = write_owner(folder)
    try:
        yield folder
    finally:
        if read_json_object(folder / OWNER) == record:
            with contextlib.suppress(FileNotFoundError):
                (folder / OWNER).unlink()
