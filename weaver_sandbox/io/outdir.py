"""The ``--out`` folder of a command: what may be written or replaced there, checked before any run.

A results folder the sandbox completes holds a marker, :data:`MARKER`, that lists every file it wrote
(relative POSIX path -> size in bytes). A folder may be replaced only when it is empty or when that
marker lists everything in it at the size it was written (nothing added or changed since). The
current folder, the home folder and the folders above them are never a results folder.

While a folder is assembled, its staging sibling ``.<name>.partial-*`` holds an owner record,
:data:`OWNER` (pid, host, boot id, process start time), so a staging folder a killed process left
behind is told apart from one in use and removed on the next run into the same parent.

A sweep folder is resumable and is never replaced: it is recognised by its ``design.json``.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

#: Marker file of a completed result folder (JSON: format, version, kind, files).
MARKER = "weaver-result.json"
#: Owner record of a staging folder (JSON: format, pid, host, boot_id, start_ticks).
OWNER = ".weaver-partial.json"
MARKER_FORMAT = "weaver-sandbox result"
OWNER_FORMAT = "weaver-sandbox staging folder"
_PARTIAL_RE = re.compile(r"^\..+\.partial-[A-Za-z0-9_]+$")
_OLD_RE = re.compile(r"^\..+\.old-[A-Za-z0-9_]+$")
_BOOT_ID = Path("/proc/sys/kernel/random/boot_id")

Report = Callable[[str], None]


class OutDirError(ValueError):
    """An --out folder that must not be written or replaced; the message is one line."""


def read_json_object(path: str | os.PathLike) -> dict | None:
    """The JSON object in ``path``, or None if it is missing, unreadable, truncated or not an object."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def file_sizes(folder: str | os.PathLike) -> dict[str, int]:
    """Relative POSIX path -> size in bytes of every file (and symlink, not followed) under ``folder``."""
    root = Path(folder)
    sizes: dict[str, int] = {}
    stack = [root]
    while stack:
        with os.scandir(stack.pop()) as entries:
            for e in entries:
                if e.is_dir(follow_symlinks=False):
                    stack.append(Path(e.path))
                else:
                    sizes[Path(e.path).relative_to(root).as_posix()] = e.stat(follow_symlinks=False).st_size
    return sizes


def marker_record(folder: str | os.PathLike, kind: str = "result") -> dict:
    """The marker of a finished result ``folder``: every file in it except the marker and owner record."""
    files = {k: v for k, v in sorted(file_sizes(folder).items()) if k not in (MARKER, OWNER)}
    return {"format": MARKER_FORMAT, "version": 1, "kind": kind, "files": files}


def read_marker(folder: str | os.PathLike) -> dict | None:
    """The marker of ``folder`` if it has a valid one, else None."""
    marker = read_json_object(Path(folder) / MARKER)
    if marker is None or marker.get("format") != MARKER_FORMAT or not isinstance(marker.get("files"), dict):
        return None
    return marker


def replace_problem(folder: str | os.PathLike) -> str | None:
    """Why ``folder`` must not be replaced (what in it the sandbox did not write), or None if it may be."""
    folder = Path(folder)
    if not os.path.lexists(folder):
        return None
    if folder.is_symlink() or not folder.is_dir():
        return "is not a folder"
    sizes = file_sizes(folder)
    if not sizes:
        return None
    marker = read_marker(folder)
    if marker is None:
        first = sorted(sizes)[0]
        return f"holds {first} and is not a weaver result (no {MARKER}); weaver never deletes what it did not write"
    for rel, size in sorted(sizes.items()):
        if rel == MARKER:
            continue
        if rel not in marker["files"]:
            return f"holds {rel}, which weaver did not write there; weaver never deletes what it did not write"
        if marker["files"][rel] != size:
            return f"{rel} was changed after weaver wrote it; weaver never deletes what it did not write"
    return None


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
    problem = _place_problem(out) or _claim_problem(out)
    found = sorted(set(file_sizes(out)) - {OWNER}) if problem is None and out.is_dir() else []
    if found:
        design = read_json_object(out / "design.json")
        if design is None or not isinstance(design.get("sweep"), str):
            problem = (f"holds {found[0]} and is not a weaver sweep folder (no design.json); "
                       "choose a new or empty folder")
        elif design["sweep"] != sweep_name:
            problem = f"holds the sweep {design['sweep']!r}, not {sweep_name!r}; choose another folder"
    if problem:
        raise OutDirError(f"--out {path}: {problem}")
    clean_stale_partials(Path(os.path.abspath(out)).parent, report)
    return out


