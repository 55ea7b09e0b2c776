"""The records of a results folder: its marker (what the sandbox wrote there) and the owner record of a
folder being written (which process, so one a killed process left is told apart from one in use)."""

from __future__ import annotations

import json
import os
import socket
from collections.abc import Callable
from pathlib import Path

from weaver_sandbox.core.errors import InputError

#: Marker file of a completed result folder (JSON: format, version, kind, files).
MARKER = "weaver-result.json"
#: Owner record of a staging folder (JSON: format, pid, host, boot_id, start_ticks).
OWNER = ".weaver-partial.json"
MARKER_FORMAT = "weaver-sandbox result"
OWNER_FORMAT = "weaver-sandbox staging folder"
_BOOT_ID = Path("/proc/sys/kernel/random/boot_id")

Report = Callable[[str], None]


class OutDirError(InputError):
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


def _boot_id() -> str | None:
    try:
        return _BOOT_ID.read_text().strip() or None
    except OSError:
        return None


def start_ticks(pid: int) -> int | None:
    """Start time of process ``pid`` in clock ticks after boot (Linux /proc), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return int(stat.rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def write_owner(folder: str | os.PathLike) -> dict:
    """Write this process's owner record into ``folder``; return it."""
    record = owner_record()
    (Path(folder) / OWNER).write_text(json.dumps(record), encoding="utf-8")
    return record


def owner_record() -> dict:
    """The owner record of a staging folder made by this process."""
    pid = os.getpid()
    return {"format": OWNER_FORMAT, "pid": pid, "host": socket.gethostname(), "boot_id": _boot_id(),
            "start_ticks": start_ticks(pid)}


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
    now = start_ticks(pid)
    return started is not None and now is not None and now != started  # the pid was reused