# ------------------------------------------------------------------------------ staging folders


def _boot_id() -> str | None:
    try:
        return _BOOT_ID.read_text().strip() or None
    except OSError:
        return None


def _start_ticks(pid: int) -> int | None:
    """Start time of process ``pid`` in clock ticks after boot (Linux /proc), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return int(stat.rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def owner_record() -> dict:
    """The owner record of a staging folder made by this process."""
    pid = os.getpid()
    return {"format": OWNER_FORMAT, "pid": pid, "host": socket.gethostname(), "boot_id": _boot_id(),
            "start_ticks": _start_ticks(pid)}


def owner_gone(owner: dict) -> bool | None:
    """True if the process that wrote ``owner`` has ended, False if it runs, None if unknown (other host)."""
    if owner.get("format") != OWNER_FORMAT or owner.get("host") != socket.gethostname():
        return None
    boot = _boot_id()
    if boot and owner.get("boot_id") and owner["boot_id"] != boot:
        return True  # rebooted since
    pid = owner.get("pid")
    if not isinstance(pid, int) or pid <= 0:
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass  # alive, another user's
    started = owner.get("start_ticks")
    now = _start_ticks(pid)
    return started is not None and now is not None and now != started  # the pid was reused


def _stale_note(folder: Path) -> str | None:
    owner = read_json_object(folder / OWNER)
    if owner is None:
        return f"kept {folder}: a staging folder without an owner record (remove it if no weaver writes there)"
    gone = owner_gone(owner)
    if gone is None:
        return f"kept {folder}: staging folder of pid {owner.get('pid')} on host {owner.get('host')}"
    if not gone:
        return None  # a run in progress
    shutil.rmtree(folder, ignore_errors=True)
    if folder.exists():
        return f"could not remove {folder}, left by weaver pid {owner['pid']} that ended unfinished"
    return f"removed {folder}: left unfinished by weaver pid {owner['pid']}, which has ended"


def clean_stale_partials(parent: str | os.PathLike, report: Report | None = None) -> list[str]:
    """Remove staging folders in ``parent`` whose owner process has ended; return (and report) one line per
    staging or set-aside folder found, removed or kept."""
    notes = []
    try:
        entries = sorted(os.scandir(parent), key=lambda e: e.name)
    except OSError:
        return notes
    for e in entries:
        if not e.is_dir(follow_symlinks=False):
            continue
        if _PARTIAL_RE.match(e.name):
            note = _stale_note(Path(e.path))
        elif _OLD_RE.match(e.name):
            note = f"kept {e.path}: an earlier result set aside by an interrupted replace (remove it when not needed)"
        else:
            continue
        if note:
            notes.append(note)
            if report is not None:
                report(note)
    return notes


# ------------------------------------------------------------------------------ resumable folders

#: A temporary file of an atomic write (``.<name>.<random>.tmp``, see ``io.results.atomic_write_bytes``).
_TMP_RE = re.compile(r"^\..+\.tmp$")


def _claim_problem(folder: Path) -> str | None:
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
    problem = _claim_problem(folder)
    if problem:
        raise OutDirError(f"--out {folder}: {problem}")
    note = _clean_leftovers(folder, read_json_object(folder / OWNER))
    if note and report is not None:
        report(note)
    folder.mkdir(parents=True, exist_ok=True)
    record = owner_record()
    (folder / OWNER).write_text(json.dumps(record), encoding="utf-8")
    try:
        yield folder
    finally:
        if read_json_object(folder / OWNER) == record:
            with contextlib.suppress(FileNotFoundError):
                (folder / OWNER).unlink()
